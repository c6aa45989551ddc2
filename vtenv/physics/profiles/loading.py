"""Profiles by name or file: :func:`load_wheel` and :func:`load_rail` (the specs of
``vtenv contact --wheel/--rail`` and of the vehicle YAML)."""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

from vtenv.physics.profiles.rails import (
    UPRIGHT_TOLERANCE,
    InclinedSectionError,
    _inclination_text,
    chn60_rail,
    crowned_rail,
    incline_rail,
    parse_inclination,
    section_inclination,
    uic60_rail,
)
from vtenv.physics.profiles.readers import _read_file
from vtenv.physics.profiles.section import BUILTIN_RAILS, BUILTIN_WHEELS, Profile, ProfileError
from vtenv.physics.profiles.wheels import conical_wheel, lma_wheel, s1002_wheel

# ------------------------------------------------------------------------------------------------
# Loading by name or file
# ------------------------------------------------------------------------------------------------


def _ratio(text: str, what: str, spec: str) -> float:
    """A number written as 0.05, 1/20 or 1:20."""
    match = re.fullmatch(r"\s*([-+0-9.eE]+)\s*(?:[/:]\s*([-+0-9.eE]+))?\s*", text)
    try:
        if not match:
            raise ValueError
        value = float(match.group(1))
        if match.group(2) is not None:
            value /= float(match.group(2))
    except (ValueError, ZeroDivisionError):
        raise ProfileError(f"{spec!r}: cannot read the {what} {text!r}") from None
    return value


def _looks_like_path(spec: str | os.PathLike) -> bool:
    text = os.fspath(spec)
    return isinstance(spec, os.PathLike) or os.sep in text or "." in Path(text).name[1:]


def load_wheel(spec: str | os.PathLike) -> Profile:
    """A wheel profile by built-in name (S1002, LMA, cone:<slope>) or file path (.prw or text).

    ``cone:0.05``, ``cone:1/20`` and ``cone:1:20`` are the same 1:20 cone.
    """
    text = os.fspath(spec).strip()
    key = text.lower()
    if not isinstance(spec, os.PathLike):
        if key == "s1002":
            return s1002_wheel()
        if key == "lma":
            return lma_wheel()
        if key.startswith("cone:"):
            slope = _ratio(text[5:], "cone slope", text)
            if slope < 0.0:
                raise ProfileError(f"{text!r}: the cone slope must not be negative")
            return conical_wheel(slope)
    if Path(text).is_file():
        return _read_file(text, "wheel")
    if _looks_like_path(spec):
        raise FileNotFoundError(f"wheel profile file not found: {text}")
    raise ProfileError(
        f"unknown wheel profile {text!r}: not a file and not a built-in; "
        f"built-ins are {', '.join(BUILTIN_WHEELS)}"
    )


def load_rail(spec: str | os.PathLike, inclination: str | float) -> Profile:
    """A rail profile by built-in name (UIC60, CHN60, crowned:<radius>) or file path, inclined.

    ``inclination``: see :func:`parse_inclination` (e.g. "1/40"). UIC60 is rotated from its
    upright section (:func:`uic60_upright`); a file is an upright section to be inclined, or one
    already inclined (like the benchmark's MBench_UIC60_v3.prr, at 1:40) to be taken as it is
    with inclination 0: an inclined file with a non-zero inclination raises
    :class:`InclinedSectionError` (:func:`section_inclination` tells them apart), since
    inclining it again would mount it at the sum of both.
    """
    angle = parse_inclination(inclination)
    text = os.fspath(spec).strip()
    key = text.lower()
    if not isinstance(spec, os.PathLike):
        if key == "uic60":
            return uic60_rail(math.tan(angle))
        if key == "chn60":
            return chn60_rail(math.tan(angle))
        if key.startswith("crowned:"):
            radius = _ratio(text[8:], "crown radius", text)
            return crowned_rail(radius, math.tan(angle))
    if Path(text).is_file():
        profile = _read_file(text, "rail")
        if not angle:
            return profile
        own = section_inclination(profile)
        if abs(own) >= UPRIGHT_TOLERANCE:
            raise InclinedSectionError(
                f"rail profile file {text} is already inclined {_inclination_text(own)} (its "
                f"head is symmetric about an axis tilted {own:.4f} rad); inclining it "
                f"{_inclination_text(angle)} again would mount it at "
                f"{_inclination_text(own + angle)}: expected inclination 0 to take the file as "
                "it is, or an upright section",
                own,
            )
        return incline_rail(profile, angle)
    if _looks_like_path(spec):
        raise FileNotFoundError(f"rail profile file not found: {text}")
    raise ProfileError(
        f"unknown rail profile {text!r}: not a file and not a built-in; "
        f"built-ins are {', '.join(BUILTIN_RAILS)}"
    )
