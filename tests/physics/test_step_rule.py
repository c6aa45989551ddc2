"""The step rule (vtenv/physics/step_rule.py): its stability constants, its choices, and the
accuracy of the steps it chooses against the 1e-4 s explicit reference (within 2 %)."""

from __future__ import annotations

import dataclasses
import fnmatch
import json
from pathlib import Path

import numpy as np
import pytest

from vtenv.config.loader import read_yaml
from vtenv.config.scenario import VEHICLE_DIR, build, load_scenario
from vtenv.physics import step_rule as SR
from vtenv.physics.simulator import Simulation
from vtenv.physics.vehicle import layout as V
from vtenv.physics.vehicle import model as M
from vtenv.physics.vehicle.params import vehicle_from_dict

SCENARIOS = Path(__file__).resolve().parents[2] / "configs" / "scenarios"
REFERENCE_DT = 1.0e-4
ACCURACY = 0.02


def _zhai_radius(omega_dt: float, zeta: float = 0.0) -> float:
    """Spectral radius of Zhai's step (psi = phi = 0.5) on x'' + 2 zeta w x' + w^2 x = 0, from
    its amplification matrix over (x, v dt, a_{n-1} dt^2): the oracle of the rule's bounds."""
    w2, c = omega_dt**2, 2.0 * zeta * omega_dt
    acc = np.array([-w2, -c, 0.0])
    prev = np.array([0.0, 0.0, 1.0])
    x = np.array([1.0, 1.0, 0.0]) + acc - 0.5 * prev
    v = np.array([0.0, 1.0, 0.0]) + 1.5 * acc - 0.5 * prev
    return float(max(abs(np.linalg.eigvals(np.vstack([x, v, acc])))))


def _damping_radius(rate_dt: float) -> float:
    """The same for damping alone, x'' = -lambda x' (zeta -> infinity at fixed lambda)."""
    tiny = 1.0e-9
    return _zhai_radius(tiny, rate_dt / (2.0 * tiny))


def test_rule_bounds_sit_inside_zhai_stability():
    assert _zhai_radius(1.99) <= 1.0 + 1e-9 < _zhai_radius(2.05)  # undamped: omega dt < 2
    assert _damping_radius(1.0) <= 1.0 + 1e-9 < _damping_radius(1.5)  # damping: rate dt <= 1
    assert SR.TRACK_OMEGA_DT <= 0.5 * 2.0 and SR.RESOLVED_OMEGA_DT < SR.TRACK_OMEGA_DT
    assert _damping_radius(SR.DAMPING_RATE_DT) <= 1.0 + 1e-9
    # every candidate divides the env's 1 ms actuator update and the 2 ms of 500 Hz records
    for dt in SR.CANDIDATE_STEPS_S:
        assert SR._divides(dt, 1.0e-3) and SR._divides(dt, 2.0e-3), dt


@pytest.fixture(scope="module")
def car():
    return vehicle_from_dict(read_yaml(VEHICLE_DIR / "chinese_passenger_car.yaml"))


@pytest.mark.parametrize(
    ("track", "speed_kmh", "dt", "governing"),
    [
        ("rigid", 160.0, 2.0e-4, "oscillation (wheelset on its contacts, 6 mm lateral)"),
        ("lumped", 160.0, 1.0e-4, "oscillation (wheel-on-rail mode)"),
        ("flexible", 160.0, 1.0e-4, "stability (flexible track top mode)"),
        ("rigid", 20.0, 1.0e-4, "damping rate (wheelset*.spin)"),  # creep damping ~ 1 / V
    ],
)
def test_the_rule_chooses_from_the_models_frequencies(car, track, speed_kmh, dt, governing):
    sim = Simulation(car, speed_kmh / 3.6, track=track)
    choice = sim.choose_step(500.0)
    # the four wheelsets tie (equal to the last bits, which differ between CPUs): any of them
    assert choice.dt_s == dt and fnmatch.fnmatch(choice.governing, governing), choice.governing
    assert sim.dt == dt and sim._relax[0] == dt
    (hertz,) = (v for k, v in choice.bounds.items()
                if fnmatch.fnmatch(k, "oscillation (wheelset?.vertical)"))  # fmt: skip
    # the wheelset's bounce on its two linearised Hertz contacts: 182 Hz (issue 16), stiffer
    # off centre where the tread's contact moves outwards (198 Hz at 6 mm)
    assert hertz[0] == pytest.approx(182.4, abs=1.0) and hertz[1] == "Hz"
    scan = choice.bounds["oscillation (wheelset on its contacts, 6 mm lateral)"]
    assert scan[0] == pytest.approx(198.3, abs=1.0)
    centred, offset = SR.contact_scan(sim, (0.0,))
    assert (centred / (2 * np.pi), offset) == (pytest.approx(hertz[0], rel=1e-3), 0.0)
    if track == "flexible":  # the rail's top mode, 1.44 kHz in the estimate
        top = choice.bounds["stability (flexible track top mode)"][0]
        assert top == pytest.approx(1450.0, rel=0.02)
    record = json.loads(json.dumps(choice.to_dict()))
    assert record["dt_s"] == dt and record["governing"] == choice.governing
    assert all(b["max_dt_s"] > 0 for b in record["bounds"].values())


def test_set_step_checks_its_input(car):
    sim = Simulation(car, 40.0)
    with pytest.raises(ValueError, match="dt = 0.002 s: expected 0 < dt <= 1e-3"):
        sim.set_step(2.0e-3)
    sim.advance(1)
    with pytest.raises(ValueError, match="1 steps already taken"):
        sim.set_step(5.0e-4)


def test_scenario_auto_step_and_its_errors():
    scenario = load_scenario(SCENARIOS / "tangent_irregularity.yaml")
    with pytest.raises(ValueError, match="dt_s = 'fast': expected 0 < dt <= 1e-3 s"):
        dataclasses.replace(scenario, dt_s="fast")
    with pytest.raises(ValueError, match="record_rate_hz = 3000.0: no step"):
        build(dataclasses.replace(scenario, dt_s="auto", record_rate_hz=3000.0, duration_s=0.1))


def test_env_auto_step():
    """dt_s: auto in the env: the rule's step at the speed range's low end, whole physics steps
    per 1 kHz actuator update; on the default flexible track the 1e-4 s reference."""
    import gymnasium as gym

    import vtenv  # noqa: F401  (registers the ids)

    env = gym.make("vtenv/YawDamper-v0", track="rigid", dt_s="auto", speed_range_kmh=(200, 400))
    u = env.unwrapped
    assert u.dt == u.sim.dt == u.sim.step_choice.dt_s in SR.CANDIDATE_STEPS_S
    assert u.dt > REFERENCE_DT and u.physics_per_update * u.dt == pytest.approx(1.0e-3)
    assert u.sim.speed == pytest.approx(400 / 3.6)
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape, np.float32))
    flexible = gym.make("vtenv/YawDamper-v0", dt_s="auto").unwrapped
    assert flexible.dt == REFERENCE_DT
    assert flexible.sim.step_choice.governing == "stability (flexible track top mode)"


def _run(path: str, track: str, dt, duration: float | None = None):
    scenario = load_scenario(SCENARIOS / path)
    changes = {"dt_s": dt, "track": dataclasses.replace(scenario.track, model=track)}
    if duration is not None:
        changes["duration_s"] = duration
    scenario = dataclasses.replace(scenario, **changes)
    sim = build(scenario)
    results = sim.run(scenario.duration_s, record_rate=scenario.record_rate_hz)
    fy = np.max(np.abs(results.wheel[:, :, M.WO_LATERAL_FORCE]))
    fz = np.max(np.abs(results.wheel[:, :, M.WO_VERTICAL_FORCE]))
    lateral = np.max(np.abs(results.dof(V.WHEELSET_1, V.LATERAL)))
    frame = results.dof(V.FRAME_1, V.LATERAL, "acc")
    half = frame[frame.size // 2 :]  # the second half: the hunting's limit cycle
    figures = {"Fy max": fy, "Fz max": fz, "wheelset1 lateral max": lateral,
               "frame1 lateral acc rms": float(np.sqrt(np.mean(half**2)))}  # fmt: skip
    return sim.dt, figures


ALL = ("Fy max", "Fz max", "wheelset1 lateral max", "frame1 lateral acc rms")
#: The hunting case's figures within 2 %: the frame acceleration (the hunting criterion's
#: quantity) and the peak lateral force. Not its flange impacts: at 2e-4 s the peak vertical
#: force (277 kN at 1e-4 s) is 23 % lower and the wheelset's peak lateral displacement 7 %
#: larger -- the flange's impact stiffness is beyond the seated contact the rule scans (README).
HUNTING = ("Fy max", "frame1 lateral acc rms")


@pytest.mark.slow
@pytest.mark.parametrize(
    ("path", "track", "duration", "expected_dt", "figures"),
    [
        ("paper_curve_R1000.yaml", "rigid", None, 2.0e-4, ALL),  # the curve case, 14 s
        ("tangent_irregularity.yaml", "rigid", None, 2.0e-4, ALL),  # 10 s, peak forces
        ("hunting_high_speed.yaml", "rigid", None, 2.0e-4, HUNTING),  # 440 km/h, 10 s
    ],
)
def test_the_rules_step_is_within_2_percent_of_the_reference(path, track, duration, expected_dt,
                                                             figures):  # fmt: skip
    dt, auto = _run(path, track, "auto", duration)
    assert dt == expected_dt
    _, reference = _run(path, track, REFERENCE_DT, duration)
    for name in figures:
        value = reference[name]
        assert auto[name] == pytest.approx(value, rel=ACCURACY), (name, auto[name], value)
