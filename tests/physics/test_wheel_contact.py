"""One wheel's full contact: normal force, creepage kinematics, creep forces, resultants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from vtenv import contact as api
from vtenv.physics.contact import layout as L
from vtenv.physics.contact.characteristics import rigid_contact
from vtenv.physics.contact.model import ContactModel
from vtenv.physics.contact.pair import LEFT, RIGHT, mount

SPEED = 40.0  # m/s
WHEEL_LOAD = 70e3  # N, a loaded passenger or high-speed car wheel


@pytest.fixture(scope="module")
def s1002():
    return mount("S1002", "UIC60", "1/40", nominal_radius=0.46)


def state(**values):
    ws = np.zeros(L.WS_STATE_SIZE)
    for name, value in values.items():
        ws[getattr(L, "WS_" + name.upper())] = value
    return ws


def rail(**values):
    rs = np.zeros(L.RS_STATE_SIZE)
    for name, value in values.items():
        rs[getattr(L, "RS_" + name.upper())] = value
    return rs


def loaded_state(pair, side, params, lateral=0.0, load=WHEEL_LOAD):
    """Wheelset state (rigid-contact roll, lowered) at which this wheel carries ``load``."""
    rigid = rigid_contact(pair, lateral)

    def excess(drop):
        ws = state(lateral=lateral, vertical=rigid.vertical - drop, roll=rigid.roll)
        return pair.contact(side, SPEED, ws, rail(), params)[1][L.LOAD_FZ] - load

    drop = brentq(excess, 1e-9, 1e-3, xtol=1e-14)
    return state(lateral=lateral, vertical=rigid.vertical - drop, roll=rigid.roll)


def primary(patch):
    return patch[int(np.argmax(patch[:, L.NORMAL_FORCE]))]


def test_hertz_and_paper_G_compression(s1002):
    """Normal approach at a 70 kN wheel load, Hertz from the local curvatures vs the paper's LM
    G law (eq 1). The two are both N^(2/3) laws, so their ratio is load-independent.

    Centred (y = 0) the S1002/UIC60 1:40 contact lies in the outer of its two near-equal gap
    minima, where S1002's concave tread (h'' = 3.1 1/m, R ~ 320 mm, EN 13715's polynomial) sits
    on UIC60's R300 crown: nearly conformal (B ~ 0.38 1/m), so Hertz gives ~27 % less approach
    than the LM fit. Past the contact-point jump (|y| >= 0.3 mm) the contact is on the
    inner minimum with a rounder relative curvature and the two agree within 15 %.
    """
    hertz = ContactModel(normal="hertz").params(0.46)
    paper = ContactModel(normal="paper_g").params(0.46)
    ratios = {}
    for y in (0.0, 0.0003, 0.001, 0.002, 0.003):
        approach = []
        for params in (hertz, paper):
            ws = loaded_state(s1002, LEFT, params, lateral=y)
            patch, load = s1002.contact(LEFT, SPEED, ws, rail(), params)
            assert load[L.LOAD_FZ] == pytest.approx(WHEEL_LOAD, rel=1e-9)
            approach.append(primary(patch)[L.NORMAL_APPROACH])
        ratios[y] = approach[0] / approach[1]
    assert ratios[0.0] == pytest.approx(0.73, abs=0.03)
    for y in (0.0003, 0.001, 0.002, 0.003):
        assert abs(ratios[y] - 1.0) < 0.15, (y, ratios[y])
    # the paper's G at R = 0.46 m: delta = G N^(2/3)
    g = 4.57e-8 * 0.46**-0.149
    assert paper[L.CP_PAPER_G] == pytest.approx(g, rel=1e-12)


def test_static_load_is_symmetric_and_vertical(s1002):
    params = ContactModel().params(0.46)
    ws = loaded_state(s1002, LEFT, params)
    pl, left = s1002.contact(LEFT, SPEED, ws, rail(), params)
    pr, right = s1002.contact(RIGHT, SPEED, ws, rail(), params)
    assert left[L.LOAD_FZ] == pytest.approx(right[L.LOAD_FZ], rel=1e-12)
    assert left[L.LOAD_FY] == pytest.approx(-right[L.LOAD_FY], rel=1e-9, abs=1e-9)
    assert left[L.LOAD_FX] == pytest.approx(right[L.LOAD_FX], rel=1e-9, abs=1e-9)
    assert left[L.LOAD_MX] == pytest.approx(-right[L.LOAD_MX], rel=1e-9)
    assert left[L.LOAD_MZ] == pytest.approx(-right[L.LOAD_MZ], rel=1e-9, abs=1e-9)
    # the normal leans with the contact angle: lateral component N sin(gamma) inwards
    patch = primary(pl)
    n = patch[L.NORMAL_FORCE]
    assert patch[L.FORCE_Z] == pytest.approx(
        n * math.cos(patch[L.CONTACT_ANGLE])
        + patch[L.CREEP_FORCE_Y] * math.sin(patch[L.CONTACT_ANGLE]),
        rel=1e-12,
    )


def test_full_contact_is_mirror_symmetric(s1002):
    params = ContactModel().params(0.46)
    ws = loaded_state(s1002, LEFT, params, lateral=0.002)
    ws[L.WS_YAW] = 2e-3
    ws[L.WS_LATERAL_RATE] = 0.05
    ws[L.WS_YAW_RATE] = 0.02
    ws[L.WS_ROLL_RATE] = 0.01
    ws[L.WS_VERTICAL_RATE] = 0.003
    ws[L.WS_SPIN_RATE] = 0.4
    rs = rail(lateral=1e-4, vertical=-2e-5, roll=1e-3, lateral_rate=0.01, roll_rate=0.05)
    mirror_ws = ws.copy()
    for slot in (L.WS_LATERAL, L.WS_ROLL, L.WS_YAW, L.WS_LATERAL_RATE, L.WS_ROLL_RATE,
                 L.WS_YAW_RATE):  # fmt: skip
        mirror_ws[slot] = -ws[slot]
    mirror_rs = rs.copy()
    for slot in (L.RS_LATERAL, L.RS_ROLL, L.RS_LATERAL_RATE, L.RS_ROLL_RATE):
        mirror_rs[slot] = -rs[slot]
    pl, left = s1002.contact(LEFT, SPEED, ws, rs, params)
    pr, right = s1002.contact(RIGHT, SPEED, mirror_ws, mirror_rs, params)
    sign = np.array([1, -1, 1, -1, 1, -1])  # FX, FY, FZ, MX, MY, MZ under Y -> -Y
    np.testing.assert_allclose(left, sign * right, rtol=1e-10, atol=1e-8)


def test_lift_off_gives_exactly_zero(s1002):
    params = ContactModel().params(0.46)
    patch, load = s1002.contact(LEFT, SPEED, state(vertical=2e-4), rail(), params)
    assert np.all(load == 0.0)
    assert np.all(patch[:, L.NORMAL_FORCE] == 0.0)
    assert np.all(patch[:, L.CREEP_FORCE_X : L.FORCE_Z + 1] == 0.0)
    # one wheel lifted by a roll, the other loaded
    ws = state(vertical=-5e-5, roll=2e-4)
    assert np.all(s1002.contact(LEFT, SPEED, ws, rail(), params)[1] == 0.0)
    assert s1002.contact(RIGHT, SPEED, ws, rail(), params)[1][L.LOAD_FZ] > 1e3


def test_creepages_of_pure_rolling(s1002):
    """Centred and rolling: no longitudinal or lateral creepage; spin -side sin(gamma) / r0."""
    params = ContactModel().params(0.46)
    ws = loaded_state(s1002, LEFT, params)
    for side in (LEFT, RIGHT):
        patch = primary(s1002.contact(side, SPEED, ws, rail(), params)[0])
        r = patch[L.ROLLING_RADIUS]
        assert patch[L.CREEPAGE_X] == pytest.approx(1.0 - r / 0.46, abs=1e-12)
        assert abs(patch[L.CREEPAGE_Y]) < 1e-12
        spin = -side * math.sin(patch[L.CONTACT_ANGLE]) / 0.46
        assert patch[L.CREEPAGE_SPIN] == pytest.approx(spin, rel=1e-12)


def test_creepage_of_lateral_velocity_and_yaw(s1002):
    params = ContactModel().params(0.46)
    base = loaded_state(s1002, LEFT, params)
    ws = base.copy()
    ws[L.WS_LATERAL_RATE] = 0.1
    patch = primary(s1002.contact(LEFT, SPEED, ws, rail(), params)[0])
    assert patch[L.CREEPAGE_Y] == pytest.approx(0.1 * math.cos(patch[L.CONTACT_ANGLE]) / SPEED)
    ws = base.copy()
    ws[L.WS_YAW] = 1e-3  # a yawed wheelset rolls sideways: xi_y ~ -psi (classical)
    patch = primary(s1002.contact(LEFT, SPEED, ws, rail(), params)[0])
    assert patch[L.CREEPAGE_Y] == pytest.approx(-1e-3, rel=0.02)
    ws = base.copy()
    ws[L.WS_YAW_RATE] = 0.2  # xi_x ~ -b psi_dot / V on the left wheel
    p0 = primary(s1002.contact(LEFT, SPEED, base, rail(), params)[0])
    patch = primary(s1002.contact(LEFT, SPEED, ws, rail(), params)[0])
    expected = -patch[L.OFFSET_Y] * 0.2 / SPEED
    assert patch[L.CREEPAGE_X] - p0[L.CREEPAGE_X] == pytest.approx(expected, rel=1e-9)


def test_rail_velocity_is_relative(s1002):
    """Rail lateral/vertical velocity (incl. the irregularity rate) acts as minus the wheelset's;
    a rail torsion rate omega is the rail surface moving at omega x arm."""
    params = ContactModel().params(0.46)
    base = loaded_state(s1002, LEFT, params)
    moving = base.copy()
    moving[L.WS_LATERAL_RATE] = 0.07
    moving[L.WS_VERTICAL_RATE] = -0.02
    together = s1002.contact(LEFT, SPEED, moving, rail(lateral_rate=0.07, vertical_rate=-0.02),
                             params)[0]  # fmt: skip
    still = s1002.contact(LEFT, SPEED, base, rail(), params)[0]
    cols = [L.CREEPAGE_X, L.CREEPAGE_Y, L.CREEPAGE_SPIN]
    np.testing.assert_allclose(together[:, cols], still[:, cols], atol=1e-15)
    omega = 0.3
    twisting = primary(s1002.contact(LEFT, SPEED, base, rail(roll_rate=omega), params)[0])
    arm_y, arm_z = twisting[L.RAIL_ARM_Y], twisting[L.RAIL_ARM_Z]
    equivalent = base.copy()
    equivalent[L.WS_LATERAL_RATE] = omega * arm_z
    equivalent[L.WS_VERTICAL_RATE] = -omega * arm_y
    same = primary(s1002.contact(LEFT, SPEED, equivalent, rail(), params)[0])
    np.testing.assert_allclose(twisting[cols], same[cols], rtol=1e-12, atol=1e-15)


def test_spin_perturbation_is_longitudinal_creepage(s1002):
    params = ContactModel().params(0.46)
    base = loaded_state(s1002, LEFT, params)
    ws = base.copy()
    ws[L.WS_SPIN_RATE] = 1.0  # rad/s faster spin: the wheel slips backwards at r * beta_dot
    p0 = primary(s1002.contact(LEFT, SPEED, base, rail(), params)[0])
    p1 = primary(s1002.contact(LEFT, SPEED, ws, rail(), params)[0])
    dxi = p1[L.CREEPAGE_X] - p0[L.CREEPAGE_X]
    assert dxi == pytest.approx(-1.0 * p1[L.ROLLING_RADIUS] / SPEED, rel=1e-6)
    assert p1[L.CREEP_FORCE_X] > p0[L.CREEP_FORCE_X]  # traction forward opposes the slip


def test_patch_forces_match_the_creep_api_and_sum_to_the_load(s1002):
    params = ContactModel(creep="kalker_linear").params(0.46)
    ws = loaded_state(s1002, LEFT, params, lateral=0.001)
    ws[L.WS_LATERAL_RATE] = 0.01
    ws[L.WS_YAW] = 5e-4
    patch, load = s1002.contact(LEFT, SPEED, ws, rail(), params)
    row = primary(patch)
    model = ContactModel()
    expected = api.creep_forces(
        row[L.CREEPAGE_X], row[L.CREEPAGE_Y], row[L.CREEPAGE_SPIN], row[L.SEMI_AXIS_A],
        row[L.SEMI_AXIS_B], row[L.NORMAL_FORCE], mu=0.3, shear_modulus=model.shear_modulus,
        poisson=0.28, model="kalker_linear",
    )  # fmt: skip
    assert row[L.CREEP_FORCE_X] == pytest.approx(expected[0], rel=1e-12)
    assert row[L.CREEP_FORCE_Y] == pytest.approx(expected[1], rel=1e-12)
    assert row[L.CREEP_MOMENT] == pytest.approx(expected[2], rel=1e-12)
    force = np.zeros(3)
    moment = np.zeros(3)
    for p in patch:
        if p[L.NORMAL_FORCE] <= 0.0:
            continue
        f = p[[L.FORCE_X, L.FORCE_Y, L.FORCE_Z]]
        r = p[[L.OFFSET_X, L.OFFSET_Y, L.OFFSET_Z]]
        g = p[L.CONTACT_ANGLE]
        e3 = np.array([0.0, -math.sin(g), math.cos(g)])
        force += f
        moment += np.cross(r, f) + p[L.CREEP_MOMENT] * e3
    np.testing.assert_allclose(load[:3], force, rtol=1e-12)
    np.testing.assert_allclose(load[3:], moment, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("creep", ["kalker_she", "fastsim"])
def test_tangential_force_never_exceeds_friction(s1002, creep):
    params = ContactModel(creep=creep).params(0.46)
    ws = loaded_state(s1002, LEFT, params)
    rng = np.random.default_rng(7)
    for _ in range(40):
        w = ws.copy()
        w[L.WS_LATERAL_RATE] = rng.normal(0, 2.0)
        w[L.WS_YAW] = rng.normal(0, 0.02)
        w[L.WS_SPIN_RATE] = rng.normal(0, 20.0)
        patch = s1002.contact(LEFT, SPEED, w, rail(), params)[0]
        for p in patch:
            tangential = math.hypot(p[L.CREEP_FORCE_X], p[L.CREEP_FORCE_Y])
            assert tangential <= 0.3 * p[L.NORMAL_FORCE] * (1 + 1e-12)


def test_bad_contact_input_is_named(s1002):
    params = ContactModel().params(0.46)
    with pytest.raises(ValueError, match="wheelset_state"):
        s1002.contact(LEFT, SPEED, state(yaw=math.nan), rail(), params)
    with pytest.raises(ValueError, match="speed"):
        s1002.contact(LEFT, 0.0, state(), rail(), params)
    with pytest.raises(ValueError, match="rail_state"):
        s1002.contact(LEFT, SPEED, state(), np.zeros(3), params)
    with pytest.raises(ValueError, match="creep"):
        ContactModel(creep="polach")
    with pytest.raises(ValueError, match="friction"):
        ContactModel(friction=-0.1)


def test_forward_velocity_perturbation_is_longitudinal_creepage(s1002):
    """In a curve the centre moves at V (1 - kappa Y): the difference enters xi_x directly."""
    params = ContactModel().params(0.46)
    base = loaded_state(s1002, LEFT, params)
    ws = base.copy()
    ws[L.WS_FORWARD_RATE] = -0.02
    p0 = primary(s1002.contact(LEFT, SPEED, base, rail(), params)[0])
    p1 = primary(s1002.contact(LEFT, SPEED, ws, rail(), params)[0])
    assert p1[L.CREEPAGE_X] - p0[L.CREEPAGE_X] == pytest.approx(-0.02 / SPEED, rel=1e-12)


def _contact_with_state(pair, ws, params, creep_state, relax):
    from vtenv.physics.contact.kalker import KALKER_TABLE
    from vtenv.physics.contact.wheel import wheel_contact

    patch = np.zeros((L.MAX_PATCHES, L.PATCH_SIZE))
    load = np.zeros(L.LOAD_SIZE)
    t = KALKER_TABLE
    wheel_contact(LEFT, SPEED, ws, rail(), pair.wheel_table, pair.wheel_meta, pair.rail_table,
                  pair.rail_meta, params, t.log_ratio, t.nu, t.values, t.slopes, patch, load,
                  None, creep_state, relax)  # fmt: skip
    return patch


def test_creep_relaxation_lags_by_tau_a_over_v(s1002):
    """From zero creep force, one step of dt = tau = a / V (no mobility: no stability floor)
    reaches 1 - 1/e of the steady force; dt = 0 gives the steady force and stores it."""
    params = ContactModel().params(0.46)
    ws = loaded_state(s1002, LEFT, params)
    ws[L.WS_LATERAL_RATE] = 0.04  # xi_y ~ 1e-3: unsaturated
    steady_state = np.zeros((L.MAX_PATCHES, L.CREEP_STATE_SIZE))
    steady = primary(_contact_with_state(s1002, ws, params, steady_state, np.zeros(L.RELAX_SIZE)))
    # the slot that follows the primary patch: the one at its wheel lateral
    k = int(
        np.argmin(np.abs(steady_state[:, L.CREEP_STATE_WHEEL_LATERAL] - steady[L.WHEEL_LATERAL]))
    )
    assert steady_state[k, L.CREEP_STATE_ACTIVE] == 1.0
    assert steady_state[k, L.CREEP_STATE_FY] == steady[L.CREEP_FORCE_Y] != 0.0
    relax = np.zeros(L.RELAX_SIZE)
    relax[L.RELAX_DT] = steady[L.SEMI_AXIS_A] / SPEED
    state0 = np.zeros((L.MAX_PATCHES, L.CREEP_STATE_SIZE))
    lagged = primary(_contact_with_state(s1002, ws, params, state0, relax))
    assert lagged[L.CREEP_FORCE_Y] == pytest.approx(
        (1.0 - math.exp(-1.0)) * steady[L.CREEP_FORCE_Y], rel=1e-9
    )
    assert state0[k, L.CREEP_STATE_FY] == lagged[L.CREEP_FORCE_Y]
    # the stability floor lengthens tau by sigma dt^2 beta f22 / V: a slower approach
    relax[L.RELAX_RAIL_LATERAL] = 0.3  # 1/kg, a light rail head
    floored = primary(_contact_with_state(s1002, ws, params, np.zeros_like(state0), relax))
    assert 0.0 < floored[L.CREEP_FORCE_Y] / lagged[L.CREEP_FORCE_Y] < 0.9
    # relaxation off: steady whatever the state
    off = ContactModel(relaxation=False).params(0.46)
    plain = primary(_contact_with_state(s1002, ws, off, np.zeros_like(state0), relax))
    assert plain[L.CREEP_FORCE_Y] == steady[L.CREEP_FORCE_Y]


def test_relaxed_creep_keeps_the_friction_limit_and_forgets_lifted_patches(s1002):
    params = ContactModel().params(0.46)
    ws = loaded_state(s1002, LEFT, params, load=20e3)
    relax = np.zeros(L.RELAX_SIZE)
    relax[L.RELAX_DT] = 1e-4
    stale = np.full((L.MAX_PATCHES, L.CREEP_STATE_SIZE), 50e3)  # from a heavier load
    patch = primary(_contact_with_state(s1002, ws, params, stale, relax))
    tangential = math.hypot(patch[L.CREEP_FORCE_X], patch[L.CREEP_FORCE_Y])
    assert tangential == pytest.approx(0.3 * patch[L.NORMAL_FORCE], rel=1e-12)
    lifted = ws.copy()
    lifted[L.WS_VERTICAL] += 1e-3
    patch = _contact_with_state(s1002, lifted, params, stale, relax)
    assert np.all(patch[:, L.NORMAL_FORCE] == 0.0) and np.all(stale == 0.0)
