"""Many simulations of the same car on the same track, stepped in one jitted call.

:class:`SimulationBatch` takes B :class:`~vtenv.physics.simulator.Simulation` objects built
with the same vehicle, track model, contact and step, stacks their states along a leading batch
axis and makes each simulation's state arrays views of its row, so every method of a
simulation (``reset``, ``perturb``, ``evaluate``, ``advance``) keeps working on it and
:meth:`SimulationBatch.advance` moves all of them at once through
:func:`~vtenv.physics.solver.integrate_batch` -- the same step kernels as a single
simulation's :func:`~vtenv.physics.solver.integrate`, so vehicle b's results are bit-identical
to a single simulation run alone (``tests/physics/test_batch_integrate.py``).

Shared (read-only) between the vehicles: the vehicle, design, contact and Kalker tables and
the track model arrays. Per vehicle: the state, speed, position, step count and the
irregularity table, padded to the longest with its edge values (the lookup inside a vehicle's
own table is unchanged; :meth:`Simulation.check_covered` keeps the run inside it).

All cores: the cars are cut into ``threads`` contiguous blocks, each advanced by its own call of
the batch kernel (jitted with ``nogil=True``) on a Python thread, with its own set of the
kernels' scratch arrays (the vehicle's ``_work`` tuple and the flexible track's ``work``; the
contact scan is allocated per call). Threads rather than numba's ``parallel=True``: numba's
fork-safe threading layer (workqueue) may not be entered from two threads at once and its
OpenMP layer is not fork-safe, while the batch runs inside vector-env worker processes that
Ray or multiprocessing may fork. A block's cars get exactly the operations of a lone
simulation, so each car's results stay bit-identical whatever the number of threads.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from vtenv.physics.simulator import Simulation, SimulationDiverged
from vtenv.physics.solver import (
    INFO_SIZE,
    STATUS_DIVERGED,
    TRACK_KINDS,
    control_step_batch,
    integrate_batch,
)

#: The state arrays of a Simulation that the batch stacks (each written in place by the
#: simulation's methods, so views stay valid).
STATE_ARRAYS = (
    "q", "qd", "acc_prev", "damper_state", "damper_rate_prev", "active_force", "force", "acc",
    "damper_rate", "damper_force", "wheel_out", "creep_state", "track_q", "track_qd",
    "track_acc", "track_acc_prev", "rail_motion", "rail_loads", "_wheel_x", "segment",
)  # fmt: skip

#: Indices of the irregularity entries (s0, ds, table) in a Simulation's ``_model`` tuple.
_IRR_ENTRIES = (7, 8, 9)


def available_cores() -> int:
    """The CPU cores this process may run on (its affinity where the OS reports one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _fresh_scratch(arrays: tuple) -> tuple:
    """A new set of scratch arrays shaped as ``arrays`` (one per concurrent kernel call)."""
    return tuple(np.zeros_like(a) for a in arrays)


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.shape(a) == np.shape(b) and np.array_equal(a, b)
    return a == b


class SimulationBatch:
    """B simulations advanced together (see the module docstring).

    | argument | meaning |
    |---|---|
    | sims | simulations of the same car (tables), track model, contact, dt, passive dampers |
    | threads | blocks of cars advanced concurrently; None: one per available core, at most B |

    After construction ``sims[b].q`` is ``self.q[b]`` (and so on for :data:`STATE_ARRAYS`).
    """

    def __init__(self, sims: list[Simulation], threads: int | None = None):
        sims = list(sims)
        if not sims:
            raise ValueError("SimulationBatch: expected at least one Simulation, got none")
        if threads is None:
            threads = available_cores()
        if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or threads < 1:
            raise ValueError(f"threads = {threads!r}: expected an integer >= 1 (or None)")
        first = sims[0]
        for b, sim in enumerate(sims[1:], start=1):
            for what, a, c in (
                ("track", first.track, sim.track),
                ("dt", first.dt, sim.dt),
                ("passive_yaw_dampers", first.passive_yaw_dampers, sim.passive_yaw_dampers),
                ("creep relaxation parameters", first._relax, sim._relax),
            ):
                if not _same(a, c):
                    raise ValueError(
                        f"SimulationBatch: simulation {b} has {what} = {c!r}, simulation 0 "
                        f"{a!r}: expected every simulation to run the same car on the same track"
                    )
            for k, (a, c) in enumerate(zip(first._model, sim._model, strict=True)):
                if k not in _IRR_ENTRIES and not _same(a, c):
                    raise ValueError(
                        f"SimulationBatch: simulation {b}'s vehicle/track/contact table {k} "
                        "differs from simulation 0's: expected the same car, design and contact"
                    )
        self.sims = sims
        self.size = len(sims)
        for name in STATE_ARRAYS:
            stacked = np.ascontiguousarray(np.stack([getattr(sim, name) for sim in sims]))
            setattr(self, name, stacked)
            for b, sim in enumerate(sims):
                setattr(sim, name, stacked[b])
        self.dt = first.dt
        self._track_kind = TRACK_KINDS[first.track]
        self._passive = 1.0 if first.passive_yaw_dampers else 0.0
        model = first._model
        self._shared_model = tuple(v for k, v in enumerate(model) if k not in _IRR_ENTRIES)
        flex = first._flex_arrays
        self._flex = (flex.model, flex.shift_model, flex.work)
        self._lumped_model = first._lumped_arrays.model
        self._relax = first._relax
        # blocks of cars [lo, hi), one per thread, each with its own scratch arrays
        self.threads = min(int(threads), self.size)
        edges = np.linspace(0, self.size, self.threads + 1).round().astype(int)
        self._blocks = [(int(lo), int(hi)) for lo, hi in zip(edges[:-1], edges[1:], strict=True)]
        self._scratch = [(_fresh_scratch(first._work), _fresh_scratch(flex.work))
                         for _ in self._blocks]  # fmt: skip
        self._pool: ThreadPoolExecutor | None = None
        self._pool_pid = 0
        self.status = np.zeros(self.size, dtype=np.int64)
        self.info = np.zeros((self.size, INFO_SIZE))
        self._step_counter = np.zeros(self.size, dtype=np.int64)
        self._start = np.zeros(self.size)
        self.updates = np.zeros(self.size, dtype=np.int64)
        self._s0 = np.zeros(self.size)
        self._speed = np.zeros(self.size)
        self._irr_s0 = np.zeros(self.size)
        self._irr_ds = np.ones(self.size)
        self._irr_tables: list = [None] * self.size
        self.irregularity = np.zeros((self.size, model[9].shape[0], 2))

    def _sync_irregularity(self) -> None:
        """Copy in each vehicle's irregularity table if it changed since the last call."""
        for b, sim in enumerate(self.sims):
            table = sim._model[9]
            if self._irr_tables[b] is table:
                continue
            n = table.shape[1]
            if n > self.irregularity.shape[2]:
                grown = np.empty((self.size, table.shape[0], n))
                grown[:, :, : self.irregularity.shape[2]] = self.irregularity
                grown[:, :, self.irregularity.shape[2] :] = self.irregularity[:, :, -1:]
                self.irregularity = grown
            self.irregularity[b, :, :n] = table
            self.irregularity[b, :, n:] = table[:, -1:]
            self._irr_s0[b] = sim._model[7]
            self._irr_ds[b] = sim._model[8]
            self._irr_tables[b] = table

    def _running(self, running) -> np.ndarray:
        running = np.ones(self.size, dtype=np.bool_) if running is None else running
        running = np.ascontiguousarray(running, dtype=np.bool_)
        if running.shape != (self.size,):
            raise ValueError(f"running: shape {running.shape}, expected ({self.size},)")
        return running

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_pool"], state["_pool_pid"] = None, 0  # threads are not copied or pickled
        return state

    def _run_blocks(self, block) -> None:
        """``block(k, lo, hi)`` for every block of cars: the first on this thread, the others
        on the pool's threads (the kernels release the GIL), all finished on return. The pool
        is made again in a forked child (a fork keeps only the forking thread)."""
        blocks = self._blocks
        if len(blocks) == 1:
            block(0, *blocks[0])
            return
        if self._pool is None or self._pool_pid != os.getpid():
            self._pool = ThreadPoolExecutor(max_workers=len(blocks) - 1,
                                            thread_name_prefix="vtenv-batch")  # fmt: skip
            self._pool_pid = os.getpid()
        futures = [self._pool.submit(block, k, lo, hi) for k, (lo, hi) in enumerate(blocks)
                   if k > 0]  # fmt: skip
        block(0, *blocks[0])
        for future in futures:
            future.result()

    def advance(self, n_steps: int, running=None) -> list[SimulationDiverged | None]:
        """Advance every vehicle with ``running[b]`` (default all) by ``n_steps`` steps.

        Returns, per vehicle, None or the :class:`SimulationDiverged` a single simulation's
        ``advance`` would have raised (that vehicle's step count is then not advanced).
        """
        running = self._running(running)
        self._sync_irregularity()
        for b, sim in enumerate(self.sims):
            self._step_counter[b] = sim.steps
            self._s0[b] = sim.position
            self._speed[b] = sim.speed
        flex_model, flex_shift, _ = self._flex

        def block(k, lo, hi):
            work, flex_work = self._scratch[k]
            integrate_batch(
                n_steps, self.dt, running[lo:hi], self._step_counter[lo:hi], self._s0[lo:hi],
                self._speed[lo:hi], self.q[lo:hi], self.qd[lo:hi], self.acc_prev[lo:hi],
                self.damper_state[lo:hi], self.damper_rate_prev[lo:hi],
                self.active_force[lo:hi], self._passive, self._shared_model,
                self._irr_s0[lo:hi], self._irr_ds[lo:hi], self.irregularity[lo:hi],
                self.force[lo:hi], self.acc[lo:hi], self.damper_rate[lo:hi],
                self.damper_force[lo:hi], self.wheel_out[lo:hi], self.creep_state[lo:hi],
                self._relax, work, self._track_kind, self.track_q[lo:hi], self.track_qd[lo:hi],
                self.track_acc[lo:hi], self.track_acc_prev[lo:hi], self.rail_motion[lo:hi],
                self.rail_loads[lo:hi], self._wheel_x[lo:hi], flex_model, flex_shift,
                flex_work, self.segment[lo:hi], self._lumped_model, self.status[lo:hi],
                self.info[lo:hi],
            )  # fmt: skip

        self._run_blocks(block)
        errors: list[SimulationDiverged | None] = [None] * self.size
        for b, sim in enumerate(self.sims):
            if not running[b]:
                continue
            if self.status[b] == STATUS_DIVERGED:
                errors[b] = sim.divergence(self.info[b])
            else:
                sim.advanced(n_steps)
        return errors

    def control_step(self, n_updates: int, steps_per_update: int, running, actuators,
                     samples) -> list[SimulationDiverged | None]:  # fmt: skip
        """One environment control step of every vehicle with ``running[b]``, in one call.

        :func:`~vtenv.physics.solver.control_step_batch`: ``n_updates`` actuator updates of
        ``steps_per_update`` steps each. ``actuators`` = (force (B, 4), command (B, 4), decay,
        max change per update (N), force limit (N)): the actuators' state, advanced in place, and
        law; ``samples`` = (frame dof indices, wheelset dof indices, fy (B, n, 8), fz (B, n, 8),
        frame acc (B, n, 2), wheelset lateral (B, n, 4), actuator force (B, n, 4)), filled per
        update. Afterwards ``self.updates[b]`` is the number of vehicle b's completed updates (each
        vehicle's step count advanced by them); returns per vehicle None or the
        :class:`SimulationDiverged` of its divergence.
        """
        running = self._running(running)
        self._sync_irregularity()
        for b, sim in enumerate(self.sims):
            self._step_counter[b] = sim.steps
            self._start[b] = sim.start
            self._speed[b] = sim.speed
        force, command, decay, max_change, force_limit = actuators
        frame_lateral, wheelset_lateral, *sampled = samples
        flex_model, flex_shift, _ = self._flex

        def block(k, lo, hi):
            work, flex_work = self._scratch[k]
            control_step_batch(
                n_updates, steps_per_update, self.dt, running[lo:hi],
                self._step_counter[lo:hi], self._start[lo:hi], self._speed[lo:hi],
                self.q[lo:hi], self.qd[lo:hi], self.acc_prev[lo:hi], self.damper_state[lo:hi],
                self.damper_rate_prev[lo:hi], self.active_force[lo:hi], self._passive,
                self._shared_model, self._irr_s0[lo:hi], self._irr_ds[lo:hi],
                self.irregularity[lo:hi], self.force[lo:hi], self.acc[lo:hi],
                self.damper_rate[lo:hi], self.damper_force[lo:hi], self.wheel_out[lo:hi],
                self.creep_state[lo:hi], self._relax, work, self._track_kind,
                self.track_q[lo:hi], self.track_qd[lo:hi], self.track_acc[lo:hi],
                self.track_acc_prev[lo:hi], self.rail_motion[lo:hi], self.rail_loads[lo:hi],
                self._wheel_x[lo:hi], flex_model, flex_shift, flex_work, self.segment[lo:hi],
                self._lumped_model, force[lo:hi], command[lo:hi], decay, max_change,
                force_limit, frame_lateral, wheelset_lateral, *(a[lo:hi] for a in sampled),
                self.status[lo:hi], self.updates[lo:hi], self.info[lo:hi],
            )  # fmt: skip

        self._run_blocks(block)
        errors: list[SimulationDiverged | None] = [None] * self.size
        for b, sim in enumerate(self.sims):
            if not running[b]:
                continue
            if self.updates[b]:
                sim.advanced(int(self.updates[b]) * steps_per_update)
            if self.status[b] == STATUS_DIVERGED:
                errors[b] = sim.divergence(self.info[b])
        return errors
