"""Reading a study: SWEEP.yaml into a :class:`Sweep` (its structure checked; every error names
the file, the key and what was expected), and the plain types of a study and of its runs.

The schema is in :mod:`vtenv.analysis.sweep`'s docstring; :func:`vtenv.analysis.sweep_expand.expand`
checks every run's scenario; :mod:`vtenv.analysis.sweep` re-exports every public name.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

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
#: kind evaluate: the run keys that are not env keys (the controller and the held-out seeds).
EVALUATE_KEYS = ("controller", "seed_start", "episodes")
#: kind evaluate: the experiment whose evaluation env (env id, env_kwargs) a study starts from.
DEFAULT_EXPERIMENT = "ppo_yaw_damper"
#: kind evaluate: held-out episodes per run unless ``episodes`` is set (as ``vtenv evaluate``).
DEFAULT_EPISODES = 5
#: kind evaluate: env keys that set the observation and action spaces (a policy's must match).
SPACE_KEYS = ("actuators", "full_state")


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
