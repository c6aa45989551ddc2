"""Time integration: Zhai's explicit two-step method (Zhai 1996, Int. J. Numer. Meth. Eng. 39).

    X_{n+1} = X_n + V_n dt + (1/2 + psi) A_n dt^2 - psi A_{n-1} dt^2
    V_{n+1} = V_n + (1 + phi) A_n dt - phi A_{n-1} dt

with psi = phi = 0.5 (psi = phi = 0 on the first step, when A_{n-1} is unknown), A = M^-1 F.
The yaw dampers' first-order Maxwell states use the matching explicit two-step (Adams-Bashforth)
update. One jitted call advances many steps in place and records every ``record_every`` steps;
Python is entered once per chunk, never per step.
"""

from __future__ import annotations

import math

import numpy as np

from vtenv._jit import njit
from vtenv.physics.contact.geometry import SCAN_WORK_SIZE
from vtenv.physics.track import flexible as FT
from vtenv.physics.track import lumped as LT
from vtenv.physics.vehicle import layout as V
from vtenv.physics.vehicle.model import (
    BODY_X,
    WO_LATERAL_FORCE,
    WO_VERTICAL_FORCE,
    vehicle_forces_core,
)

ZHAI_PSI = 0.5
ZHAI_PHI = 0.5

#: Beyond these the run is declared diverged (m for translations, rad for rotations except the
#: wheelset spin perturbation, whose angle grows freely).
DIVERGENCE_TRANSLATION = 0.1
DIVERGENCE_ROTATION = 0.3

#: A wheelset further than this from the track centre line (m) has a flange over the rail head:
#: a standard flange (32.5 mm thick at the gauge point) with the usual 7-10 mm of flangeway
#: clearance leaves the rail's gauge corner behind at about 40 mm, and a flangeless cone's tread
#: leaves the head (its edge 35 mm inside the tape circle). Nothing guides the wheelset there:
#: the run stops as a derailment, before the numeric limits above.
DERAILMENT_LATERAL = 0.04
#: ... provided the wheelset got there at a physical lateral speed (m/s). A numeric instability
#: crosses 40 mm within a few steps, at hundreds of m/s; a wheel climbing its flange at well
#: under 1 m/s (0.5 m/s in the R 150 m, 200 km/h case of tests/test_bad_input.py).
DERAILMENT_MAX_RATE = 10.0

STATUS_OK = 0
#: The run stopped: ``info`` = (step + 1, state index, value, kind), kind one of the KIND_* below.
STATUS_DIVERGED = 1
INFO_SIZE = 4
INFO_KIND = 3
KIND_DIVERGED = 0.0  # the integration left the physical range (non-finite or beyond the limits)
KIND_DERAILED = 1.0  # a wheelset beyond DERAILMENT_LATERAL: physics, not numerics
_FIRST_WHEELSET_LATERAL = V.dof(V.WHEELSET_1, V.LATERAL)  # a compile-time constant in the kernels

#: Track models, coupled through the contact (``track`` tuple's first entry).
TRACK_RIGID = 0
TRACK_LUMPED = 1
TRACK_FLEXIBLE = 2
TRACK_KINDS = {"rigid": TRACK_RIGID, "lumped": TRACK_LUMPED, "flexible": TRACK_FLEXIBLE}


@njit(inline="always")
def track_rail_motion(s, bodies, first_wheelset, track):
    """The track's part before a vehicle's forces (any vehicle): each wheel's segment
    coordinate (wheelset w's body ``first_wheelset + w`` at its ``BODY_X`` from the car centre
    at track position ``s``; both wheels alike) and the rails' motion under the 8 wheels, from
    a flexible or lumped track (a rigid track leaves ``rail_motion`` at zero)."""
    (track_kind, tq, tqd, tacc, tacc_prev, rail_motion, rail_loads, wheel_x, flex_model,
     flex_shift, flex_work, segment, lumped_model) = track  # fmt: skip
    if track_kind == TRACK_FLEXIBLE:
        for w in range(wheel_x.shape[0] // 2):
            x_w = s + bodies[first_wheelset + w, BODY_X] - segment[FT.SEG_ORIGIN]
            wheel_x[2 * w] = x_w
            wheel_x[2 * w + 1] = x_w
        FT.rail_motion_at_wheels(tq, tqd, wheel_x, rail_motion, flex_model, flex_work)
    elif track_kind == TRACK_LUMPED:
        LT.lumped_rail_motion(tq, tqd, rail_motion)


@njit(inline="always")
def track_accelerations(track):
    """The track's part after a vehicle's forces: its accelerations (``tacc``) under the
    loads the contact put on the rails (``rail_loads``); nothing on a rigid track."""
    (track_kind, tq, tqd, tacc, tacc_prev, rail_motion, rail_loads, wheel_x, flex_model,
     flex_shift, flex_work, segment, lumped_model) = track  # fmt: skip
    if track_kind == TRACK_FLEXIBLE:
        FT.track_derivatives(tq, tqd, rail_loads, wheel_x, tacc, flex_model, flex_work)
    elif track_kind == TRACK_LUMPED:
        LT.lumped_derivatives(tq, tqd, rail_loads, tacc, lumped_model)


@njit
def step_derivatives(s, speed, q, qd, damper_state, active_force, passive_dampers, model, force,
                     acc, damper_rate, damper_force, wheel_out, creep_state, relax, work, track,
                     scan):  # fmt: skip
    """Forces and accelerations of vehicle and track at track position ``s`` (the first half
    of one Zhai step, shared by :func:`integrate` and :func:`integrate_batch`).

    The rails' motion under each wheel (from the track's state) goes into the contact, the
    contact forces onto the rails as loads; fills ``force``, ``acc``, ``damper_rate``,
    ``damper_force``, ``wheel_out`` and the track's ``acc`` (inside ``track``).
    """
    (bodies, elements, damper_velocities, damper_forces, design_s0, design_ds, design,
     irr_s0, irr_ds, irregularity, wheel, wheel_meta, rail, rail_meta, contact_params,
     k_log_ratio, k_nu, k_values, k_slopes, mass) = model  # fmt: skip
    work_track, work_ws, work_rail, work_patch, work_load, work_irr, work_body_track = work
    (track_kind, tq, tqd, tacc, tacc_prev, rail_motion, rail_loads, wheel_x, flex_model,
     flex_shift, flex_work, segment, lumped_model) = track  # fmt: skip
    track_rail_motion(s, bodies, V.WHEELSET_1, track)
    vehicle_forces_core(
        q, qd, damper_state, active_force, passive_dampers, s, speed, bodies, elements,
        damper_velocities, damper_forces, design_s0, design_ds, design, irr_s0, irr_ds,
        irregularity, wheel, wheel_meta, rail, rail_meta, contact_params, k_log_ratio,
        k_nu, k_values, k_slopes, rail_motion, force, damper_rate, damper_force, wheel_out,
        rail_loads, creep_state, relax, work_track, work_ws, work_rail, work_patch,
        work_load, work_irr, work_body_track, scan,
    )  # fmt: skip
    track_accelerations(track)
    for k in range(V.N_DOF):
        acc[k] = force[k] / mass[k]


@njit(inline="always")
def record_row(r, t, s, q, qd, acc, wheel_out, rec_t, rec_s, rec_q, rec_qd, rec_acc, rec_wheel):
    """Row ``r`` of a run's records: time, track position, every coordinate, its rate and its
    acceleration, and the per-wheel outputs (any vehicle layout: the arrays' own sizes)."""
    rec_t[r] = t
    rec_s[r] = s
    for k in range(q.shape[0]):
        rec_q[r, k] = q[k]
        rec_qd[r, k] = qd[k]
        rec_acc[r, k] = acc[k]
    for w in range(wheel_out.shape[0]):
        for c in range(wheel_out.shape[1]):
            rec_wheel[r, w, c] = wheel_out[w, c]


@njit(inline="always")
def vehicle_zhai_update(first, dt, q, qd, acc, acc_prev):
    """Zhai's explicit two-step update of a vehicle's coordinates and rates in place (psi = phi
    = 0.5; 0 on the first step), from A_n in ``acc``; ``acc_prev`` then holds A_n."""
    psi = 0.0 if first else ZHAI_PSI
    phi = 0.0 if first else ZHAI_PHI
    for k in range(q.shape[0]):
        a_n = acc[k]
        a_p = acc_prev[k]
        q[k] += qd[k] * dt + ((0.5 + psi) * a_n - psi * a_p) * dt * dt
        qd[k] += ((1.0 + phi) * a_n - phi * a_p) * dt
        acc_prev[k] = a_n


@njit(inline="always")
def report_stop(info, step, index, value, kind) -> int:
    """Fill ``info`` for a run that stops at ``step`` (0-based) and return STATUS_DIVERGED."""
    info[0] = step + 1
    info[1] = index
    info[2] = value
    info[INFO_KIND] = kind
    return STATUS_DIVERGED


@njit(inline="always")
def wheelset_derailed(q, qd, first_wheelset_dof, coords_per_body, n_wheelsets, step, info):
    """True (``info`` filled, kind KIND_DERAILED) when a wheelset's lateral displacement is
    beyond DERAILMENT_LATERAL at a physical rate (see there); checked before the divergence
    limits, so that a derailment is reported as one, at the step it happens."""
    for w in range(n_wheelsets):
        k = first_wheelset_dof + w * coords_per_body
        if abs(q[k]) > DERAILMENT_LATERAL and abs(qd[k]) < DERAILMENT_MAX_RATE:
            report_stop(info, step, k, q[k], KIND_DERAILED)
            return True
    return False


@njit(inline="always")
def track_update(step, s, dt, speed, track, n_vehicle_dof, info):
    """The track's half of a Zhai step (any vehicle): advance a lumped or flexible track, let
    the flexible segment follow the vehicle (at ``s + speed dt`` after the step), and check the
    track state. Returns STATUS_OK, or STATUS_DIVERGED with ``info`` = (step + 1, index, value),
    the index counting the vehicle's ``n_vehicle_dof`` coordinates first."""
    (track_kind, tq, tqd, tacc, tacc_prev, rail_motion, rail_loads, wheel_x, flex_model,
     flex_shift, flex_work, segment, lumped_model) = track  # fmt: skip
    if track_kind == TRACK_RIGID:
        return STATUS_OK
    FT.zhai_step(dt, step == 0, tq, tqd, tacc, tacc_prev)
    if track_kind == TRACK_FLEXIBLE:
        FT.follow_vehicle(s + speed * dt, tq, tqd, tacc_prev, segment, flex_model, flex_shift,
                          flex_work)  # fmt: skip
    k = FT.first_non_finite(tq, tqd)
    if k >= 0:
        return report_stop(info, step, n_vehicle_dof + k, tq[k], KIND_DIVERGED)
    return STATUS_OK


@njit
def step_update(step, s, dt, speed, q, qd, acc_prev, acc, damper_state, damper_rate_prev,
                damper_rate, track, info):  # fmt: skip
    """The second half of one Zhai step (``step`` counted from the start, 0 the first, which
    uses psi = phi = 0): advance vehicle, yaw-damper states and track from the accelerations of
    :func:`step_derivatives`, let the flexible segment follow the vehicle, check divergence.

    Returns STATUS_OK or STATUS_DIVERGED with ``info`` = (step + 1, dof index, value, kind), the
    index counting the vehicle's 35 first, kind KIND_DERAILED for a wheelset beyond the flange
    (:func:`wheelset_derailed`), else KIND_DIVERGED.
    """
    first = step == 0
    vehicle_zhai_update(first, dt, q, qd, acc, acc_prev)
    for j in range(damper_state.shape[0]):
        if first:
            damper_state[j] += damper_rate[j] * dt
        else:
            damper_state[j] += (1.5 * damper_rate[j] - 0.5 * damper_rate_prev[j]) * dt
        damper_rate_prev[j] = damper_rate[j]
    if track_update(step, s, dt, speed, track, V.N_DOF, info) != STATUS_OK:
        return STATUS_DIVERGED
    if wheelset_derailed(q, qd, _FIRST_WHEELSET_LATERAL, V.COORDS_PER_BODY, V.N_WHEELSETS, step,
                         info):  # fmt: skip
        return STATUS_DIVERGED
    for k in range(V.N_DOF):
        value = q[k]
        coordinate = k % V.COORDS_PER_BODY
        is_spin = k >= V.WHEELSET_1 * V.COORDS_PER_BODY and coordinate == V.PITCH
        limit = DIVERGENCE_TRANSLATION if coordinate <= V.VERTICAL else DIVERGENCE_ROTATION
        if (
            not math.isfinite(value)
            or not math.isfinite(qd[k])
            or (not is_spin and abs(value) > limit)
        ):
            return report_stop(info, step, k, value, KIND_DIVERGED)
    return STATUS_OK


@njit
def integrate(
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
    damper_state,
    damper_rate_prev,
    active_force,
    passive_dampers,
    model,
    force,
    acc,
    damper_rate,
    damper_force,
    wheel_out,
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
    rec_damper,
    rec_start,
    info,
):
    """Advance ``n_steps`` steps in place; record every ``record_every``-th step.

    ``step_counter`` is the number of steps taken before this call (0 means the first step,
    which uses psi = phi = 0). ``model`` is the tuple of the vehicle/track/contact arrays
    (see :class:`~vtenv.physics.simulator.Simulation`). ``track`` couples the rails: (kind,
    q, qd, acc, acc_prev, rail_motion, rail_loads, wheel_x, flexible model, shift model,
    flexible work, segment, lumped model); on every step the rails' motion under the wheels
    goes into the contact, the contact forces onto the rails, and the track is advanced by the
    same Zhai step (the flexible segment then follows the vehicle). Records go to rows
    rec_start, ... of the ``rec_*`` arrays. Returns (status, records written); on divergence
    ``info`` holds (step, dof index, value), the index counting the vehicle's 35 first.
    ``creep_state`` and ``relax``: the creep relaxation (vehicle_forces_core), the state
    advanced once per step. Each step is :func:`step_derivatives` then :func:`step_update`.
    """
    scan = np.empty(SCAN_WORK_SIZE)  # the contact's trace-line scan, reused by every wheel
    written = 0
    for n in range(n_steps):
        step = step_counter + n
        t = t0 + n * dt
        s = s0 + speed * n * dt
        step_derivatives(s, speed, q, qd, damper_state, active_force, passive_dampers, model,
                         force, acc, damper_rate, damper_force, wheel_out, creep_state, relax,
                         work, track, scan)  # fmt: skip
        if step % record_every == 0:
            r = rec_start + written
            if r < rec_t.shape[0]:
                record_row(r, t, s, q, qd, acc, wheel_out, rec_t, rec_s, rec_q, rec_qd,
                           rec_acc, rec_wheel)  # fmt: skip
                for j in range(damper_force.shape[0]):
                    rec_damper[r, j] = damper_force[j]
                written += 1
        status = step_update(step, s, dt, speed, q, qd, acc_prev, acc, damper_state,
                             damper_rate_prev, damper_rate, track, info)  # fmt: skip
        if status != STATUS_OK:
            return status, written
    return STATUS_OK, written


@njit(nogil=True)
def integrate_batch(
    n_steps,
    dt,
    running,
    step_counter,
    s0,
    speed,
    q,
    qd,
    acc_prev,
    damper_state,
    damper_rate_prev,
    active_force,
    passive_dampers,
    shared_model,
    irr_s0,
    irr_ds,
    irregularity,
    force,
    acc,
    damper_rate,
    damper_force,
    wheel_out,
    creep_state,
    relax,
    work,
    track_kind,
    track_q,
    track_qd,
    track_acc,
    track_acc_prev,
    rail_motion,
    rail_loads,
    wheel_x,
    flex_model,
    flex_shift,
    flex_work,
    segment,
    lumped_model,
    status,
    info,
):
    """Advance every vehicle ``b`` with ``running[b]`` by ``n_steps`` steps in one call.

    The same kernels as :func:`integrate` (:func:`step_derivatives`, :func:`step_update`) on
    vehicle ``b``'s slices of arrays stacked along a leading batch axis: ``step_counter``,
    ``s0`` (track position at the call), ``speed``, ``irr_s0``, ``irr_ds``: (B,); ``q``,
    ``qd``, ``acc_prev``, ``force``, ``acc``: (B, 35); damper arrays and ``active_force``:
    (B, 4); ``wheel_out``, ``creep_state``, ``rail_motion``, ``rail_loads``, ``wheel_x``,
    ``segment`` and the track states: (B, ...). ``irregularity`` is (B, IRR_SIZE, L): each
    vehicle's table padded to the longest (the lookup is exact inside a vehicle's own table,
    which the caller guarantees covers its run). ``shared_model`` is the vehicle/contact tuple
    of :func:`integrate`'s ``model`` without its irregularity entries (irr_s0, irr_ds, table);
    ``relax``, ``passive_dampers`` and the track models are shared, since every vehicle runs
    the same car on the same track; ``work`` and ``flex_work`` are scratch, written by every
    step (one set per concurrent call: the GIL is released, so
    :class:`~vtenv.physics.batch.SimulationBatch` runs blocks of cars on threads). Vehicle
    ``b`` gets exactly the operations a single :func:`integrate` call would apply to it, so its
    results are bit-identical. ``status[b]`` is STATUS_OK or STATUS_DIVERGED (``info[b]`` as in
    :func:`integrate`); a vehicle that diverges stops there, the others run on.
    """
    (bodies, elements, damper_velocities, damper_forces, design_s0, design_ds, design, wheel,
     wheel_meta, rail, rail_meta, contact_params, k_log_ratio, k_nu, k_values, k_slopes,
     mass) = shared_model  # fmt: skip
    scan = np.empty(SCAN_WORK_SIZE)
    for b in range(q.shape[0]):
        status[b] = STATUS_OK
        if not running[b]:
            continue
        model = (bodies, elements, damper_velocities, damper_forces, design_s0, design_ds,
                 design, irr_s0[b], irr_ds[b], irregularity[b], wheel, wheel_meta, rail,
                 rail_meta, contact_params, k_log_ratio, k_nu, k_values, k_slopes,
                 mass)  # fmt: skip
        track = (track_kind, track_q[b], track_qd[b], track_acc[b], track_acc_prev[b],
                 rail_motion[b], rail_loads[b], wheel_x[b], flex_model, flex_shift, flex_work,
                 segment[b], lumped_model)  # fmt: skip
        qb, qdb, accb = q[b], qd[b], acc[b]
        for n in range(n_steps):
            step = step_counter[b] + n
            s = s0[b] + speed[b] * n * dt
            step_derivatives(s, speed[b], qb, qdb, damper_state[b], active_force[b],
                             passive_dampers, model, force[b], accb, damper_rate[b],
                             damper_force[b], wheel_out[b], creep_state[b], relax, work, track,
                             scan)  # fmt: skip
            code = step_update(step, s, dt, speed[b], qb, qdb, acc_prev[b], accb,
                               damper_state[b], damper_rate_prev[b], damper_rate[b], track,
                               info[b])  # fmt: skip
            if code != STATUS_OK:
                status[b] = code
                break
    return status


@njit
def _actuator_update(actuator_force, command, decay, max_change, force_limit, active_force):
    """One actuator update (vtenv/env/actuator.py): first-order lag exactly integrated over the
    update, F* = u + (F - u) exp(-h / tau); rate limit |F* - F| <= R h; saturation |F| <= F_max.
    The same floating-point operations, in the same order, as ``Actuators.update`` (numpy's
    ``clip(x, lo, hi)`` is ``min(max(x, lo), hi)``); the force is then held on the dampers."""
    for j in range(actuator_force.shape[0]):
        f = actuator_force[j]
        u = command[j]
        target = u + (f - u) * decay
        change = min(max(target - f, -max_change), max_change)
        f = min(max(f + change, -force_limit), force_limit)
        actuator_force[j] = f
        active_force[j] = f


@njit
def control_step_core(n_updates, steps_per_update, dt, step_counter, start, speed, q, qd,
                      acc_prev, damper_state, damper_rate_prev, active_force, passive_dampers,
                      model, force, acc, damper_rate, damper_force, wheel_out, creep_state,
                      relax, work, track, scan, actuator_force, command, decay, max_change,
                      force_limit, frame_lateral, wheelset_lateral, sample_fy, sample_fz,
                      sample_facc, sample_wsy, sample_force, info):  # fmt: skip
    """One control step of one vehicle: ``n_updates`` actuator updates, each holding its force
    over ``steps_per_update`` Zhai steps, with the monitors' samples after every update.

    Exactly the operations of the environment's former per-update Python loop
    (``Actuators.update``, ``Simulation.advance(steps_per_update)``, the sampling): update k
    starts at track position ``start + speed * (steps * dt)`` as ``Simulation.advanced`` sets it,
    its steps are :func:`step_derivatives` then :func:`step_update`, and row k of the samples
    gets the wheels' lateral and vertical forces (``wheel_out`` of the update's last step), the
    frames' lateral accelerations (``acc[frame_lateral]``), the wheelsets' lateral displacements
    (``q[wheelset_lateral]``) and the actuator forces. ``actuator_force`` (the actuators' state)
    is advanced in place and copied to ``active_force``.

    Returns (status, updates completed): on divergence in update k, (STATUS_DIVERGED, k) with
    ``info`` as in :func:`integrate`; the steps of updates 0..k-1 count, the diverged update's
    do not (as a raising ``Simulation.advance``).
    """
    for k in range(n_updates):
        _actuator_update(actuator_force, command, decay, max_change, force_limit, active_force)
        steps = step_counter + k * steps_per_update
        s0 = start + speed * (steps * dt)  # Simulation.advanced: position = start + speed t
        for n in range(steps_per_update):
            step = steps + n
            s = s0 + speed * n * dt
            step_derivatives(s, speed, q, qd, damper_state, active_force, passive_dampers,
                             model, force, acc, damper_rate, damper_force, wheel_out,
                             creep_state, relax, work, track, scan)  # fmt: skip
            status = step_update(step, s, dt, speed, q, qd, acc_prev, acc, damper_state,
                                 damper_rate_prev, damper_rate, track, info)  # fmt: skip
            if status != STATUS_OK:
                return status, k
        for w in range(wheel_out.shape[0]):
            sample_fy[k, w] = wheel_out[w, WO_LATERAL_FORCE]
            sample_fz[k, w] = wheel_out[w, WO_VERTICAL_FORCE]
        for i in range(frame_lateral.shape[0]):
            sample_facc[k, i] = acc[frame_lateral[i]]
        for i in range(wheelset_lateral.shape[0]):
            sample_wsy[k, i] = q[wheelset_lateral[i]]
        for j in range(actuator_force.shape[0]):
            sample_force[k, j] = actuator_force[j]
    return STATUS_OK, n_updates


@njit
def control_step(n_updates, steps_per_update, dt, step_counter, start, speed, q, qd, acc_prev,
                 damper_state, damper_rate_prev, active_force, passive_dampers, model, force,
                 acc, damper_rate, damper_force, wheel_out, creep_state, relax, work, track,
                 actuator_force, command, decay, max_change, force_limit, frame_lateral,
                 wheelset_lateral, sample_fy, sample_fz, sample_facc, sample_wsy, sample_force,
                 info):  # fmt: skip
    """:func:`control_step_core` for one simulation (arguments as :func:`integrate`'s): one
    environment control step in one call. Returns (status, updates completed)."""
    scan = np.empty(SCAN_WORK_SIZE)
    return control_step_core(
        n_updates, steps_per_update, dt, step_counter, start, speed, q, qd, acc_prev,
        damper_state, damper_rate_prev, active_force, passive_dampers, model, force, acc,
        damper_rate, damper_force, wheel_out, creep_state, relax, work, track, scan,
        actuator_force, command, decay, max_change, force_limit, frame_lateral,
        wheelset_lateral, sample_fy, sample_fz, sample_facc, sample_wsy, sample_force, info,
    )  # fmt: skip


@njit(nogil=True)
def control_step_batch(n_updates, steps_per_update, dt, running, step_counter, start, speed, q,
                       qd, acc_prev, damper_state, damper_rate_prev, active_force,
                       passive_dampers, shared_model, irr_s0, irr_ds, irregularity, force, acc,
                       damper_rate, damper_force, wheel_out, creep_state, relax, work,
                       track_kind, track_q, track_qd, track_acc, track_acc_prev, rail_motion,
                       rail_loads, wheel_x, flex_model, flex_shift, flex_work, segment,
                       lumped_model, actuator_force, command, decay, max_change, force_limit,
                       frame_lateral, wheelset_lateral, sample_fy, sample_fz, sample_facc,
                       sample_wsy, sample_force, status, updates, info):  # fmt: skip
    """:func:`control_step_core` for every vehicle ``b`` with ``running[b]``, in one call.

    Arrays stacked along a leading batch axis as in :func:`integrate_batch` (``start``: (B,)
    track position at step 0; the actuator arrays (B, 4); the samples (B, n_updates, ...));
    ``decay``, ``max_change`` and ``force_limit`` are shared (the same actuators on every car).
    Vehicle b gets exactly the operations of a single :func:`control_step`, so it is
    bit-identical to a lone environment. Fills ``status[b]`` and ``updates[b]`` (updates
    completed; ``info[b]`` on divergence); a diverging vehicle stops, the others run on.
    """
    (bodies, elements, damper_velocities, damper_forces, design_s0, design_ds, design, wheel,
     wheel_meta, rail, rail_meta, contact_params, k_log_ratio, k_nu, k_values, k_slopes,
     mass) = shared_model  # fmt: skip
    scan = np.empty(SCAN_WORK_SIZE)
    for b in range(q.shape[0]):
        status[b] = STATUS_OK
        updates[b] = 0
        if not running[b]:
            continue
        model = (bodies, elements, damper_velocities, damper_forces, design_s0, design_ds,
                 design, irr_s0[b], irr_ds[b], irregularity[b], wheel, wheel_meta, rail,
                 rail_meta, contact_params, k_log_ratio, k_nu, k_values, k_slopes,
                 mass)  # fmt: skip
        track = (track_kind, track_q[b], track_qd[b], track_acc[b], track_acc_prev[b],
                 rail_motion[b], rail_loads[b], wheel_x[b], flex_model, flex_shift, flex_work,
                 segment[b], lumped_model)  # fmt: skip
        code, done = control_step_core(
            n_updates, steps_per_update, dt, step_counter[b], start[b], speed[b], q[b], qd[b],
            acc_prev[b], damper_state[b], damper_rate_prev[b], active_force[b],
            passive_dampers, model, force[b], acc[b], damper_rate[b], damper_force[b],
            wheel_out[b], creep_state[b], relax, work, track, scan, actuator_force[b],
            command[b], decay, max_change, force_limit, frame_lateral, wheelset_lateral,
            sample_fy[b], sample_fz[b], sample_facc[b], sample_wsy[b], sample_force[b], info[b],
        )  # fmt: skip
        status[b] = code
        updates[b] = done
    return status
