"""Profile files: SIMPACK ``.prw``/``.prr`` (CONTACT's order of the processing steps) and
two-column text, read into a :class:`~vtenv.physics.profiles.section.Profile`."""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import numpy as np

from vtenv.physics.profiles.section import (
    MIN_POINTS,
    Profile,
    ProfileError,
    _make_profile,
    _top_height,
)

# ------------------------------------------------------------------------------------------------
# Readers
# ------------------------------------------------------------------------------------------------

_NUMBER_SPLIT = re.compile(r"[\s,;]+")


def _parse_numbers(text: str) -> list[float]:
    return [float(item) for item in _NUMBER_SPLIT.split(text.strip()) if item]


def _read_lines(path: str | os.PathLike) -> list[str]:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"profile file not found: {path}")
    return path.read_text(encoding="utf-8", errors="replace").splitlines()


def read_simpack_profile(path: str | os.PathLike, *, name: str | None = None) -> Profile:
    """Read a SIMPACK ``.prw`` (wheel) or ``.prr`` (rail) profile file.

    The header's ``type`` (0 rail, 1 wheel) says which it is (the extension if there is no type).
    The ``spline.begin`` flags are applied in SIMPACK's order (as CONTACT's reader documents it):
    ``point.dist.min`` (drop points closer than that to the previous one), ``shift.y``/``shift.z``
    (file units), ``rotate`` (about x, in the file's angle unit, ``units.ang.f`` per rad; its
    sense is not stated in the sources at hand, and CONTACT refuses rotate != 0, so it is taken
    as the right-handed rotation in the file's own (y, z) axes, y towards z),
    ``bound.y.min/max`` (drop points outside; min > max means no bound), ``bound.z.min/max``
    (clip, as CONTACT does), ``mirror.y`` (y -> -y), ``mirror.z`` (z -> -z), ``units.len.f`` (file
    length units per metre: divide by it), ``inversion`` (reverse point order). A third point
    column (spline weight) is ignored.

    Wheel: height = z (SIMPACK wheel z grows with the radius). Rail: height = -z (SIMPACK rail z
    points down), shifted so the top of rail is at 0.
    """
    lines = _read_lines(path)
    return _parse_simpack(lines, str(path), name or Path(path).stem, Path(path).suffix.lower())


def _parse_simpack(lines: list[str], origin: str, name: str, suffix: str) -> Profile:
    kind, yz, applied = _simpack_points(lines, origin, suffix)
    source = f"SIMPACK file {origin}" + (f" (flags {', '.join(applied)})" if applied else "")
    if kind == "wheel":
        return _make_profile(name, kind, yz[:, 0], yz[:, 1], source)
    return _rail_from_points(name, yz[:, 0], -yz[:, 1], source)


def _simpack_points(lines: list[str], origin: str, suffix: str):
    """Kind, the (y, z) points in metres after the SIMPACK flags, in file order, and the flags."""
    section: list[str] = []
    header: dict[str, str] = {}
    spline: dict[str, str] = {}
    points: list[tuple[float, float]] = []
    for number, raw in enumerate(lines, start=1):
        text = raw.split("!", 1)[0].strip()
        if not text:
            continue
        if "=" not in text and text.endswith((".begin", ".end")):
            block, _, edge = text.rpartition(".")
            if edge == "begin":
                section.append(block)
            elif not section or section.pop() != block:
                raise ProfileError(f"{origin}:{number}: '{text}' does not close an open block")
            continue
        where = section[-1] if section else ""
        if where == "point":
            try:
                values = _parse_numbers(text)
            except ValueError:
                values = []
            if len(values) not in (2, 3):
                raise ProfileError(f"{origin}:{number}: cannot read a 'y z' point from {raw!r}")
            points.append((values[0], values[1]))
        elif "=" in text:
            key, _, value = text.partition("=")
            target = header if where == "header" else spline
            target[key.strip()] = value.strip().strip("'\"")
        else:
            raise ProfileError(f"{origin}:{number}: cannot parse {raw!r}")
    if section:
        raise ProfileError(f"{origin}: block '{section[-1]}.begin' is never closed")
    if not points:
        raise ProfileError(f"{origin}: no points (expected a point.begin .. point.end block)")

    def number_of(table: dict[str, str], key: str, default: float) -> float:
        if key not in table:
            return default
        try:
            return float(table[key])
        except ValueError:
            raise ProfileError(f"{origin}: {key} is not a number: {table[key]!r}") from None

    def flag(key: str) -> bool:
        value = number_of(spline, key, 0.0)
        if value not in (0.0, 1.0):
            raise ProfileError(f"{origin}: {key} = {value:g} is not supported (use 0 or 1)")
        return value == 1.0

    if "type" in header:
        kind_code = number_of(header, "type", -1.0)
        if kind_code not in (0.0, 1.0):
            raise ProfileError(f"{origin}: header type must be 0 (rail) or 1 (wheel)")
        kind = "wheel" if kind_code == 1.0 else "rail"
    elif suffix in (".prw", ".prr"):
        kind = "wheel" if suffix == ".prw" else "rail"
    else:
        raise ProfileError(f"{origin}: no header type and no .prw/.prr extension: wheel or rail?")

    yz = np.array(points, dtype=np.float64)
    dist_min = number_of(spline, "point.dist.min", 0.0)
    if dist_min > 0.0:  # 1: drop points closer than point.dist.min to the last kept one
        keep = [0]
        for i in range(1, yz.shape[0]):
            if math.dist(yz[i], yz[keep[-1]]) >= dist_min:
                keep.append(i)
        yz = yz[keep]
    yz[:, 0] += number_of(spline, "shift.y", 0.0)  # 2
    yz[:, 1] += number_of(spline, "shift.z", 0.0)  # 3
    angle = number_of(spline, "rotate", 0.0) / number_of(spline, "units.ang.f", 1.0)  # 4
    if angle != 0.0:
        c, s = math.cos(angle), math.sin(angle)
        yz = np.column_stack((c * yz[:, 0] - s * yz[:, 1], s * yz[:, 0] + c * yz[:, 1]))
    y_min, y_max = number_of(spline, "bound.y.min", 1.0), number_of(spline, "bound.y.max", 0.0)
    if y_min < y_max:  # 5: a min above the max means "no bound"
        yz = yz[(yz[:, 0] >= y_min) & (yz[:, 0] <= y_max)]
    z_min, z_max = number_of(spline, "bound.z.min", 1.0), number_of(spline, "bound.z.max", 0.0)
    if z_min < z_max:  # 6: clipping, as CONTACT does
        yz[:, 1] = np.clip(yz[:, 1], z_min, z_max)
    if flag("mirror.y"):  # 7
        yz[:, 0] = -yz[:, 0]
    if flag("mirror.z"):  # 8
        yz[:, 1] = -yz[:, 1]
    factor = number_of(spline, "units.len.f", 1.0)
    if not factor > 0.0:
        raise ProfileError(f"{origin}: units.len.f must be positive, got {factor:g}")
    yz = yz / factor  # file length units per metre
    if flag("inversion"):  # 9
        yz = yz[::-1]
    if yz.shape[0] < MIN_POINTS:
        raise ProfileError(f"{origin}: {yz.shape[0]} points, need at least {MIN_POINTS}")

    applied = [k for k in ("mirror.y", "mirror.z", "inversion") if flag(k)]
    return kind, yz, applied


def _rail_from_points(name: str, lateral, height, source: str) -> Profile:
    """A rail profile with its top of rail moved to height 0."""
    lateral = np.asarray(lateral, dtype=np.float64)
    height = np.asarray(height, dtype=np.float64)
    order_ok = lateral.size < 2 or lateral[-1] >= lateral[0]
    lat_sorted = lateral if order_ok else lateral[::-1]
    hgt_sorted = height if order_ok else height[::-1]
    top = _top_height(lat_sorted, hgt_sorted) if lateral.size >= 3 else float(np.max(height))
    return _make_profile(name, "rail", lateral, height - top, source)


def read_text_profile(
    path: str | os.PathLike,
    kind: str,
    *,
    unit: str | float = "mm",
    z_direction: str = "up",
    y_direction: str = "outward",
    name: str | None = None,
) -> Profile:
    """Read a plain two-column profile (``y z`` per line) into a :class:`Profile`.

    Lines starting with ``#``, ``!`` or ``%`` and text after those characters are comments;
    non-numeric lines before the first point are a header; columns may be separated by blanks,
    commas or semicolons. ``unit``: "mm", "m" or the number of file units per metre.
    ``z_direction``: "up" if z grows towards the wheel's flange tip (radius increase) or upwards on
    a rail, "down" for the opposite. ``y_direction``: "outward" if y grows towards the field side
    (away from the track centre; the wheel's flange at negative y), "inward" for the opposite.
    A wheel is used as it is (y = 0 must be the tape circle); a rail's top is moved to height 0.
    """
    if kind not in ("wheel", "rail"):
        raise ProfileError(f"kind must be 'wheel' or 'rail', got {kind!r}")
    factor = {"mm": 1000.0, "m": 1.0}.get(unit, unit) if isinstance(unit, str) else float(unit)
    if isinstance(factor, str) or not factor > 0.0:
        raise ProfileError(f"unit must be 'mm', 'm' or a positive number of units per m: {unit}")
    if z_direction not in ("up", "down") or y_direction not in ("outward", "inward"):
        raise ProfileError("z_direction must be 'up'/'down' and y_direction 'outward'/'inward'")
    lines = _read_lines(path)
    points: list[tuple[float, float]] = []
    for number, raw in enumerate(lines, start=1):
        text = re.split(r"[#!%]", raw, maxsplit=1)[0].strip()
        if not text:
            continue
        try:
            values = _parse_numbers(text)
        except ValueError:
            values = None
        if values is None or len(values) != 2:
            if not points and values is None:
                continue  # header line before the data
            raise ProfileError(f"{path}:{number}: expected two numbers 'y z', got {raw.strip()!r}")
        points.append((values[0], values[1]))
    if len(points) < MIN_POINTS:
        raise ProfileError(f"{path}: {len(points)} points, need at least {MIN_POINTS}")
    yz = np.array(points) / factor
    lateral = yz[:, 0] if y_direction == "outward" else -yz[:, 0]
    height = yz[:, 1] if z_direction == "up" else -yz[:, 1]
    name = name or Path(path).stem
    source = f"text file {path} (unit {unit}, z {z_direction}, y {y_direction})"
    if kind == "wheel":
        return _make_profile(name, kind, lateral, height, source)
    return _rail_from_points(name, lateral, height, source)


def _read_file(spec: str | os.PathLike, kind: str) -> Profile:
    path = Path(spec)
    if path.suffix.lower() in (".prw", ".prr"):
        profile = read_simpack_profile(path)
    else:
        profile = read_text_profile(path, kind)
    if profile.kind != kind:
        raise ProfileError(f"{path} is a {profile.kind} profile, a {kind} profile was asked for")
    return profile
