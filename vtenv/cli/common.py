"""What every ``vtenv`` command module shares: the parser class with one-line errors, the
argument types (their messages name what was expected; argparse adds the option name), and
the output-directory check."""

from __future__ import annotations

import argparse
import math

from vtenv.analysis.records import PROG, check_out
from vtenv.errors import InputError


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``vtenv contact: error: ...``) and exit code 2."""

    def error(self, message: str):  # noqa: D102 (argparse API)
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def number_in(text: str, low: float, high: float, what: str) -> float:
    """``text`` as a float in (``low``, ``high``]; else argparse's type error naming ``what``."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and low < value <= high):
        raise argparse.ArgumentTypeError(f"{text!r}: expected {what}")
    return value


def positive_seconds(text: str) -> float:
    """A positive duration in s (at most 10^6)."""
    return number_in(text, 0.0, 1.0e6, "a positive duration in s (e.g. 2.5)")


def speed_kmh(text: str) -> float:
    from vtenv.config.scenario import MAX_SPEED_KMH

    return number_in(text, 0.0, MAX_SPEED_KMH, f"a speed in km/h, 0 < v <= {MAX_SPEED_KMH:g}")


__all__ = [
    "PROG",
    "InputError",
    "Parser",
    "check_out",
    "number_in",
    "positive_seconds",
    "speed_kmh",
]
