"""The car coupled to the flexible and lumped tracks through the contact (issue 4)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from vtenv.physics.contact import layout as CL
from vtenv.physics.simulator import Simulation
from vtenv.physics.track import flexible as FT
from vtenv.physics.track.irregularity import dipped_joint
from vtenv.physics.vehicle import layout as V
from vtenv.physics.vehicle import model as M
from vtenv.physics.vehicle.params import vehicle_from_dict

CONFIGS = Path(__file__).resolve().parents[2] / "vtenv" / "configs" / "vehicles"


@pytest.fixture(scope="module")
def car():
    return vehicle_from_dict(yaml.safe_load((CONFIGS / "high_speed_car.yaml").read_text()))


@pytest.mark.parametrize("track", ["flexible", "lumped"])
def test_static_start_on_the_deflected_track(car, track):
    """Seated on the sagged and twisted rails (the normal's lateral part twists them), rolling
    at V / r_c: at t = 0 every wheel carries its share and the car is in equilibrium."""
    sim = Simulation(car, speed=30.0, track=track)
    sim.evaluate()
    np.testing.assert_allclose(sim.wheel_out[:, M.WO_VERTICAL_FORCE],
                               sim.tables.static_wheel_load, rtol=1e-4)  # fmt: skip
    assert np.max(np.abs(sim.acc)) < 0.1
    # the rails sag under the wheels (CHN60: ~0.64 mm under the car's wheel group)
    assert -1.2e-3 < sim.rail_motion[0, CL.RS_VERTICAL] < -0.4e-3
    # action and reaction: the rails carry exactly the wheel loads
    np.testing.assert_allclose(-sim.rail_loads[:, FT.RAIL_LOAD_VERTICAL],
                               sim.wheel_out[:, M.WO_VERTICAL_FORCE], rtol=1e-12)  # fmt: skip


@pytest.mark.parametrize("track", ["flexible", "lumped"])
@pytest.mark.parametrize("speed", [10.0, 30.0, 83.3])
def test_coupled_track_is_quiet_on_perfect_track(car, speed, track):
    """On perfect tangent track the lateral rail loads stay near their static few hundred N.
    With steady creep the explicit creep damping f22 / V on the light rail head oscillated at
    the step frequency (+-15 kN); the relaxation's stability floor (contact/wheel.py) holds it
    at every speed."""
    sim = Simulation(car, speed=speed, track=track)
    res = sim.run(0.1, record_rate=10000)
    assert np.max(np.abs(res.wheel[:, :, M.WO_LATERAL_FORCE])) < 2e3


def test_steady_creep_on_the_modal_rail_is_the_known_instability(car):
    """The reason for the floor, kept visible: relaxation off, the same run oscillates."""
    from vtenv.physics.contact.model import ContactModel

    sim = Simulation(car, speed=30.0, track="flexible", contact=ContactModel(relaxation=False))
    res = sim.run(0.05, record_rate=10000)
    assert np.max(np.abs(res.wheel[:, :, M.WO_LATERAL_FORCE])) > 5e3


def test_sleeper_passing_modulates_the_wheel_load(car):
    """At speed the loads cross discrete supports (point stiffness differs over a sleeper and
    mid-bay): a parametric excitation at V / 0.6 m, a few per cent of the load."""
    sim = Simulation(car, speed=30.0, track="flexible")
    res = sim.run(0.6, record_rate=2000)
    q = res.wheel[:, 0, M.WO_VERTICAL_FORCE] / sim.tables.static_wheel_load
    assert 0.002 < np.ptp(q) < 0.12
    spectrum = np.abs(np.fft.rfft(q - q.mean()))
    freq = np.fft.rfftfreq(q.size, 1 / 2000)
    assert abs(freq[np.argmax(spectrum[freq > 20]) + np.sum(freq <= 20)] - 30.0 / 0.6) < 5.0


def test_dipped_joint_lift_off_and_impact(car):
    """A 10 mm dipped joint (+-1 m flanks) at 300 km/h: the wheel cannot follow the dip (it
    would need ~140 m/s^2 downwards), flies with exactly zero normal and creep forces, and
    lands beyond the joint with a P1-type impact of several times its static load, followed by
    a P2-type peak as the unsprung mass and the rail bounce together."""
    speed = 300 / 3.6
    joint = 15.0
    irr = dipped_joint(joint, 0.010, 1.0, (-30.0, 60.0))
    sim = Simulation(car, speed=speed, track="flexible", irregularity=irr)
    res = sim.run(0.3, record_rate=10000)
    s_w = res.s + sim.tables.bodies[V.WHEELSET_1, M.BODY_X]
    normal = res.wheel[:, 0, M.WO_NORMAL_FORCE]
    vertical = res.wheel[:, 0, M.WO_VERTICAL_FORCE]
    lateral = res.wheel[:, 0, M.WO_LATERAL_FORCE]
    static = sim.tables.static_wheel_load
    lifted = normal == 0.0
    assert lifted.sum() > 100  # > 10 ms in the air
    assert abs(s_w[lifted].min() - (joint - 1.0)) < 0.05  # lifts where the dip starts
    assert np.all(vertical[lifted] == 0.0) and np.all(lateral[lifted] == 0.0)
    landed = s_w > s_w[lifted].max()
    assert landed.any()
    impact = np.max(vertical[landed])
    assert impact > 2.0 * static  # P1-type peak
    k = int(np.argmax(np.where(landed, vertical, 0.0)))
    later = (s_w > s_w[k] + 0.0015 * speed) & (s_w < s_w[k] + 0.008 * speed)
    assert np.max(vertical[later]) > 1.3 * static  # the P2-type peak that follows
    assert np.all(np.isfinite(res.q))


def test_a_long_run_costs_the_same_and_stays_in_equilibrium(car):
    """The segment follows the car (a shift every 0.6 m): 250 m at 300 km/h, no drift."""
    sim = Simulation(car, speed=300 / 3.6, track="flexible")
    res = sim.run(3.0, record_rate=200)
    assert sim.segment[FT.SEG_SHIFTS] > 350
    q = res.wheel[:, :, M.WO_VERTICAL_FORCE]
    np.testing.assert_allclose(q[-50:], sim.tables.static_wheel_load, rtol=0.02)


@pytest.mark.parametrize("track", ["flexible", "lumped"])
def test_disturbance_energy_decays_on_the_coupled_track(car, track):
    """A passive run on perfect track after a disturbance (car body 5 mm up and sideways,
    every wheelset 2 mm sideways), below the critical speed: the kinetic energy of the
    vehicle and the track, taken as its peak over 0.5 s windows (longer than the car body's
    ~1 Hz modes, so that each window holds a full exchange with the potential energy), falls
    window after window to < 2 % of the first. The floor left is the sleeper-passing
    excitation (flexible) and the ride on perfect track, a few tenths of a joule."""
    sim = Simulation(car, speed=30.0, track=track)
    sim.perturb(V.CARBODY, V.VERTICAL, 0.005)
    sim.perturb(V.CARBODY, V.LATERAL, 0.005)
    for w in V.WHEELSETS:
        sim.perturb(w, V.LATERAL, 0.002)
    sim.evaluate()
    track_mass = sim._flexible.mass if track == "flexible" else None
    kinetic = np.empty(4000)
    for i in range(kinetic.size):
        sim.advance(10)
        kinetic[i] = 0.5 * np.sum(sim.tables.mass * sim.qd**2)
        if track_mass is not None:
            kinetic[i] += 0.5 * np.sum(track_mass * sim.track_qd**2)
    windows = kinetic.reshape(-1, 500).max(axis=1)
    assert np.all(np.diff(windows) < 0.0)
    assert windows[-1] < 0.02 * windows[0]
