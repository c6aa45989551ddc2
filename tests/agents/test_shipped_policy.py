"""The shipped policy (agents/policies/ppo_yaw_damper) loads and acts deterministically."""

from __future__ import annotations

import json

import numpy as np

from agents.commands import SHIPPED_POLICY
from agents.evaluation import run_episode
from agents.training import TrainedPolicy, make_env


def test_shipped_policy_loads_and_evaluates_deterministically():
    policy = TrainedPolicy(SHIPPED_POLICY)
    assert policy.experiment.algo == "ppo"
    assert policy.env_kwargs["track"] == "rigid"
    env = make_env(policy.experiment.env_id, {**policy.env_kwargs, "episode_length_s": 0.3})
    first = run_episode(env, policy, 100_000)
    again = run_episode(env, TrainedPolicy(SHIPPED_POLICY), 100_000)
    assert first.steps == again.steps == 30
    np.testing.assert_array_equal(first.actuator_force_n, again.actuator_force_n)
    assert np.abs(first.actuator_force_n).max() > 0.0


def test_shipped_policy_records_how_it_was_made():
    info = json.loads((SHIPPED_POLICY / "run.json").read_text())
    assert info["status"] == "finished"
    assert info["env_steps"] >= info["n_timesteps"]
    assert "train" in info["command"] and info["seed"] == 7
    assert (SHIPPED_POLICY / "evaluations.json").is_file()
