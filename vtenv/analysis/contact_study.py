"""The contact study: a wheel and a rail profile mounted as a wheelset, its rigid contact
geometry against the lateral shift, the equivalent conicity and the flange-climb shift.

This is ``vtenv contact`` as library code: :func:`compute_contact` validates a
:class:`ContactJob` and computes its :class:`ContactResult` (nothing written); :func:`contact_files`
turns a result into the command's files (``geometry.csv``, ``conicity.csv``, ``summary.json`` and
the three PNGs of :mod:`vtenv.analysis.contact_figures`); :func:`run_contact` does both and writes
them. Bad input raises :class:`~vtenv.errors.InputError` naming the command-line option::

    from vtenv.analysis.contact_study import ContactJob, compute_contact

    result = compute_contact(ContactJob("S1002", "UIC60", "1/40", gauge=1.435, back_to_back=1.360))
    result.conicity_at(3e-3)   # equivalent conicity at 3 mm amplitude (EN 15302)
    result.flange_climb        # m, |y| from which the wheelset climbs a flange

The columns of ``geometry.csv`` are described in :data:`GEOMETRY_COLUMNS`.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import shlex
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from vtenv import __version__
from vtenv.analysis.records import PROG, check_out, json_value, write_files
from vtenv.errors import InputError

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

#: What a --wheel / --rail spec was expected to be (the end of their error messages).
WHEEL_HINT = (
    "a wheel profile file (.prw or two-column text) or a built-in: S1002, LMA, cone:<slope>"
)
RAIL_HINT = (
    "a rail profile file (.prr or two-column text) or a built-in: UIC60, CHN60, crowned:<radius m>"
)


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


def with_hint(exc: Exception, hint: str) -> str:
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
        raise InputError("--inclination", job.inclination, with_hint(exc, hint)) from None
    try:
        wheel_profile = P.load_wheel(job.wheel)
    except (P.ProfileError, OSError, ValueError) as exc:
        raise InputError("--wheel", job.wheel, with_hint(exc, WHEEL_HINT)) from None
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
        raise InputError("--rail", job.rail, with_hint(exc, RAIL_HINT)) from None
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


def _mm(value: float | None, digits: int = 4) -> float | None:
    return None if value is None else round(float(value) * 1e3, digits)


def geometry_csv(table) -> bytes:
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


def conicity_csv(result: ContactResult) -> bytes:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CONICITY_COLUMNS)
    for amplitude, value in zip(result.amplitudes, result.conicity, strict=True):
        writer.writerow([f"{amplitude * 1e3:g}", f"{value:.8g}"])
    return buffer.getvalue().encode()


def _inclination_text(inclination_rad: float) -> str:
    tangent = math.tan(inclination_rad)
    return "upright" if tangent == 0 else f"1:{1 / tangent:.3g}"


def pair_label(job: ContactJob, inclination_rad: float) -> str:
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
    return json_value(summary)


# ------------------------------------------------------------------------------------------------
# Figures
# ------------------------------------------------------------------------------------------------


def contact_files(result: ContactResult, command: list[str], extra: dict | None = None) -> dict:
    """File name -> content (bytes) of a contact run."""
    from vtenv.analysis import contact_figures

    job = result.job
    label = pair_label(job, result.inclination_rad)
    title = (
        f"{label}, gauge {job.gauge * 1e3:.0f} mm, back-to-back {job.back_to_back * 1e3:.0f} mm, "
        f"r0 {job.radius * 1e3:.0f} mm, roll {job.roll}"
    )
    summary = contact_summary(result, command, extra)
    return {
        "geometry.csv": geometry_csv(result.table),
        "conicity.csv": conicity_csv(result),
        "summary.json": (json.dumps(summary, indent=2) + "\n").encode(),
        "geometry.png": contact_figures.geometry_png(result, title),
        "conicity.png": contact_figures.conicity_png(result, title),
        "contact_points.png": contact_figures.contact_points_png(result, title),
    }


def run_contact(job: ContactJob, out: str | os.PathLike, command: list[str], extra=None):
    """Compute ``job`` and write its files into ``out``; returns the :class:`ContactResult`."""
    path = check_out(out)
    result = compute_contact(job)
    files = contact_files(result, command, extra)
    write_files(path, files)
    return result


__all__ = [
    "AMPLITUDE_STEP_MM",
    "CLIMB_ANGLE_TOLERANCE",
    "CONICITY_COLUMNS",
    "FLANGE_CONTACT_ANGLE",
    "GEOMETRY_COLUMNS",
    "MAX_RANGE_MM",
    "MAX_TABLE_POINTS",
    "ContactJob",
    "ContactResult",
    "compute_contact",
    "conicity_csv",
    "contact_files",
    "contact_summary",
    "flange_climb_shift",
    "flange_contact_onset",
    "geometry_csv",
    "pair_label",
    "run_contact",
]
