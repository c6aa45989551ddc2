"""The flexible track's jitted kernels: rail motion under the wheels, the track's
accelerations under the wheel loads, Zhai's step of the track state, the moving segment's
shift, energy and the track-alone run. Plain functions on the arrays of
:class:`~vtenv.physics.track.flexible.FlexibleTrack` (``model``, ``shift_model``, ``work``);
the model is described in :mod:`vtenv.physics.track.flexible`, which re-exports them.
"""

from __future__ import annotations

import math

import numpy as np

from vtenv._jit import njit
from vtenv.physics.contact import layout as CL
from vtenv.physics.track.flexible_params import (
    BEAM_LATERAL,
    BEAM_TORSION,
    BEAM_VERTICAL,
    N_BEAMS,
    N_WHEELS,
    SEG_ORIGIN,
    SEG_SHIFTS,
    TP_BALLAST_C,
    TP_BALLAST_K,
    TP_BALLAST_MASS,
    TP_LENGTH,
    TP_PAD_CH,
    TP_PAD_CR,
    TP_PAD_CV,
    TP_PAD_KH,
    TP_PAD_KR,
    TP_PAD_KV,
    TP_PAD_LEVER,
    TP_SEAT,
    TP_SHEAR_C,
    TP_SHEAR_K,
    TP_SLEEPER_CH,
    TP_SLEEPER_INERTIA,
    TP_SLEEPER_KH,
    TP_SLEEPER_MASS,
    TP_SPACING,
    TP_SUBGRADE_C,
    TP_SUBGRADE_K,
)

# ================================================================================================
# Kernels
# ================================================================================================


@njit
def _fold(vec, rows_offset, folded, model):
    """folded[rows_offset + b6, i] = the modal coordinates of beam b6 of ``vec`` gathered onto
    the S folded coefficients (mode k contributes to coefficient k mod 2 n_bays, mirrored)."""
    sin_ks, _, scale, _, _, beams, fold_index, fold_sign = model
    n_sl = sin_ks.shape[1]
    for b6 in range(6):
        beam = b6 % 3
        c = scale[beam]
        fo = folded[rows_offset + b6]
        for i in range(n_sl):
            fo[i] = 0.0
        off = beams[b6, 0]
        for k in range(beams[b6, 1]):
            i = fold_index[beam, k]
            if i >= 0:
                fo[i] += fold_sign[beam, k] * c * vec[off + k]


@njit
def _fold_state(q, qd, folded, model):
    """:func:`_fold` of q into rows 0-5 and of qd into rows 6-11 in one pass over the modes
    (the same sums in the same order)."""
    sin_ks, _, scale, _, _, beams, fold_index, fold_sign = model
    n_sl = sin_ks.shape[1]
    for b6 in range(6):
        beam = b6 % 3
        c = scale[beam]
        fo = folded[b6]
        fv = folded[6 + b6]
        for i in range(n_sl):
            fo[i] = 0.0
            fv[i] = 0.0
        off = beams[b6, 0]
        for k in range(beams[b6, 1]):
            i = fold_index[beam, k]
            if i >= 0:
                f = fold_sign[beam, k] * c
                fo[i] += f * q[off + k]
                fv[i] += f * qd[off + k]


@njit
def _rail_at_sleepers(vec, rows_offset, rail_at, folded, model):
    """rail_at[rows_offset + b6, j] = displacement field of beam b6 of ``vec`` at sleeper j
    (one vector; :func:`track_derivatives` does q and qd together as a matrix product)."""
    sin_ks = model[0]
    n_sl = sin_ks.shape[1]
    _fold(vec, rows_offset, folded, model)
    for b6 in range(6):
        fo = folded[rows_offset + b6]
        out = rail_at[rows_offset + b6]
        for j in range(n_sl):
            out[j] = 0.0
        for i in range(n_sl):
            fi = fo[i]
            row = sin_ks[i]
            for j in range(n_sl):
                out[j] += row[j] * fi


def new_wheel_sines(n_modes: int) -> np.ndarray:
    """Scratch of :func:`_wheel_sines` for up to ``N_WHEELS`` wheels and ``n_modes`` modes."""
    return np.zeros((N_WHEELS, n_modes))


@njit(inline="always")
def _sine_start(x, length):
    """(2 cos(theta), sin(theta)) with theta = pi x / L; (0, 0) off the segment, so that the
    recurrence gives zeros there."""
    if x > 0.0 and x < length:
        theta = math.pi * x / length
        return 2.0 * math.cos(theta), math.sin(theta)
    return 0.0, 0.0


@njit
def _wheel_sines(wheel_x, length, n_modes, sines):
    """sines[w, k] = sin((k + 1) pi x_w / L), k < n_modes, for every wheel w of ``wheel_x``
    (all 0 for a wheel outside (0, L)).

    Each wheel's recurrence sin((k + 1) t) = 2 cos(t) sin(k t) - sin((k - 1) t) is a chain of
    dependent operations; four wheels' chains run side by side in registers, where one wheel
    after the other would wait on every step. Every chain is the same sequence of operations
    as one wheel's alone, so the values do not change.
    """
    n_w = wheel_x.shape[0]
    w = 0
    while w + 4 <= n_w:
        c0, s0 = _sine_start(wheel_x[w], length)
        c1, s1 = _sine_start(wheel_x[w + 1], length)
        c2, s2 = _sine_start(wheel_x[w + 2], length)
        c3, s3 = _sine_start(wheel_x[w + 3], length)
        p0 = p1 = p2 = p3 = 0.0
        r0, r1, r2, r3 = sines[w], sines[w + 1], sines[w + 2], sines[w + 3]
        for k in range(n_modes):
            r0[k] = s0
            r1[k] = s1
            r2[k] = s2
            r3[k] = s3
            n0 = c0 * s0 - p0
            n1 = c1 * s1 - p1
            n2 = c2 * s2 - p2
            n3 = c3 * s3 - p3
            p0, p1, p2, p3 = s0, s1, s2, s3
            s0, s1, s2, s3 = n0, n1, n2, n3
        w += 4
    while w < n_w:
        c0, s0 = _sine_start(wheel_x[w], length)
        p0 = 0.0
        r0 = sines[w]
        for k in range(n_modes):
            r0[k] = s0
            n0 = c0 * s0 - p0
            p0 = s0
            s0 = n0
        w += 1


@njit(inline="always")
def _wheel_load(loads, wheel_x, length, w, beam, c):
    """c times the ``beam`` component of wheel w's load; 0 off the segment (not applied)."""
    x = wheel_x[w]
    return c * loads[w, beam] if x > 0.0 and x < length else 0.0


@njit
def _load_four_wheels(mf, n, sines, w0, loads, wheel_x, length, beam, c):
    """mf[k] += sines[w, k] p_w for the four wheels w0, w0 + 2, w0 + 4, w0 + 6 of one rail in
    that order (the order of one wheel after the other: identical sums), k < n; a wheel off
    the segment adds 0."""
    p0 = _wheel_load(loads, wheel_x, length, w0, beam, c)
    p1 = _wheel_load(loads, wheel_x, length, w0 + 2, beam, c)
    p2 = _wheel_load(loads, wheel_x, length, w0 + 4, beam, c)
    p3 = _wheel_load(loads, wheel_x, length, w0 + 6, beam, c)
    s0, s1, s2, s3 = sines[w0], sines[w0 + 2], sines[w0 + 4], sines[w0 + 6]
    for k in range(n):
        mf[k] = (((mf[k] + s0[k] * p0) + s1[k] * p1) + s2[k] * p2) + s3[k] * p3


@njit
def track_derivatives(q, qd, loads, wheel_x, out_acc, model, work):
    """Accelerations ``out_acc`` of every track DOF from the state and the 8 wheel loads.

    ``loads[w, RAIL_LOAD_*]`` is the load ON the rail of wheel w (even w left rail, odd right)
    at segment coordinate ``wheel_x[w]`` (m). ``model`` = ``FlexibleTrack.model``, ``work`` =
    ``FlexibleTrack.work``. Returns the number of loaded wheels outside (0, L), whose loads are
    not applied (keep the segment under the vehicle: :func:`follow_vehicle`). No allocation.
    """
    sin_ks, sin_sk, scale, omega2, tp, beams, fold_index, fold_sign = model
    rail_at, rail_force, modal_force, sines, folded, spread = work
    n_sl = sin_ks.shape[1]
    length = tp[TP_LENGTH]
    # --- rail displacement and velocity at every sleeper, 6 beams ------------------------------
    # the folded coefficients of q (rows 0-5) and qd (rows 6-11), then one matrix product with
    # sin(i pi x_j / L) for all twelve (BLAS: a loop in numba does not vectorise it)
    _fold_state(q, qd, folded, model)
    np.dot(folded, sin_ks, rail_at)
    # --- fasteners, sleepers, ballast ----------------------------------------------------------
    kpv, cpv = tp[TP_PAD_KV], tp[TP_PAD_CV]
    kph, cph = tp[TP_PAD_KH], tp[TP_PAD_CH]
    kpr, cpr = tp[TP_PAD_KR], tp[TP_PAD_CR]
    lever, seat = tp[TP_PAD_LEVER], tp[TP_SEAT]
    ms, js = tp[TP_SLEEPER_MASS], tp[TP_SLEEPER_INERTIA]
    ksh, csh = tp[TP_SLEEPER_KH], tp[TP_SLEEPER_CH]
    mb, kb, cb = tp[TP_BALLAST_MASS], tp[TP_BALLAST_K], tp[TP_BALLAST_C]
    kw, cw = tp[TP_SHEAR_K], tp[TP_SHEAR_C]
    kf, cf = tp[TP_SUBGRADE_K], tp[TP_SUBGRADE_C]
    i_zs = beams[5, 0] + beams[5, 1]
    i_ys = i_zs + n_sl
    i_ps = i_ys + n_sl
    i_bl = i_ps + n_sl
    for j in range(n_sl):
        zs, vzs = q[i_zs + j], qd[i_zs + j]
        ys, vys = q[i_ys + j], qd[i_ys + j]
        ps, vps = q[i_ps + j], qd[i_ps + j]
        f_zs = 0.0
        f_ys = -ksh * ys - csh * vys
        m_ps = 0.0
        for side_index in range(2):
            side = 1.0 if side_index == 0 else -1.0
            b0 = 3 * side_index
            v, vv = rail_at[b0 + BEAM_LATERAL, j], rail_at[6 + b0 + BEAM_LATERAL, j]
            w, vw = rail_at[b0 + BEAM_VERTICAL, j], rail_at[6 + b0 + BEAM_VERTICAL, j]
            th, vth = rail_at[b0 + BEAM_TORSION, j], rail_at[6 + b0 + BEAM_TORSION, j]
            seat_z = zs + side * seat * ps
            seat_vz = vzs + side * seat * vps
            # rail pad: forces and moment on the rail (the lateral pad acts `lever` below the
            # torsion axis: its deflection is v + lever theta - Y_s, its moment lever * force)
            fv = -kpv * (w - seat_z) - cpv * (vw - seat_vz)
            fh = -kph * (v + lever * th - ys) - cph * (vv + lever * vth - vys)
            mr = -kpr * (th - ps) - cpr * (vth - vps)
            rail_force[b0 + BEAM_LATERAL, j] = fh
            rail_force[b0 + BEAM_VERTICAL, j] = fv
            rail_force[b0 + BEAM_TORSION, j] = mr + lever * fh
            # sleeper-ballast spring under this seat: fb > 0 compresses it
            ib = i_bl + side_index * n_sl + j
            zb, vzb = q[ib], qd[ib]
            fb = kb * (seat_z - zb) + cb * (seat_vz - vzb)
            # sleeper: the pad's reaction and the ballast spring, at the seat (y = side * seat)
            f_seat = -fv - fb
            f_zs += f_seat
            m_ps += side * seat * f_seat - mr
            f_ys -= fh
            # block: sleeper spring above, subgrade below, shear to the neighbours (at rest
            # beyond the segment's ends)
            fz_b = fb - kf * zb - cf * vzb
            z_prev = q[ib - 1] if j > 0 else 0.0
            v_prev = qd[ib - 1] if j > 0 else 0.0
            z_next = q[ib + 1] if j < n_sl - 1 else 0.0
            v_next = qd[ib + 1] if j < n_sl - 1 else 0.0
            fz_b -= kw * (2.0 * zb - z_prev - z_next) + cw * (2.0 * vzb - v_prev - v_next)
            out_acc[ib] = fz_b / mb
        out_acc[i_zs + j] = f_zs / ms
        out_acc[i_ys + j] = f_ys / ms
        out_acc[i_ps + j] = m_ps / js
    # --- modal forces: fasteners, then wheel loads ---------------------------------------------
    # spread[b6, i] = sum_j f_j sin(i pi x_j / L) (one matrix product), then onto the modes
    np.dot(rail_force, sin_sk, spread)
    for b6 in range(6):
        beam = b6 % 3
        c = scale[beam]
        mf = modal_force[b6]
        fo = spread[b6]
        for k in range(beams[b6, 1]):
            i = fold_index[beam, k]
            mf[k] = fold_sign[beam, k] * c * fo[i] if i >= 0 else 0.0
    outside = 0
    n_w = loads.shape[0]
    for w in range(n_w):
        x = wheel_x[w]
        if not (x > 0.0 and x < length):
            if loads[w, 0] != 0.0 or loads[w, 1] != 0.0 or loads[w, 2] != 0.0:
                outside += 1
    _wheel_sines(wheel_x, length, sines.shape[1], sines)
    if n_w == N_WHEELS:
        # the four wheels of a rail at once: per mode, the same sum in the same wheel order
        for side_index in range(2):
            for beam in range(N_BEAMS):
                b6 = 3 * side_index + beam
                _load_four_wheels(modal_force[b6], beams[b6, 1], sines, side_index, loads,
                                  wheel_x, length, beam, scale[beam])  # fmt: skip
    else:
        for w in range(n_w):
            b0 = 3 * (w % 2)
            x = wheel_x[w]
            if not (x > 0.0 and x < length):
                continue
            sw = sines[w]
            for beam in range(N_BEAMS):
                p = scale[beam] * loads[w, beam]  # RAIL_LOAD_* and BEAM_* share their order
                mf = modal_force[b0 + beam]
                for k in range(beams[b0 + beam, 1]):
                    mf[k] += sw[k] * p
    for b6 in range(6):
        off = beams[b6, 0]
        om = omega2[b6 % 3]
        mf = modal_force[b6]
        for k in range(beams[b6, 1]):
            out_acc[off + k] = mf[k] - om[k] * q[off + k]
    return outside


@njit
def rail_motion_at(q, qd, side, x, out, model):
    """Rail motion at segment coordinate x (m) of one rail (side +1 left, -1 right).

    Track frame: ``out[CL.RS_LATERAL]`` (m, +Y), ``out[CL.RS_VERTICAL]`` (m, +Z) of the torsion
    axis, ``out[CL.RS_ROLL]`` (rad, about +X) and their rates ``CL.RS_*_RATE``: the contact's
    rail-state slots, irregularity not included. Zero outside (0, L).
    """
    scale, tp, beams = model[2], model[4], model[5]
    length = tp[TP_LENGTH]
    for i in range(CL.RS_STATE_SIZE):
        out[i] = 0.0
    if not (x > 0.0 and x < length):
        return
    b0 = 0 if side > 0.0 else 3
    theta = math.pi * x / length
    c2 = 2.0 * math.cos(theta)
    o_l, n_l = beams[b0 + BEAM_LATERAL, 0], beams[b0 + BEAM_LATERAL, 1]
    o_v, n_v = beams[b0 + BEAM_VERTICAL, 0], beams[b0 + BEAM_VERTICAL, 1]
    o_t, n_t = beams[b0 + BEAM_TORSION, 0], beams[b0 + BEAM_TORSION, 1]
    s_prev = 0.0
    s_k = math.sin(theta)
    y = z = r = vy = vz = vr = 0.0
    for k in range(max(n_l, n_v, n_t)):  # one recurrence sin((k + 1) theta) for the 3 beams
        if k < n_l:
            y += s_k * q[o_l + k]
            vy += s_k * qd[o_l + k]
        if k < n_v:
            z += s_k * q[o_v + k]
            vz += s_k * qd[o_v + k]
        if k < n_t:
            r += s_k * q[o_t + k]
            vr += s_k * qd[o_t + k]
        s_next = c2 * s_k - s_prev
        s_prev = s_k
        s_k = s_next
    out[CL.RS_LATERAL] = scale[BEAM_LATERAL] * y
    out[CL.RS_VERTICAL] = scale[BEAM_VERTICAL] * z
    out[CL.RS_ROLL] = scale[BEAM_TORSION] * r
    out[CL.RS_LATERAL_RATE] = scale[BEAM_LATERAL] * vy
    out[CL.RS_VERTICAL_RATE] = scale[BEAM_VERTICAL] * vz
    out[CL.RS_ROLL_RATE] = scale[BEAM_TORSION] * vr


@njit
def rail_slope_at(q, side, x, out, model):
    """Slopes d/dx of the rail's lateral and vertical displacement (m/m) and roll (rad/m) at
    segment coordinate x, ``out[BEAM_*]``: a wheel moving at V sees the rail under it move at
    ``rate + V * slope``. Zero outside (0, L)."""
    scale, tp, beams = model[2], model[4], model[5]
    length = tp[TP_LENGTH]
    for i in range(N_BEAMS):
        out[i] = 0.0
    if not (x > 0.0 and x < length):
        return
    b0 = 0 if side > 0.0 else 3
    theta = math.pi * x / length
    c2 = 2.0 * math.cos(theta)
    for beam in range(N_BEAMS):
        off = beams[b0 + beam, 0]
        c_prev = 1.0  # cos(k theta) by recurrence, k = 0, 1, ...
        c_k = math.cos(theta)
        d = 0.0
        for k in range(beams[b0 + beam, 1]):
            d += (k + 1) * c_k * q[off + k]
            c_next = c2 * c_k - c_prev
            c_prev = c_k
            c_k = c_next
        out[beam] = scale[beam] * d * math.pi / length


@njit
def _beam_at_four_wheels(q, qd, off, n, sines, w0, out, slot, rate_slot, c):
    """``out[w, slot]`` = c sum_k sines[w, k] q[off + k] and ``out[w, rate_slot]`` the same of
    qd, for the four wheels w0, w0 + 2, w0 + 4, w0 + 6 (one rail): eight independent running
    sums side by side, each summed in the order of :func:`rail_motion_at` (identical values),
    which one wheel's two sums alone would leave waiting on the adder's latency."""
    s0, s1, s2, s3 = sines[w0], sines[w0 + 2], sines[w0 + 4], sines[w0 + 6]
    a0 = a1 = a2 = a3 = 0.0
    v0 = v1 = v2 = v3 = 0.0
    for k in range(n):
        x = q[off + k]
        v = qd[off + k]
        a0 += s0[k] * x
        a1 += s1[k] * x
        a2 += s2[k] * x
        a3 += s3[k] * x
        v0 += s0[k] * v
        v1 += s1[k] * v
        v2 += s2[k] * v
        v3 += s3[k] * v
    out[w0, slot] = c * a0
    out[w0 + 2, slot] = c * a1
    out[w0 + 4, slot] = c * a2
    out[w0 + 6, slot] = c * a3
    out[w0, rate_slot] = c * v0
    out[w0 + 2, rate_slot] = c * v1
    out[w0 + 4, rate_slot] = c * v2
    out[w0 + 6, rate_slot] = c * v3


@njit
def rail_motion_at_wheels(q, qd, wheel_x, out, model, work):
    """:func:`rail_motion_at` for the 8 wheels: ``out[w, CL.RS_*]`` (even w left, odd right).

    The same sums as :func:`rail_motion_at` in the same order (identical values), with the
    sines of all wheels from one interleaved recurrence (:func:`_wheel_sines`, in ``work``) and
    the four wheels on a rail summed side by side. Any other number of wheels: one at a time.
    """
    scale, tp, beams = model[2], model[4], model[5]
    length = tp[TP_LENGTH]
    n_w = wheel_x.shape[0]
    if n_w != N_WHEELS:
        for w in range(n_w):
            side = 1.0 if w % 2 == 0 else -1.0
            rail_motion_at(q, qd, side, wheel_x[w], out[w], model)
        return
    sines = work[3]
    _wheel_sines(wheel_x, length, sines.shape[1], sines)  # zero sines outside (0, L)
    slots = ((CL.RS_LATERAL, CL.RS_LATERAL_RATE), (CL.RS_VERTICAL, CL.RS_VERTICAL_RATE),
             (CL.RS_ROLL, CL.RS_ROLL_RATE))  # BEAM_* order  # fmt: skip
    for side_index in range(2):
        b0 = 3 * side_index
        for beam in range(N_BEAMS):
            slot, rate_slot = slots[beam]
            _beam_at_four_wheels(q, qd, beams[b0 + beam, 0], beams[b0 + beam, 1], sines,
                                 side_index, out, slot, rate_slot, scale[beam])  # fmt: skip
    for w in range(n_w):  # exactly zero off the segment, as rail_motion_at
        x = wheel_x[w]
        if not (x > 0.0 and x < length):
            for i in range(CL.RS_STATE_SIZE):
                out[w, i] = 0.0


@njit
def track_energy(q, qd, model, work):
    """(kinetic, potential) energy of the track (J), counted from the static equilibrium."""
    sin_ks, omega2, tp, beams = model[0], model[3], model[4], model[5]
    rail_at = work[0]
    n_sl = sin_ks.shape[1]
    kinetic = 0.0
    potential = 0.0
    for b6 in range(6):
        off = beams[b6, 0]
        om = omega2[b6 % 3]
        for k in range(beams[b6, 1]):
            kinetic += 0.5 * qd[off + k] ** 2
            potential += 0.5 * om[k] * q[off + k] ** 2
    _rail_at_sleepers(q, 0, rail_at, work[4], model)
    kpv, kph, kpr = tp[TP_PAD_KV], tp[TP_PAD_KH], tp[TP_PAD_KR]
    lever, seat = tp[TP_PAD_LEVER], tp[TP_SEAT]
    ms, js, ksh = tp[TP_SLEEPER_MASS], tp[TP_SLEEPER_INERTIA], tp[TP_SLEEPER_KH]
    mb, kb, kw, kf = tp[TP_BALLAST_MASS], tp[TP_BALLAST_K], tp[TP_SHEAR_K], tp[TP_SUBGRADE_K]
    i_zs = beams[5, 0] + beams[5, 1]
    i_ys = i_zs + n_sl
    i_ps = i_ys + n_sl
    i_bl = i_ps + n_sl
    for j in range(n_sl):
        zs, ys, ps = q[i_zs + j], q[i_ys + j], q[i_ps + j]
        kinetic += 0.5 * ms * (qd[i_zs + j] ** 2 + qd[i_ys + j] ** 2) + 0.5 * js * qd[i_ps + j] ** 2
        potential += 0.5 * ksh * ys * ys
        for side_index in range(2):
            side = 1.0 if side_index == 0 else -1.0
            b0 = 3 * side_index
            v = rail_at[b0 + BEAM_LATERAL, j]
            w = rail_at[b0 + BEAM_VERTICAL, j]
            th = rail_at[b0 + BEAM_TORSION, j]
            seat_z = zs + side * seat * ps
            ib = i_bl + side_index * n_sl + j
            zb = q[ib]
            potential += 0.5 * kpv * (w - seat_z) ** 2 + 0.5 * kph * (v + lever * th - ys) ** 2
            potential += 0.5 * kpr * (th - ps) ** 2 + 0.5 * kb * (seat_z - zb) ** 2
            potential += 0.5 * kf * zb * zb
            z_prev = q[ib - 1] if j > 0 else 0.0
            potential += 0.5 * kw * (zb - z_prev) ** 2
            if j == n_sl - 1:
                potential += 0.5 * kw * zb * zb
            kinetic += 0.5 * mb * qd[ib] ** 2
    return kinetic, potential


_EXPONENT_MASK = np.int64(0x7FF0000000000000)


@njit
def first_non_finite(q, qd):
    """Index of the first k with q[k] or qd[k] not finite (NaN or inf), -1 if there is none.

    Checked every step on the whole track state, so the common case is a branch-free pass
    that vectorises: the count of entries whose exponent bits are all ones (exactly the NaNs
    and infinities), a quarter of the time of an early-exit loop; the search for the first
    one only when there is one."""
    bits_q = q.view(np.int64)
    bits_qd = qd.view(np.int64)
    count = np.int64(0)
    for k in range(q.shape[0]):
        count += np.int64((bits_q[k] & _EXPONENT_MASK) == _EXPONENT_MASK)
        count += np.int64((bits_qd[k] & _EXPONENT_MASK) == _EXPONENT_MASK)
    if count == 0:
        return -1
    for k in range(q.shape[0]):
        if not (math.isfinite(q[k]) and math.isfinite(qd[k])):
            return k
    return -1


@njit
def zhai_step(dt, first, q, qd, acc, acc_prev):
    """One step of Zhai's explicit method on flat arrays, in place (psi = phi = 0.5; 0 if first).

    ``acc`` holds A_n (from the current q, qd), ``acc_prev`` A_{n-1}; on return q, qd are at
    n+1 and ``acc_prev`` holds A_n.
    """
    psi = 0.0 if first else 0.5
    phi = 0.0 if first else 0.5
    h2 = dt * dt
    for i in range(q.shape[0]):
        a_n = acc[i]
        a_p = acc_prev[i]
        q[i] += qd[i] * dt + ((0.5 + psi) * a_n - psi * a_p) * h2
        qd[i] += ((1.0 + phi) * a_n - phi * a_p) * dt
        acc_prev[i] = a_n


@njit
def _shift_rail(vec, matrix, tmp, beams):
    # vec <- P vec per beam, with P the leading (n, n) block; tmp[k] = sum_l matrix[l, k] vec[l]
    for b6 in range(6):
        off = beams[b6, 0]
        n = beams[b6, 1]
        for k in range(n):
            tmp[k] = 0.0
        for ll in range(n):
            v = vec[off + ll]
            row = matrix[ll]
            for k in range(n):
                tmp[k] += row[k] * v
        for k in range(n):
            vec[off + k] = tmp[k]


@njit
def _shift_blocks(vec, base, n_sl, forward):
    for block in range(5):
        off = base + block * n_sl
        if forward:
            for j in range(n_sl - 1):
                vec[off + j] = vec[off + j + 1]
            vec[off + n_sl - 1] = 0.0
        else:
            for j in range(n_sl - 1, 0, -1):
                vec[off + j] = vec[off + j - 1]
            vec[off] = 0.0


@njit
def shift_segment(forward, q, qd, acc_prev, segment, model, shift_model, work):
    """Move the segment one sleeper spacing forward (True) or back, re-projecting the state.

    q, qd and the integrator's ``acc_prev`` all get the same linear map: sleeper and ballast
    states by index (the new support enters at rest), rail modes by the least-squares
    projection ``P`` of the shifted displacement field (the newly covered rail at rest).
    """
    sin_ks, tp, beams = model[0], model[4], model[5]
    n_sl = sin_ks.shape[1]
    base = beams[5, 0] + beams[5, 1]
    # _shift_rail applies matrix^T: pass P^T (= the backward matrix) to apply P forward
    matrix = shift_model[1] if forward else shift_model[0]
    tmp = work[3][0]  # a row of the wheel-sines scratch (max_modes long), free here
    for vec in (q, qd, acc_prev):
        _shift_rail(vec, matrix, tmp, beams)
        _shift_blocks(vec, base, n_sl, forward)
    if forward:
        segment[SEG_ORIGIN] += tp[TP_SPACING]
        segment[SEG_SHIFTS] += 1.0
    else:
        segment[SEG_ORIGIN] -= tp[TP_SPACING]
        segment[SEG_SHIFTS] -= 1.0


@njit
def follow_vehicle(centre_s, q, qd, acc_prev, segment, model, shift_model, work):
    """Keep the segment centre within one sleeper spacing of the vehicle centre (track
    coordinate ``centre_s``, m). Call after the integrator's update, before the next
    derivatives. Returns the number of shifts made (signed)."""
    tp = model[4]
    half = 0.5 * tp[TP_LENGTH]
    a = tp[TP_SPACING]
    n = 0
    while centre_s - segment[SEG_ORIGIN] - half > a:
        shift_segment(True, q, qd, acc_prev, segment, model, shift_model, work)
        n += 1
    while centre_s - segment[SEG_ORIGIN] - half < -a:
        shift_segment(False, q, qd, acc_prev, segment, model, shift_model, work)
        n -= 1
    return n


@njit
def advance_track(n_steps, dt, step_counter, q, qd, acc, acc_prev, loads, wheel_s0, speed,
                  segment, move, model, shift_model, work, wheel_x, rec_every, rec_rail,
                  rec_start):  # fmt: skip
    """Advance the track alone ``n_steps`` steps under constant loads moving at ``speed``.

    Wheel w is at track coordinate ``wheel_s0[w] + speed t`` (t from step 0), i.e. at segment
    coordinate ``wheel_x[w]`` (written here). With ``move`` the segment follows the mean of the
    wheel positions (:func:`follow_vehicle`). Every ``rec_every`` steps the rail motion under
    each wheel goes to ``rec_rail[r, w, CL.RS_*]`` from row ``rec_start``. Returns the records
    written; ``step_counter`` is the number of steps taken before (0 = first step).
    """
    n_w = wheel_s0.shape[0]
    written = 0
    for n in range(n_steps):
        step = step_counter + n
        t = step * dt
        centre = 0.0
        for w in range(n_w):
            s_w = wheel_s0[w] + speed * t
            centre += s_w
            wheel_x[w] = s_w - segment[SEG_ORIGIN]
        centre /= n_w
        track_derivatives(q, qd, loads, wheel_x, acc, model, work)
        if rec_every > 0 and step % rec_every == 0:
            r = rec_start + written
            if r < rec_rail.shape[0]:
                rail_motion_at_wheels(q, qd, wheel_x, rec_rail[r], model, work)
                written += 1
        zhai_step(dt, step == 0, q, qd, acc, acc_prev)
        if move:
            follow_vehicle(centre + speed * dt, q, qd, acc_prev, segment, model, shift_model,
                           work)  # fmt: skip
    return written
