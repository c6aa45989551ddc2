"""Experiment files: the rl-zoo entry, seeds, and clear errors before anything runs."""

from __future__ import annotations

import pytest

from agents.experiment import (
    EXPERIMENTS_DIR,
    ExperimentError,
    experiment_from_mapping,
    load_experiment,
    parse_zoo_value,
)


def _changed(raw, **changes):
    entry = raw["vtenv/YawDamper-v0"]
    for key, value in changes.items():
        if key.startswith("zoo_"):
            entry[key[4:]] = value
        else:
            raw[key] = value
    return raw


@pytest.mark.parametrize("path", sorted(EXPERIMENTS_DIR.glob("*.yaml")), ids=lambda p: p.stem)
def test_builtin_experiments_load_and_state_the_track(path):
    experiment = load_experiment(path)
    assert experiment.env_kwargs["track"] in ("rigid", "lumped", "flexible")
    assert experiment.n_timesteps > 0
    assert not set(experiment.evaluation.seeds) & set(
        range(experiment.test_seed_start, experiment.test_seed_start + 1000)
    )


def test_zoo_entry_is_interpreted(tiny_raw):
    experiment = experiment_from_mapping(tiny_raw)
    kwargs = experiment.algorithm_kwargs()
    assert kwargs["policy_kwargs"] == {"net_arch": [16, 16]}
    assert kwargs["learning_rate"](1.0) == pytest.approx(3e-4)
    assert kwargs["learning_rate"](0.5) == pytest.approx(1.5e-4)
    assert experiment.normalize == {"norm_obs": True, "norm_reward": False}
    assert experiment.eval_env_kwargs == {"track": "rigid", "actuators": 2, "episode_length_s": 0.3}


def test_zoo_strings():
    import torch.nn as nn

    value = parse_zoo_value(
        "dict(net_arch=dict(pi=[64, 64], vf=[32]), activation_fn=nn.Tanh, log_std_init=-1.0)", "x"
    )
    assert value == {
        "net_arch": {"pi": [64, 64], "vf": [32]},
        "activation_fn": nn.Tanh,
        "log_std_init": -1.0,
    }
    with pytest.raises(ExperimentError, match="policy_kwargs"):
        parse_zoo_value("__import__('os').system('true')", "policy_kwargs")


def test_a_none_in_the_evaluation_removes_a_training_option(tiny_raw):
    raw = _changed(tiny_raw, zoo_env_kwargs={"track": "rigid", "speed_range_kmh": [360, 440]})
    raw["evaluation"]["env_kwargs"] = {"speed_range_kmh": None}
    assert "speed_range_kmh" not in experiment_from_mapping(raw).eval_env_kwargs


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"algo": "dqn"}, r"algo = 'dqn': expected one of"),
        ({"zoo_n_stepz": 64}, r"n_stepz: not a hyperparameter of PPO"),
        ({"zoo_env_kwargs": {"actuators": 2}}, r"env_kwargs.track missing"),
        ({"zoo_learning_rate": "lin_x"}, r"learning_rate = 'lin_x'"),
        ({"zoo_n_timesteps": -5}, r"n_timesteps = -5: expected an integer >= 1"),
        ({"seed": 50000}, r"seed = 50000: the first training resets"),
        ({"zoo_normalize": "dict(norm_obz=True)"}, r"normalize: unknown key 'norm_obz'"),
        ({"env_id": "vtenv/Nope-v0"}, r"env_id = 'vtenv/Nope-v0'"),
        ({"evaluation": {"episodez": 3}}, r"evaluation.episodez: unknown key"),
    ],
)
def test_bad_entries_name_the_field(tiny_raw, changes, message):
    with pytest.raises(ExperimentError, match=message):
        experiment_from_mapping(_changed(tiny_raw, **changes))


def test_sb3_contrib_algorithms_are_available(tiny_raw):
    raw = _changed(tiny_raw, algo="tqc")
    raw["vtenv/YawDamper-v0"] = {
        "n_timesteps": 100,
        "env_kwargs": {"track": "rigid"},
        "learning_rate": 1e-3,
        "top_quantiles_to_drop_per_net": 2,
    }
    assert experiment_from_mapping(raw).algo == "tqc"


class _SpacesOnly:
    """Just the spaces of YawDamper-v0 with actuators=2 (the constructors need no stepping)."""

    def __new__(cls):
        import gymnasium as gym
        import numpy as np

        class Env(gym.Env):
            observation_space = gym.spaces.Box(-10, 10, (15,), np.float32)
            action_space = gym.spaces.Box(-1, 1, (2,), np.float32)

            def reset(self, *, seed=None, options=None):
                return np.zeros(15, np.float32), {}

            def step(self, action):
                return np.zeros(15, np.float32), 0.0, False, False, {}

        return Env()


@pytest.mark.parametrize("path", sorted(EXPERIMENTS_DIR.glob("*.yaml")), ids=lambda p: p.stem)
def test_builtin_hyperparameters_build_their_algorithm(path):
    from stable_baselines3.common.vec_env import DummyVecEnv

    from agents.experiment import algorithm_class

    experiment = load_experiment(path)
    venv = DummyVecEnv([_SpacesOnly])
    kwargs = experiment.algorithm_kwargs()
    noise = experiment.action_noise(2)
    if noise is not None:
        kwargs["action_noise"] = noise
    model = algorithm_class(experiment.algo)(
        experiment.hyperparams.get("policy", "MlpPolicy"), venv, device="cpu", **kwargs
    )
    assert model.action_space.shape == (2,)
