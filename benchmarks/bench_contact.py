"""Contact evaluations per second for one wheel (geometry + normal + creep), S1002 on UIC60 1:40.

Each evaluation is what the vehicle model does per wheel per time step: the trace-line search
for every penetration, the normal force, the creepages from the velocities and the creep forces. The
states sweep the wheelset over +-6 mm lateral with yaw, roll and velocities so that the contact
point moves over the tread (and across the S1002/UIC60 jump) as in a hunting run. Compile time
(first call, cache cleared for this process by a private NUMBA_CACHE_DIR) is reported apart.
Target (issue 2): at least 500 000 evaluations per second on one core.

Then the contact search alone against the one of commit 0f715cb (loaded from git, timed in the
same process on the same states): the geometry of the 8 wheels of a car per time step, on the
sweep above and on states recorded from passive hunting at 400 km/h on the three track models
(tests/physics/data/hunting_contact_states.npz). Target (issue 12): at most half of 0f715cb's.

    python benchmarks/bench_contact.py [--evaluations N] [--baseline COMMIT]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

# A fresh cache directory: the first call measures a real compilation, not a cache load.
os.environ.setdefault("NUMBA_CACHE_DIR", tempfile.mkdtemp(prefix="vtenv-bench-numba-"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from _common import table, write  # noqa: E402
from _legacy import legacy_module  # noqa: E402

from vtenv._jit import njit  # noqa: E402
from vtenv.physics.contact import geometry  # noqa: E402
from vtenv.physics.contact import layout as L  # noqa: E402
from vtenv.physics.contact.geometry import wheel_rail_geometry  # noqa: E402
from vtenv.physics.contact.kalker import KALKER_TABLE  # noqa: E402
from vtenv.physics.contact.model import ContactModel  # noqa: E402
from vtenv.physics.contact.pair import mount  # noqa: E402
from vtenv.physics.contact.wheel import wheel_contact  # noqa: E402

TARGET = 500_000.0
SEARCH_TARGET = 0.5  # issue 12: the 8 wheels' geometry in at most half the baseline's time
BASELINE = "0f715cb"
HUNTING_STATES = (
    Path(__file__).resolve().parents[1] / "tests/physics/data/hunting_contact_states.npz"
)


@njit
def _sweep_contact(n, states, wheel, wheel_meta, rail, rail_meta, params, lr, nu, vals, sl):
    rail_state = np.zeros(L.RS_STATE_SIZE)
    patch = np.zeros((L.MAX_PATCHES, L.PATCH_SIZE))
    load = np.zeros(L.LOAD_SIZE)
    checksum = 0.0
    m = states.shape[0]
    for k in range(n):
        wheel_contact(1.0, 55.0, states[k % m], rail_state, wheel, wheel_meta, rail, rail_meta,
                      params, lr, nu, vals, sl, patch, load)  # fmt: skip
        checksum += load[L.LOAD_FY]
    return checksum


@njit
def _sweep_geometry(n, states, wheel, wheel_meta, rail, rail_meta):
    patch = np.zeros((L.MAX_PATCHES, L.PATCH_SIZE))
    checksum = 0.0
    m = states.shape[0]
    for k in range(n):
        s = states[k % m]
        wheel_rail_geometry(1.0, s[L.WS_LATERAL], s[L.WS_VERTICAL], s[L.WS_ROLL], s[L.WS_YAW],
                            0.0, 0.0, 0.0, wheel, wheel_meta, rail, rail_meta, patch)  # fmt: skip
        checksum += patch[0, L.GAP]
    return checksum


def _step_sweep(kernel, work_size):
    """A jitted loop: the geometry of ``states`` (rows of 7: lateral, vertical, roll, yaw, rail
    lateral, vertical, roll; alternately left and right wheels) through ``kernel``, the
    vehicle's entry (cos and sin given, a work array)."""

    @njit(cache=False)
    def sweep(n, states, sides, wheel, wheel_meta, rail, rail_meta):
        patch = np.zeros((L.MAX_PATCHES, L.PATCH_SIZE))
        work = np.empty(work_size)
        checksum = 0.0
        m = states.shape[0]
        for k in range(n):
            s = states[k % m]
            kernel(sides[k % m], s[0], s[1], math.cos(s[2]), math.sin(s[2]), math.cos(s[3]),
                   math.sin(s[3]), s[4], s[5], s[6], wheel, wheel_meta, rail, rail_meta, patch,
                   work)  # fmt: skip
            checksum += patch[0, L.GAP]
        return checksum

    return sweep


@njit(cache=False)
def _stores(states, sides, wheel, wheel_meta, rail, rail_meta):
    """The minima this tree's search keeps for each state (its store) and their number."""
    patch = np.zeros((L.MAX_PATCHES, L.PATCH_SIZE))
    work = np.empty(geometry.SCAN_WORK_SIZE)
    stores = np.empty((states.shape[0], geometry.SCAN_WORK_SIZE - geometry._STORE_BASE))
    counts = np.zeros(states.shape[0], np.int64)
    for k in range(states.shape[0]):
        s = states[k]
        work[:] = np.nan  # the tail writes field 3 of each minimum it refines: those are counted
        geometry.wheel_rail_geometry_trig(
            sides[k], s[0], s[1], math.cos(s[2]), math.sin(s[2]), math.cos(s[3]), math.sin(s[3]),
            s[4], s[5], s[6], wheel, wheel_meta, rail, rail_meta, patch, work,
        )  # fmt: skip
        stores[k] = work[geometry._STORE_BASE :]
        counts[k] = _minima_kept(work)
    return stores, counts


@njit(cache=False)
def _minima_kept(work):
    """Entries of the store the search refined (the tail wrote their field 3 over the NaN)."""
    n = 0
    while n < geometry._STORE_ENTRIES and not math.isnan(work[geometry._entry(n, 3)]):
        n += 1
    return n


@njit(cache=False)
def _tail_sweep(n, states, sides, stores, counts, wheel, wheel_meta, rail, rail_meta):
    """What is left of this tree's search once the minima are known: the pose (with the trig
    calls the vehicle kernel shares) and the tail (each minimum re-evaluated, refined, its force
    share and patch), from each state's stored minima."""
    patch = np.zeros((L.MAX_PATCHES, L.PATCH_SIZE))
    work = np.empty(geometry.SCAN_WORK_SIZE)
    checksum = 0.0
    m = states.shape[0]
    for k in range(n):
        s = states[k % m]
        pose, rr = geometry._side_pose(
            sides[k % m], s[0], s[1], math.cos(s[2]), math.sin(s[2]), math.cos(s[3]),
            math.sin(s[3]), s[4], s[5], s[6], wheel_meta, rail_meta,
        )  # fmt: skip
        work[geometry._STORE_BASE :] = stores[k % m]
        geometry._refine_and_fill(sides[k % m], counts[k % m], work, wheel, wheel_meta, rail,
                                  rail_meta, patch, pose, rr)  # fmt: skip
        checksum += patch[0, L.GAP]
    return checksum


def search_speed(pair, baseline: str, n: int) -> list[dict]:
    """Today's search and the baseline's, alternately timed (best of 5) on the same states.

    Also timed: the floor, what this tree's search spends once its minima are known (pose,
    re-evaluation, vertex, force shares, patches). Any exact search does that work for every
    patch it reports (the baseline did it for its tread and flange patches), so no faster
    detection of the minima takes the ratio below floor / baseline."""
    old = legacy_module(baseline, "vtenv/physics/contact/geometry.py",
                        {"PATCH_TREAD": 0, "PATCH_FLANGE": 1})  # fmt: skip
    kernels = {
        baseline: (old.wheel_rail_geometry_trig, old.SCAN_WORK_SIZE),
        "this tree": (geometry.wheel_rail_geometry_trig, geometry.SCAN_WORK_SIZE),
    }
    sweep_states = hunting_states()
    sets = {"sweep +-6 mm (above)": (
        np.column_stack([sweep_states[:, :4], np.zeros((sweep_states.shape[0], 3))]),
        np.where(np.arange(sweep_states.shape[0]) % 2 == 0, 1.0, -1.0))}  # fmt: skip
    with np.load(HUNTING_STATES) as data:
        for track in ("rigid", "lumped", "flexible"):
            left, right = data[f"{track}/left"], data[f"{track}/right"]
            states = np.empty((left.shape[0] + right.shape[0], 7))
            states[0::2], states[1::2] = left, right
            sides = np.where(np.arange(states.shape[0]) % 2 == 0, 1.0, -1.0)
            sets[f"hunting 400 km/h, {track} track (recorded)"] = (states, sides)
    arrays = (pair.wheel_table, pair.wheel_meta, pair.rail_table, pair.rail_meta)
    rows = []
    for label, (states, sides) in sets.items():
        sweeps = {name: _step_sweep(*kernel) for name, kernel in kernels.items()}
        compile_s = {}
        for name, sweep in sweeps.items():
            start = time.perf_counter()
            sweep(10, states, sides, *arrays)
            compile_s[name] = time.perf_counter() - start
        stores, counts = _stores(states, sides, *arrays)
        sweeps["floor"] = lambda n, states, sides, *arrays, st=stores, c=counts: _tail_sweep(
            n, states, sides, st, c, *arrays
        )
        sweeps["floor"](10, states, sides, *arrays)
        best = dict.fromkeys(sweeps, float("inf"))
        for _ in range(5):  # alternate, so that a slow minute hurts all alike
            for name, sweep in sweeps.items():
                start = time.perf_counter()
                sweep(n, states, sides, *arrays)
                best[name] = min(best[name], time.perf_counter() - start)
        per_step = {name: 8.0 * best[name] / n * 1e6 for name in sweeps}
        ratio = per_step["this tree"] / per_step[baseline]
        rows.append({
            "states": label,
            "baseline_us_per_step": per_step[baseline],
            "us_per_step": per_step["this tree"],
            "ratio": ratio,
            "meets": ratio <= SEARCH_TARGET,
            "floor_us_per_step": per_step["floor"],
            "floor_ratio": per_step["floor"] / per_step[baseline],
            "minima_per_wheel": float(counts.mean()),
            "compile_s": compile_s["this tree"],
        })  # fmt: skip
    return rows


def hunting_states(count: int = 4096) -> np.ndarray:
    """Wheelset states of a +-6 mm hunting cycle, loaded to about 70 kN per wheel."""
    phase = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
    states = np.zeros((count, L.WS_STATE_SIZE))
    states[:, L.WS_LATERAL] = 0.006 * np.sin(phase)
    states[:, L.WS_VERTICAL] = -8.0e-5 + 1.0e-4 * np.abs(np.sin(phase))
    states[:, L.WS_ROLL] = 1.0e-3 * np.sin(phase)
    states[:, L.WS_YAW] = 3.0e-3 * np.cos(phase)
    states[:, L.WS_LATERAL_RATE] = 0.2 * np.cos(phase)
    states[:, L.WS_YAW_RATE] = -0.1 * np.sin(phase)
    return states


def measure(label, run, n):
    start = time.perf_counter()
    run(10)
    compile_s = time.perf_counter() - start
    run(n // 10)  # warm
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        run(n)
        best = min(best, time.perf_counter() - start)
    rate = n / best
    return {"case": label, "compile_s": compile_s, "per_call_us": best / n * 1e6,
            "per_second": rate, "ratio_to_target": rate / TARGET}  # fmt: skip


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--evaluations", type=int, default=400_000)
    parser.add_argument("--baseline", default=BASELINE, help="commit to time the search against")
    args = parser.parse_args()
    start = time.perf_counter()
    pair = mount("S1002", "UIC60", "1/40", nominal_radius=0.46)
    setup_s = time.perf_counter() - start
    states = hunting_states()
    t = KALKER_TABLE
    arrays = (pair.wheel_table, pair.wheel_meta, pair.rail_table, pair.rail_meta)
    rows = [measure("geometry only (trace line search)",
                    lambda n: _sweep_geometry(n, states, *arrays), args.evaluations)]  # fmt: skip
    for label, model in (
        ("geometry + Hertz + Kalker/SHE (default)", ContactModel()),
        ("geometry + paper G + Kalker/SHE", ContactModel(normal="paper_g")),
        ("geometry + Hertz + FASTSIM 24x24", ContactModel(creep="fastsim")),
    ):
        params = model.params(0.46)
        n = args.evaluations if model.creep != "fastsim" else args.evaluations // 20
        run = lambda n, p=params: _sweep_contact(  # noqa: E731
            n, states, *arrays, p, t.log_ratio, t.nu, t.values, t.slopes
        )
        rows.append(measure(label, run, n))
    columns = [("case", "case", "s"), ("per_second", "evaluations/s", ",.0f"),
               ("per_call_us", "us/call", ".3f"), ("ratio_to_target", "x target", ".2f"),
               ("compile_s", "compile s", ".2f")]  # fmt: skip
    print(f"Contact evaluations for one wheel, S1002/UIC60 1:40 (pair set-up {setup_s:.2f} s)")
    print(table(rows, columns))
    default = rows[1]
    verdict = "meets" if default["per_second"] >= TARGET else "MISSES"
    print(f"default model: {default['per_second']:,.0f}/s, {verdict} the {TARGET:,.0f}/s target")
    search = search_speed(pair, args.baseline, args.evaluations)
    print(f"\nContact search, 8 wheels per time step: this tree against {args.baseline}")
    print(table(search, [("states", "states", "s"), ("baseline_us_per_step", args.baseline + " us",
                         ".2f"), ("us_per_step", "now us", ".2f"), ("ratio", "ratio", ".2f"),
                         ("floor_us_per_step", "floor us", ".2f"),
                         ("floor_ratio", "floor ratio", ".2f"),
                         ("minima_per_wheel", "minima/wheel", ".2f"),
                         ("compile_s", "compile s", ".2f")]))  # fmt: skip
    worst = max(row["ratio"] for row in search)
    verdict = "meets" if worst <= SEARCH_TARGET else "MISSES"
    print(f"worst ratio {worst:.2f}: {verdict} the target of {SEARCH_TARGET} (issue 12)")
    floor = min(row["floor_ratio"] for row in search)
    print(f"floor (pose + refinement + patches, with the minima given): {floor:.2f} of "
          f"{args.baseline}'s whole search at best")  # fmt: skip
    path = write("contact", {"target_per_second": TARGET, "pair_setup_s": setup_s,
                             "cases": rows, "search_baseline": args.baseline,
                             "search_target_ratio": SEARCH_TARGET, "search": search})  # fmt: skip
    print(f"written {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
