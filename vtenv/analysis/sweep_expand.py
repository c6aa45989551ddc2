"""A study's runs: the parameter sets (the grid's product, seeded random samples), each run's
scenario (kind evaluate: its env) built and validated as the command it stands for would before
any run starts, and each run's stable id (:func:`run_id`). Re-exported by
:mod:`vtenv.analysis.sweep`.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import json
import math
from pathlib import Path

import numpy as np
import yaml

from vtenv.analysis.sweep_spec import (
    DEFAULT_EPISODES,
    EVALUATE_KEYS,
    SPACE_KEYS,
    Run,
    Sweep,
    SweepError,
)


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


def _claim_id(seen: dict, identifier: str, params: dict, sweep) -> None:
    """Record ``identifier`` for ``params``; two parameter sets giving one run is an error."""
    if identifier in seen:
        raise SweepError(
            f"{sweep.source}: runs {seen[identifier]} and {params} are the same run (every "
            "swept value repeated?): expected distinct parameter sets"
        )
    seen[identifier] = params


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
        _claim_id(seen, identifier, params, sweep)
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
        _claim_id(seen, identifier, params, sweep)
        runs.append(Run(identifier, sweep.kind, params, env, sweep.base_dir, options, {}))
    return runs
