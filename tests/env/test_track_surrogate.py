"""The lumped track as the flexible track's stand-in for training (issue 17).

benchmarks/track_surrogate.py measures it on 5 held-out seeds at 350 and 400 km/h (every metric of
passive and skyhook within 10 %; the largest difference -8.8 %). This is its short version: the
passive car hunting at 400 km/h on two seeds, safety stops off, hunting metrics within 10 %.
"""

from __future__ import annotations

import pytest
from conftest import ENV_ID, gym

NO_STOP = {"yq_limit": 10.0, "flange_climb_yq": 10.0, "unloading_ratio_limit": 10.0,
           "track_shift_force_limit_n": 1.0e9, "lift_off_fraction": 0.0}  # fmt: skip


@pytest.mark.slow
def test_passive_hunting_on_the_lumped_track_is_the_flexible_tracks_within_10_percent():
    from agents.evaluation import compare, make_baseline

    metrics = {}
    for track in ("lumped", "flexible"):
        env = gym.make(ENV_ID, track=track, episode_length_s=4.0, speed_kmh=400.0,
                       **NO_STOP).unwrapped  # fmt: skip
        result = compare(env, {"passive": make_baseline("passive", env)}, [100000, 100001])
        metrics[track] = result.metrics["passive"]
    assert metrics["flexible"]["hunting_share"] == metrics["lumped"]["hunting_share"] == 1.0
    for key in ("lateral_force_rms_kN", "frame_accel_rms_ms2", "axle_lateral_force_sum_2m_max_kN"):
        assert metrics["lumped"][key] == pytest.approx(metrics["flexible"][key], rel=0.10), key
