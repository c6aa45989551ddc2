"""The agent subcommands of ``vtenv``: ``train``, ``evaluate``, ``speed-sweep``.

``vtenv/cli/agents.py`` holds their argument parsers and calls these functions when a command
runs (the simulator package never imports :mod:`agents` at module level); this package never
imports :mod:`vtenv.cli`. Each returns an exit code; bad input raises
:class:`vtenv.errors.InputError` (exit code 2, nothing run).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from agents.evaluation import (
    BASELINES,
    METRIC_KEYS,
    compare,
    format_table,
    make_baseline,
    plot_representative,
    write_json,
)
from agents.experiment import ExperimentError, load_experiment
from vtenv.errors import InputError

#: The first shipped policy: PPO trained and judged on the rigid track (issue 9).
SHIPPED_POLICY = Path(__file__).resolve().parent / "policies" / "ppo_yaw_damper"
#: The policy of the coupled model (``make demo``): the coupled-track study's choice, trained on
#: the lumped track with randomisation and judged on the flexible track (issue 17;
#: ``vtenv study coupled_track_agents --out DIR --ship agents/policies/coupled_yaw_damper``).
COUPLED_POLICY = Path(__file__).resolve().parent / "policies" / "coupled_yaw_damper"


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def cmd_train(args, command: list[str]) -> int:
    from agents.training import default_run_dir, train

    try:
        experiment = load_experiment(args.experiment)
        experiment = experiment.with_overrides(n_timesteps=args.timesteps, seed=args.seed)
    except ExperimentError as error:
        raise InputError("EXPERIMENT", args.experiment, str(error)) from None
    run_dir = Path(args.out) if args.out else default_run_dir(experiment)
    if (run_dir / "model.zip").exists():
        raise InputError("--out", run_dir, "expected a directory without a trained model.zip")
    info = train(
        experiment,
        run_dir,
        command,
        progress_bar=not args.no_progress,
        log=_log,
    )
    best = info["best_validation"]
    print(
        f"{run_dir}: {info['env_steps']} env steps in {info['wall_time_s']:.0f} s; best "
        f"validation at {best['timesteps']} steps: return {best['mean_return']:.1f}, hunting "
        f"share {best['hunting_share']:.2f}, Y rms {best['lateral_force_rms_kN']:.2f} kN"
    )
    return 0 if info["status"] == "finished" else 1


def _controllers(args, env):
    controllers = {}
    for name in args.baseline or []:
        controllers[name] = make_baseline(name, env)
    if args.policy:
        controllers[args.policy_name] = args.loaded_policy
    return controllers


def _prepare(args):
    """Validate --policy/--baseline/--episodes and build the shared environment."""
    from agents.training import PolicyFileError, TrainedPolicy, make_env

    for name in args.baseline or []:
        if name not in BASELINES:
            raise InputError("--baseline", name, f"expected one of {list(BASELINES)}")
    if len(set(args.baseline or [])) != len(args.baseline or []):
        raise InputError("--baseline", args.baseline, "expected each baseline once")
    if not args.policy and not args.baseline:
        raise InputError("--policy", None, "expected a policy and/or at least one --baseline")
    args.loaded_policy = None
    if args.policy:
        try:
            args.loaded_policy = TrainedPolicy(args.policy)
        except (FileNotFoundError, ExperimentError, PolicyFileError) as error:
            raise InputError("--policy", args.policy, str(error)) from None
        args.policy_name = args.name or args.loaded_policy.experiment.algo
        if args.policy_name in (args.baseline or []):
            raise InputError("--name", args.policy_name, "expected a name unlike the baselines'")
        experiment = args.loaded_policy.experiment
        env_kwargs = args.loaded_policy.env_kwargs
    else:
        try:
            experiment = load_experiment(args.experiment)
        except ExperimentError as error:
            raise InputError("--experiment", args.experiment, str(error)) from None
        env_kwargs = experiment.eval_env_kwargs
    if args.episode_length_s is not None:
        env_kwargs = {**env_kwargs, "episode_length_s": args.episode_length_s}
    seed_start = experiment.test_seed_start if args.seed_start is None else args.seed_start
    seeds = list(range(seed_start, seed_start + args.episodes))
    return experiment, env_kwargs, seeds, make_env


def cmd_evaluate(args, command: list[str]) -> int:
    experiment, env_kwargs, seeds, make_env = _prepare(args)
    if args.speed_kmh is not None:
        env_kwargs = {**env_kwargs, "speed_kmh": args.speed_kmh}
        env_kwargs.pop("speed_range_kmh", None)
    env = make_env(experiment.env_id, env_kwargs)
    controllers = _controllers(args, env)
    _log(
        f"evaluating {', '.join(controllers)} on {experiment.env_id} {env_kwargs}, "
        f"held-out seeds {seeds[0]}..{seeds[-1]}"
    )
    comparison = compare(env, controllers, seeds, log=None if args.quiet else _log)
    env.close()
    print(format_table(comparison))
    markdown = format_table(comparison, markdown=True)
    out = Path(args.out) if args.out else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "comparison.md").write_text(markdown + "\n")
        write_json(comparison, out / "comparison.json")
        plot = plot_representative(comparison, out / "representative_episode.png")
        meta = {
            "command": command,
            "env_id": experiment.env_id,
            "env_kwargs": env_kwargs,
            "seeds": seeds,
            "policy": str(args.policy) if args.policy else None,
        }
        (out / "evaluation.json").write_text(json.dumps(meta, indent=2) + "\n")
        _log(f"wrote {out / 'comparison.md'}, {out / 'comparison.json'}, {plot}")
    print()
    print(markdown)
    if args.json:
        write_json(comparison, args.json)
        _log(f"wrote {args.json}")
    return 0


def critical_speed(speeds: list[float], shares: list[float], threshold: float = 0.5):
    """Lowest swept speed whose hunting share reaches ``threshold`` (None: stable everywhere)."""
    for v, share in zip(speeds, shares, strict=True):
        if share >= threshold:
            return v
    return None


def cmd_speed_sweep(args, command: list[str]) -> int:
    experiment, env_kwargs, seeds, make_env = _prepare(args)
    speeds = sorted(args.speeds)
    if not speeds or any(not (math.isfinite(v) and v > 0) for v in speeds):
        raise InputError("--speeds", args.speeds, "expected positive speeds in km/h")
    results: dict[str, dict] = {}
    for v in speeds:
        kwargs = {**env_kwargs, "speed_kmh": v}
        kwargs.pop("speed_range_kmh", None)
        env = make_env(experiment.env_id, kwargs)
        controllers = _controllers(args, env)
        comparison = compare(env, controllers, seeds)
        env.close()
        for name, m in comparison.metrics.items():
            results.setdefault(name, {})[v] = m
        _log(
            f"{v:.0f} km/h: "
            + ", ".join(
                f"{n} hunting {m['hunting_share']:.2f}" for n, m in comparison.metrics.items()
            )
        )
    summary = {}
    for name, per_speed in results.items():
        shares = [per_speed[v]["hunting_share"] for v in speeds]
        crit = critical_speed(speeds, shares, args.threshold)
        below = [v for v in speeds if crit is None or v < crit]
        summary[name] = {
            "critical_speed_kmh": crit,
            "stable_up_to_kmh": max(below) if below else None,
            "speeds_kmh": speeds,
            "hunting_share": shares,
            "metrics": {f"{v:g}": per_speed[v] for v in speeds},
        }
    header = ["controller", *[f"{v:g}" for v in speeds], "critical speed (km/h)"]
    rows = []
    for name, s in summary.items():
        crit = s["critical_speed_kmh"]
        crit_text = f"{crit:g}" if crit is not None else f"> {speeds[-1]:g}"
        rows.append([name, *[f"{h:.2f}" for h in s["hunting_share"]], crit_text])
    print(f"hunting share per speed (km/h), {len(seeds)} held-out seeds each; critical speed = "
          f"lowest swept speed with a hunting share >= {args.threshold:g}")  # fmt: skip
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for r in rows:
        print("| " + " | ".join(r) + " |")
    data = {
        "command": command,
        "env_id": experiment.env_id,
        "env_kwargs": env_kwargs,
        "seeds": seeds,
        "threshold": args.threshold,
        "controllers": summary,
    }
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(data, indent=2) + "\n")
        _log(f"wrote {args.json}")
    return 0


__all__ = [
    "COUPLED_POLICY",
    "METRIC_KEYS",
    "SHIPPED_POLICY",
    "cmd_evaluate",
    "cmd_speed_sweep",
    "cmd_train",
    "critical_speed",
]


def cmd_study(args, command: list[str]) -> int:
    from agents.study import ShipError, StudyError, load_study, run_study, ship_policy, write_report

    try:
        study = load_study(args.study)
    except StudyError as error:
        raise InputError("STUDY", args.study, str(error)) from None
    out = Path(args.out)
    if args.report_only:
        if not out.is_dir():
            raise InputError("--out", out, "expected the directory of a study that has run")
        report = write_report(study, out)
    else:
        report = run_study(
            study, out, command, log=_log, progress_bar=args.progress, jobs=args.jobs
        )
    print((out / "study.md").read_text())
    written = [out / n for n in ("study.json", "study.md", "learning_curves.png")]
    _log(f"wrote {', '.join(str(p) for p in written if p.is_file())}")  # no curves: no plot
    if args.ship is not None:
        try:
            dest = ship_policy(study, out, args.ship, report)
        except ShipError as error:
            raise InputError("--ship", args.ship, str(error)) from None
        _log(f"shipped {report['shipped']['experiment']} seed {report['shipped']['seed']} "
             f"into {dest}")  # fmt: skip
    return 0
