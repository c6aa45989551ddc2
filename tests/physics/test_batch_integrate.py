"""integrate_batch / SimulationBatch: many cars in one call, each bit-identical to a lone run."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from vtenv.physics.batch import STATE_ARRAYS, SimulationBatch
from vtenv.physics.simulator import Simulation, SimulationDiverged
from vtenv.physics.track import irregularity as IR
from vtenv.physics.vehicle import layout as V
from vtenv.physics.vehicle.params import vehicle_from_dict

CONFIGS = Path(__file__).resolve().parents[2] / "vtenv" / "configs" / "vehicles"
COMPARED = ("q", "qd", "acc", "force", "wheel_out", "damper_state", "damper_force",
            "creep_state", "track_q", "track_qd", "track_acc_prev", "segment",
            "rail_loads")  # fmt: skip


@pytest.fixture(scope="module")
def car():
    return vehicle_from_dict(yaml.safe_load((CONFIGS / "high_speed_car.yaml").read_text()))


@pytest.fixture(scope="module", params=["rigid", "lumped", "flexible"])
def template(request, car):
    """One built simulation per track model; the cars of a test are its deep copies (the
    coupled static equilibrium is solved once)."""
    return Simulation(car, speed=80.0, track=request.param)


def _setup(sim, b):
    """Car b: its own speed, irregularity (of its own length), kick and actuator forces."""
    speed = 70.0 + 10.0 * b
    sim.set_speed(speed)
    irr = IR.generate("chinese_high_speed", length_m=60.0 + 25.0 * b, seed=100 + b)
    sim.set_irregularity(IR.Irregularity(s=irr.s - 30.0, table=irr.table, spectrum=irr.spectrum,
                                         band=irr.band, seed=irr.seed))  # fmt: skip
    sim.reset()
    sim.perturb(V.WHEELSET_1 + b % 4, V.LATERAL, 1.5e-3 * (1 + b), rate=0.01 * b)
    sim.evaluate()
    sim.active_force[:] = [1e3 * (b + 1), -2e3, 500.0 * b, 0.0]


def _copies(template, n):
    return [copy.deepcopy(template) for _ in range(n)]


def _assert_same(a, b, label):
    for name in COMPARED:
        x, y = getattr(a, name), getattr(b, name)
        assert np.array_equal(x, y), (label, name, float(np.max(np.abs(x - y))))
    assert (a.steps, a.time, a.position) == (b.steps, b.time, b.position), label


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_each_car_is_bit_identical_to_its_lone_run(template, threads):
    """On one thread, on two (blocks of 2 and 1 cars) and on three (a car per thread): each car
    with its own scratch, so the threads' cars cannot disturb each other."""
    n = 3
    batched, alone = _copies(template, n), _copies(template, n)
    for b in range(n):
        _setup(batched[b], b)
        _setup(alone[b], b)
    batch = SimulationBatch(batched, threads=threads)
    assert batch.threads == threads
    for chunk in (1, 7, 40, 40):  # several calls: the step counter and position carry over
        for b in range(n):
            batched[b].active_force[1] += 100.0  # forces changed between calls, as the env does
            alone[b].active_force[1] += 100.0
        errors = batch.advance(chunk)
        assert errors == [None] * n
        for sim in alone:
            sim.advance(chunk)
    for b in range(n):
        _assert_same(batched[b], alone[b], f"car {b} on {template.track} track")
    # the cars really differ (a test that cannot pass by accident)
    assert not np.array_equal(batched[0].q, batched[1].q)


def test_state_is_shared_as_views_and_survives_reset(template):
    sims = _copies(template, 2)
    batch = SimulationBatch(sims)
    for name in STATE_ARRAYS:
        for b, sim in enumerate(sims):
            assert np.shares_memory(getattr(sim, name), getattr(batch, name)[b]), name
    sims[1].perturb(V.WHEELSET_1, V.LATERAL, 1e-3)
    assert batch.q[1, V.dof(V.WHEELSET_1, V.LATERAL)] == sims[1].q[V.dof(V.WHEELSET_1, V.LATERAL)]
    sims[1].reset()
    assert np.shares_memory(sims[1].q, batch.q[1]) and np.array_equal(batch.q[1], batch.q[0])


def test_stopped_cars_are_untouched_and_a_diverging_car_stops_alone(template):
    n = 3
    batched, alone = _copies(template, n), _copies(template, n)
    for b in range(n):
        _setup(batched[b], b)
        _setup(alone[b], b)
    # car 2 leaves the physical range: a lateral offset beyond the divergence limit
    for sim in (batched[2], alone[2]):
        sim.perturb(V.CARBODY, V.LATERAL, 0.2)
    batch = SimulationBatch(batched, threads=3)
    before = batched[1].q.copy()
    errors = batch.advance(20, running=np.array([True, False, True]))
    assert errors[0] is None and errors[1] is None
    assert isinstance(errors[2], SimulationDiverged)
    with pytest.raises(SimulationDiverged) as lone:
        alone[2].advance(20)
    assert str(errors[2]) == str(lone.value)
    assert "carbody lateral displacement" in str(errors[2])
    assert np.array_equal(batched[1].q, before) and batched[1].steps == 0
    alone[0].advance(20)
    _assert_same(batched[0], alone[0], "car 0 beside a diverging car")


def test_cars_must_share_car_and_track(car, template):
    other = "rigid" if template.track != "rigid" else "lumped"
    with pytest.raises(ValueError, match=f"simulation 1 has track = '{other}'"):
        SimulationBatch([copy.deepcopy(template), Simulation(car, speed=80.0, track=other)])
    with pytest.raises(ValueError, match="expected at least one Simulation"):
        SimulationBatch([])
    with pytest.raises(ValueError, match="threads = 0: expected an integer >= 1"):
        SimulationBatch([copy.deepcopy(template)], threads=0)
    assert SimulationBatch(_copies(template, 2), threads=8).threads == 2  # at most one per car
    with pytest.raises(ValueError, match="running: shape"):
        SimulationBatch([copy.deepcopy(template)]).advance(1, running=np.ones(2, bool))
