"""The freight wagon's simulation: the passenger car's facade with the wagon's kernel.

:class:`FreightSimulation` is a :class:`~vtenv.physics.simulator.Simulation` (same constructor
arguments, the same rigid / lumped / flexible track coupling, coupled static start, ``reset``,
``perturb``, ``run`` -> :class:`~vtenv.physics.simulator.Results`) whose vehicle is a
:class:`~vtenv.physics.freight.params.FreightWagon`: 59 coordinates (``freight/layout.py``,
the first 35 named like the passenger car's, the bolsters in the "frame" slots), and, in
addition, the friction contacts' anchors (``friction_state``) and per-element outputs
(``element_out``: normal and friction forces of wedges, centre plates, side bearers, pedestals).
"""

from __future__ import annotations

import numpy as np

from vtenv.physics.contact import layout as CL
from vtenv.physics.contact.kalker import KALKER_TABLE
from vtenv.physics.contact.model import ContactModel
from vtenv.physics.contact.pair import WheelRailPair
from vtenv.physics.freight import layout as F
from vtenv.physics.freight import model as M
from vtenv.physics.freight.build import FreightTables, build
from vtenv.physics.freight.params import FreightWagon
from vtenv.physics.freight.solver import integrate_freight
from vtenv.physics.simulator import (
    Results,
    Simulation,
    SimulationDiverged,
    _design_table,
    derailment,
    design_arrays,
)
from vtenv.physics.solver import INFO_KIND, INFO_SIZE, KIND_DERAILED, STATUS_DIVERGED
from vtenv.physics.track import flexible as FT
from vtenv.physics.track import irregularity as IR
from vtenv.physics.track import lumped as LT
from vtenv.physics.track.design import DesignArrays, TrackDesign
from vtenv.physics.vehicle.model import TRACK_COLUMNS, WO_COLUMNS

_QUANTITY = {F.LATERAL: "lateral displacement", F.VERTICAL: "vertical displacement",
             F.ROLL: "roll angle", F.PITCH: "pitch angle", F.YAW: "yaw angle"}  # fmt: skip


class FreightSimulation(Simulation):
    """A freight wagon on three-piece bogies at constant speed on its track.

    Arguments as :class:`~vtenv.physics.simulator.Simulation` (``vehicle`` a
    :class:`~vtenv.physics.freight.params.FreightWagon`; ``passive_yaw_dampers`` is accepted
    and ignored: a freight wagon has none).
    """

    #: The state layout (names of the 59 coordinates and 11 bodies), for clients.
    layout = F

    def __init__(
        self,
        vehicle: FreightWagon,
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
        if not isinstance(vehicle, FreightWagon):
            raise TypeError(f"vehicle: expected a FreightWagon, got {type(vehicle).__name__}")
        self._set_up_run(vehicle, speed, dt, track, track_spec, track_segment_m, contact, pair)
        self.tables: FreightTables = build(vehicle, self.pair, self.contact_params)
        self.design = design_arrays(design)
        self._design_table = np.ascontiguousarray(_design_table(self.design))
        self.set_irregularity(irregularity)
        self._work = (np.zeros(TRACK_COLUMNS), np.zeros(CL.WS_STATE_SIZE),
                      np.zeros(CL.RS_STATE_SIZE), np.zeros((CL.MAX_PATCHES, CL.PATCH_SIZE)),
                      np.zeros(CL.LOAD_SIZE), np.zeros(IR.IRR_SIZE),
                      np.zeros((F.N_BODIES, TRACK_COLUMNS)))  # fmt: skip
        self._set_up_coupling(self.tables.bodies[F.WHEELSET_1, M.BODY_MASS])
        self._wheel_x = np.zeros(F.N_WHEELS)
        self.passive_yaw_dampers = False
        self.force = np.zeros(F.N_DOF)
        self.acc = np.zeros(F.N_DOF)
        self.wheel_out = np.zeros((F.N_WHEELS, WO_COLUMNS))
        self.element_out = np.zeros((self.tables.elements.shape[0], M.EO_COLUMNS))
        self.friction_state = np.zeros(max(self.tables.n_friction, 1))
        # the passenger car's yaw-damper interface, empty (summary and plots read it)
        self.damper_force = np.zeros(0)
        self.active_force = np.zeros(0)
        self._info = np.zeros(INFO_SIZE)
        self.start = float(start)
        self.reset()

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
            self.tables.bodies, self.tables.elements, float(arrays.s0), float(arrays.step),
            self._design_table, float(irr_s0), float(irr_ds),
            np.ascontiguousarray(irr_table, dtype=float), self.pair.wheel_table,
            self.pair.wheel_meta, self.pair.rail_table, self.pair.rail_meta, self.contact_params,
            t.log_ratio, t.nu, t.values, t.slopes, self.tables.mass,
        )  # fmt: skip

    # --- state -------------------------------------------------------------------------------
    def _static_track_state(self, loads):
        """The track's state under constant rail loads (8, 3), and each body's static sag."""
        x = self.tables.bodies[list(F.WHEELSETS), M.BODY_X]
        motion = np.zeros((F.N_WHEELS, CL.RS_STATE_SIZE))
        if self.track == "flexible":
            track = self._flexible
            segment = track.new_segment(self.start - 0.5 * track.length)
            wheel_x = np.repeat(self.start + x - segment[FT.SEG_ORIGIN], 2)
            q = track.static_state(loads, wheel_x)
            FT.rail_motion_at_wheels(q, np.zeros_like(q), wheel_x, motion, track.model, track.work)
        elif self.track == "lumped":
            segment = np.zeros(FT.SEG_SIZE)
            q = self._lumped.static_state(loads)
            LT.lumped_rail_motion(q, np.zeros_like(q), motion)
        else:
            q, segment = np.zeros(1), np.zeros(FT.SEG_SIZE)
        # each wheelset seated on its own rails; side frames and bolster ride on the mean of
        # their bogie's wheelsets, the car body on the mean of the bolsters (springs at share)
        seats = [self._seat_wheelset(motion[2 * w], motion[2 * w + 1])
                 for w in range(F.N_WHEELSETS)]  # fmt: skip
        wheel_sag = np.array([offset for offset, _ in seats])
        self._rolling_radius = np.array([radius for _, radius in seats])
        sag = np.zeros(F.N_BODIES)
        sag[list(F.WHEELSETS)] = wheel_sag
        bogie_sag = (0.5 * (wheel_sag[0] + wheel_sag[1]), 0.5 * (wheel_sag[2] + wheel_sag[3]))
        for k, bolster in enumerate(F.BOLSTERS):
            sag[bolster] = bogie_sag[k]
            sag[list(F.SIDEFRAMES[2 * k : 2 * k + 2])] = bogie_sag[k]
        sag[F.CARBODY] = 0.5 * (bogie_sag[0] + bogie_sag[1])
        return q, segment, sag

    def _set_static(self, track_q, segment, sag) -> None:
        self.track_q = track_q.copy()
        self.track_qd = np.zeros_like(track_q)
        self.track_acc = np.zeros_like(track_q)
        self.track_acc_prev = np.zeros_like(track_q)
        self.segment = segment.copy()
        self.q = np.zeros(F.N_DOF)
        for body in range(F.N_BODIES):
            self.q[F.dof(body, F.VERTICAL)] = self.tables.static_vertical + sag[body]
        self.qd = np.zeros(F.N_DOF)
        r0 = self.vehicle.geometry.wheel_radius
        for w, radius in zip(F.WHEELSETS, self._rolling_radius, strict=True):
            self.qd[F.dof(w, F.PITCH)] = self.speed * (1.0 / radius - 1.0 / r0)
        self.acc_prev = np.zeros(F.N_DOF)
        self.creep_state[:] = 0.0
        self.friction_state[:] = 0.0
        self.steps = 0
        self.time = 0.0
        self.position = self.start

    def perturb(self, body: int, coordinate: int, value: float, rate: float = 0.0) -> None:
        """Set one coordinate (and its rate) from the equilibrium (``freight.layout`` body)."""
        self.q[F.dof(body, coordinate)] += value
        self.qd[F.dof(body, coordinate)] += rate

    # --- running -------------------------------------------------------------------------------
    def advance(self, n_steps: int, record_every: int = 0, records=None, rec_start: int = 0):
        """Advance ``n_steps`` steps (no Python per step); returns the records written."""
        if records is None:
            records = _empty_records(0)
            record_every = max(n_steps + self.steps + 1, 1)
        status, written = integrate_freight(
            n_steps, self.dt, max(record_every, 1), self.steps, self.time, self.position,
            self.speed, self.q, self.qd, self.acc_prev, self.friction_state, self._model,
            self.force, self.acc, self.wheel_out, self.element_out, self.creep_state,
            self._relax, self._work, self._track_tuple(), *records[:6], rec_start, self._info,
        )  # fmt: skip
        if status == STATUS_DIVERGED:
            step, index, value = int(self._info[0]), int(self._info[1]), self._info[2]
            if self._info[INFO_KIND] == KIND_DERAILED:
                body_name = F.BODY_NAMES[index // F.COORDS_PER_BODY]
                raise derailment(step, self.dt, self.start, self.speed, body_name, value)
            t = step * self.dt
            if index >= F.N_DOF:
                name = (
                    self._flexible.layout.name(index - F.N_DOF)
                    if self._flexible
                    else f"lumped rail state {index - F.N_DOF}"
                )
                raise SimulationDiverged(
                    f"simulation diverged at t = {t:.4f} s: track {name} = {value:.4g}; check "
                    "the step size and the track parameters"
                )
            if index >= F.SIDEFRAME_X0:
                what = f"{F.dof_name(index)} displacement"
            else:
                body, coordinate = divmod(index, F.COORDS_PER_BODY)
                quantity = (
                    "spin angle"
                    if body in F.WHEELSETS and coordinate == F.PITCH
                    else _QUANTITY[coordinate]
                )
                what = f"{F.BODY_NAMES[body]} {quantity}"
            raise SimulationDiverged(
                f"simulation diverged at t = {t:.4f} s (s = {self.start + self.speed * t:.2f} m):"
                f" {what} = {value:.4g} (state index {index}); check the step size, the speed "
                "and the wagon parameters"
            )
        self.steps += n_steps
        self.time = self.steps * self.dt
        self.position = self.start + self.speed * self.time
        return written

    def evaluate(self) -> None:
        """Forces, accelerations, wheel and element outputs, rail loads at the current state.

        No step and no friction slip (the anchors stay); the creep relaxation's state is set to
        the steady creep forces (the start of a run from this state).
        """
        (bodies, elements, d_s0, d_ds, design, i_s0, i_ds, irr, wheel, wheel_meta, rail,
         rail_meta, cp, klr, knu, kval, ksl, mass) = self._model  # fmt: skip
        if self.track == "flexible":
            x = bodies[list(F.WHEELSETS), M.BODY_X]
            self._wheel_x[:] = np.repeat(self.position + x - self.segment[FT.SEG_ORIGIN], 2)
            FT.rail_motion_at_wheels(self.track_q, self.track_qd, self._wheel_x,
                                     self.rail_motion, self._flexible.model,
                                     self._flexible.work)  # fmt: skip
        elif self.track == "lumped":
            LT.lumped_rail_motion(self.track_q, self.track_qd, self.rail_motion)
        M.freight_forces(self.q, self.qd, self.friction_state, False, self.position, self.speed,
                         bodies, elements, d_s0, d_ds, design, i_s0, i_ds, irr, wheel,
                         wheel_meta, rail, rail_meta, cp, klr, knu, kval, ksl, self.rail_motion,
                         self.force, self.wheel_out, self.element_out, self.rail_loads,
                         self.creep_state, self._steady, *self._work)  # fmt: skip
        np.divide(self.force, mass, out=self.acc)

    def _new_records(self, n: int):
        return _empty_records(n)

    def _results(self, records, written: int, wall: float) -> Results:
        rec_t, rec_s, rec_q, rec_qd, rec_acc, rec_wheel = records[:6]
        return Results(t=rec_t[:written], s=rec_s[:written], q=rec_q[:written],
                       qd=rec_qd[:written], acc=rec_acc[:written], wheel=rec_wheel[:written],
                       damper_force=np.zeros((written, 0)), speed=self.speed, dt=self.dt,
                       wall_s=wall, static_wheel_load=self.tables.static_wheel_load,
                       meta={"layout": "freight", "dof_names": F.DOF_NAMES})  # fmt: skip


def _empty_records(n: int):
    return (np.zeros(n), np.zeros(n), np.zeros((n, F.N_DOF)), np.zeros((n, F.N_DOF)),
            np.zeros((n, F.N_DOF)), np.zeros((n, F.N_WHEELS, WO_COLUMNS)))  # fmt: skip
