"""``vtenv critical-speed``: the bisection of :mod:`vtenv.analysis.critical_speed` and, with
--linear, the eigenvalue analysis of :mod:`vtenv.analysis.linear_stability`, into --out."""

from __future__ import annotations

import argparse
import dataclasses
import shlex
import sys
from pathlib import Path

import numpy as np

from vtenv import __version__
from vtenv.analysis.contact_study import RAIL_HINT, WHEEL_HINT, with_hint
from vtenv.analysis.records import json_bytes, machine, now_utc, write_files
from vtenv.cli.common import PROG, InputError, check_out, number_in, positive_seconds, speed_kmh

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


def register(commands, formatter) -> dict:
    """Add ``critical-speed`` to the subparsers ``commands``; returns its name -> handler."""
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
        "--low", type=speed_kmh, default=100.0, metavar="KMH", help="lower speed (default 100)"
    )
    critical.add_argument(
        "--high", type=speed_kmh, default=500.0, metavar="KMH", help="upper speed (default 500)"
    )
    critical.add_argument(
        "--tolerance",
        type=speed_kmh,
        default=2.0,
        metavar="KMH",
        help="width of the final bracket (default 2)",
    )
    critical.add_argument(
        "--duration",
        type=positive_seconds,
        default=5.0,
        metavar="S",
        help="simulated time per trial (default 5)",
    )
    critical.add_argument(
        "--perturbation-mm",
        type=lambda text: number_in(text, 0.0, 20.0, "a lateral shift in mm, 0 to 20"),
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
        type=speed_kmh,
        default=10.0,
        metavar="KMH",
        help="speed grid of the linear analysis (default 10)",
    )
    critical.add_argument("--quiet", action="store_true", help="no per-trial lines on stderr")
    return {"critical-speed": _cmd_critical_speed}


def _cmd_critical_speed(args: argparse.Namespace, command: list[str]) -> int:
    from vtenv.analysis import critical_speed as CS
    from vtenv.analysis.critical_speed import resolve_vehicle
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
            raise InputError("--wheel", args.wheel, with_hint(exc, WHEEL_HINT)) from None
        changes["wheel_profile"] = args.wheel
    if args.inclination is not None:
        try:
            P.parse_inclination(args.inclination)
        except (P.ProfileError, ValueError) as exc:
            hint = "a rail inclination (tangent) like 1/40, 1:20, 0.025 or 0, at most 1:5"
            raise InputError("--inclination", args.inclination, with_hint(exc, hint)) from None
        changes["rail_inclination"] = args.inclination
    if args.rail is not None:
        try:
            P.load_rail(args.rail, changes.get("rail_inclination", vehicle.rail_inclination))
        except (P.ProfileError, OSError, ValueError) as exc:
            raise InputError("--rail", args.rail, with_hint(exc, RAIL_HINT)) from None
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
    out = check_out(args.out or Path("results") / "critical_speed" / vehicle.name)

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
            "created_utc": now_utc(),
            "machine": machine(),
            "files": ["critical_speed.json", "critical_speed.png"],
        }
    )
    write_files(
        out,
        {
            "critical_speed.json": json_bytes(record),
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
                   "created_utc": now_utc(), "machine": machine()})  # fmt: skip
    title = f"{vehicle.name}: linear stability on tangent track"
    write_files(
        out,
        {
            "linear_stability.json": json_bytes(record),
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
