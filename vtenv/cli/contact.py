"""``vtenv contact``: the contact study of :mod:`vtenv.analysis.contact_study` from the command
line (its files into --out, one line on stdout)."""

from __future__ import annotations

import argparse

from vtenv.analysis.contact_study import (
    AMPLITUDE_STEP_MM,
    MAX_RANGE_MM,
    ContactJob,
    pair_label,
    run_contact,
)
from vtenv.cli.common import number_in


def _gauge(text: str) -> float:
    return number_in(text, 0.5, 2.0, "the track gauge in m, between 0.5 and 2 (e.g. 1.435)")


def _back_to_back(text: str) -> float:
    return number_in(text, 0.4, 2.0, "the wheel back-to-back distance in m (e.g. 1.360)")


def _radius(text: str) -> float:
    return number_in(
        text, 0.1, 1.5, "the nominal rolling radius in m, between 0.1 and 1.5 (e.g. 0.46)"
    )


def _range_mm(text: str) -> float:
    return number_in(
        text,
        AMPLITUDE_STEP_MM - 1e-9,
        MAX_RANGE_MM,
        f"a lateral range in mm, 0.5 to {MAX_RANGE_MM:g}",
    )


def _step_mm(text: str) -> float:
    return number_in(text, 0.0, 5.0, "a lateral step in mm, positive and at most 5 (e.g. 0.1)")


# ------------------------------------------------------------------------------------------------
# The contact pre-processor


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


def register(commands, formatter) -> dict:
    """Add ``contact`` to the subparsers ``commands``; returns its name -> handler."""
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
    return {"contact": _cmd_contact}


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
        f"{pair_label(job, result.inclination_rad)}: lambda_e(3 mm) = {text}, "
        f"b = {result.table.half_contact_distance * 1e3:.1f} mm, "
        f"{len(result.jumps)} contact-point jumps; wrote {args.out}/"
    )
    return 0
