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

The statistics, the ranking, the shipped choice and ``--ship`` are :mod:`agents.study_report`'s.
"""

from __future__ import annotations

import copy
import json
import multiprocessing
import os
import shutil
import sys
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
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
from agents.study_report import (
    COUNT_METRICS,
    CURVE_KEYS,
    ShipError,
    _write_json,
    format_report,
    result_file,
    ship_policy,
    write_report,
)

#: Directory of the built-in study files.
STUDIES_DIR = EXPERIMENTS_DIR.parent / "studies"
STUDY_KEYS = ("name", "description", "experiments", "seeds", "timesteps", "evaluation",
              "robustness", "metrics", "bootstrap")  # fmt: skip
EVALUATION_KEYS = ("episodes", "seed_start", "policy", "baselines", "env_kwargs")
BOOTSTRAP_KEYS = ("confidence", "reps", "seed")
#: The report's metrics by default: the issue's two, and the safety stops.
DEFAULT_METRICS = ("lateral_force_rms_kN", "frame_accel_rms_ms2", "safety_stops",
                   "hunting_share", "derailment_quotient_2m_max")  # fmt: skip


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


def _stderr_log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's process
    return True


@contextmanager
def _claimed(lock: Path):
    """Hold ``lock`` (a file naming this process) while a unit runs; yields False when a live
    process holds it already (two ``vtenv study`` on one directory never train the same run),
    and takes over a lock whose process is gone."""
    lock.parent.mkdir(parents=True, exist_ok=True)
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                holder = int(lock.read_text().strip() or 0)
            except (FileNotFoundError, ValueError):
                holder = 0
            if holder and holder != os.getpid() and _pid_alive(holder):
                yield False
                return
            lock.unlink(missing_ok=True)  # stale: its process is gone
            continue
        with os.fdopen(fd, "w") as f:
            f.write(f"{os.getpid()}\n")
        try:
            yield True
        finally:
            lock.unlink(missing_ok=True)
        return
    yield False


def _train_and_evaluate(study: Study, out: Path, index: int, seed: int, command: list[str],
                        progress_bar: bool, log) -> None:  # fmt: skip
    """One unit of a study: experiment ``index`` from ``seed``, trained unless finished, then
    each held-out and robustness evaluation it lacks."""
    from agents.training import TrainedPolicy, train

    experiment = study.experiments[index]
    name = study.experiment_name(experiment)
    run_dir = study.run_dir(out, experiment, seed)
    with _claimed(out / "runs" / ".locks" / f"{name}_seed_{seed}.lock") as mine:
        if not mine:
            log(f"{name} seed {seed}: another process is running it; skipped")
            return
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
        for label, condition in {"heldout": None, **study.robustness}.items():
            path = run_dir / result_file(label)
            if path.is_file():
                continue
            if not (policy_dir / "model.zip").is_file():
                # results resumed from a commit keep no policies (their .gitignore)
                raise StudyError(
                    f"{run_dir}: the run is finished but its policy {policy_dir / 'model.zip'} "
                    f"is not here, and {path.name} still has to be evaluated with it; remove "
                    f"{info_path} to train the run again"
                )
            policy = TrainedPolicy(policy_dir)
            kwargs = study.evaluation_env_kwargs(experiment, condition)
            log(f"{name} seed {seed}: {label} on {kwargs}")
            _write_json(path, _evaluate(study, lambda env, p=policy: {"agent": p}, kwargs))


def _evaluate_baselines(study: Study, out: Path, log) -> None:
    """The baselines on the held-out seeds and in every robustness condition; a baseline added to
    a study that has run is evaluated alone and merged into the condition's file."""
    from agents.evaluation import make_baseline

    base_dir = out / "baselines"
    base_dir.mkdir(exist_ok=True)
    with _claimed(out / "runs" / ".locks" / "baselines.lock") as mine:
        if not mine:
            log("baselines: another process is running them; skipped")
            return
        for label, condition in {"heldout": None, **study.robustness}.items():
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
            log(f"baselines {names}: {label} on {kwargs}")
            baselines = lambda env, names=names: {n: make_baseline(n, env) for n in names}  # noqa: E731
            result = _evaluate(study, baselines, kwargs)
            if done is not None:
                result["controllers"] = {**done["controllers"], **result["controllers"]}
            _write_json(path, result)


def _run_unit(study: Study, out: Path, unit, command: list[str], progress_bar: bool, log) -> None:
    if unit is None:
        _evaluate_baselines(study, out, log)
    else:
        _train_and_evaluate(study, out, *unit, command, progress_bar, log)


def run_study(study: Study, out: str | Path, command: list[str] | None = None, log=None,
              progress_bar: bool = False, jobs: int = 1) -> dict:  # fmt: skip
    """Train, evaluate and report ``study`` into ``out`` (module docstring); returns the report.

    The units (each experiment x training seed with its evaluations, and the baselines) run one
    after another, or on ``jobs`` worker processes (forkserver, as SB3's SubprocVecEnv): each
    unit holds a lock file while it runs, so no two processes train the same run. With jobs > 1
    the workers log to stderr and a failed unit is raised once the others have finished."""
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ValueError(f"jobs = {jobs!r}: expected a whole number of processes, at least 1")
    log = log or _stderr_log
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    command = command or ["vtenv", "study", study.source, "--out", str(out)]
    (out / "study.yaml").write_text(yaml.safe_dump(_resolved(study), sort_keys=False))
    # The baselines first: every agent is judged against them, so a study cut short (a session
    # that ends, a machine that goes) still has its references; then experiment by experiment,
    # so the experiments finished are whole ones, the only ones the report ranks.
    units = [None] + [(i, seed) for i in range(len(study.experiments)) for seed in study.seeds]
    if jobs == 1:
        for unit in units:
            _run_unit(study, out, unit, command, progress_bar, log)
    else:
        context = multiprocessing.get_context("forkserver")
        with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
            futures = [pool.submit(_run_unit, study, out, unit, command, False, _stderr_log)
                       for unit in units]  # fmt: skip
            errors = [e for f in futures if (e := f.exception()) is not None]
        if errors:
            raise errors[0]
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


__all__ = [
    "COUNT_METRICS",
    "CURVE_KEYS",
    "STUDIES_DIR",
    "ShipError",
    "Study",
    "StudyError",
    "format_report",
    "load_study",
    "result_file",
    "run_study",
    "ship_policy",
    "study_from_mapping",
    "write_report",
]
