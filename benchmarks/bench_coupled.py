"""Simulated seconds per wall second of the full coupled model: the 35-DOF car on its track,
and the batched environment's throughput, timed against a baseline commit in the same run.

The issue-4 benchmark, extended for issue 16. Each case runs ``Simulation.run`` (1 kHz records,
as a user runs it) on tangent track with irregularity, coupled through the contact to

* ``flexible``: the default CHN60 ballasted track (modal rails 90/60/120 modes on a 36 m segment
  that follows the car, 59 sleepers, ballast blocks; 835 track DOF),
* ``lumped``: rail masses under each wheel on the flexible track's quasi-static point stiffness,
* ``rigid``: for reference (issue 3's model).

Case: the Chinese passenger car at 160 km/h on the Chinese trunk-line spectrum (the scenario
``tangent_irregularity``); ``--all-cases`` adds the high-speed car at 300 km/h on the Chinese
high-speed spectrum. Each figure is the best of ``--repeats`` runs of ``--seconds`` simulated
seconds after a warm-up (the irregularity fades in ahead of the car).

Side by side (issue 16): every case runs in a subprocess, alternately with this tree and with a
git worktree of ``--baseline`` (default 0f715cb, the issue's reference; made in a temporary
directory unless ``--baseline-tree`` names one), ``--rounds`` times, best of each; the ratio is
this tree's real-time factor over the baseline's. This tree runs at dt = 1e-4 s (``explicit``)
and at the step rule's step (``auto``, vtenv/physics/step_rule.py); the baseline at 1e-4 s.
Then the batched environment (``gymnasium.make_vec``, the default scenario on the lumped track
and the step rule's step) against the single environment in wall-clock env steps per second,
for both trees. Compile time stays out of the timings (a warm-up call, a numba cache per tree).

    python benchmarks/bench_coupled.py [--seconds S] [--repeats N] [--rounds R] [--all-cases]
        [--baseline COMMIT] [--baseline-tree PATH] [--no-baseline]
    python benchmarks/bench_coupled.py --parts     # each part's cost per step, this tree
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_CACHE_DIR", tempfile.mkdtemp(prefix="vtenv-bench-numba-"))
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from _common import table, write  # noqa: E402

DT = 1.0e-4
BASELINE = "0f715cb"
TARGETS = {"flexible": 3.0, "lumped": 1.0, "rigid": 4.0}  # x the baseline's real-time factor
CASES = (
    ("chinese_passenger_car", 160.0, "chinese_trunk_line"),
    ("high_speed_car", 300.0, "chinese_high_speed"),
)
TRACKS = ("flexible", "lumped", "rigid")
WARM_S = 0.6
START_M = 20.0
SEED = 1
ENV_ID = "vtenv/YawDamper-v0"
ENV_BATCHES = (2, 8)


def simulation(name, speed_kmh, spectrum, track, seconds, dt=DT):
    """The case's simulation (``dt`` "auto": the step rule's step, a tree that has it)."""
    from vtenv.config.loader import read_yaml
    from vtenv.config.scenario import VEHICLE_DIR
    from vtenv.physics.simulator import Simulation
    from vtenv.physics.track import irregularity as IR
    from vtenv.physics.vehicle.params import vehicle_from_dict

    car = vehicle_from_dict(read_yaml(VEHICLE_DIR / f"{name}.yaml"))
    speed = speed_kmh / 3.6
    length = START_M + speed * (seconds + WARM_S) + 60.0
    irr = IR.generate(spectrum, length_m=length, seed=SEED)
    irr = IR.fade_in(irr, START_M + 15.0, 25.0)
    if dt == "auto":
        sim = Simulation(car, speed=speed, irregularity=irr, start=START_M, track=track)
        sim.choose_step(1000.0)
        return sim
    return Simulation(car, speed=speed, irregularity=irr, start=START_M, track=track, dt=dt)


def measure(name, speed_kmh, spectrum, track, seconds, repeats, dt=DT):
    """One case's timing in this process (whichever vtenv is first on the path)."""
    from vtenv.physics.vehicle import model as M

    started = time.perf_counter()
    sim = simulation(name, speed_kmh, spectrum, track, (seconds + WARM_S) * repeats, dt)
    setup_s = time.perf_counter() - started
    started = time.perf_counter()
    sim.advance(10)
    compile_s = time.perf_counter() - started
    walls = []
    for _ in range(repeats):
        sim.reset()
        sim.run(WARM_S)
        res = sim.run(seconds)
        walls.append(res.wall_s)
    wall = min(walls)
    return {
        "case": f"{name} {speed_kmh:.0f} km/h {spectrum}",
        "track": track,
        "dt_s": sim.dt,
        "simulated_s": seconds,
        "wall_s": wall,
        "sim_per_wall": seconds / wall,
        "step_us": wall / (seconds / sim.dt) * 1e6,
        "track_dof": int(sim.track_q.size) if track != "rigid" else 0,
        "wheels_in_contact": float(np.mean(res.wheel[:, :, M.WO_PATCHES] > 0)),
        "lateral_force_max_kN": float(np.max(np.abs(res.wheel[:, :, M.WO_LATERAL_FORCE])) / 1e3),
        "setup_s": setup_s,
        "compile_s": compile_s,
    }


def measure_env(cars, track, dt, steps, warm):
    """Wall-clock env steps per second: the single env (``cars`` 0) or ``cars`` batched."""
    import gymnasium as gym

    import vtenv  # noqa: F401  (registers the ids)

    options = {"track": track}
    if dt == "auto":
        options["dt_s"] = "auto"
    if cars == 0:
        env = gym.make(ENV_ID, **options)
        zero = np.zeros(env.action_space.shape, np.float32)
        env.reset(seed=SEED)
        for _ in range(warm):
            env.step(zero)
        start = time.perf_counter()
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(zero)
            if terminated or truncated:
                env.reset(seed=SEED)
        wall = time.perf_counter() - start
        n, threads = steps, 1
        dt_s = env.unwrapped.dt
    else:
        venv = gym.make_vec(ENV_ID, num_envs=cars, **options)
        zero = np.zeros(venv.action_space.shape, np.float32)
        venv.reset(seed=SEED)
        for _ in range(warm):
            venv.step(zero)
        start = time.perf_counter()
        for _ in range(steps):
            venv.step(zero)
        wall = time.perf_counter() - start
        n = cars * steps
        core = getattr(venv.unwrapped, "core", None)
        threads = getattr(core.batch, "threads", 1) if core is not None else 1
        dt_s = venv.unwrapped.envs[0].dt
    return {"cars": cars, "track": track, "dt_s": dt_s, "car_steps": n,
            "steps_per_second": n / wall, "threads": threads}  # fmt: skip


def parts(steps: int = 10000) -> dict:
    """Cost per step (us) of each part, in this process: the whole step on each track, and the
    flexible track's kernels alone on the state the run left (rail motion under the wheels,
    accelerations, Zhai's update of the track state)."""
    from vtenv._jit import njit
    from vtenv.physics.track import flexible as FT

    @njit
    def loop_motion(n, q, qd, wheel_x, motion, model, work):
        for _ in range(n):
            FT.rail_motion_at_wheels(q, qd, wheel_x, motion, model, work)

    @njit
    def loop_derivatives(n, q, qd, loads, wheel_x, acc, model, work):
        for _ in range(n):
            FT.track_derivatives(q, qd, loads, wheel_x, acc, model, work)

    @njit
    def loop_update(n, q, qd, acc, acc_prev):
        for _ in range(n):
            FT.zhai_step(DT, False, q, qd, acc, acc_prev)

    out = {}
    name, speed, spectrum = CASES[0]
    for track in TRACKS:
        sim = simulation(name, speed, spectrum, track, 3.0)
        sim.advance(10)
        sim.reset()
        sim.run(WARM_S)
        started = time.perf_counter()
        sim.advance(steps)
        out[f"step, {track} track"] = (time.perf_counter() - started) / steps * 1e6
        if track != "flexible":
            continue
        fl = sim._flexible
        q, qd = sim.track_q.copy(), sim.track_qd.copy()
        acc, zero = np.zeros_like(q), np.zeros_like(q)
        loads, wheel_x = sim.rail_loads.copy(), sim._wheel_x.copy()
        motion = np.zeros_like(sim.rail_motion)
        calls = {
            "rail_motion_at_wheels": (loop_motion, (q, qd, wheel_x, motion, fl.model, fl.work)),
            "track_derivatives": (loop_derivatives, (q, qd, loads, wheel_x, acc, fl.model,
                                                     fl.work)),
            "zhai_step of the track": (loop_update, (q.copy(), qd.copy(), zero, zero.copy())),
        }  # fmt: skip
        for label, (kernel, arrays) in calls.items():
            kernel(10, *arrays)
            started = time.perf_counter()
            kernel(steps, *arrays)
            out[f"flexible: {label}"] = (time.perf_counter() - started) / steps * 1e6
    return out


def _worker(args) -> int:
    if args.worker == "sim":
        name, speed, spectrum = CASES[args.case]
        dt = "auto" if args.dt == "auto" else float(args.dt)
        row = measure(name, speed, spectrum, args.track, args.seconds, args.repeats, dt)
    else:
        row = measure_env(args.cars, args.track, args.dt, args.env_steps, args.env_warm)
    print("RESULT " + json.dumps(row))
    return 0


def _run_worker(tree: Path, cache: Path, argv: list[str]) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), NUMBA_CACHE_DIR=str(cache))
    script = Path(__file__).resolve()
    out = subprocess.run([sys.executable, str(script), *argv], env=env, cwd=str(tree),
                         capture_output=True, text=True)  # fmt: skip
    line = next((x for x in out.stdout.splitlines() if x.startswith("RESULT ")), None)
    if line is None:
        raise RuntimeError(f"worker {argv} in {tree} failed:\n{out.stderr[-3000:]}")
    return json.loads(line[len("RESULT ") :])


def _baseline_tree(commit: str, given: str | None) -> Path:
    if given:
        return Path(given)
    path = Path(tempfile.mkdtemp(prefix=f"vtenv-baseline-{commit}-")) / "tree"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(path), commit],
                   check=True, capture_output=True)  # fmt: skip
    return path


def _best(rows: list[dict], key: str) -> dict:
    return max(rows, key=lambda r: r[key])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="simulated s per timing")
    parser.add_argument("--repeats", type=int, default=2, help="timings per worker, best")
    parser.add_argument("--rounds", type=int, default=2, help="alternating workers per tree")
    parser.add_argument("--all-cases", action="store_true", help="also the high-speed car")
    parser.add_argument("--baseline", default=BASELINE)
    parser.add_argument("--baseline-tree", default=None, help="a checkout of --baseline")
    parser.add_argument("--no-baseline", action="store_true")
    parser.add_argument("--parts", action="store_true", help="only each part's cost per step")
    parser.add_argument("--env-steps", type=int, default=150, help="timed env steps per case")
    parser.add_argument("--env-warm", type=int, default=20)
    parser.add_argument("--worker", choices=("sim", "env"), help=argparse.SUPPRESS)
    parser.add_argument("--case", type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument("--track", default="rigid", help=argparse.SUPPRESS)
    parser.add_argument("--dt", default=str(DT), help=argparse.SUPPRESS)
    parser.add_argument("--cars", type=int, default=0, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        return _worker(args)
    if args.parts:
        for label, us in parts().items():
            print(f"  {label}: {us:.1f} us/step")
        return 0
    load_before = os.getloadavg()
    trees = {"this": (ROOT, Path(tempfile.mkdtemp(prefix="vtenv-bench-this-")))}
    if not args.no_baseline:
        trees["baseline"] = (_baseline_tree(args.baseline, args.baseline_tree),
                             Path(tempfile.mkdtemp(prefix="vtenv-bench-base-")))  # fmt: skip
    runs = [("this", "explicit", str(DT)), ("this", "auto", "auto")]
    if not args.no_baseline:
        runs.insert(0, ("baseline", "explicit", str(DT)))
    common = ["--seconds", str(args.seconds), "--repeats", str(args.repeats)]
    rows = []
    cases = range(len(CASES)) if args.all_cases else range(1)
    for case in cases:
        for track in TRACKS:
            found: dict = {}
            for _ in range(args.rounds):  # alternate the trees: a load change hits both
                for tree, step, dt in runs:
                    argv = ["--worker", "sim", "--case", str(case), "--track", track,
                            "--dt", dt, *common]  # fmt: skip
                    row = _run_worker(*trees[tree], argv)
                    found.setdefault((tree, step), []).append(row)
            base = (
                _best(found[("baseline", "explicit")], "sim_per_wall")
                if not args.no_baseline
                else None
            )
            for (tree, step), measured in found.items():
                row = dict(_best(measured, "sim_per_wall"), tree=tree, step=step)
                if base is not None:
                    row["x_baseline"] = row["sim_per_wall"] / base["sim_per_wall"]
                    if tree == "this" and step == "auto":
                        row["target_x_baseline"] = TARGETS[track]
                rows.append(row)
                print(
                    f"  {row['case']} {track} {tree} {step}: {row['sim_per_wall']:.2f} x real "
                    f"time, dt {row['dt_s']:g} s, {row['step_us']:.1f} us/step"
                    + (f", {row['x_baseline']:.2f} x baseline" if base else ""),
                    flush=True,
                )
    env_rows = []
    for tree in trees:
        dt = "auto" if tree == "this" else str(DT)
        found = {}
        for _ in range(args.rounds):
            for cars in (0, *ENV_BATCHES):
                steps = max(20, args.env_steps // max(cars, 1))
                argv = ["--worker", "env", "--cars", str(cars), "--track", "lumped", "--dt", dt,
                        "--env-steps", str(steps), "--env-warm", str(args.env_warm)]  # fmt: skip
                found.setdefault(cars, []).append(_run_worker(*trees[tree], argv))
        single = _best(found[0], "steps_per_second")["steps_per_second"]
        for cars, measured in found.items():
            row = dict(_best(measured, "steps_per_second"), tree=tree)
            row["x_single"] = row["steps_per_second"] / single
            env_rows.append(row)
            print(
                f"  env {tree} lumped cars {cars}: {row['steps_per_second']:.0f} car-steps/s "
                f"(wall), {row['x_single']:.2f} x single, {row['threads']} threads",
                flush=True,
            )
    columns = [
        ("case", "case", "s"), ("track", "track", "s"), ("tree", "tree", "s"),
        ("step", "step", "s"), ("dt_s", "dt s", "g"), ("sim_per_wall", "sim s / wall s", ".2f"),
        ("x_baseline", "x baseline", ".2f"), ("step_us", "us/step", ".1f"),
    ]  # fmt: skip
    print(table(rows, columns))
    env_columns = [
        ("tree", "tree", "s"), ("cars", "cars (0 single)", "d"), ("dt_s", "dt s", "g"),
        ("steps_per_second", "car-steps/s wall", ".0f"), ("x_single", "x single", ".2f"),
        ("threads", "threads", "d"),
    ]  # fmt: skip
    print(table(env_rows, env_columns))
    path = write("coupled", {"baseline": None if args.no_baseline else args.baseline,
                             "seconds": args.seconds, "repeats": args.repeats,
                             "rounds": args.rounds, "load_before": load_before,
                             "load_after": os.getloadavg(), "cases": rows,
                             "env": env_rows})  # fmt: skip
    print(f"written {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
