"""The shipped policies (agents/policies/ppo_yaw_damper on the rigid track, coupled_yaw_damper
on the coupled track) load, act deterministically and record how they were made."""

from __future__ import annotations

import json

import numpy as np

from agents.commands import COUPLED_POLICY, SHIPPED_POLICY
from agents.evaluation import run_episode
from agents.training import TrainedPolicy, make_env


def _acts_deterministically(directory, episode_length_s: float) -> TrainedPolicy:
    """A short held-out episode twice, from two loads of the policy: the same forces, not zero."""
    policy = TrainedPolicy(directory)
    kwargs = {**policy.env_kwargs, "episode_length_s": episode_length_s}
    env = make_env(policy.experiment.env_id, kwargs)
    first = run_episode(env, policy, 100_000)
    again = run_episode(env, TrainedPolicy(directory), 100_000)
    rate_hz = kwargs.get("control_rate_hz", 100.0)  # the env's default control rate
    assert first.steps == again.steps == round(episode_length_s * rate_hz)
    np.testing.assert_array_equal(first.actuator_force_n, again.actuator_force_n)
    assert np.abs(first.actuator_force_n).max() > 0.0
    return policy


def test_shipped_policy_loads_and_evaluates_deterministically():
    policy = _acts_deterministically(SHIPPED_POLICY, 0.3)
    assert policy.experiment.algo == "ppo"
    assert policy.env_kwargs["track"] == "rigid"


def test_shipped_policy_records_how_it_was_made():
    info = json.loads((SHIPPED_POLICY / "run.json").read_text())
    assert info["status"] == "finished"
    assert info["env_steps"] >= info["n_timesteps"]
    assert "train" in info["command"] and info["seed"] == 7
    assert (SHIPPED_POLICY / "evaluations.json").is_file()


def test_coupled_policy_acts_deterministically_on_the_flexible_track():
    policy = _acts_deterministically(COUPLED_POLICY, 0.2)
    assert policy.experiment.algo in ("ppo", "sac", "tqc")
    assert policy.experiment.env_kwargs["track"] == "lumped"  # trained on the lumped track
    assert policy.env_kwargs["track"] == "flexible"  # judged on the flexible one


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
