"""``vtenv tune``: a hyperparameter search of :mod:`agents.tune` on Ray Tune (rl, tune extras)."""

from __future__ import annotations

from vtenv.cli.common import check_out

_TUNE_DESCRIPTION = """\
Trains one SB3 agent per trial (vtenv train's function) with hyperparameters drawn from
TUNE.yaml's space (schema: agents/tune.py) on Ray Tune, and writes DIR/trials.csv (a row per
trial: values, status, error, best validation) and DIR/best.json. A failed trial is recorded and
the others go on. Needs the rl and tune extras."""


def register(commands, formatter) -> dict:
    """Add ``tune`` to the subparsers ``commands``; returns its name -> handler."""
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

    return {"tune": _cmd_tune}


def _cmd_tune(args, command):
    from agents.tune import cmd_tune

    check_out(args.out)
    return cmd_tune(args, command)
