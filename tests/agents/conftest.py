"""Shared fixtures of the agent tests (need the RL extra: skipped without SB3)."""

from __future__ import annotations

import pytest

try:
    import stable_baselines3  # noqa: F401
except ImportError:  # the RL extra is optional: without it these tests are not collected
    collect_ignore_glob = ["test_*.py"]

#: A tiny PPO experiment: a few hundred steps of 0.3 s episodes, one 0.3 s validation episode.
TINY_EXPERIMENT = """\
algo: ppo
env_id: vtenv/YawDamper-v0
seed: 3
evaluation:
  seed_start: 50000
  episodes: 1
  freq: 128
  env_kwargs: {episode_length_s: 0.3}
test_seed_start: 100000
vtenv/YawDamper-v0:
  n_timesteps: 256
  policy: MlpPolicy
  normalize: true
  env_kwargs: {track: rigid, actuators: 2, episode_length_s: 0.3}
  n_steps: 128
  batch_size: 64
  n_epochs: 1
  learning_rate: lin_3e-4
  policy_kwargs: "dict(net_arch=[16, 16])"
"""


@pytest.fixture
def tiny_raw():
    """The tiny experiment as a parsed mapping (a fresh copy per test)."""
    import yaml

    return yaml.safe_load(TINY_EXPERIMENT)


@pytest.fixture
def tiny_experiment(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY_EXPERIMENT)
    return path


@pytest.fixture(scope="session")
def trained_run(tmp_path_factory):
    """A run directory of the tiny experiment, trained in-process once per session."""
    from agents.experiment import load_experiment
    from agents.training import train

    root = tmp_path_factory.mktemp("agents")
    path = root / "tiny.yaml"
    path.write_text(TINY_EXPERIMENT)
    run = root / "run"
    train(load_experiment(path), run, ["test"], progress_bar=False, log=lambda m: None)
    return run
