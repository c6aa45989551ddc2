"""One wheel's complete contact: geometry, normal force, creepages, creep forces, resultants.

The vehicle model calls :func:`wheel_contact_trig` for each wheel at each step (it allocates
nothing); :func:`wheel_contact` is the entry for any other caller.
For each patch (a penetrating minimum of the vertical gap along the trace line, geometry.py):

1. compression: the vertical interpenetration -gap (eq 2, the reference gap dZ_0 already
   removed) projected onto the contact normal (eqs 3, 4) gives the normal approach;
2. normal force and ellipse: Hertz from the local curvatures, or the paper's G law (eq 1),
   times the patch's FORCE_SHARE when it shares its region of penetration (geometry.py);
3. creepages from the full relative velocities (eqs 5-14, creepage.py);
4. creep forces: Kalker linear + saturation or FASTSIM (creep.py), never above mu N, relaxed
   towards their steady value when the caller keeps a creep state (see :func:`_relaxed_creep`);
5. the patch force N e3 + Fx e1 + Fy e2 in the track frame, and its moment about the wheelset
   centre (plus the spin moment about e3) summed into the wheel's load on the wheelset.

A separated patch (gap >= 0) contributes exactly zero: the wheel may lift off.

The geometry lists the patches in lateral order; the creep state (the relaxing creep forces) is
kept per slot, and each patch in contact takes the slot that was nearest to it on the wheel at
the last call (within MATCH_DISTANCE), so a patch keeps its creep force while it moves and a new
patch starts from none, whatever else appears or vanishes on the wheel.
"""

from __future__ import annotations

import math

import numpy as np

from vtenv._jit import njit
from vtenv.physics.contact import layout as L
from vtenv.physics.contact.creep import (
    CREEP_FASTSIM,
    CREEP_KALKER_LINEAR,
    CREEP_KALKER_SHE,
    fastsim_forces,
    kalker_linear_forces,
    kalker_stiffnesses,
    she_saturation,
)
from vtenv.physics.contact.creepage import contact_creepages_in_frame
from vtenv.physics.contact.geometry import SCAN_WORK_SIZE, wheel_rail_geometry_trig
from vtenv.physics.contact.kalker import kalker_coefficients
from vtenv.physics.contact.normal import normal_contact_kernel


# FASTSIM allocates its grid, so it runs in a function explicitly compiled with NRT (numba would
# otherwise pass on the vehicle kernel's _nrt=False); it takes scalars only, so calling it costs
# no reference counting.
@njit(_nrt=True)
def _fastsim(xi_x, xi_y, xi_sp, a, b, normal_force, mu, shear_modulus, c11, c22, c23, nx, ny):
    return fastsim_forces(
        xi_x, xi_y, xi_sp, a, b, normal_force, mu, shear_modulus, c11, c22, c23, nx, ny
    )


@njit(inline="always")
def _creep_forces(model_code, xi_x, xi_y, xi_sp, a, b, normal_force, mu, shear_modulus, poisson,
                  kalker_log_ratio, kalker_nu, kalker_values, kalker_slopes, nx, ny):  # fmt: skip
    """:func:`~vtenv.physics.contact.creep.creep_force_kernel` (the same calls, so the same
    values) for callers compiled without NRT: FASTSIM through :func:`_fastsim`. Keep in step.
    Returns (fx, fy, mz, f22), f22 = G a b c22 the lateral creep stiffness (N) for the
    relaxation (0 when there is no creep force)."""
    if not (normal_force > 0.0 and a * b > 0.0 and mu > 0.0):
        return 0.0, 0.0, 0.0, 0.0
    c11, c22, c23, c33 = kalker_coefficients(
        a, b, poisson, kalker_log_ratio, kalker_nu, kalker_values, kalker_slopes
    )
    if model_code == CREEP_FASTSIM:
        f22 = shear_modulus * a * b * c22
        fx, fy, mz = _fastsim(
            xi_x, xi_y, xi_sp, a, b, normal_force, mu, shear_modulus, c11, c22, c23, nx, ny
        )
        return fx, fy, mz, f22
    f11, f22, f23, f33 = kalker_stiffnesses(a, b, shear_modulus, c11, c22, c23, c33)
    fx, fy, mz = kalker_linear_forces(xi_x, xi_y, xi_sp, f11, f22, f23, f33)
    if model_code == CREEP_KALKER_SHE:
        fx, fy, mz = she_saturation(fx, fy, mz, mu * normal_force)
        return fx, fy, mz, f22
    if model_code == CREEP_KALKER_LINEAR:
        return fx, fy, mz, f22
    raise ValueError("creep_force_kernel: unknown model_code")


@njit
def wheel_contact(
    side,
    speed,
    wheelset_state,
    rail_state,
    wheel,
    wheel_meta,
    rail,
    rail_meta,
    contact_params,
    kalker_log_ratio,
    kalker_nu,
    kalker_values,
    kalker_slopes,
    patch,
    load,
    scan_work=None,
    creep_state=None,
    relax=None,
):
    """Contact of one wheel (``side`` +1 left, -1 right) at forward speed ``speed`` (m/s).

    ``wheelset_state`` (WS_*), ``rail_state`` (RS_*) and ``contact_params`` (CP_*) are float
    arrays named in :mod:`~vtenv.physics.contact.layout`; ``wheel``/``rail`` and their metas come
    from a :class:`~vtenv.physics.contact.pair.WheelRailPair`; the kalker arrays from
    ``vtenv.physics.contact.kalker.KALKER_TABLE``. Writes ``patch`` (MAX_PATCHES, PATCH_SIZE) and
    ``load`` (LOAD_SIZE: force and moment on the wheelset about its centre, track frame).
    ``scan_work``, optional: a float array of at least
    ``vtenv.physics.contact.geometry.SCAN_WORK_SIZE`` for the trace-line scan (omitted: one is
    allocated per call). ``creep_state`` (MAX_PATCHES, CREEP_STATE_SIZE) and ``relax``
    (RELAX_SIZE), optional: the creep relaxation of :func:`_relaxed_creep` (omitted: steady
    creep). Returns the number of patches in contact (0 to MAX_PATCHES).
    """
    roll = wheelset_state[L.WS_ROLL]
    yaw = wheelset_state[L.WS_YAW]
    cos_roll = math.cos(roll)
    sin_roll = math.sin(roll)
    cos_yaw = math.cos(yaw)
    sin_yaw = math.sin(yaw)
    work = scan_work if scan_work is not None else np.empty(SCAN_WORK_SIZE)
    state = (
        creep_state if creep_state is not None else np.zeros((L.MAX_PATCHES, L.CREEP_STATE_SIZE))
    )
    steps = relax if relax is not None else np.zeros(L.RELAX_SIZE)
    return wheel_contact_trig(
        side, speed, wheelset_state, rail_state, cos_roll, sin_roll, cos_yaw, sin_yaw, wheel,
        wheel_meta, rail, rail_meta, contact_params, kalker_log_ratio, kalker_nu, kalker_values,
        kalker_slopes, patch, load, work, state, steps,
    )  # fmt: skip


#: m: a patch in contact takes over the creep state of a slot whose patch was at most this far
#: from it along the wheel profile at the last call (the nearest first). Separate patches of a
#: wheel are centimetres apart; one patch moves by well under a millimetre per step except where
#: the contact point runs fast over a conformal stretch (a few millimetres at most).
MATCH_DISTANCE = 5.0e-3


@njit(inline="always")
def _in_contact(patch, row):
    """Whether patch ``row`` holds a minimum the search found below the rail."""
    return patch[row, L.IN_SEARCH] > 0.5 and patch[row, L.GAP] < 0.0


@njit(inline="always")
def _slots_of_patches(patch, creep_state):
    """Slot of ``creep_state`` for each patch row in contact (bit-packed, 8 bits a row; rows out
    of contact get none): nearest active slot within MATCH_DISTANCE first, then a free slot."""
    mapping = 0
    rows_done = 0
    slots_taken = 0
    for _ in range(L.MAX_PATCHES):
        best_distance = MATCH_DISTANCE
        best_row = -1
        best_slot = -1
        for r in range(L.MAX_PATCHES):
            if rows_done & (1 << r) or not _in_contact(patch, r):
                continue
            for s in range(L.MAX_PATCHES):
                if slots_taken & (1 << s) or creep_state[s, L.CREEP_STATE_ACTIVE] < 0.5:
                    continue
                distance = abs(
                    patch[r, L.WHEEL_LATERAL] - creep_state[s, L.CREEP_STATE_WHEEL_LATERAL]
                )
                if distance < best_distance:
                    best_distance = distance
                    best_row = r
                    best_slot = s
        if best_row < 0:
            break
        rows_done |= 1 << best_row
        slots_taken |= 1 << best_slot
        mapping |= best_slot << (8 * best_row)
    for r in range(L.MAX_PATCHES):
        if rows_done & (1 << r) or not _in_contact(patch, r):
            continue
        slot = -1
        for s in range(L.MAX_PATCHES):  # a slot that followed nothing, else any left
            if not slots_taken & (1 << s) and creep_state[s, L.CREEP_STATE_ACTIVE] < 0.5:
                slot = s
                break
        if slot < 0:
            for s in range(L.MAX_PATCHES):
                if not slots_taken & (1 << s):
                    slot = s
                    break
        rows_done |= 1 << r
        slots_taken |= 1 << slot
        mapping |= slot << (8 * r)
    return mapping, rows_done


#: Safety factor of the numerical floor of the relaxation time (see :func:`_relaxed_creep`):
#: the creep force's lag spring then has omega dt <= 1 / sqrt(2) on the lightest mass it acts on.
RELAXATION_STABILITY = 2.0


@njit(inline="always")
def _relaxed_creep(fx, fy, mz, f22, previous, a, normal_force, e2y, e2z, arm_y, arm_z, speed,
                   contact_params, relax):  # fmt: skip
    """The creep forces relaxed towards their steady value (fx, fy, mz) over one step.

    Kalker's steady creep forces hold once the contact has rolled over a relaxation length of
    the order of the semi-axis a (Knothe & Gross-Thebing, Vehicle Syst. Dyn. 15, 1986); at a
    change of creepage the forces follow with the lag tau dF/dt + F = F_steady, tau = l a / V
    (l = CP_RELAXATION_LENGTH). Integrated exactly over the step for a constant F_steady:
    F_n = F_steady + (F_{n-1} - F_steady) exp(-dt / tau).

    Why it matters here: the lateral creep force is a damper f22 / V between the wheel and the
    rail head, and on the flexible and lumped tracks the head is light (a few kg of modal
    mass): an explicit step with the steady force is unstable once f22 dt / (V m) > 2, as it is
    at every speed on the modal rail. With the lag, the damper is in series with a spring
    f22 / (V tau), and the step is stable when that spring's omega dt stays below 1: tau gets a
    floor sigma dt^2 beta f22 / V (beta the wheel's and the rail head's instantaneous mobility
    along e2, bounds from the track model; sigma = RELAXATION_STABILITY). On rigid track the
    floor is nanoseconds; on the modal rail about 1 ms at 300 km/h (documented in the README).
    The relaxed force never exceeds mu N (a patch unloading fast keeps its friction limit).
    """
    dt = relax[L.RELAX_DT]
    # instantaneous mobility along e2: rail head translation, its roll about the torsion axis
    # (the head moves by -roll * arm_z laterally and roll * arm_y vertically), the wheelset
    lever = e2y * arm_z - e2z * arm_y
    mobility = (relax[L.RELAX_RAIL_LATERAL] * e2y * e2y
                + relax[L.RELAX_RAIL_VERTICAL] * e2z * e2z
                + relax[L.RELAX_RAIL_ROLL] * lever * lever + relax[L.RELAX_WHEEL])  # fmt: skip
    tau = (contact_params[L.CP_RELAXATION_LENGTH] * a
           + RELAXATION_STABILITY * dt * dt * mobility * f22) / speed  # fmt: skip
    decay = math.exp(-dt / tau)
    fx = fx + (previous[L.CREEP_STATE_FX] - fx) * decay
    fy = fy + (previous[L.CREEP_STATE_FY] - fy) * decay
    mz = mz + (previous[L.CREEP_STATE_MZ] - mz) * decay
    limit = contact_params[L.CP_FRICTION] * normal_force
    magnitude = math.sqrt(fx * fx + fy * fy)
    if magnitude > limit:
        scale = limit / magnitude
        fx *= scale
        fy *= scale
        mz *= scale
    return fx, fy, mz


@njit(_nrt=False)
def wheel_contact_trig(
    side,
    speed,
    wheelset_state,
    rail_state,
    cos_roll,
    sin_roll,
    cos_yaw,
    sin_yaw,
    wheel,
    wheel_meta,
    rail,
    rail_meta,
    contact_params,
    kalker_log_ratio,
    kalker_nu,
    kalker_values,
    kalker_slopes,
    patch,
    load,
    scan_work,
    creep_state,
    relax,
):
    """:func:`wheel_contact` given cos and sin of the wheelset's roll and yaw (track frame), so
    that both wheels of a wheelset share them; ``scan_work``, ``creep_state`` and ``relax`` as
    there, required. ``creep_state[k]`` holds slot k's creep forces of the last call and where
    its patch was (:func:`_slots_of_patches`): relaxed from them when ``relax[RELAX_DT] > 0``
    and CP_RELAXATION is on, else set to the steady ones; zero for a slot out of contact.

    Compiled without NRT (``_nrt=False``; FASTSIM, which allocates, goes through
    :func:`_fastsim`): numba then emits no reference counting on the nine arrays, their views
    and the calls, which with NRT cost about a third of the whole contact.
    """
    wheel_rail_geometry_trig(
        side, wheelset_state[L.WS_LATERAL], wheelset_state[L.WS_VERTICAL], cos_roll, sin_roll,
        cos_yaw, sin_yaw, rail_state[L.RS_LATERAL], rail_state[L.RS_VERTICAL],
        rail_state[L.RS_ROLL], wheel, wheel_meta, rail, rail_meta, patch, scan_work,
    )  # fmt: skip
    for f in range(L.LOAD_SIZE):
        load[f] = 0.0
    r0 = wheel_meta[L.WHEEL_NOMINAL_RADIUS]
    # The rail's torsion axis, track frame: at its profile origin, torsion_depth below its top.
    axis_y = side * rail_meta[L.RAIL_ORIGIN_LATERAL] + rail_state[L.RS_LATERAL]
    axis_z = rail_state[L.RS_VERTICAL] - rail_meta[L.RAIL_TORSION_DEPTH]
    centre_y = wheelset_state[L.WS_LATERAL]
    centre_z = r0 + wheelset_state[L.WS_VERTICAL]
    relaxing = contact_params[L.CP_RELAXATION] > 0.5 and relax[L.RELAX_DT] > 0.0
    mapping, with_slot = _slots_of_patches(patch, creep_state)
    slots_used = 0
    in_contact = 0
    for k in range(L.MAX_PATCHES):
        for f in range(L.GEOMETRY_SIZE, L.PATCH_SIZE):
            patch[k, f] = 0.0
        if not with_slot & (1 << k):
            continue
        slot = (mapping >> (8 * k)) & 0xFF
        previous = creep_state[slot]
        angle = patch[k, L.CONTACT_ANGLE]
        cos_angle = math.cos(angle)
        sin_angle = math.sin(angle)
        # eqs 2-4: vertical compression projected on the normal.
        approach = -patch[k, L.GAP] * cos_angle
        normal_force, a, b = normal_contact_kernel(
            int(contact_params[L.CP_NORMAL_MODEL]),
            approach,
            patch[k, L.CURVATURE_A],
            patch[k, L.CURVATURE_B],
            contact_params[L.CP_COMBINED_MODULUS],
            contact_params[L.CP_PAPER_G],
        )
        if not normal_force > 0.0:
            continue
        share = patch[k, L.FORCE_SHARE]
        if share < 1.0:  # a minimum that shares its region: its part of the Hertz force, and
            # the ellipse that part gives (Hertz: a, b ~ N^(1/3))
            normal_force *= share
            scale = share ** (1.0 / 3.0)
            a *= scale
            b *= scale
            if not normal_force > 0.0:
                continue
        in_contact += 1
        slots_used |= 1 << slot
        rx = patch[k, L.OFFSET_X]
        ry = patch[k, L.OFFSET_Y]
        rz = patch[k, L.OFFSET_Z]
        arm_y = centre_y + ry - axis_y
        arm_z = centre_z + rz - axis_z
        # the contact frame (creepage.contact_frame): e2 = (0, c, side s), e3 = (0, -side s, c)
        e2y = cos_angle
        e2z = side * sin_angle
        e3y = -side * sin_angle
        e3z = cos_angle
        xi_x, xi_y, xi_sp = contact_creepages_in_frame(
            speed,
            wheelset_state[L.WS_FORWARD_RATE],
            wheelset_state[L.WS_LATERAL_RATE],
            wheelset_state[L.WS_VERTICAL_RATE],
            cos_roll,
            sin_roll,
            cos_yaw,
            sin_yaw,
            wheelset_state[L.WS_ROLL_RATE],
            wheelset_state[L.WS_YAW_RATE],
            wheelset_state[L.WS_SPIN_RATE],
            r0,
            rail_state[L.RS_LATERAL_RATE],
            rail_state[L.RS_VERTICAL_RATE],
            rail_state[L.RS_ROLL_RATE],
            arm_y,
            arm_z,
            rx,
            ry,
            rz,
            e2y,
            e2z,
            e3y,
            e3z,
        )
        fx, fy, mz, f22 = _creep_forces(
            int(contact_params[L.CP_CREEP_MODEL]),
            xi_x,
            xi_y,
            xi_sp,
            a,
            b,
            normal_force,
            contact_params[L.CP_FRICTION],
            contact_params[L.CP_SHEAR_MODULUS],
            contact_params[L.CP_POISSON],
            kalker_log_ratio,
            kalker_nu,
            kalker_values,
            kalker_slopes,
            int(contact_params[L.CP_FASTSIM_NX]),
            int(contact_params[L.CP_FASTSIM_NY]),
        )
        if relaxing:
            fx, fy, mz = _relaxed_creep(
                fx, fy, mz, f22, previous, a, normal_force, e2y, e2z, arm_y, arm_z, speed,
                contact_params, relax,
            )  # fmt: skip
        previous[L.CREEP_STATE_FX] = fx
        previous[L.CREEP_STATE_FY] = fy
        previous[L.CREEP_STATE_MZ] = mz
        previous[L.CREEP_STATE_ACTIVE] = 1.0
        previous[L.CREEP_STATE_WHEEL_LATERAL] = patch[k, L.WHEEL_LATERAL]
        force_x = fx
        force_y = fy * e2y + normal_force * e3y
        force_z = fy * e2z + normal_force * e3z
        patch[k, L.NORMAL_APPROACH] = approach
        patch[k, L.NORMAL_FORCE] = normal_force
        patch[k, L.SEMI_AXIS_A] = a
        patch[k, L.SEMI_AXIS_B] = b
        patch[k, L.CREEPAGE_X] = xi_x
        patch[k, L.CREEPAGE_Y] = xi_y
        patch[k, L.CREEPAGE_SPIN] = xi_sp
        patch[k, L.CREEP_FORCE_X] = fx
        patch[k, L.CREEP_FORCE_Y] = fy
        patch[k, L.CREEP_MOMENT] = mz
        patch[k, L.FORCE_X] = force_x
        patch[k, L.FORCE_Y] = force_y
        patch[k, L.FORCE_Z] = force_z
        patch[k, L.RAIL_ARM_Y] = arm_y
        patch[k, L.RAIL_ARM_Z] = arm_z
        load[L.LOAD_FX] += force_x
        load[L.LOAD_FY] += force_y
        load[L.LOAD_FZ] += force_z
        # r x F about the wheelset centre, plus the spin moment about e3 (e3 has no X part).
        load[L.LOAD_MX] += ry * force_z - rz * force_y
        load[L.LOAD_MY] += rz * force_x - rx * force_z + mz * e3y
        load[L.LOAD_MZ] += rx * force_y - ry * force_x + mz * e3z
    for slot in range(L.MAX_PATCHES):  # a slot whose patch left contact starts again from none
        if not slots_used & (1 << slot):
            for f in range(L.CREEP_STATE_SIZE):
                creep_state[slot, f] = 0.0
    return in_contact
