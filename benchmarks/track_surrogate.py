"""Is the lumped track a fair stand-in for the flexible one when training agents? (issue 17)

The agents train on the lumped track (rail masses on the flexible track's point stiffness, about
3.5x faster) and are judged on the flexible one. That is fair if a controller sees the same
hunting on both: this runs passive and skyhook on ``vtenv/YawDamper-v0`` on both tracks, the
same held-out seeds, speeds and episodes, and compares the evaluation metrics
(``agents.evaluation``). The running-safety stops are switched off (limits out of reach) so that
both tracks' episodes run their whole length and the metrics compare like with like; the
criterion is every metric within ``--tolerance`` (10 %) of the flexible track's.

    python benchmarks/track_surrogate.py [--speeds 350 400] [--episodes 5] [--length-s 6]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import table, write  # noqa: E402

#: Safety limits out of reach: every episode runs to its end on both tracks.
NO_STOP = {
    "yq_limit": 10.0,
    "flange_climb_yq": 10.0,
    "unloading_ratio_limit": 10.0,
    "track_shift_force_limit_n": 1.0e9,
    "lift_off_fraction": 0.0,
}
METRICS = (
    "lateral_force_rms_kN",
    "frame_accel_rms_ms2",
    "frame_accel_peak_ms2",
    "derailment_quotient_2m_max",
    "axle_lateral_force_sum_2m_max_kN",
    "unloading_ratio_max",
    "hunting_share",
)
CONTROLLERS = ("passive", "skyhook")
SEED_START = 100_000


def compare_tracks(speeds, episodes: int, length_s: float) -> list[dict]:
    """Rows (speed, controller, metric, lumped, flexible, relative difference)."""
    import gymnasium as gym

    import vtenv  # noqa: F401  (registers the id)
    from agents.evaluation import compare, make_baseline

    seeds = list(range(SEED_START, SEED_START + episodes))
    rows = []
    for speed in speeds:
        results, wall = {}, {}
        for track in ("lumped", "flexible"):
            env = gym.make("vtenv/YawDamper-v0", track=track, episode_length_s=length_s,
                           speed_kmh=float(speed), **NO_STOP).unwrapped  # fmt: skip
            start = time.perf_counter()
            controllers = {name: make_baseline(name, env) for name in CONTROLLERS}
            results[track] = compare(env, controllers, seeds).metrics
            wall[track] = time.perf_counter() - start
        for name in CONTROLLERS:
            for key in METRICS:
                lumped = float(results["lumped"][name][key])
                flexible = float(results["flexible"][name][key])
                diff = (lumped - flexible) / flexible if flexible else (0.0 if not lumped else 1.0)
                rows.append({"speed_kmh": float(speed), "controller": name, "metric": key,
                             "lumped": lumped, "flexible": flexible, "relative": diff,
                             "wall_lumped_s": wall["lumped"],
                             "wall_flexible_s": wall["flexible"]})  # fmt: skip
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--speeds", type=float, nargs="+", default=[350.0, 400.0])
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--length-s", type=float, default=6.0)
    parser.add_argument("--tolerance", type=float, default=0.10)
    args = parser.parse_args()
    rows = compare_tracks(args.speeds, args.episodes, args.length_s)
    print(f"Lumped against flexible track, {args.episodes} held-out seeds from {SEED_START}, "
          f"{args.length_s:g} s episodes, safety stops off")  # fmt: skip
    print(
        table(
            rows,
            [
                ("speed_kmh", "km/h", ".0f"),
                ("controller", "controller", "s"),
                ("metric", "metric", "s"),
                ("lumped", "lumped", ".3f"),
                ("flexible", "flexible", ".3f"),
                ("relative", "lumped/flex - 1", "+.3f"),
            ],
        )
    )
    worst = max(rows, key=lambda r: abs(r["relative"]))
    verdict = "within" if abs(worst["relative"]) <= args.tolerance else "NOT within"
    speedup = sum(r["wall_flexible_s"] for r in rows) / sum(r["wall_lumped_s"] for r in rows)
    print(f"largest difference {worst['relative']:+.3f} ({worst['controller']}, "
          f"{worst['metric']}, {worst['speed_kmh']:.0f} km/h): {verdict} +-{args.tolerance:.0%}; "
          f"the lumped track ran {speedup:.1f}x faster")  # fmt: skip
    path = write("track_surrogate", {"episodes": args.episodes, "length_s": args.length_s,
                                     "seed_start": SEED_START, "tolerance": args.tolerance,
                                     "largest_relative": worst["relative"],
                                     "within_tolerance": verdict == "within",
                                     "speedup": speedup, "rows": rows})  # fmt: skip
    print(f"written {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
