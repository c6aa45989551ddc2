"""The LQR baseline (agents/lqr.py): its linear model, its closed loop, and the env.

Oracles: the lateral block's eigenvalues against the full linearisation of
:mod:`vtenv.analysis.linear_stability` (an independent path: the full 74-state Jacobian, no
reduction), the pair force's yaw moment 2 d F against the frame's and the car body's yaw
inertia, and in the env the hunting criterion that passive meets at 400 km/h.
"""

from __future__ import annotations

import numpy as np
import pytest

from agents.evaluation import make_baseline, run_episode
from agents.lqr import LATERAL_COORDINATES, LqrController, design, lateral_model
from vtenv.analysis.linear_stability import speed_point
from vtenv.env.config import EnvConfig
from vtenv.physics.vehicle import layout as V

SPEED_KMH = 400.0  # the env's default scenario: the passive car hunts
ENV = {"track": "rigid", "actuators": 2, "speed_kmh": SPEED_KMH}


@pytest.fixture(scope="module")
def model():
    scenario = EnvConfig.from_mapping(ENV).resolve_scenario()
    return lateral_model(scenario.vehicle_params(), SPEED_KMH, contact=scenario.contact)


@pytest.fixture(scope="module")
def lqr_design(model):
    return design(model, 0.01, 15.0e3)


def test_the_lateral_block_keeps_the_hunting_modes(model):
    m = 2 * len(LATERAL_COORDINATES) + V.N_YAW_DAMPERS
    assert model.size == m + 2
    assert model.coupling < 1e-4  # the lateral and vertical motions decouple on tangent track
    block = np.linalg.eigvals(model.a[:m, :m])
    # every oscillation of the block is one of the full linearisation's (relative 1e-9); the
    # real ones within 2 %: the sum of a bogie's two damper strokes carries the frames' pitch
    # (the strokes' dz terms), the only coupling the block leaves out
    for lam in block:
        distance = np.min(np.abs(model.open_loop - lam)) / max(1.0, abs(lam))
        assert distance < (1e-9 if abs(lam.imag) > 1.0 else 2e-2), lam
    # passive is unstable here: vtenv critical-speed --linear's least-damped lateral mode (its
    # own Simulation and Jacobian) has negative damping, and the block has that eigenvalue
    scenario = EnvConfig.from_mapping(ENV).resolve_scenario()
    point = speed_point(scenario.vehicle_params(), SPEED_KMH, contact=scenario.contact)
    mode = point.least_damped
    assert mode.damping_ratio < -0.05
    omega = 2 * np.pi * mode.frequency_hz
    lam = complex(-mode.damping_ratio * omega / np.sqrt(1 - mode.damping_ratio**2), omega)
    assert np.min(np.abs(block - lam)) < 1e-6 * abs(lam)


def test_the_pair_force_is_a_yaw_moment_on_its_frame(model):
    """d(frame yaw acc)/dF = 2 d / I_frame; the car body gets the reaction -2 d / I_body; no
    lateral force and nothing on the other frame."""
    from vtenv.env.sensors import SensorModel
    from vtenv.physics.simulator import Simulation

    scenario = EnvConfig.from_mapping(ENV).resolve_scenario()
    vehicle = scenario.vehicle_params()
    sim = Simulation(vehicle, SPEED_KMH / 3.6, contact=scenario.contact)
    d = SensorModel(sim, False, 1.0).damper_semi_spacing
    lag = model.size - 2  # bogie 1's pair force state
    yaw = lambda body: model.a[model.index(body, V.YAW, rate=True), lag]  # noqa: E731
    lateral = lambda body: model.a[model.index(body, V.LATERAL, rate=True), lag]  # noqa: E731
    assert yaw(V.FRAME_1) == pytest.approx(2 * d / vehicle.frame.yaw_inertia, rel=1e-6)
    assert yaw(V.CARBODY) == pytest.approx(-2 * d / vehicle.carbody.yaw_inertia, rel=1e-6)
    assert abs(yaw(V.FRAME_2)) < 1e-9 * yaw(V.FRAME_1)
    assert abs(lateral(V.FRAME_1)) < 1e-9 * yaw(V.FRAME_1)


def test_the_design_is_stable_where_passive_is_not(model, lqr_design):
    assert np.max(model.open_loop.real) > 5.0  # passive: growth of the hunting mode (1/s)
    feedback = lqr_design.closed_loop_eigenvalues()
    observer = lqr_design.observer_eigenvalues()
    loop = lqr_design.output_feedback_eigenvalues()
    assert np.max(feedback.real) < -0.1
    assert np.max(observer.real) < -0.1
    assert np.max(loop.real) < -0.1
    # separation: the output-feedback loop's spectrum is the union of the two (1e-6 relative)
    both = np.concatenate([feedback, observer])
    for lam in loop:
        assert np.min(np.abs(both - lam)) < 1e-6 * max(1.0, abs(lam))


def test_a_bad_control_weight_is_named():
    from agents.training import make_env

    env = make_env("vtenv/YawDamper-v0", {**ENV, "episode_length_s": 0.1})
    with pytest.raises(ValueError, match="control_weight = -1: expected a number > 0"):
        LqrController(env, control_weight=-1)
    env.close()


def test_in_the_env_lqr_does_not_hunt_where_passive_does():
    """400 km/h, rigid track, 3 s from the same held-out seed: passive meets the hunting
    criterion, LQR runs the whole episode without hunting or a safety stop."""
    from agents.training import make_env

    env = make_env("vtenv/YawDamper-v0", {**ENV, "episode_length_s": 3.0})
    passive = run_episode(env, make_baseline("passive", env), 100_000)
    controller = make_baseline("lqr", env)
    assert isinstance(controller, LqrController)
    lqr = run_episode(env, controller, 100_000)
    # the observer starts again on each episode: the same seed gives the same episode
    again = run_episode(env, controller, 100_000)
    env.close()
    np.testing.assert_array_equal(again.actuator_force_n, lqr.actuator_force_n)
    assert passive.hunting
    assert not lqr.hunting and lqr.termination is None and lqr.steps == 300
    assert np.max(np.abs(lqr.actuator_force_n)) <= 15.0e3 * (1 + 1e-9)
    assert np.sqrt(np.mean(lqr.frame_lateral_acc**2)) < np.sqrt(
        np.mean(passive.frame_lateral_acc**2)
    )
