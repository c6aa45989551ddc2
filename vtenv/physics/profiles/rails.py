"""Built-in rails and inclination: UIC60 (the benchmark file, upright or inclined; constructed
from EN 13674-1), CHN60, a crowned head of a given radius; parsing and detecting inclinations."""

from __future__ import annotations

import math
import os
import re
from functools import lru_cache
from pathlib import Path

import numpy as np

from vtenv.physics.profiles.readers import _parse_simpack, _rail_from_points, _read_file
from vtenv.physics.profiles.section import (
    _DATA_NOTE,
    _UIC60_FILE,
    _UIC60_FILE_INCLINATION,
    MAX_INCLINATION,
    AnalyticShape,
    Profile,
    ProfileError,
    _make_profile,
)
from vtenv.physics.profiles.wheels import _Arc, _arc_values, _data_text, _Line, _sample_chain

# ------------------------------------------------------------------------------------------------
# Rails and inclination
# ------------------------------------------------------------------------------------------------


def parse_inclination(value: str | float | int | None) -> float:
    """Rail inclination as an angle (rad) from "1/40", "1:40", "0", "none" or a float (tan).

    Rejects negative values and values above 1:5 (:data:`MAX_INCLINATION`).
    """
    if value is None:
        return 0.0
    if isinstance(value, str):
        text = value.strip().lower()
        if text in ("", "0", "none", "no", "upright"):
            return 0.0
        match = re.fullmatch(r"([-+0-9.eE]+)\s*[/:]\s*([-+0-9.eE]+)", text)
        try:
            if match:
                numerator, denominator = float(match.group(1)), float(match.group(2))
                tangent = numerator / denominator
            else:
                tangent = float(text)
        except (ValueError, ZeroDivisionError):
            raise ProfileError(
                f"cannot read rail inclination {value!r}: use e.g. '1/40', '1:20', '0' or 0.025"
            ) from None
    else:
        tangent = float(value)
    if not math.isfinite(tangent) or tangent < 0.0:
        raise ProfileError(f"rail inclination {value!r} must be zero or positive (inwards cant)")
    if tangent > MAX_INCLINATION:
        raise ProfileError(
            f"rail inclination {value!r} (tan {tangent:.4g}) is absurd: more than 1:5; "
            "real track uses 1:20 .. 1:40"
        )
    return math.atan(tangent)


def _rotate(lateral: np.ndarray, height: np.ndarray, angle: float):
    """Rotate points by ``angle`` counter-clockwise in the (lateral out, height up) plane.

    Positive angles move the top of the section towards negative lateral: the head's top surface
    tilts towards the track centre (gauge side), i.e. the rail is canted inwards as on real track.
    """
    c, s = math.cos(angle), math.sin(angle)
    return c * lateral - s * height, s * lateral + c * height


#: Depths below the top of the head (m) whose horizontal chords measure its axis of symmetry: the
#: crown and the upper head flanks of a Vignole rail (UIC60's gauge point is 14 mm down).
_SYMMETRY_DEPTHS = np.linspace(1.0e-3, 14.0e-3, 27)
UPRIGHT_TOLERANCE = math.atan(1.0 / 200.0)
"""A rail file whose head is symmetric about an axis tilted less than this (rad) is upright."""


class InclinedSectionError(ProfileError):
    """A rail file that is already inclined, given an inclination again (``inclination`` rad:
    the file's own)."""

    def __init__(self, message: str, inclination: float):
        super().__init__(message)
        self.inclination = inclination


def _chord_midpoints(lateral: np.ndarray, height: np.ndarray, angle: float) -> np.ndarray | None:
    """Midpoints (m) of the head's horizontal chords at _SYMMETRY_DEPTHS below its top, the
    section first rotated by ``-angle``; None when the section does not reach that deep."""
    y, z = _rotate(lateral, height, -angle)
    z = z - z.max()
    top = int(np.argmax(z))
    mids = np.empty(_SYMMETRY_DEPTHS.size)
    for k, depth in enumerate(_SYMMETRY_DEPTHS):
        below = np.flatnonzero(z < -depth)
        left, right = below[below < top], below[below > top]
        if left.size == 0 or right.size == 0:
            return None
        i, j = left[-1], right[0]  # the first points below the chord on either side of the top
        y_left = np.interp(-depth, [z[i], z[i + 1]], [y[i], y[i + 1]])
        y_right = np.interp(-depth, [z[j], z[j - 1]], [y[j], y[j - 1]])
        mids[k] = 0.5 * (y_left + y_right)
    return mids


def section_inclination(profile: Profile) -> float:
    """The inclination (rad, positive inwards as :func:`incline_rail`) already in a rail section.

    An upright rail head is symmetric: its horizontal chords have one midpoint at every depth.
    This is the rotation that, undone, makes the top 14 mm of the head most nearly so (the
    spread of the chord midpoints least): 1:40.0 for the benchmark's MBench_UIC60_v3.prr, 0 to
    1e-6 rad for the upright UIC60. 0.0 for a section too shallow to tell. A circular crown
    (``crowned:<radius>``) is symmetric at any inclination, so it always reads as upright.
    """
    from scipy.optimize import minimize_scalar

    lateral, height = np.asarray(profile.lateral), np.asarray(profile.height)

    def spread(angle: float) -> float:
        mids = _chord_midpoints(lateral, height, angle)
        return math.inf if mids is None else float(np.std(mids))

    if not math.isfinite(spread(0.0)):
        return 0.0
    limit = math.atan(MAX_INCLINATION)
    best = minimize_scalar(spread, bounds=(-limit, limit), method="bounded",
                           options={"xatol": 1e-7})  # fmt: skip
    return float(best.x) if math.isfinite(best.fun) else 0.0


def _inclination_text(angle: float) -> str:
    tangent = math.tan(angle)
    return "upright" if abs(angle) < UPRIGHT_TOLERANCE else f"1:{1.0 / tangent:.3g}"


def mounted_inclination(rail: str | os.PathLike, inclination: str | float) -> str:
    """The inclination a rail is mounted at, as text for labels: ``inclination`` itself, but for
    a file whose section is already inclined (taken as it is, with inclination 0) the section's
    own, e.g. "1:40 (the file's own)"."""
    text = os.fspath(rail).strip()
    if not Path(text).is_file():
        return str(inclination)
    own = section_inclination(_read_file(text, "rail"))
    if abs(own) < UPRIGHT_TOLERANCE:
        return str(inclination)
    if parse_inclination(inclination):  # refused by load_rail; say both if asked anyway
        return f"{inclination} on {_inclination_text(own)} (the file's own)"
    return f"{_inclination_text(own)} (the file's own)"


def incline_rail(profile: Profile, angle: float, *, name: str | None = None) -> Profile:
    """The rail section ``profile`` (upright) inclined by ``angle`` (rad) towards the track centre.

    The rotation is about the point (lateral 0, top-of-rail height 0) of ``profile``, then the
    height is shifted so that the top of the mounted section is at 0 again; lateral is not shifted
    (the geometry places rails by their gauge point, :func:`gauge_point_lateral`). The result has
    no ``analytic`` shape.
    """
    if profile.kind != "rail":
        raise ProfileError(f"incline_rail needs a rail profile, {profile.name!r} is a wheel")
    lateral, height = _rotate(profile.lateral, profile.height, angle)
    source = f"{profile.source}; inclined by {angle:.6g} rad (tan {math.tan(angle):.6g})"
    return _rail_from_points(name or profile.name, lateral, height, source)


@lru_cache(maxsize=1)
def _uic60_file() -> Profile:
    parsed = _parse_simpack(_data_text(_UIC60_FILE), _UIC60_FILE, "UIC60", ".prr")
    return _make_profile(
        "UIC60",
        "rail",
        parsed.lateral,
        parsed.height,
        f"{parsed.source}, as mounted at 1:40; {_DATA_NOTE.format(name=_UIC60_FILE)}",
    )


@lru_cache(maxsize=1)
def uic60_upright() -> Profile:
    """The upright UIC60 (60E1) section: the benchmark file rotated back by atan(1/40).

    The file is already inclined 1:40 inwards (its README: its head flanks run at 1:40 and 1:13.3,
    the 60E1 head's 1:20 flanks rotated by atan(1/40)). Inclining inwards is a positive rotation
    (:func:`incline_rail`), so the upright section is the file rotated by -atan(1/40) about its
    origin; a test checks that both head flanks of the result run at 1:20 and the crown is
    symmetric. Lateral origin: the file's origin (the top of rail of the 1:40 mounted section).
    """
    return incline_rail(_uic60_file(), -math.atan(_UIC60_FILE_INCLINATION), name="UIC60")


def uic60_rail(inclination: str | float) -> Profile:
    """UIC60 mounted with the given inclination (see :func:`parse_inclination`).

    Built by rotating :func:`uic60_upright` (so 1:40 reproduces the file, to a lateral shift of
    2.3 um; a test). Domain after :func:`resample` (gauge and field corners cut at 80 deg):
    -0.0429 .. +0.0286 m at 1:40, -0.0432 .. +0.0283 m upright, -0.0425 .. +0.0290 m at 1:20.
    """
    angle = parse_inclination(inclination)
    return incline_rail(uic60_upright(), angle, name="UIC60")


#: A Vignole rail head as an arc construction (mm): crown R300 centred on the head's axis,
#: tangent to R80, tangent to the gauge-corner R13, tangent to the head side at 1:20. The 60E1
#: (UIC60) head of EN 13674-1 is R300 over a 20.456 mm chord, R80 to a 52.053 mm chord and R13 to
#: the 72 mm head width, where the 1:20 side starts; with the crown chord and the head width
#: given, tangency fixes the rest (the R80/R13 chord comes out at 52.05 mm for 60E1: a test).
_HEAD_RADII = (300.0, 80.0, 13.0)
_HEAD_SIDE_SLOPE = 20.0  # the head side's dz/dy: 1:20 from the vertical
_HEAD_DEPTH = 40.0  # mm of head side built below the top (the gauge point is 14-16 mm down)
_UIC60_CROWN_CHORD = 20.456  # mm, EN 13674-1 60E1
_UIC60_HEAD_WIDTH = 72.0  # mm, EN 13674-1 60E1
#: CHN60 (GB/T 2585 60 kg/m): head width 73 mm, rail height 176 mm, head radii R300/R80/R13.
#: The R300/R80 chord is not in any source found: 60E1's is used (a choice, named in the
#: profile's source), so CHN60 here is the 60E1 construction with the 73 mm head.
_CHN60_HEAD_WIDTH = 73.0
_CHN60_CROWN_CHORD = _UIC60_CROWN_CHORD


def _head_elements(crown_chord: float, head_width: float):
    """Elements (mm, z up, top at 0) and bounds of an upright R300-R80-R13-1:20 head, both sides.

    Returns (elements, bounds, tangent chords): the chain from the gauge side's 1:20 flank
    (``_HEAD_DEPTH`` below the top) over the crown to the field side's flank.
    """
    r1, r2, r3 = _HEAD_RADII
    x1 = 0.5 * crown_chord
    x3 = 0.5 * head_width
    c2y = (r1 - r2) * x1 / r1
    c2z = -r1 + (r1 - r2) * math.sqrt(1.0 - (x1 / r1) ** 2)
    norm = math.hypot(_HEAD_SIDE_SLOPE, 1.0)
    c3y = x3 - r3 * _HEAD_SIDE_SLOPE / norm  # R13 meets the side where its slope is -20
    sin2 = (c3y - c2y) / (r2 - r3)
    if not 0.0 < sin2 < 1.0:
        raise ProfileError(
            f"head construction: crown chord {crown_chord} mm and head width {head_width} mm "
            "admit no tangent R300-R80-R13 chain"
        )
    x2 = c2y + r2 * sin2
    c3z = c2z + (r2 - r3) * math.sqrt(1.0 - sin2 * sin2)
    z3 = c3z + r3 / norm
    y_foot = x3 + (_HEAD_DEPTH + z3) / _HEAD_SIDE_SLOPE
    right = [
        _Arc(0.0, -r1, r1, 1.0),
        _Arc(c2y, c2z, r2, 1.0),
        _Arc(c3y, c3z, r3, 1.0),
        _Line(x3, z3, -_HEAD_SIDE_SLOPE),
    ]
    left = [
        _Line(-x3, z3, _HEAD_SIDE_SLOPE),
        _Arc(-c3y, c3z, r3, 1.0),
        _Arc(-c2y, c2z, r2, 1.0),
    ]
    elements = left + right  # the crown arc spans -x1..x1 once
    bounds = [-y_foot, -x3, -x2, -x1, x1, x2, x3, y_foot]
    return elements, bounds, (2.0 * x1, 2.0 * x2, 2.0 * x3)


def _constructed_head(name: str, crown_chord: float, head_width: float, source: str) -> Profile:
    elements, bounds, _ = _head_elements(crown_chord, head_width)
    y, z = _sample_chain(elements, bounds, 0.1)
    return _make_profile(name, "rail", y * 1e-3, z * 1e-3, source)


def uic60_constructed() -> Profile:
    """The upright 60E1 head from its arc construction (for checking the construction against
    the benchmark's UIC60 file; the built-in ``UIC60`` is the file)."""
    return _constructed_head(
        "UIC60-constructed", _UIC60_CROWN_CHORD, _UIC60_HEAD_WIDTH,
        "60E1 head arc construction (EN 13674-1: R300 to a 20.456 mm chord, R80, R13, 1:20 "
        "sides at the 72 mm head width)",
    )  # fmt: skip


@lru_cache(maxsize=1)
def chn60_upright() -> Profile:
    """The upright CHN60 (GB/T 2585 60 kg/m) head: R300-R80-R13 arcs tangent to 1:20 sides at
    the 73 mm head width (see ``_CHN60_HEAD_WIDTH``; the crown chord is 60E1's, a choice).
    Lateral 0 on the head's axis, height 0 at the top; sides 40 mm deep."""
    return _constructed_head(
        "CHN60", _CHN60_CROWN_CHORD, _CHN60_HEAD_WIDTH,
        "CHN60 (GB/T 2585, 60 kg/m) head as an arc construction: R300, R80, R13, 1:20 sides at "
        "the 73 mm head width; R300/R80 chord 20.456 mm taken from 60E1 (not published for "
        "CHN60 in any source found)",
    )  # fmt: skip


def chn60_rail(inclination: str | float) -> Profile:
    """CHN60 mounted with the given inclination (see :func:`parse_inclination`)."""
    angle = parse_inclination(inclination)
    return incline_rail(chn60_upright(), angle, name="CHN60")


def crowned_rail(
    radius: float,
    inclination: str | float = 0.0,
    *,
    half_width: float = 0.035,
    gauge_flank: bool = True,
) -> Profile:
    """An analytic test rail: a circular crown of ``radius`` (m) over ``|lateral| <= half_width``.

    With ``gauge_flank`` (default), vertical head flanks 40 mm deep close the section at
    ``lateral = +-half_width`` so it has a gauge point (at -half_width when upright); the flanks
    are near-vertical, so :func:`resample`'s domain is the crown only. Inclined like any rail
    (:func:`incline_rail`); ``analytic`` is the exact rotated circle.
    """
    radius = float(radius)
    if not (math.isfinite(radius) and half_width < radius <= 10.0):
        raise ProfileError(
            f"crowned rail radius must be in metres, above the half width {half_width} m and at "
            f"most 10 m; got {radius}"
        )
    angle = parse_inclination(inclination)
    y = np.linspace(-half_width, half_width, int(round(2 * half_width / 1e-4)) + 1)
    z = np.sqrt(radius**2 - y**2) - radius
    if gauge_flank:
        depth = 0.040
        flank = np.linspace(-depth, z[0], 81)
        y = np.concatenate((np.full(80, -half_width), y, np.full(80, half_width)))
        z = np.concatenate((flank[:-1], z, flank[::-1][1:]))
    name = f"crowned:{radius:g}"
    upright = _make_profile(name, "rail", y, z, f"crowned rail head, radius {radius:g} m")
    lateral, height = _rotate(upright.lateral, upright.height, angle)
    centre_y, centre_z = _rotate(np.array(0.0), np.array(-radius), angle)
    corners_y, corners_z = _rotate(
        np.array([-half_width, half_width]),
        np.full(2, math.sqrt(radius**2 - half_width**2) - radius),
        angle,
    )
    # Top of the mounted crown: the circle's apex if it lies on the arc, else the higher corner.
    if corners_y[0] <= centre_y <= corners_y[1]:
        top = float(centre_z) + radius
    else:
        top = float(np.max(corners_z))
    height = height - top
    centre = (float(centre_y), float(centre_z) - top)

    def evaluate(x: np.ndarray):
        return _arc_values(_Arc(centre[0], centre[1], radius, 1.0), np.asarray(x, dtype=float))

    shape = AnalyticShape(float(corners_y[0]), float(corners_y[1]), evaluate, name)
    source = f"crowned rail head, radius {radius:g} m, inclined {angle:.6g} rad"
    return _make_profile(name, "rail", lateral, height, source, analytic=shape)
