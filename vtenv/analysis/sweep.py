"""Parameter studies: a grid or random set of runs of one base scenario, one table of results.

``vtenv sweep SWEEP.yaml --out DIR`` reads a study (:func:`load_sweep`), validates every run
before any starts (:func:`expand`: each run's scenario is built and checked as ``vtenv simulate``
would, and an error names the sweep key, the value and what was expected), runs those not done
yet (:func:`run_sweep`) on an executor -- one after another in this process, or as Ray tasks
(:mod:`vtenv.analysis.sweep_ray`, the only module that imports ``ray``) -- and streams one row per
finished run into ``DIR/results.csv`` (and ``DIR/results.jsonl``, the typed record the next
invocation resumes from).

SWEEP.yaml (every key checked; unknown keys are errors):

| key | meaning |
|---|---|
| name | the study's name (default: the file's stem) |
| kind | ``simulate`` (default: each run is ``vtenv simulate`` of its scenario, writing the same |
|  | files and summary.json), ``critical_speed`` (each run is the bisection of |
|  | :mod:`vtenv.analysis.critical_speed` on the run's vehicle and contact model, with the |
|  | equivalent conicity of its wheel-rail pair) or ``evaluate`` (each run is ``vtenv |
|  | evaluate`` of one controller on held-out seeds of the Gymnasium env: see below) |
| scenario | the base scenario: a built-in name or a YAML path (relative to SWEEP.yaml); with |
|  | kind evaluate optional: the env key ``scenario`` of every run |
| experiment | kind evaluate only: the experiment (built-in name or YAML path, default |
|  | ``ppo_yaw_damper``) whose evaluation env (env id, env_kwargs, first held-out seed) the |
|  | study starts from, as ``vtenv evaluate --experiment`` does |
| set | ``{key: value}`` applied to every run (a dotted scenario key, as below) |
| grid | ``{key: [values]}``: every combination, the first key varying slowest |
| random | ``{samples: N, seed: S, parameters: {key: DISTRIBUTION}}``; a distribution is |
|  | ``{uniform: [lo, hi]}``, ``{loguniform: [lo, hi]}``, ``{randint: [lo, hi]}`` (hi included) |
|  | or ``{choice: [values]}``; with a grid too, every sample is combined with every grid point |
| files | kind simulate: ``{figures: false, csv: false}`` (default): whether each run also |
|  | writes ``vtenv simulate``'s four PNGs (about 5 s a run) and timeseries.csv |
| critical_speed | with kind critical_speed: ``low_kmh``, ``high_kmh``, ``tolerance_kmh``, |
|  | ``duration_s``, ``perturbation_mm``, ``yaw_dampers`` (as ``vtenv critical-speed``) |

A key is a dotted path into the scenario mapping: ``speed_kmh``, ``duration_s``,
``track.model``, ``irregularity.seed``, ``contact.friction``,
``vehicle_overrides.back_to_back``, ``vehicle_overrides.yaw_damper.series_stiffness``.

Kind ``evaluate`` (a study over env keys): the keys of ``set``, ``grid`` and ``random`` are the
env's own config keys (:class:`vtenv.env.config.EnvConfig`, e.g. ``speed_kmh``, ``track``,
``irregularity_scale``, ``irregularity_spectrum``, ``conicity``, ``wheel_profile``,
``friction``, ``observation_noise``, ``observation_delay_steps``, ``actuator_bandwidth_hz``;
not dotted), plus three run keys: ``controller`` (required: a baseline of
:data:`agents.evaluation.BASELINES` -- ``passive``, ``skyhook``, ``pd``, ``lqr`` -- or a policy
directory of ``vtenv train``, relative to SWEEP.yaml), ``seed_start`` (first held-out
seed, default the experiment's ``test_seed_start``) and ``episodes`` (default 5). A run's env is
the experiment's evaluation env with those keys set (a ``speed_kmh`` replaces the experiment's
``speed_range_kmh``); every run is checked as the env checks its options
(:func:`vtenv.env.yaw_damper.check_config`: unknown key, bad value, the scenario it resolves,
rates, noise channels) and a policy's observation and action spaces (``actuators``,
``full_state``) against the run's env before any run starts. A run is
:func:`evaluate_controller`, the comparison ``vtenv evaluate`` runs
(:func:`agents.evaluation.compare`); its row holds the pooled metrics of ``vtenv evaluate
--json`` (``lateral_force_rms_kN``, ``frame_accel_rms_ms2``, ``hunting_share``,
``derailment_quotient_2m_max``, ``safety_stops``, ...; ``safety_stop_causes.<criterion>``),
``episode_count``, ``env_steps`` and the env's ``yq_limit``; ``runs/<run_id>/comparison.json``
is ``vtenv evaluate``'s JSON (per-episode rows included). Safety stops are results, not
failures: the run's status is ``ok``; a run that raises (a policy that cannot be loaded) is
``error``. The plots: held-out metrics against ``speed_kmh`` (or the first swept env key) per
controller, and the hunting map of x key against controller.

Each run has an id, the first 12 hex digits of the SHA-256 of its kind, its options and its
resolved scenario (canonical JSON; kind evaluate: its env config with every default filled
in, the controller as written, the seeds), so the same run has the same id in every invocation
and on every machine; its files go into ``DIR/runs/<run_id>/``. Status ``ok``, ``derailed`` or
``diverged`` (the run's own outcome, as ``vtenv simulate`` reports it) is final and the run is
skipped next time; ``error`` (an exception: the message is in the ``error`` column, the traceback
in ``runs/<run_id>/error.txt``) is retried.
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import hashlib
import io
import itertools
import json
import math
import os
import re
import time
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

KINDS = ("simulate", "critical_speed", "evaluate")
DISTRIBUTIONS = ("uniform", "loguniform", "randint", "choice")
CRITICAL_OPTIONS = {
    "low_kmh": float,
    "high_kmh": float,
    "tolerance_kmh": float,
    "duration_s": float,
    "perturbation_mm": float,
    "yaw_dampers": bool,
}
#: Statuses after which a run is not run again.
FINAL_STATUSES = ("ok", "derailed", "diverged")
#: Columns every row starts with, before the parameters and the results.
LEAD_COLUMNS = ("run_id", "status", "error", "task_wall_s", "worker")
#: summary.json keys left out of the table (documentation text, the same in every run).
OMITTED_KEYS = ("conventions", "wheel_names")
#: Amplitudes (mm) of the equivalent conicity reported with kind critical_speed.
CONICITY_AMPLITUDES_MM = (1.0, 2.0, 3.0)
#: kind evaluate: the run keys that are not env keys (the controller and the held-out seeds).
EVALUATE_KEYS = ("controller", "seed_start", "episodes")
#: kind evaluate: the experiment whose evaluation env (env id, env_kwargs) a study starts from.
DEFAULT_EXPERIMENT = "ppo_yaw_damper"
#: kind evaluate: held-out episodes per run unless ``episodes`` is set (as ``vtenv evaluate``).
DEFAULT_EPISODES = 5
#: kind evaluate: env keys that set the observation and action spaces (a policy's must match).
SPACE_KEYS = ("actuators", "full_state")
TABLE = "results.csv"
RECORD = "results.jsonl"


class SweepError(ValueError):
    """A study that cannot run: the message names the file, the key and what was expected."""


@dataclass(frozen=True)
class Sweep:
    """A study read from SWEEP.yaml (see the module docstring)."""

    name: str
    kind: str
    scenario: str
    base: dict
    base_dir: str
    fixed: dict = field(default_factory=dict)
    grid: dict = field(default_factory=dict)
    random: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)
    files: dict = field(default_factory=dict)
    source: str = ""
    #: kind evaluate: the experiment (name or path), its env id and first held-out seed
    experiment: str = ""
    env_id: str = ""
    test_seed_start: int = 0

    def parameter_keys(self) -> list[str]:
        """The swept keys (grid first, then random), the table's parameter columns."""
        keys = list(self.grid)
        keys += [k for k in self.random.get("parameters", {}) if k not in keys]
        return keys


@dataclass(frozen=True)
class Run:
    """One run of a study: its id, swept parameters and the scenario mapping it runs."""

    run_id: str
    kind: str
    params: dict
    scenario: dict
    base_dir: str
    options: dict
    files: dict = field(default_factory=dict)

    def to_task(self) -> dict:
        """Plain data for a worker process (what :func:`execute_run` takes)."""
        return {
            "run_id": self.run_id,
            "kind": self.kind,
            "params": self.params,
            "scenario": self.scenario,
            "base_dir": self.base_dir,
            "options": self.options,
            "files": self.files,
        }


# ------------------------------------------------------------------------------------------------
# Reading and expanding a study
# ------------------------------------------------------------------------------------------------


def _mapping(value, where: str) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise SweepError(f"{where}: expected a mapping, got {type(value).__name__}")
    return value


_EXPONENT = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def number_text(value):
    """YAML 1.1 reads 1.0e6 (no sign in the exponent) as text: such a value is the number."""
    if isinstance(value, str) and _EXPONENT.fullmatch(value.strip()):
        return float(value)
    if isinstance(value, list):
        return [number_text(v) for v in value]
    if isinstance(value, dict):
        return {k: number_text(v) for k, v in value.items()}
    return value


def _check_key(key, where: str) -> str:
    if not isinstance(key, str) or not key or any(not part for part in key.split(".")):
        raise SweepError(f"{where}: key {key!r}: expected a dotted scenario key like speed_kmh")
    return key


def check_distribution(key: str, spec, where: str) -> None:
    path = f"{where}.parameters.{key}"
    if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
        raise SweepError(
            f"{path} = {spec!r}: expected one of {{uniform: [lo, hi]}}, {{loguniform: [lo, hi]}}, "
            "{randint: [lo, hi]}, {choice: [values]}"
        )
    ((name, args),) = spec.items()
    if name == "choice":
        if not isinstance(args, list) or not args:
            raise SweepError(f"{path}.choice = {args!r}: expected a non-empty list of values")
        return
    ok = isinstance(args, list) and len(args) == 2
    ok = ok and all(isinstance(v, int | float) and not isinstance(v, bool) for v in args)
    ok = ok and math.isfinite(args[0]) and math.isfinite(args[1]) and args[0] < args[1]
    if ok and name == "loguniform":
        ok = args[0] > 0
    if ok and name == "randint":
        ok = all(float(v).is_integer() for v in args)
    if not ok:
        kind = "integers" if name == "randint" else "numbers"
        extra = ", lo > 0" if name == "loguniform" else ""
        raise SweepError(f"{path}.{name} = {args!r}: expected [lo, hi], {kind}, lo < hi{extra}")


def sweep_from_dict(data: dict, source: str = "sweep", base_dir: str | Path = ".") -> Sweep:
    """A :class:`Sweep` from a SWEEP.yaml mapping (structure only: :func:`expand` checks the
    runs' scenarios)."""
    from vtenv.config.loader import read_yaml
    from vtenv.config.scenario import SCENARIO_DIR

    data = number_text(_mapping(data, source))
    known = (
        "name",
        "kind",
        "scenario",
        "set",
        "grid",
        "random",
        "critical_speed",
        "files",
        "experiment",
        "description",
    )
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise SweepError(f"{source}: unknown key {unknown[0]!r}: expected one of {list(known)}")
    kind = data.get("kind", "simulate")
    if kind not in KINDS:
        raise SweepError(f"{source}: kind = {kind!r}: expected one of {list(KINDS)}")
    evaluation = {}
    if kind == "evaluate":
        base, path, spec, evaluation = _evaluation_base(data, source, Path(base_dir))
    else:
        if "experiment" in data:
            raise SweepError(f"{source}: experiment: only with kind: evaluate")
        if "scenario" not in data or not isinstance(data["scenario"], str):
            raise SweepError(
                f"{source}: scenario: expected a built-in scenario name or a scenario YAML path"
            )
        spec = data["scenario"]
        path = Path(base_dir) / spec
        if not path.is_file():
            path = Path(spec)
        if not path.is_file() and (SCENARIO_DIR / f"{spec}.yaml").is_file():
            path = SCENARIO_DIR / f"{spec}.yaml"
        if not path.is_file():
            built_in = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))
            raise SweepError(
                f"{source}: scenario = {spec!r}: not a file and not a built-in scenario {built_in}"
            )
        base = read_yaml(path)
    fixed = _mapping(data.get("set"), f"{source}: set")
    for key in fixed:
        _check_key(key, f"{source}: set")
    grid = _mapping(data.get("grid"), f"{source}: grid")
    for key, values in grid.items():
        _check_key(key, f"{source}: grid")
        if not isinstance(values, list) or not values:
            raise SweepError(f"{source}: grid.{key} = {values!r}: expected a non-empty list")
    random = _mapping(data.get("random"), f"{source}: random")
    if random:
        unknown = sorted(set(random) - {"samples", "seed", "parameters"})
        if unknown:
            raise SweepError(
                f"{source}: unknown key 'random.{unknown[0]}': expected samples, seed, parameters"
            )
        samples = random.get("samples")
        if not (isinstance(samples, int) and not isinstance(samples, bool) and samples > 0):
            raise SweepError(f"{source}: random.samples = {samples!r}: expected an integer > 0")
        seed = random.get("seed", 0)
        if not (isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0):
            raise SweepError(f"{source}: random.seed = {seed!r}: expected an integer >= 0")
        parameters = _mapping(random.get("parameters"), f"{source}: random.parameters")
        if not parameters:
            raise SweepError(f"{source}: random.parameters: expected at least one key")
        for key, dist in parameters.items():
            _check_key(key, f"{source}: random.parameters")
            if key in grid:
                raise SweepError(f"{source}: random.parameters.{key}: also in grid")
            check_distribution(key, dist, f"{source}: random")
        random = {"samples": samples, "seed": seed, "parameters": parameters}
    if not grid and not random:
        raise SweepError(f"{source}: expected a grid or random parameters (nothing is swept)")
    options = _mapping(data.get("critical_speed"), f"{source}: critical_speed")
    if options and kind != "critical_speed":
        raise SweepError(f"{source}: critical_speed: only with kind: critical_speed")
    for key, value in options.items():
        if key not in CRITICAL_OPTIONS:
            raise SweepError(
                f"{source}: unknown key 'critical_speed.{key}': expected one of "
                f"{list(CRITICAL_OPTIONS)}"
            )
        want = CRITICAL_OPTIONS[key]
        good = (
            isinstance(value, bool)
            if want is bool
            else (
                isinstance(value, int | float)
                and not isinstance(value, bool)
                and math.isfinite(value)
                and value > 0
            )
        )
        if not good:
            what = "true or false" if want is bool else "a positive number"
            raise SweepError(f"{source}: critical_speed.{key} = {value!r}: expected {what}")
    files = _mapping(data.get("files"), f"{source}: files")
    for key, value in files.items():
        if key not in ("figures", "csv"):
            raise SweepError(f"{source}: unknown key 'files.{key}': expected figures, csv")
        if not isinstance(value, bool):
            raise SweepError(f"{source}: files.{key} = {value!r}: expected true or false")
    if files and kind != "simulate":
        raise SweepError(f"{source}: files: only with kind: simulate")
    files = {"figures": files.get("figures", False), "csv": files.get("csv", False)}
    name = data.get("name", Path(source).stem)
    return Sweep(
        name=str(name),
        kind=kind,
        scenario=spec,
        base=base,
        base_dir=str(path.parent.resolve()),
        fixed=fixed,
        grid=grid,
        random=random,
        options=dict(options),
        files=files,
        source=source,
        **evaluation,
    )


def _evaluation_base(data: dict, source: str, base_dir: Path):
    """kind evaluate: (base env_kwargs, a path in the study's directory, the scenario text,
    the Sweep's experiment fields). The base is the experiment's evaluation env_kwargs (what
    ``vtenv evaluate --experiment`` runs) with ``scenario`` replaced when given."""
    from agents.experiment import ExperimentError, load_experiment

    spec = data.get("experiment", DEFAULT_EXPERIMENT)
    if not isinstance(spec, str) or not spec:
        raise SweepError(
            f"{source}: experiment = {spec!r}: expected a built-in experiment name or a YAML path"
        )
    where = base_dir / spec
    try:
        experiment = load_experiment(where if where.is_file() else spec)
    except ExperimentError as error:
        raise SweepError(f"{source}: experiment = {spec!r}: {error}") from None
    base = dict(experiment.eval_env_kwargs)
    scenario = data.get("scenario")
    if scenario is not None:
        if not isinstance(scenario, str) or not scenario:
            raise SweepError(
                f"{source}: scenario = {scenario!r}: expected a built-in scenario name or a "
                "scenario YAML path (the env key scenario)"
            )
        local = base_dir / scenario
        base["scenario"] = str(local.resolve()) if local.is_file() else scenario
    fields = {
        "experiment": spec,
        "env_id": experiment.env_id,
        "test_seed_start": experiment.test_seed_start,
    }
    return base, base_dir / "sweep.yaml", scenario or "", fields


def load_sweep(path: str | Path) -> Sweep:
    """Read SWEEP.yaml (structure checked; :func:`expand` checks every run)."""
    from vtenv.config.loader import read_yaml

    path = Path(path)
    try:
        data = read_yaml(path)
    except ValueError as error:
        raise SweepError(str(error)) from None
    return sweep_from_dict(data, str(path), path.parent)


def set_key(data: dict, key: str, value) -> dict:
    """A copy of ``data`` with the dotted ``key`` set to ``value`` (mappings created on the way;
    the path must not run through a value that is not a mapping)."""
    out = copy.deepcopy(data)
    node = out
    parts = key.split(".")
    for i, part in enumerate(parts[:-1]):
        child = node.get(part)
        if child is None:
            child = node[part] = {}
        elif isinstance(child, str) and part == "track" and i == 0:  # `track: rigid`
            child = node[part] = {"model": child}
        elif not isinstance(child, dict):
            raise ValueError(f"{'.'.join(parts[: i + 1])} is {child!r}, not a mapping")
        node = child
    node[parts[-1]] = copy.deepcopy(value)
    return out


def _draw(rng: np.random.Generator, spec: dict):
    ((name, args),) = spec.items()
    if name == "choice":
        return copy.deepcopy(args[int(rng.integers(len(args)))])
    if name == "uniform":
        return float(rng.uniform(args[0], args[1]))
    if name == "loguniform":
        return float(math.exp(rng.uniform(math.log(args[0]), math.log(args[1]))))
    return int(rng.integers(int(args[0]), int(args[1]) + 1))


def parameter_sets(sweep: Sweep) -> list[dict]:
    """Every run's swept values, in order: the grid's product (first key slowest), each
    combined with every random sample (drawn from ``random.seed``, so the same each time)."""
    keys = list(sweep.grid)
    points = [
        dict(zip(keys, combo, strict=True))
        for combo in itertools.product(*(sweep.grid[k] for k in keys))
    ]
    if not sweep.random:
        return points
    rng = np.random.default_rng(sweep.random["seed"])
    parameters = sweep.random["parameters"]
    samples = [
        {k: _draw(rng, d) for k, d in parameters.items()} for _ in range(sweep.random["samples"])
    ]
    return [{**point, **sample} for point in points for sample in samples]


def _canonical(value) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), default=str)


def run_id(kind: str, options: dict, scenario: dict) -> str:
    """Stable id of a run: 12 hex digits of SHA-256 over its kind, options, resolved scenario."""
    text = _canonical({"kind": kind, "options": options, "scenario": scenario})
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _origin(key: str, sweep: Sweep) -> str:
    if key in sweep.grid:
        return f"grid.{key}"
    if key in sweep.random.get("parameters", {}):
        return f"random.parameters.{key}"
    return f"set.{key}"


def _validate_run(sweep: Sweep, data: dict, params: dict):
    """The run's validated Scenario; SweepError naming the sweep key and value otherwise."""
    from vtenv.config.scenario import scenario_from_dict, validate

    try:
        scenario = scenario_from_dict(data, sweep.base_dir)
        validate(scenario)
        if sweep.kind == "simulate":
            from vtenv.analysis.simulate import MIN_RECORDS

            shortest = MIN_RECORDS / scenario.record_rate_hz
            if scenario.duration_s < shortest - 1e-12:
                raise ValueError(
                    f"duration_s = {scenario.duration_s!r}: expected at least {shortest:g} s "
                    f"({MIN_RECORDS} records at {scenario.record_rate_hz:g} Hz)"
                )
    except ValueError as error:
        values = {**params, **{k: v for k, v in sweep.fixed.items() if k not in params}}
        where = ", ".join(f"{_origin(k, sweep)} = {v!r}" for k, v in values.items())
        raise SweepError(
            f"{sweep.source}: the run with {where}: scenario {sweep.scenario!r}: {error}"
        ) from None
    return scenario


def expand(sweep: Sweep, check: bool = True) -> list[Run]:
    """Every run of ``sweep``, each scenario validated (``check``) before any run starts.

    An error (SweepError) names the swept keys and values of the first bad run and what the
    scenario expected, e.g. ``grid.speed_kmh = 700: ... speed_kmh = 700: expected a speed in
    km/h, 0 < v <= 600``.
    """
    if sweep.kind == "evaluate":
        return _expand_evaluate(sweep, check)
    base = copy.deepcopy(sweep.base)
    for key, value in sweep.fixed.items():
        try:
            base = set_key(base, key, value)
        except ValueError as error:
            raise SweepError(f"{sweep.source}: set.{key}: {error}") from None
    runs, seen = [], {}
    for params in parameter_sets(sweep):
        data = base
        for key, value in params.items():
            try:
                data = set_key(data, key, value)
            except ValueError as error:
                raise SweepError(f"{sweep.source}: {_origin(key, sweep)}: {error}") from None
        scenario = _validate_run(sweep, data, params) if check else None
        resolved = scenario.resolved() if scenario is not None else data
        options = dict(sweep.options)
        identifier = run_id(sweep.kind, options, resolved)
        if identifier in seen:
            raise SweepError(
                f"{sweep.source}: runs {seen[identifier]} and {params} are the same run (every "
                "swept value repeated?): expected distinct parameter sets"
            )
        seen[identifier] = params
        runs.append(
            Run(identifier, sweep.kind, params, data, sweep.base_dir, options, dict(sweep.files))
        )
    return runs


def _is_count(value, minimum: int) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= minimum


def _controller(value, base_dir: str, cfg) -> dict:
    """kind evaluate: the run's controller as plain data -- ``{"baseline": name}`` or
    ``{"policy": absolute directory}`` -- checked without loading torch; ValueError otherwise."""
    from agents.evaluation import BASELINES

    expected = (
        f"expected one of {list(BASELINES)} or a policy directory of vtenv train (model.zip, "
        "config.yaml)"
    )
    if not isinstance(value, str) or not value:
        raise ValueError(f"controller = {value!r}: {expected}")
    if value in BASELINES:
        return {"baseline": value}
    from agents.experiment import ExperimentError, experiment_from_mapping
    from agents.training import POLICY_FILES
    from vtenv.env.config import EnvConfig

    directory = Path(base_dir) / value
    if directory.name == "model.zip":
        directory = directory.parent
    if not directory.is_dir() or any(not (directory / f).is_file() for f in POLICY_FILES):
        raise ValueError(f"controller = {value!r}: not a baseline and no policy there; {expected}")
    raw = yaml.safe_load((directory / "config.yaml").read_text())
    raw = {k: v for k, v in raw.items() if k not in ("source", "training_first_reset_seeds")}
    raw.get("evaluation", {}).pop("seeds", None)
    try:
        trained = EnvConfig.from_mapping(
            experiment_from_mapping(raw, str(directory)).eval_env_kwargs
        )
    except (ExperimentError, ValueError) as error:
        raise ValueError(f"controller = {value!r}: {error}") from None
    for key in SPACE_KEYS:
        if getattr(trained, key) != getattr(cfg, key):
            raise ValueError(
                f"controller = {value!r}: the policy was trained with {key} = "
                f"{getattr(trained, key)!r}, the run's env has {key} = {getattr(cfg, key)!r}; "
                "expected the same observation and action spaces"
            )
    return {"policy": str(directory.resolve())}


def _evaluation_run(sweep: Sweep, params: dict) -> tuple[dict, dict]:
    """(env_kwargs, run options) of one run of kind evaluate: the experiment's env with the
    fixed and the swept env keys set; the controller and the seeds from the run keys."""
    env = copy.deepcopy(sweep.base)
    values = {**sweep.fixed, **params}
    if "speed_kmh" in values and "speed_range_kmh" not in values:
        env.pop("speed_range_kmh", None)  # a fixed speed replaces the experiment's range
    for key, value in values.items():
        if key in EVALUATE_KEYS:
            continue
        if "." in key:
            raise ValueError(
                f"{key} = {value!r}: expected an env key of vtenv/YawDamper-v0 (no dotted "
                "scenario keys with kind evaluate: set the env's own key, e.g. friction)"
            )
        env[key] = copy.deepcopy(value)
    options = {
        "env_id": sweep.env_id,
        "controller": values.get("controller"),
        "seed_start": values.get("seed_start", sweep.test_seed_start),
        "episodes": values.get("episodes", DEFAULT_EPISODES),
    }
    return env, options


def _expand_evaluate(sweep: Sweep, check: bool) -> list[Run]:
    """kind evaluate: every run checked as the env would check it (:func:`check_config`)."""
    from vtenv.env.yaw_damper import check_config

    runs, seen = [], {}
    for params in parameter_sets(sweep):
        try:
            env, options = _evaluation_run(sweep, params)
            if options["controller"] is None:
                raise ValueError(
                    "controller: not given; expected controller in set, grid or random "
                    "(passive, skyhook, pd, lqr or a policy directory)"
                )
            if not _is_count(options["seed_start"], 0):
                raise ValueError(
                    f"seed_start = {options['seed_start']!r}: expected an integer >= 0"
                )
            if not (_is_count(options["episodes"], 1) and options["episodes"] <= 10000):
                raise ValueError(
                    f"episodes = {options['episodes']!r}: expected an integer, 1 to 10000"
                )
            cfg = check_config(env) if check else None
            if check:
                options["controller"] = _controller(options["controller"], sweep.base_dir, cfg)
        except ValueError as error:
            values = {**params, **{k: v for k, v in sweep.fixed.items() if k not in params}}
            where = ", ".join(f"{_origin(k, sweep)} = {v!r}" for k, v in values.items())
            raise SweepError(
                f"{sweep.source}: the run with {where}: env {sweep.env_id} of experiment "
                f"{sweep.experiment!r}: {error}"
            ) from None
        resolved = dataclasses.asdict(cfg) if cfg is not None else env
        # the controller as written (a policy by its path relative to SWEEP.yaml), so that the
        # same study has the same ids on every machine
        written = {**options, "controller": {**sweep.fixed, **params}["controller"]}
        identifier = run_id(sweep.kind, written, resolved)
        if identifier in seen:
            raise SweepError(
                f"{sweep.source}: runs {seen[identifier]} and {params} are the same run (every "
                "swept value repeated?): expected distinct parameter sets"
            )
        seen[identifier] = params
        runs.append(Run(identifier, sweep.kind, params, env, sweep.base_dir, options, {}))
    return runs


# ------------------------------------------------------------------------------------------------
# One run (in whichever process executes it)
# ------------------------------------------------------------------------------------------------


def flatten(summary: dict, omit: Iterable[str] = OMITTED_KEYS) -> dict:
    """summary.json as table columns: a mapping's entries as ``key.sub`` (``wheel_..._kN.1L``),
    a list's as ``key.1``, ``key.2``, ... (wheelsets from the front); other values as they are."""
    out = {}
    for key, value in summary.items():
        if key in omit:
            continue
        if isinstance(value, dict):
            for sub, item in value.items():
                out[f"{key}.{sub}"] = item
        elif isinstance(value, list | tuple):
            for i, item in enumerate(value):
                out[f"{key}.{i + 1}"] = item
        else:
            out[key] = value
    return out


def _conicity(sim) -> dict:
    """Equivalent conicity of the run's mounted pair at CONICITY_AMPLITUDES_MM (None if the
    table cannot be made)."""
    from vtenv.physics.contact.characteristics import equivalent_conicity, geometry_table

    lateral = np.arange(-80, 81) * 1.0e-4  # +-8 mm, 0.1 mm
    try:
        table = geometry_table(sim.pair, lateral, roll="free")
        values = equivalent_conicity(table, np.array(CONICITY_AMPLITUDES_MM) * 1e-3)
    except (RuntimeError, ValueError):
        return {f"equivalent_conicity_{a:g}mm": None for a in CONICITY_AMPLITUDES_MM}
    return {
        f"equivalent_conicity_{a:g}mm": float(v)
        for a, v in zip(CONICITY_AMPLITUDES_MM, values, strict=True)
    }


def _run_critical_speed(scenario, out: Path, task: dict) -> dict:
    from vtenv.analysis import critical_speed as CS
    from vtenv.analysis.records import json_bytes as _json_bytes
    from vtenv.analysis.records import write_files

    vehicle = scenario.vehicle_params()
    options = dict(task["options"])
    kwargs = {k: options[k] for k in options if k != "yaw_dampers"}
    low = kwargs.get("low_kmh", CS.LOW_KMH)
    sim = CS.simulation_class(vehicle)(
        vehicle, low / 3.6, contact=scenario.contact, dt=scenario.dt_s
    )
    result = CS.critical_speed(
        vehicle,
        contact=scenario.contact,
        dt=scenario.dt_s,
        yaw_dampers=options.get("yaw_dampers", True),
        **kwargs,
    )
    record = result.to_dict()
    record.update(_conicity(sim))
    record["scenario"] = scenario.resolved()
    write_files(out, {"critical_speed.json": _json_bytes(record)})
    row = {k: v for k, v in record.items() if k not in ("trials", "method", "meta", "scenario")}
    row["critical_speed_status"] = row.pop("status")  # the run's status is the table's own
    row["trials"] = len(result.trials)
    return row


def evaluate_controller(env_id: str, env_kwargs: dict, controller: dict, seeds: list[int]):
    """kind evaluate: ``vtenv evaluate``'s comparison of one controller (``{"baseline": name}``
    or ``{"policy": directory}``) on ``seeds`` of the env ``env_id(**env_kwargs)``: the
    :class:`agents.evaluation.Comparison` (name "baseline name" or "policy")."""
    from agents.evaluation import compare, make_baseline
    from agents.training import TrainedPolicy, make_env

    env = make_env(env_id, env_kwargs)
    try:
        if "baseline" in controller:
            name, law = controller["baseline"], make_baseline(controller["baseline"], env)
        else:
            name, law = "policy", TrainedPolicy(controller["policy"])
        return compare(env, {name: law}, list(seeds))
    finally:
        env.close()


def _run_evaluate(task: dict, out: Path) -> dict:
    """kind evaluate: the run's row (pooled metrics of ``vtenv evaluate --json``, the safety
    stop causes as ``safety_stop_causes.<criterion>``, ``episode_count``, ``env_steps``, the
    env's ``yq_limit``); writes comparison.json
    (as ``vtenv evaluate --out``, per-episode rows included) and evaluation.json."""
    from agents.evaluation import write_json

    options = task["options"]
    seeds = list(range(options["seed_start"], options["seed_start"] + options["episodes"]))
    comparison = evaluate_controller(
        options["env_id"], task["scenario"], options["controller"], seeds
    )
    write_json(comparison, out / "comparison.json")
    meta = {
        "env_id": options["env_id"],
        "env_kwargs": task["scenario"],
        "controller": options["controller"],
        "seeds": seeds,
        "function": "vtenv.analysis.sweep.evaluate_controller",
    }
    (out / "evaluation.json").write_text(json.dumps(meta, indent=2, default=str) + "\n")
    ((name, record),) = comparison.to_json().items()
    row = {k: v for k, v in record.items() if k not in ("episodes", "seeds", "ratio_to_passive")}
    row = flatten(row)
    row["episode_count"] = len(seeds)
    row["env_steps"] = sum(e.steps for e in comparison.episodes[name])
    from vtenv.env.config import EnvConfig

    row["yq_limit"] = EnvConfig.from_mapping(task["scenario"]).yq_limit  # the plots' limit line
    return row


def execute_run(task: dict, out_dir: str) -> dict:
    """Run one task of :meth:`Run.to_task` into ``out_dir/runs/<run_id>/``; never raises: a
    failure is a row with status "error" and its message (traceback in error.txt).

    Kind simulate goes through :func:`vtenv.analysis.simulate.simulate_scenario`, the function
    ``vtenv simulate`` runs, so summary.json holds the same numbers as ``vtenv simulate`` of the
    run's scenario (written there as ``scenario_resolved.yaml``).
    """
    started = time.perf_counter()
    out = Path(out_dir) / "runs" / task["run_id"]
    row = {
        "run_id": task["run_id"],
        "status": "error",
        "error": None,
        "worker": f"{os.uname().nodename}:{os.getpid()}",
    }
    row.update(task["params"])
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / "error.txt").unlink(missing_ok=True)
        if task["kind"] == "evaluate":
            row.update(_run_evaluate(task, out))
            row["status"] = "ok"
            row["task_wall_s"] = round(time.perf_counter() - started, 3)
            return row
        from vtenv.config.scenario import scenario_from_dict

        scenario = scenario_from_dict(task["scenario"], task["base_dir"])
        if task["kind"] == "critical_speed":
            row.update(_run_critical_speed(scenario, out, task))
            row["status"] = "ok"
        else:
            from vtenv.analysis.records import PROG
            from vtenv.analysis.simulate import simulate_scenario

            source = out / "scenario.yaml"
            source.write_text(yaml.safe_dump(task["scenario"], sort_keys=False))
            command = [PROG, "simulate", str(source), "--out", str(out)]
            files = task.get("files", {})
            if files.get("csv"):
                command.append("--csv")
            outcome = simulate_scenario(
                scenario,
                str(source),
                out,
                command,
                csv=files.get("csv", False),
                figures=files.get("figures", True),
            )
            row["status"] = outcome.status
            row["error"] = outcome.error
            if outcome.summary is not None:
                row.update(flatten(outcome.summary))
    except Exception as error:  # noqa: BLE001 -- a failed run is a row; the others go on
        row["status"] = "error"
        row["error"] = f"{type(error).__name__}: {error}"
        try:
            out.mkdir(parents=True, exist_ok=True)
            (out / "error.txt").write_text(traceback.format_exc())
        except OSError:
            pass
    row["task_wall_s"] = round(time.perf_counter() - started, 3)
    return row


# ------------------------------------------------------------------------------------------------
# The table
# ------------------------------------------------------------------------------------------------


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if not math.isfinite(value) else repr(value)
    if isinstance(value, dict | list | tuple):
        return json.dumps(value)
    return str(value)


class ResultTable:
    """``DIR/results.jsonl`` (appended, one JSON row per finished run, the latest row of a run
    wins) and ``DIR/results.csv`` (rewritten atomically after every row: the latest row of each
    run, columns LEAD_COLUMNS, the swept keys, then the results in first-seen order)."""

    def __init__(self, out: Path, parameter_keys: list[str]):
        self.out = Path(out)
        self.parameter_keys = list(parameter_keys)
        self.rows: dict[str, dict] = {}
        record = self.out / RECORD
        if record.is_file():
            for line in record.read_text(encoding="utf-8").splitlines():
                if line.strip():
                    try:
                        row = json.loads(line)
                    except json.JSONDecodeError:  # a line cut by a killed run
                        continue
                    self.rows[row["run_id"]] = row

    def done(self) -> set[str]:
        """Ids of runs with a final status (not run again)."""
        return {k for k, row in self.rows.items() if row.get("status") in FINAL_STATUSES}

    def add(self, row: dict) -> None:
        self.out.mkdir(parents=True, exist_ok=True)
        with open(self.out / RECORD, "a", encoding="utf-8") as stream:
            stream.write(json.dumps(row, default=str) + "\n")
            stream.flush()
            os.fsync(stream.fileno())
        self.rows[row["run_id"]] = row
        self.write_csv()

    def columns(self) -> list[str]:
        columns = list(LEAD_COLUMNS) + [k for k in self.parameter_keys if k not in LEAD_COLUMNS]
        seen = set(columns)
        for row in self.rows.values():
            for key in row:
                if key not in seen:
                    seen.add(key)
                    columns.append(key)
        return columns

    def write_csv(self) -> None:
        columns = self.columns()
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(columns)
        for row in self.rows.values():
            writer.writerow([_cell(row.get(c)) for c in columns])
        temporary = self.out / f".{TABLE}.tmp"
        temporary.write_text(buffer.getvalue(), encoding="utf-8")
        os.replace(temporary, self.out / TABLE)


def read_table(path: str | Path) -> list[dict]:
    """Rows of a results.csv (or of the DIR holding it) with numbers, booleans and empty cells
    (None) converted back."""
    path = Path(path)
    if path.is_dir():
        path = path / TABLE

    def convert(text: str):
        if text == "":
            return None
        if text in ("True", "False"):
            return text == "True"
        try:
            return int(text)
        except ValueError:
            pass
        try:
            return float(text)
        except ValueError:
            return text

    with open(path, newline="", encoding="utf-8") as stream:
        return [{k: convert(v) for k, v in row.items()} for row in csv.DictReader(stream)]


# ------------------------------------------------------------------------------------------------
# Executors and the driver
# ------------------------------------------------------------------------------------------------

#: An executor maps tasks to rows, yielding each row as its run finishes (any order).
Executor = Callable[[list[dict], str], Iterator[dict]]


def serial_executor(tasks: list[dict], out_dir: str) -> Iterator[dict]:
    """The runs one after another in this process."""
    for task in tasks:
        yield execute_run(task, out_dir)


@dataclass
class SweepReport:
    """What :func:`run_sweep` did: runs in the study, skipped (done before), run now, and the
    statuses of those run now; the wall time of the executor (s)."""

    total: int
    skipped: int
    ran: int
    statuses: dict
    wall_s: float
    out: str


def _progress(total: int, initial: int, enabled: bool):
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, initial=initial, unit="run", dynamic_ncols=True, desc="sweep")


def run_sweep(
    sweep: Sweep,
    out: str | Path,
    executor: Executor = serial_executor,
    *,
    progress: bool = False,
    on_row: Callable[[dict], None] | None = None,
    runs: list[Run] | None = None,
) -> SweepReport:
    """Run the runs of ``sweep`` not done in ``out`` yet on ``executor``; every finished run's row
    is appended to the table as it arrives. Writes ``out/sweep.json`` (the study, its runs)."""
    out = Path(out)
    runs = expand(sweep) if runs is None else runs
    out.mkdir(parents=True, exist_ok=True)
    plan = {
        "name": sweep.name,
        "kind": sweep.kind,
        "scenario": sweep.scenario,
        "source": sweep.source,
        "set": sweep.fixed,
        "grid": sweep.grid,
        "random": sweep.random,
        "options": sweep.options,
        "parameter_keys": sweep.parameter_keys(),
        "runs": [{"run_id": r.run_id, "params": r.params} for r in runs],
    }
    (out / "sweep.json").write_text(json.dumps(plan, indent=2, default=str) + "\n")
    table = ResultTable(out, sweep.parameter_keys())
    done = table.done()
    todo = [r for r in runs if r.run_id not in done]
    statuses: dict[str, int] = {}
    bar = _progress(len(runs), len(runs) - len(todo), progress)
    started = time.perf_counter()
    try:
        if todo:
            for row in executor([r.to_task() for r in todo], str(out)):
                table.add(row)
                statuses[row["status"]] = statuses.get(row["status"], 0) + 1
                if bar is not None:
                    bar.update(1)
                    failed = sum(v for k, v in statuses.items() if k != "ok")
                    bar.set_postfix(failed=failed, refresh=False)
                if on_row is not None:
                    on_row(row)
    finally:
        if bar is not None:
            bar.close()
    table.write_csv()
    return SweepReport(
        total=len(runs),
        skipped=len(runs) - len(todo),
        ran=sum(statuses.values()),
        statuses=statuses,
        wall_s=time.perf_counter() - started,
        out=str(out),
    )


def sweep_command(
    path: str,
    out: str,
    *,
    address: str | None = None,
    num_cpus: int | None = None,
    serial: bool = False,
    quiet: bool = False,
    plots: bool = True,
    stream=None,
) -> int:
    """``vtenv sweep``: exit code 0 (every run final and ok), 1 (some run failed, derailed or
    diverged: see the table), 2 (bad input, nothing run)."""
    import sys

    stream = sys.stderr if stream is None else stream
    try:
        sweep = load_sweep(path)
        runs = expand(sweep)
    except SweepError as error:
        print(f"vtenv sweep: error: {error}", file=stream)
        return 2
    if serial:
        executor = serial_executor
        where = "in this process, one after another"
    else:
        from vtenv.analysis.sweep_ray import ray_executor

        executor = ray_executor(address=address, num_cpus=num_cpus)
        where = f"on Ray ({'a local cluster' if address is None else address})"
    table = ResultTable(Path(out), sweep.parameter_keys())
    done = table.done() & {r.run_id for r in runs}
    if not quiet:
        print(
            f"vtenv sweep: {sweep.name}: {len(runs)} runs of {sweep.kind} "
            f"({len(done)} done before, skipped), {where}; table {Path(out) / TABLE}",
            file=stream,
        )

    def on_row(row: dict) -> None:
        if row["status"] != "ok" and not quiet:
            params = ", ".join(f"{k} = {row.get(k)!r}" for k in sweep.parameter_keys())
            print(f"\nrun {row['run_id']} ({params}): {row['status']}: {row['error']}", file=stream)

    report = run_sweep(sweep, out, executor, progress=not quiet, on_row=on_row, runs=runs)
    rows = ResultTable(Path(out), sweep.parameter_keys()).rows
    final = [rows.get(r.run_id, {}).get("status") for r in runs]
    failed = sum(s != "ok" for s in final)
    written = []
    if plots:
        from vtenv.analysis.sweep_plots import write_plots

        written = write_plots(Path(out), sweep.parameter_keys(), sweep.kind)
    if not quiet:
        counts = ", ".join(f"{v} {k}" for k, v in sorted(report.statuses.items())) or "nothing"
        print(
            f"vtenv sweep: ran {report.ran} in {report.wall_s:.1f} s ({counts}); "
            f"{len(runs) - failed}/{len(runs)} ok in {Path(out) / TABLE}"
            + (f"; plots: {', '.join(written)}" if written else ""),
            file=stream,
        )
    return 0 if failed == 0 else 1


__all__ = [
    "CONICITY_AMPLITUDES_MM",
    "DEFAULT_EXPERIMENT",
    "EVALUATE_KEYS",
    "FINAL_STATUSES",
    "KINDS",
    "ResultTable",
    "Run",
    "Sweep",
    "SweepError",
    "SweepReport",
    "check_distribution",
    "evaluate_controller",
    "execute_run",
    "expand",
    "flatten",
    "load_sweep",
    "number_text",
    "parameter_sets",
    "read_table",
    "run_id",
    "run_sweep",
    "serial_executor",
    "set_key",
    "sweep_command",
    "sweep_from_dict",
]
