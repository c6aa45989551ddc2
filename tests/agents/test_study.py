"""Multi-seed studies (agents/study.py): a tiny study end to end, its statistics, resumption."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from agents import study as S
from agents.statistics import iqm


def _study_file(tmp_path, experiment, **changes):
    raw = {
        "name": "tiny",
        "experiments": [str(experiment)],
        "seeds": [3, 4],
        "timesteps": 128,
        "evaluation": {
            "episodes": 2,
            "seed_start": 100000,
            "baselines": ["passive", "skyhook"],
            "env_kwargs": {"episode_length_s": 0.3},
        },  # fmt: skip
        "robustness": {"fast": {"speed_kmh": 450}},
        "metrics": ["lateral_force_rms_kN", "frame_accel_rms_ms2", "safety_stops"],
        "bootstrap": {"reps": 500},
    }
    raw.update(changes)
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def test_a_tiny_study_trains_evaluates_reports_and_resumes(tiny_experiment, tmp_path,
                                                            monkeypatch):  # fmt: skip
    study = S.load_study(_study_file(tmp_path, tiny_experiment))
    out = tmp_path / "out"
    report = S.run_study(study, out, log=lambda m: None)
    for seed in (3, 4):
        run = out / "runs" / "tiny" / f"seed_{seed}"
        assert json.loads((run / "run.json").read_text())["seed"] == seed
        assert (run / "heldout.json").is_file() and (run / "robustness_fast.json").is_file()
    for name in ("study.json", "study.md", "learning_curves.png", "baselines/heldout.json"):
        assert (out / name).is_file(), name
    # the agent's estimate is the IQM of the runs' pooled held-out values (2 runs: their mean)
    files = [out / "runs/tiny" / f"seed_{s}/heldout.json" for s in (3, 4)]
    pooled = [json.loads(f.read_text())["controllers"]["agent"]["pooled"] for f in files]
    pooled = [p["lateral_force_rms_kN"] for p in pooled]
    est = report["heldout"]["tiny"]["lateral_force_rms_kN"]
    assert est["value"] == pytest.approx(iqm(pooled)) and est["runs"] == 2
    assert min(pooled) - 1e-12 <= est["low"] <= est["high"] <= max(pooled) + 1e-12
    # a baseline's estimate is the mean over the held-out episodes of each episode's value
    base = json.loads((out / "baselines/heldout.json").read_text())["controllers"]["passive"]
    per_episode = [e["frame_accel_rms_ms2"] for e in base["episodes"]]
    assert report["heldout"]["passive"]["frame_accel_rms_ms2"]["value"] == pytest.approx(
        np.mean(per_episode)
    )
    assert report["robustness"]["fast"]["skyhook"]["safety_stops"]["runs"] == 2
    # a count is a share of the episodes for agents and baselines alike
    for controller in ("tiny", "passive"):
        assert 0.0 <= report["heldout"][controller]["safety_stops"]["value"] <= 1.0
    assert {r["baseline"] for r in report["separation"]} == {"passive", "skyhook"}
    assert report["best_agent"] == "tiny"
    assert "## Robustness: fast" in (out / "study.md").read_text()
    # the shipped policy: the best experiment's seed with the best validation return (never the
    # held-out seeds), judged by the mean over its held-out episodes like a baseline
    shipped = report["shipped"]
    histories = {s: json.loads((out / "runs/tiny" / f"seed_{s}/evaluations.json").read_text())
                 for s in (3, 4)}  # fmt: skip
    best_returns = {s: max(h["mean_return"] for h in histories[s]) for s in (3, 4)}
    assert shipped["seed"] == max((3, 4), key=lambda s: (best_returns[s], -s))
    episodes = json.loads((out / shipped["run_dir"] / "heldout.json").read_text())
    per_episode = [e["lateral_force_rms_kN"] for e in episodes["controllers"]["agent"]["episodes"]]
    assert shipped["heldout"]["lateral_force_rms_kN"]["value"] == pytest.approx(
        np.mean(per_episode)
    )
    assert shipped["heldout"]["lateral_force_rms_kN"]["runs"] == 2  # the 2 held-out episodes
    assert {r["baseline"] for r in shipped["separation"]} == {"passive", "skyhook"}
    assert (
        shipped["reproduce"]
        == f"vtenv train tiny --seed {shipped['seed']} --out runs/tiny_seed{shipped['seed']}"
    )
    # its safety stops where passive ran without one, per condition, counted from the files
    for label in ("heldout", "fast"):
        name = S.result_file(label)
        agent = json.loads((out / shipped["run_dir"] / name).read_text())["controllers"]["agent"]
        passive = json.loads((out / "baselines" / name).read_text())["controllers"]["passive"]
        stable = [i for i, e in enumerate(passive["episodes"]) if e["safety_stops"] == 0]
        stops = sum(agent["episodes"][i]["safety_stops"] > 0 for i in stable)
        assert shipped["where_passive_stable"][label] == {
            "passive_stable_episodes": len(stable), "stops": stops}  # fmt: skip
    assert shipped["safety_stops_where_passive_stable"] == shipped["where_passive_stable"][
        "heldout"]["stops"]  # fmt: skip
    assert "| fast | " in (out / "study.md").read_text()
    assert "## Shipped policy: tiny seed" in (out / "study.md").read_text()

    # a second invocation trains and evaluates nothing again
    def refuse(*args, **kwargs):
        raise AssertionError("trained again")

    monkeypatch.setattr("agents.training.train", refuse)
    monkeypatch.setattr(S, "_evaluate", refuse)
    again = S.run_study(study, out, log=lambda m: None)
    assert again["heldout"] == report["heldout"]

    # the command: --report-only rewrites the report from the directory
    from vtenv.cli import main

    (out / "study.md").unlink()
    ship = tmp_path / "policies" / "tiny_policy"
    assert main(["study", study.source, "--out", str(out), "--report-only",
                 "--ship", str(ship)]) == 0  # fmt: skip
    assert (out / "study.md").is_file()
    # --ship: the chosen run's best/ policy, its run files and results, how to train it again
    run = out / report["shipped"]["run_dir"]
    assert (ship / "model.zip").read_bytes() == (run / "best" / "model.zip").read_bytes()
    for name in ("vecnormalize.pkl", "config.yaml", "run.json", "evaluations.json", "README.md",
                 "study/heldout.json", "study/robustness_fast.json"):  # fmt: skip
        assert (ship / name).is_file(), name
    assert (ship / "command.txt").read_text().strip() == report["shipped"]["reproduce"]
    from agents.training import TrainedPolicy

    assert TrainedPolicy(ship).experiment.seed == report["shipped"]["seed"]

    # a baseline added to the study is evaluated alone, on the same seeds, and merged
    evaluated = []
    monkeypatch.undo()
    real_evaluate = S._evaluate

    def recording(study_, make_controllers, env_kwargs):
        result = real_evaluate(study_, make_controllers, env_kwargs)
        evaluated.append(sorted(result["controllers"]))
        return result

    monkeypatch.setattr(S, "_evaluate", recording)
    wider = dataclasses.replace(study, baselines=("passive", "skyhook", "pd"))
    S.run_study(wider, out, log=lambda m: None)
    assert evaluated == [["pd"], ["pd"]]  # held out and the one robustness condition
    merged = json.loads((out / "baselines/heldout.json").read_text())["controllers"]
    assert set(merged) == {"passive", "skyhook", "pd"}
    assert merged["passive"] == base

    # an experiment with a training seed not yet evaluated is reported but neither ranked nor
    # shipped from
    (out / "runs/tiny/seed_4/heldout.json").unlink()
    partial = S.write_report(study, out)
    assert partial["heldout"]["tiny"]["lateral_force_rms_kN"]["runs"] == 1
    assert partial["best_agent"] is None and partial["shipped"] is None
    assert partial["incomplete_agents"] == ["tiny"]


def test_the_study_command_names_bad_input(tmp_path, capsys):
    from vtenv.cli import main

    assert main(["study", "no_such_study", "--out", str(tmp_path / "o")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["study", "coupled_track_agents", "--out", str(tmp_path / "none"),
                 "--report-only"]) == 2  # fmt: skip
    assert "expected the directory of a study that has run" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
    # --ship before any experiment has all its seeds evaluated: nothing to ship, nothing written
    (tmp_path / "empty").mkdir()
    ship = tmp_path / "policies" / "p"
    assert main(["study", "coupled_track_agents", "--out", str(tmp_path / "empty"),
                 "--report-only", "--ship", str(ship)]) == 2  # fmt: skip
    err = capsys.readouterr().err
    assert "--ship" in err and "no shipped policy yet" in err
    assert not ship.exists() and not ship.with_name("p.tmp").exists()


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"seeds": [3, 3]}, "expected each value once"),
        ({"seeds": "3"}, "expected a list of integers"),
        ({"colour": 1}, "unknown key 'colour'"),
        ({"evaluation": {"baselines": ["lqg"]}}, "'lqg': expected one of"),
        ({"evaluation": {"seed_start": 50000}}, "overlap"),
        ({"metrics": ["speed"]}, "metrics: 'speed'"),
        ({"robustness": {"wet": {"friction": 3.0}}}, "robustness.wet env_kwargs"),
    ],
)
def test_a_bad_study_is_named_before_anything_runs(tiny_experiment, tmp_path, changes, message):
    with pytest.raises(S.StudyError, match=message):
        S.load_study(_study_file(tmp_path, tiny_experiment, **changes))


def test_a_unit_another_process_holds_is_skipped_and_a_stale_lock_taken_over(
    tiny_experiment, tmp_path, monkeypatch
):
    """A live process's lock keeps the unit from this invocation (two `vtenv study` on one
    directory never train the same run); a lock whose process is gone is taken over."""
    study = S.load_study(_study_file(tmp_path, tiny_experiment, seeds=[3, 4], robustness={}))
    out = tmp_path / "out"
    locks = out / "runs" / ".locks"
    locks.mkdir(parents=True)
    parent = os.getppid()  # alive, and not this process
    (locks / "tiny_seed_4.lock").write_text(f"{parent}\n")
    (locks / "tiny_seed_3.lock").write_text("999999999\n")  # no such process
    messages = []
    report = S.run_study(study, out, log=messages.append)
    assert (out / "runs/tiny/seed_3/heldout.json").is_file()
    assert not (out / "runs/tiny/seed_4").exists()
    assert "tiny seed 4: another process is running it; skipped" in messages
    assert report["heldout"]["tiny"]["lateral_force_rms_kN"]["runs"] == 1
    assert report["best_agent"] is None  # seed 4 is missing: not ranked
    assert not (locks / "tiny_seed_3.lock").exists()  # released
    assert (locks / "tiny_seed_4.lock").read_text() == f"{parent}\n"  # never touched


@pytest.mark.slow
def test_a_study_on_two_processes_gives_every_unit_once(tiny_experiment, tmp_path):
    study = S.load_study(_study_file(tmp_path, tiny_experiment, robustness={}))
    report = S.run_study(study, tmp_path / "out", jobs=2)
    for seed in (3, 4):
        info = json.loads((tmp_path / f"out/runs/tiny/seed_{seed}/run.json").read_text())
        assert info["status"] == "finished" and info["seed"] == seed
    assert report["heldout"]["tiny"]["lateral_force_rms_kN"]["runs"] == 2
    assert set(report["heldout"]) == {"tiny", "passive", "skyhook"}
    assert not list((tmp_path / "out/runs/.locks").iterdir())
    with pytest.raises(ValueError, match="jobs = 0"):
        S.run_study(study, tmp_path / "out", jobs=0)


def test_the_baselines_run_first_then_experiment_by_experiment(tiny_experiment, tmp_path,
                                                                 monkeypatch):  # fmt: skip
    """A study cut short keeps its references and whole experiments (the only ones ranked)."""
    study = S.load_study(_study_file(tmp_path, tiny_experiment, robustness={}))
    study = dataclasses.replace(study, experiments=study.experiments * 2)
    units = []
    monkeypatch.setattr(S, "_run_unit", lambda study_, out, unit, *a: units.append(unit))
    monkeypatch.setattr(S, "write_report", lambda study_, out: {})
    S.run_study(study, tmp_path / "out")
    assert units == [None, (0, 3), (0, 4), (1, 3), (1, 4)]


COMMITTED_STUDY = Path(__file__).resolve().parents[2] / "agents/results/coupled_track_agents"


def test_committed_results_resume_a_study_on_a_machine_without_its_policies(
    tiny_experiment, tmp_path, monkeypatch
):
    """What a study directory's .gitignore leaves in git is enough to report the study again
    without training or evaluating anything; what would need a policy that is not there is a
    clear error, never a silent retraining or a shipped directory without its model."""
    study = S.load_study(_study_file(tmp_path, tiny_experiment, seeds=[3], robustness={}))
    trained = tmp_path / "trained"
    report = S.run_study(study, trained, log=lambda m: None)
    ignored = [line.rstrip("/") for line in (COMMITTED_STUDY / ".gitignore").read_text().split("\n")
               if line and not line.startswith("#")]  # fmt: skip
    assert "*.zip" in ignored
    clone = tmp_path / "clone"
    shutil.copytree(trained, clone, ignore=shutil.ignore_patterns(*ignored))
    assert not list(clone.rglob("model.zip"))

    def refuse(*args, **kwargs):
        raise AssertionError("trained or evaluated again")

    monkeypatch.setattr("agents.training.train", refuse)
    monkeypatch.setattr(S, "_evaluate", refuse)
    again = S.run_study(study, clone, log=lambda m: None)
    assert again["heldout"] == report["heldout"] and again["shipped"] == report["shipped"]
    dest = tmp_path / "policies" / "tiny"
    with pytest.raises(S.ShipError, match=r"best/model.zip: the shipped run's policy is not here"):
        S.ship_policy(study, clone, dest)
    assert not dest.exists() and not dest.with_name("tiny.tmp").exists()
    monkeypatch.undo()  # the baselines are evaluated in the new condition; the agent cannot be
    wider = dataclasses.replace(study, robustness={"fast": {"speed_kmh": 450}})
    with pytest.raises(S.StudyError, match=r"robustness_fast.json still has to be evaluated"):
        S.run_study(wider, clone, log=lambda m: None)
    assert not (clone / "runs/tiny/seed_3/robustness_fast.json").exists()


def test_the_best_agent_is_set_against_the_other_ranked_agents(tiny_experiment, tmp_path):
    """Ranking by IQM alone would call a difference inside the intervals a win: the report
    says, metric by metric, whether the best agent's interval lies wholly below each other's."""
    other = tmp_path / "tiny_fast.yaml"
    other.write_text(tiny_experiment.read_text().replace("lin_3e-4", "lin_3e-3"))
    study = S.load_study(_study_file(tmp_path, tiny_experiment, robustness={}))
    study = dataclasses.replace(study, experiments=(*study.experiments,
                                                    *S.load_study(_study_file(
                                                        tmp_path, other)).experiments))  # fmt: skip
    report = S.run_study(study, tmp_path / "out", log=lambda m: None)
    heldout, primary = report["heldout"], study.metrics[0]
    best = report["best_agent"]
    (worse,) = {"tiny", "tiny_fast"} - {best}
    assert heldout[best][primary]["value"] <= heldout[worse][primary]["value"]
    rows = report["best_against_agents"]
    assert [(r["agent"], r["baseline"], r["metric"]) for r in rows] == [
        (best, worse, m) for m in study.metrics]  # fmt: skip
    for row in rows:
        a, b = heldout[best][row["metric"]], heldout[worse][row["metric"]]
        assert row["agent_better_without_overlap"] == (a["high"] < b["low"])
    assert "| best agent | other agent |" in (tmp_path / "out/study.md").read_text()
