"""The ``vtenv`` command: one module per command, each parsing its arguments and calling the
library (:mod:`vtenv.analysis`, :mod:`agents`).

Every subcommand is a function of its parsed arguments returning an exit code; :func:`main` maps
bad input to exit code 2 with a one-line message (the argument, its value and what was expected)
and never lets argparse or a traceback end the process on bad input.

======================  ==================================================================
module                  commands
======================  ==================================================================
``cli.contact``         ``contact`` (:mod:`vtenv.analysis.contact_study`)
``cli.demo``            ``demo``
``cli.bench``           ``bench``
``cli.simulate``        ``simulate`` (:func:`vtenv.analysis.simulate.simulate_scenario`)
``cli.animate``         ``animate`` (:mod:`vtenv.analysis.animate`)
``cli.critical_speed``  ``critical-speed`` (:mod:`vtenv.analysis.critical_speed`)
``cli.agents``          ``train``, ``evaluate``, ``speed-sweep``, ``readme-tables`` (:mod:`agents`)
``cli.sweep``           ``sweep`` (:mod:`vtenv.analysis.sweep`)
``cli.tune``            ``tune`` (:mod:`agents.tune`)
======================  ==================================================================

The command modules import :mod:`agents` only inside the functions that run a command, and
:mod:`agents` never imports :mod:`vtenv.cli` (``tests/test_layers.py`` holds both).
"""

from __future__ import annotations

import argparse
import importlib
import sys

from vtenv import __version__
from vtenv.analysis.contact_study import (
    CONICITY_COLUMNS,
    GEOMETRY_COLUMNS,
    ContactJob,
    ContactResult,
    compute_contact,
    contact_files,
    run_contact,
)
from vtenv.analysis.records import write_files
from vtenv.cli import agents, animate, bench, contact, critical_speed, demo, simulate, sweep, tune
from vtenv.cli.common import PROG, InputError, Parser
from vtenv.cli.demo import demo_contact, format_contact_table
from vtenv.cli.progress import ProgressBar
from vtenv.cli.simulate import EXIT_DIVERGED, format_simulation_table

#: Names importable from vtenv.cli since it was one module, now in the library: loaded when
#: first asked for (PEP 562), so that ``vtenv --help`` loads neither numba nor scipy.
_MOVED = {
    "MIN_RECORDS": "vtenv.analysis.simulate",
    "SIMULATE_FILES": "vtenv.analysis.simulate",
    "SimulateOutcome": "vtenv.analysis.simulate",
    "load_simulation_scenario": "vtenv.analysis.simulate",
    "simulate_scenario": "vtenv.analysis.simulate",
    "resolve_vehicle": "vtenv.analysis.critical_speed",
}


def __getattr__(name: str):
    if name in _MOVED:
        return getattr(importlib.import_module(_MOVED[name]), name)
    if name == "_json_bytes":  # vtenv.analysis.sweep_runs's name for it
        return importlib.import_module("vtenv.analysis.records").json_bytes
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: The command modules in the order ``vtenv --help`` lists their commands.
COMMAND_MODULES = (contact, demo, bench, simulate, animate, critical_speed, agents, sweep, tune)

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


def _build() -> tuple[argparse.ArgumentParser, dict]:
    """The parser and command name -> handler (``handler(args, command) -> exit code``)."""
    formatter = argparse.RawDescriptionHelpFormatter
    parser = Parser(prog=PROG, description=_DESCRIPTION, epilog=_EPILOG, formatter_class=formatter)
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", title="commands")
    handlers = {}
    for module in COMMAND_MODULES:
        handlers.update(module.register(commands, formatter))
    return parser, handlers


def build_parser() -> argparse.ArgumentParser:
    """The ``vtenv`` argument parser."""
    return _build()[0]


def main(argv: list[str] | None = None) -> int:
    """Run the ``vtenv`` command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser, handlers = _build()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors (already reported)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    if args.command is None:
        print(
            f"{PROG}: error: choose a command: {', '.join(handlers)} (see {PROG} --help)",
            file=sys.stderr,
        )
        return 2
    command = [PROG, *argv]
    try:
        return handlers[args.command](args, command)
    except InputError as exc:
        print(f"{PROG} {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:
        print(f"{PROG} {args.command}: failed: {exc}", file=sys.stderr)
        return 1


__all__ = [
    "CONICITY_COLUMNS",
    "EXIT_DIVERGED",
    "MIN_RECORDS",
    "ProgressBar",
    "SIMULATE_FILES",
    "ContactJob",
    "ContactResult",
    "GEOMETRY_COLUMNS",
    "InputError",
    "SimulateOutcome",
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
    "simulate_scenario",
    "write_files",
]
