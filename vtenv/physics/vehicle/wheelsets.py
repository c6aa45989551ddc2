"""One wheelset on its rails: both wheels' contact, the loads on the wheelset and on the rails.

Shared by every vehicle model (the passenger car's ``vehicle_forces_core`` and any other body
layout): a wheelset is a body whose five coordinates follow the layout's per-body order
(lateral, vertical, roll, spin perturbation as PITCH, yaw) starting at index ``i`` of ``q``.
For each wheel the rail's state is the irregularity (position and rate V * d/ds) plus the
rails' own motion under that wheel (flexible or lumped track; zero on rigid track); the wheel's
contact (contact/wheel.py, eqs 1-14 of Chen, Zhai & Zuo) gives the load on the wheelset, and its
reaction goes onto the rail (action and reaction, with the moment about the rail's torsion axis).
"""

from __future__ import annotations

import math

from vtenv._jit import njit
from vtenv.physics.contact import layout as CL
from vtenv.physics.contact.wheel import wheel_contact_trig
from vtenv.physics.track import irregularity as IR
from vtenv.physics.track.flexible import (  # the tracks' convention for loads on a rail
    RAIL_LOAD_LATERAL,
    RAIL_LOAD_MOMENT,
    RAIL_LOAD_VERTICAL,
)
from vtenv.physics.vehicle import layout as V

# --- per-wheel outputs (``wheel_out[w, WO_*]``), w in layout.WHEEL_NAMES order ---------------
WO_LATERAL_FORCE = 0  # N, rail on wheel, track frame Y (+ left)
WO_VERTICAL_FORCE = 1  # N, rail on wheel, track frame Z
WO_LONGITUDINAL_FORCE = 2  # N
WO_NORMAL_FORCE = 3  # N, sum over patches
WO_CONTACT_ANGLE = 4  # rad, of the most loaded patch (side-local)
WO_PATCHES = 5  # number of patches in contact (0 to MAX_PATCHES)
WO_FLANGE_FORCE = 6  # N, normal force of the patches on the flange (FLANGE_ZONE), summed
WO_COLUMNS = 7


@njit(_nrt=False)
def wheelset_contact(
    q,
    qd,
    i,
    first_wheel,
    s_w,
    speed,
    curvature,
    cant_rate,
    irregularity_s0,
    irregularity_ds,
    irregularity,
    wheel,
    wheel_meta,
    rail,
    rail_meta,
    contact_params,
    kalker_log_ratio,
    kalker_nu,
    kalker_values,
    kalker_slopes,
    rail_motion,
    force,
    wheel_out,
    rail_loads,
    creep_state,
    relax,
    work_ws,
    work_rail,
    work_patch,
    work_load,
    work_irr,
    scan,
):
    """Add both wheels' contact loads to ``force[i + ...]`` of the wheelset at index ``i``.

    ``first_wheel`` is the row of its left wheel in the per-wheel arrays (``rail_motion``,
    ``wheel_out``, ``rail_loads``, ``creep_state``; the right wheel follows); ``s_w`` its track
    position; ``curvature`` (1/m) and ``cant_rate`` (rad/m) the design at ``s_w`` (track frame
    rates enter the creepages). Writes the two wheels' ``wheel_out`` rows (WO_*) and
    ``rail_loads`` rows (lateral, vertical N; moment about the torsion axis N m). Allocates
    nothing (``_nrt=False``, as the vehicle kernels that call it).
    """
    ws = work_ws
    ws[CL.WS_LATERAL] = q[i + V.LATERAL]
    ws[CL.WS_VERTICAL] = q[i + V.VERTICAL]
    ws[CL.WS_ROLL] = q[i + V.ROLL]
    ws[CL.WS_YAW] = q[i + V.YAW]
    ws[CL.WS_LATERAL_RATE] = qd[i + V.LATERAL]
    ws[CL.WS_VERTICAL_RATE] = qd[i + V.VERTICAL]
    ws[CL.WS_ROLL_RATE] = qd[i + V.ROLL] + speed * cant_rate
    ws[CL.WS_YAW_RATE] = qd[i + V.YAW] + speed * curvature
    ws[CL.WS_SPIN_RATE] = qd[i + V.PITCH]
    ws[CL.WS_FORWARD_RATE] = -speed * curvature * q[i + V.LATERAL]
    # cos and sin of the wheelset's roll and yaw, once for both of its wheels
    cos_roll = math.cos(q[i + V.ROLL])
    sin_roll = math.sin(q[i + V.ROLL])
    cos_yaw = math.cos(q[i + V.YAW])
    sin_yaw = math.sin(q[i + V.YAW])
    irr = IR.irregularity_at(s_w, irregularity_s0, irregularity_ds, irregularity, work_irr)
    for side_index in range(2):
        side = 1.0 if side_index == 0 else -1.0
        rs = work_rail
        wheel_index = first_wheel + side_index
        own = rail_motion[wheel_index]
        row_z = IR.IRR_VERTICAL_LEFT if side_index == 0 else IR.IRR_VERTICAL_RIGHT
        row_y = IR.IRR_LATERAL_LEFT if side_index == 0 else IR.IRR_LATERAL_RIGHT
        rs[CL.RS_VERTICAL] = irr[row_z] + own[CL.RS_VERTICAL]
        rs[CL.RS_LATERAL] = irr[row_y] + own[CL.RS_LATERAL]
        rs[CL.RS_ROLL] = own[CL.RS_ROLL]
        rs[CL.RS_VERTICAL_RATE] = speed * irr[IR.IRR_COMPONENTS + row_z] + own[CL.RS_VERTICAL_RATE]
        rs[CL.RS_LATERAL_RATE] = speed * irr[IR.IRR_COMPONENTS + row_y] + own[CL.RS_LATERAL_RATE]
        rs[CL.RS_ROLL_RATE] = own[CL.RS_ROLL_RATE]
        n_contact = wheel_contact_trig(
            side, speed, ws, rs, cos_roll, sin_roll, cos_yaw, sin_yaw, wheel, wheel_meta,
            rail, rail_meta, contact_params, kalker_log_ratio, kalker_nu, kalker_values,
            kalker_slopes, work_patch, work_load, scan, creep_state[wheel_index], relax,
        )  # fmt: skip
        load = work_load
        force[i + V.LATERAL] += load[CL.LOAD_FY]
        force[i + V.VERTICAL] += load[CL.LOAD_FZ]
        force[i + V.ROLL] += load[CL.LOAD_MX]
        force[i + V.PITCH] += load[CL.LOAD_MY]
        force[i + V.YAW] += load[CL.LOAD_MZ]
        out = wheel_out[wheel_index]
        out[WO_LATERAL_FORCE] = load[CL.LOAD_FY]
        out[WO_VERTICAL_FORCE] = load[CL.LOAD_FZ]
        out[WO_LONGITUDINAL_FORCE] = load[CL.LOAD_FX]
        n_total = 0.0
        n_flange = 0.0
        k_main = 0
        for k in range(CL.MAX_PATCHES):
            n_k = work_patch[k, CL.NORMAL_FORCE]
            n_total += n_k
            if work_patch[k, CL.FLANGE_ZONE] > 0.5:
                n_flange += n_k
            if n_k > work_patch[k_main, CL.NORMAL_FORCE]:
                k_main = k
        out[WO_NORMAL_FORCE] = n_total
        out[WO_CONTACT_ANGLE] = work_patch[k_main, CL.CONTACT_ANGLE]
        out[WO_PATCHES] = n_contact
        out[WO_FLANGE_FORCE] = n_flange
        # Reaction on the rail: minus the patch forces; moment about the torsion axis.
        moment = 0.0
        for k in range(CL.MAX_PATCHES):
            p = work_patch[k]
            moment -= p[CL.RAIL_ARM_Y] * p[CL.FORCE_Z] - p[CL.RAIL_ARM_Z] * p[CL.FORCE_Y]
        rail_loads[wheel_index, RAIL_LOAD_LATERAL] = -load[CL.LOAD_FY]
        rail_loads[wheel_index, RAIL_LOAD_VERTICAL] = -load[CL.LOAD_FZ]
        rail_loads[wheel_index, RAIL_LOAD_MOMENT] = moment
