"""Episodes bit-identical to a stored reference rollout recorded before the one-call control step.

``data/reference_rollouts.npz`` was written by this file's ``__main__`` from the code in which a
control step was 10 Python actuator updates, 10 ``Simulation.advance`` calls and 10 numpy
samples (commit 9b3e46f); the jitted control step (``vtenv.physics.solver.control_step``) must
reproduce every observation, reward, reward term and info value of it exactly, on the three
track models, with both action layouts, sensor noise and delay, clipped actions, saturating and
rate-limited actuators, and a car that diverges in the middle of a control step (after some of
its actuator updates).

    python tests/env/test_env_reference.py   # re-records (only on purpose: it is the reference)
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import vtenv  # noqa: F401  (registers the ids)
from vtenv.physics.vehicle import layout as V

ENV_ID = "vtenv/YawDamper-v0"
DATA = Path(__file__).resolve().parent / "data" / "reference_rollouts.npz"

#: name -> (env options, seed, number of steps, mid-step divergence: carbody lateral (m, m/s))
CASES = {
    "flexible": ({"episode_length_s": 0.25}, 11, 25, None),
    "lumped_two_actuators_noise_delay": (
        {
            "track": "lumped",
            "episode_length_s": 0.2,
            "actuators": 2,
            "observation_noise": 0.02,
            "observation_delay_steps": (0, 2),
        },
        12,
        30,
        None,
    ),  # fmt: skip  (30 steps: crosses truncation, then a reset)
    "rigid_full_state_active": (
        {
            "track": "rigid",
            "episode_length_s": 0.25,
            "mode": "active",
            "full_state": True,
            "actuator_rate_limit_n_s": 2.0e5,
        },
        13,
        25,
        None,
    ),  # fmt: skip
    "lumped_diverges_mid_step": (
        {"track": "lumped", "episode_length_s": 0.25},
        14,
        5,
        (0.095, 1.0),
    ),  # fmt: skip
}
SCALAR_INFO = ("time_s", "position_m", "speed_kmh", "yq_max", "yq_abs_max", "dq_q_max",
               "sum_y_max_n", "lateral_force_max_n", "lateral_force_rms_n", "hunting",
               "hunting_indicator", "frame_acc_peak", "action_clipped", "obs_clipped")  # fmt: skip
ARRAY_INFO = ("frame_lateral_acc", "actuator_force_n")
TEXT_INFO = ("termination", "termination_message")


def record(name: str) -> dict[str, np.ndarray]:
    """The case's rollout as arrays (one row per step; resets after an episode's end)."""
    options, seed, steps, diverge = CASES[name]
    env = gym.make(ENV_ID, **options)
    u = env.unwrapped
    rng = np.random.default_rng(seed)
    # beyond +-1 on purpose: the clipping, the force limit and the rate limit all act
    actions = rng.uniform(-1.3, 1.3, (steps, env.action_space.shape[0])).astype(np.float32)
    obs, _ = env.reset(seed=seed)
    if diverge is not None:
        u.sim.perturb(V.CARBODY, V.LATERAL, *diverge)
    out: dict[str, list] = {k: [] for k in ("obs", "reward", "terminated", "truncated",
                                            "reward_terms", *SCALAR_INFO, *ARRAY_INFO,
                                            *TEXT_INFO)}  # fmt: skip
    out["obs"].append(obs)
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out["obs"].append(obs)
        out["reward"].append(reward)
        out["terminated"].append(terminated)
        out["truncated"].append(truncated)
        out["reward_terms"].append(list(info["reward_terms"].values()))
        for key in SCALAR_INFO + ARRAY_INFO:
            out[key].append(info[key])
        for key in TEXT_INFO:
            out[key].append("" if info[key] is None else info[key])
        if terminated or truncated:
            if diverge is not None:
                break
            obs, _ = env.reset()
            out["obs"].append(obs)
    env.close()
    return {f"{name}/{k}": np.asarray(v) for k, v in out.items()}


@pytest.fixture(scope="module")
def reference():
    with np.load(DATA) as data:
        return dict(data)


@pytest.mark.parametrize("name", list(CASES))
def test_rollout_is_bit_identical_to_the_reference(name, reference):
    got = record(name)
    assert set(got) == {k for k in reference if k.startswith(f"{name}/")}
    for key, value in got.items():
        assert value.shape == reference[key].shape, key
        assert np.array_equal(value, reference[key]), key
    if CASES[name][3] is not None:  # the divergence case really diverged inside a step
        assert got[f"{name}/termination"][-1] == "diverged"
        updates = round(got[f"{name}/time_s"][-1] / 1e-3)  # 1 kHz actuator updates
        assert updates % 10 != 0, "expected the divergence inside a control step"


if __name__ == "__main__":
    arrays: dict[str, np.ndarray] = {}
    for case in CASES:
        arrays.update(record(case))
        print(case, "steps:", arrays[f"{case}/reward"].shape[0],
              "end:", arrays[f"{case}/termination"][-1] or "-")  # fmt: skip
    DATA.parent.mkdir(exist_ok=True)
    np.savez_compressed(DATA, **arrays)
    print("wrote", DATA)
