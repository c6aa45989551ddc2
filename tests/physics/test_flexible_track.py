"""Flexible ballasted track: config, action-reaction, statics against beam theory and an
independent FE model, pinned-pinned and track resonances, energy, the moving segment, coupling."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from vtenv._jit import njit
from vtenv.config.loader import read_yaml
from vtenv.physics.contact import layout as CL
from vtenv.physics.track import flexible as F

P_WHEEL = 70.0e3  # N, static wheel load
DT = 1.0e-4
V_300 = 300.0 / 3.6
#: wheel positions relative to the car centre (Chinese passenger car: 9 m, 1.25 m), 1L..4R
CAR_WHEELS = np.repeat([10.25, 7.75, -7.75, -10.25], 2)


@pytest.fixture(scope="module")
def params():
    return F.load_track()


@pytest.fixture(scope="module")
def track(params):
    return F.FlexibleTrack(params)


@pytest.fixture(scope="module")
def eigen(track):
    """Undamped modes of the default track: (omega rad/s, mass-normalised vectors)."""
    M, _, K = track.linear_matrices()
    w2, vecs = scipy.linalg.eigh(K, M)
    return np.sqrt(w2), vecs


def static_at(track, side_index, x, component, load):
    """Rail (lateral, vertical, roll) at x under one static rail load at x."""
    loads = np.zeros((8, 3))
    loads[side_index, component] = load
    q = track.static_state(loads, np.full(8, x))
    out = np.zeros(CL.RS_STATE_SIZE)
    F.rail_motion_at(q, np.zeros_like(q), 1.0 if side_index == 0 else -1.0, x, out, track.model)
    return out[:3]


def winkler(k_support, spacing, EI, load):
    """Deflection under a point load of an infinite beam on a Winkler foundation."""
    k = k_support / spacing
    beta = (k / (4.0 * EI)) ** 0.25
    return load * beta / (2.0 * k)


# --- configuration and layout -------------------------------------------------------------------


def test_default_config_values_and_strict_loader(params, tmp_path):
    assert params.rail.mass == 60.64 and params.fastener.kv == 6.0e7
    assert params.ballast.shear_stiffness == 7.84e7 and params.subgrade.damping == 3.1e4
    assert params.segment.modes == (90, 60, 120) and params.n_sleepers == 59
    data = read_yaml(F.CONFIG_DIR / "chn60_ballasted.yaml")
    bad = dict(data, ballast=dict(data["ballast"], shaer_stiffness=1.0))
    with pytest.raises(ValueError, match="ballast.shaer_stiffness"):
        F.track_from_dict(bad)
    missing = dict(data, rail={k: v for k, v in data["rail"].items() if k != "modulus"})
    with pytest.raises(ValueError, match="rail.modulus"):
        F.track_from_dict(missing)
    with pytest.raises(ValueError, match="fastener.kv"):
        F.track_from_dict(dict(data, fastener=dict(data["fastener"], kv=-1.0)))
    with pytest.raises(ValueError, match="whole number"):
        F.track_from_dict(dict(data, segment=dict(data["segment"], length=36.1)))
    with pytest.raises(ValueError, match="modes_vertical"):
        F.track_from_dict(dict(data, segment=dict(data["segment"], modes_vertical=0)))
    with pytest.raises(ValueError, match="not a file and not a built-in"):
        F.load_track("no_such_track")


def test_layout(track):
    lay = track.layout
    assert lay.n_dof == 2 * (90 + 60 + 120) + 5 * 59 == track.n_dof
    assert lay.rail(0, F.BEAM_VERTICAL) == slice(90, 150)
    assert lay.rail(1, F.BEAM_LATERAL).start == 270
    assert lay.name(lay.rail(1, F.BEAM_TORSION).start + 2) == "right.torsion.mode3"
    assert lay.name(lay.sleeper_roll.start) == "sleeper1.roll"
    assert lay.name(lay.ballast(1).stop - 1) == "ballast_right59"
    assert lay.ballast(1).stop == lay.n_dof


# --- action and reaction, the kernel against its linear matrices ------------------------------


def test_stiffness_and_damping_symmetric_and_reciprocal(track):
    M, C, K = track.linear_matrices()
    assert np.max(np.abs(K - K.T)) <= 1e-12 * np.max(np.abs(K))
    assert np.max(np.abs(C - C.T)) <= 1e-12 * np.max(np.abs(C))
    assert np.all(np.diag(M) > 0)
    np.linalg.cholesky(K)  # positive definite: the track stands on its own
    assert np.min(np.linalg.eigvalsh(C)) > -1e-9 * np.max(np.abs(C))  # dampers only dissipate
    for side in (0, 1):
        for comp in range(3):
            np.testing.assert_allclose(
                track.load_vector(side, 13.37, comp), track.output_vector(side, 13.37, comp),
                rtol=0.0, atol=1e-11 * math.sqrt(2 / (0.2929 * 36.0)),
            )  # fmt: skip


def test_derivatives_linear_in_state_and_loads(track):
    rng = np.random.default_rng(4)
    M, C, K = track.linear_matrices()
    q = rng.normal(size=track.n_dof) * 1e-5
    qd = rng.normal(size=track.n_dof) * 1e-3
    loads = rng.normal(size=(8, 3)) * np.array([1e4, 5e4, 1e3])
    wheel_x = rng.uniform(1.0, track.length - 1.0, size=8)
    force = sum(
        loads[w, c] * track.load_vector(w % 2, wheel_x[w], c) for w in range(8) for c in range(3)
    )
    expected = (force - K @ q - C @ qd) / track.mass
    got = track.derivatives(q, qd, loads, wheel_x)
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9 * np.max(np.abs(expected)))


def test_mirror_symmetry(track):
    """A load on the right rail gives the mirror image of the same load on the left."""
    out = {}
    for side_index, sign in ((0, 1.0), (1, -1.0)):
        loads = np.zeros((8, 3))
        loads[side_index] = (sign * 2.0e4, -7.0e4, sign * 500.0)  # mirror: Y and roll flip
        q = track.static_state(loads, np.full(8, 18.2))
        motion = np.zeros(6)
        F.rail_motion_at(q, q * 0, sign, 18.2, motion, track.model)
        out[side_index] = motion[:3] * np.array([sign, 1.0, sign])
    np.testing.assert_allclose(out[0], out[1], rtol=1e-10)


def test_rail_motion_slope_and_outside_loads(track):
    rng = np.random.default_rng(2)
    q = rng.normal(size=track.n_dof) * 1e-6
    qd = rng.normal(size=track.n_dof) * 1e-4
    out = np.zeros(6)
    for side_index, side in ((0, 1.0), (1, -1.0)):
        F.rail_motion_at(q, qd, side, 7.7, out, track.model)
        for c in range(3):
            row = track.output_vector(side_index, 7.7, c)
            assert out[c] == pytest.approx(row @ q, rel=1e-10)
            assert out[CL.RS_LATERAL_RATE + c] == pytest.approx(row @ qd, rel=1e-10)
        slope = np.zeros(3)
        F.rail_slope_at(q, side, 7.7, slope, track.model)
        plus, minus = np.zeros(6), np.zeros(6)
        F.rail_motion_at(q, qd, side, 7.7 + 1e-6, plus, track.model)
        F.rail_motion_at(q, qd, side, 7.7 - 1e-6, minus, track.model)
        np.testing.assert_allclose(slope, (plus[:3] - minus[:3]) / 2e-6, rtol=1e-5)
    acc = np.zeros(track.n_dof)
    loads = np.zeros((8, 3))
    loads[3, 1] = -1.0
    wheel_x = np.full(8, 10.0)
    wheel_x[3] = track.length + 0.1
    assert F.track_derivatives(q, qd, loads, wheel_x, acc, track.model, track.work) == 1
    F.rail_motion_at(q, qd, 1.0, -0.5, out, track.model)
    assert not np.any(out)


# --- statics ------------------------------------------------------------------------------------


def test_static_vertical_deflection_matches_winkler_beam(params):
    """70 kN at mid-span: Winkler with pad + ballast + subgrade in series per sleeper. Winkler
    has no shear coupling between the ballast blocks, so the comparison switches it off."""
    p = params.replace("ballast", shear_stiffness=0.0, shear_damping=0.0)
    track = F.FlexibleTrack(p)
    k_series = 1.0 / (1 / p.fastener.kv + 1 / p.ballast.stiffness + 1 / p.subgrade.stiffness)
    EI = p.rail.modulus * p.rail.inertia_vertical
    w0 = winkler(k_series, p.sleeper.spacing, EI, P_WHEEL)  # 0.873 mm
    for x in (18.0, 18.3):  # over a sleeper, mid-bay
        w = -static_at(track, 0, x, F.RAIL_LOAD_VERTICAL, -P_WHEEL)[1]
        assert w == pytest.approx(w0, rel=0.05)
        assert w == pytest.approx(w0, rel=0.02)  # measured: -0.9 %


def test_static_lateral_deflection_matches_winkler_beam(params):
    """Equal lateral loads on both rails (a wheelset pushing the track): each rail has its pad
    in series with half the sleeper's lateral ballast restraint. Roll-over coupling off."""
    p = params.replace("fastener", lateral_lever=0.0)
    track = F.FlexibleTrack(p)
    k_series = 1.0 / (1 / p.fastener.kh + 2 / p.sleeper.lateral_stiffness)
    EI = p.rail.modulus * p.rail.inertia_lateral
    load = 30.0e3
    y0 = winkler(k_series, p.sleeper.spacing, EI, load)  # 0.99 mm
    for x in (18.0, 18.3):
        loads = np.zeros((8, 3))
        loads[0:2, F.RAIL_LOAD_LATERAL] = load
        q = track.static_state(loads, np.full(8, x))
        for side in (1.0, -1.0):
            out = np.zeros(6)
            F.rail_motion_at(q, q * 0, side, x, out, track.model)
            assert out[CL.RS_LATERAL] == pytest.approx(y0, rel=0.05)  # measured: -0.8 %, -0.4 %


def fe_reference(p, x_load, side_index, load, length=60.0, per_bay=10):
    """Independent static solution: both rails as fine Hermite beams (lateral, vertical) and
    linear torsion elements, on the same discrete supports (pads, rigid sleepers, ballast blocks
    with shear, subgrade), pinned at the far ends. Returns the loaded rail's (lat, vert, roll)."""
    a = p.sleeper.spacing
    n_el = int(round(length / a)) * per_bay
    h = length / n_el
    n_nodes = n_el + 1

    # per node and rail: v, v', w, w', theta
    def rdof(side, node, c):
        return (side * n_nodes + node) * 5 + c

    n_sl = int(round(length / a)) - 1
    base = 2 * n_nodes * 5

    def sdof(block, j):  # 0 Z_s, 1 Y_s, 2 phi_s, 3 ballast L, 4 ballast R
        return base + block * n_sl + j

    n = base + 5 * n_sl
    rows, cols, vals = [], [], []

    def add(idx, mat):
        for i, a_ in enumerate(idx):
            for j, b_ in enumerate(idx):
                rows.append(a_)
                cols.append(b_)
                vals.append(mat[i, j])

    def spring(coeffs, k):
        idx = [i for i, _ in coeffs]
        g = np.array([c for _, c in coeffs])
        add(idx, k * np.outer(g, g))

    r = p.rail
    hh = h * h
    kb = np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * hh, -6 * h, 2 * hh],
                   [-12, -6 * h, 12, -6 * h], [6 * h, 2 * hh, -6 * h, 4 * hh]]) / h**3  # fmt: skip
    kt = np.array([[1.0, -1.0], [-1.0, 1.0]]) / h
    for side in range(2):
        for e in range(n_el):
            add([rdof(side, e, 0), rdof(side, e, 1), rdof(side, e + 1, 0), rdof(side, e + 1, 1)],
                r.modulus * r.inertia_lateral * kb)  # fmt: skip
            add([rdof(side, e, 2), rdof(side, e, 3), rdof(side, e + 1, 2), rdof(side, e + 1, 3)],
                r.modulus * r.inertia_vertical * kb)  # fmt: skip
            add([rdof(side, e, 4), rdof(side, e + 1, 4)], r.torsional_stiffness * kt)
    f, s, b, g = p.fastener, p.sleeper, p.ballast, p.subgrade
    bseat = s.rail_seat_half_distance
    for j in range(n_sl):
        node = (j + 1) * per_bay
        spring([(sdof(1, j), 1.0)], s.lateral_stiffness)
        for side in range(2):
            sg = 1.0 if side == 0 else -1.0
            zs, ph, ys, zb = sdof(0, j), sdof(2, j), sdof(1, j), sdof(3 + side, j)
            spring([(rdof(side, node, 2), 1.0), (zs, -1.0), (ph, -sg * bseat)], f.kv)
            spring([(rdof(side, node, 0), 1.0), (rdof(side, node, 4), f.lateral_lever),
                    (ys, -1.0)], f.kh)  # fmt: skip
            spring([(rdof(side, node, 4), 1.0), (ph, -1.0)], f.kr)
            spring([(zs, 1.0), (ph, sg * bseat), (zb, -1.0)], b.stiffness)
            spring([(zb, 1.0)], g.stiffness)
            if j > 0:
                spring([(zb, 1.0), (sdof(3 + side, j - 1), -1.0)], b.shear_stiffness)
            if j in (0, n_sl - 1):
                spring([(zb, 1.0)], b.shear_stiffness)  # neighbour at rest beyond the end
    K = scipy.sparse.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()
    fixed = [rdof(side, node, c) for side in range(2) for node in (0, n_nodes - 1)
             for c in (0, 2, 4)]  # fmt: skip
    free = np.setdiff1d(np.arange(n), fixed)
    node = int(round(x_load / h))
    assert abs(node * h - x_load) < 1e-9
    rhs = np.zeros(n)
    out = []
    for c, component in (
        (0, F.RAIL_LOAD_LATERAL),
        (2, F.RAIL_LOAD_VERTICAL),
        (4, F.RAIL_LOAD_MOMENT),
    ):
        rhs[:] = 0.0
        rhs[rdof(side_index, node, c)] = load[component]
        u = np.zeros(n)
        u[free] = scipy.sparse.linalg.spsolve(K[free][:, free].tocsc(), rhs[free])
        out.append([u[rdof(side_index, node, 0)], u[rdof(side_index, node, 2)],
                    u[rdof(side_index, node, 4)]])  # fmt: skip
    return np.array(out)  # rows: load component, columns: response component


def test_static_point_flexibility_matches_discrete_support_fe(params, track):
    """The default model (shear-coupled ballast, roll-over lever, sleeper roll) against an
    independent FE discretisation of the same track. The modal series converges as 1/N^3 in
    bending and as 1/N in torsion (a point torque puts a kink in the twist), so the default
    modes leave the vertical within ~1.5 %, lateral ~2 %, torsion ~8 % too stiff (documented)."""
    unit = np.array([1.0, 1.0, 1.0])
    for x_fe, x in ((30.0, 18.0), (30.3, 18.3)):
        fe = fe_reference(params, x_fe, 0, unit)
        modal = np.array([static_at(track, 0, x, c, 1.0) for c in range(3)])
        assert modal[1, 1] == pytest.approx(fe[1, 1], rel=0.02)  # vertical / vertical
        assert modal[0, 0] == pytest.approx(fe[0, 0], rel=0.03)  # lateral / lateral
        assert modal[2, 2] == pytest.approx(fe[2, 2], rel=0.10)  # roll / moment
        assert modal[0, 2] == pytest.approx(fe[0, 2], rel=0.05)  # roll-over coupling
    w = -static_at(track, 0, 18.0, F.RAIL_LOAD_VERTICAL, -P_WHEEL)[1]
    assert 0.75e-3 < w < 0.85e-3  # 0.80 mm; shear between the blocks stiffens Winkler's 0.87


@pytest.mark.slow
def test_static_convergence_with_modes(params):
    """More modes converge to the FE solution (the 1/N torsion tail shrinks)."""
    fe = fe_reference(params, 30.3, 0, np.ones(3))
    track = F.FlexibleTrack(params.with_segment(36.0, (240, 80, 480)))
    modal = np.array([static_at(track, 0, 18.3, c, 1.0) for c in range(3)])
    assert modal[0, 0] == pytest.approx(fe[0, 0], rel=0.005)
    assert modal[2, 2] == pytest.approx(fe[2, 2], rel=0.03)


# --- frequencies --------------------------------------------------------------------------------


def pinned_pinned(p):
    a = p.sleeper.spacing
    r = p.rail
    return {
        F.BEAM_VERTICAL: (math.pi / a) ** 2 * math.sqrt(r.modulus * r.inertia_vertical / r.mass),
        F.BEAM_LATERAL: (math.pi / a) ** 2 * math.sqrt(r.modulus * r.inertia_lateral / r.mass),
        F.BEAM_TORSION: math.pi / a * math.sqrt(r.torsional_stiffness / r.polar_inertia),
    }


def test_pinned_pinned_modes_in_eigen_analysis(params, track, eigen):
    """Among the assembled model's modes, the one whose rail motion vanishes at the sleepers
    and peaks mid-bay is at the pinned-pinned frequency of beam theory, for each beam."""
    omega, vecs = eigen
    assert omega[-1] * DT < 2.0  # Zhai's method (psi = phi = 1/2) stable: omega dt < 2
    a = track.spacing
    at_sleepers = track.sleeper_x[10:-10]
    mid_bays = at_sleepers + 0.5 * a
    for beam, w_pp in pinned_pinned(params).items():
        rows_s = np.array([track.output_vector(0, x, beam) for x in at_sleepers])
        rows_m = np.array([track.output_vector(0, x, beam) for x in mid_bays])
        amp_s = np.sqrt(np.mean((rows_s @ vecs) ** 2, axis=0))
        amp_m = np.sqrt(np.mean((rows_m @ vecs) ** 2, axis=0))
        candidates = np.flatnonzero(amp_m > 1e-3 * amp_m.max())
        best = candidates[np.argmin(amp_s[candidates] / amp_m[candidates])]
        assert amp_s[best] < 1e-6 * amp_m[best]
        assert omega[best] == pytest.approx(w_pp, rel=1e-3)
    # f_pp: 1442 Hz vertical (Euler; ~1 kHz on real track, Timoshenko), 582 Hz lateral,
    # 681 Hz torsion
    assert pinned_pinned(params)[F.BEAM_VERTICAL] / (2 * math.pi) == pytest.approx(1442, rel=1e-3)


def test_pinned_pinned_peak_in_receptance(params):
    """The mid-bay point receptance peaks at f_pp; above a sleeper there is no peak there."""
    track = F.FlexibleTrack(params.with_segment(12.0, (30, 20, 40)))
    f_pp = pinned_pinned(params)[F.BEAM_VERTICAL] / (2 * math.pi)
    freqs = np.linspace(0.9 * f_pp, 1.1 * f_pp, 25) + 0.37  # avoid hitting f_pp exactly
    M, C, K = track.linear_matrices()
    points = (6.3, 6.0)  # mid-bay, over a sleeper
    loads = np.column_stack([track.load_vector(0, x, F.BEAM_VERTICAL) for x in points])
    outputs = np.vstack([track.output_vector(0, x, F.BEAM_VERTICAL) for x in points])
    H = np.array([np.diag(outputs @ np.linalg.solve(K - w * w * M + 1j * w * C, loads))
                  for w in 2 * math.pi * freqs])  # fmt: skip
    mid, over = np.abs(H[:, 0]), np.abs(H[:, 1])
    np.testing.assert_allclose(H[::8, 0], track.receptance(freqs[::8], 0, 6.3, 1), rtol=1e-9)
    peak = freqs[np.argmax(mid)]
    assert peak == pytest.approx(f_pp, rel=0.01)
    assert mid.max() > 5.0 * np.median(mid)
    assert over[np.argmax(mid)] < 2.0 * np.median(over)


def test_first_vertical_resonance(params, track, eigen):
    """The lowest vertical mode (both rails in phase, longest wavelength) sits where the
    infinite-wavelength unit cell puts it: rail over a bay, half sleeper, ballast block in a
    chain of pad, ballast and subgrade springs (shear springs idle), ~57 Hz."""
    p = params
    a = p.sleeper.spacing
    kp, kb, kf = p.fastener.kv, p.ballast.stiffness, p.subgrade.stiffness
    masses = [p.rail.mass * a, 0.5 * p.sleeper.mass, p.ballast.mass]
    K3 = np.array([[kp, -kp, 0], [-kp, kp + kb, -kb], [0, -kb, kb + kf]])
    w_cell = np.sqrt(scipy.linalg.eigh(K3, np.diag(masses), eigvals_only=True))
    M = track.linear_matrices()[0]
    omega, vecs = eigen
    lay = track.layout
    vert = np.zeros(track.n_dof, dtype=bool)
    for side in range(2):
        vert[lay.rail(side, F.BEAM_VERTICAL)] = True
        vert[lay.ballast(side)] = True
    vert[lay.sleeper_vertical] = True
    share = np.sum(M.diagonal()[:, None] * vecs**2 * vert[:, None], axis=0)
    first = np.flatnonzero(share > 0.99)[0]
    f_model = omega[first] / (2 * math.pi)
    f_cell = w_cell[0] / (2 * math.pi)
    assert 50.0 < f_cell < 150.0
    assert f_model == pytest.approx(f_cell, rel=0.02)  # measured +0.0 %
    # a two-mass model (rail over a bay on the pad; half sleeper and ballast block as one mass
    # on ballast and subgrade in series) puts it 10 % lower, at 51 Hz
    k_bf = 1 / (1 / kb + 1 / kf)
    K2 = np.array([[kp, -kp], [-kp, kp + k_bf]])
    w_two = np.sqrt(scipy.linalg.eigh(K2, np.diag([masses[0], masses[1] + masses[2]]),
                                      eigvals_only=True))  # fmt: skip
    assert f_model == pytest.approx(w_two[0] / (2 * math.pi), rel=0.15)


def test_first_lateral_resonance(params):
    """Laterally (roll-over lever off): both rails over a bay on their pads, the sleeper on the
    ballast's lateral restraint; the two-mass cell's lower frequency."""
    p = params.replace("fastener", lateral_lever=0.0)
    track = F.FlexibleTrack(p.with_segment(18.0, (30, 10, 10)))
    a = p.sleeper.spacing
    m2 = [2 * p.rail.mass * a, p.sleeper.mass]
    kh2, ks = 2 * p.fastener.kh, p.sleeper.lateral_stiffness
    K2 = np.array([[kh2, -kh2], [-kh2, kh2 + ks]])
    w_cell = np.sqrt(scipy.linalg.eigh(K2, np.diag(m2), eigvals_only=True))[0]
    M, _, K = track.linear_matrices()
    w2, vecs = scipy.linalg.eigh(K, M)
    lay = track.layout
    lat = np.zeros(track.n_dof, dtype=bool)
    for side in range(2):
        lat[lay.rail(side, F.BEAM_LATERAL)] = True
    lat[lay.sleeper_lateral] = True
    share = np.sum(M.diagonal()[:, None] * vecs**2 * lat[:, None], axis=0)
    first = np.flatnonzero(share > 0.99)[0]
    assert math.sqrt(w2[first]) == pytest.approx(w_cell, rel=0.02)


# --- dynamics -----------------------------------------------------------------------------------


def test_energy_decays_after_an_impulse(track):
    """A passive track, no load, after an impulsive blow at a rail point: the integrator's own
    energy (central-difference kinetic + x_n K x_{n+1} / 2, exactly conserved by Zhai's
    psi = phi = 1/2 without damping) never increases from step to step; the mechanical energy
    E = T + U, which oscillates by O((omega dt)^2) within a step pattern, decays window by
    window."""
    q, qd, acc, acc_prev = track.new_state()
    for comp, impulse in ((F.BEAM_LATERAL, 30.0), (F.BEAM_VERTICAL, 100.0), (F.BEAM_TORSION, 3.0)):
        qd += impulse * track.output_vector(0, 18.3, comp)
    loads = np.zeros((8, 3))
    wheel_x = np.full(8, 18.3)
    n = 2000
    energy = np.empty(n)
    shadow = np.empty(n)
    for i in range(n):
        kin, pot = F.track_energy(q, qd, track.model, track.work)
        energy[i] = kin + pot
        F.track_derivatives(q, qd, loads, wheel_x, acc, track.model, track.work)
        q_old = q.copy()
        F.zhai_step(DT, i == 0, q, qd, acc, acc_prev)
        # x_n K x_{n+1} / 2 = U(x_n + x_{n+1}) / 2 - (U(x_n) + U(x_{n+1})) / 2 ... by polarisation
        u_sum = F.track_energy(q + q_old, qd, track.model, track.work)[1]
        u_old = F.track_energy(q_old, qd, track.model, track.work)[1]
        u_new = F.track_energy(q, qd, track.model, track.work)[1]
        dq = (q - q_old) / DT
        shadow[i] = 0.5 * np.sum(track.mass * dq * dq) + 0.5 * (u_sum - u_old - u_new)
    steps = np.diff(shadow[1:])
    assert np.all(steps <= 1e-12 * shadow[1])
    assert np.mean(steps < 0.0) > 0.99
    # E = T + U over 10 ms windows decays, within the O((omega dt)^2) ripple of the rail modes
    # near the pinned-pinned frequency: those with nodes on (or near) the pads are undamped (or
    # barely damped; Zhai's rails have no material damping) and keep ~5 % of this mid-bay blow
    windows = energy[: n // 100 * 100].reshape(-1, 100).max(axis=1)
    assert np.all(np.diff(windows) <= 0.01 * windows[1:])
    assert windows[-1] < 0.1 * energy[0]


def run_car(track, params, centre0, move, loads, seconds, speed=V_300):
    q, qd, acc, acc_prev = track.new_state()
    segment = track.new_segment(0.0)
    wheel_s0 = centre0 + CAR_WHEELS
    q[:] = track.static_state(loads, wheel_s0)
    n = int(round(seconds / DT))
    rec = np.zeros((n, 8, CL.RS_STATE_SIZE))
    wheel_x = np.zeros(8)
    F.advance_track(n, DT, 0, q, qd, acc, acc_prev, loads, wheel_s0, speed, segment, move,
                    track.model, track.shift_model, track.work, wheel_x, 1, rec, 0)  # fmt: skip
    return rec, segment


def car_loads():
    loads = np.zeros((8, 3))
    loads[:, F.RAIL_LOAD_VERTICAL] = -P_WHEEL
    loads[:, F.RAIL_LOAD_LATERAL] = 8.0e3
    loads[:, F.RAIL_LOAD_MOMENT] = 300.0
    return loads


def test_moving_segment_matches_a_long_fixed_track(params, track):
    """A car's 8 constant loads at 300 km/h over 12 m: on the default 36 m segment that follows
    the car (20 shifts) and on a fixed 60 m track with the same modes per metre. The rail
    motion under every wheel agrees to a few parts in 1000 of its peak (measured: vertical
    0.10 %, lateral 0.08 %, roll 0.26 %), and the error does not grow with the shifts."""
    loads = car_loads()
    seconds = 12.0 / V_300
    short, seg = run_car(track, params, 18.0, True, loads, seconds)
    assert seg[F.SEG_SHIFTS] in (19, 20)  # the centre stays within one spacing of the car's
    assert seg[F.SEG_ORIGIN] == pytest.approx(0.6 * seg[F.SEG_SHIFTS])
    long_track = F.FlexibleTrack(params.with_segment(60.0, (150, 100, 200)))
    long, _ = run_car(long_track, params, 24.0, False, loads, seconds)  # 24 - 18 = 10 bays
    for comp, tol in ((CL.RS_VERTICAL, 0.005), (CL.RS_LATERAL, 0.005), (CL.RS_ROLL, 0.01)):
        err = np.abs(short[:, :, comp] - long[:, :, comp])
        peak = np.abs(long[:, :, comp]).max()
        assert err.max() < tol * peak
        half = err.shape[0] // 2
        assert err[half:].max() < 1.5 * err[:half].max() + 1e-12 * peak
    # and the loads do deflect the track as the static solution says (~0.8 mm under a wheel)
    assert -short[:, :, CL.RS_VERTICAL].mean() == pytest.approx(0.79e-3, rel=0.05)


def test_shift_matrix_and_shift_of_a_static_state(params, track):
    L, a, n = track.length, track.spacing, 40
    P = F.shift_matrix(L, a, n)
    nodes, weights = np.polynomial.legendre.leggauss(400)
    xs = 0.5 * (L - a) * (nodes + 1.0)
    weights = 0.5 * (L - a) * weights
    k = np.arange(1, n + 1)
    quad = (
        (2 / L)
        * (np.sin(np.outer(k, xs) * math.pi / L) * weights)
        @ np.sin(np.outer(k, xs + a) * math.pi / L).T
    )
    np.testing.assert_allclose(P, quad, atol=1e-12)
    # the static state of a load at x, shifted forward one sleeper, is the static state of the
    # same load at x - a on the new segment (to the projection's error)
    loads = np.zeros((8, 3))
    loads[0] = (1.0e4, -7.0e4, 200.0)
    x = 18.3
    q = track.static_state(loads, np.full(8, x))
    qd = np.zeros_like(q)
    acc_prev = np.zeros_like(q)
    seg = track.new_segment(5.0)
    F.shift_segment(True, q, qd, acc_prev, seg, track.model, track.shift_model, track.work)
    assert seg[F.SEG_ORIGIN] == pytest.approx(5.0 + a)
    ref = track.static_state(loads, np.full(8, x - a))
    under = np.zeros(6)
    F.rail_motion_at(ref, qd, 1.0, x - a, under, track.model)
    scale = np.abs(under[:3])
    for side in (1.0, -1.0):
        got, want = np.zeros(6), np.zeros(6)
        for xx in (x - a, x - a + 1.7):
            F.rail_motion_at(q, qd, side, xx, got, track.model)
            F.rail_motion_at(ref, qd, side, xx, want, track.model)
            assert np.all(np.abs(got[:3] - want[:3]) < 2e-3 * scale)
    F.shift_segment(False, q, qd, acc_prev, seg, track.model, track.shift_model, track.work)
    assert seg[F.SEG_ORIGIN] == pytest.approx(5.0) and seg[F.SEG_SHIFTS] == 0


@njit
def _hertz_run(n_steps, dt, q, qd, acc, acc_prev, zw, vw, zw_prev_acc, wheel_s0, speed,
               static_load, mass, g_hertz, segment, model, shift_model, work, wheel_x, loads,
               motion, rec_force):  # fmt: skip
    """8 wheel masses pressed down by their static load, on Hertz springs (the paper's G law)
    over the moving flexible track: the contact force acts down on the rail and up on the
    wheel (action and reaction). Zhai's method for both."""
    n_w = wheel_s0.shape[0]
    for n in range(n_steps):
        centre = 0.0
        for w in range(n_w):
            s_w = wheel_s0[w] + speed * n * dt
            centre += s_w
            wheel_x[w] = s_w - segment[0]
        F.rail_motion_at_wheels(q, qd, wheel_x, motion, model, work)
        for w in range(n_w):
            compression = motion[w, CL.RS_VERTICAL] - zw[w]
            force = (compression / g_hertz) ** 1.5 if compression > 0.0 else 0.0
            rec_force[n, w] = force
            loads[w, F.RAIL_LOAD_VERTICAL] = -force
            zw_prev_acc[1, w] = (force - static_load) / mass
        F.track_derivatives(q, qd, loads, wheel_x, acc, model, work)
        first = n == 0
        F.zhai_step(dt, first, q, qd, acc, acc_prev)
        F.zhai_step(dt, first, zw, vw, zw_prev_acc[1], zw_prev_acc[0])
        F.follow_vehicle(centre / n_w + speed * dt, q, qd, acc_prev, segment, model, shift_model,
                         work)  # fmt: skip


def test_stable_coupled_to_hertz_contact_at_1e_4(track):
    """A first coupling: 8 unsprung masses on Hertz contact springs at dt = 1e-4 s, 300 km/h,
    starting from the static state; contact forces stay near the static load."""
    static_load, mass, g_hertz = P_WHEEL, 1000.0, 5.135e-8  # G for r = 0.4575 m (paper eq 1)
    loads = np.zeros((8, 3))
    loads[:, F.RAIL_LOAD_VERTICAL] = -static_load
    wheel_s0 = 18.0 + CAR_WHEELS
    q, qd, acc, acc_prev = track.new_state()
    q[:] = track.static_state(loads, wheel_s0)
    motion = np.zeros((8, 6))
    F.rail_motion_at_wheels(q, qd, wheel_s0, motion, track.model, track.work)
    zw = motion[:, CL.RS_VERTICAL] - (static_load ** (2 / 3)) * g_hertz  # compressed statically
    vw = np.zeros(8)
    zacc = np.zeros((2, 8))
    n = 3000
    rec_force = np.zeros((n, 8))
    segment = track.new_segment(0.0)
    _hertz_run(n, DT, q, qd, acc, acc_prev, zw, vw, zacc, wheel_s0, V_300, static_load, mass,
               g_hertz, segment, track.model, track.shift_model, track.work, np.zeros(8), loads,
               motion, rec_force)  # fmt: skip
    assert np.all(np.isfinite(rec_force))
    assert segment[F.SEG_SHIFTS] > 30
    np.testing.assert_allclose(rec_force.mean(axis=0), static_load, rtol=0.01)
    assert np.all(np.abs(rec_force - static_load) < 0.15 * static_load)  # sleeper passing only


def test_first_non_finite_finds_the_first_nan_or_inf_of_either_array():
    q = np.random.default_rng(3).normal(size=835)
    qd = q.copy()
    assert F.first_non_finite(q, qd) == -1
    for bad in (np.nan, np.inf, -np.inf):
        for index in (0, 417, 834):
            broken = q.copy()
            broken[index] = bad
            assert F.first_non_finite(broken, qd) == index
            assert F.first_non_finite(q, broken) == index
    broken = q.copy()
    broken[[10, 20]] = (1.0e308, np.nan)  # large but finite, then NaN
    broken[5] = 5.0e-324  # subnormal: finite
    assert F.first_non_finite(broken, qd) == 20
