"""``vtenv train``: a subprocess smoke run of a few hundred steps and its run directory."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import vtenv

VTENV = [sys.executable, "-m", "vtenv.cli"]


@pytest.mark.slow
def test_train_smoke_run_writes_a_complete_run_directory(tiny_experiment, tmp_path):
    run = tmp_path / "run"
    cmd = [*VTENV, "train", str(tiny_experiment), "--out", str(run), "--timesteps", "300",
           "--no-progress"]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    for name in ("model.zip", "vecnormalize.pkl", "config.yaml", "command.txt", "run.json",
                 "evaluations.json", "best/model.zip", "best/vecnormalize.pkl"):  # fmt: skip
        assert (run / name).is_file(), name
    assert list((run / "tb").rglob("events.out.tfevents.*")), "no TensorBoard log"
    info = json.loads((run / "run.json").read_text())
    assert info["status"] == "finished"
    assert info["versions"]["vtenv"] == vtenv.__version__
    assert info["seed"] == 3 and info["validation_seeds"] == [50000]
    assert info["env_steps"] >= 300  # PPO finishes its rollout of n_steps = 128
    assert info["wall_time_s"] > 0
    config = yaml.safe_load((run / "config.yaml").read_text())
    assert config["vtenv/YawDamper-v0"]["n_timesteps"] == 300  # the override is resolved
    assert config["vtenv/YawDamper-v0"]["env_kwargs"]["track"] == "rigid"
    assert "train" in (run / "command.txt").read_text()
    validations = json.loads((run / "evaluations.json").read_text())
    assert validations[0]["timesteps"] >= 128
    assert "validation at" in done.stderr


def test_train_rejects_a_bad_experiment_before_running(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("algo: ppo\nvtenv/YawDamper-v0:\n  n_timesteps: 10\n  env_kwargs: {}\n")
    done = subprocess.run([*VTENV, "train", str(bad), "--out", str(tmp_path / "run")],
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode == 2
    assert "env_kwargs.track missing" in done.stderr
    assert not (tmp_path / "run").exists()


def test_train_rejects_an_unknown_experiment_name(tmp_path):
    done = subprocess.run([*VTENV, "train", "no_such_experiment"], capture_output=True,
                          text=True, timeout=120)  # fmt: skip
    assert done.returncode == 2
    assert "no_such_experiment" in done.stderr and "ppo_yaw_damper" in done.stderr


def test_evaluate_needs_a_controller(tmp_path):
    done = subprocess.run([*VTENV, "evaluate", "--episodes", "1"], capture_output=True,
                          text=True, timeout=120)  # fmt: skip
    assert done.returncode == 2
    assert "--baseline" in done.stderr


def test_evaluate_rejects_an_unknown_baseline(tmp_path):
    done = subprocess.run([*VTENV, "evaluate", "--baseline", "lqr"], capture_output=True,
                          text=True, timeout=120)  # fmt: skip
    assert done.returncode == 2
    assert "'lqr'" in done.stderr and "skyhook" in done.stderr


def test_shipped_policy_directory_is_small():
    from agents.commands import SHIPPED_POLICY

    files = [p for p in Path(SHIPPED_POLICY).rglob("*") if p.is_file()]
    assert {p.name for p in files} >= {"model.zip", "vecnormalize.pkl", "config.yaml"}
    assert sum(p.stat().st_size for p in files) < 1_000_000
