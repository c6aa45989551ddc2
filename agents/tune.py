"""``vtenv tune``: hyperparameter search for the SB3 agents on Ray Tune, one trial one training.

TUNE.yaml (every key checked before anything starts):

| key | meaning |
|---|---|
| experiment | the base experiment: configs/experiments/NAME.yaml or a path (relative to |
|  | TUNE.yaml) |
| samples | trials drawn from ``space`` (default 4) |
| seed | seed of the search's draws (default 0) |
| n_timesteps | env steps per trial (default 4096: a small budget; replaces the experiment's) |
| metric | key of the trial's best validation to maximise: ``mean_return`` (default), or to |
|  | minimise: ``hunting_share``, ``lateral_force_rms_kN`` (``mode`` follows the key) |
| set | ``{key: value}`` applied to every trial (as ``space`` keys) |
| space | ``{key: DISTRIBUTION}``: ``{uniform|loguniform|randint: [lo, hi]}`` or |
|  | ``{choice: [...]}``; |
|  | a key is a hyperparameter of the experiment's env-id entry (``learning_rate``, ``gamma``, |
|  | ``n_steps``), a dotted env key (``env_kwargs.episode_length_s``), or ``evaluation.KEY`` |
| cpus_per_trial | CPUs Ray reserves for a trial (default: the experiment's n_envs) |

Each trial is :func:`agents.training.train` of the base experiment with the trial's values, into
``DIR/trials/<trial>/`` (config.yaml, run.json, model.zip as ``vtenv train`` writes them); its
metric is that of the training's best validation (held-out seeds, see the experiment's
``evaluation``). Results: ``DIR/trials.csv`` (a row per trial: its values, status, error,
metric, wall time) and ``DIR/best.json`` (the best trial's values and config). A trial that
raises is recorded with its error; the others go on.
"""

from __future__ import annotations

import copy
import csv
import json
import math
import sys
import time
from pathlib import Path

import yaml

from agents.experiment import ExperimentError, experiment_from_mapping, resolve_experiment_path

MAXIMISE = {"mean_return": "max", "hunting_share": "min", "lateral_force_rms_kN": "min"}
KNOWN = (
    "experiment",
    "samples",
    "seed",
    "n_timesteps",
    "metric",
    "set",
    "space",
    "cpus_per_trial",
    "description",
)


class TuneError(ValueError):
    """A TUNE.yaml that cannot run: the message names the key and what was expected."""


def _set(raw: dict, env_id: str, key: str, value) -> None:
    """Set a trial value into the raw experiment mapping (see the module docstring)."""
    parts = key.split(".")
    node = raw if parts[0] == "evaluation" else raw[env_id]
    if parts[0] == "evaluation":
        node = raw.setdefault("evaluation", {})
        parts = parts[1:]
    for part in parts[:-1]:
        child = node.get(part)
        if child is None:
            child = node[part] = {}
        node = child
    node[parts[-1]] = copy.deepcopy(value)


def load_tune(path: str | Path) -> dict:
    """Read and check TUNE.yaml: the study as plain data (base experiment mapping included),
    with every trial's experiment checked for the distributions' end points."""
    from vtenv.analysis.sweep import SweepError, check_distribution, number_text

    path = Path(path)
    if not path.is_file():
        raise TuneError(f"{path}: no such file")
    data = number_text(yaml.safe_load(path.read_text(encoding="utf-8")) or {})
    if not isinstance(data, dict):
        raise TuneError(f"{path}: expected a mapping at the top level")
    unknown = sorted(set(data) - set(KNOWN))
    if unknown:
        raise TuneError(f"{path}: unknown key {unknown[0]!r}: expected one of {list(KNOWN)}")
    spec = data.get("experiment")
    if not isinstance(spec, str):
        raise TuneError(f"{path}: experiment: expected an experiment name or YAML path")
    candidate = path.parent / spec
    try:
        source = candidate if candidate.is_file() else resolve_experiment_path(spec)
    except ExperimentError as error:
        raise TuneError(f"{path}: experiment = {spec!r}: {error}") from None
    raw = yaml.safe_load(Path(source).read_text(encoding="utf-8"))
    try:
        base = experiment_from_mapping(raw, str(source))
    except ExperimentError as error:
        raise TuneError(f"{path}: experiment: {error}") from None
    for key, default, low in (("samples", 4, 1), ("seed", 0, 0), ("n_timesteps", 4096, 1)):
        value = data.get(key, default)
        if not (isinstance(value, int) and not isinstance(value, bool) and value >= low):
            raise TuneError(f"{path}: {key} = {value!r}: expected an integer >= {low}")
        data[key] = value
    metric = data.get("metric", "mean_return")
    if metric not in MAXIMISE:
        raise TuneError(f"{path}: metric = {metric!r}: expected one of {list(MAXIMISE)}")
    space = data.get("space") or {}
    fixed = data.get("set") or {}
    if not isinstance(space, dict) or not space:
        raise TuneError(f"{path}: space: expected a mapping of at least one key")
    if not isinstance(fixed, dict):
        raise TuneError(f"{path}: set: expected a mapping")
    for key, dist in space.items():
        try:
            check_distribution(key, dist, f"{path}: space")
        except SweepError as error:
            raise TuneError(str(error).replace(".parameters.", ".")) from None
    cpus = data.get("cpus_per_trial", base.n_envs)
    if not (isinstance(cpus, int | float) and not isinstance(cpus, bool) and cpus > 0):
        raise TuneError(f"{path}: cpus_per_trial = {cpus!r}: expected a positive number")
    # every end point of every distribution must give a valid experiment (checked now)
    for key, dist in space.items():
        ((name, args),) = dist.items()
        for value in args:
            trial = {
                k: (d["choice"][0] if "choice" in d else d[next(iter(d))][0])
                for k, d in space.items()
            }
            trial[key] = value
            try:
                experiment_for(raw, base.env_id, {**fixed, **trial}, data["n_timesteps"], source)
            except (ExperimentError, KeyError, TypeError, ValueError) as error:
                raise TuneError(f"{path}: space.{key} = {value!r}: {error}") from None
    return {
        "source": str(path),
        "experiment_source": str(source),
        "raw": raw,
        "env_id": base.env_id,
        "algo": base.algo,
        "samples": data["samples"],
        "seed": data["seed"],
        "n_timesteps": data["n_timesteps"],
        "metric": metric,
        "mode": MAXIMISE[metric],
        "set": fixed,
        "space": space,
        "cpus_per_trial": cpus,
    }


def experiment_for(raw: dict, env_id: str, values: dict, n_timesteps: int, source) -> object:
    """The validated Experiment of the base mapping ``raw`` with a trial's ``values``."""
    raw = copy.deepcopy(raw)
    for key, value in values.items():
        _set(raw, env_id, key, value)
    raw[env_id]["n_timesteps"] = n_timesteps
    experiment = experiment_from_mapping(raw, f"{source} (trial)")
    if env_id.startswith("vtenv/"):  # the env's own checks of its keys, before any trial
        from vtenv.env.config import EnvConfig

        EnvConfig.from_mapping(experiment.env_kwargs)
        EnvConfig.from_mapping(experiment.eval_env_kwargs)
    return experiment


def _tune_space(space: dict):
    from ray import tune

    out = {}
    for key, dist in space.items():
        ((name, args),) = dist.items()
        if name == "choice":
            out[key] = tune.choice(args)
        elif name == "uniform":
            out[key] = tune.uniform(*args)
        elif name == "loguniform":
            out[key] = tune.loguniform(*args)
        else:
            out[key] = tune.randint(int(args[0]), int(args[1]) + 1)
    return out


def _trainable(study: dict, out: str):
    """The Tune function trainable: trains one trial and reports its best validation."""

    def trial(config: dict) -> None:
        from ray import tune

        from agents.training import train

        context = tune.get_context()
        name = context.get_trial_name() or context.get_trial_id()
        run_dir = Path(out) / "trials" / name
        started = time.perf_counter()
        values = {**study["set"], **config}
        row = {"trial": name, "status": "error", "error": None, **config}
        try:
            experiment = experiment_for(
                study["raw"],
                study["env_id"],
                values,
                study["n_timesteps"],
                study["experiment_source"],
            )
            info = train(
                experiment,
                run_dir,
                ["vtenv", "tune", study["source"]],
                progress_bar=False,
                log=lambda message: None,
            )
            best = info["best_validation"]
            row.update(status=info["status"], **{k: best.get(k) for k in MAXIMISE})
            row["best_timesteps"] = best.get("timesteps")
        except Exception as error:  # noqa: BLE001 -- a failed trial is a row; the others go on
            row["error"] = f"{type(error).__name__}: {error}"
        row["wall_s"] = round(time.perf_counter() - started, 3)
        metric = row.get(study["metric"])
        if metric is None or not math.isfinite(metric):
            metric = -math.inf if study["mode"] == "max" else math.inf
        tune.report({**row, "metric": metric, "trial_status": row["status"]})

    return trial


def run_tune(study: dict, out: str | Path, address: str | None = None, num_cpus=None) -> dict:
    """Run the search on Ray Tune; writes DIR/trials.csv and DIR/best.json; returns best.json."""
    try:
        import ray
        from ray import tune
    except ImportError:
        raise RuntimeError(
            "vtenv tune needs Ray Tune and the rl extra: pip install -e '.[rl,tune]'"
        ) from None
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    started_here = not ray.is_initialized()
    if started_here:
        kwargs = {"log_to_driver": False}
        if address is None:
            kwargs.update(include_dashboard=False, num_cpus=num_cpus)
        ray.init(address=address, **kwargs)
    try:
        from ray.tune.search.basic_variant import BasicVariantGenerator

        trainable = tune.with_resources(
            _trainable(study, str(out)), {"cpu": study["cpus_per_trial"]}
        )
        tuner = tune.Tuner(
            trainable,
            param_space=_tune_space(study["space"]),
            tune_config=tune.TuneConfig(
                metric="metric",
                mode=study["mode"],
                num_samples=study["samples"],
                search_alg=BasicVariantGenerator(random_state=study["seed"]),
            ),
            run_config=tune.RunConfig(
                name="tune", storage_path=str(out / "ray_results"), verbose=1
            ),
        )
        results = tuner.fit()
    finally:
        if started_here:
            ray.shutdown()
    rows = []
    for result in results:
        metrics = dict(result.metrics or {})
        row = {k: metrics.get(k) for k in ("trial", "trial_status", "error", "wall_s")}
        row.update({k: metrics.get(k, (result.config or {}).get(k)) for k in study["space"]})
        row.update({k: metrics.get(k) for k in (*MAXIMISE, "best_timesteps")})
        if result.error is not None:
            row["trial_status"], row["error"] = "error", str(result.error)[:2000]
        rows.append(row)
    columns = list(dict.fromkeys(k for row in rows for k in row))
    with open(out / "trials.csv", "w", newline="", encoding="utf-8") as stream:
        writer = csv.DictWriter(stream, columns)
        writer.writeheader()
        writer.writerows(rows)
    good = [r for r in rows if r.get(study["metric"]) is not None and r.get("error") is None]
    sign = 1 if study["mode"] == "max" else -1
    best = max(good, key=lambda r: sign * r[study["metric"]]) if good else None
    report = {
        "metric": study["metric"],
        "mode": study["mode"],
        "samples": study["samples"],
        "n_timesteps": study["n_timesteps"],
        "best": best,
        "best_values": None
        if best is None
        else {**study["set"], **{k: best[k] for k in study["space"]}},
        "failed": sum(r.get("error") is not None for r in rows),
    }
    (out / "best.json").write_text(json.dumps(report, indent=2, default=str) + "\n")
    return report


def cmd_tune(args, command: list[str]) -> int:
    from vtenv.errors import InputError

    try:
        study = load_tune(args.tune)
    except TuneError as error:
        raise InputError("TUNE.yaml", args.tune, str(error)) from None
    report = run_tune(study, args.out, address=args.address, num_cpus=args.num_cpus)
    best = report["best"]
    if best is None:
        print(
            f"vtenv tune: no trial finished ({report['failed']} failed); see {args.out}/trials.csv",
            file=sys.stderr,
        )
        return 1
    print(
        f"best of {report['samples']} trials ({report['metric']}, {report['mode']}): "
        f"{best[report['metric']]:.4g} with {report['best_values']}; {args.out}/trials.csv"
    )
    return 0 if report["failed"] == 0 else 1


__all__ = ["TuneError", "cmd_tune", "experiment_for", "load_tune", "run_tune"]
