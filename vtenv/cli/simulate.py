"""``vtenv simulate``: a scenario run by :func:`vtenv.analysis.simulate.simulate_scenario` with a
progress bar, and the short table it prints (:func:`format_simulation_table`)."""

from __future__ import annotations

import argparse
import sys

from vtenv.cli.common import PROG, check_out, positive_seconds
from vtenv.cli.progress import ProgressBar

#: Exit code of a run that stopped: derailed (``SimulationDerailed``) or diverged
#: (``SimulationDiverged``).
EXIT_DIVERGED = 3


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


def register(commands, formatter) -> dict:
    """Add ``simulate`` to the subparsers ``commands``; returns its name -> handler."""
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
        type=positive_seconds,
        default=None,
        metavar="S",
        help="simulated time in s, replacing the scenario's duration_s",
    )
    simulate.add_argument(
        "--quiet", action="store_true", help="no progress bar and no summary table"
    )
    return {"simulate": _cmd_simulate}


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


def _cmd_simulate(args: argparse.Namespace, command: list[str]) -> int:
    from vtenv.analysis.simulate import load_simulation_scenario, simulate_scenario

    out = check_out(args.out)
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
