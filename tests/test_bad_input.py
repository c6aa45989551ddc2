"""Every bad input of issue 15 is a clear error: a matrix, one test (or a few) per row.

A command-line row exits with code 2 and one line on stderr naming the field, the value and what
was expected, and writes nothing (its --out directory is not created). A Python row raises
ValueError with such a message. The derailment row is a result, not an input: the run stops with
exit code 3 at the time of the derailment, says so, and writes only run.json (the documented
contract of a stopped run).

| row | input | where |
|---|---|---|
| missing profile | a scenario's wheel or rail profile file is missing | simulate, scenario, env |
| truncated policy | model.zip cut to 1000 bytes | evaluate |
| inclined rail | MBench_UIC60_v3.prr (1:40 already) inclined again | contact, profiles, scenario |
| speed | 100 000 km/h | simulate, critical-speed, evaluate, scenario, env |
| derailment | R 150 m at 200 km/h | simulate (exit 3), env (termination "derailed") |
| track model | the scenario's track.model without track= | env |
| seed | reset(seed=-1) as the first call | env (then a valid reset and step work) |
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from vtenv.cli import main
from vtenv.config.scenario import SCENARIO_DIR, load_scenario, scenario_from_dict
from vtenv.physics import profiles as P

ROOT = Path(__file__).resolve().parents[1]
INCLINED_PRR = ROOT / "vtenv" / "data" / "profiles" / "MBench_UIC60_v3.prr"
SHIPPED_POLICY = ROOT / "agents" / "policies" / "ppo_yaw_damper"


def _write_scenario(tmp_path: Path, name: str, **changes) -> Path:
    """A short rigid-track copy of tangent_irregularity.yaml with ``changes`` (top-level keys)."""
    data = yaml.safe_load((SCENARIO_DIR / "tangent_irregularity.yaml").read_text())
    data.update({"name": name, "duration_s": 0.5, "track": {"model": "rigid"}, **changes})
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _one_line_error(capsys, *expected: str) -> str:
    """The command's stderr: one line containing every text of ``expected``."""
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    for text in expected:
        assert text in err, (text, err)
    return err


def _one_line(error: BaseException, *expected: str) -> None:
    message = str(error)
    assert "\n" not in message, message
    for text in expected:
        assert text in message, (text, message)


# --- a profile file that does not exist ---------------------------------------------------------
@pytest.mark.parametrize(
    "key, builtin", [("wheel_profile", "S1002"), ("rail_profile", "UIC60")], ids=["wheel", "rail"]
)
def test_simulate_refuses_a_missing_profile_file_before_the_run(tmp_path, capsys, key, builtin):
    missing = str(tmp_path / "profiles" / f"no_such_{key}.prw")
    path = _write_scenario(tmp_path, "missing", vehicle_overrides={key: missing})
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out)]) == 2
    _one_line_error(capsys, f"vehicle_overrides.{key}", missing,
                    "expected an existing profile file or a built-in name", builtin)  # fmt: skip
    assert not out.exists()
    with pytest.raises(ValueError) as error:
        load_scenario(path)
    _one_line(error.value, f"vehicle_overrides.{key} = {missing!r}", "expected an existing")


def test_a_vehicle_file_with_a_missing_profile_is_named_as_the_vehicle_s_field(tmp_path):
    vehicle = yaml.safe_load((SCENARIO_DIR.parent / "vehicles" / "high_speed_car.yaml").read_text())
    vehicle["wheel_profile"] = "worn.prw"
    (tmp_path / "car.yaml").write_text(yaml.safe_dump(vehicle))
    data = {"name": "x", "vehicle": str(tmp_path / "car.yaml"), "speed_kmh": 100,
            "duration_s": 1.0, "track": "rigid"}  # fmt: skip
    with pytest.raises(ValueError) as error:
        load_scenario_from(tmp_path, data)
    _one_line(error.value, "car.yaml", "wheel_profile = 'worn.prw'", "expected an existing")


def load_scenario_from(tmp_path: Path, data: dict):
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_scenario(path)


def test_the_env_refuses_a_missing_profile_file():
    pytest.importorskip("gymnasium")
    from vtenv.env.yaw_damper import YawDamperEnv

    with pytest.raises(ValueError) as error:
        YawDamperEnv(wheel_profile="no_such_wheel.prw", track="rigid")
    _one_line(error.value, "vehicle_overrides.wheel_profile = 'no_such_wheel.prw'",
              "expected an existing profile file or a built-in name")  # fmt: skip


# --- a truncated model.zip ----------------------------------------------------------------------
def test_evaluate_refuses_a_truncated_model_zip(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    policy = tmp_path / "policy"
    shutil.copytree(SHIPPED_POLICY, policy)
    (policy / "model.zip").write_bytes((SHIPPED_POLICY / "model.zip").read_bytes()[:1000])
    out, report = tmp_path / "out", tmp_path / "metrics.json"
    argv = ["evaluate", "--policy", str(policy), "--baseline", "passive", "--episodes", "1",
            "--quiet", "--out", str(out), "--json", str(report)]  # fmt: skip
    assert main(argv) == 2
    _one_line_error(capsys, "--policy", str(policy), "model.zip", "truncated", "expected")
    assert not out.exists() and not report.exists()


def test_a_damaged_model_zip_is_an_error_naming_the_file(tmp_path):
    pytest.importorskip("stable_baselines3")
    from agents.training import PolicyFileError, TrainedPolicy

    policy = tmp_path / "policy"
    shutil.copytree(SHIPPED_POLICY, policy)
    data = bytearray((SHIPPED_POLICY / "model.zip").read_bytes())
    middle = len(data) // 2
    data[middle : middle + 64] = bytes(64)  # a complete archive with a damaged entry
    (policy / "model.zip").write_bytes(bytes(data))
    with pytest.raises(PolicyFileError) as error:
        TrainedPolicy(policy)
    _one_line(error.value, "model.zip", "expected")
    assert isinstance(error.value, ValueError)


# --- a rail section that is already inclined ----------------------------------------------------
def test_the_shipped_prr_reads_as_inclined_1_40_and_uic60_upright_as_upright():
    file = P.load_rail(INCLINED_PRR, 0)
    assert P.section_inclination(file) == pytest.approx(math.atan(1 / 40), abs=2e-5)
    assert abs(P.section_inclination(P.uic60_upright())) < 1e-5
    assert P.section_inclination(P.uic60_rail("1/20")) == pytest.approx(math.atan(1 / 20), abs=2e-5)


def test_contact_refuses_to_incline_an_inclined_rail_file_again(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["contact", "--wheel", "S1002", "--rail", str(INCLINED_PRR), "--out", str(out)]
    assert main(argv) == 2  # the default --inclination 1/40
    _one_line_error(capsys, "--inclination '1/40'", str(INCLINED_PRR), "already inclined 1:40",
                    "mounted at 1:20", "expected --inclination 0")  # fmt: skip
    assert not out.exists()
    with pytest.raises(P.InclinedSectionError) as error:
        P.load_rail(INCLINED_PRR, "1/40")
    _one_line(error.value, "already inclined 1:40", "expected inclination 0")
    assert isinstance(error.value, ValueError)


def test_the_inclined_rail_file_as_it_is_gives_uic60_1_40_and_says_so(tmp_path, capsys):
    file_out, builtin_out = tmp_path / "file", tmp_path / "builtin"
    assert main(["contact", "--wheel", "S1002", "--rail", str(INCLINED_PRR), "--inclination",
                 "0", "--out", str(file_out)]) == 0  # fmt: skip
    printed = capsys.readouterr().out
    assert f"{INCLINED_PRR} 1:40:" in printed  # labelled with the inclination it has
    assert main(["contact", "--wheel", "S1002", "--rail", "UIC60", "--out", str(builtin_out)]) == 0
    file_summary = json.loads((file_out / "summary.json").read_text())
    builtin_summary = json.loads((builtin_out / "summary.json").read_text())
    assert file_summary["inclination_rad"] == pytest.approx(builtin_summary["inclination_rad"])
    assert file_summary["inclination_rad"] == pytest.approx(math.atan(1 / 40), abs=2e-5)
    got = np.loadtxt(file_out / "conicity.csv", delimiter=",", skiprows=1)
    expected = np.loadtxt(builtin_out / "conicity.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(got, expected, rtol=1e-6, atol=1e-9)  # the same section
    at3 = got[got[:, 0] == 3.0, 1][0]
    assert 0.15 < at3 < 0.2  # 0.1855; inclined twice (1:20) it was 0.0094


def test_a_scenario_inclining_an_inclined_rail_file_names_the_field(tmp_path):
    path = _write_scenario(
        tmp_path, "inclined", vehicle_overrides={"rail_profile": str(INCLINED_PRR)}
    )
    with pytest.raises(ValueError) as error:
        load_scenario(path)
    _one_line(error.value, "rail_inclination = '1/40'", "already inclined 1:40",
              "expected inclination 0")  # fmt: skip


# --- an absurd speed ----------------------------------------------------------------------------
def test_simulate_refuses_an_absurd_speed(tmp_path, capsys):
    path = _write_scenario(tmp_path, "fast", speed_kmh=100_000)
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out)]) == 2
    _one_line_error(capsys, "speed_kmh = 100000", "expected a speed in km/h, 0 < v <= 600")
    assert not out.exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["critical-speed", "manchester_vehicle1", "--high", "100000"],
        ["evaluate", "--baseline", "passive", "--speed-kmh", "100000"],
        ["speed-sweep", "--baseline", "passive", "--speeds", "300", "100000"],
    ],
    ids=["critical-speed", "evaluate", "speed-sweep"],
)
def test_the_speed_options_refuse_an_absurd_speed(tmp_path, capsys, argv):
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out)] if argv[0] != "speed-sweep" else argv) == 2
    _one_line_error(capsys, "'100000'", "expected a speed in km/h, 0 < v <= 600")
    assert not out.exists()


def test_a_scenario_and_the_env_refuse_an_absurd_speed():
    base = {"name": "x", "vehicle": "high_speed_car", "duration_s": 1.0}
    for speed in (100_000, 0, -5, math.inf):
        with pytest.raises(ValueError) as error:
            scenario_from_dict({**base, "speed_kmh": speed})
        _one_line(error.value, f"speed_kmh = {float(speed)!r}", "expected a speed in km/h")
    assert scenario_from_dict({**base, "speed_kmh": 600}).speed_kmh == 600
    pytest.importorskip("gymnasium")
    from vtenv.env.config import EnvConfig

    with pytest.raises(ValueError) as error:
        EnvConfig(speed_kmh=100_000)
    _one_line(error.value, "speed_kmh = 100000.0", "0 < v <= 600")
    with pytest.raises(ValueError) as error:
        EnvConfig(speed_range_kmh=(300, 100_000))
    _one_line(error.value, "speed_range_kmh", "100000", "high <= 600")


# --- a physical derailment ----------------------------------------------------------------------
R150_SECTIONS = [
    {"kind": "tangent", "length_m": 40.0},
    {"kind": "transition", "length_m": 20.0},
    {"kind": "curve", "length_m": 300.0, "radius_m": 150.0, "cant_m": 0.15},
]


def test_a_derailment_is_reported_as_one_with_its_time_and_quantity(tmp_path, capsys):
    """R 150 m at 200 km/h: the leading wheelset climbs the outer (right) rail's flange and
    leaves it at about 0.57 s; the integration used to go on until the frame passed its numeric
    limit at 0.62 s and report "diverged: check the step size"."""
    path = _write_scenario(tmp_path, "r150", vehicle="chinese_passenger_car", speed_kmh=200,
                           duration_s=2.0, irregularity={"spectrum": None},
                           track={"model": "rigid", "design": "sections",
                                  "sections": R150_SECTIONS, "start_m": 20.0})  # fmt: skip
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out), "--quiet"]) == 3
    err = _one_line_error(capsys, "derailed", "wheelset1 lateral displacement = -40.",
                          "right wheel's flange", "expected a speed, curve and cant")  # fmt: skip
    assert "diverged" not in err and "check the step size" not in err
    t = float(err.split("t = ")[1].split(" s")[0])
    assert 0.5 < t < 0.6
    assert sorted(p.name for p in out.iterdir()) == ["run.json"]
    assert json.loads((out / "run.json").read_text())["status"] == "derailed"


def test_the_env_terminates_a_derailment_as_derailed():
    pytest.importorskip("gymnasium")
    from vtenv.env.monitors import CAUSES
    from vtenv.env.yaw_damper import YawDamperEnv
    from vtenv.physics.vehicle import layout as V

    assert CAUSES[-2:] == ("derailed", "diverged")  # added before the existing last cause
    env = YawDamperEnv(track="rigid", episode_length_s=0.2)
    env.reset(seed=0)
    env.sim.perturb(V.WHEELSET_1, V.LATERAL, -0.045, -0.2)  # beyond the flange, at 0.2 m/s
    _, _, terminated, truncated, info = env.step(np.zeros(4, np.float32))
    assert terminated and not truncated
    assert info["termination"] == "derailed"
    assert "simulation derailed at t = 0.0001 s" in info["termination_message"]


# --- the env and its scenario's track model -----------------------------------------------------
def test_the_env_takes_the_scenario_s_track_model(tmp_path):
    pytest.importorskip("gymnasium")
    from vtenv.env.yaw_damper import YawDamperEnv

    data = yaml.safe_load((SCENARIO_DIR / "tangent_worn_wheels.yaml").read_text())
    assert data["track"]["model"] == "flexible"  # the default env's documented track
    data["track"]["model"] = "rigid"
    path = tmp_path / "rigid_scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    env = YawDamperEnv(scenario=str(path), episode_length_s=0.1)
    assert env.sim.track == "rigid" and env.scenario.track.model == "rigid"
    assert YawDamperEnv(scenario=str(path), track="lumped").sim.track == "lumped"  # track= wins
    with pytest.raises(ValueError) as error:
        YawDamperEnv(track="elastic")
    _one_line(error.value, "track = 'elastic'", "expected one of")


# --- reset(seed=-1) first -----------------------------------------------------------------------
@pytest.mark.parametrize("seed", [-1, 1.5, True, "3"])
def test_a_bad_first_reset_seed_is_a_value_error_and_the_env_still_works(seed):
    gym = pytest.importorskip("gymnasium")
    import vtenv  # noqa: F401  (registers the ids)

    env = gym.make("vtenv/YawDamper-v0", track="rigid", episode_length_s=0.05)
    u = env.unwrapped
    time, q = u.sim.time, u.sim.q.copy()
    with pytest.raises(ValueError) as error:
        env.reset(seed=seed)
    _one_line(error.value, f"reset seed = {seed!r}", "expected None or an integer >= 0")
    assert u._np_random is None and u.sim.time == time  # nothing seeded, nothing moved
    np.testing.assert_array_equal(u.sim.q, q)
    obs, _ = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert obs.shape == env.observation_space.shape and np.isfinite(reward)
    env.close()


def test_the_vector_env_refuses_a_negative_seed():
    pytest.importorskip("gymnasium")
    from vtenv.env.vector import sub_env_seeds

    assert sub_env_seeds(3, 2) == [3, 4]
    for seed in (-1, [0, -2]):
        with pytest.raises(ValueError) as error:
            sub_env_seeds(seed, 2)
        _one_line(error.value, "-", "expected None or an integer >= 0")


def test_a_run_on_the_inclined_rail_file_is_labelled_with_its_own_inclination(tmp_path, capsys):
    path = _write_scenario(tmp_path, "as_is", duration_s=0.1, irregularity={"spectrum": None},
                           vehicle_overrides={"rail_profile": str(INCLINED_PRR),
                                              "rail_inclination": "0"})  # fmt: skip
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rail_inclination"] == "1:40 (the file's own)"
    assert P.mounted_inclination("UIC60", "1/40") == "1/40"


def test_critical_speed_refuses_a_vehicle_file_with_a_missing_profile(tmp_path, capsys):
    vehicle = yaml.safe_load(
        (SCENARIO_DIR.parent / "vehicles" / "manchester_vehicle1.yaml").read_text()
    )
    vehicle["rail_profile"] = str(tmp_path / "gone.prr")
    path = tmp_path / "car.yaml"
    path.write_text(yaml.safe_dump(vehicle))
    out = tmp_path / "out"
    assert main(["critical-speed", str(path), "--out", str(out)]) == 2
    _one_line_error(capsys, str(path), f"rail_profile = '{tmp_path / 'gone.prr'}'",
                    "expected an existing profile file or a built-in name (UIC60")  # fmt: skip
    assert not out.exists()
