"""Trace-line contact geometry: analytic limits, an independent 2-D search, symmetry, lift-off."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline
from scipy.optimize import minimize

from vtenv.physics.contact import layout as L
from vtenv.physics.contact.characteristics import (
    equivalent_conicity,
    geometry_table,
    rigid_contact,
)
from vtenv.physics.contact.pair import LEFT, RIGHT, mount


@pytest.fixture(scope="module")
def s1002():
    return mount("S1002", "UIC60", "1/40", gauge=1.435, back_to_back=1.360, nominal_radius=0.46)


@pytest.fixture(scope="module")
def cone():
    return mount("cone:0.05", "UIC60", "1/40", nominal_radius=0.46)


def deepest(patches: np.ndarray) -> int:
    """Row of the patch with the smallest gap among those the search filled."""
    gaps = np.where(patches[:, L.IN_SEARCH] > 0.5, patches[:, L.GAP], np.inf)
    return int(np.argmin(gaps))


def test_centred_wheelset_just_touches_both_rails(s1002):
    for side in (LEFT, RIGHT):
        patch = s1002.patches(side)
        k = deepest(patch)
        assert patch[k, L.IN_SEARCH] == 1.0
        assert abs(patch[k, L.GAP]) < 1e-12  # the paper's dZ_0 removed
        assert patch[k, L.FORCE_SHARE] == 1.0


def test_cone_with_roll_held_has_exact_rolling_radius_difference(cone):
    """A cone has r = r0 - lambda u: with no roll the rail contact point stays where the rail
    slope equals the cone's, so the wheel contact moves by exactly y and Delta r = 2 lambda y."""
    y = np.linspace(-0.008, 0.008, 33)
    table = geometry_table(cone, y, roll="zero")
    np.testing.assert_allclose(table.rolling_radius_difference, 2 * 0.05 * y, atol=1e-9)
    conicity = equivalent_conicity(table, np.array([1e-3, 3e-3, 6e-3]))
    np.testing.assert_allclose(conicity, 0.05, rtol=1e-3)


def test_cone_with_roll_free_is_a_few_percent_stiffer(cone):
    """With the roll free (both wheels touching) the wheelset rolls by phi ~ lambda y / b. That
    tilts each cone against its rail: on the left (rising) side the wheel's generator steepens
    by phi, on the right it flattens, so the contact points run across the curved rail heads
    (by about R_head * phi, R_head = 300 mm on UIC60) in the sense that adds to Delta r. On a
    knife-edge rail this would vanish; on a real head the conicity comes out a few per cent
    above the cone slope. A flatter crown (larger radius) moves the points further."""
    y = np.linspace(-0.008, 0.008, 81)
    free = equivalent_conicity(geometry_table(cone, y, roll="free"), np.array([3e-3]))[0]
    assert 1.02 < free / 0.05 < 1.10, free
    crowned = {}
    for radius in (0.08, 0.3):
        pair = mount("cone:0.05", f"crowned:{radius}", "0", nominal_radius=0.46)
        table = geometry_table(pair, y, roll="free")
        crowned[radius] = equivalent_conicity(table, np.array([3e-3]))[0]
    assert crowned[0.08] < crowned[0.3]
    assert crowned[0.08] / 0.05 > 1.0


def test_s1002_uic60_contact_point_jump_near_centre(s1002):
    """S1002 on UIC60 1:40 has a jump of the contact point within a few tenths of a millimetre
    of the centred position (two minima of the gap a few micrometres apart)."""
    y = np.linspace(-0.001, 0.001, 41)
    table = geometry_table(s1002, y)
    jumps = [j for j in table.jumps() if abs(j[1]) < 0.0005]
    assert jumps, "expected a contact-point jump within 0.5 mm of the centre"
    assert all(abs(j[2]) > 0.005 for j in jumps)  # the contact moves > 5 mm on the tread


def test_s1002_equivalent_conicity_in_published_range(s1002):
    """EN 15302 reference calculations and the Manchester benchmark put S1002/UIC60 1:40 at
    1435/1360 mm around 0.15-0.25 at 3 mm amplitude."""
    y = np.linspace(-0.006, 0.006, 121)
    lam = equivalent_conicity(geometry_table(s1002, y), np.array([3e-3]))[0]
    assert 0.12 < lam < 0.28, lam


def test_two_point_contact_at_flange_not_near_centre():
    """Two-point contact: separate tread and flange regions of penetration at large shift.

    On S1002/UIC60 at 1:20, at y ~ 6.4 mm the flange (~70 deg) touches while the tread is a
    genuine second minimum about 0.9 mm off: with the wheelset pressed 0.95 mm onto the rail
    beyond its rigid contact, the flange patch and a tread patch (< 15 deg) both penetrate. (The
    throat between them is then below the rail too: one region, whose force the two patches
    share.) Never near the centre. On 1:40 the
    pair never separates into two minima (test_s1002_flange_contact_is_continuous)."""
    pair = mount("S1002", "UIC60", "1/20")
    guess = (0.0, 0.0)
    onset = None
    for y in np.arange(0.0, 0.0080, 0.0001):
        state = rigid_contact(pair, float(y), initial=guess)
        guess = (state.vertical, state.roll)
        pressed = pair.patches(LEFT, state.lateral, state.vertical - 0.95e-3, state.roll)
        touching = (pressed[:, L.IN_SEARCH] > 0.5) & (pressed[:, L.GAP] < 0.0)
        loaded = pressed[touching]
        angles = np.degrees(loaded[:, L.CONTACT_ANGLE])
        if np.any(angles > 60.0) and np.any(angles < 15.0):
            onset = float(y)
            flange = loaded[np.argmax(angles)]
            tread = loaded[np.argmin(angles)]
            assert flange[L.FLANGE_ZONE] == 1.0 and tread[L.FLANGE_ZONE] == 0.0
            # one region: both carry a share of their Hertz force
            assert 0.0 < flange[L.FORCE_SHARE] < 1.0 and 0.0 < tread[L.FORCE_SHARE] < 1.0
            assert flange[L.GAP] < tread[L.GAP] < 0.0
            break
    assert onset is not None, "expected loaded tread and flange patches at large shift"
    assert onset > 0.005


def test_no_flange_zone_minimum_near_centre(s1002):
    for y in np.linspace(-0.003, 0.003, 13):
        state = rigid_contact(s1002, float(y))
        for patches in (state.left, state.right):
            assert not np.any((patches[:, L.IN_SEARCH] > 0.5) & (patches[:, L.FLANGE_ZONE] > 0.5))


def test_s1002_flange_contact_is_continuous(s1002):
    """On 1:40 at zero yaw the contact runs from the tread through the throat (conformal with
    the rail's gauge corner, so it moves fast) onto the flange, never as two separate minima."""
    y = np.arange(0.0, 0.0066, 0.0001)
    table = geometry_table(s1002, y)
    angle = np.degrees(table.contact_angle_left)
    assert angle[-1] > 60.0  # on the flange
    onset = int(np.argmax(angle > 60.0))
    assert np.all(np.diff(angle[y > 0.0045][: onset - int(np.sum(y <= 0.0045))]) > 0.0)
    assert not np.any(table.two_point_left)


def _brute_force_gap(pair, side, lateral, vertical, roll, yaw, rail_lat, rail_vert, rail_roll):
    """Minimum vertical gap over the whole wheel surface (u, theta), found by a 2-D optimiser,
    independently of the trace line: the wheel surface point is rotated by Rz(yaw) Rx(roll)
    and compared with the displaced, twisted rail, both interpolated with numpy."""
    w, r = pair.wheel, pair.rail
    wheel_height = CubicHermiteSpline(w.lateral, w.height, w.slope)
    rail_height = CubicHermiteSpline(r.lateral, r.height, r.slope)
    wl = w.lateral
    rl = r.lateral
    r0 = pair.nominal_radius
    b = pair.tape_lateral
    lat, phi, psi, rr = side * lateral, side * roll, side * yaw, side * rail_roll
    origin = pair.rail_origin_lateral + side * rail_lat
    depth = pair.torsion_depth
    Rx = np.array(
        [[1, 0, 0], [0, math.cos(phi), -math.sin(phi)], [0, math.sin(phi), math.cos(phi)]]
    )
    Rz = np.array(
        [[math.cos(psi), -math.sin(psi), 0], [math.sin(psi), math.cos(psi), 0], [0, 0, 1]]
    )
    R = Rz @ Rx

    def gap(params):
        u, theta = params
        rad = r0 + float(wheel_height(u))
        p = R @ np.array([rad * math.sin(theta), b + u, -rad * math.cos(theta)])
        el = lat + p[1] - origin
        ez = r0 + vertical + p[2] - (rail_vert - depth)
        v = math.cos(rr) * el + math.sin(rr) * ez
        z = -math.sin(rr) * el + math.cos(rr) * ez - depth
        if v < rl[0] or v > rl[-1]:
            return 1.0
        return z - float(rail_height(v))

    best = math.inf
    for u0 in np.arange(wl[0] + 0.002, wl[-1] - 0.002, 0.002):
        result = minimize(gap, [u0, 0.0], method="Nelder-Mead",
                          options={"xatol": 1e-8, "fatol": 1e-11})  # fmt: skip
        best = min(best, result.fun)
    return best - pair.rail_meta[L.RAIL_GAP_REFERENCE]


@pytest.mark.parametrize(
    "pose",
    [
        (0.003, -1e-4, 2e-3, 8e-3, 0.0, 0.0, 0.0),
        (-0.004, 0.0, -1e-3, -5e-3, 5e-4, -2e-4, 3e-3),
        (0.0065, 3e-4, 1e-3, 1.5e-2, -3e-4, 1e-4, -2e-3),
    ],
)
def test_trace_line_finds_the_minimum_over_the_whole_wheel_surface(s1002, pose):
    """The trace line is where the wheel surface has dz/dx = 0, i.e. where the vertical gap is
    stationary along the track, so its minimum must equal the 2-D minimum over the surface."""
    for side in (LEFT, RIGHT):
        patches = s1002.patches(side, *pose)
        expected = _brute_force_gap(s1002, side, *pose)
        assert np.min(patches[:, L.GAP]) == pytest.approx(expected, abs=3e-7)


def test_mirror_symmetry_of_the_geometry(s1002):
    """The right wheel at (y, roll, yaw) is the mirror image of the left at (-y, -roll, -yaw)."""
    pose = (0.0023, -4e-5, 1.2e-3, 4e-3, 2e-4, -1e-5, 5e-4)
    mirrored = (-pose[0], pose[1], -pose[2], -pose[3], -pose[4], pose[5], -pose[6])
    left = s1002.patches(LEFT, *pose)
    right = s1002.patches(RIGHT, *mirrored)
    same = [L.GAP, L.WHEEL_LATERAL, L.RAIL_LATERAL, L.CONTACT_ANGLE, L.ROLLING_RADIUS,
            L.CURVATURE_A, L.CURVATURE_B, L.OFFSET_X, L.OFFSET_Z]  # fmt: skip
    np.testing.assert_allclose(left[:, same], right[:, same], rtol=0, atol=1e-12)
    np.testing.assert_allclose(left[:, L.OFFSET_Y], -right[:, L.OFFSET_Y], atol=1e-12)


def test_lifted_wheelset_has_positive_gaps(s1002):
    for side in (LEFT, RIGHT):
        assert np.all(s1002.patches(side, vertical=1e-3)[:, L.GAP] > 9e-4)


def test_rail_displacement_is_relative(s1002):
    """Moving wheelset and rail together (laterally and vertically) changes nothing."""
    a = s1002.patches(LEFT, 0.002, 1e-4, 0.0, 3e-3)
    b = s1002.patches(LEFT, 0.0025, 1e-4 + 3e-4, 0.0, 3e-3, rail_lateral=5e-4, rail_vertical=3e-4)
    np.testing.assert_allclose(a[:, L.GAP], b[:, L.GAP], atol=1e-10)
    np.testing.assert_allclose(a[:, L.WHEEL_LATERAL], b[:, L.WHEEL_LATERAL], atol=1e-9)


@pytest.mark.parametrize("side", [LEFT, RIGHT])
def test_rail_roll_equals_the_wheel_rotated_back_about_the_rail_axis(s1002, side):
    """Twisting the rail by phi about its torsion axis is, seen from the rail, the wheelset
    turned by -phi about that axis: same gap, same points; the normal turns by phi."""
    phi = 3e-3
    twisted = s1002.patches(side, rail_roll=phi)
    axis_y = side * s1002.rail_origin_lateral
    axis_z = -s1002.torsion_depth
    cy, cz = -axis_y, s1002.nominal_radius - axis_z  # wheelset centre relative to the axis
    c, s = math.cos(-phi), math.sin(-phi)
    moved_y = axis_y + c * cy - s * cz
    moved_z = axis_z + s * cy + c * cz
    turned = s1002.patches(side, moved_y, moved_z - s1002.nominal_radius, -phi)
    k = deepest(twisted)
    assert deepest(turned) == k
    assert twisted[k, L.GAP] == pytest.approx(turned[k, L.GAP], abs=1e-10)
    assert twisted[k, L.WHEEL_LATERAL] == pytest.approx(turned[k, L.WHEEL_LATERAL], abs=1e-7)
    assert twisted[k, L.RAIL_LATERAL] == pytest.approx(turned[k, L.RAIL_LATERAL], abs=1e-7)
    angle_twisted = twisted[k, L.CONTACT_ANGLE]
    # side-local angle: a roll about +X leans the right rail's normal outwards
    assert angle_twisted == pytest.approx(turned[k, L.CONTACT_ANGLE] + side * phi, abs=1e-9)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_nan_state_is_rejected_with_its_name(s1002, bad):
    with pytest.raises(ValueError, match="yaw"):
        s1002.patches(LEFT, yaw=bad)


def test_mount_rejects_bad_placement():
    with pytest.raises(ValueError, match="gauge"):
        mount("S1002", "UIC60", "1/40", gauge=-1.435)
    with pytest.raises(ValueError, match="does not reach"):
        mount("S1002", "UIC60", "1/40", gauge=1.900)  # rails outside the wheels


def test_negative_radius_is_rejected_by_name():
    with pytest.raises(ValueError, match="nominal_radius"):
        mount("S1002", "UIC60", "1/40", nominal_radius=-0.46)
    with pytest.raises(ValueError, match="radius"):
        mount("S1002", "crowned:-0.3", "0")
