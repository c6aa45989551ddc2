"""Trace-line contact geometry of a wheel on a moving rail (Chen, Zhai & Zuo, section 2.1).

For each wheel the possible contact points of a yawed and rolled wheelset lie on one space curve,
the *trace line*: on every profile section (circle) of the wheel, the point whose surface normal
has no component along the track (the normal of a straight rail always lies in the Y-Z plane).
Scanning the trace line (1-D) replaces scanning the tread (2-D). For every candidate the vertical
distance to the rail surface is computed in the rail's own frame, the rail being displaced
laterally and vertically and twisted about its torsion axis (rail vibration plus irregularity);
the minimum is the minimum vertical gap dZ(t) of the paper. The two sides are searched
independently, with no roll iteration: roll and vertical displacement are degrees of freedom of
the wheelset, and a positive gap simply means the wheel is off the rail.

The search finds every local minimum of the gap along the trace line that penetrates the rail
(or comes within REPORT_BAND of it), on the wheel's 0.1 mm grid, and refines each to the vertex
of its parabola. A coarse scan (1 mm) gives the gap at every tenth section; between two scanned
sections the gap cannot dip by more than M H^2 / 8, nor turn (have a minimum) unless the two
gaps differ by less than M H^2, where H is their distance and M bounds the gap's second
derivative there (from the profiles' tabulated ranges, rows PROFILE_SECOND_DERIVATIVE_MIN and
_MAX). Every interval that could hold a penetrating minimum by these two tests is scanned section
by section, so no penetration is lost however narrow (a flange flank's patch is a few tenths of
a millimetre wide) and wherever it is (at the rail's edge, or between what used to be the tread
and flange zones): the minima found are exactly those of the gap on every grid section, as a
brute-force scan gives them (tests/physics/test_contact_search.py). A purely local
search from the previous contact point would miss the contact-point jumps of real profile pairs
(S1002 on UIC60 has one within a few tenths of a millimetre of the centred position).

Each minimum's penetration is the paper's (its vertical gap). A minimum alone in its region of
penetration carries all its Hertz force: two-point contact (tread + flange, separate regions) is
the paper's. Minima that share a region (a conformal tread, the S1002/UIC60 jump, a throat below
the rail) carry shares of theirs (:func:`_share_forces`): about one patch's force while their
saddle is shallow, both patches' as it deepens towards the rail, so that the wheel's total normal
force stays continuous when a region splits in two, two merge, a minimum appears on a region's
flank, or two minima exchange which is deepest. Up to MAX_PATCHES minima are kept, those of the
largest force first.

The coarse scan runs in two passes over a small work array: the trace-line points of all
sections, from per-call coefficients (:func:`_scan_coefficients`), in a branch-free loop that
LLVM vectorises (SIMD square roots), then the rail lookups (an indexed gather, scalar). The
vehicle's kernels call :func:`wheel_rail_geometry_trig` (cos and sin of roll and yaw given, a
work array, compiled without NRT); :func:`wheel_rail_geometry` is the entry for any caller.

Frames and slot names: :mod:`vtenv.physics.contact.layout`.
"""

from __future__ import annotations

import math

import numpy as np

from vtenv._jit import njit
from vtenv.physics.contact import layout as L

_COARSE_STRIDE = 10  # wheel grid samples per coarse step (1 mm on the default 0.1 mm grid)
_NO_CONTACT = 1.0e3  # m, gap reported where the wheel section is beyond the rail's lateral extent
#: m: minima of the gap up to this far above the rail (no force) are reported as patches too, so
#: that a contact about to start, or a second point of two-point contact, is seen.
REPORT_BAND = 1.0e-5
# The bound of the gap's second derivative along the trace line (_scan_flags): a safety
# factor on the profiles' own second derivatives, and the fraction of their magnitudes allowed
# for what the bound's approximation leaves out. The property test
# (tests/physics/test_contact_search.py) checks over 1e5 random and recorded hunting states that
# no penetrating minimum is missed with them.
_BOUND_SAFETY = 1.25
_CROSS_FRACTION = 0.1
# m: an interval with one end beyond the rail's edge is searched when its other end is within
# this of the level (the gap can fall towards the rail edge at any slope).
_EDGE_MARGIN = 1.0e-3
_UNBOUNDED = 1.0e30  # m, the reach M H^2 of an interval with no curvature bound

#: Coarse sections a scan work array of SCAN_WORK_SIZE holds: 256 mm of trace line on the default
#: grid, three times the width of a rail head (a wider scan takes a longer stride).
SCAN_SECTIONS = 256
# per coarse section: rail-profile index and gap of its point in the rail frame; whether the
# interval from it to the next section must be scanned section by section (ROW_SCAN)
_SCAN_ROWS = 3
_ROW_S, _ROW_GAP, _ROW_SCAN = 0, 1, 2
_FINE_CHUNK = 16  # sections of an interval's fine scan evaluated together
# minima kept per call: sample, gap, saddle on the left, refined gap, refined u, force share,
# the saddle's sample
_STORE_ENTRIES = 16
_STORE_FIELDS = 7
_FINE_BASE = _SCAN_ROWS * SCAN_SECTIONS
_STACK_BASE = _FINE_BASE + 2 * _FINE_CHUNK  # the force sharing's stack: 4 per entry
_STORE_BASE = _STACK_BASE + 4 * _STORE_ENTRIES
#: Length of the ``scan_work`` array (float64) of :func:`wheel_rail_geometry`.
SCAN_WORK_SIZE = _STORE_BASE + _STORE_FIELDS * _STORE_ENTRIES


@njit(inline="always")
def _hermite(table, start, step, x):
    """Value, first and second derivative of a tabulated profile at ``x``.

    Cubic Hermite on the stored heights and slopes (C1, consistent value and slope), second
    derivative linear between samples. Outside the table: ``inside`` is False.
    """
    n = table.shape[1]
    s = (x - start) / step
    if s < 0.0 or s > n - 1:
        return False, 0.0, 0.0, 0.0
    i = int(s)
    if i >= n - 1:
        i = n - 2
    t = s - i
    h0 = table[L.PROFILE_HEIGHT, i]
    h1 = table[L.PROFILE_HEIGHT, i + 1]
    m0 = table[L.PROFILE_SLOPE, i] * step
    m1 = table[L.PROFILE_SLOPE, i + 1] * step
    t2 = t * t
    t3 = t2 * t
    value = (2 * t3 - 3 * t2 + 1) * h0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * h1
    value += (t3 - t2) * m1
    slope = ((6 * t2 - 6 * t) * h0 + (3 * t2 - 4 * t + 1) * m0 + (-6 * t2 + 6 * t) * h1) / step
    slope += (3 * t2 - 2 * t) * m1 / step
    second = (1.0 - t) * table[L.PROFILE_SECOND_DERIVATIVE, i]
    second += t * table[L.PROFILE_SECOND_DERIVATIVE, i + 1]
    return True, value, slope, second


# Pose of one wheel relative to its rail, side-local, packed once per call into a float tuple:
_P_LAT, _P_ZC, _P_COS_PHI, _P_SIN_PHI, _P_COS_PSI, _P_SIN_PSI = 0, 1, 2, 3, 4, 5
_P_TRACE_A, _P_TRACE_B, _P_TRACE_NORM2 = 6, 7, 8
_P_RAIL_ORIGIN, _P_RAIL_Z, _P_COS_RR, _P_SIN_RR, _P_TORSION_DEPTH = 9, 10, 11, 12, 13
_P_R0, _P_TAPE, _P_TRACE_INV_NORM2, _P_RAIL_INV_STEP = 14, 15, 16, 17
_P_W2_MAX, _P_R2_MAX = 18, 19


@njit(inline="always")
def _height_at(table, start, inv_step, x):
    """Height only, for the scan, from the interval's stored cubic; NaN outside the table."""
    n = table.shape[1]
    s = (x - start) * inv_step
    if not (0.0 <= s < n - 1):
        return math.nan
    i = int(s)
    t = s - i
    return table[L.PROFILE_CUBIC_0, i] + t * (
        table[L.PROFILE_CUBIC_1, i]
        + t * (table[L.PROFILE_CUBIC_2, i] + t * table[L.PROFILE_CUBIC_3, i])
    )


@njit(inline="always")
def _trace_point(u, w_height, w_slope, pose):
    """Trace-line point of the wheel section at profile lateral ``u`` (side-local track frame).

    Section circle in wheelset axes: p(theta) = (r sin(theta), b + u, -r cos(theta)), r = r0 + h(u).
    Its outward normal is proportional to (sin(theta), -h'(u), -cos(theta)); the trace-line
    condition is that the normal, rotated by R = Rz(psi) Rx(phi), has no X component:
        cos(psi) sin(theta) - sin(psi) sin(phi) cos(theta) = -sin(psi) cos(phi) h'(u),
    i.e. A sin(theta) + B cos(theta) = C, solved in closed form on the branch near the bottom
    (no trigonometric call per point). Returns the point's offset from the wheel centre
    (dx, dy, dz), side-local, and the section radius. Branch-free, so the scan vectorises.
    """
    r = pose[_P_R0] + w_height
    c = -pose[_P_SIN_PSI] * pose[_P_COS_PHI] * w_slope
    root = pose[_P_TRACE_NORM2] - c * c
    root = math.sqrt(root if root > 0.0 else 0.0)
    inv_norm2 = pose[_P_TRACE_INV_NORM2]
    sin_t = (pose[_P_TRACE_A] * c - pose[_P_TRACE_B] * root) * inv_norm2
    cos_t = (pose[_P_TRACE_A] * root + pose[_P_TRACE_B] * c) * inv_norm2
    px = r * sin_t
    py = pose[_P_TAPE] + u
    pz = -r * cos_t
    # R = Rz(psi) Rx(phi) applied to (px, py, pz)
    qy = pose[_P_COS_PHI] * py - pose[_P_SIN_PHI] * pz
    qz = pose[_P_SIN_PHI] * py + pose[_P_COS_PHI] * pz
    dx = pose[_P_COS_PSI] * px - pose[_P_SIN_PSI] * qy
    dy = pose[_P_SIN_PSI] * px + pose[_P_COS_PSI] * qy
    return dx, dy, qz, r


@njit(inline="always")
def _to_rail_frame(dy, dz, pose):
    """Rail-profile lateral v and height w of a point given by its offset from the wheel centre.

    The rail is displaced by (rail lateral, rail vertical) and rolled about its torsion axis
    (at the rail origin's lateral, ``torsion depth`` below the displaced top of rail); the point
    is rotated back by minus the rail roll about that axis.
    """
    depth = pose[_P_TORSION_DEPTH]
    el = pose[_P_LAT] + dy - pose[_P_RAIL_ORIGIN]
    ez = pose[_P_ZC] + dz - (pose[_P_RAIL_Z] - depth)
    v = pose[_P_COS_RR] * el + pose[_P_SIN_RR] * ez
    w = -pose[_P_SIN_RR] * el + pose[_P_COS_RR] * ez - depth
    return v, w


@njit(inline="always")
def _gap_of_section(u, w_height, w_slope, rail, r_start, r_step, pose):
    """Vertical gap, in the rail frame, between the trace-line point of section u and the rail."""
    dx, dy, dz, r = _trace_point(u, w_height, w_slope, pose)
    v, w = _to_rail_frame(dy, dz, pose)
    rh = _height_at(rail, r_start, pose[_P_RAIL_INV_STEP], v)
    if math.isnan(rh):
        return _NO_CONTACT
    return w - rh


@njit(inline="always")
def _gap_at_sample(i, wheel, w_start, w_step, rail, r_start, r_step, pose):
    u = w_start + i * w_step
    return _gap_of_section(
        u, wheel[L.PROFILE_HEIGHT, i], wheel[L.PROFILE_SLOPE, i], rail, r_start, r_step, pose
    )


@njit(inline="always")
def _rail_height(rail, s):
    """Rail height at fractional rail-profile index 0 <= s < n - 1 (the interval's cubic)."""
    j = np.uint64(s)  # s >= 0: unsigned, no negative-index wrap-around
    t = s - j
    return rail[L.PROFILE_CUBIC_0, j] + t * (
        rail[L.PROFILE_CUBIC_1, j]
        + t * (rail[L.PROFILE_CUBIC_2, j] + t * rail[L.PROFILE_CUBIC_3, j])
    )


@njit(inline="always")
def _coarse_points(work, base, rows, n_steps, i_lo, stride, wheel, coef):
    """Rail-profile index s (``work[k]``) and height w (``work[rows + k]``) in the rail frame of
    the trace-line point of every coarse section i_lo + k STRIDE, k < n_steps, from the per-call
    coefficients of :func:`_scan_coefficients`. Branch-free: LLVM vectorises it (SIMD square
    roots), which is why the scan is split into this pass and the lookups."""
    a = base
    b = base + rows
    r0, k2, n2, sa, sb, sc, sr, wa, wb, wc, wr = coef
    for k in range(n_steps):
        i = i_lo + k * stride
        h = wheel[L.PROFILE_HEIGHT, i]
        slope = wheel[L.PROFILE_SLOPE, i]
        root = n2 - k2 * (slope * slope)
        root = math.sqrt(root if root > 0.0 else 0.0)
        r = r0 + h
        work[a + k] = (sa + k * sb) + r * (sc * slope + sr * root)
        work[b + k] = (wa + k * wb) + r * (wc * slope + wr * root)


@njit(inline="always")
def _scan_coefficients(i_lo, stride, w_start, w_step, r_start, pose):
    """The trace-line point of section i_lo + k STRIDE in the rail frame, as coefficients.

    Expanding :func:`_trace_point` and :func:`_to_rail_frame` (all linear in r sin(theta),
    r cos(theta) and u, with sin(theta), cos(theta) linear in c = K h' and the root
    sqrt(N2 - c^2)): s = (v - rail start) / rail step = sa + k sb + r (sc h' + sr root) and
    w = wa + k wb + r (wc h' + wr root), r = r0 + h. The same values to rounding.
    """
    cphi = pose[_P_COS_PHI]
    sphi = pose[_P_SIN_PHI]
    cpsi = pose[_P_COS_PSI]
    spsi = pose[_P_SIN_PSI]
    crr = pose[_P_COS_RR]
    srr = pose[_P_SIN_RR]
    depth = pose[_P_TORSION_DEPTH]
    a_t = pose[_P_TRACE_A] * pose[_P_TRACE_INV_NORM2]
    b_t = pose[_P_TRACE_B] * pose[_P_TRACE_INV_NORM2]
    k_c = -spsi * cphi  # c = k_c h'
    lat0 = pose[_P_LAT] - pose[_P_RAIL_ORIGIN]
    z0 = pose[_P_ZC] - (pose[_P_RAIL_Z] - depth)
    # el = lat0 + cpsi cphi py + spsi E + cpsi sphi F, ez = z0 + sphi py - cphi F with
    # E = r sin(theta) = r (a_t c - b_t root), F = r cos(theta) = r (a_t root + b_t c)
    v0 = crr * lat0 + srr * z0
    vp = crr * cpsi * cphi + srr * sphi
    ve = crr * spsi
    vf = crr * cpsi * sphi - srr * cphi
    w0 = -srr * lat0 + crr * z0 - depth
    wp = -srr * cpsi * cphi + crr * sphi
    we = -srr * spsi
    wf = -srr * cpsi * sphi - crr * cphi
    inv = pose[_P_RAIL_INV_STEP]
    py0 = pose[_P_TAPE] + (w_start + i_lo * w_step)
    dpy = stride * w_step
    sa = (v0 + vp * py0 - r_start) * inv
    sb = vp * dpy * inv
    sc = (ve * a_t + vf * b_t) * k_c * inv
    sr = (vf * a_t - ve * b_t) * inv
    wa = w0 + wp * py0
    wb = wp * dpy
    wc = (we * a_t + wf * b_t) * k_c
    wr = wf * a_t - we * b_t
    return (pose[_P_R0], k_c * k_c, pose[_P_TRACE_NORM2], sa, sb, sc, sr, wa, wb, wc, wr)


@njit(inline="always")
def _scan_flags(work, rows, n_steps, i_lo, stride, w_step, r_step, level, wheel, rail, pose):
    """For each coarse interval k (sections k and k + 1), whether the gap could hold a minimum
    below ``level`` that neither end shows (``work[ROW_SCAN]``: 1.0, then the interval is
    scanned section by section).

    Along the trace line g ~ -h(u) - R(v) with v ~ u, so over the interval g'' lies in
    [-(h''max + R''max), -(h''min + R''min)], from the profiles' tabulated ranges around its two
    ends (which cancel on a conformal tread); the bound M takes a safety factor on that, a
    fraction of both magnitudes for the terms the approximation drops (dv/du differs from 1 by
    the roll, yaw and rail roll), and the yaw term r k2 h''^2 of the trace line's height
    r sqrt(N2 - k2 h'^2). With |g''| <= M the gap dips at most M H^2 / 8 below the lower end
    (H the interval's length), and it is monotone, with no minimum inside, when the ends differ
    by more than M H^2 / 2: were g' zero at some z inside, |g'(x)| <= M |x - z| would hold
    everywhere, and the ends could differ by at most M ((z - a)^2 + (b - z)^2) / 2 <= M H^2 / 2.
    An interval reaching past the rail's edge is scanned when its other end is within
    _EDGE_MARGIN of the level (the gap can fall at any slope towards the edge); one with no
    bound (a stride longer than the profiles' windows, or an odd mapping onto the rail) is
    scanned whenever it could reach the level at all. The same bound from the profiles' largest
    second derivatives first clears the intervals far above the level (by about 2 mm on
    S1002/UIC60, whose gauge corner has R'' up to 9e3 1/m), and only the others look up the
    local ranges."""
    # the yaw term: k2 = (sin(psi) cos(phi))^2 of the trace line's root
    r0_k2 = pose[_P_R0] * (pose[_P_SIN_PSI] * pose[_P_COS_PHI]) ** 2
    w_max = pose[_P_W2_MAX]
    r_max = pose[_P_R2_MAX]
    length2 = (stride * w_step) ** 2
    most = (_BOUND_SAFETY + _CROSS_FRACTION) * (w_max + r_max) + r0_k2 * w_max * w_max
    quick = 0.125 * most * length2
    bounded = stride * w_step <= 2.0 * L.BOUND_HALF_WIDTH
    span = 2.0 * L.BOUND_HALF_WIDTH / r_step
    for k in range(n_steps - 1):
        g_a = work[_ROW_GAP * rows + k]
        g_b = work[_ROW_GAP * rows + k + 1]
        if min(g_a, g_b) - quick >= level:
            work[_ROW_SCAN * rows + k] = 0.0
            continue
        # the profiles' second-derivative ranges around both ends (the rail's only where both
        # ends map onto it: the bound is not used otherwise)
        i_a = i_lo + k * stride
        w_lo = min(
            wheel[L.PROFILE_SECOND_DERIVATIVE_MIN, i_a],
            wheel[L.PROFILE_SECOND_DERIVATIVE_MIN, i_a + stride],
        )
        w_hi = max(wheel[L.PROFILE_SECOND_DERIVATIVE_MAX, i_a],
                   wheel[L.PROFILE_SECOND_DERIVATIVE_MAX, i_a + stride])  # fmt: skip
        s_a = work[_ROW_S * rows + k]
        s_b = work[_ROW_S * rows + k + 1]
        r_lo = 0.0
        r_hi = 0.0
        if s_a >= 0.0 and s_b >= 0.0:
            j_a = np.uint64(s_a)
            j_b = np.uint64(s_b)
            r_lo = min(
                rail[L.PROFILE_SECOND_DERIVATIVE_MIN, j_a],
                rail[L.PROFILE_SECOND_DERIVATIVE_MIN, j_b],
            )
            r_hi = max(rail[L.PROFILE_SECOND_DERIVATIVE_MAX, j_a],
                       rail[L.PROFILE_SECOND_DERIVATIVE_MAX, j_b])  # fmt: skip
        w_abs = max(abs(w_lo), abs(w_hi))
        core = max(abs(w_hi + r_hi), abs(w_lo + r_lo))
        bound = _BOUND_SAFETY * core + _CROSS_FRACTION * (w_abs + max(abs(r_lo), abs(r_hi)))
        bound += r0_k2 * w_abs * w_abs
        mapped = bounded & (s_a >= 0.0) & (s_b >= 0.0) & (abs(s_b - s_a) <= span)
        reach = bound * length2 if mapped else _UNBOUNDED
        low = min(g_a, g_b)
        high = max(g_a, g_b)
        inner = (low - 0.125 * reach < level) & (high - low <= 0.5 * reach) & (high < _NO_CONTACT)
        edge = (high >= _NO_CONTACT) & (low < level + _EDGE_MARGIN)
        work[_ROW_SCAN * rows + k] = 1.0 if inner | edge else 0.0


@njit(inline="always")
def _entry(i, field):
    """Index in the work array of field ``field`` of kept minimum ``i``."""
    return _STORE_BASE + _STORE_FIELDS * i + field


@njit(inline="always")
def _emit(work, state, j, g, store_level):
    """The search's bookkeeping for the next section (sample ``j``, gap ``g``) in lateral order.

    ``state`` = (previous sample, its gap, the gap before it, highest gap since the last kept
    minimum and its sample, minima kept, lowest gap seen and its sample). The previous section
    is a local minimum when neither neighbour is lower (the right one strictly); it is kept,
    with the highest section between it and the minimum kept before it (its saddle on the
    left), when it is below ``store_level``. Other sections (and minima above the level) only
    raise the running saddle."""
    prev_j, prev_g, prev2_g, run_max, run_j, n_store, lowest, lowest_j = state
    if prev_g <= prev2_g and prev_g < g and prev_g < store_level:
        if n_store < _STORE_ENTRIES:
            base = _entry(n_store, 0)
            work[base] = prev_j
            work[base + 1] = prev_g
            work[base + 2] = run_max
            work[base + 6] = run_j
            n_store += 1
        else:  # full (a profile rippled at the grid scale): keep the lower of the last two
            base = _entry(n_store - 1, 0)
            if prev_g < work[base + 1]:
                work[base] = prev_j
                work[base + 1] = prev_g
        run_max = -_NO_CONTACT
        run_j = -1
    elif prev_g > run_max:
        run_max = prev_g
        run_j = prev_j
    if g < lowest:
        lowest = g
        lowest_j = j
    return (j, g, prev_g, run_max, run_j, n_store, lowest, lowest_j)


@njit(inline="always")
def _fine_scan(work, state, a, b, store_level, wheel, w_start, w_step, r_start, rail, pose):
    """Every section of the coarse interval (a, b] passed to :func:`_emit` in lateral order.

    The interior sections go through the coarse scan's two passes (stride 1, chunks of
    _FINE_CHUNK): independent evaluations that the processor overlaps, several times cheaper
    than the same number of dependent ones."""
    top = rail.shape[1] - 1
    rows = _FINE_CHUNK
    for start in range(a + 1, b, _FINE_CHUNK):
        n = min(_FINE_CHUNK, b - start)
        coef = _scan_coefficients(start, 1, w_start, w_step, r_start, pose)
        _coarse_points(work, _FINE_BASE, rows, n, start, 1, wheel, coef)
        for k in range(n):
            g = _NO_CONTACT
            s = work[_FINE_BASE + k]
            if 0.0 <= s < top:
                g = work[_FINE_BASE + rows + k] - _rail_height(rail, s)
            state = _emit(work, state, start + k, g, store_level)
    return state


@njit(_nrt=False)
def _search(work, rows, n_steps, i_lo, stride, level, store_level, wheel, w_start, w_step, rail,
            r_start, r_step, pose):  # fmt: skip
    """All local minima of the gap on the wheel grid below ``store_level``, in lateral order,
    from the coarse scan in ``work``, scanning section by section every coarse interval that
    :func:`_scan_flags` cannot clear against ``level``. Writes the store (sample, gap, saddle
    on the left, the saddle's sample) and returns the number kept."""
    _scan_flags(work, rows, n_steps, i_lo, stride, w_step, r_step, level, wheel, rail, pose)
    state = (-1, _NO_CONTACT, _NO_CONTACT, -_NO_CONTACT, -1, 0, _NO_CONTACT, -1)
    state = _emit(work, state, i_lo, work[_ROW_GAP * rows], store_level)
    # A run of quiet coarse sections (at or above store_level, neither neighbouring interval
    # scanned) passes to _emit as its highest section alone: none of them can be kept, their
    # neighbours' comparisons with them come out the same (every one is above any section that
    # could be kept), and the run's highest raises the saddle as all of them would.
    quiet_g = -math.inf
    quiet_j = -1
    for k in range(n_steps - 1):
        b = i_lo + (k + 1) * stride
        scan_left = work[_ROW_SCAN * rows + k] > 0.5
        if scan_left:  # (the section before it is not quiet: no run is pending)
            state = _fine_scan(work, state, b - stride, b, store_level, wheel, w_start, w_step,
                               r_start, rail, pose)  # fmt: skip
        g = work[_ROW_GAP * rows + k + 1]
        scan_right = k + 2 < n_steps and work[_ROW_SCAN * rows + k + 1] > 0.5
        if g >= store_level and not (scan_left or scan_right):
            if g > quiet_g:
                quiet_g = g
                quiet_j = b
            continue
        if quiet_j >= 0:
            state = _emit(work, state, quiet_j, quiet_g, store_level)
            quiet_g = -math.inf
            quiet_j = -1
        state = _emit(work, state, b, g, store_level)
    if quiet_j >= 0:
        state = _emit(work, state, quiet_j, quiet_g, store_level)
    state = _emit(work, state, -1, _NO_CONTACT, store_level)  # closes a minimum at the end
    return state[5]


@njit(_nrt=False)
def _closest_approach(work, rows, n_steps, i_lo, stride, lowest, lowest_j, wheel, w_start, w_step,
                      rail, r_start, r_step, pose):  # fmt: skip
    """The lowest gap on the wheel grid (sample, gap), for a wheel in the air: every coarse
    interval that :func:`_scan_flags` cannot clear against the lowest gap seen is scanned."""
    _scan_flags(work, rows, n_steps, i_lo, stride, w_step, r_step, lowest, wheel, rail, pose)
    # the search's bookkeeping with a level nothing is below: it only follows the lowest gap
    state = (-1, _NO_CONTACT, _NO_CONTACT, -_NO_CONTACT, -1, 0, lowest, lowest_j)
    for k in range(n_steps - 1):
        if work[_ROW_SCAN * rows + k] > 0.5:
            a = i_lo + k * stride
            state = _fine_scan(work, state, a, a + stride, -math.inf, wheel, w_start, w_step,
                               r_start, rail, pose)  # fmt: skip
    return state[7], state[6]


@njit(_nrt=False)
def _point_at(u, wheel, w_start, w_step, rail, r_start, pose):
    """Gap at wheel lateral ``u`` (Hermite wheel profile) and, for the patch, ``point`` = (h, h',
    h'', dx, dy, dz, r, v): the wheel profile there, the trace-line offsets, the section radius
    and the rail-profile lateral."""
    inside, wh, ws, w2 = _hermite(wheel, w_start, w_step, u)
    dx, dy, dz, r = _trace_point(u, wh, ws, pose)
    v, w = _to_rail_frame(dy, dz, pose)
    g = _NO_CONTACT
    if inside:
        rh = _height_at(rail, r_start, pose[_P_RAIL_INV_STEP], v)
        if not math.isnan(rh):
            g = w - rh
    return g, (wh, ws, w2, dx, dy, dz, r, v)


@njit(_nrt=False)
def _vertex(j, g, wheel, w_start, w_step, rail, r_start, r_step, pose):
    """The minimum at grid sample ``j`` (gap ``g``) refined to the vertex of the parabola through
    it and its neighbours (the gap is locally quadratic in u); never above ``g``.
    Returns (gap, u)."""
    n_wheel = wheel.shape[1]
    u_sample = w_start + j * w_step
    if j < 1 or j > n_wheel - 2:
        return g, u_sample
    gm = _gap_at_sample(j - 1, wheel, w_start, w_step, rail, r_start, r_step, pose)
    gp = _gap_at_sample(j + 1, wheel, w_start, w_step, rail, r_start, r_step, pose)
    curvature = gm - 2.0 * g + gp
    if not (curvature > 0.0 and gm < _NO_CONTACT and gp < _NO_CONTACT):
        return g, u_sample
    u_star = u_sample + min(max(0.5 * (gm - gp) / curvature, -0.5), 0.5) * w_step
    g_star, _ = _point_at(u_star, wheel, w_start, w_step, rail, r_start, pose)
    if g_star > g:
        return g, u_sample
    return g_star, u_star


@njit(inline="always")
def _lowest(work, lo, hi):
    """Lowest refined gap of the kept minima lo..hi."""
    low = work[_entry(lo, 3)]
    for i in range(lo + 1, hi + 1):
        low = min(low, work[_entry(i, 3)])
    return low


@njit(_nrt=False)
def _share_forces(work, n_store, reference):
    """Each kept minimum's share of its Hertz force (field 5 of its entry), so that the wheel's
    total normal force is continuous however the minima and their regions change, and a region
    carries about one patch's force while its minima are barely apart.

    The minima lie in lateral order with the highest gap between neighbours (field 2, the saddle
    on the left of each). A stretch of minima splits at its highest saddle s into two basins, of
    depths d_L and d_R below the rail (their lowest gaps) and p_L, p_R below the saddle. With
    D = the saddle's depth below the rail (0 when it is above: separate regions), the basins are
    merged to the degree m = D / min(d_L, d_R): 0 for separate regions, 1 when the shallower
    basin's minimum is at the saddle (just born, or about to vanish). Each basin's minima carry
    (1 - m) + m p / (p_L + p_R) of what they carry in the stretch, and the basins split again.
    Each factor is continuous in the gaps and symmetric between the basins, so the total force
    is continuous when a minimum is born or vanishes (its share goes to zero), when the saddle
    rises above the rail (the shares go to one: the paper's two-point contact), and when two
    minima exchange which is deepest. Each patch's own penetration is its vertical gap (the
    paper's). The stretches wait on a stack in the work array (one entry per minimum at most)."""
    sp = _STACK_BASE
    work[sp] = 0
    work[sp + 1] = n_store - 1
    work[sp + 2] = 1.0
    sp += 4
    while sp > _STACK_BASE:
        sp -= 4
        lo = int(work[sp])
        hi = int(work[sp + 1])
        share = work[sp + 2]
        if lo == hi:
            work[_entry(lo, 5)] = share
            continue
        split = lo + 1  # the highest saddle inside (the leftmost of equal ones)
        for i in range(lo + 2, hi + 1):
            if work[_entry(i, 2)] > work[_entry(split, 2)]:
                split = i
        saddle = reference - work[_entry(split, 2)]  # depth below the rail, < 0 above it
        left = reference - _lowest(work, lo, split - 1)
        right = reference - _lowest(work, split, hi)
        shallower = min(left, right)
        merged = 0.0
        if saddle > 0.0 and shallower > 0.0:
            merged = min(saddle / shallower, 1.0)
        below_left = max(left - saddle, 0.0)
        below_right = max(right - saddle, 0.0)
        weight = 0.5 if below_left + below_right <= 0.0 else below_left / (below_left + below_right)
        work[sp] = split
        work[sp + 1] = hi
        work[sp + 2] = share * ((1.0 - merged) + merged * (1.0 - weight))
        work[sp + 4] = lo
        work[sp + 5] = split - 1
        work[sp + 6] = share * ((1.0 - merged) + merged * weight)
        sp += 8


@njit(inline="always")
def _side_pose(side, wheelset_lateral, wheelset_vertical, cos_roll, sin_roll, cos_yaw, sin_yaw,
               rail_lateral, rail_vertical, rail_roll, wheel_meta, rail_meta):  # fmt: skip
    """The pose tuple (``_P_*`` slots) of one wheel relative to its rail, side-local, and the
    side-local rail roll."""
    r0 = wheel_meta[L.WHEEL_NOMINAL_RADIUS]
    r_step = rail_meta[L.RAIL_STEP]
    # Side-local mirror image: every side is computed as the left one (cos even, sin odd, both
    # exactly so in the math library: the same values as the cos/sin of side * angle).
    lat = side * wheelset_lateral
    cos_phi = cos_roll
    sin_phi = side * sin_roll
    cos_psi = cos_yaw
    sin_psi = side * sin_yaw
    rr = side * rail_roll
    if rr == 0.0:  # rigid or untwisted rail: exactly cos(0), sin(+-0)
        cos_rr = 1.0
        sin_rr = rr
    else:
        cos_rr = math.cos(rr)
        sin_rr = math.sin(rr)
    trace_a = cos_psi
    trace_b = -sin_psi * sin_phi
    origin = rail_meta[L.RAIL_ORIGIN_LATERAL] + side * rail_lateral
    pose = (
        lat,
        r0 + wheelset_vertical,
        cos_phi,
        sin_phi,
        cos_psi,
        sin_psi,
        trace_a,
        trace_b,
        trace_a * trace_a + trace_b * trace_b,
        origin,
        rail_vertical,
        cos_rr,
        sin_rr,
        rail_meta[L.RAIL_TORSION_DEPTH],
        r0,
        wheel_meta[L.WHEEL_TAPE_LATERAL],
        1.0 / (trace_a * trace_a + trace_b * trace_b),
        1.0 / r_step,
        wheel_meta[L.WHEEL_SECOND_DERIVATIVE_MAX],
        rail_meta[L.RAIL_SECOND_DERIVATIVE_MAX],
    )
    return pose, rr


@njit(inline="always")
def _refine_and_fill(side, n_store, scan_work, wheel, wheel_meta, rail, rail_meta, patch, pose,
                     rr):  # fmt: skip
    """The search's tail, once its minima are in the store: each minimum and saddle evaluated
    again, refined to its vertex, the force shares, and the patches of the MAX_PATCHES minima of
    the largest force. Returns the number of patches. (Apart so that the benchmark can time the
    work every exact search does per minimum: benchmarks/bench_contact.py.)"""
    w_start = wheel_meta[L.WHEEL_START]
    w_step = wheel_meta[L.WHEEL_STEP]
    r_start = rail_meta[L.RAIL_START]
    r_step = rail_meta[L.RAIL_STEP]
    reference = rail_meta[L.RAIL_GAP_REFERENCE]
    for i in range(n_store):
        # Every kept value evaluated again one section at a time: the result then depends only on
        # which sections are the minima and saddles, not on which pass first evaluated them.
        base = _entry(i, 0)
        j = int(scan_work[base])
        g = _gap_at_sample(j, wheel, w_start, w_step, rail, r_start, r_step, pose)
        scan_work[base + 1] = g
        saddle = int(scan_work[base + 6])
        if saddle >= 0:
            scan_work[base + 2] = _gap_at_sample(saddle, wheel, w_start, w_step, rail, r_start,
                                                 r_step, pose)  # fmt: skip
        g_star, u_star = _vertex(j, g, wheel, w_start, w_step, rail, r_start, r_step, pose)
        scan_work[base + 3] = g_star
        scan_work[base + 4] = u_star
    _share_forces(scan_work, n_store, reference)

    # Keep the MAX_PATCHES minima of the largest force (share times depth^1.5), then the nearest
    # to the rail.
    chosen = 0  # bit i: store entry i is kept
    for _ in range(min(n_store, L.MAX_PATCHES)):
        best = -1
        best_rank = math.inf
        for i in range(n_store):
            if chosen & (1 << i):
                continue
            local = scan_work[_entry(i, 3)] - reference
            rank = local if local >= 0.0 else -scan_work[_entry(i, 5)] * (-local) ** 1.5
            if rank < best_rank:
                best = i
                best_rank = rank
        chosen |= 1 << best
    flange_end = wheel_meta[L.WHEEL_FLANGE_ZONE_END]
    k = 0
    for i in range(n_store):  # in lateral order
        if not chosen & (1 << i):
            continue
        base = _entry(i, 0)
        u_star = scan_work[base + 4]
        _, point = _point_at(u_star, wheel, w_start, w_step, rail, r_start, pose)
        _fill_patch(
            patch, k, u_star, point, scan_work[base + 3] - reference, scan_work[base + 5],
            u_star <= flange_end, side, rail, r_start, r_step, rr, pose,
        )  # fmt: skip
        k += 1
    return k


@njit
def wheel_rail_geometry(
    side,
    wheelset_lateral,
    wheelset_vertical,
    wheelset_roll,
    wheelset_yaw,
    rail_lateral,
    rail_vertical,
    rail_roll,
    wheel,
    wheel_meta,
    rail,
    rail_meta,
    patch,
    scan_work=None,
):
    """Contact geometry of one wheel: fill ``patch[k, :]`` for the tread and flange zones.

    Parameters are SI and in the track frame (layout docstring): ``side`` +1 left, -1 right;
    wheelset centre lateral/vertical displacement, roll and yaw; the rail's lateral and vertical
    displacement and roll under this wheel, each including the irregularity. ``wheel`` and
    ``rail`` are (3, n) profile tables, ``wheel_meta``/``rail_meta`` their parameters (layout).
    ``patch`` is a (MAX_PATCHES, GEOMETRY_SIZE) array, written in place: one row per minimum of
    the gap within REPORT_BAND of the rail, in lateral order (flange side first), or the
    closest approach alone when the wheel is in the air; unused rows have ``IN_SEARCH`` = 0.
    ``scan_work``, optional, is a float array of ``SCAN_WORK_SIZE`` the search may overwrite
    (omitted: allocated per call). Returns the number of rows filled (0 only when no section
    is above the rail); contact itself is ``patch[k, GAP] < 0``.
    """
    cos_phi = math.cos(wheelset_roll)
    sin_phi = math.sin(wheelset_roll)
    cos_psi = math.cos(wheelset_yaw)
    sin_psi = math.sin(wheelset_yaw)
    work = scan_work if scan_work is not None else np.empty(SCAN_WORK_SIZE)
    return wheel_rail_geometry_trig(
        side, wheelset_lateral, wheelset_vertical, cos_phi, sin_phi, cos_psi, sin_psi,
        rail_lateral, rail_vertical, rail_roll, wheel, wheel_meta, rail, rail_meta, patch, work,
    )  # fmt: skip


@njit(_nrt=False)
def wheel_rail_geometry_trig(
    side,
    wheelset_lateral,
    wheelset_vertical,
    cos_roll,
    sin_roll,
    cos_yaw,
    sin_yaw,
    rail_lateral,
    rail_vertical,
    rail_roll,
    wheel,
    wheel_meta,
    rail,
    rail_meta,
    patch,
    scan_work,
):
    """:func:`wheel_rail_geometry` given cos and sin of the wheelset's roll and yaw (track
    frame, not side-local), so that both wheels of a wheelset and the creepages share them.

    ``scan_work`` (float, overwritten, ``SCAN_WORK_SIZE`` long) holds the coarse scan, the fine
    scans, the force sharing's stack and the minima found.

    Compiled without NRT (``_nrt=False``): it never allocates, and so numba emits no reference
    counting for its array arguments and views, which here cost as much as the scan itself (an
    atomic increment and decrement per array per call).
    """
    w_start = wheel_meta[L.WHEEL_START]
    w_step = wheel_meta[L.WHEEL_STEP]
    r0 = wheel_meta[L.WHEEL_NOMINAL_RADIUS]
    r_start = rail_meta[L.RAIL_START]
    r_step = rail_meta[L.RAIL_STEP]
    pose, rr = _side_pose(side, wheelset_lateral, wheelset_vertical, cos_roll, sin_roll, cos_yaw,
                          sin_yaw, rail_lateral, rail_vertical, rail_roll, wheel_meta,
                          rail_meta)  # fmt: skip
    lat = pose[_P_LAT]
    cos_phi = pose[_P_COS_PHI]
    sin_phi = pose[_P_SIN_PHI]
    sin_psi = pose[_P_SIN_PSI]
    sin_rr = pose[_P_SIN_RR]
    origin = pose[_P_RAIL_ORIGIN]

    n_wheel = wheel.shape[1]
    n_rail = rail.shape[1]
    # Wheel sections that can reach the rail: invert l(u) ~ lat + (b + u) cos(phi) + r0 sin(phi).
    tape_lateral = wheel_meta[L.WHEEL_TAPE_LATERAL]
    rail_lo = origin + r_start
    rail_hi = origin + r_start + (n_rail - 1) * r_step
    margin = 2.0e-3 + abs(sin_psi) * r0 + abs(sin_rr) * 0.05
    u_lo = (rail_lo - lat - r0 * sin_phi) / cos_phi - tape_lateral - margin
    u_hi = (rail_hi - lat - r0 * sin_phi) / cos_phi - tape_lateral + margin
    i_lo = max(int(math.floor((u_lo - w_start) / w_step)), 0)
    i_hi = min(int(math.ceil((u_hi - w_start) / w_step)), n_wheel - 1)

    for k in range(L.MAX_PATCHES):
        for f in range(L.GEOMETRY_SIZE):
            patch[k, f] = 0.0
        patch[k, L.GAP] = _NO_CONTACT
    if i_hi <= i_lo:
        return 0

    # Coarse scan of the whole reachable trace line (a longer stride if it is very wide: its
    # intervals then have no curvature bound and are scanned section by section, still exact).
    stride = _COARSE_STRIDE
    if (i_hi - i_lo) // stride + 1 > SCAN_SECTIONS:
        stride = (i_hi - i_lo) // (SCAN_SECTIONS - 1) + 1
    n_steps = (i_hi - i_lo) // stride + 1
    rows = n_steps
    coef = _scan_coefficients(i_lo, stride, w_start, w_step, r_start, pose)
    _coarse_points(scan_work, 0, rows, n_steps, i_lo, stride, wheel, coef)
    top = n_rail - 1
    for k in range(n_steps):  # rail lookups: the gap of each coarse section
        s = scan_work[k]
        g = _NO_CONTACT
        if 0.0 <= s < top:
            g = scan_work[rows + k] - _rail_height(rail, s)
        else:
            scan_work[k] = -1.0  # outside the rail: no curvature bound for its intervals
        scan_work[rows + k] = g

    reference = rail_meta[L.RAIL_GAP_REFERENCE]
    level = reference + REPORT_BAND
    n_store = _search(
        scan_work, rows, n_steps, i_lo, stride, level, level, wheel, w_start, w_step, rail,
        r_start, r_step, pose,
    )  # fmt: skip
    if n_store == 0:
        # The wheel is in the air: its closest approach, exactly, as the one minimum (from the
        # lowest coarse section, which the search need not have passed on).
        lowest = _NO_CONTACT
        lowest_j = -1
        for k in range(n_steps):
            if scan_work[rows + k] < lowest:
                lowest = scan_work[rows + k]
                lowest_j = i_lo + k * stride
        if lowest >= _NO_CONTACT:
            return 0
        lowest_j, lowest = _closest_approach(
            scan_work, rows, n_steps, i_lo, stride, lowest, lowest_j, wheel, w_start, w_step,
            rail, r_start, r_step, pose,
        )  # fmt: skip
        scan_work[_entry(0, 0)] = lowest_j
        scan_work[_entry(0, 2)] = _NO_CONTACT
        scan_work[_entry(0, 6)] = -1
        n_store = 1
    return _refine_and_fill(
        side, n_store, scan_work, wheel, wheel_meta, rail, rail_meta, patch, pose, rr
    )


@njit(_nrt=False)
def _fill_patch(patch, k, u, point, gap, force_share, on_flange, side, rail, r_start, r_step,
                rail_roll, pose):  # fmt: skip
    """Contact point, angles, rolling radius and relative curvatures of the minimum at ``u``.

    ``point`` as returned by :func:`_point_at`; ``gap`` the vertical gap there relative to the
    reference gap; ``force_share`` that of :func:`_share_forces`.
    """
    wh, ws, w2, dx, dy, dz, r, v = point
    inside, rh, rs, r2 = _hermite(rail, r_start, r_step, v)
    patch[k, L.IN_SEARCH] = 1.0
    patch[k, L.GAP] = gap
    patch[k, L.FORCE_SHARE] = force_share
    patch[k, L.FLANGE_ZONE] = 1.0 if on_flange else 0.0
    patch[k, L.WHEEL_LATERAL] = u
    patch[k, L.RAIL_LATERAL] = v
    # Offsets back to true track signs: only the lateral component mirrors.
    patch[k, L.OFFSET_X] = dx
    patch[k, L.OFFSET_Y] = side * dy
    patch[k, L.OFFSET_Z] = dz
    patch[k, L.RAIL_TRACK_LATERAL] = pose[_P_LAT] + dy
    # Rail-surface normal leans by atan(dh/dv) in the rail frame, plus the rail's own roll.
    patch[k, L.CONTACT_ANGLE] = math.atan(rs) + rail_roll
    wheel_angle = math.atan(-ws)
    patch[k, L.WHEEL_CONTACT_ANGLE] = wheel_angle
    patch[k, L.ROLLING_RADIUS] = r
    # Relative curvatures (Hertz A, B): circumferential curvature of a surface of revolution is
    # cos(delta)/r (Meusnier); the straight rail adds none. Laterally both profile curvatures,
    # convex towards the other body positive: kappa = -h'' / (1 + h'^2)^1.5 for either body.
    # (cos(atan(x)) = 1/sqrt(1 + x^2) and x sqrt(x) for x^1.5 would be cheaper, but they round
    # differently, and a hunting run with wheel lift-off amplifies one ulp to millimetres.)
    patch[k, L.CURVATURE_A] = 0.5 * math.cos(wheel_angle) / r
    kappa_wheel = -w2 / (1.0 + ws * ws) ** 1.5
    kappa_rail = -r2 / (1.0 + rs * rs) ** 1.5
    patch[k, L.CURVATURE_B] = 0.5 * (kappa_wheel + kappa_rail)
