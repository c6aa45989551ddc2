"""The 35-DOF passenger car on rigid track: equilibrium, symmetry, Klingel, hunting, errors."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from vtenv.physics.contact.characteristics import equivalent_conicity, geometry_table
from vtenv.physics.simulator import Simulation, SimulationDiverged, reference_run
from vtenv.physics.vehicle import layout as V
from vtenv.physics.vehicle import model as M
from vtenv.physics.vehicle.params import vehicle_from_dict

CONFIGS = Path(__file__).resolve().parents[2] / "vtenv" / "configs" / "vehicles"
VEHICLES = ("chinese_passenger_car", "manchester_vehicle1", "high_speed_car")


def load(name):
    return vehicle_from_dict(yaml.safe_load((CONFIGS / f"{name}.yaml").read_text()))


@pytest.mark.parametrize("name", VEHICLES)
def test_static_equilibrium_wheel_loads_and_no_drift(name):
    car = load(name)
    sim = Simulation(car, speed=30.0)
    res = sim.run(0.3, record_rate=500)
    share = 9.81 * car.total_mass / 8
    q = res.wheel[:, :, M.WO_VERTICAL_FORCE]
    np.testing.assert_allclose(q, share, rtol=5e-3)  # the 0.5 %
    np.testing.assert_allclose(q[:, 0::2], q[:, 1::2], rtol=1e-12)  # left = right
    lateral = [V.dof(b, c) for b in range(V.N_BODIES) for c in (V.LATERAL, V.ROLL, V.YAW)]
    assert np.max(np.abs(res.q[:, lateral])) < 1e-12  # a centred car stays centred
    assert np.ptp(res.q[:, V.dof(V.CARBODY, V.VERTICAL)]) < 1e-8


def test_klingel_wavelength_of_a_free_conical_wheelset():
    """Cone 1:20, primary suspension made very soft, 10 m/s: the wheelset runs its kinematic
    oscillation with Klingel's wavelength 2 pi sqrt(r0 b / lambda), b half the distance between
    the contact points and lambda the equivalent conicity of the pair (roll free, as in the
    running wheelset)."""
    car = load("manchester_vehicle1")
    soft = dataclasses.replace(car.primary, kx=1e3, ky=1e3, cx=0.0, cy=0.0)
    car = dataclasses.replace(car, primary=soft, wheel_profile="cone:0.05")
    speed = 10.0
    sim = Simulation(car, speed=speed)
    sim.perturb(V.WHEELSET_1, V.LATERAL, 0.002)
    res = sim.run(6.0, record_rate=200)
    y = res.dof(V.WHEELSET_1, V.LATERAL)
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    crossings = res.t[up] - y[up] * (res.t[up + 1] - res.t[up]) / (y[up + 1] - y[up])
    wavelength = np.mean(np.diff(crossings)) * speed
    table = geometry_table(sim.pair, np.linspace(-0.004, 0.004, 81))
    lam = equivalent_conicity(table, np.array([0.002]))[0]
    klingel = 2 * math.pi * math.sqrt(0.46 * table.half_contact_distance / lam)
    assert wavelength == pytest.approx(klingel, rel=0.05)


def _wheelset_amplitude(name, speed_kmh, duration=3.0):
    sim = Simulation(load(name), speed=speed_kmh / 3.6)
    for w in V.WHEELSETS:
        sim.perturb(w, V.LATERAL, 0.003)
    res = sim.run(duration, record_rate=500)
    y = np.abs(res.dof(V.WHEELSET_1, V.LATERAL))
    return y[-len(y) // 4 :].max()


def test_hunting_above_critical_speed_and_decay_below():
    assert _wheelset_amplitude("manchester_vehicle1", 100.0) < 1e-4  # decays from 3 mm
    assert _wheelset_amplitude("manchester_vehicle1", 300.0) > 3e-3  # sustained hunting


def test_zhai_method_matches_a_reference_integrator():
    """Steady creep (the reference integrates no creep state): Zhai at 1e-4 s against DOP853;
    then the default relaxed creep (tau = a / V ~ 0.1 ms) stays close to the steady one."""
    from vtenv.physics.contact.model import ContactModel

    car = load("high_speed_car")
    sims = [Simulation(car, speed=60.0, contact=ContactModel(relaxation=relax))
            for relax in (False, True)]  # fmt: skip
    for sim in sims:
        sim.perturb(V.WHEELSET_1, V.LATERAL, 0.002)
        sim.perturb(V.CARBODY, V.LATERAL, 0.005)
        sim.evaluate()
    q_ref, _ = reference_run(sims[0], 0.05)
    for sim in sims:
        sim.run(0.05)
    assert np.max(np.abs(sims[0].q - q_ref)) < 2e-6
    assert np.max(np.abs(sims[1].q - q_ref)) < 1e-5


def test_config_errors_name_the_field():
    data = yaml.safe_load((CONFIGS / "manchester_vehicle1.yaml").read_text())
    bad = dict(data, carbody=dict(data["carbody"], mass=-32000))
    with pytest.raises(ValueError, match="carbody.mass"):
        vehicle_from_dict(bad)
    with pytest.raises(ValueError, match="unknown key 'primary.kzz'"):
        vehicle_from_dict(dict(data, primary=dict(data["primary"], kzz=1.0)))
    missing = {k: v for k, v in data.items() if k != "geometry"}
    with pytest.raises(ValueError, match="geometry: missing"):
        vehicle_from_dict(missing)
    with pytest.raises(ValueError, match="speed"):
        Simulation(load("manchester_vehicle1"), speed=0.0)


def test_divergence_names_time_body_and_quantity():
    car = load("manchester_vehicle1")
    # a 5 kg wheelset on Hertz contact: ~7 kHz, far beyond what a 1e-4 s explicit step can follow
    light = dataclasses.replace(car.wheelset, mass=5.0, roll_inertia=1.0, yaw_inertia=1.0,
                                pitch_inertia=1.0)  # fmt: skip
    sim = Simulation(dataclasses.replace(car, wheelset=light), speed=30.0)
    sim.perturb(V.WHEELSET_1, V.LATERAL, 0.004)
    with pytest.raises(SimulationDiverged, match=r"at t = [0-9.]+ s .*wheelset"):
        sim.run(2.0)
