"""``vtenv animate``: a ``vtenv simulate`` run (or an evaluate episode) as GIF, MP4 or PNG."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vtenv.cli.common import PROG


def register(commands, formatter) -> dict:
    """Add ``animate`` to the subparsers ``commands``; returns its name -> handler."""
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
    return {"animate": _cmd_animate}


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
