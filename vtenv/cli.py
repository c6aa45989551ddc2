"""The ``vtenv`` command: ``contact``, ``demo``, ``bench``, ``simulate``, ``critical-speed``.

Every subcommand is a function of its parsed arguments returning an exit code; :func:`main` maps
bad input to exit code 2 with a one-line message (the argument, its value and what was expected)
and never lets argparse or a traceback end the process on bad input.

``vtenv contact`` validates and computes everything before it creates a single file, so a run
that fails leaves its output directory untouched. Its outputs (``geometry.csv``,
``conicity.csv``, ``summary.json``, three PNGs) are described in :data:`GEOMETRY_COLUMNS` and in
the ``summary.json`` it writes, together with the vtenv version and the exact command line.

``vtenv simulate`` validates the scenario completely before it runs (exit code 2, nothing
written), writes its files only after a successful run, and on a run that derails or diverges
exits with code 3 writing only ``run.json`` (status "derailed" or "diverged" and the message).
``vtenv critical-speed`` is a thin front end to
:func:`vtenv.analysis.critical_speed.critical_speed`.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import json
import math
import os
import shlex
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from vtenv import __version__

PROG = "vtenv"

#: geometry.csv: column name -> meaning (units in the name; y to the left, +Y).
GEOMETRY_COLUMNS = {
    "y_mm": "wheelset lateral shift, positive to the left (mm)",
    "delta_r_mm": "rolling radius difference r_left - r_right (mm)",
    "rolling_radius_left_mm": "rolling radius of the left wheel at its contact point (mm)",
    "rolling_radius_right_mm": "rolling radius of the right wheel at its contact point (mm)",
    "contact_angle_left_rad": "left contact angle, positive leaning to the track centre (rad)",
    "contact_angle_right_rad": "right contact angle, positive leaning to the track centre (rad)",
    "tan_contact_angle_difference": "tan(gamma_left) - tan(gamma_right) (-)",
    "contact_angle_parameter": "epsilon = b (tan gamma_L - tan gamma_R) / (2 y) (-), empty at y=0",
    "roll_angle_parameter": "sigma = b phi / y (-), empty at y = 0",
    "roll_rad": "wheelset roll, positive lifting the left wheel (rad)",
    "vertical_mm": "wheelset centre rise from the centred position (mm)",
    "wheel_contact_left_mm": "left contact point on the wheel profile from the tape circle, "
    "positive to the field side, flange negative (mm)",
    "wheel_contact_right_mm": "right contact point on the wheel profile (as left, mirrored) (mm)",
    "rail_contact_left_mm": "left contact point on the rail profile from its origin (rail head "
    "centre line), positive to the field side, gauge side negative (mm)",
    "rail_contact_right_mm": "right contact point on the rail profile (as left, mirrored) (mm)",
    "two_point_left": "1 when the left wheel touches at tread and flange at once",
    "two_point_right": "1 when the right wheel touches at tread and flange at once",
}

CONICITY_COLUMNS = {
    "amplitude_mm": "amplitude A of the sinusoidal wheelset motion (mm)",
    "equivalent_conicity": "lambda_e(A), harmonic linearisation of delta r (EN 15302) (-)",
}

#: Contact angle (rad) above which a contact counts as flange contact (demo table, summary).
FLANGE_CONTACT_ANGLE = math.radians(45.0)

#: A wheel climbs its flange once its contact angle comes within this of the flange's steepest
#: angle (rad): past the steepest point every further shift lifts the wheelset along the flank.
CLIMB_ANGLE_TOLERANCE = math.radians(1.0)

AMPLITUDE_STEP_MM = 0.5
MAX_RANGE_MM = 30.0
MAX_TABLE_POINTS = 12001

_WHEEL_HINT = (
    "a wheel profile file (.prw or two-column text) or a built-in: S1002, LMA, cone:<slope>"
)
_RAIL_HINT = (
    "a rail profile file (.prr or two-column text) or a built-in: UIC60, CHN60, crowned:<radius m>"
)


class InputError(Exception):
    """Bad user input: exit code 2 with ``argument OPTION VALUE: what was expected``."""

    def __init__(self, option: str, value: object, expected: str):
        super().__init__(f"argument {option} {str(value)!r}: {expected}")


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``vtenv contact: error: ...``) and exit code 2."""

    def error(self, message: str):  # noqa: D102 (argparse API)
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


# ------------------------------------------------------------------------------------------------
# Argument types (their messages name what was expected; argparse adds the option name)
# ------------------------------------------------------------------------------------------------


def _number(text: str, low: float, high: float, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and low < value <= high):
        raise argparse.ArgumentTypeError(f"{text!r}: expected {what}")
    return value


def _gauge(text: str) -> float:
    return _number(text, 0.5, 2.0, "the track gauge in m, between 0.5 and 2 (e.g. 1.435)")


def _back_to_back(text: str) -> float:
    return _number(text, 0.4, 2.0, "the wheel back-to-back distance in m (e.g. 1.360)")


def _radius(text: str) -> float:
    return _number(
        text, 0.1, 1.5, "the nominal rolling radius in m, between 0.1 and 1.5 (e.g. 0.46)"
    )


def _range_mm(text: str) -> float:
    return _number(
        text,
        AMPLITUDE_STEP_MM - 1e-9,
        MAX_RANGE_MM,
        f"a lateral range in mm, 0.5 to {MAX_RANGE_MM:g}",
    )


def _step_mm(text: str) -> float:
    return _number(text, 0.0, 5.0, "a lateral step in mm, positive and at most 5 (e.g. 0.1)")


# ------------------------------------------------------------------------------------------------
# The contact pre-processor
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ContactJob:
    """One ``vtenv contact`` run's inputs (SI units except the table's range and step in mm)."""

    wheel: str
    rail: str
    inclination: str = "1/40"
    gauge: float = 1.435
    back_to_back: float = 1.360
    radius: float = 0.46
    roll: str = "free"
    range_mm: float = 10.0
    step_mm: float = 0.1

    def command(self, out: str | os.PathLike) -> list[str]:
        """The ``vtenv contact`` command line that runs this job into ``out``."""
        return [
            PROG, "contact", "--wheel", self.wheel, "--rail", self.rail,
            "--inclination", self.inclination, "--gauge", f"{self.gauge:g}",
            "--back-to-back", f"{self.back_to_back:g}", "--radius", f"{self.radius:g}",
            "--roll", self.roll, "--range-mm", f"{self.range_mm:g}",
            "--step-mm", f"{self.step_mm:g}", "--out", os.fspath(out),
        ]  # fmt: skip


@dataclass(frozen=True)
class ContactResult:
    """Everything ``vtenv contact`` reports, computed before any file is written."""

    job: ContactJob
    inclination_rad: float
    wheel_profile: object  # vtenv.physics.profiles.Profile
    rail_profile: object
    pair: object  # vtenv.physics.contact.pair.WheelRailPair
    table: object  # vtenv.physics.contact.characteristics.GeometryTable
    amplitudes: np.ndarray  # m
    conicity: np.ndarray
    flange_climb: float | None  # m, |y| from which the wheelset climbs a flange
    flange_onset: float | None  # m, first |y| with a contact angle above 45 deg
    jumps: list = field(default_factory=list)  # (side, y m, jump m)

    def conicity_at(self, amplitude: float) -> float | None:
        """lambda_e at ``amplitude`` (m), None if that amplitude is not in the table."""
        from vtenv.physics.contact.characteristics import equivalent_conicity

        if not self.amplitude_allowed(amplitude):
            return None
        return float(equivalent_conicity(self.table, np.array([amplitude]))[0])

    def amplitude_allowed(self, amplitude: float) -> bool:
        y_max = float(np.max(np.abs(self.table.lateral)))
        climb = math.inf if self.flange_climb is None else self.flange_climb
        return 0.0 < amplitude <= y_max + 1e-12 and amplitude < climb - 1e-12


def flange_climb_shift(pair, table) -> float | None:
    """Smallest |y| (m) at which a wheel's contact reaches the steepest part of its flange.

    From there on the rigid wheelset can only move further by rising along the flank (flange
    climbing), so equivalent-conicity amplitudes must stay below it. None for a wheel without a
    flange steeper than 45 deg (a plain cone) or when the table never gets there.
    """
    lateral = pair.wheel.lateral
    angle = np.arctan(-pair.wheel.slope)
    flange = lateral < 0.0
    if not flange.any() or angle[flange].max() < FLANGE_CONTACT_ANGLE:
        return None
    limit = angle[flange].max() - CLIMB_ANGLE_TOLERANCE
    y = table.lateral
    climbing = ((y > 0) & (table.contact_angle_left >= limit)) | (
        (y < 0) & (table.contact_angle_right >= limit)
    )
    return float(np.min(np.abs(y[climbing]))) if climbing.any() else None


def flange_contact_onset(table) -> float | None:
    """First |y| (m) at which either contact angle exceeds 45 deg, None if it never does."""
    flange = (table.contact_angle_left > FLANGE_CONTACT_ANGLE) | (
        table.contact_angle_right > FLANGE_CONTACT_ANGLE
    )
    return float(np.min(np.abs(table.lateral[flange]))) if flange.any() else None


def _with_hint(exc: Exception, hint: str) -> str:
    """The error's message ending in what was expected (``hint``) unless it says so already."""
    message = str(exc).split("; built-ins are")[0].split(": use e.g.")[0]
    return message if "expected" in message else f"{message}; expected {hint}"


def compute_contact(job: ContactJob) -> ContactResult:
    """Validate ``job`` and compute its tables (raises :class:`InputError` on bad input)."""
    from vtenv.physics import profiles as P
    from vtenv.physics.contact.characteristics import equivalent_conicity, geometry_table
    from vtenv.physics.contact.pair import mount

    if job.roll not in ("free", "zero"):
        raise InputError("--roll", job.roll, "expected 'free' or 'zero'")
    for option, value, low, high in (
        ("--gauge", job.gauge, 0.5, 2.0),
        ("--back-to-back", job.back_to_back, 0.4, 2.0),
        ("--radius", job.radius, 0.1, 1.5),
        ("--range-mm", job.range_mm, AMPLITUDE_STEP_MM - 1e-9, MAX_RANGE_MM),
        ("--step-mm", job.step_mm, 0.0, 5.0),
    ):
        if not (math.isfinite(value) and low < value <= high):
            raise InputError(option, value, f"expected a number in ({low:g}, {high:g}]")
    if job.back_to_back >= job.gauge:
        raise InputError(
            "--back-to-back", job.back_to_back, f"expected less than the gauge {job.gauge:g} m"
        )
    n = int(math.floor(job.range_mm / job.step_mm + 1e-9))
    if n < 2:
        raise InputError(
            "--step-mm", job.step_mm, f"expected at most half of --range-mm {job.range_mm:g}"
        )
    if 2 * n + 1 > MAX_TABLE_POINTS:
        raise InputError(
            "--step-mm",
            job.step_mm,
            f"expected a step giving at most {MAX_TABLE_POINTS} points over +-{job.range_mm:g} mm",
        )
    try:
        inclination_rad = P.parse_inclination(job.inclination)
    except (P.ProfileError, ValueError) as exc:
        hint = "a rail inclination (tangent) like 1/40, 1:20, 0.025 or 0, at most 1:5"
        raise InputError("--inclination", job.inclination, _with_hint(exc, hint)) from None
    try:
        wheel_profile = P.load_wheel(job.wheel)
    except (P.ProfileError, OSError, ValueError) as exc:
        raise InputError("--wheel", job.wheel, _with_hint(exc, _WHEEL_HINT)) from None
    try:
        rail_profile = P.load_rail(job.rail, job.inclination)
    except P.InclinedSectionError as exc:
        raise InputError(
            "--inclination",
            job.inclination,
            f"--rail {job.rail} is a section already inclined "
            f"{_inclination_text(exc.inclination)} (its head is symmetric about an axis tilted "
            f"{exc.inclination:.4f} rad), so it would be mounted at "
            f"{_inclination_text(exc.inclination + inclination_rad)}; expected --inclination 0 "
            "to take the file as it is, or an upright section",
        ) from None
    except (P.ProfileError, OSError, ValueError) as exc:
        raise InputError("--rail", job.rail, _with_hint(exc, _RAIL_HINT)) from None
    if Path(job.rail).is_file():  # the section's own inclination is part of the mounted one
        own = P.section_inclination(P.load_rail(job.rail, 0))
        inclination_rad += own if abs(own) >= P.UPRIGHT_TOLERANCE else 0.0
    try:
        pair = mount(
            wheel_profile,
            rail_profile,
            gauge=job.gauge,
            back_to_back=job.back_to_back,
            nominal_radius=job.radius,
        )
    except (P.ProfileError, ValueError) as exc:
        raise InputError(
            "--gauge/--back-to-back", f"{job.gauge:g}/{job.back_to_back:g}", str(exc)
        ) from None

    step = job.step_mm * 1e-3
    lateral = np.arange(-n, n + 1) * step
    try:
        table = geometry_table(pair, lateral, roll=job.roll)
    except RuntimeError as exc:
        raise InputError(
            "--gauge/--back-to-back/--range-mm",
            f"{job.gauge:g}/{job.back_to_back:g}/{job.range_mm:g}",
            f"{exc}: the wheelset does not stay on the rails over the range; expected a gauge "
            "and back-to-back distance that fit the profiles, or a smaller range",
        ) from None
    result = ContactResult(
        job=job,
        inclination_rad=inclination_rad,
        wheel_profile=wheel_profile,
        rail_profile=rail_profile,
        pair=pair,
        table=table,
        amplitudes=np.zeros(0),
        conicity=np.zeros(0),
        flange_climb=flange_climb_shift(pair, table),
        flange_onset=flange_contact_onset(table),
        jumps=table.jumps(),
    )
    count = int(math.floor(n * job.step_mm / AMPLITUDE_STEP_MM + 1e-9))
    candidates = np.arange(1, count + 1) * AMPLITUDE_STEP_MM * 1e-3
    amplitudes = np.array([a for a in candidates if result.amplitude_allowed(a)])
    conicity = equivalent_conicity(table, amplitudes) if amplitudes.size else np.zeros(0)
    object.__setattr__(result, "amplitudes", amplitudes)
    object.__setattr__(result, "conicity", conicity)
    return result


def _json_value(value):
    if isinstance(value, dict):
        return {k: _json_value(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_value(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _mm(value: float | None, digits: int = 4) -> float | None:
    return None if value is None else round(float(value) * 1e3, digits)


def _geometry_csv(table) -> bytes:
    t = table
    columns = {
        "y_mm": t.lateral * 1e3,
        "delta_r_mm": t.rolling_radius_difference * 1e3,
        "rolling_radius_left_mm": t.rolling_radius_left * 1e3,
        "rolling_radius_right_mm": t.rolling_radius_right * 1e3,
        "contact_angle_left_rad": t.contact_angle_left,
        "contact_angle_right_rad": t.contact_angle_right,
        "tan_contact_angle_difference": t.tan_contact_angle_difference,
        "contact_angle_parameter": t.contact_angle_parameter,
        "roll_angle_parameter": t.roll_angle_parameter,
        "roll_rad": t.roll,
        "vertical_mm": t.vertical * 1e3,
        "wheel_contact_left_mm": t.wheel_contact_lateral_left * 1e3,
        "wheel_contact_right_mm": t.wheel_contact_lateral_right * 1e3,
        "rail_contact_left_mm": t.rail_contact_lateral_left * 1e3,
        "rail_contact_right_mm": t.rail_contact_lateral_right * 1e3,
        "two_point_left": t.two_point_left.astype(int),
        "two_point_right": t.two_point_right.astype(int),
    }
    assert list(columns) == list(GEOMETRY_COLUMNS)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for i in range(t.lateral.size):
        row = []
        for name, values in columns.items():
            v = values[i]
            if name.startswith("two_point"):
                row.append(str(int(v)))
            elif name == "y_mm":
                row.append(f"{v + 0.0:.8g}")
            elif math.isfinite(v):
                row.append(f"{v:.10g}")
            else:
                row.append("")
        writer.writerow(row)
    return buffer.getvalue().encode()


def _conicity_csv(result: ContactResult) -> bytes:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CONICITY_COLUMNS)
    for amplitude, value in zip(result.amplitudes, result.conicity, strict=True):
        writer.writerow([f"{amplitude * 1e3:g}", f"{value:.8g}"])
    return buffer.getvalue().encode()


def _inclination_text(inclination_rad: float) -> str:
    tangent = math.tan(inclination_rad)
    return "upright" if tangent == 0 else f"1:{1 / tangent:.3g}"


def _pair_label(job: ContactJob, inclination_rad: float) -> str:
    """The pair with the inclination it is mounted at (a rail file's own included)."""
    return f"{job.wheel} on {job.rail} {_inclination_text(inclination_rad)}"


def contact_summary(result: ContactResult, command: list[str], extra: dict | None = None) -> dict:
    """The ``summary.json`` content of a contact run."""
    job, table = result.job, result.table
    y = table.lateral
    climb, onset = result.flange_climb, result.flange_onset
    summary = {
        "vtenv_version": __version__,
        "command": shlex.join(command),
        "created_utc": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "wheel": job.wheel,
        "wheel_source": getattr(result.wheel_profile, "source", ""),
        "rail": job.rail,
        "rail_source": getattr(result.rail_profile, "source", ""),
        "inclination": job.inclination,
        "inclination_rad": result.inclination_rad,  # as mounted: a rail file's own included
        "gauge_m": job.gauge,
        "back_to_back_m": job.back_to_back,
        "radius_m": job.radius,
        "roll": job.roll,
        "lateral_range_mm": round(float(np.max(y)) * 1e3, 6),
        "lateral_step_mm": job.step_mm,
        "equivalent_conicity_3mm": result.conicity_at(3e-3),
        "half_contact_distance_b_m": table.half_contact_distance,
        "contact_point_jumps": [
            {"side": side, "y_mm": _mm(at), "jump_mm": _mm(jump)} for side, at, jump in result.jumps
        ],
        "two_point_contact_y_mm": {
            "left": [_mm(v) for v in y[table.two_point_left]],
            "right": [_mm(v) for v in y[table.two_point_right]],
        },
        "flange_contact_onset_mm": _mm(onset),
        "flange_climb_mm": _mm(climb),
        "conicity_amplitudes_mm": [_mm(a) for a in result.amplitudes],
        "notes": (
            "y positive to the left; flange contact onset: first |y| with a contact angle above "
            "45 deg; flange climb: first |y| with the contact at the flange's steepest angle "
            "(within 1 deg), conicity amplitudes stop below it; jump_mm is the step of the "
            "contact point on the wheel profile (negative towards the flange)"
        ),
        "geometry_columns": GEOMETRY_COLUMNS,
        "conicity_columns": CONICITY_COLUMNS,
        "files": [
            "geometry.csv",
            "conicity.csv",
            "summary.json",
            "geometry.png",
            "conicity.png",
            "contact_points.png",
        ],
    }
    if extra:
        summary.update(extra)
    return _json_value(summary)


# ------------------------------------------------------------------------------------------------
# Figures
# ------------------------------------------------------------------------------------------------


def _broken(x: np.ndarray, values: np.ndarray, breaks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Insert NaN after the indices ``breaks`` so a line is not drawn across a jump."""
    if breaks.size == 0:
        return x, values
    return np.insert(x, breaks + 1, np.nan), np.insert(values, breaks + 1, np.nan)


def _jump_indices(points: np.ndarray) -> np.ndarray:
    from vtenv.physics.contact.characteristics import JUMP_THRESHOLD

    return np.nonzero(np.abs(np.diff(points)) > JUMP_THRESHOLD)[0]


def _mark_flange(ax, result: ContactResult) -> None:
    """Shade the shifts beyond the flange-climb limit."""
    if result.flange_climb is None:
        return
    limit = result.flange_climb * 1e3
    edge = float(np.max(np.abs(result.table.lateral))) * 1e3
    if limit >= edge:
        return
    for lo, hi in ((limit, edge), (-edge, -limit)):
        ax.axvspan(lo, hi, color="0.85", alpha=0.6, lw=0, zorder=0)


def _geometry_png(result: ContactResult, title: str) -> bytes:
    from vtenv import plotting

    t = result.table
    y = t.lateral * 1e3
    jl = _jump_indices(t.wheel_contact_lateral_left)
    jr = _jump_indices(t.wheel_contact_lateral_right)
    both = np.union1d(jl, jr)
    with plotting.figure(2, 2, width=10.0, height=7.0, sharex=True, title=title) as (fig, axes):
        ax = axes[0, 0]
        ax.plot(*_broken(y, t.rolling_radius_difference * 1e3, both), color="k")
        ax.set_ylabel(r"$\Delta r = r_L - r_R$ [mm]")
        ax.set_title("rolling radius difference")
        ax = axes[0, 1]
        for name, angle, breaks, colour in (
            ("left", t.contact_angle_left, jl, plotting.LEFT_COLOUR),
            ("right", t.contact_angle_right, jr, plotting.RIGHT_COLOUR),
        ):
            ax.plot(*_broken(y, np.degrees(angle), breaks), color=colour, label=f"{name} wheel")
        ax.axhline(45.0, color="0.4", lw=0.8, ls=":", label="45 deg (flange contact)")
        ax.set_ylabel(r"contact angle $\gamma$ [deg]")
        ax.set_title("contact angle (positive leaning to the track centre)")
        ax.legend(loc="upper center")
        for ax, points, what, ylabel in (
            (
                axes[1, 0],
                (t.wheel_contact_lateral_left, t.wheel_contact_lateral_right),
                "contact point on the wheel",
                "from tape circle [mm]\n(+ field side, - flange)",
            ),
            (
                axes[1, 1],
                (t.rail_contact_lateral_left, t.rail_contact_lateral_right),
                "contact point on the rail",
                "from rail profile origin [mm]\n(+ field side, - gauge side)",
            ),
        ):
            for name, values, breaks, colour in (
                ("left", points[0], jl, plotting.LEFT_COLOUR),
                ("right", points[1], jr, plotting.RIGHT_COLOUR),
            ):
                ax.plot(*_broken(y, values * 1e3, breaks), color=colour, label=f"{name} wheel")
            ax.set_title(what)
            ax.set_ylabel(ylabel)
            ax.set_xlabel("wheelset lateral shift y [mm] (+ to the left)")
            ax.legend(loc="best")
        for ax in axes.flat:
            _mark_flange(ax, result)
        if result.flange_climb is not None and result.flange_climb < np.max(np.abs(t.lateral)):
            axes[0, 0].text(
                0.99,
                0.02,
                "grey: flange climbing",
                transform=axes[0, 0].transAxes,
                ha="right",
                va="bottom",
                fontsize=7,
                color="0.35",
            )
        return plotting.png_bytes(fig)


def _conicity_png(result: ContactResult, title: str) -> bytes:
    from vtenv import plotting

    with plotting.figure(1, 1, width=6.5, height=4.2, title=title) as (fig, ax):
        if result.amplitudes.size:
            ax.plot(result.amplitudes * 1e3, result.conicity, "o-", color="k", ms=3.5)
            at3 = result.conicity_at(3e-3)
            if at3 is not None:
                ax.plot(
                    [3.0],
                    [at3],
                    "o",
                    color="tab:orange",
                    ms=7,
                    zorder=3,
                    label=rf"$\lambda_e$(3 mm) = {at3:.3f}",
                )
                ax.legend(loc="best")
        else:
            ax.text(
                0.5, 0.5, "no amplitude below flange contact", ha="center", transform=ax.transAxes
            )
        ax.set_xlabel("amplitude of wheelset lateral motion A [mm]")
        ax.set_ylabel(r"equivalent conicity $\lambda_e$ [-]")
        ax.set_xlim(0.0, None)
        ax.set_ylim(0.0, None)
        note = f"roll {result.job.roll}; EN 15302 harmonic linearisation of $\\Delta r$"
        if result.flange_climb is not None:
            note += (
                f"\namplitudes stop below flange climb at |y| = {result.flange_climb * 1e3:.1f} mm"
            )
        ax.text(
            0.99,
            0.02,
            note,
            transform=ax.transAxes,
            ha="right",
            va="bottom",
            fontsize=7,
            color="0.35",
        )
        return plotting.png_bytes(fig)


def _contact_points_png(result: ContactResult, title: str) -> bytes:
    """Wheel and rail sections of the centred wheelset in the track frame, with contact points."""
    from vtenv import plotting

    pair, t = result.pair, result.table
    wheel, rail = result.wheel_profile, result.rail_profile
    y = t.lateral
    i0 = int(np.argmin(np.abs(y)))

    def wheel_height(u):
        return np.interp(u, pair.wheel.lateral, pair.wheel.height)

    def rail_height(v):
        return np.interp(v, pair.rail.lateral, pair.rail.height)

    # Wheel drawn so that the centred wheelset just touches at its contact point.
    z0 = float(
        rail_height(t.rail_contact_lateral_left[i0])
        + wheel_height(t.wheel_contact_lateral_left[i0])
    )
    edge = float(np.max(np.abs(y)))
    reach = [v for v in (result.flange_onset, result.flange_climb) if v is not None]
    largest = min([*reach, edge])
    middle = 3e-3 if 3e-3 < 0.75 * largest else 0.5 * largest
    wanted = (-largest, -middle, 0.0, middle, largest)
    shifts = sorted({int(np.argmin(np.abs(y - s))) for s in wanted}, key=lambda i: y[i])
    colours = [_shift_colour(k, len(shifts)) for k in range(len(shifts))]
    with plotting.figure(1, 2, width=12.0, height=4.0, title=title) as (fig, axes):
        for ax, side, name in ((axes[0], 1.0, "left"), (axes[1], -1.0, "right")):
            wy = side * (pair.tape_lateral + wheel.lateral) * 1e3
            wz = (z0 - wheel.height) * 1e3
            ry = side * (pair.rail_origin_lateral + rail.lateral) * 1e3
            rz = rail.height * 1e3
            top = max(np.max(wz), 0.0) + 12.0
            bottom = min(np.min(rz), np.min(wz)) - 4.0
            ax.fill_between(wy, wz, top, color="0.88", lw=0)
            ax.plot(wy, wz, color="0.2", lw=1.2, label=f"wheel {result.job.wheel}")
            ax.fill_between(ry, rz, bottom, color="0.75", lw=0)
            ax.plot(ry, rz, color="0.0", lw=1.2, label=f"rail {result.job.rail}")
            tape = side * pair.tape_lateral * 1e3
            ax.plot([tape, tape], [z0 * 1e3 - 2.0, top], color="0.4", lw=0.8, ls="--")
            ax.annotate(
                "tape circle",
                (tape, top - 1.0),
                xytext=(4, 0),
                textcoords="offset points",
                fontsize=7,
                va="top",
                ha="left",
                color="0.3",
            )
            gauge_y = side * 0.5 * pair.gauge * 1e3
            ax.plot([gauge_y], [-14.0], "x", color="0.3", ms=6, label="gauge point (14 mm)")
            wheel_points = (
                t.wheel_contact_lateral_left if side > 0 else t.wheel_contact_lateral_right
            )
            rail_points = t.rail_contact_lateral_left if side > 0 else t.rail_contact_lateral_right
            for colour, i in zip(colours, shifts, strict=True):
                u, v = wheel_points[i], rail_points[i]
                ax.plot(
                    side * (pair.rail_origin_lateral + v) * 1e3,
                    rail_height(v) * 1e3,
                    "o",
                    color=colour,
                    ms=6,
                    mec="k",
                    mew=0.5,
                    zorder=4,
                )
                ax.plot(
                    side * (pair.tape_lateral + u) * 1e3,
                    (z0 - wheel_height(u)) * 1e3,
                    "^",
                    color=colour,
                    ms=6,
                    mec="k",
                    mew=0.5,
                    zorder=4,
                    label=f"y = {y[i] * 1e3:+.1f} mm",
                )
            ax.set_aspect("equal")
            ax.set_ylim(bottom, top)
            lo, hi = np.min(np.r_[wy, ry]), np.max(np.r_[wy, ry])
            ax.set_xlim(hi + 3.0, lo - 3.0)  # Y to the left: viewed in the direction of travel
            ax.set_xlabel("track lateral Y [mm] (+ to the left; viewed in the direction of travel)")
            ax.set_ylabel("height above top of rail Z [mm]")
            centre = "right" if side > 0 else "left"
            ax.set_title(f"{name} wheel and rail (track centre to the {centre})")
        handles, labels = axes[0].get_legend_handles_labels()
        from matplotlib.lines import Line2D

        handles += [
            Line2D([], [], ls="", marker="o", color="w", mec="k", label="on the rail"),
            Line2D(
                [], [], ls="", marker="^", color="w", mec="k", label="on the wheel (drawn centred)"
            ),
        ]
        fig.legend(
            handles=handles,
            loc="outside lower center",
            ncol=5,
            fontsize=7,
            title="contact points of the wheelset shifted by y",
            title_fontsize=8,
        )
        return plotting.png_bytes(fig)


def _shift_colour(k: int, n: int):
    from matplotlib import colormaps

    return colormaps["viridis"](0.1 + 0.8 * k / max(n - 1, 1))


def contact_files(result: ContactResult, command: list[str], extra: dict | None = None) -> dict:
    """File name -> content (bytes) of a contact run."""
    job = result.job
    label = _pair_label(job, result.inclination_rad)
    title = (
        f"{label}, gauge {job.gauge * 1e3:.0f} mm, back-to-back {job.back_to_back * 1e3:.0f} mm, "
        f"r0 {job.radius * 1e3:.0f} mm, roll {job.roll}"
    )
    summary = contact_summary(result, command, extra)
    return {
        "geometry.csv": _geometry_csv(result.table),
        "conicity.csv": _conicity_csv(result),
        "summary.json": (json.dumps(summary, indent=2) + "\n").encode(),
        "geometry.png": _geometry_png(result, title),
        "conicity.png": _conicity_png(result, title),
        "contact_points.png": _contact_points_png(result, title),
    }


def _check_out(out: str | os.PathLike, option: str = "--out") -> Path:
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise InputError(option, out, "expected a directory (it exists and is not one)")
    return path


def write_files(out: Path, files: dict[str, bytes]) -> None:
    """Write ``files`` into ``out`` (created if needed), each file replaced atomically."""
    out.mkdir(parents=True, exist_ok=True)
    umask = os.umask(0)
    os.umask(umask)
    for name, content in files.items():
        handle, temporary = tempfile.mkstemp(prefix=f".{name}.", dir=out)
        try:
            with os.fdopen(handle, "wb") as stream:
                stream.write(content)
            os.chmod(temporary, 0o666 & ~umask)  # as open() would create it, not mkstemp's 0600
            os.replace(temporary, out / name)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise


def run_contact(job: ContactJob, out: str | os.PathLike, command: list[str], extra=None):
    """Compute ``job`` and write its files into ``out``; returns the :class:`ContactResult`."""
    path = _check_out(out)
    result = compute_contact(job)
    files = contact_files(result, command, extra)
    write_files(path, files)
    return result


def _cmd_contact(args: argparse.Namespace, command: list[str]) -> int:
    job = ContactJob(
        wheel=args.wheel,
        rail=args.rail,
        inclination=args.inclination,
        gauge=args.gauge,
        back_to_back=args.back_to_back,
        radius=args.radius,
        roll=args.roll,
        range_mm=args.range_mm,
        step_mm=args.step_mm,
    )
    result = run_contact(job, args.out, command)
    at3 = result.conicity_at(3e-3)
    text = "-" if at3 is None else f"{at3:.4f}"
    print(
        f"{_pair_label(job, result.inclination_rad)}: lambda_e(3 mm) = {text}, "
        f"b = {result.table.half_contact_distance * 1e3:.1f} mm, "
        f"{len(result.jumps)} contact-point jumps; wrote {args.out}/"
    )
    return 0


# ------------------------------------------------------------------------------------------------
# The demo (each part a function; later issues add the vehicle and the RL comparison)
# ------------------------------------------------------------------------------------------------

#: (folder, label, job) of the demo's contact part.
DEMO_PAIRS = (
    ("s1002_uic60", "S1002 / UIC60 1:40", ContactJob("S1002", "UIC60", "1/40", 1.435, 1.360)),
    ("lma_uic60", "LMA / UIC60 1:40 (b2b 1353)", ContactJob("LMA", "UIC60", "1/40", 1.435, 1.353)),
    (
        "cone20_uic60",
        "cone 1:20 / UIC60 1:40",
        ContactJob("cone:1/20", "UIC60", "1/40", 1.435, 1.360),
    ),
)
DEMO_AMPLITUDES_MM = (1.0, 2.0, 3.0, 4.0, 6.0)


def demo_contact(out: Path, command: list[str]) -> list[dict]:
    """The contact part of the demo: each pair into ``out/<folder>``; one row per pair."""
    rows = []
    for folder, label, job in DEMO_PAIRS:
        target = out / folder
        extra = {"equivalent_command": shlex.join(job.command(target))}
        result = run_contact(job, target, command, extra)
        rows.append(
            {
                "pair": label,
                "folder": folder,
                "equivalent_conicity": {
                    f"{a:g}mm": result.conicity_at(a * 1e-3) for a in DEMO_AMPLITUDES_MM
                },
                "half_contact_distance_b_mm": result.table.half_contact_distance * 1e3,
                "contact_point_jumps": len(result.jumps),
                "flange_contact_onset_mm": _mm(result.flange_onset, 2),
            }
        )
    return rows


def format_contact_table(rows: list[dict]) -> str:
    """The demo's contact table as text."""
    amplitudes = "".join(f"{f'{a:g} mm':>8}" for a in DEMO_AMPLITUDES_MM)
    width = max(len(r["pair"]) for r in rows) + 2
    span = 8 * len(DEMO_AMPLITUDES_MM)
    lines = [
        f"{'':{width}}{'equivalent conicity at amplitude':^{span}}"
        f"{'b':>9}{'jumps':>8}{'flange contact':>17}",
        f"{'pair':{width}}{amplitudes}{'[mm]':>9}{'':>8}{'from |y| [mm]':>17}",
    ]
    lines.append("-" * len(lines[0]))
    for r in rows:
        values = "".join(
            f"{'-' if v is None else f'{v:.4f}':>8}" for v in r["equivalent_conicity"].values()
        )
        onset = r["flange_contact_onset_mm"]
        lines.append(
            f"{r['pair']:{width}}{values}{r['half_contact_distance_b_mm']:>9.1f}"
            f"{r['contact_point_jumps']:>8d}{'none' if onset is None else f'{onset:.1f}':>17}"
        )
    return "\n".join(lines)


def _cmd_demo(args: argparse.Namespace, command: list[str]) -> int:
    out = _check_out(args.out)
    rows = demo_contact(out, command)
    head = (
        f"vtenv {__version__} demo: wheel-rail contact geometry (rigid, roll free, r0 460 mm, "
        f"gauge 1435 mm, y = +-10 mm at 0.1 mm)"
    )
    table = format_contact_table(rows)
    foot = (
        "flange contact: first |y| with a contact angle above 45 deg; "
        "'-': amplitude beyond flange contact"
    )
    text = f"{head}\n\n{table}\n\n{foot}\nwrote {out}/ ({', '.join(f for f, _, _ in DEMO_PAIRS)})"
    print(text)
    record = {
        "vtenv_version": __version__,
        "command": shlex.join(command),
        "created_utc": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "contact": rows,
    }
    write_files(
        out,
        {
            "demo.txt": (
                f"{table}\n\n{foot}\n\n# {shlex.join(command)} (vtenv {__version__})\n"
            ).encode(),
            "demo.json": (json.dumps(_json_value(record), indent=2) + "\n").encode(),
        },
    )
    return 0


# ------------------------------------------------------------------------------------------------
# Benchmarks
# ------------------------------------------------------------------------------------------------


def repository_root() -> Path | None:
    """The source repository holding this package (a directory with pyproject.toml and
    benchmarks/), or None for an installed package without one."""
    here = Path(__file__).resolve().parent
    for candidate in (here.parent, *here.parents):
        if (candidate / "pyproject.toml").is_file() and (candidate / "benchmarks").is_dir():
            return candidate
    return None


def _cmd_bench(args: argparse.Namespace, command: list[str]) -> int:
    root = repository_root()
    name = f"bench_{args.name}.py"
    if root is None:
        print(
            f"{PROG} bench: no source repository found above {Path(__file__).resolve().parent} "
            f"(benchmarks/{name} is not part of an installed package; run it from a checkout)",
            file=sys.stderr,
        )
        return 1
    script = root / "benchmarks" / name
    if not script.is_file():
        print(f"{PROG} bench: {script} not found", file=sys.stderr)
        return 1
    print(f"# {shlex.join(command)} (vtenv {__version__}): {script}", flush=True)
    return subprocess.run([sys.executable, str(script)], cwd=root, check=False).returncode


# ------------------------------------------------------------------------------------------------
# vtenv simulate: one scenario, its time histories, summary and plots
# ------------------------------------------------------------------------------------------------

#: Exit code of a run that stopped: derailed (``SimulationDerailed``) or diverged
#: (``SimulationDiverged``).
EXIT_DIVERGED = 3

#: Fewest recorded samples a ``vtenv simulate`` run must have (its summary needs a record).
MIN_RECORDS = 10

#: Every file ``vtenv simulate`` may write (``timeseries.csv`` only with ``--csv``).
SIMULATE_FILES = (
    "scenario_resolved.yaml",
    "run.json",
    "timeseries.npz",
    "timeseries.csv",
    "summary.json",
    "wheelset_lateral.png",
    "wheel_forces.png",
    "derailment_quotient.png",
    "accelerations.png",
)


class ProgressBar:
    """A text progress bar for ``Simulation.run(progress=...)`` on a terminal.

    Drawn on ``stream`` (stderr) only when it is a terminal and ``enabled``, and only once the
    run has taken ``delay`` s of wall time (short runs stay silent); redrawn at most 10 times a
    second. :meth:`close` ends the line.
    """

    def __init__(self, label: str, stream=None, enabled: bool = True, delay: float = 1.0):
        import time

        self._clock = time.perf_counter
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = enabled and bool(isatty and isatty())
        self.label = label
        self.delay = delay
        self.started = self._clock()
        self.last = -math.inf
        self.shown = False

    def __call__(self, done: float, total: float) -> None:
        if not self.enabled or total <= 0:
            return
        now = self._clock()
        elapsed = now - self.started
        finished = done >= total
        if elapsed < self.delay or (now - self.last < 0.1 and not finished):
            return
        self.last = now
        fraction = min(max(done / total, 0.0), 1.0)
        width = 30
        filled = int(round(width * fraction))
        left = elapsed * (1.0 - fraction) / fraction if fraction > 0 else math.nan
        eta = f", ~{left:.0f} s left" if math.isfinite(left) and not finished else ""
        self.stream.write(
            f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {100 * fraction:5.1f}% "
            f"({done:.1f} of {total:g} s simulated, {elapsed:.0f} s{eta})  "
        )
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()
            self.shown = False


def _positive_seconds(text: str) -> float:
    return _number(text, 0.0, 1.0e6, "a positive duration in s (e.g. 2.5)")


def _machine() -> dict:
    import platform

    import numba
    import scipy

    return {
        "hostname": platform.node(),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
    }


def _now_utc() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def load_simulation_scenario(path: str, duration: float | None = None):
    """The validated scenario of ``path`` (a file or a built-in name), with ``duration`` (s)
    replacing its ``duration_s`` when given; ValueError with a one-line message otherwise."""
    from vtenv.config.scenario import load_scenario, validate

    scenario = load_scenario(path)
    if duration is not None:
        try:
            scenario = dataclasses.replace(scenario, duration_s=float(duration))
            validate(scenario)
        except ValueError as error:
            raise ValueError(f"{path} with --duration {duration:g}: {error}") from None
    shortest = MIN_RECORDS / scenario.record_rate_hz
    if scenario.duration_s < shortest - 1e-12:
        where = f"--duration {duration:g}" if duration is not None else f"{path}: duration_s"
        raise ValueError(
            f"{where} s: expected at least {shortest:g} s ({MIN_RECORDS} records at "
            f"{scenario.record_rate_hz:g} Hz)"
        )
    return scenario


def _run_record(command, scenario, path, status: str, extra: dict) -> dict:
    cfg = scenario.irregularity
    record = {
        "status": status,
        "command": shlex.join(command),
        "argv": list(command),
        "vtenv_version": __version__,
        "created_utc": _now_utc(),
        "scenario": scenario.name,
        "scenario_file": os.fspath(Path(path).resolve()) if Path(path).is_file() else str(path),
        "duration_s": scenario.duration_s,
        "seeds": {"irregularity": cfg.seed if cfg.spectrum is not None else None},
        "machine": _machine(),
    }
    record.update(extra)
    return _json_value(record)


def _json_bytes(data) -> bytes:
    return (json.dumps(_json_value(data), indent=2) + "\n").encode()


def _safety_verdict(summary: dict) -> str:
    """The running-safety verdict line: pass, or the first exceedance (EN 14363 processing)."""
    first = summary["running_safety_first_exceedance"]
    where = f"{summary['safety_filter_hz']:g} Hz low-pass, {summary['safety_window_m']:g} m means"
    if first is None:
        return f"pass ({where})"
    unit = " kN" if first["unit"] == "kN" else ""
    what = "wheelset" if first["criterion"] == "track_shift_force" else "wheel"
    return (
        f"EXCEEDED: {first['criterion']} at t = {first['time_s']:g} s, s = "
        f"{first['position_m']:g} m, {what} {first['wheel']}: {first['value']:g}{unit} (limit "
        f"{first['limit']:g}{unit}; {where})"
    )


def format_simulation_table(summary: dict) -> str:
    """The short table ``vtenv simulate`` prints (from a ``summary.json`` mapping)."""

    def num(value, fmt):
        return "-" if value is None else format(value, fmt)

    names = summary["wheel_names"]
    head = (
        f"{summary['scenario'] or ''}: {summary['vehicle']}, {summary['speed_kmh']:g} km/h, "
        f"{summary['wheel_profile']} / {summary['rail_profile']} {summary['rail_inclination']}"
        f"; {summary['simulated_s']:g} s simulated in {summary['wall_s']:.1f} s "
        f"({num(summary['realtime_factor'], '.1f')}x real time)"
    )
    outer = summary["curve_outer_side"]
    track = (
        "tangent"
        if outer is None
        else f"curve R {summary['curve_radius_m']:g} m, outer rail on the {outer}"
    )
    label = 24
    lines = [head, f"track: {track}; wheels from the front, L/R facing the direction of travel", ""]
    lines.append(f"{'wheel':<{label}}" + "".join(f"{n:>8}" for n in names))
    for title, key, fmt in (
        ("max |Y| [kN]", "wheel_lateral_force_max_kN", ".1f"),
        ("max Q [kN]", "wheel_vertical_force_max_kN", ".1f"),
        ("min Q [kN]", "wheel_vertical_force_min_kN", ".1f"),
        ("max Y/Q [-]", "derailment_quotient_max_per_wheel", ".3f"),
        ("max (Y/Q)_2m [-]", "derailment_quotient_max_2m_per_wheel", ".3f"),
    ):
        lines.append(
            f"{title:<{label}}" + "".join(f"{num(summary[key][n], fmt):>8}" for n in names)
        )
    lines.append("")
    lines.append(f"{'wheelset':<{label}}" + "".join(f"{w:>8}" for w in range(1, 5)))
    lines.append(
        f"{'max |y| [mm]':<{label}}"
        + "".join(f"{v:>8.2f}" for v in summary["wheelset_lateral_displacement_max_mm"])
    )
    lines.append(
        f"{'max |(Sum Y)_2m| [kN]':<{label}}"
        + "".join(
            f"{num(v, '.1f'):>8}" for v in summary["axle_lateral_force_sum_max_per_wheelset_kN"]
        )
    )
    lines.append("")
    hunting = "yes" if summary["hunting_detected"] else "no"

    def verdict(key: str) -> str:
        value = summary[key]
        return "-" if value is None else ("exceeded" if value else "not exceeded")

    rows = (
        (
            "(Y/Q)_2m max",
            f"{num(summary['derailment_quotient_max_2m'], '.3f')} (limit "
            f"{summary['derailment_quotient_limit']:g}; Nadal "
            f"{num(summary['flange_climb_limit'], '.3f')}; raw 1-sample max "
            f"{num(summary['derailment_quotient_max'], '.3f')})",
        ),
        (
            "dQ/Q_2m max",
            f"{num(summary['unloading_ratio_max'], '.3f')} (limit "
            f"{summary['unloading_ratio_limit']:g}; raw "
            f"{num(summary['unloading_ratio_raw_max'], '.3f')})",
        ),
        (
            "(Sum Y)_2m max",
            f"{num(summary['axle_lateral_force_sum_max_kN'], '.1f')} kN (Prud'homme "
            f"{summary['prudhomme_limit_kN']:.1f} kN, alpha {summary['prudhomme_alpha']:g})",
        ),
        (
            "frame lateral acc.",
            f"peak {summary['frame_lateral_accel_peak_ms2']:.2f} m/s^2, 0.5-10 Hz "
            f"{num(summary['frame_lateral_accel_peak_filtered_ms2'], '.2f')} m/s^2; 6 peaks >= "
            f"{summary['hunting_threshold_ms2']:g}: "
            f"{verdict('hunting_detected_frame_acceleration')}",
        ),
        (
            "(Sum Y)_rms max",
            f"{num(summary['track_shift_force_rms_max_kN'], '.1f')} kN at f0 "
            f"{num(summary['instability_frequency_hz'], '.2f')} Hz (limit "
            f"{summary['track_shift_force_rms_limit_kN']:.1f} kN = Prud'homme/2, alpha "
            f"{summary['prudhomme_alpha']:g}): {verdict('hunting_detected_track_shift_force')}",
        ),
        ("running safety", _safety_verdict(summary)),
        ("hunting", f"{hunting} (criterion: {summary['hunting_criterion']})"),
        (
            "Sperling W",
            f"lateral {num(summary['sperling_lateral'], '.2f')}, vertical "
            f"{num(summary['sperling_vertical'], '.2f')} (car body centre, "
            f"{summary['sperling_section_s']:g} s sections)",
        ),
    )
    lines += [f"{k:<{label}}{v}" for k, v in rows]
    return "\n".join(lines)


def _simulate_files(
    results, scenario, sim, summary, notes, command, path, csv_wanted, figures_wanted=True
) -> dict:
    import yaml

    from vtenv.analysis import figures
    from vtenv.analysis.quantities import named_timeseries
    from vtenv.analysis.simulate import CSV_NOTES, timeseries_csv, timeseries_npz

    files = {
        "scenario_resolved.yaml": yaml.safe_dump(
            scenario.resolved(), sort_keys=False, default_flow_style=False
        ).encode(),
        "timeseries.npz": timeseries_npz(results, sim),
    }
    if csv_wanted:
        files["timeseries.csv"] = timeseries_csv(results, sim)
    files["summary.json"] = _json_bytes(summary)
    if figures_wanted:
        named = named_timeseries(results, sim)
        design = scenario.track.design_geometry()
        files["wheelset_lateral.png"] = figures.wheelset_lateral_png(named, summary, design)
        files["wheel_forces.png"] = figures.wheel_forces_png(named, summary, design)
        files["derailment_quotient.png"] = figures.derailment_quotient_png(named, summary, design)
        files["accelerations.png"] = figures.accelerations_png(results.t, named, summary)
    from vtenv.physics.step_rule import given_step

    extra = dict(notes)
    extra["wall_s"] = summary["wall_s"]
    # the integration step and the rule that chose it (dt_s: auto) or "given"
    extra["step"] = getattr(sim, "step_choice", None) or given_step(sim.dt)
    extra["step"] = extra["step"].to_dict()
    extra["files"] = ["run.json", *files]
    if csv_wanted:
        extra["timeseries_csv_notes"] = CSV_NOTES
    files["run.json"] = _json_bytes(_run_record(command, scenario, path, "ok", extra))
    return files


def _remove_stale(out: Path, keep) -> None:
    """Remove the ``vtenv simulate`` files of an earlier run that this run did not write."""
    for name in SIMULATE_FILES:
        if name not in keep:
            (out / name).unlink(missing_ok=True)


@dataclass(frozen=True)
class SimulateOutcome:
    """What :func:`simulate_scenario` did: ``status`` "ok", "derailed" or "diverged"; the
    summary.json mapping (None unless ok); the error message (None when ok); the files written;
    the notes of :func:`~vtenv.analysis.simulate.prepare_simulation`."""

    status: str
    summary: dict | None
    error: str | None
    files: tuple[str, ...]
    notes: dict = field(default_factory=dict)


def simulate_scenario(
    scenario,
    source,
    out: Path,
    command: list[str],
    *,
    csv: bool = False,
    figures: bool = True,
    progress=None,
) -> SimulateOutcome:
    """``vtenv simulate``'s run of a validated ``scenario`` into ``out`` (``source``: the file or
    name it came from, for run.json): every file of the command, or run.json alone for a run that
    derails or diverges. Raises ValueError for bad input found when building or before the first
    step. ``vtenv sweep`` runs each of its runs through this function (``figures`` False leaves
    out the four PNGs, 85 % of a short run's time; the other files are the same)."""
    from vtenv.analysis.simulate import prepare_simulation
    from vtenv.analysis.summary import summarize
    from vtenv.physics.simulator import SimulationDerailed, SimulationDiverged

    sim, notes = prepare_simulation(scenario)
    try:
        results = sim.run(
            scenario.duration_s, record_rate=scenario.record_rate_hz, progress=progress
        )
    except SimulationDiverged as error:
        status = "derailed" if isinstance(error, SimulationDerailed) else "diverged"
        record = _run_record(command, scenario, source, status, dict(notes))
        record["error"] = str(error)
        record["files"] = ["run.json"]
        write_files(out, {"run.json": _json_bytes(record)})
        _remove_stale(out, ("run.json",))
        return SimulateOutcome(status, None, str(error), ("run.json",), notes)
    summary = summarize(results, scenario, sim.vehicle, sim)
    files = _simulate_files(results, scenario, sim, summary, notes, command, source, csv, figures)
    write_files(out, files)
    _remove_stale(out, files)
    return SimulateOutcome("ok", summary, None, tuple(files), notes)


def _cmd_simulate(args: argparse.Namespace, command: list[str]) -> int:
    out = _check_out(args.out)
    prefix = f"{PROG} simulate"
    try:
        scenario = load_simulation_scenario(args.scenario, args.duration)
    except ValueError as error:
        print(f"{prefix}: error: {error}", file=sys.stderr)
        return 2
    bar = ProgressBar(f"{scenario.name}", enabled=not args.quiet)
    try:
        outcome = simulate_scenario(
            scenario, args.scenario, out, command, csv=args.csv, progress=bar
        )
    except ValueError as error:  # raised building the run or before the first step
        print(f"{prefix}: error: {error}", file=sys.stderr)
        return 2
    finally:
        bar.close()
    if outcome.status != "ok":
        print(
            f"{prefix}: {outcome.status}: {outcome.error} (wrote {out}/run.json only)",
            file=sys.stderr,
        )
        return EXIT_DIVERGED
    if not args.quiet:
        print(format_simulation_table(outcome.summary))
        notes = outcome.notes
        if notes.get("irregularity_fade_in"):
            fade = notes["irregularity_fade_in"]
            print(
                f"{'note':<24}irregularity faded in over s = {fade['from_m']:g}-{fade['to_m']:g} "
                "m (the car starts in equilibrium on perfect track; see run.json)"
            )
        print(f"wrote {out}/ ({', '.join(outcome.files)})")
    return 0


# ------------------------------------------------------------------------------------------------
# vtenv critical-speed
# ------------------------------------------------------------------------------------------------


def resolve_vehicle(spec: str):
    """(vehicle, contact model, dt, what) from a vehicle name or file, or a scenario file/name.

    A YAML file with a ``carbody`` key is a vehicle, any other a scenario (its vehicle with
    overrides, contact model and step; its track, speed and irregularity are not used).
    ValueError with a one-line message when it is neither.
    """
    from vtenv.config.loader import read_yaml
    from vtenv.config.scenario import SCENARIO_DIR, VEHICLE_DIR, check_profiles, load_scenario
    from vtenv.physics.vehicle.params import vehicle_from_dict

    path = Path(spec)
    if not path.is_file():
        for candidate in (VEHICLE_DIR / f"{spec}.yaml", SCENARIO_DIR / f"{spec}.yaml"):
            if candidate.is_file():
                path = candidate
                break
        else:
            vehicles = sorted(p.stem for p in VEHICLE_DIR.glob("*.yaml"))
            scenarios = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))
            raise ValueError(
                f"{spec!r}: not a file, not a built-in vehicle {vehicles} or scenario {scenarios}"
            )
    data = read_yaml(path)
    if "carbody" in data:
        from vtenv.physics.freight.params import is_freight, wagon_from_dict

        parse = wagon_from_dict if is_freight(data) else vehicle_from_dict
        try:
            vehicle = parse(data)
            check_profiles(vehicle, lambda key: key)
        except ValueError as error:
            raise ValueError(f"{path}: {error}") from None
        return vehicle, None, 1.0e-4, f"vehicle {path}"
    scenario = load_scenario(path)
    return scenario.vehicle_params(), scenario.contact, scenario.dt_s, f"scenario {path}"


def _speed(text: str) -> float:
    from vtenv.config.scenario import MAX_SPEED_KMH

    return _number(text, 0.0, MAX_SPEED_KMH, f"a speed in km/h, 0 < v <= {MAX_SPEED_KMH:g}")


def _cmd_animate(args: argparse.Namespace, command: list[str]) -> int:
    from vtenv.analysis.animate import AnimationError, animate

    try:
        if (Path(args.run_dir) / "evaluation.json").is_file():  # a `vtenv evaluate --out` dir
            from agents.replay import animate_evaluation

            written = animate_evaluation(
                args.run_dir, args.out, controller=args.controller, seed=args.seed,
                fps=args.fps, slowdown=args.slowdown, start=args.start, duration=args.duration,
            )  # fmt: skip
            print(f"wrote {written['path']}: {written['frames']} frames of {written['controller']}"
                  f" on seed {written['seed']}, {written['seconds_per_frame'] * 1e3:.0f} ms per "
                  "frame")  # fmt: skip
            return 0
        written = animate(args.run_dir, args.out, fps=args.fps, slowdown=args.slowdown,
                          start=args.start, duration=args.duration,
                          exaggeration=args.exaggeration)  # fmt: skip
    except AnimationError as exc:
        print(f"{PROG} animate: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {written['path']}: {written['frames']} frames at {written['fps']:g} fps, "
          f"t = {written['from_s']:.2f}-{written['to_s']:.2f} s slowed {written['slowdown']:g}x, "
          f"{written['seconds_per_frame'] * 1e3:.0f} ms per frame")  # fmt: skip
    return 0


def _cmd_critical_speed(args: argparse.Namespace, command: list[str]) -> int:
    from vtenv.analysis import critical_speed as CS
    from vtenv.analysis.figures import critical_speed_png
    from vtenv.physics import profiles as P

    prefix = f"{PROG} critical-speed"
    try:
        vehicle, contact, dt, source = resolve_vehicle(args.target)
    except ValueError as error:
        print(f"{prefix}: error: {error}", file=sys.stderr)
        return 2
    changes = {}
    if args.wheel is not None:
        try:
            P.load_wheel(args.wheel)
        except (P.ProfileError, OSError, ValueError) as exc:
            raise InputError("--wheel", args.wheel, _with_hint(exc, _WHEEL_HINT)) from None
        changes["wheel_profile"] = args.wheel
    if args.inclination is not None:
        try:
            P.parse_inclination(args.inclination)
        except (P.ProfileError, ValueError) as exc:
            hint = "a rail inclination (tangent) like 1/40, 1:20, 0.025 or 0, at most 1:5"
            raise InputError("--inclination", args.inclination, _with_hint(exc, hint)) from None
        changes["rail_inclination"] = args.inclination
    if args.rail is not None:
        try:
            P.load_rail(args.rail, changes.get("rail_inclination", vehicle.rail_inclination))
        except (P.ProfileError, OSError, ValueError) as exc:
            raise InputError("--rail", args.rail, _with_hint(exc, _RAIL_HINT)) from None
        changes["rail_profile"] = args.rail
    if args.high <= args.low:
        raise InputError("--high", f"{args.high:g}", f"expected above --low {args.low:g} km/h")
    if args.duration < 2.0 * CS.WINDOW_S:
        raise InputError(
            "--duration", f"{args.duration:g}", f"expected at least {2 * CS.WINDOW_S:g} s"
        )
    try:
        vehicle = dataclasses.replace(vehicle, **changes)
        CS.simulation_class(vehicle)(vehicle, args.low / 3.6, contact=contact, dt=dt)  # mounts
    except ValueError as error:
        print(f"{prefix}: error: {source}: {error}", file=sys.stderr)
        return 2
    out = _check_out(args.out or Path("results") / "critical_speed" / vehicle.name)

    def on_trial(trial) -> None:
        if args.quiet:
            return
        state = "diverged" if trial.diverged else ("hunting" if trial.hunting else "decays")
        amplitude = "" if trial.diverged else f"amplitude {trial.amplitude_mm:6.3f} mm  "
        print(
            f"  {trial.speed_kmh:7.2f} km/h  {amplitude}{state}  ({trial.wall_s:.1f} s)",
            file=sys.stderr,
            flush=True,
        )

    if not args.quiet:
        print(
            f"{prefix}: {vehicle.name}, bisection {args.low:g}-{args.high:g} km/h to "
            f"{args.tolerance:g} km/h",
            file=sys.stderr,
        )
    linear = None
    if args.linear or args.linear_only:
        linear = _linear_analysis(args, vehicle, contact, prefix)
        if args.linear_only:
            return _write_linear(out, linear, vehicle, None, source, command)
    result = CS.critical_speed(
        vehicle,
        contact=contact,
        dt=dt,
        low_kmh=args.low,
        high_kmh=args.high,
        tolerance_kmh=args.tolerance,
        perturbation_mm=args.perturbation_mm,
        duration_s=args.duration,
        yaw_dampers=not args.no_yaw_dampers,
        on_trial=on_trial,
    )
    record = result.to_dict()
    record.update(
        {
            "source": source,
            "command": shlex.join(command),
            "vtenv_version": __version__,
            "created_utc": _now_utc(),
            "machine": _machine(),
            "files": ["critical_speed.json", "critical_speed.png"],
        }
    )
    write_files(
        out,
        {
            "critical_speed.json": _json_bytes(record),
            "critical_speed.png": critical_speed_png(result),
        },
    )
    print(result.describe())
    print(f"{len(result.trials)} trials in {result.wall_s:.1f} s; wrote {out}/")
    if linear is not None:
        return _write_linear(out, linear, vehicle, result.critical_speed_kmh, source, command)
    return 0


def _linear_analysis(args, vehicle, contact, prefix):
    from vtenv.analysis import linear_stability as LS

    speeds = list(np.arange(args.low, args.high + 1e-9, args.linear_step))
    if len(speeds) < 2:
        raise InputError(
            "--linear-step",
            f"{args.linear_step:g}",
            f"expected at most half of --high - --low ({args.high - args.low:g})",
        )

    def on_point(point) -> None:
        if args.quiet:
            return
        mode = point.least_damped
        text = (
            "no lateral mode"
            if mode is None
            else (f"damping {mode.damping_ratio:+.4f} at {mode.frequency_hz:5.2f} Hz")
        )
        print(f"  linear {point.speed_kmh:7.2f} km/h  {text}", file=sys.stderr, flush=True)

    try:
        return LS.linear_critical_speed(vehicle, speeds, contact=contact, tolerance_kmh=1.0,
                                        yaw_dampers=not args.no_yaw_dampers,
                                        on_point=on_point)  # fmt: skip
    except ValueError as error:
        raise InputError("--linear", vehicle.name, str(error)) from None


def _write_linear(out, linear, vehicle, nonlinear_kmh, source, command) -> int:
    from vtenv.analysis import linear_stability as LS

    record = LS.to_dict(linear)
    record.update({"nonlinear_critical_speed_kmh": nonlinear_kmh, "source": source,
                   "command": shlex.join(command), "vtenv_version": __version__,
                   "created_utc": _now_utc(), "machine": _machine()})  # fmt: skip
    title = f"{vehicle.name}: linear stability on tangent track"
    write_files(
        out,
        {
            "linear_stability.json": _json_bytes(record),
            "linear_stability.png": LS.damping_png(linear, title, nonlinear_kmh),
        },
    )
    if linear.critical_kmh is None:
        text = "stable over the whole range"
    elif linear.unstable_at_start:
        text = f"unstable already at {linear.critical_kmh:g} km/h"
    else:
        text = f"{linear.critical_kmh:.1f} km/h ({linear.frequency_hz:.2f} Hz)"
    line = f"linear critical speed: {text}"
    if nonlinear_kmh is not None:
        line += f"; nonlinear {nonlinear_kmh:.1f} km/h"
    print(line)
    print(f"wrote {out}/linear_stability.json, linear_stability.png")
    return 0


# ------------------------------------------------------------------------------------------------
# Parser and entry point
# ------------------------------------------------------------------------------------------------

_DESCRIPTION = """\
vtenv: railway vehicle-track coupled dynamics after Chen, Zhai & Zuo's wheel-rail spatially
coupled model (trace-line contact geometry, Hertz normal contact, Kalker/FASTSIM creep forces),
growing into a Gymnasium environment for active yaw-damper hunting control.

Lengths are in metres on the command line (gauge, back-to-back, radius) except where an option
says mm; outputs name their units in their column names."""

_EPILOG = """\
examples:
  vtenv contact --wheel S1002 --rail UIC60 --inclination 1/40 --out results/s1002
  vtenv contact --wheel LMA --rail UIC60 --back-to-back 1.353 --out results/lma
  vtenv contact --wheel cone:1/20 --rail UIC60 --roll zero --out results/cone
  vtenv contact --wheel my_wheel.prw --rail my_rail.prr --inclination 0 --out results/mine
  vtenv demo                    # what `make demo` runs: the built-in pairs, a table, plots
  vtenv bench                   # benchmarks/bench_contact.py from the source repository

  vtenv simulate configs/scenarios/paper_curve_R1000.yaml --out results/curve
  vtenv simulate tangent_irregularity --out results/tangent --duration 3 --csv
  vtenv critical-speed manchester_vehicle1
  vtenv critical-speed high_speed_car --no-yaw-dampers --low 200 --high 500

built-in profiles: wheels S1002, LMA, cone:<slope> (cone:0.05, cone:1/40);
                   rails UIC60, CHN60, crowned:<radius m> (crowned:0.3)"""

_SIMULATE_DESCRIPTION = """\
Runs a scenario (vehicle, track, speed, irregularity, duration: configs/scenarios/*.yaml) and
writes into DIR:
  scenario_resolved.yaml  the scenario with every default filled in
  run.json                command line, vtenv version, seeds, date, machine, status
  timeseries.npz          t, s, q, qd, acc, wheel, damper_force (SI) with dof/wheel names, and
                          named arrays (wheelset_lateral_m, wheel_Y_N, wheel_Q_N, ...)
  timeseries.csv          only with --csv: named columns, units in the names (mm, kN)
  summary.json            Y/Q, dQ/Q, Sum Y and Prud'homme, frame accelerations and hunting,
                          Sperling, maxima per wheel ("1L".."4R") and wheelset
  wheelset_lateral.png, wheel_forces.png, derailment_quotient.png, accelerations.png

Everything is validated first (scenario, vehicle, track length): bad input exits with code 2
and a one-line message, writing nothing. A run that derails (a wheelset beyond its flange) or
diverges exits with code 3 and writes only run.json (status "derailed" or "diverged" and the
message). A run replaces the files of an earlier run in
DIR (timeseries.csv is removed when --csv is not given)."""

_SIMULATE_EPILOG = """\
examples:
  vtenv simulate configs/scenarios/paper_curve_R1000.yaml --out results/curve
  vtenv simulate configs/scenarios/tangent_irregularity.yaml --out results/tangent --csv
  vtenv simulate my_scenario.yaml --out results/short --duration 2 --quiet

wheels are numbered from the front (wheelset 1 leading), L/R facing the direction of travel;
Y is the force of the wheel on its rail, positive towards that rail's field side."""

_CRITICAL_DESCRIPTION = """\
Nonlinear critical speed on tangent, perfect track by bisection between --low and --high: each
trial starts with every wheelset shifted laterally by --perturbation-mm and runs --duration s;
it counts as hunting when wheelset 1's lateral amplitude (half peak-to-peak) over the last
second is at least 0.2 mm and at least 0.9 times that of the second before (a limit cycle), or
when the run diverges; otherwise the perturbation decays. The critical speed is the midpoint of
the final bracket (at most --tolerance wide); the limit cycle (amplitude, frequency) is that of
the lowest hunting speed tried. Defaults: 100-500 km/h to 2 km/h, 10 trials of 5 s.

Writes DIR/critical_speed.json (result, every trial, method) and DIR/critical_speed.png
(amplitude against the speeds tried)."""

_CRITICAL_EPILOG = """\
examples:
  vtenv critical-speed manchester_vehicle1
  vtenv critical-speed manchester_vehicle1 --wheel cone:0.05 --low 50 --high 300
  vtenv critical-speed configs/scenarios/tangent_irregularity.yaml --out results/cs
  vtenv critical-speed high_speed_car --no-yaw-dampers"""

_CONTACT_DESCRIPTION = """\
Contact pre-processor: mounts a wheel and a rail profile as a wheelset on a track and tabulates
the rigid contact geometry against the wheelset's lateral shift y (positive to the left): rolling
radius difference, contact angles, contact-point positions, roll, jumps, two-point contact; and
the equivalent conicity against amplitude (EN 15302 harmonic linearisation), for amplitudes of
0.5 mm steps up to the table's range, stopping below the shift at which a flange is climbed.

Writes into DIR: geometry.csv, conicity.csv, summary.json (inputs, key results, vtenv version
and the command line), geometry.png, conicity.png, contact_points.png. Nothing is written if
the input is bad (exit code 2)."""

_CONTACT_EPILOG = """\
examples:
  vtenv contact --wheel S1002 --rail UIC60 --out results/s1002
  vtenv contact --wheel cone:0.05 --rail UIC60 --roll zero --range-mm 8 --out results/cone
  vtenv contact --wheel LMA --rail crowned:0.3 --inclination 1:20 --out results/lma_r300

--roll free: wheelset rises and rolls so that both wheels touch (the usual table);
--roll zero: roll held at zero (a cone then gives delta r = 2 * slope * y exactly)."""


def build_parser() -> argparse.ArgumentParser:
    """The ``vtenv`` argument parser."""
    formatter = argparse.RawDescriptionHelpFormatter
    parser = _Parser(prog=PROG, description=_DESCRIPTION, epilog=_EPILOG, formatter_class=formatter)
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", title="commands")

    contact = commands.add_parser(
        "contact",
        help="contact pre-processor: geometry table, equivalent conicity, plots",
        description=_CONTACT_DESCRIPTION,
        epilog=_CONTACT_EPILOG,
        formatter_class=formatter,
    )
    contact.add_argument(
        "--wheel",
        required=True,
        metavar="W",
        help="wheel profile: a file (.prw, two-column text) or S1002, LMA, cone:<slope>",
    )
    contact.add_argument(
        "--rail",
        required=True,
        metavar="R",
        help="rail profile: a file (.prr, two-column text) or UIC60, CHN60, crowned:<radius m>",
    )
    contact.add_argument(
        "--inclination",
        default="1/40",
        metavar="I",
        help="rail inclination as 1/40, 1:20, 0.025 or 0 (default 1/40); 0 for a rail file "
        "that is already inclined (e.g. vtenv/data/profiles/MBench_UIC60_v3.prr, 1:40)",
    )
    contact.add_argument(
        "--gauge",
        type=_gauge,
        default=1.435,
        metavar="M",
        help="track gauge in m, between the gauge points (default 1.435)",
    )
    contact.add_argument(
        "--back-to-back",
        type=_back_to_back,
        default=1.360,
        metavar="M",
        help="wheel back-to-back distance in m (default 1.360)",
    )
    contact.add_argument(
        "--radius",
        type=_radius,
        default=0.46,
        metavar="M",
        help="nominal rolling radius at the tape circle in m (default 0.46)",
    )
    contact.add_argument(
        "--roll",
        choices=("free", "zero"),
        default="free",
        help="wheelset roll: free (both wheels touch; default) or zero",
    )
    contact.add_argument(
        "--range-mm",
        type=_range_mm,
        default=10.0,
        metavar="MM",
        help="lateral shifts from -MM to +MM (default 10)",
    )
    contact.add_argument(
        "--step-mm",
        type=_step_mm,
        default=0.1,
        metavar="MM",
        help="step of the lateral shifts in mm (default 0.1)",
    )
    contact.add_argument("--out", required=True, metavar="DIR", help="output directory")

    demo = commands.add_parser(
        "demo",
        help="the default job (make demo): contact geometry of the built-in pairs, a table",
        description="Runs the contact pre-processor for S1002 / UIC60 1:40 (1.435 / 1.360), "
        "LMA / UIC60 1:40 (back-to-back 1.353) and a 1:20 cone on UIC60 1:40, each into a "
        "subfolder of DIR, and prints a table of equivalent conicity, b, contact-point jumps "
        "and flange-contact onset.",
        formatter_class=formatter,
    )
    demo.add_argument(
        "--out",
        default="results/demo",
        metavar="DIR",
        help="output directory (default results/demo)",
    )

    bench = commands.add_parser(
        "bench",
        help="run a benchmark script of the source repository (benchmarks/bench_NAME.py)",
        description="Runs benchmarks/bench_NAME.py of the source repository this package was "
        "installed from (editable installs); benchmarks are not shipped in wheels.",
    )
    bench.add_argument(
        "name",
        nargs="?",
        default="contact",
        help="benchmark name (default contact: benchmarks/bench_contact.py)",
    )

    simulate = commands.add_parser(
        "simulate",
        help="run a scenario (YAML): time histories, summary.json, plots",
        description=_SIMULATE_DESCRIPTION,
        epilog=_SIMULATE_EPILOG,
        formatter_class=formatter,
    )
    simulate.add_argument(
        "scenario",
        metavar="SCENARIO",
        help="scenario YAML file, or a built-in scenario name (configs/scenarios/NAME.yaml)",
    )
    simulate.add_argument("--out", required=True, metavar="DIR", help="output directory")
    simulate.add_argument(
        "--csv", action="store_true", help="also write timeseries.csv (named columns, mm/kN)"
    )
    simulate.add_argument(
        "--duration",
        type=_positive_seconds,
        default=None,
        metavar="S",
        help="simulated time in s, replacing the scenario's duration_s",
    )
    simulate.add_argument(
        "--quiet", action="store_true", help="no progress bar and no summary table"
    )

    animation = commands.add_parser(
        "animate",
        help="GIF or MP4 of a simulate run: plan view, leading wheelset on its rails, histories",
        description=(
            "Draw a `vtenv simulate` run directory as an animation: a plan view of the car "
            "(lateral displacement and yaw multiplied by --exaggeration), the leading wheelset "
            "on its rails at true scale with its contact points and wheel forces, and the "
            "run's time histories with a moving cursor (vtenv.analysis.animate)."
        ),
        formatter_class=formatter,
    )
    animation.add_argument(
        "run_dir",
        metavar="RUN_DIR",
        help="a `vtenv simulate --out` directory, or a `vtenv evaluate --out` one (an episode is "
        "replayed: --controller, --seed)",
    )
    animation.add_argument(
        "--controller", default=None, help="evaluate runs: which controller (default: the policy)"
    )
    animation.add_argument(
        "--seed", type=int, default=None, help="evaluate runs: which held-out seed (the first)"
    )
    animation.add_argument(
        "--out", required=True, metavar="FILE", help="FILE.gif, FILE.mp4, or FILE.png (one frame)"
    )
    animation.add_argument("--fps", type=float, default=20.0, help="video frames per second (20)")
    animation.add_argument(
        "--slowdown", type=float, default=4.0, help="video seconds per simulated second (4)"
    )
    animation.add_argument(
        "--start",
        type=float,
        default=None,
        metavar="S",
        help="first simulated time shown (default: the record's start)",
    )
    animation.add_argument("--duration", type=float, default=None, metavar="S",
                           help="simulated seconds shown (default 2)")  # fmt: skip
    animation.add_argument(
        "--exaggeration",
        type=float,
        default=50.0,
        help="factor on lateral displacement and yaw in the plan view (50)",
    )

    critical = commands.add_parser(
        "critical-speed",
        help="nonlinear critical speed on tangent perfect track (bisection)",
        description=_CRITICAL_DESCRIPTION,
        epilog=_CRITICAL_EPILOG,
        formatter_class=formatter,
    )
    critical.add_argument(
        "target",
        metavar="VEHICLE_OR_SCENARIO",
        help="vehicle name (configs/vehicles/NAME.yaml), vehicle YAML, or scenario YAML/name",
    )
    critical.add_argument("--wheel", metavar="W", help="wheel profile replacing the vehicle's")
    critical.add_argument("--rail", metavar="R", help="rail profile replacing the vehicle's")
    critical.add_argument(
        "--inclination", metavar="I", help="rail inclination replacing the vehicle's (e.g. 1/40)"
    )
    critical.add_argument(
        "--low", type=_speed, default=100.0, metavar="KMH", help="lower speed (default 100)"
    )
    critical.add_argument(
        "--high", type=_speed, default=500.0, metavar="KMH", help="upper speed (default 500)"
    )
    critical.add_argument(
        "--tolerance",
        type=_speed,
        default=2.0,
        metavar="KMH",
        help="width of the final bracket (default 2)",
    )
    critical.add_argument(
        "--duration",
        type=_positive_seconds,
        default=5.0,
        metavar="S",
        help="simulated time per trial (default 5)",
    )
    critical.add_argument(
        "--perturbation-mm",
        type=lambda text: _number(text, 0.0, 20.0, "a lateral shift in mm, 0 to 20"),
        default=5.0,
        metavar="MM",
        help="initial lateral shift of every wheelset (default 5)",
    )
    critical.add_argument(
        "--no-yaw-dampers", action="store_true", help="remove the passive yaw dampers"
    )
    critical.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="output directory (default results/critical_speed/VEHICLE)",
    )
    critical.add_argument(
        "--linear",
        action="store_true",
        help="also the linear critical speed: eigenvalues of the linearised equations from "
        "--low to --high every --linear-step km/h (linear_stability.json and .png)",
    )
    critical.add_argument(
        "--linear-only", action="store_true", help="the linear analysis alone (no bisection)"
    )
    critical.add_argument(
        "--linear-step",
        type=_speed,
        default=10.0,
        metavar="KMH",
        help="speed grid of the linear analysis (default 10)",
    )
    critical.add_argument("--quiet", action="store_true", help="no per-trial lines on stderr")
    _add_agent_commands(commands, formatter)
    _add_report_command(commands, formatter)
    _add_sweep_command(commands, formatter)
    return parser


# ------------------------------------------------------------------------------------------------
# Agents (issue 6): train, evaluate, speed-sweep -- implemented in agents/commands.py
# ------------------------------------------------------------------------------------------------

_TRAIN_DESCRIPTION = """\
Trains an SB3 controller (ppo, sac, td3, a2c; tqc, ppo_lstm from sb3-contrib) from an experiment
YAML (configs/experiments/*.yaml: algo, seed, held-out validation seeds, and the hyperparameters
keyed by env id in the rl-baselines3-zoo format). The run directory gets config.yaml (resolved),
command.txt, run.json (versions, seeds, wall time, env steps), model.zip, vecnormalize.pkl
(observation normalisation), best/ (best validation), evaluations.json and tb/ (TensorBoard)."""

_EVALUATE_DESCRIPTION = """\
Runs a trained policy and classical baselines on the same held-out irregularity seeds (the
experiment's test_seed_start .. + EPISODES - 1) and the policy's own environment options, and
prints a table (terminal and Markdown): the safety stops (episodes ended on a running-safety
criterion, by criterion) and running safety as EN 14363 evaluates it ((Y/Q)_2m, dQ/Q_2m,
(Sum Y)_2m: 20 Hz low-pass, 2 m sliding means, the quantities the environment stops on), then
wheel-rail lateral force r.m.s., bogie-frame lateral acceleration r.m.s./peak, share of hunting
episodes, actuator force r.m.s. and car-body lateral Sperling index, each with its ratio to
passive. --json FILE: controller -> metrics (raw 1 ms peaks too) and an episodes list (seed,
termination, ...). --out DIR: comparison.md, comparison.json, representative_episode.png,
evaluation.json."""

_AGENT_EPILOG = """\
examples:
  vtenv train configs/experiments/ppo_yaw_damper.yaml --out runs/ppo_yaw_damper
  vtenv evaluate --policy agents/policies/ppo_yaw_damper --baseline passive --baseline skyhook \\
      --episodes 5 --json results/evaluate.json
  vtenv speed-sweep --policy agents/policies/ppo_yaw_damper --baseline passive \\
      --baseline skyhook --speeds 300 340 380 420 460 --episodes 2"""


def _episodes(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1 or value > 10_000:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number of episodes, 1 to 10000")
    return value


def _timesteps(text: str) -> int:
    try:
        value = int(float(text))
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a positive number of env steps")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a non-negative integer seed")
    return value


def _add_comparison_arguments(parser) -> None:
    parser.add_argument(
        "--policy",
        metavar="RUN",
        help="policy directory: a vtenv train run, its best/, or agents/policies/<name>",
    )
    parser.add_argument(
        "--baseline",
        action="append",
        metavar="NAME",
        help="classical controller on the same seeds: passive, skyhook or pd (repeatable)",
    )
    parser.add_argument(
        "--episodes", type=_episodes, default=5, metavar="N", help="held-out episodes (default 5)"
    )
    parser.add_argument(
        "--seed-start",
        type=_seed,
        default=None,
        metavar="S",
        help="first held-out seed (default: the experiment's test_seed_start)",
    )
    parser.add_argument("--name", default=None, help="table name of the policy (default: algo)")
    parser.add_argument(
        "--experiment",
        default="ppo_yaw_damper",
        metavar="YAML",
        help="environment of a baseline-only comparison (default ppo_yaw_damper)",
    )
    parser.add_argument(
        "--episode-length-s",
        type=_positive_seconds,
        default=None,
        metavar="S",
        help="simulated time per episode instead of the policy's evaluation length",
    )
    parser.add_argument("--json", default=None, metavar="FILE", help="write the results as JSON")


def _add_agent_commands(commands, formatter) -> None:
    train = commands.add_parser(
        "train",
        help="train an SB3 yaw-damper controller from an experiment YAML",
        description=_TRAIN_DESCRIPTION,
        epilog=_AGENT_EPILOG,
        formatter_class=formatter,
    )
    train.add_argument(
        "experiment",
        metavar="EXPERIMENT",
        help="experiment YAML, or a built-in name (configs/experiments/NAME.yaml)",
    )
    train.add_argument(
        "--out", default=None, metavar="DIR", help="run directory (default runs/NAME_seedS_TIME)"
    )
    train.add_argument(
        "--timesteps", type=_timesteps, default=None, metavar="N", help="replace n_timesteps"
    )
    train.add_argument("--seed", type=_seed, default=None, metavar="S", help="replace the seed")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")

    evaluate = commands.add_parser(
        "evaluate",
        help="compare a trained policy with baselines on held-out seeds: table, plots, JSON",
        description=_EVALUATE_DESCRIPTION,
        epilog=_AGENT_EPILOG,
        formatter_class=formatter,
    )
    _add_comparison_arguments(evaluate)
    evaluate.add_argument(
        "--speed-kmh", type=_speed, default=None, metavar="KMH", help="fixed speed instead"
    )
    evaluate.add_argument("--out", default=None, metavar="DIR", help="table, JSON and plot here")
    evaluate.add_argument("--quiet", action="store_true", help="no per-episode lines on stderr")

    sweep = commands.add_parser(
        "speed-sweep",
        help="the evaluate comparison across speeds: critical speed per controller",
        description="Runs every controller on the same held-out seeds at each speed and reports "
        "the hunting share per speed and the critical speed: the lowest swept speed at which "
        "the hunting share reaches --threshold.",
        epilog=_AGENT_EPILOG,
        formatter_class=formatter,
    )
    _add_comparison_arguments(sweep)
    sweep.add_argument(
        "--speeds",
        type=_speed,
        nargs="+",
        required=True,
        metavar="KMH",
        help="speeds in km/h",
    )
    sweep.add_argument(
        "--threshold",
        type=lambda text: _number(text, 0.0, 1.0, "a hunting share in (0, 1]"),
        default=0.5,
        help="hunting share that marks a speed as unstable (default 0.5)",
    )


def _add_report_command(commands, formatter) -> None:
    tables = commands.add_parser(
        "readme-tables",
        help="write the README's agents comparison and speed-sweep tables from their JSON",
        description="Replaces the README's tables between '<!-- vtenv readme-tables: comparison "
        "-->' / 'speed-sweep' markers with tables built from the JSON of vtenv evaluate --json "
        "and vtenv speed-sweep --json (several sweep files are merged by speed).",
        formatter_class=formatter,
    )
    tables.add_argument("--evaluate", default=None, metavar="FILE", help="vtenv evaluate JSON")
    tables.add_argument(
        "--sweep", action="append", default=None, metavar="FILE", help="speed-sweep JSON (repeat)"
    )
    tables.add_argument("--readme", default="README.md", metavar="FILE", help="default README.md")


def _cmd_readme_tables(args, command):
    from agents.report import ReportError, update_readme

    try:
        done = update_readme(args.readme, args.evaluate, args.sweep)
    except ReportError as error:
        print(f"{PROG} readme-tables: error: {error}", file=sys.stderr)
        return 2
    print(f"{args.readme}: rewrote the {' and '.join(done)} table(s)")
    return 0


_SWEEP_DESCRIPTION = """\
Runs every run of SWEEP.yaml (a base scenario and the keys swept over a grid or at random;
schema: vtenv/analysis/sweep.py) not done in DIR yet, each as a Ray task on a local cluster (or
--address), and streams one row per finished run into DIR/results.csv (run id, status, error,
the swept keys, summary.json's keys); a run's files go into DIR/runs/RUN_ID/, the plots into
DIR/plots/. Every run is validated before any starts (exit code 2). A failed run is recorded
with its error and run again by the next invocation; exit code 1 when any run is not ok."""

_TUNE_DESCRIPTION = """\
Trains one SB3 agent per trial (vtenv train's function) with hyperparameters drawn from
TUNE.yaml's space (schema: agents/tune.py) on Ray Tune, and writes DIR/trials.csv (a row per
trial: values, status, error, best validation) and DIR/best.json. A failed trial is recorded and
the others go on. Needs the rl and tune extras."""


def _add_sweep_command(commands, formatter) -> None:
    sweep = commands.add_parser(
        "sweep",
        help="a grid or random study of a scenario, each run a Ray task: one table, plots",
        description=_SWEEP_DESCRIPTION,
        epilog="examples:\n  vtenv sweep examples/sweeps/stability_map.yaml --out results/map\n"
        "  vtenv sweep examples/sweeps/critical_speed_conicity.yaml --out results/cs --serial\n"
        "  vtenv sweep study.yaml --out results/s --address auto   # an existing cluster",
        formatter_class=formatter,
    )
    sweep.add_argument("sweep", metavar="SWEEP.yaml", help="the study (vtenv/analysis/sweep.py)")
    sweep.add_argument("--out", required=True, metavar="DIR", help="table, runs and plots")
    sweep.add_argument("--address", default=None, help="join this Ray cluster (default: start one)")
    sweep.add_argument(
        "--num-cpus",
        type=int,
        default=None,
        metavar="N",
        help="cores of the local cluster (default: all)",
    )
    sweep.add_argument("--serial", action="store_true", help="one after another, without Ray")
    sweep.add_argument("--no-plots", action="store_true", help="no plots at the end")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar and no summary")

    tune = commands.add_parser(
        "tune",
        help="hyperparameter search for an SB3 agent on Ray Tune (needs the rl and tune extras)",
        description=_TUNE_DESCRIPTION,
        epilog="example:\n  vtenv tune examples/tune/ppo_small.yaml --out results/tune_ppo",
        formatter_class=formatter,
    )
    tune.add_argument("tune", metavar="TUNE.yaml", help="the search (agents/tune.py)")
    tune.add_argument("--out", required=True, metavar="DIR", help="trials, table, best.json")
    tune.add_argument("--address", default=None, help="join this Ray cluster (default: start one)")
    tune.add_argument(
        "--num-cpus", type=int, default=None, metavar="N", help="cores of the local cluster"
    )


def _cmd_sweep(args, command):
    from vtenv.analysis.sweep import sweep_command

    _check_out(args.out)
    return sweep_command(
        args.sweep,
        args.out,
        address=args.address,
        num_cpus=args.num_cpus,
        serial=args.serial,
        quiet=args.quiet,
        plots=not args.no_plots,
    )


def _cmd_tune(args, command):
    from agents.tune import cmd_tune

    _check_out(args.out)
    return cmd_tune(args, command)


def _cmd_train(args, command):
    from agents.commands import cmd_train

    return cmd_train(args, command)


def _cmd_evaluate(args, command):
    from agents.commands import cmd_evaluate

    return cmd_evaluate(args, command)


def _cmd_speed_sweep(args, command):
    from agents.commands import cmd_speed_sweep

    return cmd_speed_sweep(args, command)


_COMMANDS = {
    "contact": _cmd_contact,
    "demo": _cmd_demo,
    "bench": _cmd_bench,
    "simulate": _cmd_simulate,
    "animate": _cmd_animate,
    "critical-speed": _cmd_critical_speed,
    "train": _cmd_train,
    "evaluate": _cmd_evaluate,
    "speed-sweep": _cmd_speed_sweep,
    "readme-tables": _cmd_readme_tables,
    "sweep": _cmd_sweep,
    "tune": _cmd_tune,
}


def main(argv: list[str] | None = None) -> int:
    """Run the ``vtenv`` command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors (already reported)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    if args.command is None:
        print(
            f"{PROG}: error: choose a command: {', '.join(_COMMANDS)} (see {PROG} --help)",
            file=sys.stderr,
        )
        return 2
    command = [PROG, *argv]
    try:
        return _COMMANDS[args.command](args, command)
    except InputError as exc:
        print(f"{PROG} {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:
        print(f"{PROG} {args.command}: failed: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    # `python -m vtenv.cli` runs this file as __main__: take main (and with it InputError, which
    # the agents' commands raise from vtenv.cli) from the imported module, as the script does
    from vtenv.cli import main as _main

    sys.exit(_main())


__all__ = [
    "CONICITY_COLUMNS",
    "EXIT_DIVERGED",
    "ProgressBar",
    "SIMULATE_FILES",
    "ContactJob",
    "ContactResult",
    "GEOMETRY_COLUMNS",
    "InputError",
    "build_parser",
    "compute_contact",
    "contact_files",
    "demo_contact",
    "format_contact_table",
    "format_simulation_table",
    "load_simulation_scenario",
    "main",
    "resolve_vehicle",
    "run_contact",
]
