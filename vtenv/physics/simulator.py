"""The plain-Python facade of the physics: owns the state, steps the kernels, records outputs.

:class:`Simulation` builds every table once (profiles mounted, vehicle tables, track design and
irregularity on their grids), starts from the exact static equilibrium, and advances by calling
the jitted integrator for many steps at a time (Python is entered once per chunk). The
Gymnasium environment is a client of this class; nothing here imports gymnasium.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from vtenv.physics.contact import layout as CL
from vtenv.physics.contact.kalker import KALKER_TABLE
from vtenv.physics.contact.model import ContactModel
from vtenv.physics.contact.pair import WheelRailPair

# The set-up the simulations share (cached tables) and the first-order form of the equations live
# in their own modules; their names stay importable from here.
from vtenv.physics.first_order import first_order_rhs, reference_run  # noqa: F401
from vtenv.physics.setup import (  # noqa: F401
    _design_table,
    _placeholder_tracks,
    check_segment_covers,
    design_arrays,
    flexible_track,
    lumped_track,
    mounted_pair,
    vehicle_pair,
)
from vtenv.physics.solver import (
    DERAILMENT_LATERAL,
    INFO_KIND,
    INFO_SIZE,
    KIND_DERAILED,
    STATUS_DIVERGED,
    TRACK_KINDS,
    integrate,
)
from vtenv.physics.track import flexible as FT
from vtenv.physics.track import irregularity as IR
from vtenv.physics.track import lumped as LT
from vtenv.physics.track.design import DesignArrays, TrackDesign
from vtenv.physics.vehicle import layout as V
from vtenv.physics.vehicle import model as M
from vtenv.physics.vehicle.build import VehicleTables, build
from vtenv.physics.vehicle.params import PassengerCar

_QUANTITY = {V.LATERAL: "lateral displacement", V.VERTICAL: "vertical displacement",
             V.ROLL: "roll angle", V.PITCH: "pitch angle", V.YAW: "yaw angle"}  # fmt: skip


class SimulationDiverged(RuntimeError):
    """The integration left the physically meaningful range (time, body and quantity named)."""


class SimulationDerailed(SimulationDiverged):
    """A wheelset went beyond its flange (``solver.DERAILMENT_LATERAL``): a physical derailment,
    not a numeric divergence. A SimulationDiverged, so that code catching that stops on it too."""


def derailment(step: int, dt: float, start: float, speed: float, body_name: str,
               value: float) -> SimulationDerailed:  # fmt: skip
    """The error of a wheelset (``body_name``) stopped at lateral ``value`` (m) at ``step``."""
    t = step * dt
    rail = "left" if value > 0.0 else "right"
    return SimulationDerailed(
        f"simulation derailed at t = {t:.4f} s (s = {start + speed * t:.2f} m): {body_name} "
        f"lateral displacement = {value * 1e3:.1f} mm, beyond the {DERAILMENT_LATERAL * 1e3:.0f}"
        f" mm at which its {rail} wheel's flange is over the {rail} rail's head (flange climb or "
        "the wheel off the rail); expected a speed, curve and cant the vehicle can run"
    )


@dataclass(frozen=True)
class Results:
    """Recorded time histories (SI), one row per sample.

    ``q``, ``qd``, ``acc``: (n, 35) in the layout of :mod:`vtenv.physics.vehicle.layout`;
    ``wheel``: (n, 8, WO_COLUMNS) per-wheel forces (``vtenv.physics.vehicle.model.WO_*``) in
    ``layout.WHEEL_NAMES`` order; ``damper_force``: (n, 4) force in each yaw-damper position.
    """

    t: np.ndarray
    s: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    acc: np.ndarray
    wheel: np.ndarray
    damper_force: np.ndarray
    speed: float
    dt: float
    wall_s: float
    static_wheel_load: float
    meta: dict = field(default_factory=dict)

    def dof(self, body: int, coordinate: int, kind: str = "q") -> np.ndarray:
        """Time history of one coordinate (``kind`` = "q", "qd" or "acc")."""
        return getattr(self, kind)[:, V.dof(body, coordinate)]

    @property
    def sample_rate(self) -> float:
        return 1.0 / float(self.t[1] - self.t[0]) if self.t.size > 1 else math.nan


class Simulation:
    """A vehicle running at constant speed on a rigid track with design geometry and irregularity.

    | argument | unit | meaning |
    |---|---|---|
    | vehicle | - | :class:`~vtenv.physics.vehicle.params.PassengerCar` |
    | speed | m/s | forward speed, > 0 |
    | design | - | TrackDesign or its sampled DesignArrays; None: tangent track |
    | irregularity | - | :class:`~vtenv.physics.track.irregularity.Irregularity` or None |
    | contact | - | :class:`~vtenv.physics.contact.model.ContactModel` |
    | dt | s | integration step (Zhai's method), default 1e-4 |
    | start | m | track position of the car centre at t = 0 |
    | passive_yaw_dampers | - | False removes the passive yaw dampers (active mode) |
    | track | - | "rigid", "lumped" or "flexible" (coupled through the contact) |
    | track_spec | - | track configuration (configs/tracks), default CHN60 ballasted |
    | track_segment_m | m | flexible segment length (None: the spec's), same modes per metre |
    """

    def __init__(
        self,
        vehicle: PassengerCar,
        speed: float,
        design: TrackDesign | DesignArrays | None = None,
        irregularity: IR.Irregularity | None = None,
        contact: ContactModel | None = None,
        dt: float = 1.0e-4,
        start: float = 0.0,
        passive_yaw_dampers: bool = True,
        pair: WheelRailPair | None = None,
        track: str = "rigid",
        track_spec: str = "chn60_ballasted",
        track_segment_m: float | None = None,
    ):
        self._set_up_run(vehicle, speed, dt, track, track_spec, track_segment_m, contact, pair)
        self.tables: VehicleTables = build(vehicle, self.pair, self.contact_params)
        self.design = design_arrays(design)
        arrays = self.design
        self._design_table = np.ascontiguousarray(_design_table(arrays))
        self.set_irregularity(irregularity)
        self._work = (np.zeros(M.TRACK_COLUMNS), np.zeros(CL.WS_STATE_SIZE),
                      np.zeros(CL.RS_STATE_SIZE), np.zeros((CL.MAX_PATCHES, CL.PATCH_SIZE)),
                      np.zeros(CL.LOAD_SIZE), np.zeros(IR.IRR_SIZE),
                      np.zeros((V.N_BODIES, M.TRACK_COLUMNS)))  # fmt: skip
        self._set_up_coupling(self.tables.bodies[V.WHEELSET_1, M.BODY_MASS])
        self._wheel_x = np.zeros(V.N_WHEELS)
        self.passive_yaw_dampers = bool(passive_yaw_dampers and vehicle.yaw_damper is not None)
        self.force = np.zeros(V.N_DOF)
        self.acc = np.zeros(V.N_DOF)
        self.damper_rate = np.zeros(self.tables.n_internal)
        self.damper_force = np.zeros(V.N_YAW_DAMPERS)
        self.wheel_out = np.zeros((V.N_WHEELS, M.WO_COLUMNS))
        self.active_force = np.zeros(V.N_YAW_DAMPERS)
        self._info = np.zeros(INFO_SIZE)
        self.start = float(start)
        self.reset()

    def _set_up_run(self, vehicle, speed, dt, track, track_spec, track_segment_m, contact,
                    pair) -> None:  # fmt: skip
        """Validate and store what every vehicle model's run shares (speed, step, track model,
        spec and segment, contact model), and mount the wheel-rail pair; errors name the
        argument, the value and what was expected."""
        if not (isinstance(speed, int | float) and math.isfinite(speed) and speed > 0.0):
            raise ValueError(f"speed = {speed!r} m/s: expected a positive forward speed")
        if not (isinstance(dt, int | float) and 0.0 < dt <= 1.0e-3):
            raise ValueError(f"dt = {dt!r} s: expected 0 < dt <= 1e-3 (Zhai's method, ~1e-4)")
        if track not in TRACK_KINDS:
            raise ValueError(f"track = {track!r}: expected one of {sorted(TRACK_KINDS)}")
        self.vehicle = vehicle
        self.track = track
        self.track_spec = track_spec
        if track_segment_m is not None and track != "flexible":
            raise ValueError(
                f"track_segment_m = {track_segment_m!r}: only the flexible track has a segment "
                f"(track = {track!r})"
            )
        self.track_segment_m = None if track_segment_m is None else float(track_segment_m)
        self.speed = float(speed)
        self.dt = float(dt)
        self.contact = contact or ContactModel()
        r0 = vehicle.geometry.wheel_radius
        self.pair = pair or vehicle_pair(vehicle)
        self.contact_params = self.contact.params(r0)

    def _set_up_coupling(self, wheelset_mass: float) -> None:
        """The track model's kernel arrays (``self.track``, ``self.track_spec``), the rails'
        motion and loads under the eight wheels, and the creep relaxation's state and
        parameters (contact/wheel.py): each wheel's creep forces carried over a step, the step
        and the mobilities bounding its stability floor. Shared by every vehicle model."""
        flex_dummy, lumped_dummy = _placeholder_tracks()
        track, spec = self.track, self.track_spec
        self._flexible = flexible_track(spec, self.track_segment_m) if track == "flexible" else None
        if self._flexible is not None:
            field = "track_segment_m" if self.track_segment_m is not None else "segment.length"
            check_segment_covers(self._flexible, self.vehicle.geometry, field)
        self._lumped = lumped_track(spec) if track == "lumped" else None
        self._flex_arrays = self._flexible or flex_dummy
        self._lumped_arrays = self._lumped or lumped_dummy
        self.rail_motion = np.zeros((V.N_WHEELS, CL.RS_STATE_SIZE))
        self.rail_loads = np.zeros((V.N_WHEELS, FT.RAIL_LOAD_SIZE))
        self.creep_state = np.zeros((V.N_WHEELS, CL.MAX_PATCHES, CL.CREEP_STATE_SIZE))
        rail_mobility = (
            (self._flexible or self._lumped).head_mobility()
            if track != "rigid"
            else (0.0, 0.0, 0.0)
        )
        self._relax = np.array([self.dt, *rail_mobility, 1.0 / wheelset_mass])
        self._steady = self._relax.copy()
        self._steady[CL.RELAX_DT] = 0.0

    def set_irregularity(self, irregularity: IR.Irregularity | None) -> None:
        """Use another irregularity realisation (None: perfect track) from now on."""
        self.irregularity = irregularity
        if irregularity is None:
            irr_s0, irr_ds, irr_table = -1.0e6, 2.0e6, np.zeros((IR.IRR_SIZE, 2))
        else:
            irr_s0, irr_ds, irr_table = irregularity.s0, irregularity.step, irregularity.table
        t = KALKER_TABLE
        arrays = self.design
        self._model = (
            self.tables.bodies, self.tables.elements, self.tables.damper_velocities,
            self.tables.damper_forces, float(arrays.s0), float(arrays.step),
            self._design_table, float(irr_s0), float(irr_ds),
            np.ascontiguousarray(irr_table, dtype=float), self.pair.wheel_table,
            self.pair.wheel_meta, self.pair.rail_table, self.pair.rail_meta, self.contact_params,
            t.log_ratio, t.nu, t.values, t.slopes, self.tables.mass,
        )  # fmt: skip

    def set_wheel_rail(self, pair: WheelRailPair | None = None,
                       contact: ContactModel | None = None) -> None:  # fmt: skip
        """Another wheel-rail pair (wheel wear) and/or contact model (friction) from the next
        :meth:`reset` on: the vehicle tables (their static compression depends on both), the
        kernels' model tuple and, at that reset, the coupled static equilibrium are recomputed.
        Not for a simulation inside a SimulationBatch (its cars share these tables)."""
        if pair is None and contact is None:
            return
        if pair is not None:
            if not isinstance(pair, WheelRailPair):
                raise ValueError(f"pair = {pair!r}: expected a mounted WheelRailPair")
            self.pair = pair
        if contact is not None:
            if not isinstance(contact, ContactModel):
                raise ValueError(f"contact = {contact!r}: expected a ContactModel")
            self.contact = contact
            self.contact_params = contact.params(self.vehicle.geometry.wheel_radius)
        self.tables = build(self.vehicle, self.pair, self.contact_params)
        self.set_irregularity(self.irregularity)  # the model tuple names the new tables
        self.__dict__.pop("_static", None)  # the equilibrium of the new pair, at the next reset

    def set_step(self, dt: float) -> None:
        """Use the integration step ``dt`` (s) from the start of the next run: only before the
        first step (``steps == 0``), e.g. the step :func:`~vtenv.physics.step_rule.choose_step`
        finds for this simulation."""
        if not (isinstance(dt, int | float) and 0.0 < dt <= 1.0e-3):
            raise ValueError(f"dt = {dt!r} s: expected 0 < dt <= 1e-3 (Zhai's method, ~1e-4)")
        if self.steps:
            raise ValueError(f"set_step: {self.steps} steps already taken at dt = {self.dt} s")
        self.dt = float(dt)
        self._relax[CL.RELAX_DT] = self.dt

    def choose_step(self, record_rate_hz: float | None = None):
        """The step rule's choice for this simulation (:mod:`vtenv.physics.step_rule`), set as
        its step; returns the :class:`~vtenv.physics.step_rule.StepChoice`."""
        from vtenv.physics.step_rule import choose_step

        choice = choose_step(self, record_rate_hz)
        self.set_step(choice.dt_s)
        self.step_choice = choice
        return choice

    def set_speed(self, speed: float) -> None:
        """Change the forward speed (m/s) from now on (the static equilibrium is unchanged)."""
        if not (isinstance(speed, int | float) and math.isfinite(speed) and speed > 0.0):
            raise ValueError(f"speed = {speed!r} m/s: expected a positive forward speed")
        self.speed = float(speed)

    def set_start(self, start: float) -> None:
        """Track position of the car centre at the next :meth:`reset` (m)."""
        if not math.isfinite(start):
            raise ValueError(f"start = {start!r} m: expected a finite position")
        self.start = float(start)

    def check_covered(self, duration: float) -> None:
        """Raise ValueError if the irregularity does not cover a run of ``duration`` s from now."""
        self._check_covered(duration)

    # --- state -------------------------------------------------------------------------------
    def _static_track_state(self, loads):
        """The track's state under constant rail loads (8, 3), and each body's static sag."""
        if self.track == "flexible":
            track = self._flexible
            segment = track.new_segment(self.start - 0.5 * track.length)
            x = self.tables.bodies[list(V.WHEELSETS), M.BODY_X]
            wheel_x = np.repeat(self.start + x - segment[FT.SEG_ORIGIN], 2)
            q = track.static_state(loads, wheel_x)
            motion = np.zeros((V.N_WHEELS, CL.RS_STATE_SIZE))
            FT.rail_motion_at_wheels(q, np.zeros_like(q), wheel_x, motion, track.model, track.work)
        elif self.track == "lumped":
            segment = np.zeros(FT.SEG_SIZE)
            q = self._lumped.static_state(loads)
            motion = np.zeros((V.N_WHEELS, CL.RS_STATE_SIZE))
            LT.lumped_rail_motion(q, np.zeros_like(q), motion)
        else:
            q, segment = np.zeros(1), np.zeros(FT.SEG_SIZE)
            motion = np.zeros((V.N_WHEELS, CL.RS_STATE_SIZE))
        # Each wheelset is seated on its own (sagged, twisted) rails where its wheels carry their
        # static share; each frame rides on the mean of its two wheelsets, the car body on the
        # mean of the frames, so every spring stays at its static share.
        sag = np.zeros(V.N_BODIES)
        seats = [self._seat_wheelset(motion[2 * w], motion[2 * w + 1])
                 for w in range(V.N_WHEELSETS)]  # fmt: skip
        wheel_sag = np.array([offset for offset, _ in seats])
        self._rolling_radius = np.array([radius for _, radius in seats])
        sag[list(V.WHEELSETS)] = wheel_sag
        sag[V.FRAME_1] = 0.5 * (wheel_sag[0] + wheel_sag[1])
        sag[V.FRAME_2] = 0.5 * (wheel_sag[2] + wheel_sag[3])
        sag[V.CARBODY] = 0.5 * (sag[V.FRAME_1] + sag[V.FRAME_2])
        return q, segment, sag

    def _seat_wheelset(self, rail_left: np.ndarray, rail_right: np.ndarray):
        """(vertical offset from the rigid-track static position (m), rolling radius (m)) at
        which a wheelset's mean wheel load is its static share on rails in the given state."""
        from scipy.optimize import brentq

        rates = [CL.RS_LATERAL_RATE, CL.RS_VERTICAL_RATE, CL.RS_ROLL_RATE]
        left, right = rail_left.copy(), rail_right.copy()
        left[rates] = 0.0
        right[rates] = 0.0
        target = self.tables.static_wheel_load

        def excess(offset):
            ws = np.zeros(CL.WS_STATE_SIZE)
            ws[CL.WS_VERTICAL] = self.tables.static_vertical + offset
            fl = self.pair.contact(1.0, self.speed, ws, left, self.contact_params)[1]
            fr = self.pair.contact(-1.0, self.speed, ws, right, self.contact_params)[1]
            return 0.5 * (fl[CL.LOAD_FZ] + fr[CL.LOAD_FZ]) - target

        guess = 0.5 * (left[CL.RS_VERTICAL] + right[CL.RS_VERTICAL])
        offset = brentq(excess, guess - 5e-4, guess + 5e-4, xtol=1e-13)
        ws = np.zeros(CL.WS_STATE_SIZE)
        ws[CL.WS_VERTICAL] = self.tables.static_vertical + offset
        patch = self.pair.contact(1.0, self.speed, ws, left, self.contact_params)[0]
        k = int(np.argmax(patch[:, CL.NORMAL_FORCE]))
        radius = float(patch[k, CL.ROLLING_RADIUS])
        loaded = patch[:, CL.NORMAL_FORCE] > 0.0
        if loaded.sum() > 1 and np.ptp(patch[loaded, CL.ROLLING_RADIUS]) > 0.0:
            # Patches at different radii (two minima of a conformal tread) cannot all roll
            # without creep: the wheelset spins where their longitudinal creep forces cancel.
            r0 = self.vehicle.geometry.wheel_radius

            def longitudinal(spin):
                state = ws.copy()
                state[CL.WS_SPIN_RATE] = spin
                fl = self.pair.contact(1.0, self.speed, state, left, self.contact_params)[1]
                fr = self.pair.contact(-1.0, self.speed, state, right, self.contact_params)[1]
                return fl[CL.LOAD_FX] + fr[CL.LOAD_FX]

            radii = patch[loaded, CL.ROLLING_RADIUS]
            spins = [self.speed * (1.0 / r - 1.0 / r0) for r in (radii.min(), radii.max())]
            lo, hi = min(spins), max(spins)
            if longitudinal(lo) * longitudinal(hi) < 0.0:
                spin = brentq(longitudinal, lo, hi, xtol=1e-12)
                radius = self.speed / (self.speed / r0 + spin)
        return offset, radius

    def _store(self, name: str, value: np.ndarray) -> None:
        """Set a state array, in place once it exists: a SimulationBatch (physics/batch.py)
        may hold this simulation's state as views into its stacked arrays."""
        current = getattr(self, name, None)
        if current is not None and current.shape == value.shape:
            current[...] = value
        else:
            setattr(self, name, np.array(value, dtype=float))

    def _set_static(self, track_q, segment, sag) -> None:
        self._store("track_q", track_q)
        self._store("track_qd", np.zeros_like(track_q))
        self._store("track_acc", np.zeros_like(track_q))
        self._store("track_acc_prev", np.zeros_like(track_q))
        self._store("segment", segment)
        q = np.zeros(V.N_DOF)
        for body in range(V.N_BODIES):
            q[V.dof(body, V.VERTICAL)] = self.tables.static_vertical + sag[body]
        self._store("q", q)
        qd = np.zeros(V.N_DOF)
        # rolling without creep: the wheels spin at V / r_c, r_c the static rolling radius
        r0 = self.vehicle.geometry.wheel_radius
        for w, radius in zip(V.WHEELSETS, self._rolling_radius, strict=True):
            qd[V.dof(w, V.PITCH)] = self.speed * (1.0 / radius - 1.0 / r0)
        self._store("qd", qd)
        self._store("acc_prev", np.zeros(V.N_DOF))
        self.creep_state[:] = 0.0
        # the yaw dampers' strokes, then the friction anchors (build.VehicleTables.n_internal)
        self._store("damper_state", np.zeros(self.tables.n_internal))
        self._store("damper_rate_prev", np.zeros(self.tables.n_internal))
        self.active_force[:] = 0.0
        self.steps = 0
        self.time = 0.0
        self.position = self.start

    def _static_equilibrium(self):
        """Track state, segment and sags of the coupled static equilibrium.

        The rails carry the wheels' full contact loads, not only their weight: the normal leans
        with the contact angle (a few hundred newtons laterally, and a moment about the rail's
        torsion axis). Solve the track under the vertical loads, seat the car on it, evaluate
        the contact, solve again under the loads it gives; two passes converge to round-off.
        """
        loads = np.zeros((V.N_WHEELS, FT.RAIL_LOAD_SIZE))
        loads[:, FT.RAIL_LOAD_VERTICAL] = -self.tables.static_wheel_load
        state = self._static_track_state(loads)
        if self.track == "rigid":
            return state
        for _ in range(2):
            self._set_static(*state)
            self.evaluate()
            state = self._static_track_state(self.rail_loads.copy())
        return state

    def reset(self) -> None:
        """Back to the static equilibrium at the start position, t = 0 (track included)."""
        if not hasattr(self, "_static"):
            self._static = self._static_equilibrium()
        self._set_static(*self._static)
        self.evaluate()  # steady creep at the start: the relaxation's initial state

    def perturb(self, body: int, coordinate: int, value: float, rate: float = 0.0) -> None:
        """Set one coordinate (and its rate) from the equilibrium, e.g. an initial lateral kick."""
        self.q[V.dof(body, coordinate)] += value
        self.qd[V.dof(body, coordinate)] += rate

    def _check_covered(self, duration: float) -> None:
        if self.irregularity is None:
            return
        x = self.tables.bodies[:, M.BODY_X]
        lo = self.position + x.min()
        hi = self.position + self.speed * duration + x.max()
        s = self.irregularity.s
        if lo < s[0] - 1e-9 or hi > s[-1] + 1e-9:
            raise ValueError(
                f"irregularity covers s = {s[0]:.1f}..{s[-1]:.1f} m but the run needs "
                f"{lo:.1f}..{hi:.1f} m (wheelsets from start {self.position:.1f} m at "
                f"{self.speed:.2f} m/s for {duration:.3f} s): generate a longer realisation"
            )

    # --- running -------------------------------------------------------------------------------
    def advance(self, n_steps: int, record_every: int = 0, records=None, rec_start: int = 0):
        """Advance ``n_steps`` steps (no Python per step); returns the records written."""
        if records is None:
            records = _empty_records(0)
            record_every = max(n_steps + self.steps + 1, 1)
        status, written = integrate(
            n_steps, self.dt, max(record_every, 1), self.steps, self.time, self.position,
            self.speed, self.q, self.qd, self.acc_prev, self.damper_state,
            self.damper_rate_prev, self.active_force, 1.0 if self.passive_yaw_dampers else 0.0,
            self._model, self.force, self.acc, self.damper_rate, self.damper_force,
            self.wheel_out, self.creep_state, self._relax, self._work, self._track_tuple(),
            *records, rec_start, self._info,
        )  # fmt: skip
        if status == STATUS_DIVERGED:
            raise self.divergence(self._info)
        self.advanced(n_steps)
        return written

    def advanced(self, n_steps: int) -> None:
        """Account for ``n_steps`` steps taken by a kernel (step count, time, position)."""
        self.steps += n_steps
        self.time = self.steps * self.dt
        self.position = self.start + self.speed * self.time

    def divergence(self, info) -> SimulationDiverged:
        """The error for a kernel's stop report ``info`` = (step, state index, value, kind)."""
        step, index, value = int(info[0]), int(info[1]), info[2]
        if info[INFO_KIND] == KIND_DERAILED:
            body_name = V.BODY_NAMES[index // V.COORDS_PER_BODY]
            return derailment(step, self.dt, self.start, self.speed, body_name, value)
        if index >= V.N_DOF:
            t = step * self.dt
            name = (
                self._flexible.layout.name(index - V.N_DOF)
                if self._flexible
                else (f"lumped rail state {index - V.N_DOF}")
            )
            return SimulationDiverged(
                f"simulation diverged at t = {t:.4f} s: track {name} = {value:.4g}; check "
                "the step size and the track parameters"
            )
        body, coordinate = divmod(index, V.COORDS_PER_BODY)
        quantity = (
            "spin angle"
            if body >= V.WHEELSET_1 and coordinate == V.PITCH
            else (_QUANTITY[coordinate])
        )
        t = step * self.dt  # integrate() reports the absolute step count
        return SimulationDiverged(
            f"simulation diverged at t = {t:.4f} s (s = {self.start + self.speed * t:.2f} m):"
            f" {V.BODY_NAMES[body]} {quantity} = {value:.4g} (state index {index}); "
            "check the step size, the speed and the vehicle parameters"
        )

    def evaluate(self) -> None:
        """Forces, accelerations, wheel outputs and rail loads at the current state, no step.

        Fills ``force``, ``acc``, ``damper_rate``, ``damper_force``, ``wheel_out`` and
        ``rail_loads`` as a step would before integrating (e.g. for an observation at reset),
        with the steady creep forces, and sets the creep relaxation's state to them: the start
        of a run from this state (reset calls it; call it after :meth:`perturb`).
        """
        from vtenv.physics.vehicle.model import vehicle_forces

        (bodies, elements, dv, dfv, d_s0, d_ds, design, i_s0, i_ds, irr, wheel, wheel_meta, rail,
         rail_meta, cp, klr, knu, kval, ksl, mass) = self._model  # fmt: skip
        if self.track == "flexible":
            x = bodies[list(V.WHEELSETS), M.BODY_X]
            self._wheel_x[:] = np.repeat(self.position + x - self.segment[FT.SEG_ORIGIN], 2)
            FT.rail_motion_at_wheels(self.track_q, self.track_qd, self._wheel_x,
                                     self.rail_motion, self._flexible.model,
                                     self._flexible.work)  # fmt: skip
        elif self.track == "lumped":
            LT.lumped_rail_motion(self.track_q, self.track_qd, self.rail_motion)
        passive = 1.0 if self.passive_yaw_dampers else 0.0
        vehicle_forces(self.q, self.qd, self.damper_state, self.active_force, passive,
                       self.position, self.speed, bodies, elements, dv, dfv, d_s0, d_ds, design,
                       i_s0, i_ds, irr, wheel, wheel_meta, rail, rail_meta, cp, klr, knu, kval,
                       ksl, self.rail_motion, self.force, self.damper_rate, self.damper_force,
                       self.wheel_out, self.rail_loads, self.creep_state, self._steady,
                       *self._work)  # fmt: skip
        np.divide(self.force, mass, out=self.acc)

    def _track_tuple(self):
        kind = TRACK_KINDS[self.track]
        flex = self._flex_arrays
        return (kind, self.track_q, self.track_qd, self.track_acc, self.track_acc_prev,
                self.rail_motion, self.rail_loads, self._wheel_x, flex.model, flex.shift_model,
                flex.work, self.segment, self._lumped_arrays.model)  # fmt: skip

    def run(
        self,
        duration: float,
        record_rate: float = 1000.0,
        progress: Callable[[float, float], None] | None = None,
        chunk_s: float = 0.2,
    ) -> Results:
        """Run for ``duration`` s, recording at ``record_rate`` Hz (a divisor of 1/dt)."""
        if not (math.isfinite(duration) and duration > 0.0):
            raise ValueError(f"duration = {duration!r} s: expected a positive time")
        record_every = max(int(round(1.0 / (record_rate * self.dt))), 1)
        self._check_covered(duration)
        n_steps = int(round(duration / self.dt))
        n_records = (n_steps + record_every - 1) // record_every
        records = self._new_records(n_records)
        chunk = max(int(chunk_s / self.dt) // record_every * record_every, record_every)
        started = time.perf_counter()
        done = 0
        written = 0
        while done < n_steps:
            count = min(chunk, n_steps - done)
            written += self.advance(count, record_every, records, written)
            done += count
            if progress is not None:
                progress(done * self.dt, duration)
        wall = time.perf_counter() - started
        return self._results(records, written, wall)

    def _new_records(self, n: int):
        """Empty record arrays for ``n`` rows, in :meth:`advance`'s order (this layout's)."""
        return _empty_records(n)

    def _results(self, records, written: int, wall: float) -> Results:
        """The :class:`Results` of the first ``written`` rows of ``records``."""
        rec_t, rec_s, rec_q, rec_qd, rec_acc, rec_wheel, rec_damper = records
        return Results(t=rec_t[:written], s=rec_s[:written], q=rec_q[:written],
                       qd=rec_qd[:written], acc=rec_acc[:written], wheel=rec_wheel[:written],
                       damper_force=rec_damper[:written], speed=self.speed, dt=self.dt,
                       wall_s=wall, static_wheel_load=self.tables.static_wheel_load)  # fmt: skip


def _empty_records(n: int):
    return (np.zeros(n), np.zeros(n), np.zeros((n, V.N_DOF)), np.zeros((n, V.N_DOF)),
            np.zeros((n, V.N_DOF)), np.zeros((n, V.N_WHEELS, M.WO_COLUMNS)),
            np.zeros((n, V.N_YAW_DAMPERS)))  # fmt: skip
