"""Environment steps per second of vtenv/YawDamper-v0 at 100 Hz control: single and batched.

Every case runs the default scenario ``tangent_worn_wheels`` (high-speed car, worn-wheel
stand-in, 400 km/h, Chinese high-speed irregularity, dt = 1e-4 s, actuators and monitors at
1 kHz, so one control step is 100 physics steps) with the passive car (mode hybrid, zero
action), from ``reset(seed=0)`` and ``--warm`` untimed steps, best of ``--repeats``:

* single env (``gymnasium.make``) on the default flexible track, on the lumped track and on the
  rigid track (reference);
* physics only on the flexible track: the same run through ``Simulation.advance`` in 0.2 s
  chunks, no environment around it (``x physics`` = env time / physics-only time: the share
  of the environment's own work around the physics -- actuators, sensors, monitors, reward;
  a control step is one jitted call, :func:`vtenv.physics.solver.control_step`);
* batched (``gymnasium.make_vec``: :class:`vtenv.env.vector.YawDamperVectorEnv`, one jitted
  call per control step for all cars, :func:`vtenv.physics.solver.control_step_batch`) with
  1, 8 and 64 cars on the flexible track, timed over about ``--vehicle-steps`` car-steps;
  per-vehicle throughput = cars x steps / CPU time. ``x single`` compares it with the single
  env timed over the same window of its episode (the same steps after the same warm-up, seed
  0 = the batch's first car): a step costs more once the car hunts (flange contact) and the
  1-car batch's 1600 steps cross the 10 s episode's end and reset, so the single env's 400
  headline steps are not the same work.

Targets (issue 5, one core): >= 100 steps/s flexible, >= 1000 lumped, batched per vehicle no
worse than single. Rates are car-steps per second of this process's CPU time
(``time.process_time``; everything runs on one thread), the measure of one core's worth of
work that a shared machine does not distort much; wall-clock rates are recorded beside them.
Compile time (first make + reset + step in a fresh numba cache, then the batched kernel's first
call) and construction times are reported apart. The machine's load
average is recorded: the figures are only as good as the core was free.

    python benchmarks/bench_env.py [--steps N] [--warm N] [--repeats N] [--vehicle-steps N]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

# A fresh cache directory: the first call measures a real compilation, not a cache load.
os.environ.setdefault("NUMBA_CACHE_DIR", tempfile.mkdtemp(prefix="vtenv-bench-numba-"))
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core: CPU time = the work of one thread
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(ROOT))  # agents/

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from _common import table, write  # noqa: E402

import vtenv  # noqa: E402,F401  (registers the ids)

ENV_ID = "vtenv/YawDamper-v0"
SEED = 0
TARGETS = {"flexible": 100.0, "lumped": 1000.0}


def run_single(env, steps, warm):
    zero = np.zeros(env.action_space.shape, np.float32)
    env.reset(seed=SEED)
    for _ in range(warm):
        env.step(zero)
    start, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(zero)
        if terminated or truncated:
            env.reset(seed=SEED)
    return time.perf_counter() - start, time.process_time() - cpu


def run_physics(env, steps, warm):
    u = env.unwrapped
    env.reset(seed=SEED)
    per_step = u.updates_per_step * u.physics_per_update
    u.sim.advance(warm * per_step)
    chunk = int(round(0.2 / u.dt))
    left = steps * per_step
    start, cpu = time.perf_counter(), time.process_time()
    while left > 0:
        u.sim.advance(min(chunk, left))
        left -= chunk
    return time.perf_counter() - start, time.process_time() - cpu


def run_vector(venv, steps, warm):
    zero = np.zeros(venv.action_space.shape, np.float32)
    venv.reset(seed=SEED)
    for _ in range(warm):
        venv.step(zero)
    start, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        venv.step(zero)  # next-step autoreset: a finished car resets inside step
    return time.perf_counter() - start, time.process_time() - cpu


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=400, help="timed control steps, single")
    parser.add_argument("--warm", type=int, default=50, help="untimed steps first (fade-in)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--vehicle-steps", type=int, default=1600,
                        help="timed car-steps per batched case (this / cars, >= 20)")  # fmt: skip
    parser.add_argument("--batches", type=int, nargs="+", default=[1, 8, 64])
    args = parser.parse_args()
    load_before = os.getloadavg()

    start = time.perf_counter()
    env = gym.make(ENV_ID)
    env.reset(seed=SEED)
    env.step(np.zeros(env.action_space.shape, np.float32))
    compile_s = time.perf_counter() - start
    start = time.perf_counter()
    gym.make(ENV_ID).close()
    make_s = time.perf_counter() - start
    u = env.unwrapped
    control_hz = u.config.control_rate_hz
    start = time.perf_counter()
    probe = gym.make_vec(ENV_ID, num_envs=2)
    probe.reset(seed=SEED)
    probe.step(np.zeros(probe.action_space.shape, np.float32))
    batch_compile_s = time.perf_counter() - start
    probe.close()

    rows = []

    def add(case, track, vehicles, steps, runs):
        wall = min(r[0] for r in runs)
        cpu = min(r[1] for r in runs)
        n = vehicles * steps
        rate = n / cpu
        row = {"case": case, "track": track, "vehicles": vehicles, "timed_steps": steps,
               "steps_per_second": rate, "ms_per_vehicle_step": cpu / n * 1e3,
               "wall_steps_per_second": n / wall, "sim_per_cpu_s": rate / control_hz}  # fmt: skip
        if track in TARGETS and case.startswith("single"):
            row["target"] = TARGETS[track]
            row["ratio_to_target"] = rate / TARGETS[track]
        rows.append(row)
        print(f"  {case}: {rate:,.1f} steps/s per CPU s ({n / wall:,.1f} per wall s)", flush=True)

    envs = {"flexible": env}
    for track in ("lumped", "rigid"):
        envs[track] = gym.make(ENV_ID, track=track)
    for track in ("flexible", "lumped", "rigid"):
        runs = [run_single(envs[track], args.steps, args.warm) for _ in range(args.repeats)]
        add(f"single env, {track}", track, 1, args.steps, runs)
    runs = [run_physics(env, args.steps, args.warm) for _ in range(args.repeats)]
    add("physics only (Simulation.advance), flexible", "flexible", 1, args.steps, runs)
    construct = {}
    window = {}  # cars -> single env's steps per CPU s over the batched case's window
    for cars in args.batches:
        start = time.perf_counter()
        venv = gym.make_vec(ENV_ID, num_envs=cars)
        construct[cars] = time.perf_counter() - start
        steps = max(20, args.vehicle_steps // cars)
        runs = [run_vector(venv, steps, args.warm) for _ in range(args.repeats)]
        add(f"batched x{cars} (make_vec), flexible", "flexible", cars, steps, runs)
        venv.close()
        # the single env over the same window of its episode (the cost per step depends on
        # where the car is in it: flange contact once it hunts, a reset at the episode's end)
        runs = [run_single(env, steps, args.warm) for _ in range(args.repeats)]
        window[cars] = steps / min(r[1] for r in runs)

    single = {r["track"]: r["steps_per_second"] for r in rows if r["case"].startswith("single")}
    physics_ms = next(r["ms_per_vehicle_step"] for r in rows if r["case"].startswith("physics"))
    for row in rows:
        flexible = row["track"] == "flexible"
        row["x_physics"] = row["ms_per_vehicle_step"] / physics_ms if flexible else None
        if row["case"].startswith("batched"):
            same = window[row["vehicles"]]
            row["single_same_window_steps_per_second"] = same
            row["per_vehicle_vs_single"] = row["steps_per_second"] / same
            row["per_vehicle_vs_single_headline"] = row["steps_per_second"] / single["flexible"]
    load_after = os.getloadavg()
    columns = [("case", "case", "s"), ("steps_per_second", "car-steps/CPU s", ",.1f"),
               ("wall_steps_per_second", "car-steps/wall s", ",.1f"),
               ("ms_per_vehicle_step", "CPU ms/car-step", ".3f"),
               ("ratio_to_target", "x target", ".2f"),
               ("per_vehicle_vs_single", "x single", ".2f"),
               ("single_same_window_steps_per_second", "single, same window", ",.1f")]  # fmt: skip
    print(f"{ENV_ID}: {u.scenario.name}, {u.episode_speed * 3.6:.0f} km/h, default track "
          f"{u.scenario.track.model}, control {control_hz:g} Hz, actuators "
          f"{u.config.actuator_update_hz:g} Hz, dt {u.dt:g} s; best of {args.repeats}")  # fmt: skip
    print(f"compile: first make+reset+step {compile_s:.1f} s, first batched step "
          f"{batch_compile_s:.1f} s; warm make {make_s:.2f} s; make_vec "
          + ", ".join(f"x{k} {v:.2f} s" for k, v in construct.items()))  # fmt: skip
    print(
        f"load average before {load_before[0]:.2f}, after {load_after[0]:.2f} "
        f"({os.cpu_count()} cores)"
    )
    print(table(rows, columns))
    path = write("env", {"env_id": ENV_ID, "scenario": u.scenario.name,
                         "default_track": u.scenario.track.model, "control_rate_hz": control_hz,
                         "actuator_update_hz": u.config.actuator_update_hz, "dt": u.dt,
                         "speed_kmh": u.episode_speed * 3.6, "seed": SEED,
                         "steps": args.steps, "warm_steps": args.warm, "repeats": args.repeats,
                         "compile_s": compile_s, "batch_compile_s": batch_compile_s,
                         "make_s": make_s, "make_vec_s": construct,
                         "load_average_before": load_before, "load_average_after": load_after,
                         "targets": TARGETS, "cases": rows})  # fmt: skip
    print(f"written {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
