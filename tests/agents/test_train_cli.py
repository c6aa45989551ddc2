"""``vtenv train``: a subprocess smoke run of a few hundred steps and its run directory."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import vtenv

#: The installed console script: what users run (``python -m vtenv`` runs the same main).
VTENV = [str(Path(sys.executable).parent / "vtenv")]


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


def test_train_rejects_a_bad_experiment_before_running(tmp_path, capsys):
    from vtenv.cli import main

    bad = tmp_path / "bad.yaml"
    bad.write_text("algo: ppo\nvtenv/YawDamper-v0:\n  n_timesteps: 10\n  env_kwargs: {}\n")
    assert main(["train", str(bad), "--out", str(tmp_path / "run")]) == 2
    assert "env_kwargs.track missing" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_train_rejects_an_unknown_experiment_name(capsys):
    from vtenv.cli import main

    assert main(["train", "no_such_experiment"]) == 2
    err = capsys.readouterr().err
    assert "no_such_experiment" in err and "ppo_yaw_damper" in err


def test_evaluate_needs_a_controller(capsys):
    from vtenv.cli import main

    assert main(["evaluate", "--episodes", "1"]) == 2
    assert "--baseline" in capsys.readouterr().err


def test_evaluate_rejects_an_unknown_baseline(capsys):
    from vtenv.cli import main

    assert main(["evaluate", "--baseline", "hinf"]) == 2  # lqr is one since issue 17
    err = capsys.readouterr().err
    assert "'hinf'" in err and "skyhook" in err and "lqr" in err


def test_evaluate_rejects_a_directory_without_a_model(tmp_path, capsys):
    from vtenv.cli import main

    assert main(["evaluate", "--policy", str(tmp_path), "--baseline", "passive"]) == 2
    assert "model.zip" in capsys.readouterr().err


def test_shipped_policy_directory_is_small():
    from agents.commands import SHIPPED_POLICY

    files = [p for p in Path(SHIPPED_POLICY).rglob("*") if p.is_file()]
    assert {p.name for p in files} >= {"model.zip", "vecnormalize.pkl", "config.yaml"}
    assert sum(p.stat().st_size for p in files) < 1_000_000


def test_speed_sweep_reports_a_critical_speed_per_controller(tmp_path, capsys):
    from vtenv.cli import main

    out = tmp_path / "sweep.json"
    code = main(["speed-sweep", "--baseline", "passive", "--speeds", "420", "300",
                 "--episodes", "1", "--episode-length-s", "0.3", "--json", str(out)])  # fmt: skip
    assert code == 0
    data = json.loads(out.read_text())
    passive = data["controllers"]["passive"]
    assert passive["speeds_kmh"] == [300.0, 420.0]  # sorted
    assert len(passive["hunting_share"]) == 2
    assert "critical_speed_kmh" in passive and "stable_up_to_kmh" in passive
    assert set(passive["metrics"]["300"]) >= {"lateral_force_rms_kN", "hunting_share"}
    assert "critical speed" in capsys.readouterr().out
