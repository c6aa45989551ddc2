"""Time integration of the wagon: Zhai's explicit two-step method, coupled to the track.

The loop of :func:`vtenv.physics.solver.integrate` for the freight layout (59 DOF): the same
Zhai update (psi = phi = 0.5; 0 on the first step), the same track coupling (rails' motion under
the wheels into the contact, contact forces onto the rails, the track advanced by the same step,
the flexible segment following the vehicle) and the same divergence check. The wagon has no
Maxwell states; its friction anchors are moved inside the force evaluation (return mapping,
``freight_forces_core`` with ``update_friction``), which Zhai's method calls once per step at
the new state.
"""

from __future__ import annotations

import math

import numpy as np

from vtenv._jit import njit
from vtenv.physics.contact.geometry import SCAN_WORK_SIZE
from vtenv.physics.freight import layout as F
from vtenv.physics.freight.model import freight_forces_core
from vtenv.physics.solver import (
    DIVERGENCE_ROTATION,
    DIVERGENCE_TRANSLATION,
    KIND_DIVERGED,
    STATUS_DIVERGED,
    STATUS_OK,
    record_row,
    report_stop,
    track_accelerations,
    track_rail_motion,
    track_update,
    vehicle_zhai_update,
    wheelset_derailed,
)

_FIRST_WHEELSET_LATERAL = F.dof(F.WHEELSET_1, F.LATERAL)  # a compile-time constant in the kernel


@njit
def integrate_freight(
    n_steps,
    dt,
    record_every,
    step_counter,
    t0,
    s0,
    speed,
    q,
    qd,
    acc_prev,
    friction_state,
    model,
    force,
    acc,
    wheel_out,
    element_out,
    creep_state,
    relax,
    work,
    track,
    rec_t,
    rec_s,
    rec_q,
    rec_qd,
    rec_acc,
    rec_wheel,
    rec_start,
    info,
):
    """Advance ``n_steps`` steps in place; record every ``record_every``-th step.

    As :func:`vtenv.physics.solver.integrate` (``model``: the wagon's arrays, see
    :class:`~vtenv.physics.freight.simulator.FreightSimulation`; ``track``: the same coupling
    tuple). Returns (status, records written); on divergence ``info`` holds (step, index,
    value), the index counting the wagon's 59 coordinates first.
    """
    (bodies, elements, design_s0, design_ds, design, irr_s0, irr_ds, irregularity, wheel,
     wheel_meta, rail, rail_meta, contact_params, k_log_ratio, k_nu, k_values, k_slopes,
     mass) = model  # fmt: skip
    work_track, work_ws, work_rail, work_patch, work_load, work_irr, work_body_track = work
    (track_kind, tq, tqd, tacc, tacc_prev, rail_motion, rail_loads, wheel_x, flex_model,
     flex_shift, flex_work, segment, lumped_model) = track  # fmt: skip
    scan = np.empty(SCAN_WORK_SIZE)
    written = 0
    for n in range(n_steps):
        step = step_counter + n
        t = t0 + n * dt
        s = s0 + speed * n * dt
        track_rail_motion(s, bodies, F.WHEELSET_1, track)
        freight_forces_core(
            q, qd, friction_state, True, s, speed, bodies, elements, design_s0, design_ds,
            design, irr_s0, irr_ds, irregularity, wheel, wheel_meta, rail, rail_meta,
            contact_params, k_log_ratio, k_nu, k_values, k_slopes, rail_motion, force,
            wheel_out, element_out, rail_loads, creep_state, relax, work_track, work_ws,
            work_rail, work_patch, work_load, work_irr, work_body_track, scan,
        )  # fmt: skip
        track_accelerations(track)
        for k in range(F.N_DOF):
            acc[k] = force[k] / mass[k]
        if step % record_every == 0:
            r = rec_start + written
            if r < rec_t.shape[0]:
                record_row(r, t, s, q, qd, acc, wheel_out, rec_t, rec_s, rec_q, rec_qd,
                           rec_acc, rec_wheel)  # fmt: skip
                written += 1
        vehicle_zhai_update(step == 0, dt, q, qd, acc, acc_prev)
        if track_update(step, s, dt, speed, track, F.N_DOF, info) != STATUS_OK:
            return STATUS_DIVERGED, written
        if wheelset_derailed(q, qd, _FIRST_WHEELSET_LATERAL, F.COORDS_PER_BODY, F.N_WHEELSETS,
                             step, info):  # fmt: skip
            return STATUS_DIVERGED, written
        for k in range(F.N_DOF):
            value = q[k]
            if k >= F.SIDEFRAME_X0:
                coordinate = F.LATERAL  # a translation
                is_spin = False
            else:
                coordinate = k % F.COORDS_PER_BODY
                body = k // F.COORDS_PER_BODY
                is_spin = (F.WHEELSET_1 <= body <= F.WHEELSET_4) and coordinate == F.PITCH
            limit = DIVERGENCE_TRANSLATION if coordinate <= F.VERTICAL else DIVERGENCE_ROTATION
            if (
                not math.isfinite(value)
                or not math.isfinite(qd[k])
                or (not is_spin and abs(value) > limit)
            ):
                return report_stop(info, step, k, value, KIND_DIVERGED), written
    return STATUS_OK, written
