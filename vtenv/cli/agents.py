"""``vtenv train``, ``evaluate``, ``speed-sweep`` and ``readme-tables``: the parsers of the
agents' commands, which run :mod:`agents` (loaded when a command runs: the simulator and the
environment install and run without torch). :mod:`agents` never imports :mod:`vtenv.cli`."""

from __future__ import annotations

import argparse
import sys

from vtenv.cli.common import PROG, number_in, positive_seconds, speed_kmh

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


def _jobs(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number of processes >= 1")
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
        help="classical controller on the same seeds: passive, skyhook, pd or lqr (repeatable)",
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
        type=positive_seconds,
        default=None,
        metavar="S",
        help="simulated time per episode instead of the policy's evaluation length",
    )
    parser.add_argument("--json", default=None, metavar="FILE", help="write the results as JSON")


def register(commands, formatter) -> dict:
    """Add the agents' commands to the subparsers ``commands``; returns their name -> handler."""
    _add_agent_commands(commands, formatter)
    _add_report_command(commands, formatter)
    _add_study_command(commands, formatter)
    return {
        "train": _cmd_train,
        "evaluate": _cmd_evaluate,
        "speed-sweep": _cmd_speed_sweep,
        "readme-tables": _cmd_readme_tables,
        "study": _cmd_study,
    }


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
        "--speed-kmh", type=speed_kmh, default=None, metavar="KMH", help="fixed speed instead"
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
        type=speed_kmh,
        nargs="+",
        required=True,
        metavar="KMH",
        help="speeds in km/h",
    )
    sweep.add_argument(
        "--threshold",
        type=lambda text: number_in(text, 0.0, 1.0, "a hunting share in (0, 1]"),
        default=0.5,
        help="hunting share that marks a speed as unstable (default 0.5)",
    )


def _add_report_command(commands, formatter) -> None:
    tables = commands.add_parser(
        "readme-tables",
        help="write the README's agents comparison, speed-sweep and study tables from their JSON",
        description="Replaces the README's tables between '<!-- vtenv readme-tables: comparison "
        "-->' / 'speed-sweep' / 'study' markers with tables built from the JSON of vtenv "
        "evaluate --json, vtenv speed-sweep --json (several sweep files are merged by speed) "
        "and vtenv study's study.json.",
        formatter_class=formatter,
    )
    tables.add_argument("--evaluate", default=None, metavar="FILE", help="vtenv evaluate JSON")
    tables.add_argument(
        "--sweep", action="append", default=None, metavar="FILE", help="speed-sweep JSON (repeat)"
    )
    tables.add_argument(
        "--study", default=None, metavar="FILE", help="vtenv study's study.json (the study tables)"
    )
    tables.add_argument("--readme", default="README.md", metavar="FILE", help="default README.md")


_STUDY_DESCRIPTION = """\
Trains every experiment of a study file (configs/studies/*.yaml) from each of its training seeds,
evaluates each trained policy and the classical baselines on the same held-out seeds of the
evaluation env (the flexible track) and in the robustness conditions, and writes DIR/study.json,
DIR/study.md (per metric: interquartile mean over training seeds with its 95 % stratified
bootstrap interval, baselines' mean over episodes with theirs; which agents beat which baseline
without overlapping intervals; the robustness tables; wall time and env steps per run) and
DIR/learning_curves.png (validation IQM and band against env steps). A study that stopped goes
on where it was: finished runs and evaluations are kept. --report-only rewrites the report from
what DIR holds. --ship POLICY_DIR copies the shipped policy (of the best experiment, the
training seed with the best validation return) into POLICY_DIR."""


def _add_study_command(commands, formatter) -> None:
    study = commands.add_parser(
        "study",
        help="several algorithms x training seeds, judged with IQM and bootstrap intervals",
        description=_STUDY_DESCRIPTION,
        epilog="example:\n  vtenv study configs/studies/coupled_track_agents.yaml "
        "--out runs/coupled_track_agents",
        formatter_class=formatter,
    )
    study.add_argument(
        "study", metavar="STUDY", help="study YAML, or a built-in name (configs/studies/NAME.yaml)"
    )
    study.add_argument("--out", required=True, metavar="DIR", help="the study directory")
    study.add_argument(
        "--report-only", action="store_true", help="rewrite the report; train nothing"
    )
    study.add_argument("--progress", action="store_true", help="SB3 progress bars while training")
    study.add_argument(
        "--jobs",
        type=_jobs,
        default=1,
        metavar="N",
        help="run the study's units (experiment x seed, the baselines) on N processes "
        "(default 1); each holds a lock, so two invocations never train the same run",
    )
    study.add_argument(
        "--ship",
        default=None,
        metavar="POLICY_DIR",
        help="then copy the report's shipped policy (the best experiment's seed by validation "
        "return) with its run files and a README into POLICY_DIR, e.g. agents/policies/NAME",
    )


def _cmd_study(args, command):
    from agents.commands import cmd_study

    return cmd_study(args, command)


def _cmd_readme_tables(args, command):
    from agents.report import ReportError, update_readme

    try:
        done = update_readme(args.readme, args.evaluate, args.sweep, args.study)
    except ReportError as error:
        print(f"{PROG} readme-tables: error: {error}", file=sys.stderr)
        return 2
    print(f"{args.readme}: rewrote the {' and '.join(done)} table(s)")
    return 0


def _cmd_train(args, command):
    from agents.commands import cmd_train

    return cmd_train(args, command)


def _cmd_evaluate(args, command):
    from agents.commands import cmd_evaluate

    return cmd_evaluate(args, command)


def _cmd_speed_sweep(args, command):
    from agents.commands import cmd_speed_sweep

    return cmd_speed_sweep(args, command)
