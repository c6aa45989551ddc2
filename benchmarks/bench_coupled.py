"""Simulated seconds per wall second of the full coupled model: the 35-DOF car on its track.

The issue-4 benchmark. Each case runs ``Simulation.run`` (1 kHz records, as a user runs it) at
dt = 1e-4 s on tangent track with irregularity, coupled through the contact to

* ``flexible``: the default CHN60 ballasted track (modal rails 90/60/120 modes on a 36 m segment
  that follows the car, 59 sleepers, ballast blocks; 835 track DOF),
* ``lumped``: rail masses under each wheel on the flexible track's quasi-static point stiffness,
* ``rigid``: for reference (issue 3's model).

Cases: the Chinese passenger car at 160 km/h on the Chinese trunk-line spectrum (the scenario
``tangent_irregularity``) and the high-speed car at 300 km/h on the Chinese high-speed spectrum.
Each figure is the best of ``--repeats`` runs of ``--seconds`` simulated seconds after a warm-up
(the irregularity fades in ahead of the car); compile time (a fresh NUMBA_CACHE_DIR, first call)
is reported apart. Targets: flexible at least real time (1 simulated second per wall second) on
one core; the lumped figure reported beside it.

    python benchmarks/bench_coupled.py [--seconds S] [--repeats N]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_CACHE_DIR", tempfile.mkdtemp(prefix="vtenv-bench-numba-"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from _common import table, write  # noqa: E402

from vtenv.config.loader import read_yaml  # noqa: E402
from vtenv.config.scenario import VEHICLE_DIR  # noqa: E402
from vtenv.physics.simulator import Simulation  # noqa: E402
from vtenv.physics.track import irregularity as IR  # noqa: E402
from vtenv.physics.vehicle import model as M  # noqa: E402
from vtenv.physics.vehicle.params import vehicle_from_dict  # noqa: E402

DT = 1.0e-4
TARGETS = {"flexible": 1.0, "lumped": 1.0, "rigid": 20.0}  # simulated s per wall s
CASES = (
    ("chinese_passenger_car", 160.0, "chinese_trunk_line"),
    ("high_speed_car", 300.0, "chinese_high_speed"),
)
TRACKS = ("flexible", "lumped", "rigid")
WARM_S = 0.6
START_M = 20.0
SEED = 1


def simulation(name, speed_kmh, spectrum, track, seconds):
    car = vehicle_from_dict(read_yaml(VEHICLE_DIR / f"{name}.yaml"))
    speed = speed_kmh / 3.6
    length = START_M + speed * (seconds + WARM_S) + 60.0
    irr = IR.generate(spectrum, length_m=length, seed=SEED)
    irr = IR.fade_in(irr, START_M + 15.0, 25.0)
    return Simulation(car, speed=speed, irregularity=irr, start=START_M, track=track)


def measure(name, speed_kmh, spectrum, track, seconds, repeats):
    started = time.perf_counter()
    sim = simulation(name, speed_kmh, spectrum, track, (seconds + WARM_S) * repeats)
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
    rate = seconds / wall
    return {
        "case": f"{name} {speed_kmh:.0f} km/h {spectrum}",
        "track": track,
        "simulated_s": seconds,
        "wall_s": wall,
        "wall_s_median": float(np.median(walls)),
        "sim_per_wall": rate,
        "target": TARGETS[track],
        "ratio_to_target": rate / TARGETS[track],
        "step_us": wall / (seconds / DT) * 1e6,
        "track_dof": int(sim.track_q.size) if track != "rigid" else 0,
        "wheels_in_contact": float(np.mean(res.wheel[:, :, M.WO_PATCHES] > 0)),
        "lateral_force_max_kN": float(np.max(np.abs(res.wheel[:, :, M.WO_LATERAL_FORCE])) / 1e3),
        "setup_s": setup_s,
        "compile_s": compile_s,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=3.0, help="simulated s per timing")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    rows = [
        measure(name, speed, spectrum, track, args.seconds, args.repeats)
        for name, speed, spectrum in CASES
        for track in TRACKS
    ]
    columns = [
        ("case", "case", "s"), ("track", "track", "s"), ("sim_per_wall", "sim s / wall s", ".2f"),
        ("ratio_to_target", "x target", ".2f"), ("step_us", "us/step", ".1f"),
        ("track_dof", "track DOF", "d"), ("wheels_in_contact", "in contact", ".2f"),
        ("compile_s", "compile s", ".1f"),
    ]  # fmt: skip
    print(table(rows, columns))
    path = write("coupled", {"dt": DT, "seconds": args.seconds, "repeats": args.repeats,
                             "cases": rows})  # fmt: skip
    print(f"written {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
