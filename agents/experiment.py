"""Experiment files of ``vtenv train``: algorithm, seeds, held-out evaluation, rl-zoo entry.

An experiment YAML (``vtenv/configs/experiments/``) has a few top-level keys of its own and one
mapping keyed by the Gymnasium id holding the hyperparameters in the rl-baselines3-zoo format
(``hyperparams/<algo>.yml`` of the zoo: ``n_timesteps``, ``policy``, ``n_envs``, ``normalize``,
``env_kwargs``, ``policy_kwargs``, ``learning_rate: lin_3e-4``, ``noise_type``/``noise_std``,
and every other key a keyword of the algorithm's constructor)::

    algo: ppo                      # ppo sac td3 a2c; tqc ppo_lstm (sb3-contrib)
    env_id: vtenv/YawDamper-v0     # which env-id entry below is trained
    seed: 1                        # torch/numpy seed and the first training reset seed
    evaluation:                    # the callback: validation episodes on held-out seeds
      seed_start: 50000            # validation seeds seed_start .. seed_start + episodes - 1
      episodes: 3
      freq: 20000                  # env steps between evaluations
      env_kwargs: {episode_length_s: 10.0}   # overrides of the training env_kwargs
    test_seed_start: 100000        # ``vtenv evaluate`` seeds (never seen in training or selection)
    vtenv/YawDamper-v0:
      n_timesteps: 150000
      policy: MlpPolicy
      normalize: true              # or "dict(norm_obs=True, norm_reward=False)" (zoo string)
      env_kwargs: {track: rigid, actuators: 2}
      policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
      learning_rate: lin_3e-4
      n_steps: 2048

Training resets after the first draw their root entropy from the environment's generator (128
bits), so they never coincide with the small integer validation and test seeds; the loader
checks that the explicit first-reset seeds ``seed .. seed + n_envs - 1`` are outside both
held-out ranges. Everything is validated before anything runs: a bad entry is a
:class:`ExperimentError` naming the key, its value and what was expected.
"""

from __future__ import annotations

import ast
import copy
import dataclasses
import inspect
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

#: Directory of the built-in experiment files (``configs/experiments`` through the symlink).
EXPERIMENTS_DIR = Path(__file__).resolve().parent.parent / "vtenv" / "configs" / "experiments"

#: Top-level keys that are not an env id.
TOP_LEVEL_KEYS = ("algo", "env_id", "seed", "evaluation", "test_seed_start", "description")
EVALUATION_KEYS = ("seed_start", "episodes", "freq", "env_kwargs", "deterministic")
#: rl-zoo keys handled by the trainer itself (the rest go to the algorithm's constructor).
ZOO_KEYS = (
    "n_timesteps",
    "policy",
    "n_envs",
    "normalize",
    "env_kwargs",
    "policy_kwargs",
    "noise_type",
    "noise_std",
    "vec_env",
)
NORMALIZE_KEYS = ("norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon")


class ExperimentError(ValueError):
    """A bad experiment file entry: ``<file>: <key> = <value>: expected ...``."""


def _algorithms() -> dict[str, type]:
    """Algorithm name (rl-zoo spelling) -> class; sb3-contrib ones only when it is installed."""
    from stable_baselines3 import A2C, PPO, SAC, TD3

    algos: dict[str, type] = {"ppo": PPO, "sac": SAC, "td3": TD3, "a2c": A2C}
    try:
        from sb3_contrib import TQC, RecurrentPPO
    except ImportError:  # the contrib algorithms are optional
        return algos
    algos.update({"tqc": TQC, "ppo_lstm": RecurrentPPO})
    return algos


ALGORITHM_NAMES = ("ppo", "sac", "td3", "a2c", "tqc", "ppo_lstm")


def algorithm_class(name: str) -> type:
    algos = _algorithms()
    if name not in algos:
        hint = " (install sb3-contrib)" if name in ALGORITHM_NAMES else ""
        raise ExperimentError(f"algo = {name!r}: expected one of {sorted(algos)}{hint}")
    return algos[name]


# ------------------------------------------------------------------------------------------------
# rl-zoo strings: "dict(net_arch=[64, 64], activation_fn=nn.Tanh)", "lin_3e-4"
# ------------------------------------------------------------------------------------------------


def _literal(node: ast.AST, where: str):
    """Value of a zoo expression node: literals, lists, dicts, dict(...), nn.<Module>."""
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        return -_literal(node.operand, where)
    if isinstance(node, ast.List | ast.Tuple):
        values = [_literal(e, where) for e in node.elts]
        return values if isinstance(node, ast.List) else tuple(values)
    if isinstance(node, ast.Dict):
        return {
            _literal(k, where): _literal(v, where)
            for k, v in zip(node.keys, node.values, strict=True)
        }
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict":
        if node.args:
            raise ExperimentError(f"{where}: dict(...) takes keyword arguments only")
        return {k.arg: _literal(k.value, where) for k in node.keywords}
    if (
        isinstance(node, ast.Attribute)
        and isinstance(node.value, ast.Name)
        and node.value.id == "nn"
    ):
        import torch.nn as nn

        if not hasattr(nn, node.attr):
            raise ExperimentError(f"{where}: nn.{node.attr} is not a torch.nn module")
        return getattr(nn, node.attr)
    raise ExperimentError(
        f"{where} = {ast.unparse(node)!r}: expected literals, lists, dict(...) or nn.<Module>"
    )


def parse_zoo_value(value: Any, where: str):
    """A zoo mapping given as a YAML mapping or as the zoo's ``"dict(...)"`` string."""
    if isinstance(value, str):
        try:
            tree = ast.parse(value, mode="eval")
        except SyntaxError as error:
            raise ExperimentError(f"{where} = {value!r}: not a Python expression") from error
        return _literal(tree.body, where)
    if isinstance(value, dict):
        return {k: parse_zoo_value(v, f"{where}.{k}") if isinstance(v, str | dict) else v
                for k, v in value.items()}  # fmt: skip
    return value


def linear_schedule(initial: float):
    """The zoo's ``lin_<value>``: the rate falls linearly from ``initial`` to 0 over training."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    schedule.initial_value = initial  # for the resolved config
    return schedule


def _rate(value: Any, where: str):
    if isinstance(value, str) and value.startswith("lin_"):
        try:
            initial = float(value[4:])
        except ValueError:
            initial = math.nan
        if not (math.isfinite(initial) and initial > 0):
            raise ExperimentError(f"{where} = {value!r}: expected lin_<positive number>")
        return linear_schedule(initial)
    if isinstance(value, int | float) and not isinstance(value, bool) and value > 0:
        return float(value)
    raise ExperimentError(f"{where} = {value!r}: expected a positive number or lin_<number>")


def _int(value: Any, where: str, minimum: int = 0) -> int:
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
        raise ExperimentError(f"{where} = {value!r}: expected an integer >= {minimum}")
    return value


# ------------------------------------------------------------------------------------------------
# The experiment
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Evaluation:
    """Validation by the training callback: ``episodes`` held-out seeds every ``freq`` steps."""

    seed_start: int = 50_000
    episodes: int = 3
    freq: int = 20_000  # env steps (summed over the vectorised envs)
    env_kwargs: dict = field(default_factory=dict)
    deterministic: bool = True

    @property
    def seeds(self) -> list[int]:
        return list(range(self.seed_start, self.seed_start + self.episodes))


@dataclass(frozen=True)
class Experiment:
    """A validated experiment file (see the module docstring)."""

    algo: str
    env_id: str
    seed: int
    hyperparams: dict  # the env-id entry as written (zoo format)
    evaluation: Evaluation
    test_seed_start: int = 100_000
    description: str = ""
    source: str = ""

    # --- the zoo entry, interpreted -------------------------------------------------------------
    @property
    def n_timesteps(self) -> int:
        return _int(self.hyperparams["n_timesteps"], f"{self.env_id}.n_timesteps", 1)

    @property
    def n_envs(self) -> int:
        return _int(self.hyperparams.get("n_envs", 1), f"{self.env_id}.n_envs", 1)

    @property
    def vec_env(self) -> str:
        return self.hyperparams.get("vec_env", "dummy")

    @property
    def env_kwargs(self) -> dict:
        return dict(self.hyperparams.get("env_kwargs") or {})

    @property
    def eval_env_kwargs(self) -> dict:
        """Training env_kwargs with the evaluation's overrides (a None value removes a key)."""
        merged = {**self.env_kwargs, **self.evaluation.env_kwargs}
        return {k: v for k, v in merged.items() if v is not None}

    @property
    def normalize(self) -> dict | None:
        """VecNormalize keywords, or None without observation normalisation."""
        value = parse_zoo_value(
            self.hyperparams.get("normalize", False), f"{self.env_id}.normalize"
        )
        if value is False:
            return None
        return {"norm_obs": True, "norm_reward": False} if value is True else dict(value)

    def algorithm_kwargs(self) -> dict:
        """Keywords of the algorithm's constructor (policy, env and seed excluded)."""
        where = self.env_id
        kwargs: dict = {}
        for key, value in self.hyperparams.items():
            if key in ZOO_KEYS:
                continue
            if key in ("learning_rate", "clip_range"):
                kwargs[key] = _rate(value, f"{where}.{key}")
            elif key == "train_freq" and isinstance(value, list):
                kwargs[key] = tuple(value)
            else:
                kwargs[key] = value
        if "policy_kwargs" in self.hyperparams:
            kwargs["policy_kwargs"] = parse_zoo_value(
                self.hyperparams["policy_kwargs"], f"{where}.policy_kwargs"
            )
        return kwargs

    def action_noise(self, n_actions: int):
        """The zoo's ``noise_type: normal | ornstein-uhlenbeck`` with ``noise_std`` (off-policy)."""
        kind = self.hyperparams.get("noise_type")
        if kind is None:
            return None
        import numpy as np
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        std = float(self.hyperparams.get("noise_std", 0.1)) * np.ones(n_actions)
        if kind == "normal":
            return NormalActionNoise(np.zeros(n_actions), std)
        return OrnsteinUhlenbeckActionNoise(np.zeros(n_actions), std)

    def with_overrides(self, n_timesteps: int | None = None, seed: int | None = None) -> Experiment:
        hyper = copy.deepcopy(self.hyperparams)
        if n_timesteps is not None:
            hyper["n_timesteps"] = n_timesteps
        new = dataclasses.replace(self, hyperparams=hyper, seed=self.seed if seed is None else seed)
        new.validate()
        return new

    def resolved(self) -> dict:
        """The experiment as a plain mapping (written to the run directory as config.yaml)."""
        ev = self.evaluation
        return {
            "algo": self.algo,
            "env_id": self.env_id,
            "seed": self.seed,
            "description": self.description,
            "source": self.source,
            "evaluation": {
                "seed_start": ev.seed_start,
                "episodes": ev.episodes,
                "freq": ev.freq,
                "env_kwargs": dict(ev.env_kwargs),
                "deterministic": ev.deterministic,
                "seeds": ev.seeds,
            },
            "test_seed_start": self.test_seed_start,
            "training_first_reset_seeds": list(range(self.seed, self.seed + self.n_envs)),
            self.env_id: copy.deepcopy(self.hyperparams),
        }

    # --- validation -----------------------------------------------------------------------------
    def validate(self) -> None:
        where = self.env_id
        cls = algorithm_class(self.algo)
        if "n_timesteps" not in self.hyperparams:
            raise ExperimentError(f"{where}.n_timesteps missing: expected the training steps")
        self.n_timesteps  # noqa: B018 (validates)
        self.n_envs  # noqa: B018
        if self.vec_env not in ("dummy", "subproc"):
            raise ExperimentError(f"{where}.vec_env = {self.vec_env!r}: expected dummy or subproc")
        policy = self.hyperparams.get("policy", "MlpPolicy")
        if not isinstance(policy, str):
            raise ExperimentError(f"{where}.policy = {policy!r}: expected a policy name")
        norm = self.normalize
        if norm is not None:
            bad = sorted(set(norm) - set(NORMALIZE_KEYS))
            if bad:
                raise ExperimentError(
                    f"{where}.normalize: unknown key {bad[0]!r}; expected {NORMALIZE_KEYS}"
                )
        kind = self.hyperparams.get("noise_type")
        if kind not in (None, "normal", "ornstein-uhlenbeck"):
            raise ExperimentError(
                f"{where}.noise_type = {kind!r}: expected normal or ornstein-uhlenbeck"
            )
        accepted = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env"}
        for key in self.algorithm_kwargs():
            if key not in accepted:
                raise ExperimentError(
                    f"{where}.{key}: not a hyperparameter of {cls.__name__}; expected one of "
                    f"{sorted(accepted | set(ZOO_KEYS))}"
                )
        if not isinstance(self.hyperparams.get("env_kwargs", {}) or {}, dict):
            raise ExperimentError(f"{where}.env_kwargs: expected a mapping of environment options")
        if "track" not in self.env_kwargs:
            raise ExperimentError(
                f"{where}.env_kwargs.track missing: expected the track model stated explicitly "
                "(rigid, lumped or flexible) so that the run does not depend on the env default"
            )
        ev = self.evaluation
        held_out = [
            ("evaluation.seed_start", ev.seed_start, ev.seed_start + ev.episodes),
            ("test_seed_start", self.test_seed_start, self.test_seed_start + 10_000),
        ]
        first = range(self.seed, self.seed + self.n_envs)
        for name, lo, hi in held_out:
            if any(lo <= s < hi for s in first):
                raise ExperimentError(
                    f"seed = {self.seed}: the first training resets (seeds {first.start}.."
                    f"{first.stop - 1}) fall into the held-out {name} range {lo}..{hi - 1}; "
                    "expected a seed outside it"
                )
        if ev.seed_start < self.test_seed_start < ev.seed_start + ev.episodes:
            raise ExperimentError(
                f"evaluation.seed_start = {ev.seed_start}: validation seeds overlap the test "
                f"seeds from {self.test_seed_start}; expected disjoint ranges"
            )


def _evaluation(raw: Any, where: str) -> Evaluation:
    if raw is None:
        return Evaluation()
    if not isinstance(raw, dict):
        raise ExperimentError(f"{where}: expected a mapping with keys {EVALUATION_KEYS}")
    bad = sorted(set(raw) - set(EVALUATION_KEYS))
    if bad:
        raise ExperimentError(f"{where}.{bad[0]}: unknown key; expected one of {EVALUATION_KEYS}")
    env_kwargs = raw.get("env_kwargs") or {}
    if not isinstance(env_kwargs, dict):
        raise ExperimentError(f"{where}.env_kwargs = {env_kwargs!r}: expected a mapping")
    return Evaluation(
        seed_start=_int(raw.get("seed_start", 50_000), f"{where}.seed_start"),
        episodes=_int(raw.get("episodes", 3), f"{where}.episodes", 1),
        freq=_int(raw.get("freq", 20_000), f"{where}.freq", 1),
        env_kwargs=dict(env_kwargs),
        deterministic=bool(raw.get("deterministic", True)),
    )


def experiment_from_mapping(raw: Any, source: str = "<mapping>") -> Experiment:
    """Validate a parsed experiment file (see the module docstring)."""
    if not isinstance(raw, dict):
        raise ExperimentError(f"{source}: expected a mapping at the top level")
    algo = raw.get("algo")
    if not isinstance(algo, str):
        raise ExperimentError(f"{source}: algo = {algo!r}: expected one of {ALGORITHM_NAMES}")
    env_entries = [k for k in raw if k not in TOP_LEVEL_KEYS]
    env_id = raw.get("env_id")
    if env_id is None:
        if len(env_entries) != 1:
            raise ExperimentError(
                f"{source}: env_id missing and {len(env_entries)} env-id entries "
                f"{env_entries}; expected env_id naming one of them"
            )
        env_id = env_entries[0]
    if env_id not in raw or not isinstance(raw[env_id], dict):
        raise ExperimentError(
            f"{source}: env_id = {env_id!r}: expected a mapping of hyperparameters under that "
            f"key (rl-zoo format); found entries {env_entries}"
        )
    seed = _int(raw.get("seed", 0), f"{source}: seed")
    test_seed_start = _int(raw.get("test_seed_start", 100_000), f"{source}: test_seed_start")
    try:
        experiment = Experiment(
            algo=algo.lower(),
            env_id=env_id,
            seed=seed,
            hyperparams=copy.deepcopy(raw[env_id]),
            evaluation=_evaluation(raw.get("evaluation"), "evaluation"),
            test_seed_start=test_seed_start,
            description=str(raw.get("description", "")),
            source=source,
        )
        experiment.validate()
    except ExperimentError as error:
        message = str(error)
        raise ExperimentError(
            message if message.startswith(source) else f"{source}: {message}"
        ) from None
    return experiment


def resolve_yaml(spec: str | Path, directory: Path, what: str, error: type[Exception]) -> Path:
    """A YAML path, or the name of a built-in file ``directory/<name>.yaml``; ``error`` (naming
    ``what`` and the built-in names) otherwise."""
    path = Path(spec)
    if path.is_file():
        return path
    builtin = directory / f"{spec}.yaml"
    if builtin.is_file():
        return builtin
    names = sorted(p.stem for p in directory.glob("*.yaml"))
    raise error(f"{what} {str(spec)!r}: no such file; expected a YAML path or one of {names}")


def resolve_experiment_path(spec: str | Path) -> Path:
    """A YAML path, or a built-in experiment name (``configs/experiments/<name>.yaml``)."""
    return resolve_yaml(spec, EXPERIMENTS_DIR, "experiment", ExperimentError)


def load_experiment(spec: str | Path) -> Experiment:
    path = resolve_experiment_path(spec)
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise ExperimentError(f"{path}: not valid YAML ({error})") from None
    return experiment_from_mapping(raw, source=str(path))


__all__ = [
    "ALGORITHM_NAMES",
    "EXPERIMENTS_DIR",
    "Evaluation",
    "Experiment",
    "ExperimentError",
    "algorithm_class",
    "experiment_from_mapping",
    "linear_schedule",
    "load_experiment",
    "parse_zoo_value",
    "resolve_experiment_path",
]
