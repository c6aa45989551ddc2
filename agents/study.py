"""Multi-seed studies of yaw-damper agents with statistics a reviewer accepts (issue 17).

A study trains every experiment (an algorithm with its hyperparameters and training env) from
several seeds, evaluates each trained policy and the classical baselines on the same held-out
seeds of an evaluation env (the flexible track), and reports, per metric, the interquartile mean
over training seeds with its 95 % stratified-bootstrap interval (:mod:`agents.statistics`),
learning curves with their bands, wall time and env steps; then a robustness table: every
controller in conditions outside the training range. A study file (``configs/studies/``)::

    name: coupled_track_agents
    experiments: [ppo_coupled, sac_coupled, tqc_coupled]   # names or YAML paths
    seeds: [1, 2, 3, 4, 5]          # training seeds of every experiment
    timesteps: null                 # optional: n_timesteps of every experiment instead
    evaluation:
      episodes: 10                  # held-out seeds seed_start .. seed_start + episodes - 1
      seed_start: 100000
      policy: best                  # best/ (the validation's choice) or final
      baselines: [passive, skyhook]
      env_kwargs: {track: flexible, speed_range_kmh: null, speed_kmh: 400}  # None removes a key
    robustness:                     # condition name -> env_kwargs over the evaluation's
      speed_460: {speed_kmh: 460}
      noise_0.05: {observation_noise: 0.05}
    metrics: [lateral_force_rms_kN, frame_accel_rms_ms2, safety_stops]   # the report's
    bootstrap: {confidence: 0.95, reps: 2000, seed: 0}

Layout of the study directory (every piece is skipped when already there, so a study that
stopped goes on where it was; the report is rewritten from what exists):

* ``runs/<experiment>/seed_<s>/``: the ``vtenv train`` run directory, plus ``heldout.json``
  (pooled and per-episode metrics on the held-out seeds) and ``robustness_<condition>.json``;
* ``baselines/heldout.json``, ``baselines/robustness_<condition>.json``;
* ``study.json``, ``study.md``: the estimates, the ranking and the shipped choice;
  ``learning_curves.png``.

Ranking and shipping: only an experiment with every training seed evaluated is ranked (by the
IQM of the first metric). The shipped policy is, of the best experiment, the training seed with
the best validation return (never the held-out seeds); it is judged like a baseline, by the mean
over the held-out episodes, against each baseline. ``vtenv study ... --ship DIR`` copies it with
its run files, results and a README (:func:`ship_policy`).

Statistics: an agent's score for a metric is its run's pooled value over the held-out episodes
(what ``vtenv evaluate`` reports; ``safety_stops`` as a share of the episodes); the estimate is
the IQM over training seeds and its interval resamples the seeds. A baseline has no training
seed: its estimate is the mean over the held-out episodes (each episode's own value) and its
interval resamples the episodes. Non-overlapping intervals are the comparison the issue asks
for; the report says which pairs overlap.
"""

from __future__ import annotations

import copy
import json
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from agents.experiment import (
    EXPERIMENTS_DIR,
    Experiment,
    ExperimentError,
    load_experiment,
    resolve_yaml,
)
from agents.statistics import Estimate, curve_bands, interval_estimate

#: Directory of the built-in study files.
STUDIES_DIR = EXPERIMENTS_DIR.parent / "studies"
STUDY_KEYS = ("name", "description", "experiments", "seeds", "timesteps", "evaluation",
              "robustness", "metrics", "bootstrap")  # fmt: skip
EVALUATION_KEYS = ("episodes", "seed_start", "policy", "baselines", "env_kwargs")
BOOTSTRAP_KEYS = ("confidence", "reps", "seed")
#: The report's metrics by default: the issue's two, and the safety stops.
DEFAULT_METRICS = ("lateral_force_rms_kN", "frame_accel_rms_ms2", "safety_stops",
                   "hunting_share", "derailment_quotient_2m_max")  # fmt: skip
#: Counts over a run's episodes: reported as a share of the episodes, for agents (the pooled
#: count over the held-out episodes, divided by their number) and baselines (the mean of each
#: episode's 0 or 1) alike.
COUNT_METRICS = ("safety_stops",)
#: Learning-curve keys of evaluations.json plotted with their bands.
CURVE_KEYS = ("mean_return", "lateral_force_rms_kN")


class StudyError(ValueError):
    """A study file that cannot run: names the key, the value and what was expected."""


@dataclass(frozen=True)
class Study:
    name: str
    experiments: tuple[Experiment, ...]
    seeds: tuple[int, ...]
    episodes: int
    seed_start: int
    policy: str
    baselines: tuple[str, ...]
    env_kwargs: dict
    robustness: dict = field(default_factory=dict)
    metrics: tuple[str, ...] = DEFAULT_METRICS
    confidence: float = 0.95
    reps: int = 2000
    bootstrap_seed: int = 0
    description: str = ""
    source: str = "<mapping>"

    @property
    def heldout_seeds(self) -> list[int]:
        return list(range(self.seed_start, self.seed_start + self.episodes))

    def experiment_name(self, experiment: Experiment) -> str:
        return Path(experiment.source).stem if experiment.source else experiment.algo

    def run_dir(self, out: Path, experiment: Experiment, seed: int) -> Path:
        """The training run of ``experiment`` from ``seed`` in study directory ``out``."""
        return out / "runs" / self.experiment_name(experiment) / f"seed_{seed}"

    def evaluation_env_kwargs(self, experiment: Experiment | None, condition: dict | None = None):
        """The evaluation env: the experiment's validation env (or, for the baselines, the
        first experiment's) with the study's overrides, then the condition's; None removes."""
        base = (experiment or self.experiments[0]).eval_env_kwargs
        merged = {**base, **self.env_kwargs, **(condition or {})}
        return {k: v for k, v in merged.items() if v is not None}


def _ints(value, where: str, minimum: int = 0) -> tuple[int, ...]:
    if not isinstance(value, list) or not value:
        raise StudyError(f"{where} = {value!r}: expected a list of integers")
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
            raise StudyError(f"{where}: {v!r} is not an integer >= {minimum}")
        out.append(v)
    if len(set(out)) != len(out):
        raise StudyError(f"{where} = {value!r}: expected each value once")
    return tuple(out)


def study_from_mapping(raw: Any, source: str = "<mapping>") -> Study:
    """Validate a parsed study file; every env is built once to check its options."""
    from agents.evaluation import BASELINES, METRIC_KEYS, SAFETY_KEYS

    if not isinstance(raw, dict):
        raise StudyError(f"{source}: expected a mapping at the top level")
    for key in raw:
        if key not in STUDY_KEYS:
            raise StudyError(f"{source}: unknown key {key!r}: expected one of {list(STUDY_KEYS)}")
    name = raw.get("name") or Path(source).stem
    experiments = raw.get("experiments")
    if not isinstance(experiments, list) or not experiments:
        raise StudyError(f"{source}: experiments = {experiments!r}: expected a list of names")
    seeds = _ints(raw.get("seeds"), f"{source}: seeds")
    timesteps = raw.get("timesteps")
    loaded = []
    for spec in experiments:
        try:
            experiment = load_experiment(spec)
            experiment = experiment.with_overrides(n_timesteps=timesteps)
        except ExperimentError as error:
            raise StudyError(f"{source}: experiments: {error}") from None
        loaded.append(experiment)
    stems = [Path(e.source).stem for e in loaded]
    if len(set(stems)) != len(stems):
        raise StudyError(f"{source}: experiments = {experiments!r}: expected distinct names")
    evaluation = raw.get("evaluation") or {}
    if not isinstance(evaluation, dict):
        raise StudyError(f"{source}: evaluation = {evaluation!r}: expected a mapping")
    for key in evaluation:
        if key not in EVALUATION_KEYS:
            raise StudyError(
                f"{source}: evaluation: unknown key {key!r}: expected one of "
                f"{list(EVALUATION_KEYS)}"
            )
    episodes = _ints([evaluation.get("episodes", 10)], f"{source}: evaluation.episodes", 1)[0]
    seed_start = _ints([evaluation.get("seed_start", 100_000)],
                       f"{source}: evaluation.seed_start")[0]  # fmt: skip
    for experiment in loaded:
        training = set(range(experiment.seed, experiment.seed + experiment.n_envs))
        held = set(range(seed_start, seed_start + episodes))
        if held & set(experiment.evaluation.seeds) or held & training:
            raise StudyError(
                f"{source}: evaluation.seed_start = {seed_start}: the held-out seeds overlap "
                f"{Path(experiment.source).stem}'s validation or training seeds"
            )
    policy = evaluation.get("policy", "best")
    if policy not in ("best", "final"):
        raise StudyError(f"{source}: evaluation.policy = {policy!r}: expected best or final")
    baselines = tuple(evaluation.get("baselines", ["passive", "skyhook"]))
    for b in baselines:
        if b not in BASELINES:
            raise StudyError(f"{source}: evaluation.baselines: {b!r}: expected one of "
                             f"{list(BASELINES)}")  # fmt: skip
    env_kwargs = evaluation.get("env_kwargs") or {}
    robustness = raw.get("robustness") or {}
    if not isinstance(env_kwargs, dict) or not isinstance(robustness, dict):
        raise StudyError(f"{source}: evaluation.env_kwargs and robustness: expected mappings")
    metrics = tuple(raw.get("metrics", DEFAULT_METRICS))
    known = (*METRIC_KEYS, *SAFETY_KEYS)
    for m in metrics:
        if m not in known:
            raise StudyError(f"{source}: metrics: {m!r}: expected one of {list(known)}")
    boot = raw.get("bootstrap") or {}
    for key in boot:
        if key not in BOOTSTRAP_KEYS:
            raise StudyError(f"{source}: bootstrap: unknown key {key!r}: expected one of "
                             f"{list(BOOTSTRAP_KEYS)}")  # fmt: skip
    study = Study(name=str(name), experiments=tuple(loaded), seeds=seeds, episodes=episodes,
                  seed_start=seed_start, policy=policy, baselines=baselines,
                  env_kwargs=dict(env_kwargs), robustness=copy.deepcopy(robustness),
                  metrics=metrics, confidence=float(boot.get("confidence", 0.95)),
                  reps=int(boot.get("reps", 2000)), bootstrap_seed=int(boot.get("seed", 0)),
                  description=str(raw.get("description", "")), source=source)  # fmt: skip
    _check_envs(study)
    return study


def _check_envs(study: Study) -> None:
    """Every evaluation and robustness env's options, validated before anything runs."""
    from vtenv.env.config import EnvConfig

    conditions = {"evaluation": None, **{f"robustness.{k}": v for k, v in study.robustness.items()}}
    for experiment in study.experiments:
        for where, condition in conditions.items():
            if condition is not None and not isinstance(condition, dict):
                raise StudyError(f"{study.source}: {where} = {condition!r}: expected a mapping")
            kwargs = study.evaluation_env_kwargs(experiment, condition)
            try:
                EnvConfig.from_mapping(kwargs).resolve_scenario()
            except ValueError as error:
                raise StudyError(f"{study.source}: {where} env_kwargs {kwargs}: {error}") from None


def resolve_study_path(spec: str | Path) -> Path:
    """A YAML path, or a built-in study name (``configs/studies/<name>.yaml``)."""
    return resolve_yaml(spec, STUDIES_DIR, "study", StudyError)


def load_study(spec: str | Path) -> Study:
    path = resolve_study_path(spec)
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise StudyError(f"{path}: not valid YAML ({error})") from None
    return study_from_mapping(raw, source=str(path))


# --- running -----------------------------------------------------------------------------------
def _episode_metrics(comparison) -> dict:
    """Pooled metrics and each episode's own, per controller, as JSON-ready values."""
    from agents.evaluation import _finite, aggregate

    out = {}
    for name, episodes in comparison.episodes.items():
        pooled = aggregate(episodes)
        out[name] = {
            "pooled": {k: _finite(v) for k, v in pooled.items()},
            "episodes": [{k: _finite(v) for k, v in aggregate([e]).items()} for e in episodes],
        }
    return out


def _evaluate(study: Study, make_controllers, env_kwargs: dict) -> dict:
    """The controllers ``make_controllers(env)`` gives, on the held-out seeds of one env."""
    from agents.evaluation import compare
    from agents.training import make_env

    env = make_env(study.experiments[0].env_id, env_kwargs)
    try:
        comparison = compare(env, make_controllers(env), study.heldout_seeds)
    finally:
        env.close()
    return {"env_kwargs": env_kwargs, "seeds": study.heldout_seeds,
            "controllers": _episode_metrics(comparison)}  # fmt: skip


def result_file(label: str) -> str:
    """The file of an evaluation: "heldout", or the robustness condition ``label``."""
    return "heldout.json" if label == "heldout" else f"robustness_{label}.json"


def _write_json(path: Path, data) -> None:
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    tmp.replace(path)  # never a half-written file


def run_study(study: Study, out: str | Path, command: list[str] | None = None, log=None,
              progress_bar: bool = False) -> dict:  # fmt: skip
    """Train, evaluate and report ``study`` into ``out`` (module docstring); returns the report."""
    from agents.evaluation import make_baseline
    from agents.training import TrainedPolicy, train

    log = log or (lambda message: print(message, file=sys.stderr))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    command = command or ["vtenv", "study", study.source, "--out", str(out)]
    (out / "study.yaml").write_text(yaml.safe_dump(_resolved(study), sort_keys=False))
    conditions = {"heldout": None, **study.robustness}
    for experiment in study.experiments:
        for seed in study.seeds:
            run_dir = study.run_dir(out, experiment, seed)
            info_path = run_dir / "run.json"
            finished = info_path.is_file() and (
                json.loads(info_path.read_text()).get("status") == "finished"
            )
            if not finished:
                if run_dir.exists():  # an interrupted run starts again from nothing
                    shutil.rmtree(run_dir)
                train(experiment.with_overrides(seed=seed), run_dir, command,
                      progress_bar=progress_bar, log=log)  # fmt: skip
            policy_dir = run_dir / "best" if study.policy == "best" else run_dir
            for label, condition in conditions.items():
                path = run_dir / result_file(label)
                if path.is_file():
                    continue
                policy = TrainedPolicy(policy_dir)
                kwargs = study.evaluation_env_kwargs(experiment, condition)
                log(f"{study.experiment_name(experiment)} seed {seed}: {label} on {kwargs}")
                _write_json(path, _evaluate(study, lambda env, p=policy: {"agent": p}, kwargs))
    base_dir = out / "baselines"
    base_dir.mkdir(exist_ok=True)
    for label, condition in conditions.items():
        path = base_dir / result_file(label)
        kwargs = study.evaluation_env_kwargs(None, condition)
        done = json.loads(path.read_text()) if path.is_file() else None
        if done is not None and (
            done["env_kwargs"] != kwargs or done["seeds"] != study.heldout_seeds
        ):
            done = None  # another evaluation env or other seeds: evaluate all again
        names = [n for n in study.baselines if done is None or n not in done["controllers"]]
        if not names:
            continue
        log(f"baselines {names}: {label} on {kwargs}")  # a baseline added later: only it
        baselines = lambda env, names=names: {n: make_baseline(n, env) for n in names}  # noqa: E731
        result = _evaluate(study, baselines, kwargs)
        if done is not None:
            result["controllers"] = {**done["controllers"], **result["controllers"]}
        _write_json(path, result)
    return write_report(study, out)


def _resolved(study: Study) -> dict:
    return {
        "name": study.name,
        "description": study.description,
        "experiments": [e.source for e in study.experiments],
        "seeds": list(study.seeds),
        "evaluation": {
            "episodes": study.episodes,
            "seed_start": study.seed_start,
            "policy": study.policy,
            "baselines": list(study.baselines),
            "env_kwargs": study.env_kwargs,
        },  # fmt: skip
        "robustness": study.robustness,
        "metrics": list(study.metrics),
        "bootstrap": {
            "confidence": study.confidence,
            "reps": study.reps,
            "seed": study.bootstrap_seed,
        },  # fmt: skip
    }


# --- report ------------------------------------------------------------------------------------
def _metric(values: dict, key: str) -> float | None:
    value = values.get(key)
    return None if value is None else float(value)


def _estimates(study: Study, out: Path, label: str) -> dict:
    """controller -> metric -> Estimate dict, for the held-out set or a robustness condition."""
    name = result_file(label)
    result: dict = {}
    for experiment in study.experiments:
        scores: dict[str, list[float]] = {m: [] for m in study.metrics}
        runs = 0
        for seed in study.seeds:
            path = study.run_dir(out, experiment, seed) / name
            if not path.is_file():
                continue
            runs += 1
            data = json.loads(path.read_text())
            pooled = data["controllers"]["agent"]["pooled"]
            for m in study.metrics:
                value = _metric(pooled, m)
                if value is not None:
                    if m in COUNT_METRICS:
                        value /= len(data["seeds"])
                    scores[m].append(value)
        if runs:
            result[study.experiment_name(experiment)] = {
                m: interval_estimate(
                    v,
                    statistic="iqm",
                    confidence=study.confidence,
                    reps=study.reps,
                    seed=study.bootstrap_seed,
                ).as_dict()
                for m, v in scores.items()
                if v  # fmt: skip
            }
    path = out / "baselines" / name
    if path.is_file():
        for baseline, data in json.loads(path.read_text())["controllers"].items():
            result[baseline] = _episode_estimates(study, data["episodes"])
    return result


def _runs_summary(study: Study, out: Path) -> dict:
    summary = {}
    for experiment in study.experiments:
        rows = []
        for seed in study.seeds:
            path = study.run_dir(out, experiment, seed) / "run.json"
            if path.is_file():
                info = json.loads(path.read_text())
                rows.append({"seed": seed, "status": info.get("status"),
                             "wall_time_s": info.get("wall_time_s"),
                             "env_steps": info.get("env_steps")})  # fmt: skip
        summary[study.experiment_name(experiment)] = rows
    return summary


def _curves(study: Study, out: Path) -> dict:
    bands = {}
    for experiment in study.experiments:
        name = study.experiment_name(experiment)
        per_key: dict[str, list] = {k: [] for k in CURVE_KEYS}
        for seed in study.seeds:
            path = study.run_dir(out, experiment, seed) / "evaluations.json"
            if not path.is_file():
                continue
            history = json.loads(path.read_text())
            steps = [h["timesteps"] for h in history]
            for key in CURVE_KEYS:
                per_key[key].append((steps, [float(h[key]) for h in history]))
        bands[name] = {}
        for key, curves in per_key.items():
            if curves:
                try:
                    band = curve_bands(curves, confidence=study.confidence, reps=500,
                                       seed=study.bootstrap_seed)  # fmt: skip
                except ValueError:
                    continue
                bands[name][key] = {k: (v.tolist() if hasattr(v, "tolist") else v)
                                    for k, v in band.items()}  # fmt: skip
    return bands


def _separations(estimates: dict, metrics, agents, baselines) -> list[dict]:
    """Each agent against each baseline: whether its interval lies wholly below the baseline's
    (every metric of the report is better smaller: forces, accelerations, stops, hunting)."""
    rows = []
    for agent in agents:
        for baseline in baselines:
            for m in metrics:
                a, b = estimates.get(agent, {}).get(m), estimates.get(baseline, {}).get(m)
                if a is None or b is None:
                    continue
                rows.append({"agent": agent, "baseline": baseline, "metric": m,
                             "agent_better_without_overlap": a["high"] < b["low"],
                             "overlap": Estimate(**a).overlaps(Estimate(**b))})  # fmt: skip
    return rows


def _validation_best(run_dir: Path) -> float | None:
    """The best validation mean return of a run (what chose its best/ policy)."""
    path = run_dir / "evaluations.json"
    if not path.is_file():
        return None
    history = json.loads(path.read_text())
    return max((float(h["mean_return"]) for h in history), default=None)


def _episode_estimates(study: Study, episodes: list[dict]) -> dict:
    """metric -> the mean over held-out episodes and its interval resampling the episodes."""
    out = {}
    for m in study.metrics:
        values = [v for v in (_metric(e, m) for e in episodes) if v is not None]
        if values:
            out[m] = interval_estimate(
                values, statistic="mean", confidence=study.confidence, reps=study.reps,
                seed=study.bootstrap_seed,
            ).as_dict()  # fmt: skip
    return out


def _shipped(study: Study, out: Path, best_agent: str | None, heldout: dict) -> dict | None:
    """The one policy to ship: of the best experiment (by held-out IQM), the training seed with
    the best validation return. The held-out seeds never choose it (they would flatter it); it
    is then judged like a baseline, by the mean over the held-out episodes and an interval that
    resamples them, against each baseline, with its safety stops on the seeds where passive ran
    without one."""
    experiment = next((e for e in study.experiments
                       if study.experiment_name(e) == best_agent), None)  # fmt: skip
    if experiment is None:
        return None
    scored = [(score, seed) for seed in study.seeds
              if (score := _validation_best(study.run_dir(out, experiment, seed))) is not None
              and (study.run_dir(out, experiment, seed) / "heldout.json").is_file()]  # fmt: skip
    if not scored:
        return None
    score, seed = max(scored, key=lambda t: (t[0], -t[1]))
    run_dir = study.run_dir(out, experiment, seed)
    data = json.loads((run_dir / "heldout.json").read_text())
    episodes = data["controllers"]["agent"]["episodes"]
    estimates = _episode_estimates(study, episodes)
    separation = _separations({"shipped": estimates, **heldout}, study.metrics, ["shipped"],
                              study.baselines)  # fmt: skip
    stops_where_passive_stable = None
    path = out / "baselines" / result_file("heldout")
    if path.is_file():
        passive = json.loads(path.read_text())["controllers"].get("passive")
        if passive is not None:
            stops_where_passive_stable = sum(
                1 for a, p in zip(episodes, passive["episodes"], strict=True)
                if p.get("safety_stops", 0) == 0 and a.get("safety_stops", 0) > 0)  # fmt: skip
    name = study.experiment_name(experiment)
    return {
        "experiment": name,
        "seed": seed,
        "run_dir": str(run_dir.relative_to(out)),
        "policy": study.policy,
        "selected_by": "best validation mean return of the experiment's training seeds "
        f"({score:.1f}); the held-out seeds do not choose",
        "heldout": estimates,
        "separation": separation,
        "safety_stops_where_passive_stable": stops_where_passive_stable,
        "reproduce": f"vtenv train {name} --seed {seed} --out runs/{name}_seed{seed}",
    }


def write_report(study: Study, out: str | Path) -> dict:
    """study.json, study.md and learning_curves.png from what ``out`` holds."""
    out = Path(out)
    agents = [study.experiment_name(e) for e in study.experiments]
    heldout = _estimates(study, out, "heldout")
    robustness = {label: _estimates(study, out, label) for label in study.robustness}
    primary = study.metrics[0]
    # only an experiment with every training seed evaluated competes: one lucky seed of an
    # unfinished experiment must not outrank five
    complete = [a for a in agents
                if heldout.get(a, {}).get(primary, {}).get("runs") == len(study.seeds)]  # fmt: skip
    ranked = sorted(complete, key=lambda a: heldout[a][primary]["value"])
    report = {
        "name": study.name,
        "evaluation_env_kwargs": study.evaluation_env_kwargs(None),
        "heldout_seeds": study.heldout_seeds,
        "training_seeds": list(study.seeds),
        "statistics": {
            "agents": "IQM over training seeds, percentile bootstrap over seeds",
            "baselines": "mean over held-out episodes, bootstrap over episodes",
            "confidence": study.confidence,
            "reps": study.reps,
        },  # fmt: skip
        "heldout": heldout,
        "separation": _separations(heldout, study.metrics, agents, study.baselines),
        "robustness": robustness,
        "runs": _runs_summary(study, out),
        "best_agent": ranked[0] if ranked else None,
        "incomplete_agents": [a for a in agents if a not in complete],
        "shipped": _shipped(study, out, ranked[0] if ranked else None, heldout),
        "learning_curves": _curves(study, out),
    }
    _write_json(out / "study.json", report)
    (out / "study.md").write_text(format_report(report, study) + "\n")
    plot_learning_curves(report, out / "learning_curves.png")
    return report


#: Files of a run copied into a shipped policy directory beside its policy files.
SHIPPED_RUN_FILES = ("run.json", "evaluations.json")


def ship_policy(
    study: Study, out: str | Path, dest: str | Path, report: dict | None = None
) -> Path:
    """Copy the report's shipped policy into ``dest`` (e.g. ``agents/policies/NAME``): the
    policy files of its run's ``best/`` (or final) directory, the run's run.json and
    evaluations.json, its held-out and robustness results under ``study/``, command.txt (the
    command that trains it again) and a README naming the study, the choice and its numbers.
    ``dest`` is replaced whole, written beside it first, so a failed copy leaves the old one."""
    out, dest = Path(out), Path(dest)
    report = report if report is not None else json.loads((out / "study.json").read_text())
    shipped = report.get("shipped")
    if not shipped:
        raise StudyError(f"{out}: the study has no shipped policy yet (no finished run of its "
                         "best experiment with a held-out evaluation)")  # fmt: skip
    run_dir = out / shipped["run_dir"]
    policy_dir = run_dir / "best" if shipped["policy"] == "best" else run_dir
    tmp = dest.with_name(dest.name + ".tmp")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    for name in ("model.zip", "vecnormalize.pkl", "config.yaml"):
        if (policy_dir / name).is_file():
            shutil.copy2(policy_dir / name, tmp / name)
    for name in SHIPPED_RUN_FILES:
        shutil.copy2(run_dir / name, tmp / name)
    (tmp / "study").mkdir()
    for label in ("heldout", *study.robustness):
        path = run_dir / result_file(label)
        if path.is_file():
            shutil.copy2(path, tmp / "study" / path.name)
    (tmp / "command.txt").write_text(shipped["reproduce"] + "\n")
    (tmp / "README.md").write_text(_shipped_readme(study, report, dest.name) + "\n")
    if dest.exists():
        shutil.rmtree(dest)
    tmp.replace(dest)
    return dest


def _shipped_readme(study: Study, report: dict, name: str) -> str:
    shipped = report["shipped"]
    lines = [f"# Shipped policy `{name}`: {shipped['experiment']}, training seed {shipped['seed']}",
             "",
             f"Study `{study.name}` (`vtenv study {study.name} --out DIR`): "
             f"{study.description}.",
             f"The best experiment by the held-out IQM of {study.metrics[0]} over training seeds "
             f"{list(study.seeds)}; of its seeds, the one chosen by {shipped['selected_by']}.",
             *([f"Not ranked yet (training seeds still to evaluate): "
                f"{', '.join(report['incomplete_agents'])}; the choice may change when they are "
                "in."] if report.get("incomplete_agents") else []),
             "",
             "Files: `model.zip`, `vecnormalize.pkl` and `config.yaml` (the run's "
             f"`{shipped['policy']}/`), `run.json` (versions, git commit, seeds, wall time, env "
             "steps; its `command` is the study's), `evaluations.json` (the validation curve), "
             "`study/` (its held-out and robustness results), `command.txt`.",
             "",
             "Held out (mean over episodes, 95 % interval resampling them):",
             ""]  # fmt: skip
    rows = {"shipped": shipped["heldout"]}
    rows.update({b: report["heldout"].get(b, {}) for b in study.baselines})
    lines += _metric_table(study, rows)
    lines += ["", "Train it again (the study trained it with the same experiment and seed):", "",
              f"    {shipped['reproduce']}", "",
              f"and use `runs/{shipped['experiment']}_seed{shipped['seed']}/{shipped['policy']}/`. "
              "Evaluate this one on the held-out seeds:", "",
              f"    vtenv evaluate --policy agents/policies/{name} --baseline passive "
              "--baseline skyhook --baseline lqr"]  # fmt: skip
    return "\n".join(lines)


def _cell(e: dict | None) -> str:
    if e is None:
        return "-"
    return f"{e['value']:.3g} [{e['low']:.3g}, {e['high']:.3g}] (n={e['runs']})"


def _metric_table(study: Study, rows: dict[str, dict]) -> list[str]:
    """Markdown lines: a row per controller (label -> metric -> estimate), a column per metric."""
    lines = ["| controller | " + " | ".join(study.metrics) + " |",
             "|---" * (len(study.metrics) + 1) + "|"]  # fmt: skip
    for label, values in rows.items():
        lines.append(f"| {label} | " + " | ".join(_cell(values.get(m)) for m in study.metrics)
                     + " |")  # fmt: skip
    return lines


def format_report(report: dict, study: Study) -> str:
    """The Markdown tables of study.md."""
    lines = [f"# Study {report['name']}", "",
             f"Held-out seeds {report['heldout_seeds'][0]}..{report['heldout_seeds'][-1]} on "
             f"{report['evaluation_env_kwargs']}; agents: {report['statistics']['agents']}; "
             f"baselines: {report['statistics']['baselines']}; "
             f"{report['statistics']['confidence']:.0%} intervals.", ""]  # fmt: skip
    lines += ["## Held out", "", *_metric_table(study, report["heldout"])]
    lines += [
        "",
        "## Separation (agent interval wholly better than the baseline's)",
        "",
        "| agent | baseline | metric | better, no overlap |",
        "|---|---|---|---|",
    ]
    for row in report["separation"]:
        lines.append(f"| {row['agent']} | {row['baseline']} | {row['metric']} | "
                     f"{'yes' if row['agent_better_without_overlap'] else 'no'} |")  # fmt: skip
    for label, estimates in report["robustness"].items():
        lines += ["", f"## Robustness: {label} {study.robustness[label]}", "",
                  *_metric_table(study, estimates)]  # fmt: skip
    lines += [
        "",
        "## Runs",
        "",
        "| experiment | seed | status | wall s | env steps |",
        "|---|---|---|---|---|",
    ]
    for name, rows in report["runs"].items():
        for r in rows:
            wall = f"{r['wall_time_s']:.0f}" if r["wall_time_s"] is not None else "-"
            lines.append(f"| {name} | {r['seed']} | {r['status']} | {wall} | {r['env_steps']} |")
    lines += ["", f"Best agent by the IQM of {study.metrics[0]}: {report['best_agent']}"]
    if report.get("incomplete_agents"):
        lines += ["", "Not ranked, not every training seed evaluated yet: "
                  + ", ".join(report["incomplete_agents"])]  # fmt: skip
    shipped = report.get("shipped")
    if shipped:
        lines += ["", f"## Shipped policy: {shipped['experiment']} seed {shipped['seed']}", "",
                  f"Chosen by {shipped['selected_by']}. On the held-out seeds: mean over the "
                  "episodes, interval resampling them (as for the baselines).", "",
                  *_metric_table(study, {"shipped": shipped["heldout"]}), "",
                  "| baseline | metric | shipped better, no overlap |",
                  "|---|---|---|"]  # fmt: skip
        for row in shipped["separation"]:
            lines.append(f"| {row['baseline']} | {row['metric']} | "
                         f"{'yes' if row['agent_better_without_overlap'] else 'no'} |")  # fmt: skip
        stops = shipped["safety_stops_where_passive_stable"]
        if stops is not None:
            lines += ["", f"Safety stops on held-out seeds where passive ran without one: {stops}"]
        lines += ["", f"Reproduce: `{shipped['reproduce']}` (then its `{shipped['policy']}/`)"]
    return "\n".join(lines)


def plot_learning_curves(report: dict, path: Path) -> Path | None:
    """Each experiment's IQM learning curve with its band, one panel per CURVE_KEYS entry."""
    curves = report["learning_curves"]
    if not any(curves.values()):
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(CURVE_KEYS), figsize=(5.5 * len(CURVE_KEYS), 3.6))
    for ax, key in zip(axes, CURVE_KEYS, strict=True):
        for name, bands in curves.items():
            band = bands.get(key)
            if band is None:
                continue
            ax.plot(band["steps"], band["value"], label=f"{name} (n={band['runs']})")
            ax.fill_between(band["steps"], band["low"], band["high"], alpha=0.25)
        ax.set_xlabel("env steps")
        ax.set_ylabel(key)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    confidence = report["statistics"]["confidence"]
    fig.suptitle(f"{report['name']}: validation IQM and {confidence:.0%} band over training seeds")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["STUDIES_DIR", "Study", "StudyError", "load_study", "run_study", "study_from_mapping",
           "write_report"]  # fmt: skip
