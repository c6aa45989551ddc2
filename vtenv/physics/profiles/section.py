"""Profile sections: the :class:`Profile` and :class:`UniformProfile` types, the constants of
the contact set-up, cleaning a section and finding its graph part, the rail's gauge point and the
wheel's flange back (conventions: :mod:`vtenv.physics.profiles`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

DEFAULT_STEP = 1e-4
"""Grid step of :func:`resample` (m): 0.1 mm, well below any contact-patch width (several mm)."""

DEFAULT_MAX_SLOPE = math.tan(math.radians(80.0))
"""|d height / d lateral| beyond which a profile part counts as near-vertical (tan 80 deg ~ 5.67).

Contact cannot usefully occur there: the flange faces of S1002 and LMA run at 70 deg, so a contact
angle beyond ~75 deg means the wheel is already climbing its flange (Nadal), and the contact search
reports a minimum at the domain edge as flange climb instead of following the profile further.
"""

DEFAULT_RESOLUTION = 1e-6
"""Height resolution of profile data (m): ~1 um, that of a MiniProf-class measuring device and of
design coordinates printed to 7 significant digits in mm. It sets the smoothing level of
:func:`resample` (the smoothest spline that stays within this band of the points)."""

DUPLICATE_TOLERANCE = 1e-9
"""Consecutive points closer than this (m) are one point and are collapsed silently."""

MIN_POINTS = 10
"""Fewest points a profile (and its graph part) may have."""

MAX_INCLINATION = 0.2
"""Largest rail inclination accepted, as tan of the angle (1:5). Real track uses 1:20 .. 1:40."""

_MIN_FLANK_HEIGHT = 1e-3
# A near-vertical part that ends the graph domain must span at least this much height (m) or run
# to the end of the data: a single steep step inside a tread is a data error, not a flank, and
# must not silently truncate the domain.

BUILTIN_WHEELS = ("S1002", "LMA", "cone:<slope>")
BUILTIN_RAILS = ("UIC60", "CHN60", "crowned:<radius>")

_DATA_PACKAGE = "vtenv"
_DATA_DIR = ("data", "profiles")
_S1002_FILE = "MBench_S1002_v3.prw"
_UIC60_FILE = "MBench_UIC60_v3.prr"
_DATA_NOTE = (
    "from the CONTACT project (Vollebregt & Kalker, Apache-2.0, examples/{name}); Manchester "
    "contact benchmark (Shackleton & Iwnicki, VSD 46, 2008); see vtenv/data/profiles/README.md"
)

# S1002 and LMA: the wheel's back (inner) face is the plane 70 mm from the tape circle (EN 13715;
# lma_tread_geometry.md). The S1002 file's last point (-70, 9.52) mm, where the flange-back arc
# meets that plane, is commented out in the file, so its points stop at -69.61 mm.
_FLANGE_BACK_STANDARD = -0.070

_UIC60_FILE_INCLINATION = 1.0 / 40.0  # the file's section is already inclined 1:40 (its README)


class ProfileError(ValueError):
    """A profile file or specification that cannot be used (the message says which and why)."""


@dataclass(frozen=True, eq=False)
class AnalyticShape:
    """Exact height, slope and second derivative of a constructed profile on [lateral_min, max].

    ``evaluate(lateral)`` returns ``(height, slope, d2height)`` arrays (m, -, 1/m).
    """

    lateral_min: float
    lateral_max: float
    evaluate: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]
    description: str = ""


@dataclass(frozen=True, eq=False)
class Profile:
    """A wheel or rail section (m), in the side-local frame of the module docstring.

    ``lateral`` and ``height`` are the points in order along the section, from the flange / gauge
    side to the field side; ``lateral`` increases except over near-vertical parts. ``source`` says
    where the data came from and what was done to it. ``flange_back`` (wheels only) is the lateral
    of the wheel's back-face plane when the profile's definition fixes it (S1002, LMA and cones:
    -0.070 m); None means the most negative lateral of the points. ``analytic`` is set for the
    constructed profiles (LMA, cones, crowned rails) so :func:`resample` can sample them exactly.
    """

    name: str
    kind: str
    lateral: np.ndarray
    height: np.ndarray
    source: str
    flange_back: float | None = None
    analytic: AnalyticShape | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.kind not in ("wheel", "rail"):
            raise ProfileError(f"profile {self.name!r}: kind must be 'wheel' or 'rail'")
        # Own read-only copies: the dataclass is frozen and its arrays must be too.
        lateral = np.array(self.lateral, dtype=np.float64, order="C")
        height = np.array(self.height, dtype=np.float64, order="C")
        if lateral.ndim != 1 or lateral.shape != height.shape:
            raise ProfileError(f"profile {self.name!r}: lateral and height must be equal 1-D")
        if lateral.size < MIN_POINTS:
            raise ProfileError(
                f"profile {self.name!r}: {lateral.size} points, need at least {MIN_POINTS}"
            )
        if not (np.all(np.isfinite(lateral)) and np.all(np.isfinite(height))):
            raise ProfileError(f"profile {self.name!r}: NaN or infinite coordinates")
        lateral.setflags(write=False)
        height.setflags(write=False)
        object.__setattr__(self, "lateral", lateral)
        object.__setattr__(self, "height", height)


@dataclass(frozen=True, eq=False)
class UniformProfile:
    """A profile sampled on a uniform lateral grid: the table the contact kernel consumes.

    Sample ``i`` is at lateral ``start + i * step`` (m). ``height`` (m), ``slope`` (d height /
    d lateral) and ``curvature`` (the plain second derivative d2 height / d lateral2, 1/m; the
    kernel turns it into a geometric curvature with the slope) come from one C2 representation.
    The grid covers the graph part of the profile only (near-vertical parts cut off, see
    :func:`resample`); grid points are integer multiples of ``step``.
    """

    start: float
    step: float
    height: np.ndarray
    slope: np.ndarray
    curvature: np.ndarray
    name: str
    kind: str

    def __post_init__(self) -> None:
        if self.kind not in ("wheel", "rail"):
            raise ProfileError(f"uniform profile {self.name!r}: kind must be 'wheel' or 'rail'")
        if not (self.step > 0.0 and math.isfinite(self.step) and math.isfinite(self.start)):
            raise ProfileError(f"uniform profile {self.name!r}: bad start/step")
        arrays = []
        for label in ("height", "slope", "curvature"):
            values = np.array(getattr(self, label), dtype=np.float64, order="C")
            if values.ndim != 1 or not np.all(np.isfinite(values)):
                raise ProfileError(f"uniform profile {self.name!r}: {label} not finite 1-D")
            values.setflags(write=False)
            object.__setattr__(self, label, values)
            arrays.append(values)
        if not (arrays[0].size == arrays[1].size == arrays[2].size >= 2):
            raise ProfileError(f"uniform profile {self.name!r}: arrays of unequal length")

    @property
    def size(self) -> int:
        """Number of samples."""
        return int(self.height.size)

    @property
    def stop(self) -> float:
        """Lateral of the last sample (m)."""
        return self.start + (self.size - 1) * self.step

    @property
    def lateral(self) -> np.ndarray:
        """Lateral coordinate of every sample (m)."""
        return self.start + self.step * np.arange(self.size)


# ------------------------------------------------------------------------------------------------
# Cleaning and the graph part of a section
# ------------------------------------------------------------------------------------------------


def _make_profile(
    name: str,
    kind: str,
    lateral: np.ndarray,
    height: np.ndarray,
    source: str,
    *,
    flange_back: float | None = None,
    analytic: AnalyticShape | None = None,
) -> Profile:
    """Orient, de-duplicate and check points, then build the :class:`Profile`."""
    lateral = np.asarray(lateral, dtype=np.float64).ravel()
    height = np.asarray(height, dtype=np.float64).ravel()
    if lateral.shape != height.shape:
        raise ProfileError(f"profile {name!r}: lateral and height differ in length")
    if not (np.all(np.isfinite(lateral)) and np.all(np.isfinite(height))):
        bad = int(np.flatnonzero(~(np.isfinite(lateral) & np.isfinite(height)))[0])
        raise ProfileError(f"profile {name!r}: NaN or infinite coordinate at point {bad}")
    if lateral.size >= 2 and lateral[-1] < lateral[0]:
        # Point order along the section runs from the flange/gauge side to the field side.
        lateral, height = lateral[::-1], height[::-1]
    if lateral.size >= 2:
        gap = np.hypot(np.diff(lateral), np.diff(height))
        keep = np.concatenate(([True], gap > DUPLICATE_TOLERANCE))
        lateral, height = lateral[keep], height[keep]
    profile = Profile(
        name=name,
        kind=kind,
        lateral=lateral,
        height=height,
        source=source,
        flange_back=flange_back,
        analytic=analytic,
    )
    _graph_range(profile, DEFAULT_MAX_SLOPE)  # errors early for a zig-zag or a spike
    return profile


def _top_height(lateral: np.ndarray, height: np.ndarray) -> float:
    """Highest point of a section, refined by a parabola through the highest point and neighbours.

    The refinement matters little (a R300 crown sampled at 0.35 mm peaks < 0.1 um above its
    highest sample) but makes the top independent of where the samples happen to fall.
    """
    i = int(np.argmax(height))
    top = float(height[i])
    if 0 < i < height.size - 1:
        x0, x1, x2 = lateral[i - 1 : i + 2]
        z0, z1, z2 = height[i - 1 : i + 2]
        if x0 < x1 < x2:
            # Vertex of the parabola through the three points (Lagrange form).
            d01, d12 = (z1 - z0) / (x1 - x0), (z2 - z1) / (x2 - x1)
            a = (d12 - d01) / (x2 - x0)
            if a < 0.0:
                x_v = 0.5 * (x0 + x1) - d01 / (2.0 * a)
                if x0 <= x_v <= x2:
                    top = max(top, float(z1 + d01 * (x_v - x1) + a * (x_v - x0) * (x_v - x1)))
    return top


def _anchor_index(profile: Profile) -> int:
    """A point certainly inside the contact domain: the tape circle (wheel) or top of rail."""
    if profile.kind == "wheel":
        return int(np.argmin(np.abs(profile.lateral)))
    return int(np.argmax(profile.height))


def _graph_range(profile: Profile, max_slope: float) -> tuple[int, int]:
    """Index range [first, last] of the points forming the graph part used for contact.

    Each segment between consecutive points is one of:

    * graph: lateral increases and |slope| <= max_slope;
    * near-vertical: lateral increases with |slope| > max_slope, or lateral does not increase and
      the segment is steeper than 45 deg (an overhanging face: the lower gauge face of a rail
      inclined more than its flank, a vertical flange back). It faces sideways or downwards, so no
      contact can occur on it (see :data:`DEFAULT_MAX_SLOPE`);
    * backstep: lateral decreases on a flatter-than-45-deg segment: the data is not a graph (a
      zig-zag, points out of order). That is an error inside the domain.

    From the anchor (tape circle / top of rail) the domain extends both ways up to the first
    near-vertical segment; everything beyond is cut off.
    """
    lat, hgt = profile.lateral, profile.height
    d_lat, d_hgt = np.diff(lat), np.diff(hgt)
    forward = d_lat > 0.0
    steep = np.where(forward, np.abs(d_hgt) > max_slope * d_lat, np.abs(d_hgt) >= np.abs(d_lat))
    anchor = _anchor_index(profile)
    n_seg = d_lat.size

    right = anchor
    while right < n_seg and not steep[right]:
        right += 1  # segment `right` joins points right and right + 1
    left = anchor
    while left > 0 and not steep[left - 1]:
        left -= 1

    for edge, beyond in ((left, range(left - 1, -1, -1)), (right, range(right, n_seg))):
        run = _leading_run(steep, beyond)
        if not run or run[-1] in (0, n_seg - 1):
            continue  # no cut, or the near-vertical part runs to the end of the data
        k0, k1 = min(run), max(run)
        span = abs(hgt[k1 + 1] - hgt[k0])
        if span < _MIN_FLANK_HEIGHT:
            raise ProfileError(
                f"profile {profile.name!r}: isolated steep step at lateral "
                f"{lat[edge] * 1e3:.3f} mm (height change {span * 1e6:.1f} um): not a graph over "
                "lateral; check the data for a spike or points out of order"
            )

    inside = slice(left, right)
    backstep = (~forward[inside]) & (~steep[inside])
    if np.any(backstep):
        k = left + int(np.flatnonzero(backstep)[0])
        raise ProfileError(
            f"profile {profile.name!r} is not a graph over lateral: lateral goes back from "
            f"{lat[k] * 1e3:.4f} mm to {lat[k + 1] * 1e3:.4f} mm (points {k} -> {k + 1}); "
            "points out of order or a zig-zag"
        )
    if right - left + 1 < MIN_POINTS:
        raise ProfileError(
            f"profile {profile.name!r}: only {right - left + 1} points remain after removing the "
            f"near-vertical parts (|slope| > {max_slope:.2f}); need at least {MIN_POINTS}"
        )
    return left, right


def _leading_run(steep: np.ndarray, indices) -> list[int]:
    """The consecutive steep segments at the start of ``indices`` (the cut flank)."""
    run = []
    for k in indices:
        if not steep[k]:
            break
        run.append(k)
    return run


# ------------------------------------------------------------------------------------------------
# Gauge point and flange back
# ------------------------------------------------------------------------------------------------


def gauge_point_lateral(rail_profile: Profile, depth: float = 0.014) -> float:
    """Lateral (m) of the gauge point: the most gauge-side point of the section ``depth`` below TOR.

    All crossings of the section with the level ``top - depth`` are found by linear interpolation
    between points (the gauge face is nearly straight there) and the most negative is returned.
    For the UIC60 file (1:40) this is -43.03 mm (its README).
    """
    if rail_profile.kind != "rail":
        raise ProfileError(f"gauge point needs a rail profile, {rail_profile.name!r} is a wheel")
    lat, hgt = rail_profile.lateral, rail_profile.height
    level = _top_height(lat, hgt) - float(depth)
    above = hgt - level
    k = np.flatnonzero((above[:-1] * above[1:] <= 0.0) & (above[:-1] != above[1:]))
    if k.size == 0:
        raise ProfileError(
            f"rail profile {rail_profile.name!r} does not reach {depth * 1e3:g} mm below its top"
        )
    t = above[k] / (above[k] - above[k + 1])
    crossings = lat[k] + t * (lat[k + 1] - lat[k])
    return float(np.min(crossings))


def flange_back_lateral(wheel_profile: Profile) -> float:
    """Lateral (m) of the wheel's back (inner) face: ``flange_back`` or the most negative lateral.

    -0.070 for S1002, LMA and the cones (so a 1.360 m back-to-back gives tape circles 1.500 m
    apart); for a wheel read from a file, the most negative lateral of its points.
    """
    if wheel_profile.kind != "wheel":
        raise ProfileError(f"flange back needs a wheel profile, {wheel_profile.name!r} is a rail")
    if wheel_profile.flange_back is not None:
        return float(wheel_profile.flange_back)
    return float(np.min(wheel_profile.lateral))
