"""``vtenv sweep`` with ``kind: evaluate``: a study over env keys, controllers and seeds.

The Ray test runs a 2 x 2 study (speed x controller, one 0.5 s held-out episode each on the
rigid track) on a local 2-CPU cluster and checks every row against ``vtenv evaluate --json`` of
the same env, controller and seed; a study whose policy's model.zip is damaged records that run
as an error and completes the other; a second invocation skips what is done and retries only the
failure once the file is repaired.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml

from agents.evaluation import METRIC_KEYS, SAFETY_KEYS
from vtenv.analysis import sweep as S
from vtenv.cli import main

SHIPPED = Path(__file__).resolve().parents[2] / "agents" / "policies" / "ppo_yaw_damper"
#: the experiment's evaluation env is already rigid track, 2 actuators: short episodes here
FIXED = {"episode_length_s": 0.5, "episodes": 1, "seed_start": 100_003}


def _study(tmp_path: Path, name: str = "env_study", **extra) -> Path:
    data = {"name": name, "kind": "evaluate", "set": dict(FIXED)}
    data.update(extra)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _grid_2x2(tmp_path: Path) -> Path:
    return _study(tmp_path, grid={"speed_kmh": [300, 400], "controller": ["passive", "skyhook"]})


# ------------------------------------------------------------------------------------------------
# Without Ray
# ------------------------------------------------------------------------------------------------


def test_env_study_expands_with_the_experiments_env_and_stable_ids(tmp_path):
    sweep = S.load_sweep(_grid_2x2(tmp_path))
    assert (sweep.kind, sweep.experiment, sweep.env_id) == (
        "evaluate",
        "ppo_yaw_damper",
        "vtenv/YawDamper-v0",
    )
    runs = S.expand(sweep)
    assert [r.params for r in runs] == [
        {"speed_kmh": 300, "controller": "passive"},
        {"speed_kmh": 300, "controller": "skyhook"},
        {"speed_kmh": 400, "controller": "passive"},
        {"speed_kmh": 400, "controller": "skyhook"},
    ]
    # the experiment's evaluation env (rigid, 2 actuators), the fixed and the swept env keys
    assert runs[0].scenario == {
        "track": "rigid",
        "actuators": 2,
        "episode_length_s": 0.5,
        "speed_kmh": 300,
    }
    assert runs[1].options == {
        "env_id": "vtenv/YawDamper-v0",
        "controller": {"baseline": "skyhook"},
        "seed_start": 100_003,
        "episodes": 1,
    }
    assert len({r.run_id for r in runs}) == 4
    assert [r.run_id for r in S.expand(S.load_sweep(_grid_2x2(tmp_path)))] == [
        r.run_id for r in runs
    ]
    # an env key given at its default value is the same run; another seed block is another run
    same = _study(
        tmp_path,
        "same",
        set={**FIXED, "friction": None, "control_rate_hz": 100},
        grid={"speed_kmh": [300.0], "controller": ["passive"]},
    )
    assert S.expand(S.load_sweep(same))[0].run_id == runs[0].run_id
    other = _study(tmp_path, "other", grid={"speed_kmh": [300], "seed_start": [100_004],
                                            "controller": ["passive"]})  # fmt: skip
    assert S.expand(S.load_sweep(other))[0].run_id not in {r.run_id for r in runs}


def test_a_policy_controller_is_checked_without_loading_it(tmp_path):
    path = _study(tmp_path, grid={"controller": [str(SHIPPED), "passive"]})
    (run, _) = S.expand(S.load_sweep(path))
    assert run.options["controller"] == {"policy": str(SHIPPED)}


@pytest.mark.parametrize(
    ("grid", "expected"),
    [
        ({"sped_kmh": [300], "controller": ["passive"]}, "unknown config key 'sped_kmh'"),
        ({"speed_kmh": [300, 700], "controller": ["passive"]}, "grid.speed_kmh = 700"),
        ({"speed_kmh": [300, 700], "controller": ["passive"]}, "0 < v <= 600"),
        ({"track": ["rigid", "bumpy"], "controller": ["passive"]}, "track = 'bumpy': expected"),
        ({"friction": [0.3, 2.0], "controller": ["passive"]}, "friction = 2.0: expected 0 < mu"),
        ({"conicity": [0.7], "controller": ["passive"]}, "conicity = 0.7: expected 0 < conicity"),
        ({"control_rate_hz": [300], "controller": ["passive"]}, "control_rate_hz = 300.0"),
        (
            {"observation_noise": [{"gyro": 0.1}], "controller": ["passive"]},
            "unknown channel 'gyro'",
        ),
        ({"speed_kmh": [300]}, "controller: not given"),
        ({"controller": ["lqr9"]}, "controller = 'lqr9': not a baseline and no policy there"),
        ({"controller": ["passive"], "seed_start": [-1]}, "seed_start = -1: expected an integer"),
        ({"controller": ["passive"], "episodes": [0]}, "episodes = 0: expected an integer"),
        ({"controller": ["passive"], "contact.friction": [0.3]}, "contact.friction = 0.3"),
        (
            {"controller": [str(SHIPPED)], "actuators": [4]},
            "the policy was trained with actuators = 2, the run's env has actuators = 4",
        ),
    ],
)
def test_a_bad_env_key_is_named_before_anything_runs(tmp_path, grid, expected):
    out = tmp_path / "out"
    path = _study(tmp_path, grid=grid)
    with pytest.raises(S.SweepError) as info:
        S.expand(S.load_sweep(path))
    assert expected in str(info.value)
    assert main(["sweep", str(path), "--out", str(out), "--serial", "--quiet"]) == 2
    assert not out.exists()


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        ({"kind": "evaluate", "experiment": "nope", "grid": {"controller": ["passive"]}},
         "experiment = 'nope'"),
        ({"grid": {"speed_kmh": [300]}, "experiment": "ppo_yaw_damper", "scenario": "x"},
         "experiment: only with kind: evaluate"),
        ({"kind": "evaluate", "files": {"csv": True}, "grid": {"controller": ["passive"]}},
         "files: only with kind: simulate"),
    ],
)  # fmt: skip
def test_a_bad_env_study_file_is_named(tmp_path, data, expected):
    with pytest.raises(S.SweepError) as info:
        S.expand(S.sweep_from_dict(data, "study.yaml", tmp_path))
    assert expected in str(info.value)


# ------------------------------------------------------------------------------------------------
# On a local Ray cluster
# ------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def ray_cluster():
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def test_env_study_on_ray_matches_vtenv_evaluate_records_failures_and_resumes(
    tmp_path, ray_cluster
):
    from vtenv.analysis.sweep_ray import ray_executor

    out = tmp_path / "env_map"
    sweep = S.load_sweep(_grid_2x2(tmp_path))
    report = S.run_sweep(sweep, out, ray_executor())
    assert (report.total, report.ran, report.statuses) == (4, 4, {"ok": 4})
    rows = S.read_table(out)
    assert len({r["worker"] for r in rows}) >= 1
    for speed in (300, 400):
        # the same env, controllers and held-out seed through `vtenv evaluate --json`
        direct = tmp_path / f"evaluate_{speed}.json"
        assert main(["evaluate", "--baseline", "passive", "--baseline", "skyhook",
                     "--episodes", "1", "--seed-start", str(FIXED["seed_start"]),
                     "--speed-kmh", str(speed), "--episode-length-s", "0.5", "--quiet",
                     "--json", str(direct)]) == 0  # fmt: skip
        expected = json.loads(direct.read_text())
        for controller in ("passive", "skyhook"):
            (row,) = [r for r in rows if (r["speed_kmh"], r["controller"]) == (speed, controller)]
            assert row["status"] == "ok" and row["error"] is None
            want = expected[controller]
            for key in (*METRIC_KEYS, *SAFETY_KEYS):
                # the CSV keeps repr() of each float: the same number
                assert row[key] == pytest.approx(want[key], rel=1e-12, abs=1e-12), key
            # the run's comparison.json is vtenv evaluate's, per-episode rows included
            saved = json.loads((out / "runs" / row["run_id"] / "comparison.json").read_text())
            assert saved[controller]["episodes"] == want["episodes"]
            assert row["env_steps"] == 50 and row["episode_count"] == 1
    # skyhook's job: less wheel lateral force than passive at 400 km/h on the same seed
    by = {(r["speed_kmh"], r["controller"]): r for r in rows}
    assert by[400, "skyhook"]["lateral_force_rms_kN"] < by[400, "passive"]["lateral_force_rms_kN"]
    again = S.run_sweep(S.load_sweep(_grid_2x2(tmp_path)), out, ray_executor())
    assert (again.skipped, again.ran) == (4, 0)

    # a run that raises (a policy whose model.zip is damaged) is recorded; the other completes
    policy = tmp_path / "policy"
    shutil.copytree(SHIPPED, policy)
    (policy / "model.zip").write_bytes(b"not a zip")
    study = _study(tmp_path, "policy_study", set={**FIXED, "speed_kmh": 400},
                   grid={"controller": ["policy", "skyhook"]})  # fmt: skip
    out = tmp_path / "policy_out"
    report = S.run_sweep(S.load_sweep(study), out, ray_executor())
    assert report.statuses == {"ok": 1, "error": 1}
    by = {r["controller"]: r for r in S.read_table(out)}
    assert by["skyhook"]["status"] == "ok"
    assert by["policy"]["status"] == "error" and "PolicyFileError" in by["policy"]["error"]
    assert (out / "runs" / by["policy"]["run_id"] / "error.txt").is_file()
    shutil.copy(SHIPPED / "model.zip", policy / "model.zip")  # repaired: same run, same id
    report = S.run_sweep(S.load_sweep(study), out, ray_executor())
    assert (report.skipped, report.ran, report.statuses) == (1, 1, {"ok": 1})
    assert {r["status"] for r in S.read_table(out)} == {"ok"}


def test_env_study_plots(tmp_path):
    """The two plots of an env study from a table (no runs: rows written here)."""
    from vtenv.analysis import sweep_plots as P

    table = S.ResultTable(tmp_path, ["speed_kmh", "controller", "seed_start"])
    for i, (speed, controller, seed, share) in enumerate(
        [(300, "passive", 1, 0.0), (400, "passive", 1, 1.0), (300, "skyhook", 1, 0.0),
         (400, "skyhook", 1, 0.0), (400, "skyhook", 2, 0.5)]
    ):  # fmt: skip
        table.add({"run_id": f"r{i}", "status": "ok", "error": None, "speed_kmh": speed,
                   "controller": controller, "seed_start": seed, "hunting_share": share,
                   "lateral_force_rms_kN": 3.0 + i, "frame_accel_rms_ms2": 2.0,
                   "derailment_quotient_2m_max": 0.3, "safety_stops": int(share == 1.0),
                   "episode_count": 2, "yq_limit": 0.8})  # fmt: skip
    written = P.write_plots(tmp_path, ["speed_kmh", "controller", "seed_start"], "evaluate")
    assert written == ["plots/evaluation_vs_key.png", "plots/evaluation_map.png"]
    for name in written:
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert P._evaluation_axes(["friction", "controller", "seed_start"]) == (
        "friction",
        ["controller"],
    )
