"""``vtenv sweep``: a study of :mod:`vtenv.analysis.sweep` (Ray tasks or --serial) into --out."""

from __future__ import annotations

from vtenv.cli.common import check_out

_SWEEP_DESCRIPTION = """\
Runs every run of SWEEP.yaml (a base scenario and the keys swept over a grid or at random;
schema: vtenv/analysis/sweep.py) not done in DIR yet, each as a Ray task on a local cluster (or
--address), and streams one row per finished run into DIR/results.csv (run id, status, error,
the swept keys, summary.json's keys); a run's files go into DIR/runs/RUN_ID/, the plots into
DIR/plots/. Every run is validated before any starts (exit code 2). A failed run is recorded
with its error and run again by the next invocation; exit code 1 when any run is not ok."""


def register(commands, formatter) -> dict:
    """Add ``sweep`` to the subparsers ``commands``; returns its name -> handler."""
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

    return {"sweep": _cmd_sweep}


def _cmd_sweep(args, command):
    from vtenv.analysis.sweep import sweep_command

    check_out(args.out)
    return sweep_command(
        args.sweep,
        args.out,
        address=args.address,
        num_cpus=args.num_cpus,
        serial=args.serial,
        quiet=args.quiet,
        plots=not args.no_plots,
    )
