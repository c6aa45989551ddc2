"""Built-in wheels: S1002 (the Manchester benchmark file), LMA (arcs and lines of TB/T 449,
``lma_tread_geometry.md``) and a cone of a given slope."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np

from vtenv.physics.profiles.readers import _parse_simpack
from vtenv.physics.profiles.section import (
    _DATA_DIR,
    _DATA_NOTE,
    _DATA_PACKAGE,
    _FLANGE_BACK_STANDARD,
    _S1002_FILE,
    AnalyticShape,
    Profile,
    ProfileError,
    _make_profile,
)

# ------------------------------------------------------------------------------------------------
# Built-in wheels
# ------------------------------------------------------------------------------------------------


def _data_text(file_name: str) -> list[str]:
    resource = resources.files(_DATA_PACKAGE).joinpath(*_DATA_DIR, file_name)
    return resource.read_text(encoding="utf-8").splitlines()


@lru_cache(maxsize=1)
def s1002_wheel() -> Profile:
    """S1002 (EN 13715) from the Manchester benchmark file, SIMPACK flags applied.

    Points from -69.61 mm (flange back arc; the file comments out its point on the back plane at
    -70 mm) to +60 mm. The back-face plane is at -0.070 m (``flange_back``).
    """
    parsed = _parse_simpack(_data_text(_S1002_FILE), _S1002_FILE, "S1002", ".prw")
    return _make_profile(
        "S1002",
        "wheel",
        parsed.lateral,
        parsed.height,
        f"{parsed.source}; {_DATA_NOTE.format(name=_S1002_FILE)}",
        flange_back=_FLANGE_BACK_STANDARD,
    )


@dataclass(frozen=True)
class _Arc:
    centre_y: float
    centre_z: float
    radius: float
    branch: float  # +1: upper half of the circle (convex cap), -1: lower half (concave)


@dataclass(frozen=True)
class _Line:
    y0: float
    z0: float
    slope: float


def _lma_elements() -> tuple[list[object], list[float]]:
    """The LMA tread as exact tangent arcs and straights (mm), and the element boundaries.

    lma_tread_geometry.md gives centres rounded to 1 um; here the free parameters are kept (the
    R12 apex (-54, 28), the R450 through (0, 0) with its centre at y = 15.5, the R90 and R14
    centre y, the 70 deg flank, the vertical tangent of R25 at y = -70, the 1:40, 1:15 and 45 deg
    straights) and every other centre coordinate is solved from tangency, so neighbouring arcs are
    tangent to machine precision. The md's tabulated points are reproduced to < 2 um (a test).
    """
    r450 = _Arc(15.5, math.sqrt(450.0**2 - 15.5**2), 450.0, -1.0)  # through (0, 0)
    # R90 inside R450, touching it: centre distance 450 - 90.
    r90 = _Arc(-5.5, r450.centre_z - math.sqrt(360.0**2 - 21.0**2), 90.0, -1.0)
    # R14 inside R90: centre distance 90 - 14, centre y kept at -24.898.
    y14 = -24.898
    r14 = _Arc(y14, r90.centre_z - math.sqrt(76.0**2 - (y14 - r90.centre_y) ** 2), 14.0, -1.0)
    r12 = _Arc(-54.0, 16.0, 12.0, 1.0)  # flange tip, apex (-54, 28)
    # R12 inside R25, touching it (centre distance 25 - 12); R25's vertical tangent at y = -70.
    r25 = _Arc(-45.0, r12.centre_z - math.sqrt(13.0**2 - 9.0**2), 25.0, 1.0)

    # The 70 deg flank z = m y + c is tangent to R14 from below (R14's centre 14 above the line)
    # and to R15 from above (R15's centre 15 below it); R12 lies inside R15, touching it (centre
    # distance 15 - 12 = 3). R15's centre (p, m p + c - 15 norm) then solves a quadratic in p.
    m = -math.tan(math.radians(70.0))
    norm = math.sqrt(1.0 + m * m)
    c = r14.centre_z - m * r14.centre_y - 14.0 * norm
    offset = c - 15.0 * norm - r12.centre_z
    roots = np.roots(
        [1.0 + m * m, 2.0 * (m * offset - r12.centre_y), r12.centre_y**2 + offset**2 - 9.0]
    ).real
    p = float(roots[np.argmin(np.abs(roots - (-54.361)))])  # the md's centre picks the root
    r15 = _Arc(p, m * p + c - 15.0 * norm, 15.0, 1.0)

    def touch(big: _Arc, small: _Arc) -> float:
        """y of the contact point of two internally tangent circles."""
        d = math.hypot(small.centre_y - big.centre_y, small.centre_z - big.centre_z)
        return big.centre_y + big.radius * (small.centre_y - big.centre_y) / d

    def foot(arc: _Arc) -> float:
        """y of the foot of the perpendicular from an arc's centre to the flank line."""
        return (arc.centre_y + m * (arc.centre_z - c)) / (1.0 + m * m)

    y_1_2 = touch(r25, r12)
    y_2_3 = touch(r15, r12)
    y_3_4 = foot(r15)
    y_4_5 = foot(r14)
    y_5_6 = touch(r90, r14)
    y_6_7 = touch(r450, r90)
    y_7_8 = r450.centre_y - r450.radius / math.sqrt(1.0 + 40.0**2)  # where R450's slope is -1/40
    z_7_8 = _arc_values(r450, np.array([y_7_8]))[0][0]
    line_140 = _Line(y_7_8, z_7_8, -1.0 / 40.0)
    z_30 = z_7_8 - (30.0 - y_7_8) / 40.0
    line_115 = _Line(30.0, z_30, -1.0 / 15.0)
    chamfer = _Line(60.0, z_30 - 2.0, -1.0)
    flank = _Line(0.0, c, m)
    elements = [r25, r12, r15, flank, r14, r90, r450, line_140, line_115, chamfer]
    bounds = [-70.0, y_1_2, y_2_3, y_3_4, y_4_5, y_5_6, y_6_7, y_7_8, 30.0, 60.0, 65.0]
    return elements, bounds


def _arc_values(arc: _Arc, y: np.ndarray):
    dy = y - arc.centre_y
    root = np.sqrt(np.maximum(arc.radius**2 - dy * dy, 0.0))
    with np.errstate(divide="ignore"):
        slope = -arc.branch * dy / root
        d2 = -arc.branch * arc.radius**2 / root**3
    return arc.centre_z + arc.branch * root, slope, d2


def _element_values(element, y: np.ndarray):
    if isinstance(element, _Arc):
        return _arc_values(element, y)
    return (
        element.z0 + element.slope * (y - element.y0),
        np.full_like(y, element.slope),
        np.zeros_like(y),
    )


def _piecewise(elements, bounds_mm):
    """Vectorised (height, slope, d2) in metres of a chain of elements given in mm."""
    edges = np.asarray(bounds_mm, dtype=np.float64)

    def evaluate(lateral: np.ndarray):
        y = np.asarray(lateral, dtype=np.float64) * 1e3
        which = np.clip(np.searchsorted(edges, y, side="right") - 1, 0, len(elements) - 1)
        height, slope, d2 = np.empty_like(y), np.empty_like(y), np.empty_like(y)
        for k, element in enumerate(elements):
            sel = which == k
            if np.any(sel):
                h, s, c2 = _element_values(element, y[sel])
                height[sel], slope[sel], d2[sel] = h * 1e-3, s, c2 * 1e3
        return height, slope, d2

    return evaluate


def _sample_chain(elements, bounds_mm, spacing_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """Points (mm) along a chain of elements, at most ``spacing_mm`` apart along the curve."""
    ys, zs = [], []
    for k, element in enumerate(elements):
        y0, y1 = bounds_mm[k], bounds_mm[k + 1]
        if isinstance(element, _Arc):
            z0 = _element_values(element, np.array([y0]))[0][0]
            z1 = _element_values(element, np.array([y1]))[0][0]
            a0 = math.atan2(z0 - element.centre_z, y0 - element.centre_y)
            a1 = math.atan2(z1 - element.centre_z, y1 - element.centre_y)
            count = max(2, math.ceil(element.radius * abs(a1 - a0) / spacing_mm) + 1)
            angles = np.linspace(a0, a1, count)
            y = element.centre_y + element.radius * np.cos(angles)
            z = element.centre_z + element.radius * np.sin(angles)
            y[0], y[-1] = y0, y1  # exact element boundaries
        else:
            length = math.hypot(y1 - y0, element.slope * (y1 - y0))
            y = np.linspace(y0, y1, max(2, math.ceil(length / spacing_mm) + 1))
            z = _element_values(element, y)[0]
        if k:
            y, z = y[1:], z[1:]  # the shared boundary point once
        ys.append(y)
        zs.append(z)
    return np.concatenate(ys), np.concatenate(zs)


@lru_cache(maxsize=1)
def lma_wheel() -> Profile:
    """LMA (TB/T 449) tread from the arc construction of lma_tread_geometry.md (elements 1-10).

    Points every <= 0.1 mm along the curve from the flange back (-70 mm, vertical tangent) to the
    chamfer end (+65 mm); ``analytic`` gives the exact values for :func:`resample`.
    """
    elements, bounds = _lma_elements()
    y, z = _sample_chain(elements, bounds, 0.1)
    shape = AnalyticShape(
        bounds[0] * 1e-3,
        bounds[-1] * 1e-3,
        _piecewise(elements, bounds),
        "LMA arc construction (R25, R12, R15, 70 deg flank, R14, R90, R450, 1:40, 1:15, 45 deg)",
    )
    return _make_profile(
        "LMA",
        "wheel",
        y * 1e-3,
        z * 1e-3,
        "LMA (TB/T 449) arc construction, lma_tread_geometry.md; tangency points solved exactly",
        flange_back=_FLANGE_BACK_STANDARD,
        analytic=shape,
    )


CONE_TREAD = (-0.035, 0.065)
"""Lateral extent (m) of the conical test wheels: the tread of a real wheel, no flange."""


def conical_wheel(slope: float) -> Profile:
    """A conical tread ``height = -slope * lateral`` over :data:`CONE_TREAD`, without flange.

    ``flange_back`` is set to -0.070 m by convention, so that with a 1.360 m back-to-back distance
    the tape circles are 1.500 m apart, as for S1002.
    """
    slope = float(slope)
    if not (math.isfinite(slope) and 0.0 <= slope <= 0.5):
        raise ProfileError(f"cone slope must be between 0 and 0.5 (e.g. 0.05 = 1:20), got {slope}")
    lateral = np.linspace(CONE_TREAD[0], CONE_TREAD[1], 1001)

    def evaluate(x: np.ndarray):
        x = np.asarray(x, dtype=np.float64)
        return -slope * x, np.full_like(x, -slope), np.zeros_like(x)

    return _make_profile(
        f"cone:{slope:g}",
        "wheel",
        lateral,
        -slope * lateral,
        f"conical tread, slope {slope:g} (1:{1 / slope:.4g})" if slope else "cylindrical tread",
        flange_back=_FLANGE_BACK_STANDARD,
        analytic=AnalyticShape(CONE_TREAD[0], CONE_TREAD[1], evaluate, f"cone {slope:g}"),
    )
