"""The contact search against a brute-force scan of every wheel section (issue 12).

The oracle (brute_force_contact.py, plain numpy) evaluates the gap of every wheel grid section,
with the trace line solved by arctan2 and the rail's Hermite evaluated in numpy, and refines the
deepest point 50 times finer. The kernel must find, for every state:

* the deepest penetration of the wheel, to within 1 um;
* a patch in every separate region of penetration deeper than 1 um (a run of sections with
  negative gap, bounded by sections above the rail).

States: random ones over the ranges of the issue (lateral +-15 mm, yaw +-15 mrad, roll +-10 mrad,
the wheelset lowered to 0-1 mm of penetration, rail lateral and vertical +-1 mm, rail roll
+-5 mrad) on S1002/UIC60, LMA/UIC60 and a 1:20 cone; and states recorded from passive hunting at
400 km/h on the three track models (data/hunting_contact_states.npz, from
record_hunting_contact_states.py). The default run checks a few thousand random states per
pair; ``-m slow`` checks 1e5 per pair.

Then the wheel's total normal force along fine paths (1 um lateral steps through the S1002/UIC60
contact-point jump and through the flange root, with yaw): no step of it may exceed what Hertz's
law allows for the change of penetration over the step.
"""

from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np
import pytest
from brute_force_contact import BruteForce, brute_force

from vtenv._jit import njit
from vtenv.physics.contact import layout as L
from vtenv.physics.contact.geometry import SCAN_WORK_SIZE, wheel_rail_geometry
from vtenv.physics.contact.model import ContactModel
from vtenv.physics.contact.pair import LEFT, RIGHT, mount

HUNTING_STATES = Path(__file__).resolve().parent / "data" / "hunting_contact_states.npz"
DEPTH_TOLERANCE = 1.0e-6  # m, the issue's: deepest penetration equal to the brute force's
REGION_DEPTH = 1.0e-6  # m, regions deeper than this must have a patch
PAIRS = {
    "S1002/UIC60": ("S1002", "UIC60", "1/40"),
    "LMA/UIC60": ("LMA", "UIC60", "1/40"),
    "cone 1:20/UIC60": ("cone:1/20", "UIC60", "1/40"),
}


@pytest.fixture(scope="module")
def pairs():
    return {name: mount(*spec) for name, spec in PAIRS.items()}


@njit
def _geometry_of_states(side, states, wheel, wheel_meta, rail, rail_meta, out):
    work = np.empty(SCAN_WORK_SIZE)
    for k in range(states.shape[0]):
        s = states[k]
        wheel_rail_geometry(side, s[0], s[1], s[2], s[3], s[4], s[5], s[6], wheel, wheel_meta,
                            rail, rail_meta, out[k], work)  # fmt: skip


def kernel_patches(pair, side, states):
    out = np.zeros((states.shape[0], L.MAX_PATCHES, L.GEOMETRY_SIZE))
    _geometry_of_states(float(side), np.ascontiguousarray(states, dtype=float), pair.wheel_table,
                        pair.wheel_meta, pair.rail_table, pair.rail_meta, out)  # fmt: skip
    return out


def random_states(pair, side, n, rng):
    """The issue's ranges; the vertical lowers the wheelset 0-1 mm below its first touch."""
    states = np.zeros((n, 7))
    states[:, 0] = rng.uniform(-0.015, 0.015, n)
    states[:, 2] = rng.uniform(-0.010, 0.010, n)
    states[:, 3] = rng.uniform(-0.015, 0.015, n)
    states[:, 4] = rng.uniform(-1e-3, 1e-3, n)
    states[:, 5] = rng.uniform(-1e-3, 1e-3, n)
    states[:, 6] = rng.uniform(-5e-3, 5e-3, n)
    touch = brute_force(pair, side, states, fine=10).deepest  # the gap at Z = 0
    states[:, 1] = -touch - rng.uniform(0.0, 1e-3, n)
    return states


def mismatches(pair, side, states):
    """(states whose deepest penetration differs, regions without a patch), both as lists of
    (state index, detail) for the assertion message."""
    oracle: BruteForce = brute_force(pair, side, states)
    patches = kernel_patches(pair, side, states)
    filled = patches[:, :, L.IN_SEARCH] > 0.5
    deepest = np.where(filled, patches[:, :, L.GAP], np.inf).min(axis=1)
    # only states that penetrate (or nearly) are compared: a wheel in the air reports its
    # closest approach, checked too, but a wheel beyond the rail's edge has nothing to find
    compared = oracle.deepest < 1.0
    wrong_depth = np.nonzero(compared & (np.abs(deepest - oracle.deepest) > DEPTH_TOLERANCE))[0]
    missing = []
    half_step = 0.5 * pair.wheel.step
    for k in range(states.shape[0]):
        laterals = patches[k, filled[k], L.WHEEL_LATERAL]
        for first, last, low in oracle.regions(k, REGION_DEPTH):
            inside = (laterals >= first - half_step) & (laterals <= last + half_step)
            if not np.any(inside):
                missing.append((k, (first, last, low)))
    depth = [(int(k), float(deepest[k]), float(oracle.deepest[k])) for k in wrong_depth[:5]]
    return depth, missing[:5], int(compared.sum())


def check(pair, side, states):
    depth, missing, compared = mismatches(pair, side, states)
    assert compared > 0.5 * states.shape[0], "most states should touch the rail"
    assert not depth, f"deepest penetration off by more than 1 um: (state, kernel, brute) {depth}"
    assert not missing, f"penetrating regions without a patch: {missing}"


@pytest.mark.parametrize("name", list(PAIRS))
@pytest.mark.parametrize("side", [LEFT, RIGHT])
def test_every_penetration_is_found_on_random_states(pairs, name, side):
    rng = np.random.default_rng([zlib.crc32(name.encode()), int(side > 0)])
    check(pairs[name], side, random_states(pairs[name], side, 2_000, rng))


@pytest.mark.slow
@pytest.mark.parametrize("name", list(PAIRS))
def test_every_penetration_is_found_on_1e5_random_states(pairs, name):
    rng = np.random.default_rng(12)
    for side in (LEFT, RIGHT):
        for _ in range(10):
            check(pairs[name], side, random_states(pairs[name], side, 5_000, rng))


@pytest.mark.parametrize("track", ["rigid", "lumped", "flexible"])
def test_every_penetration_is_found_on_states_recorded_while_hunting(pairs, track):
    """The env's default car (LMA on UIC60 1:40) hunting flange to flange at 400 km/h."""
    with np.load(HUNTING_STATES) as data:
        for side, key in ((LEFT, "left"), (RIGHT, "right")):
            check(pairs["LMA/UIC60"], side, data[f"{track}/{key}"])


def test_the_oracle_catches_a_search_that_loses_a_patch(pairs):
    """Anti-test: dropping the flange patch from the kernel's answer is reported as missing."""
    pair = pairs["S1002/UIC60"]
    states = np.array([[0.0075, -4e-4, 0.0, 3e-3, 0.0, 0.0, 0.0]])
    oracle = brute_force(pair, LEFT, states)
    patches = kernel_patches(pair, LEFT, states)[0]
    regions = oracle.regions(0, REGION_DEPTH)
    assert regions, "the state should penetrate"
    flange = np.argmin(patches[:, L.WHEEL_LATERAL] + 1e3 * (patches[:, L.IN_SEARCH] < 0.5))
    patches[flange, L.IN_SEARCH] = 0.0
    laterals = patches[patches[:, L.IN_SEARCH] > 0.5, L.WHEEL_LATERAL]
    first, last, _ = min(regions, key=lambda r: r[0])
    assert not np.any((laterals >= first) & (laterals <= last))


# --- continuity of the normal force along fine paths ------------------------------------------


def normal_forces(pair, side, states, params):
    """Total normal force and, per patch, (normal force, approach) of each state."""
    total = np.zeros(states.shape[0])
    per_patch = np.zeros((states.shape[0], L.MAX_PATCHES, 2))
    ws = np.zeros(L.WS_STATE_SIZE)
    rs = np.zeros(L.RS_STATE_SIZE)
    for k, s in enumerate(states):
        ws[[L.WS_LATERAL, L.WS_VERTICAL, L.WS_ROLL, L.WS_YAW]] = s[:4]
        rs[[L.RS_LATERAL, L.RS_VERTICAL, L.RS_ROLL]] = s[4:]
        patch, _ = pair.contact(side, 50.0, ws, rs, params)
        total[k] = patch[:, L.NORMAL_FORCE].sum()
        per_patch[k, :, 0] = patch[:, L.NORMAL_FORCE]
        per_patch[k, :, 1] = patch[:, L.NORMAL_APPROACH]
    return total, per_patch


def hertz_step_bound(per_patch, gap_change):
    """Largest change of the total normal force Hertz allows between consecutive states: each
    patch's dN/d(delta) = 1.5 N / delta (N ~ delta^1.5), times the largest change of any
    section's gap over the step, for the stiffer of the two states; doubled for the change of
    the curvatures along the path; plus 1 N."""
    force, approach = per_patch[..., 0], per_patch[..., 1]
    stiffness = np.where(approach > 0.0, 1.5 * force / np.maximum(approach, 1e-300), 0.0).sum(1)
    stiffest = np.maximum(stiffness[:-1], stiffness[1:])
    return 2.0 * stiffest * gap_change + 1.0


PATHS = {
    # through the S1002/UIC60 contact-point jump near the centre, yawed
    "S1002 jump": ("S1002/UIC60", np.arange(-1.0e-3, 1.0e-3, 1e-6), 2e-3, 80e-6),
    # from the tread through the flange root onto the flange, yawed
    "S1002 flange root": ("S1002/UIC60", np.arange(5.0e-3, 9.0e-3, 1e-6), 6e-3, 60e-6),
    "LMA flange root": ("LMA/UIC60", np.arange(5.0e-3, 9.0e-3, 1e-6), -5e-3, 60e-6),
}


@pytest.mark.parametrize("name", list(PATHS))
def test_total_normal_force_is_continuous_along_a_fine_path(pairs, name):
    pair_name, laterals, yaw, depth = PATHS[name]
    pair = pairs[pair_name]
    n = laterals.size
    states = np.zeros((n, 7))
    states[:, 0] = laterals
    states[:, 3] = yaw
    touch = brute_force(pair, LEFT, states, fine=20).deepest
    states[:, 1] = -touch - depth  # pressed by `depth` below the first touch all along
    oracle = brute_force(pair, LEFT, states, fine=2)
    finite = np.where(np.isfinite(oracle.gaps), oracle.gaps, np.nan)
    gap_change = np.nanmax(np.abs(np.diff(finite, axis=0)), axis=1)
    total, per_patch = normal_forces(pair, LEFT, states, ContactModel().params(0.46))
    assert np.all(total > 0.0)
    steps = np.abs(np.diff(total))
    bound = hertz_step_bound(per_patch, gap_change)
    worst = int(np.argmax(steps / bound))
    assert np.all(steps <= bound), (
        f"normal force jumps by {steps[worst]:.0f} N at y = {laterals[worst] * 1e3:.3f} mm "
        f"(Hertz allows {bound[worst]:.0f} N for a gap change of {gap_change[worst]:.2e} m)"
    )
