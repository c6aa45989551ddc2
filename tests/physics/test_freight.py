"""The freight wagon on three-piece bogies: friction wedge hysteresis, centre-plate torque,
static equilibrium, symmetry, scenario dispatch and input errors."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from vtenv.physics.freight import layout as F
from vtenv.physics.freight import model as M
from vtenv.physics.freight.params import FreightWagon, wagon_from_dict
from vtenv.physics.freight.simulator import FreightSimulation
from vtenv.physics.vehicle.model import WO_LATERAL_FORCE, WO_VERTICAL_FORCE

CONFIGS = Path(__file__).resolve().parents[2] / "vtenv" / "configs" / "vehicles"
WAGONS = ("c62_empty", "c62_loaded")


def load(name: str) -> FreightWagon:
    return wagon_from_dict(yaml.safe_load((CONFIGS / f"{name}.yaml").read_text()))


@pytest.fixture(scope="module")
def empty_sim():
    return FreightSimulation(load("c62_empty"), speed=78 / 3.6)


def _single_element(sim, kind, sign=None):
    """One row of the wagon's element table (friction slot 0), and the arguments to evaluate
    the kernel with only that element."""
    rows = sim.tables.elements
    picks = [e for e in range(rows.shape[0]) if int(rows[e, M.FE_KIND]) == kind]
    if sign is not None:
        picks = [e for e in picks if rows[e, M.FE_SIGN] == sign]
    row = rows[picks[0]].copy()
    row[M.FE_STATE] = 0.0
    return row


def _drive(sim, row, coordinate_index, stroke):
    """Evaluate the kernel with the one element ``row`` along a prescribed ``stroke`` of one
    coordinate (quasi-static, rate from the finite difference): element outputs per sample."""
    elements = row[None, :].copy()
    state = np.zeros(4)
    (bodies, _, d_s0, d_ds, design, i_s0, i_ds, irr, wheel, wheel_meta, rail, rail_meta, cp,
     klr, knu, kval, ksl, _) = sim._model  # fmt: skip
    out = np.zeros((1, M.EO_COLUMNS))
    force = np.zeros(F.N_DOF)
    dt = 0.01
    history = []
    for k, value in enumerate(stroke):
        q = sim.q.copy()
        qd = np.zeros(F.N_DOF)
        q[coordinate_index] += value
        qd[coordinate_index] = (value - stroke[k - 1]) / dt if k else 0.0
        M.freight_forces(q, qd, state, True, 0.0, sim.speed, bodies, elements, d_s0, d_ds,
                         design, i_s0, i_ds, irr, wheel, wheel_meta, rail, rail_meta, cp, klr,
                         knu, kval, ksl, sim.rail_motion, force, sim.wheel_out.copy(), out,
                         sim.rail_loads.copy(), sim.creep_state.copy(), sim._steady,
                         *sim._work)  # fmt: skip
        history.append(out[0].copy())
    return np.array(history)


def test_wedge_coulomb_hysteresis_follows_mu_times_the_wedge_normal_force(empty_sim):
    """A front wedge under a slow vertical stroke of the bolster (+-6 mm at 0.1 Hz): a Coulomb
    loop -- friction against the stroke, |F| = mu N within 2 % wherever it slides, N = P cot a
    growing with the wedge spring's compression (variable friction) -- and a stuck phase after
    each reversal no longer than the stick spring's travel."""
    sim = empty_sim
    wagon = sim.vehicle
    row = _single_element(sim, M.K_WEDGE, sign=1.0)
    t = np.arange(0.0, 20.0, 0.01)
    stroke = -6e-3 * np.sin(2 * math.pi * 0.1 * t)  # bolster down first: compression > 0
    history = _drive(sim, row, F.dof(F.BOLSTER_1, F.VERTICAL), stroke)
    normal = history[:, M.EO_NORMAL]
    friction = history[:, M.EO_FRICTION_1]
    lateral = history[:, M.EO_FRICTION_2]
    sliding = history[:, M.EO_SLIDING] > 0.5
    mu = wagon.wedge.friction
    cot = 1.0 / math.tan(math.radians(wagon.wedge.angle_deg))
    s0 = sim.tables.nest_static_compression
    # the normal force follows the wedge spring: N = k_w (s_0 + compression) cot(alpha)
    compression = -stroke  # the bolster going down compresses the wedge spring
    np.testing.assert_allclose(normal, wagon.wedge.spring_stiffness * (s0 + compression) * cot,
                               rtol=1e-9)  # fmt: skip
    assert sliding.mean() > 0.8  # the stroke is much longer than the stick travel
    ratio = np.abs(friction[sliding]) / (mu * normal[sliding])
    np.testing.assert_allclose(ratio, 1.0, atol=0.02)
    np.testing.assert_allclose(lateral, 0.0, atol=1e-9)
    # against the motion: friction resists the compression rate (force along s opposes it)
    rate = np.gradient(compression)
    moving = sliding & (np.abs(rate) > 1e-6)
    assert np.all(np.sign(friction[moving]) == np.sign(rate[moving]))
    # a loop: at the same compression the down-stroke force exceeds the up-stroke force by 2 mu N
    total = wagon.wedge.spring_stiffness * (s0 + compression) + friction
    down = (rate > 0) & sliding & (np.abs(compression) < 1e-3)
    up = (rate < 0) & sliding & (np.abs(compression) < 1e-3)
    gap = np.mean(total[down]) - np.mean(total[up])
    assert gap == pytest.approx(2 * mu * wagon.wedge.spring_stiffness * s0 * cot, rel=0.02)
    # energy dissipated per cycle: the loop's area, 2 x integral of mu N over the +-A stroke =
    # 4 mu cot(a) k_w s_0 A, less the stick travel mu N / k_t after each reversal (~3 %)
    cycle = t >= 10.0
    area = abs(np.trapezoid(friction[cycle], compression[cycle]))
    n0 = wagon.wedge.spring_stiffness * s0 * cot
    stick = mu * n0 / wagon.wedge.presliding_stiffness
    expected = 4 * mu * n0 * (6e-3 - stick)
    assert area == pytest.approx(expected, rel=0.03)
    assert area < 4 * mu * n0 * 6e-3  # and below the rigid-plastic loop


def test_wedge_friction_circle_couples_vertical_and_lateral_slip(empty_sim):
    """Lateral and vertical friction share one Coulomb circle: a diagonal stroke slides with
    |F| = mu N and the force along the slip direction."""
    sim = empty_sim
    row = _single_element(sim, M.K_WEDGE, sign=-1.0)
    t = np.arange(0.0, 5.0, 0.01)
    stroke = 4e-3 * np.sin(2 * math.pi * 0.2 * t)
    q_index = F.dof(F.BOLSTER_1, F.LATERAL)
    history = _drive(sim, row, q_index, stroke)
    sliding = history[:, M.EO_SLIDING] > 0.5
    f = np.hypot(history[:, M.EO_FRICTION_1], history[:, M.EO_FRICTION_2])
    mu = sim.vehicle.wedge.friction
    np.testing.assert_allclose(f[sliding], mu * history[sliding, M.EO_NORMAL], rtol=1e-9)
    assert np.max(np.abs(history[:, M.EO_FRICTION_2])) == pytest.approx(
        mu * history[0, M.EO_NORMAL], rel=0.02
    )


def test_centre_plate_friction_torque(empty_sim):
    """Bolster yawed slowly under the car body: torque mu N (2/3) R while sliding."""
    sim = empty_sim
    wagon = sim.vehicle
    row = _single_element(sim, M.K_CENTRE_YAW)
    t = np.arange(0.0, 10.0, 0.01)
    stroke = 0.01 * np.sin(2 * math.pi * 0.1 * t)
    history = _drive(sim, row, F.dof(F.BOLSTER_1, F.YAW), stroke)
    sliding = history[:, M.EO_SLIDING] > 0.5
    assert sliding.mean() > 0.8
    plate_load = wagon.carbody.mass * 9.81 / 2
    np.testing.assert_allclose(history[:, M.EO_NORMAL], plate_load, rtol=1e-9)
    torque = wagon.centre_plate.friction * plate_load * 2 / 3 * wagon.centre_plate.radius
    np.testing.assert_allclose(np.abs(history[sliding, M.EO_FRICTION_1]), torque, rtol=0.02)


@pytest.mark.parametrize("name", WAGONS)
def test_static_equilibrium_wheel_loads_and_no_drift(name):
    wagon = load(name)
    sim = FreightSimulation(wagon, speed=78 / 3.6)
    res = sim.run(0.3, record_rate=500)
    share = 9.81 * wagon.total_mass / 8
    q = res.wheel[:, :, WO_VERTICAL_FORCE]
    np.testing.assert_allclose(q, share, rtol=5e-3)  # the 0.5 %
    np.testing.assert_allclose(q[:, 0::2], q[:, 1::2], rtol=1e-12)  # left = right
    assert np.ptp(res.q[:, F.dof(F.CARBODY, F.VERTICAL)]) < 1e-7
    assert np.max(np.abs(res.acc[-1, : F.SIDEFRAME_X0])) < 0.05


def test_centred_wagon_on_perfect_tangent_stays_centred(empty_sim):
    sim = empty_sim
    sim.reset()
    res = sim.run(1.0, record_rate=200)
    lateral = [F.dof(b, c) for b in range(F.N_BODIES) for c in (F.LATERAL, F.ROLL, F.YAW)]
    assert np.max(np.abs(res.q[:, lateral])) < 1e-12
    assert np.max(np.abs(res.q[:, F.SIDEFRAME_X0 :])) < 1e-12
    np.testing.assert_allclose(res.wheel[:, 0::2, WO_LATERAL_FORCE],
                               -res.wheel[:, 1::2, WO_LATERAL_FORCE], atol=1e-6)  # fmt: skip


def test_mirror_symmetry_of_a_lateral_perturbation(empty_sim):
    """+2 mm and -2 mm on every wheelset: exactly mirrored responses (lateral, roll, yaw and the
    side frames' longitudinal motion with left and right swapped)."""
    sim = empty_sim
    runs = []
    for sign in (1.0, -1.0):
        sim.reset()
        for w in F.WHEELSETS:
            sim.perturb(w, F.LATERAL, sign * 2e-3)
        sim.evaluate()
        runs.append(sim.run(0.5, record_rate=200))
    plus, minus = runs
    symmetric = [F.dof(b, c) for b in range(F.N_BODIES) if b not in F.SIDEFRAMES
                 for c in (F.LATERAL, F.ROLL, F.YAW)]  # fmt: skip
    np.testing.assert_allclose(plus.q[:, symmetric], -minus.q[:, symmetric], atol=1e-9)
    swap = {F.SIDEFRAME_1L: F.SIDEFRAME_1R, F.SIDEFRAME_1R: F.SIDEFRAME_1L,
            F.SIDEFRAME_2L: F.SIDEFRAME_2R, F.SIDEFRAME_2R: F.SIDEFRAME_2L}  # fmt: skip
    for a, b in swap.items():
        np.testing.assert_allclose(plus.q[:, F.dof(a, F.LATERAL)],
                                   -minus.q[:, F.dof(b, F.LATERAL)], atol=1e-9)  # fmt: skip
        np.testing.assert_allclose(plus.q[:, F.sideframe_x(a)], minus.q[:, F.sideframe_x(b)],
                                   atol=1e-9)  # fmt: skip
    assert np.max(np.abs(plus.q[:, F.dof(F.WHEELSET_1, F.LATERAL)])) > 1e-3  # it did move


def test_layout_names_every_dof():
    assert len(F.DOF_NAMES) == F.N_DOF == 59
    assert len(set(F.DOF_NAMES)) == F.N_DOF
    assert F.dof_name(F.dof(F.WHEELSET_2, F.PITCH)) == "wheelset2.spin"
    assert F.dof_name(F.sideframe_x(F.SIDEFRAME_2R)) == "sideframe2R.longitudinal"
    # the passenger car's per-body indices name the same kinds of body
    from vtenv.physics.vehicle import layout as V

    assert (F.CARBODY, F.WHEELSETS, F.FRAMES) == (V.CARBODY, V.WHEELSETS, V.FRAMES)


def _config(name="c62_empty"):
    return yaml.safe_load((CONFIGS / f"{name}.yaml").read_text())


@pytest.mark.parametrize(
    ("path", "value", "expected"),
    [
        (("wedge", "friction"), 1.5, "wedge.friction = 1.5"),
        (("wedge", "angle_deg"), 95.0, "wedge.angle_deg = 95.0"),
        (("pedestal", "lateral_clearance"), -0.001, "pedestal.lateral_clearance = -0.001"),
        (("carbody", "mass"), "heavy", "carbody.mass"),
        (("side_bearer", "lateral_semi_spacing"), 0.1, "side_bearer.lateral_semi_spacing = 0.1"),
        (("wedge", "spring_stiffness"), 3.0e6, "wedge.spring_stiffness = 3000000.0"),
    ],
)
def test_bad_values_are_named(path, value, expected):
    data = _config()
    data[path[0]][path[1]] = value
    with pytest.raises(ValueError, match=expected.replace(".", r"\.").replace("(", r"\(")):
        wagon_from_dict(data)


def test_unknown_and_missing_keys_are_named():
    data = _config()
    data["wedge"]["fricton"] = 0.3
    with pytest.raises(ValueError, match="fricton"):
        wagon_from_dict(data)
    data = _config()
    del data["centre_plate"]["radius"]
    with pytest.raises(ValueError, match="radius"):
        wagon_from_dict(data)


def test_wedge_lock_up_is_refused():
    data = _config()
    data["wedge"]["angle_deg"] = 10.0  # mu cot(10 deg) = 1.7: the wedge would jam
    with pytest.raises(ValueError, match="wedge locks"):
        wagon_from_dict(data)


def test_freight_scenarios_dispatch_to_the_wagon_model():
    from vtenv.config.scenario import load_scenario

    for name, vehicle in (("paper_c62_empty_78kmh", "c62_empty"),
                          ("paper_c62_loaded_78kmh", "c62_loaded")):  # fmt: skip
        scenario = load_scenario(name)
        assert scenario.speed_kmh == 78
        assert scenario.track.model == "flexible"
        assert scenario.irregularity.spectrum == "chinese_trunk_line"
        assert scenario.contact.normal == "paper_g"
        wagon = scenario.vehicle_params()
        assert isinstance(wagon, FreightWagon) and wagon.name == vehicle


def test_conical_tb_tread_option():
    """The TB tread: a 1:20 cone with the paper's conical G law."""
    from vtenv.physics.contact.model import ContactModel

    wagon = dataclasses.replace(load("c62_empty"), wheel_profile="cone:1/20")
    sim = FreightSimulation(wagon, speed=78 / 3.6,
                            contact=ContactModel(normal="paper_g", tread="conical"))  # fmt: skip
    np.testing.assert_allclose(sim.wheel_out[:, WO_VERTICAL_FORCE],
                               sim.tables.static_wheel_load, rtol=5e-3)  # fmt: skip


def test_scenario_builds_the_wagon_on_the_coupled_flexible_track():
    """The paper's scenario: FreightSimulation on the flexible track, started in the coupled
    static equilibrium (every wheel at Q0 within 0.5 %, the rails sagged under them)."""
    from vtenv.config.scenario import build, load_scenario

    scenario = dataclasses.replace(load_scenario("paper_c62_empty_78kmh"), duration_s=0.2)
    sim = build(scenario)
    assert isinstance(sim, FreightSimulation) and sim.track == "flexible"
    np.testing.assert_allclose(sim.wheel_out[:, WO_VERTICAL_FORCE],
                               sim.tables.static_wheel_load, rtol=5e-3)  # fmt: skip
    assert np.all(sim.rail_motion[:, 0:2] != 0.0)  # the rails carry the wagon
    res = sim.run(0.1, record_rate=500)
    # rolling over discrete sleepers (0.6 m at 21.7 m/s, 36 Hz) modulates the loads by ~1 %
    np.testing.assert_allclose(res.wheel[:, :, WO_VERTICAL_FORCE],
                               sim.tables.static_wheel_load, rtol=0.02)  # fmt: skip
    mean = res.wheel[:, :, WO_VERTICAL_FORCE].mean()
    assert mean == pytest.approx(sim.tables.static_wheel_load, rel=5e-3)


def test_critical_speed_dispatches_on_the_vehicle_type():
    from vtenv.analysis.critical_speed import simulation_class
    from vtenv.physics.simulator import Simulation

    assert simulation_class(load("c62_empty")) is FreightSimulation
    from vtenv.physics.vehicle.params import vehicle_from_dict

    car = vehicle_from_dict(yaml.safe_load((CONFIGS / "chinese_passenger_car.yaml").read_text()))
    assert simulation_class(car) is Simulation


@pytest.mark.slow
def test_empty_wagon_hunts_at_78_kmh_and_the_loaded_one_does_not():
    """Perfect tangent track, every wheelset kicked 10 mm: the empty wagon settles on a flange-
    to-flange limit cycle (amplitude > 5 mm, 1.5-3.5 Hz); the loaded wagon's motion stays below
    0.5 mm (no bogie hunting)."""
    from vtenv.analysis.critical_speed import hunting_trial
    from vtenv.config.scenario import load_scenario

    contact = load_scenario("paper_c62_empty_78kmh").contact
    empty = hunting_trial(load("c62_empty"), 78.0, contact=contact, perturbation_mm=10.0,
                          duration_s=6.0)  # fmt: skip
    assert empty.hunting and empty.amplitude_mm > 5.0
    assert 1.5 < empty.frequency_hz < 3.5
    loaded = hunting_trial(load("c62_loaded"), 78.0, contact=contact, perturbation_mm=10.0,
                           duration_s=6.0)  # fmt: skip
    assert loaded.amplitude_mm < 0.5


@pytest.mark.slow  # ~40 s on the shared machine (build, 1 s run, four figures)
def test_vtenv_simulate_runs_the_wagon_with_the_passenger_car_outputs(tmp_path):
    """``vtenv simulate`` on the paper's C62 scenario (1 s, rigid track): every file and every
    summary key of the passenger car, the wagon's 59 coordinates named in the time series."""
    from vtenv.analysis.summary import SUMMARY_KEYS
    from vtenv.cli import main
    from vtenv.config.scenario import SCENARIO_DIR

    data = yaml.safe_load((SCENARIO_DIR / "paper_c62_empty_78kmh.yaml").read_text())
    data.update(duration_s=1.0, track={"model": "rigid", "design": "tangent"})
    path = tmp_path / "c62.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out), "--csv"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary)[: len(SUMMARY_KEYS)] == list(SUMMARY_KEYS)
    assert summary["vehicle"] == "c62_empty" and len(summary["wheel_lateral_force_max_kN"]) == 8
    arrays = np.load(out / "timeseries.npz")
    assert arrays["q"].shape[1] == F.N_DOF
    assert tuple(arrays["dof_names"]) == F.DOF_NAMES
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert "sideframe2R.longitudinal_m" in header and "wheelset1.spin_rad" in header
    for name in ("wheelset_lateral.png", "wheel_forces.png", "derailment_quotient.png",
                 "accelerations.png", "run.json", "scenario_resolved.yaml"):  # fmt: skip
        assert (out / name).is_file()
