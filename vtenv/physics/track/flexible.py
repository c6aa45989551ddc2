"""Flexible ballasted track (Zhai's model): modal rails on discrete fasteners, sleepers, ballast.

Model (model.md section 6; Zhai, *Vehicle-Track Coupled Dynamics*, the spatial track model):

* Each rail (left, right) is an Euler-Bernoulli beam in vertical and in lateral bending and a
  Saint-Venant bar in torsion, over a segment of length ``L``, by modal superposition of the
  simply supported modes ``phi_k(x) = sqrt(2 / (mu L)) sin(k pi x / L)``, k = 1..N, normalised
  to unit modal mass (``mu`` = rail mass per metre for bending, the rail's polar mass moment
  ``rho I0`` for torsion). Modal equations: ``q_k'' + omega_k^2 q_k = sum of point forces F
  phi_k(x_F)`` with ``omega_k^2 = (EI / m)(k pi / L)^4`` (bending) or ``(GK / rho I0)(k pi /
  L)^2`` (torsion). Euler beams, as Zhai: they are right up to about 1 kHz; above it shear and
  rotary inertia (Timoshenko) lower the vertical pinned-pinned frequency from the Euler value
  (about 1.44 kHz for CHN60 at 0.6 m) to the ~1 kHz measured on real track.
* Discrete fasteners (rail pads) at each sleeper, per rail: vertical, lateral and rotational
  springs and dashpots (Kelvin). The lateral pad acts at the pad plane, ``lever`` below the
  rail's torsion axis, so lateral pad deflection is ``v + lever * theta - Y_sleeper`` and its
  force twists the rail (rail roll-over); the rotational pad resists ``theta - phi_sleeper``.
* Rigid sleepers, one per support: vertical ``Z_s``, lateral ``Y_s``, roll ``phi_s`` (about X,
  positive lifting the left end). The rail seats are at ``+-b`` (left +b): seat height
  ``Z_s + side b phi_s``. Lateral: the sleeper on the ballast's lateral stiffness/damping.
* Ballast blocks, one under each rail seat (vertical only), on the sleeper-ballast spring above,
  subgrade spring below, and shear springs/dashpots to the neighbouring blocks of the same side
  (Zhai's five-parameter ballast model). The blocks just outside the segment are at rest.

Frames: track frame, X forward, Y LEFT, Z UP; rail roll (torsion) positive about +X. Every
coordinate is measured from the track's static equilibrium under its own weight, so gravity and
its static reactions cancel and never appear; wheel loads deflect the track from there.

Segment geometry: supports (sleepers) at ``x_j = j a``, j = 1..S, ``S = L/a - 1``; the beam
ends at x = 0 and x = L sit on two virtual supports at rest (pinned). With sleepers exactly on
the nodes of mode ``k = L/a`` that mode is the rail's pinned-pinned mode, decoupled from the
supports, so the pinned-pinned frequency is represented exactly once ``N >= L/a``.

State layout (one flat ``q`` and one ``qd``, see :class:`TrackLayout`; Nl, Nv, Nt modes per
rail for lateral bending, vertical bending and torsion, R = Nl + Nv + Nt, S sleepers)::

    [ left  rail: lateral modes (Nl) | vertical modes (Nv) | torsion modes (Nt) |
      right rail: lateral modes (Nl) | vertical modes (Nv) | torsion modes (Nt) |
      sleeper vertical (S) | sleeper lateral (S) | sleeper roll (S) |
      ballast left (S) | ballast right (S) ]                    n_dof = 2 R + 5 S

Rail modal coordinates are in sqrt(kg) m (kg^0.5 m rad for torsion: unit modal mass), the rest
in m and rad.

Loads (``loads``, shape (8, 3)): per wheel (order 1L, 1R, 2L, ..., 4R; even = left rail, odd =
right rail) the force ON THE RAIL, track frame: ``RAIL_LOAD_LATERAL`` (N, +Y), ``RAIL_LOAD_
VERTICAL`` (N, +Z, a wheel pressing down gives a negative value) and ``RAIL_LOAD_MOMENT`` (N m,
about +X through the rail's torsion axis), applied at segment coordinate ``wheel_x[w]`` (m). The
modal force of a point load is ``load * phi_k(x)``.

Moving segment (runs of any length at constant cost): the segment starts at track coordinate
``segment[SEG_ORIGIN]``; :func:`follow_vehicle` keeps the vehicle centre within one sleeper
spacing of the segment centre by shifting the segment by whole sleeper spacings. On a shift by
one spacing forward: sleeper and ballast states move down one index (exactly; the new sleeper
enters at rest at its static position), and the rail modal coordinates (and their rates, and
the integrator's previous accelerations) are re-projected onto the shifted modes by least
squares (the orthogonal projection in the rail's mass norm) of the old displacement field over
the overlap, with the newly covered rail at rest (:func:`shift_matrix`). The rail near the
segment's ends is in practice at rest already (vertically the deflection decays as exp(-beta
x), beta = 1.15 /m, and 6.6 m lie beyond the outer wheels of the longest built-in car), which
is what makes the scheme accurate. Its error against a long fixed track (a car's 8 loads at
300 km/h, 12 m, 20 shifts, against a fixed 60 m track with the same modes per metre): 0.10 %
of the peak vertical rail deflection under the wheels, 0.08 % lateral, 0.26 % roll, constant in
time (the static difference of the two segment lengths, not an accumulation over shifts). A
shift costs ~35 us, once every 0.6 m (every 72 steps at 300 km/h).

Kernel cost: at the sleepers ``sin(k pi j / n_bays)`` repeats with period 2 n_bays (mirrored),
so the modal coordinates are first gathered onto S folded coefficients and the rail-sleeper
coupling costs S x S per beam (two BLAS matrix products), whatever the number of modes. The
modal sums under the wheels (rail motion, wheel loads) run the four wheels of a rail side by
side, each wheel's sine recurrence and running sums in the order of one wheel alone (identical
values, a third of the time). At the default size (835 DOF) one derivative evaluation is ~24 us
and the rail motion under 8 wheels ~7 us on the 2-core 2.0 GHz Xeon of 2026-12-17
(``benchmarks/bench_track.py``: ~28 us per step in all; the first session's faster machine
took ~17 and ~4.5 us before these changes). The cost grows about as the square of the segment
length: a vehicle shorter than the default's 21.6 m of wheels can run on a shorter segment with
the same modes per metre (:meth:`FlexibleTrackParams.on_segment`, :func:`shortest_segment`,
a scenario's ``track.segment_length_m``; the C62 wagon's 25.2 m).

Discretisation (defaults: L = 36 m, 60 bays, 59 sleepers; 90 lateral, 60 vertical, 120 torsion
modes per rail), against an independent finite-element solution of the same track
(``tests/physics/test_flexible_track.py``; over a sleeper / mid-bay): static point flexibility
vertical -0.7 % / -1.3 %, lateral -0.4 % / -1.7 %, torsion -3.2 % / -7.5 %. Bending converges
as 1/N^3; torsion as 1/N (a point torque puts a kink in the twist), so the rail's torsional
point flexibility is the least converged (N_t = 480 gets within 2 %; each torsion mode costs
like a bending one). The vertical count is held at L/a: it makes mode 60 the pinned-pinned
mode exactly, and 88 or more vertical modes would break the stability limit at 1e-4 s.

Numbers (default CHN60 track, ``tests/physics/test_flexible_track.py``): 70 kN on one rail
deflects it 0.804 mm (0.866 mm without the ballast shear coupling, against 0.873 mm for the
Winkler beam on pad + ballast + subgrade in series: -0.9 %); 30 kN laterally on both rails,
0.992-0.996 mm against Winkler's 1.000 mm (-0.8 %/-0.4 %, roll-over lever off); pinned-pinned
frequencies 1442 Hz vertical (Euler; Timoshenko and measurements give ~1 kHz), 582 Hz lateral,
681 Hz torsion, exactly at beam theory (the modes' nodes sit on the pads) and as the peak of the
mid-bay receptance; first vertical track resonance 56.6 Hz (rail, sleepers and ballast on the
subgrade, in phase), equal to the infinite-wavelength unit cell's 56.6 Hz (a two-mass model
gives 51 Hz). Mode k = L/a of each beam has its nodes on every pad and no damping at all (Zhai's
rails have no material damping): after a blow those modes ring on.

Integration: :func:`zhai_step` (Zhai's explicit two-step, psi = phi = 0.5), and
:func:`advance_track` that runs the track alone under moving constant loads (tests, benchmark).
The coupled vehicle-track run belongs in ``vtenv/physics/solver.py``: per step, rail motion
under the wheels (:func:`rail_motion_at_wheels`) -> contact -> loads on the rails (minus the
forces on the wheels) -> :func:`track_derivatives` -> :func:`zhai_step` on the track state ->
:func:`follow_vehicle`.

Stable at dt = 1e-4 s: Zhai's method with psi = phi = 1/2 is, for the positions, exactly the
central difference (x_{n+1} - 2 x_n + x_{n-1} = dt^2 a_n), stable for omega dt < 2; the highest
track frequency at the default size is the vertical pinned-pinned mode, omega dt = 0.91 (a test
couples 8 wheel masses on Hertz springs at 300 km/h and stays stable).

Code, by what it does: the parameters and the state layout in ``flexible_params.py``, the
jitted kernels in ``flexible_kernels.py``, the set-up of the kernel arrays
(:class:`FlexibleTrack`, :func:`shift_matrix`) here; every public name of the three is
importable from this module.
"""

from __future__ import annotations

import math

import numpy as np

from vtenv.physics.track.flexible_kernels import (
    advance_track,
    first_non_finite,
    follow_vehicle,
    new_wheel_sines,
    rail_motion_at,
    rail_motion_at_wheels,
    rail_slope_at,
    shift_segment,
    track_derivatives,
    track_energy,
    zhai_step,
)
from vtenv.physics.track.flexible_params import (
    BEAM_LATERAL,
    BEAM_TORSION,
    BEAM_VERTICAL,
    CONFIG_DIR,
    N_BEAMS,
    N_WHEELS,
    RAIL_LOAD_LATERAL,
    RAIL_LOAD_MOMENT,
    RAIL_LOAD_SIZE,
    RAIL_LOAD_VERTICAL,
    SEG_ORIGIN,
    SEG_SHIFTS,
    SEG_SIZE,
    SEGMENT_MARGIN_M,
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
    TP_SIZE,
    TP_SLEEPER_CH,
    TP_SLEEPER_INERTIA,
    TP_SLEEPER_KH,
    TP_SLEEPER_MASS,
    TP_SPACING,
    TP_SUBGRADE_C,
    TP_SUBGRADE_K,
    Ballast,
    Fastener,
    FlexibleTrackParams,
    Rail,
    Segment,
    Sleeper,
    Subgrade,
    TrackLayout,
    load_track,
    shortest_segment,
    track_from_dict,
)

__all__ = [
    "BEAM_LATERAL",
    "BEAM_TORSION",
    "BEAM_VERTICAL",
    "Ballast",
    "CONFIG_DIR",
    "Fastener",
    "FlexibleTrack",
    "FlexibleTrackParams",
    "N_BEAMS",
    "N_WHEELS",
    "RAIL_LOAD_LATERAL",
    "RAIL_LOAD_MOMENT",
    "RAIL_LOAD_SIZE",
    "RAIL_LOAD_VERTICAL",
    "Rail",
    "SEGMENT_MARGIN_M",
    "SEG_ORIGIN",
    "SEG_SHIFTS",
    "SEG_SIZE",
    "Segment",
    "Sleeper",
    "Subgrade",
    "TP_BALLAST_C",
    "TP_BALLAST_K",
    "TP_BALLAST_MASS",
    "TP_LENGTH",
    "TP_PAD_CH",
    "TP_PAD_CR",
    "TP_PAD_CV",
    "TP_PAD_KH",
    "TP_PAD_KR",
    "TP_PAD_KV",
    "TP_PAD_LEVER",
    "TP_SEAT",
    "TP_SHEAR_C",
    "TP_SHEAR_K",
    "TP_SIZE",
    "TP_SLEEPER_CH",
    "TP_SLEEPER_INERTIA",
    "TP_SLEEPER_KH",
    "TP_SLEEPER_MASS",
    "TP_SPACING",
    "TP_SUBGRADE_C",
    "TP_SUBGRADE_K",
    "TrackLayout",
    "advance_track",
    "first_non_finite",
    "follow_vehicle",
    "load_track",
    "new_wheel_sines",
    "rail_motion_at",
    "rail_motion_at_wheels",
    "rail_slope_at",
    "shift_matrix",
    "shift_segment",
    "shortest_segment",
    "track_derivatives",
    "track_energy",
    "track_from_dict",
    "zhai_step",
]


# ================================================================================================
# Set-up: the kernel arrays
# ================================================================================================


def shift_matrix(length: float, shift: float, n_modes: int) -> np.ndarray:
    """Least-squares re-projection of simply supported modes onto a segment moved by ``shift``.

    ``P[k, l] = (2/L) int_0^{L-d} sin(k pi x / L) sin(l pi (x + d) / L) dx`` (k, l = 1..N): the
    new modal coordinates ``P @ q`` represent ``w(x + d)`` over the overlap and zero beyond. The
    backward shift is the transpose.
    """
    L, d = float(length), float(shift)
    k = np.arange(1, n_modes + 1, dtype=float)[:, None] * math.pi / L
    m = np.arange(1, n_modes + 1, dtype=float)[None, :] * math.pi / L
    X = L - d

    def integral_cos(alpha, c):
        # int_0^X cos(alpha x + c) dx, elementwise, alpha may be 0
        out = np.empty(np.broadcast(alpha, c).shape)
        alpha, c = np.broadcast_arrays(alpha, c)
        small = np.abs(alpha) < 1e-14
        out[small] = X * np.cos(c[small])
        a, cc = alpha[~small], c[~small]
        out[~small] = (np.sin(a * X + cc) - np.sin(cc)) / a
        return out

    # sin(kx) sin(m(x+d)) = 1/2 [cos((k-m)x - m d) - cos((k+m)x + m d)]
    return (integral_cos(k - m, -m * d) - integral_cos(k + m, m * d)) / L


class FlexibleTrack:
    """Set-up of the flexible track's kernel arrays from :class:`FlexibleTrackParams`.

    Attributes used by callers: ``layout`` (:class:`TrackLayout`), ``model`` (the tuple of
    arrays every kernel takes), ``shift_model`` (the segment-shift projections), ``work`` (the
    kernels' scratch arrays, one set per track), ``n_dof``, ``length``, ``spacing``,
    ``sleeper_x`` (segment coordinates of the sleepers) and ``mass`` (the diagonal of the mass
    matrix of the state: 1 for the unit-mass rail modes, then sleeper and ballast masses).
    """

    def __init__(self, params: FlexibleTrackParams):
        self.params = p = params
        s = p.n_sleepers
        self.layout = lay = TrackLayout(p.segment.modes, s)
        n = lay.max_modes
        self.n_dof = lay.n_dof
        self.length = L = float(p.segment.length)
        self.spacing = a = float(p.sleeper.spacing)
        self.sleeper_x = a * np.arange(1, s + 1, dtype=float)
        k = np.arange(1, n + 1, dtype=float)
        # At the sleepers (x_j = j L / n_bays) mode k takes the values of mode k mod 2 n_bays
        # folded into 1..n_bays - 1 (sin(k pi j / n_bays) repeats, mirrored, with period
        # 2 n_bays; k = n_bays, 2 n_bays, ... vanish): the kernels gather the modal coordinates
        # onto these S folded coefficients, so the cost per beam is S x S whatever the modes.
        bays = p.n_bays
        i = np.arange(1, s + 1, dtype=float)
        self.sin_ks = np.ascontiguousarray(np.sin(np.outer(i, self.sleeper_x) * math.pi / L))
        self.sin_sk = np.ascontiguousarray(self.sin_ks.T)
        self.fold_index = np.full((N_BEAMS, n), -1, dtype=np.int64)
        self.fold_sign = np.zeros((N_BEAMS, n))
        for beam in range(N_BEAMS):
            for kk in range(1, lay.modes[beam] + 1):
                m = kk % (2 * bays)
                if m in (0, bays):
                    continue
                if m < bays:
                    self.fold_index[beam, kk - 1], self.fold_sign[beam, kk - 1] = m - 1, 1.0
                else:
                    self.fold_index[beam, kk - 1] = 2 * bays - m - 1
                    self.fold_sign[beam, kk - 1] = -1.0
        r = p.rail
        mu = np.array([r.mass, r.mass, r.polar_inertia])
        self.scale = np.sqrt(2.0 / (mu * L))
        wave = k * math.pi / L
        self.omega2 = np.ascontiguousarray(
            np.vstack(
                [
                    r.modulus * r.inertia_lateral / r.mass * wave**4,
                    r.modulus * r.inertia_vertical / r.mass * wave**4,
                    r.torsional_stiffness / r.polar_inertia * wave**2,
                ]
            )
        )
        tp = np.zeros(TP_SIZE)
        f, sl, b, g = p.fastener, p.sleeper, p.ballast, p.subgrade
        tp[TP_LENGTH], tp[TP_SPACING] = L, a
        tp[TP_PAD_KV], tp[TP_PAD_CV], tp[TP_PAD_KH], tp[TP_PAD_CH] = f.kv, f.cv, f.kh, f.ch
        tp[TP_PAD_KR], tp[TP_PAD_CR], tp[TP_PAD_LEVER] = f.kr, f.cr, f.lateral_lever
        tp[TP_SEAT] = sl.rail_seat_half_distance
        tp[TP_SLEEPER_MASS], tp[TP_SLEEPER_INERTIA] = sl.mass, sl.roll_inertia
        tp[TP_SLEEPER_KH], tp[TP_SLEEPER_CH] = sl.lateral_stiffness, sl.lateral_damping
        tp[TP_BALLAST_MASS], tp[TP_BALLAST_K], tp[TP_BALLAST_C] = b.mass, b.stiffness, b.damping
        tp[TP_SHEAR_K], tp[TP_SHEAR_C] = b.shear_stiffness, b.shear_damping
        tp[TP_SUBGRADE_K], tp[TP_SUBGRADE_C] = g.stiffness, g.damping
        self.tp = tp
        self.beams = lay.beam_table()
        # P (forward shift) for the largest count; a beam with fewer modes uses its leading block
        self.shift_forward = np.ascontiguousarray(shift_matrix(L, a, n))
        self.shift_backward = np.ascontiguousarray(self.shift_forward.T)
        self.model = (self.sin_ks, self.sin_sk, self.scale, self.omega2, self.tp, self.beams,
                      self.fold_index, self.fold_sign)  # fmt: skip
        self.shift_model = (self.shift_forward, self.shift_backward)
        self.work = self.new_work()
        mass = np.ones(self.n_dof)
        mass[lay.sleeper_vertical] = sl.mass
        mass[lay.sleeper_lateral] = sl.mass
        mass[lay.sleeper_roll] = sl.roll_inertia
        mass[lay.ballast(0)] = b.mass
        mass[lay.ballast(1)] = b.mass
        self.mass = mass
        self._linear = None

    def head_mobility(self) -> tuple[float, float, float]:
        """Bounds on the rail's instantaneous mobility under a point load (lateral and vertical
        1/kg, roll 1/(kg m^2)): the acceleration per newton (newton metre) at the load point is
        sum_k phi_k(x)^2 over the unit-mass modes, at most the number of modes times
        2 / (mu L). The creep relaxation's stability floor uses it (contact/wheel.py)."""
        modes = self.layout.modes
        return tuple(float(modes[b] * self.scale[b] ** 2) for b in range(N_BEAMS))

    def new_work(self):
        """Scratch arrays for the kernels (one set per concurrently used track)."""
        s, n = self.layout.n_sleepers, self.layout.max_modes
        return (np.zeros((12, s)), np.zeros((6, s)), np.zeros((6, n)), new_wheel_sines(n),
                np.zeros((12, s)), np.zeros((6, s)))  # fmt: skip

    def new_state(self):
        """Zeroed (q, qd, acc, acc_prev): the track at rest in its static equilibrium."""
        z = np.zeros(self.n_dof)
        return z.copy(), z.copy(), z.copy(), z.copy()

    @staticmethod
    def new_segment(origin: float = 0.0) -> np.ndarray:
        """The moving segment's state (``SEG_*``): x = 0 of the segment at track coordinate
        ``origin`` (m)."""
        seg = np.zeros(SEG_SIZE)
        seg[SEG_ORIGIN] = origin
        return seg

    def derivatives(self, q, qd, loads=None, wheel_x=None):
        """Accelerations for a state (a Python convenience around :func:`track_derivatives`)."""
        loads = np.zeros((N_WHEELS, RAIL_LOAD_SIZE)) if loads is None else np.asarray(loads, float)
        if wheel_x is None:
            wheel_x = np.full(N_WHEELS, 0.5 * self.length)
        out = np.zeros(self.n_dof)
        track_derivatives(np.ascontiguousarray(q, float), np.ascontiguousarray(qd, float),
                          np.ascontiguousarray(loads), np.ascontiguousarray(wheel_x, float), out,
                          self.model, self.work)  # fmt: skip
        return out

    # --- linear analysis (set-up and tests; numpy) ---------------------------------------------

    def linear_matrices(self):
        """(M, C, K) of the assembled linear track, probed column by column from the kernel.

        ``M`` is diagonal; K and C come out symmetric exactly when every force has its reaction
        (a test holds this). Cached.
        """
        if self._linear is None:
            n = self.n_dof
            zero = np.zeros(n)
            K = np.empty((n, n))
            C = np.empty((n, n))
            unit = np.zeros(n)
            for i in range(n):
                unit[i] = 1.0
                K[:, i] = -self.mass * self.derivatives(unit, zero)
                C[:, i] = -self.mass * self.derivatives(zero, unit)
                unit[i] = 0.0
            self._linear = (np.diag(self.mass), C, K)
        return self._linear

    def load_vector(self, side_index: int, x: float, component: int) -> np.ndarray:
        """Generalised force of a unit rail load (``RAIL_LOAD_*`` component) at x (m)."""
        loads = np.zeros((N_WHEELS, RAIL_LOAD_SIZE))
        loads[side_index, component] = 1.0
        zero = np.zeros(self.n_dof)
        return self.mass * self.derivatives(zero, zero, loads, np.full(N_WHEELS, x))

    def output_vector(self, side_index: int, x: float, component: int) -> np.ndarray:
        """Row vector c with ``c @ q`` the rail's lateral / vertical / roll (``BEAM_*``) at x;
        equal to :meth:`load_vector` (reciprocity)."""
        out = np.zeros(self.n_dof)
        sl = self.layout.rail(side_index, component)
        k = np.arange(1, sl.stop - sl.start + 1)
        out[sl] = self.scale[component] * np.sin(k * math.pi * x / self.length)
        return out

    def static_state(self, loads, wheel_x) -> np.ndarray:
        """Static displacement ``q`` of the track under constant wheel loads (dense solve)."""
        _, _, K = self.linear_matrices()
        zero = np.zeros(self.n_dof)
        return np.linalg.solve(K, self.mass * self.derivatives(zero, zero, loads, wheel_x))

    def receptance(self, frequencies, side_index, x, component, out_side=None, out_x=None,
                   out_component=None):  # fmt: skip
        """Receptance (m/N, rad/(N m), ...) of the rail at (out_side, out_x, out_component) to a
        harmonic rail load at (side_index, x, component), at each frequency (Hz)."""
        M, C, K = self.linear_matrices()
        out_side = side_index if out_side is None else out_side
        out_x = x if out_x is None else out_x
        out_component = component if out_component is None else out_component
        f = self.load_vector(side_index, x, component)
        c = self.output_vector(out_side, out_x, out_component)
        result = np.empty(len(frequencies), dtype=complex)
        for i, hz in enumerate(frequencies):
            w = 2 * math.pi * hz
            result[i] = c @ np.linalg.solve(K - w * w * M + 1j * w * C, f)
        return result

    def point_receptance_matrix(self, frequency, side_index, x) -> np.ndarray:
        """3 x 3 receptance at one rail point between the ``RAIL_LOAD_*`` components (lateral
        force, vertical force, moment) and the rail's (lateral, vertical, roll); Hz, m."""
        return self.point_receptance_matrices(frequency, [(side_index, x)])[0]

    def point_receptance_matrices(self, frequency, points) -> np.ndarray:
        """:meth:`point_receptance_matrix` at several (side_index, x) points, one factorisation:
        an array (len(points), 3, 3)."""
        import scipy.linalg

        M, C, K = self.linear_matrices()
        w = 2 * math.pi * frequency
        D = K - w * w * M + 1j * w * C if frequency else K
        F = np.column_stack(
            [self.load_vector(s, x, c) for s, x in points for c in range(RAIL_LOAD_SIZE)]
        )
        X = scipy.linalg.lu_solve(scipy.linalg.lu_factor(D), F)
        out = np.empty((len(points), RAIL_LOAD_SIZE, RAIL_LOAD_SIZE), dtype=X.dtype)
        for i, (s, x) in enumerate(points):
            O = np.vstack([self.output_vector(s, x, c) for c in range(RAIL_LOAD_SIZE)])
            out[i] = O @ X[:, RAIL_LOAD_SIZE * i : RAIL_LOAD_SIZE * (i + 1)]
        return out
