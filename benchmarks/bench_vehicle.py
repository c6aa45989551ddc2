"""Simulated seconds per wall second of the 35-DOF passenger car on rigid track with irregularity.

Cases at dt = 1e-4 s on tangent track with irregularity (seed 1): the high-speed car (LMA on
UIC60 1:40) at 300 km/h and the Manchester vehicle 1 (S1002 on UIC60 1:40) at 200 km/h on the
Chinese trunk-line spectrum, and the high-speed car at 300 km/h on the Chinese high-speed
spectrum. On rigid rails the trunk-line spectrum's short waves at 300 km/h lift the wheels off
a good part of the time (no track compliance), which makes a step cheaper; the high-speed
spectrum keeps every wheel loaded ("in contact": share of wheel-samples with a loaded patch).
Each case is timed over ``--seconds`` simulated seconds through ``Simulation.run`` (1 kHz
records, as a user runs it) after a warm-up; compile time (first call, cache cleared for this
process by a private NUMBA_CACHE_DIR) is reported apart. Target (issue 3): at least 20 times
faster than real time on one core, i.e. at most 5 us per step.

The breakdown replays the run's recorded states (1 kHz) through the contact kernels alone: the
8 wheel contacts of a step (``wheel_contact``, with the 4 irregularity lookups) and their 8
trace-line geometries; the rest of the step is the suspension, the frame terms, the integrator
and the recording.

The irregularity is zero under the car at t = 0 and fades in over 25 m ahead of it (the car
starts from its equilibrium on perfect track); the warm-up of 0.6 s covers the fade.

Golden check: 0.5 s of each case after the warm-up reproduces the stored trajectory (every
10 ms, all 35 coordinates, and the final state) to GOLDEN_TOL = 1e-9 m / rad. Another CPU
rounds differently (numba compiles for the host, libm and BLAS pick per-CPU variants), so bit
identity is not expected: 1e-9 is a thousand times the 1e-12 such differences reach when the
wheels stay on the rails. A case whose wheels are off the rails more than LIFT_OFF_CHAOTIC of
the time is different: every landing is an impact that amplifies a rounding difference about
tenfold per 50 ms (high_speed_car at 300 km/h on the trunk-line spectrum, wheels off 65-69 % of the
time: 9e-9 m at the start of the record, 2e-6 m after 0.15 s, 7e-3 m after 0.5 s on AMD EPYC
against the Intel recording), so it is compared over its first CHAOTIC_HORIZON_S only, to
CHAOTIC_TOL (measured there: 2e-7 m), and its full-length deviation is reported, not judged.
``--record-golden`` stores the trajectories anew, only for a change meant to alter results
(``--golden-only`` skips the timing).

    python benchmarks/bench_vehicle.py [--seconds S] [--repeats N] [--record-golden]
"""

from __future__ import annotations

import argparse
import json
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
import yaml  # noqa: E402
from _common import RESULTS, table, write  # noqa: E402

from vtenv._jit import njit  # noqa: E402
from vtenv.physics.contact import geometry as G  # noqa: E402
from vtenv.physics.contact import layout as CL  # noqa: E402
from vtenv.physics.contact import wheel as W  # noqa: E402
from vtenv.physics.contact.geometry import wheel_rail_geometry  # noqa: E402
from vtenv.physics.contact.wheel import wheel_contact  # noqa: E402
from vtenv.physics.simulator import Simulation  # noqa: E402
from vtenv.physics.track import irregularity as IR  # noqa: E402
from vtenv.physics.vehicle import layout as V  # noqa: E402
from vtenv.physics.vehicle import model as M  # noqa: E402
from vtenv.physics.vehicle.params import vehicle_from_dict  # noqa: E402

TARGET = 20.0  # simulated seconds per wall second
#: The vehicle's contact kernels since the contact optimisation (older trees: the public ones).
WITH_SCAN = hasattr(G, "SCAN_WORK_SIZE")
DT = 1.0e-4
SPECTRUM = "chinese_trunk_line"
SEED = 1
WARM_S = 0.6  # s, covers the fade-in at either speed
START_M = 20.0  # m, car centre at t = 0
FADE_M = 25.0  # m, irregularity fade-in length
GOLDEN_S = 0.5
GOLDEN_EVERY = 100  # steps between stored golden samples (10 ms)
GOLDEN_TOL = 1.0e-9  # m (rad for rotations)
#: Wheels off the rails more than this share of the golden run: compared over a shorter horizon.
LIFT_OFF_CHAOTIC = 0.2
CHAOTIC_HORIZON_S = 0.1  # s
CHAOTIC_TOL = 1.0e-5  # m (rad), 50x the deviation measured at 0.1 s across Intel and AMD
CONFIGS = Path(__file__).resolve().parents[1] / "configs" / "vehicles"
#: (vehicle, km/h, spectrum). On rigid track the trunk-line spectrum's short waves lift the wheels
#: off the rails much of the time at these speeds (no track compliance to absorb them); the third
#: case, the high-speed spectrum, keeps every wheel in contact (the costlier path per wheel).
CASES = (
    ("high_speed_car", 300.0, SPECTRUM),
    ("manchester_vehicle1", 200.0, SPECTRUM),
    ("high_speed_car", 300.0, "chinese_high_speed"),
)


# --- replay kernels: the wheel contacts of a step alone, on recorded states ---------------------
@njit
def _replay_contacts(n, rec_q, rec_qd, rec_s, per_record, dt, speed, bodies, model, work,
                     geometry_only):  # fmt: skip
    """``n`` steps of the 8 wheels' contact (or trace-line geometry) as vehicle_forces did it
    before the contact optimisation (public kernels, one wheel at a time): for older trees."""
    i_s0, i_ds, irr_table = model[7], model[8], model[9]
    wheel, wheel_meta, rail, rail_meta, cp = model[10], model[11], model[12], model[13], model[14]
    klr, knu, kval, ksl = model[15], model[16], model[17], model[18]
    ws, rs, patch, load, work_irr = work[1], work[2], work[3], work[4], work[5]
    m = rec_q.shape[0]
    checksum = 0.0
    for k in range(n):
        r = (k // per_record) % m
        s = rec_s[r] + (k % per_record) * speed * dt
        for w in range(V.N_WHEELSETS):
            irr = _wheelset_inputs(rec_q[r], rec_qd[r], w, s, bodies, i_s0, i_ds, irr_table, ws,
                                   work_irr)  # fmt: skip
            for side_index in range(2):
                side = _rail_inputs(irr, side_index, speed, rs)
                if geometry_only:
                    wheel_rail_geometry(side, ws[CL.WS_LATERAL], ws[CL.WS_VERTICAL],
                                        ws[CL.WS_ROLL], ws[CL.WS_YAW], rs[CL.RS_LATERAL],
                                        rs[CL.RS_VERTICAL], 0.0, wheel, wheel_meta, rail,
                                        rail_meta, patch)  # fmt: skip
                    checksum += patch[0, CL.GAP]
                else:
                    wheel_contact(side, speed, ws, rs, wheel, wheel_meta, rail, rail_meta, cp,
                                  klr, knu, kval, ksl, patch, load)  # fmt: skip
                    checksum += load[CL.LOAD_FY]
    return checksum


@njit(_nrt=False)
def _replay_contacts_core(n, rec_q, rec_qd, rec_s, per_record, dt, speed, bodies, model, work,
                          scan, geometry_only, creep_state, relax):  # fmt: skip
    """The same through the kernels vehicle_forces_core uses (compiled without NRT like it,
    roll and yaw trigonometry once per wheelset, a scan work array, the creep relaxation)."""
    i_s0, i_ds, irr_table = model[7], model[8], model[9]
    wheel, wheel_meta, rail, rail_meta, cp = model[10], model[11], model[12], model[13], model[14]
    klr, knu, kval, ksl = model[15], model[16], model[17], model[18]
    ws, rs, patch, load, work_irr = work[1], work[2], work[3], work[4], work[5]
    m = rec_q.shape[0]
    checksum = 0.0
    for k in range(n):
        r = (k // per_record) % m
        s = rec_s[r] + (k % per_record) * speed * dt
        for w in range(V.N_WHEELSETS):
            irr = _wheelset_inputs(rec_q[r], rec_qd[r], w, s, bodies, i_s0, i_ds, irr_table, ws,
                                   work_irr)  # fmt: skip
            cos_roll = math.cos(ws[CL.WS_ROLL])
            sin_roll = math.sin(ws[CL.WS_ROLL])
            cos_yaw = math.cos(ws[CL.WS_YAW])
            sin_yaw = math.sin(ws[CL.WS_YAW])
            for side_index in range(2):
                side = _rail_inputs(irr, side_index, speed, rs)
                if geometry_only:
                    G.wheel_rail_geometry_trig(
                        side, ws[CL.WS_LATERAL], ws[CL.WS_VERTICAL], cos_roll, sin_roll,
                        cos_yaw, sin_yaw, rs[CL.RS_LATERAL], rs[CL.RS_VERTICAL], 0.0, wheel,
                        wheel_meta, rail, rail_meta, patch, scan,
                    )  # fmt: skip
                    checksum += patch[0, CL.GAP]
                else:
                    W.wheel_contact_trig(
                        side, speed, ws, rs, cos_roll, sin_roll, cos_yaw, sin_yaw, wheel,
                        wheel_meta, rail, rail_meta, cp, klr, knu, kval, ksl, patch, load, scan,
                        creep_state[2 * w + side_index], relax,
                    )  # fmt: skip
                    checksum += load[CL.LOAD_FY]
    return checksum


@njit(inline="always")
def _wheelset_inputs(q, qd, w, s, bodies, i_s0, i_ds, irr_table, ws, work_irr):
    """Wheelset state (tangent track) into ``ws``; the irregularity under it."""
    body = V.WHEELSET_1 + w
    i = body * V.COORDS_PER_BODY
    ws[CL.WS_LATERAL] = q[i + V.LATERAL]
    ws[CL.WS_VERTICAL] = q[i + V.VERTICAL]
    ws[CL.WS_ROLL] = q[i + V.ROLL]
    ws[CL.WS_YAW] = q[i + V.YAW]
    ws[CL.WS_LATERAL_RATE] = qd[i + V.LATERAL]
    ws[CL.WS_VERTICAL_RATE] = qd[i + V.VERTICAL]
    ws[CL.WS_ROLL_RATE] = qd[i + V.ROLL]
    ws[CL.WS_YAW_RATE] = qd[i + V.YAW]
    ws[CL.WS_SPIN_RATE] = qd[i + V.PITCH]
    ws[CL.WS_FORWARD_RATE] = 0.0
    return IR.irregularity_at(s + bodies[body, M.BODY_X], i_s0, i_ds, irr_table, work_irr)


@njit(inline="always")
def _rail_inputs(irr, side_index, speed, rs):
    """The rail under one wheel (rigid track: the irregularity) into ``rs``; returns the side."""
    row_z = IR.IRR_VERTICAL_LEFT if side_index == 0 else IR.IRR_VERTICAL_RIGHT
    row_y = IR.IRR_LATERAL_LEFT if side_index == 0 else IR.IRR_LATERAL_RIGHT
    rs[CL.RS_VERTICAL] = irr[row_z]
    rs[CL.RS_LATERAL] = irr[row_y]
    rs[CL.RS_ROLL] = 0.0
    rs[CL.RS_VERTICAL_RATE] = speed * irr[IR.IRR_COMPONENTS + row_z]
    rs[CL.RS_LATERAL_RATE] = speed * irr[IR.IRR_COMPONENTS + row_y]
    rs[CL.RS_ROLL_RATE] = 0.0
    return 1.0 if side_index == 0 else -1.0


# --- set-up -----------------------------------------------------------------------------------
def load(name):
    return vehicle_from_dict(yaml.safe_load((CONFIGS / f"{name}.yaml").read_text()))


def faded_irregularity(spectrum: str, length: float, fade_from: float) -> IR.Irregularity:
    """The realisation, zero before ``fade_from`` and faded in (cos^2) over FADE_M after it.

    The car starts from its equilibrium on perfect track; a realisation switched on at full
    amplitude under the wheels would be an impulsive start (a few mm of sudden misalignment).
    The rates stay the exact s-derivatives of the faded values.
    """
    irr = IR.generate(spectrum, length_m=length, seed=SEED)
    s = irr.s
    x = np.clip((s - fade_from) / FADE_M, 0.0, 1.0)
    w = 0.5 - 0.5 * np.cos(np.pi * x)
    dw = np.where((x > 0.0) & (x < 1.0), 0.5 * np.pi / FADE_M * np.sin(np.pi * x), 0.0)
    n = IR.IRR_COMPONENTS
    values = irr.table[:n] * w
    rates = irr.table[n:] * w + irr.table[:n] * dw
    return IR.Irregularity(s=s, table=np.ascontiguousarray(np.vstack([values, rates])),
                           spectrum=irr.spectrum, band=irr.band, seed=irr.seed)  # fmt: skip


def simulation(name: str, speed_kmh: float, spectrum: str, duration: float) -> Simulation:
    """Car centre at START_M; the irregularity fades in from just ahead of the front wheelset."""
    speed = speed_kmh / 3.6
    car = load(name)
    front = car.geometry.half_bogie_distance + car.geometry.half_wheelbase
    length = START_M + speed * duration + front + 20.0
    irregularity = faded_irregularity(spectrum, length, START_M + front + 2.0)
    return Simulation(car, speed=speed, irregularity=irregularity, dt=DT, start=START_M)


def best_time(run, repeats):
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best


def golden_trajectory(name, speed_kmh, spectrum):
    """GOLDEN_S recorded after the warm-up (fade-in) of a fixed-seed run, with the share of
    wheel-samples in the air (no loaded contact patch)."""
    sim = simulation(name, speed_kmh, spectrum, WARM_S + GOLDEN_S)
    sim.run(WARM_S)
    res = sim.run(GOLDEN_S, record_rate=1.0 / (GOLDEN_EVERY * DT))
    lift_off = float(np.mean(res.wheel[:, :, M.WO_PATCHES] == 0))
    return {"q": res.q.tolist(), "final_q": sim.q.tolist(), "final_qd": sim.qd.tolist(),
            "lift_off": lift_off}  # fmt: skip


def golden_check(key, stored, fresh) -> dict:
    """The case's verdict: the largest deviation of positions (m, rad) over the compared horizon
    against its tolerance; a chaotic (mostly airborne) case over CHAOTIC_HORIZON_S only."""
    deviation = np.max(np.abs(np.asarray(stored["q"]) - np.asarray(fresh["q"])), axis=1)
    final = float(np.max(np.abs(np.asarray(stored["final_q"]) - np.asarray(fresh["final_q"]))))
    full = max(float(deviation.max()), final)
    if fresh["lift_off"] > LIFT_OFF_CHAOTIC:
        horizon, tolerance = CHAOTIC_HORIZON_S, CHAOTIC_TOL
        compared = float(deviation[: int(round(horizon / (GOLDEN_EVERY * DT)))].max())
    else:
        horizon, tolerance, compared = GOLDEN_S, GOLDEN_TOL, full
    return {"case": key, "lift_off": fresh["lift_off"], "horizon_s": horizon,
            "tolerance": tolerance, "deviation": compared, "deviation_full": full,
            "verdict": "ok" if compared <= tolerance else "CHANGED"}  # fmt: skip


def measure(name, speed_kmh, spectrum, seconds, repeats):
    start = time.perf_counter()
    sim = simulation(name, speed_kmh, spectrum, WARM_S + seconds)
    setup_s = time.perf_counter() - start
    start = time.perf_counter()
    sim.advance(10)
    compile_s = time.perf_counter() - start
    n_steps = int(round(seconds / DT))

    def run():
        sim.reset()
        sim.run(WARM_S)
        run.res = sim.run(seconds)

    walls = []
    for _ in range(repeats):
        run()
        walls.append(run.res.wall_s)
    res = run.res
    wall = min(walls)
    step_us = wall / n_steps * 1e6

    # breakdown on the recorded states of the last run (1 kHz: 10 steps per record)
    rec_q = np.ascontiguousarray(res.q)
    rec_qd = np.ascontiguousarray(res.qd)
    rec_s = np.ascontiguousarray(res.s)
    per_record = int(round(1.0 / (1000.0 * DT)))
    bodies = sim.tables.bodies
    model, work = sim._model, sim._work
    scan = np.empty(getattr(G, "SCAN_WORK_SIZE", 1))
    creep = sim.creep_state.copy()
    parts = {}
    replay_compile = 0.0
    for key, geometry_only in (("contacts", False), ("geometry", True)):

        def kernel(n, g=geometry_only):
            if WITH_SCAN:
                return _replay_contacts_core(n, rec_q, rec_qd, rec_s, per_record, DT, sim.speed,
                                             bodies, model, work, scan, g, creep,
                                             sim._relax)  # fmt: skip
            return _replay_contacts(n, rec_q, rec_qd, rec_s, per_record, DT, sim.speed, bodies,
                                    model, work, g)  # fmt: skip

        start = time.perf_counter()
        kernel(10)
        replay_compile += time.perf_counter() - start
        parts[key] = best_time(lambda k=kernel: k(n_steps), repeats) / n_steps * 1e6
    rate = seconds / wall
    return {
        "case": f"{name} {speed_kmh:.0f} km/h {spectrum}",
        "vehicle": name,
        "spectrum": spectrum,
        "speed_kmh": speed_kmh,
        "simulated_s": seconds,
        "steps": n_steps,
        "wall_s": wall,
        "sim_per_wall": rate,
        "ratio_to_target": rate / TARGET,
        "step_us": step_us,
        "contacts_us": parts["contacts"],
        "contact_us": parts["contacts"] / V.N_WHEELS,
        "geometry_us": parts["geometry"],
        "rest_us": step_us - parts["contacts"],
        "contact_share": parts["contacts"] / step_us,
        "wheels_in_contact": float(np.mean(res.wheel[:, :, M.WO_PATCHES] > 0)),
        "geometry_share": parts["geometry"] / step_us,
        "setup_s": setup_s,
        "compile_s": compile_s,
        "replay_compile_s": replay_compile,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated s per timing")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--record-golden", action="store_true",
                        help="store the 0.5 s golden trajectories anew")  # fmt: skip
    parser.add_argument("--golden-only", action="store_true", help="skip the timing")
    args = parser.parse_args()
    path = RESULTS / "vehicle.json"
    previous = json.loads(path.read_text()) if path.exists() else {}
    golden = {} if args.record_golden else dict(previous.get("golden", {}))

    rows = [] if args.golden_only else [measure(*c, args.seconds, args.repeats) for c in CASES]
    checks = []
    for name, kmh, spectrum in CASES:
        fresh = golden_trajectory(name, kmh, spectrum)
        key = f"{name}@{kmh:.0f}/{spectrum}"
        if key not in golden:
            golden[key] = {"spectrum": spectrum, "seed": SEED, "duration_s": GOLDEN_S,
                           "every_steps": GOLDEN_EVERY, **fresh}  # fmt: skip
            checks.append({"case": key, "lift_off": fresh["lift_off"], "horizon_s": GOLDEN_S,
                           "tolerance": 0.0, "deviation": 0.0, "deviation_full": 0.0,
                           "verdict": "recorded"})  # fmt: skip
        else:
            checks.append(golden_check(key, golden[key], fresh))

    columns = [("case", "case", "s"), ("sim_per_wall", "sim s/wall s", ".2f"),
               ("ratio_to_target", "x target", ".2f"), ("step_us", "us/step", ".2f"),
               ("contacts_us", "8 contacts us", ".2f"), ("geometry_us", "8 geom us", ".2f"),
               ("rest_us", "rest us", ".2f"), ("contact_share", "contact share", ".0%"),
               ("wheels_in_contact", "in contact", ".0%"),
               ("compile_s", "compile s", ".2f")]  # fmt: skip
    print(f"35-DOF car on rigid tangent track with irregularity (seed {SEED}), "
          f"dt = {DT:g} s, {args.seconds:g} s simulated, best of {args.repeats}")  # fmt: skip
    if rows:
        print(table(rows, columns))
    print(table(checks, [("case", "golden", "s"), ("lift_off", "wheels off", ".0%"),
                         ("horizon_s", "compared s", "g"), ("deviation", "max |dq|", ".2e"),
                         ("tolerance", "tolerance", ".0e"),
                         ("deviation_full", f"max |dq| {GOLDEN_S:g} s", ".2e"),
                         ("verdict", "verdict", "s")]))  # fmt: skip
    for row in rows:
        verdict = "meets" if row["sim_per_wall"] >= TARGET else "MISSES"
        print(f"{row['case']}: {row['sim_per_wall']:.1f}x real time, {verdict} the "
              f"{TARGET:.0f}x target")  # fmt: skip
    # --golden-only keeps the last full run's timings, with the machine they were measured on
    cases = rows if rows else previous.get("cases", [])
    timed_on = previous.get("cases_machine", previous.get("machine")) if not rows else None
    out = write("vehicle", {"target_sim_per_wall": TARGET, "dt": DT,
                            "seed": SEED, "cases": cases, "cases_machine": timed_on,
                            "golden_checks": checks,
                            "golden_tolerance": GOLDEN_TOL, "golden_chaotic": {
                                "lift_off_above": LIFT_OFF_CHAOTIC,
                                "horizon_s": CHAOTIC_HORIZON_S, "tolerance": CHAOTIC_TOL},
                            "golden": golden})  # fmt: skip
    print(f"written {out}")
    return 0 if all(c["verdict"] != "CHANGED" for c in checks) else 1


if __name__ == "__main__":
    raise SystemExit(main())
