"""The shipped policies (agents/policies/ppo_yaw_damper on the rigid track, coupled_yaw_damper
on the coupled track) load, act deterministically and record how they were made."""

from __future__ import annotations

import json

import numpy as np

from agents.commands import COUPLED_POLICY, SHIPPED_POLICY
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


def test_coupled_policy_acts_deterministically_on_the_flexible_track():
    policy = TrainedPolicy(COUPLED_POLICY)
    assert policy.experiment.algo in ("ppo", "sac", "tqc")
    assert policy.experiment.env_kwargs["track"] == "lumped"  # trained on the lumped track
    assert policy.env_kwargs["track"] == "flexible"  # judged on the flexible one
    env = make_env(policy.experiment.env_id, {**policy.env_kwargs, "episode_length_s": 0.2})
    first = run_episode(env, policy, 100_000)
    again = run_episode(env, TrainedPolicy(COUPLED_POLICY), 100_000)
    assert first.steps == again.steps == 20
    np.testing.assert_array_equal(first.actuator_force_n, again.actuator_force_n)
    assert np.abs(first.actuator_force_n).max() > 0.0


def test_coupled_policy_records_its_study_and_how_to_train_it_again():
    info = json.loads((COUPLED_POLICY / "run.json").read_text())
    assert info["status"] == "finished" and info["env_steps"] >= info["n_timesteps"]
    command = (COUPLED_POLICY / "command.txt").read_text().split()
    assert command[:2] == ["vtenv", "train"] and command[command.index("--seed") + 1] == str(
        info["seed"]
    )
    assert command[2] == f"{info['algo']}_coupled"
    heldout = json.loads((COUPLED_POLICY / "study" / "heldout.json").read_text())
    assert heldout["env_kwargs"]["track"] == "flexible" and len(heldout["seeds"]) == 10
    assert (COUPLED_POLICY / "README.md").is_file()
    # an off-policy model carries its critics and their optimiser: still small
    size = sum(p.stat().st_size for p in COUPLED_POLICY.rglob("*") if p.is_file())
    assert size < 3_000_000
