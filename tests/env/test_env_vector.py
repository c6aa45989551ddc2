"""The batched environment (gymnasium VectorEnv, SB3 VecEnv): each car a single env, bit for bit."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from conftest import ENV_ID
from gymnasium.vector import AutoresetMode

from vtenv.env.vector import YawDamperVectorEnv, sub_env_seeds

N = 3
#: 20 control steps per episode: the 30-step runs below cross an autoreset.
SHORT = {"episode_length_s": 0.2}
STEPS = 30


def _actions(n_steps, n_envs, seed=3):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, (n_steps, n_envs, 4)).astype(np.float32)


def _assert_info_equal(single: dict, vector: dict, i: int, path=""):
    for key, value in single.items():
        where = f"{path}{key}"
        assert vector[f"_{key}"][i], where
        if isinstance(value, dict):
            _assert_info_equal(value, vector[key], i, f"{where}.")
        elif isinstance(value, np.ndarray):
            assert np.array_equal(vector[key][i], value), where
        else:
            assert vector[key][i] == value or (value is None and vector[key][i] is None), where


@pytest.fixture(scope="module")
def singles():
    envs = [gym.make(ENV_ID, **SHORT) for _ in range(N)]
    yield envs
    for env in envs:
        env.close()


@pytest.fixture(scope="module")
def venv():
    env = gym.make_vec(ENV_ID, num_envs=N, **SHORT)
    yield env
    env.close()


def test_make_vec_builds_the_batched_env(venv):
    assert isinstance(venv.unwrapped, YawDamperVectorEnv)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert venv.num_envs == N
    assert venv.single_action_space.shape == (4,) and venv.action_space.shape == (N, 4)
    assert venv.observation_space.shape == (N, 15)
    assert venv.observation_space.dtype == np.float32
    assert venv.unwrapped.envs[0].scenario.track.model == "flexible"


def test_every_car_is_a_single_env_bit_for_bit_across_autoreset(venv, singles):
    """Seed s: sub-env i is a single env reset with s + i; next-step autoreset as gymnasium's
    SyncVectorEnv (the step after the end resets, reward 0, the reset's info); later resets
    draw from each sub-env's own generator, as a single env's unseeded reset."""
    actions = _actions(STEPS, N)
    obs_v, info_v = venv.reset(seed=40)
    expect = []
    for i, env in enumerate(singles):
        obs, info = env.reset(seed=40 + i)
        assert np.array_equal(obs_v[i], obs)
        _assert_info_equal(info, info_v, i)
        expect.append(False)  # autoreset pending
    ends = 0
    for t in range(STEPS):
        obs_v, rew_v, term_v, trunc_v, info_v = venv.step(actions[t])
        for i, env in enumerate(singles):
            if expect[i]:
                obs, info = env.reset()
                reward, terminated, truncated = 0.0, False, False
                ends += 1
            else:
                obs, reward, terminated, truncated, info = env.step(actions[t, i])
            assert np.array_equal(obs_v[i], obs), (t, i)
            assert rew_v[i] == reward and term_v[i] == terminated and trunc_v[i] == truncated
            _assert_info_equal(info, info_v, i)
            expect[i] = terminated or truncated
    assert ends == N  # every car went through its end and an autoreset
    # the cars differ (their seeds do)
    assert not np.array_equal(obs_v[0], obs_v[1])


def test_same_seed_same_batch_rollout(venv):
    actions = _actions(5, N, seed=9)
    runs = []
    for _ in range(2):
        obs, _ = venv.reset(seed=7)
        rewards = [venv.step(a)[1] for a in actions]
        runs.append((obs, np.array(rewards)))
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])


def test_bad_actions_raise_before_any_physics(venv):
    venv.reset(seed=0)
    steps = [env.sim.steps for env in venv.unwrapped.envs]
    bad = np.zeros((N, 4), np.float32)
    bad[1, 3] = np.nan
    with pytest.raises(ValueError, match=r"sub-environment 1: action\[3\] \(2R\) = nan"):
        venv.step(bad)
    assert [env.sim.steps for env in venv.unwrapped.envs] == steps
    with pytest.raises(ValueError, match="actions shape"):
        venv.step(np.zeros((N, 3), np.float32))
    with pytest.raises(ValueError, match="expected None, an integer or a list of 3 seeds"):
        venv.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="reset options"):
        venv.reset(options={"speed": 1})
    with pytest.raises(ValueError, match="num_envs = 0"):
        YawDamperVectorEnv(num_envs=0)
    with pytest.raises(ValueError, match="unknown config key 'spead_kmh'"):
        YawDamperVectorEnv(num_envs=2, spead_kmh=300)
    venv.reset(seed=0)  # usable after the errors
    assert venv.step(np.zeros((N, 4), np.float32))[0].shape == (N, 15)


def test_sub_env_seeds():
    assert sub_env_seeds(None, 2) == [None, None]
    assert sub_env_seeds(5, 3) == [5, 6, 7]
    assert sub_env_seeds([1, None], 2) == [1, None]
    with pytest.raises(ValueError):
        sub_env_seeds(True, 2)


# --- stable-baselines3 -------------------------------------------------------------------------
@pytest.fixture(scope="module")
def sb3_venv():
    from vtenv.env.sb3 import make_sb3_vec_env

    env = make_sb3_vec_env(N, **SHORT)
    yield env
    env.close()


def test_sb3_vec_env_matches_single_envs(sb3_venv, singles):
    """SB3's DummyVecEnv conventions: immediate reset inside step_wait, terminal_observation
    and TimeLimit.truncated in the finishing step's info, float32 rewards, seed(s) -> s + i."""
    from stable_baselines3.common.vec_env import VecEnv

    assert isinstance(sb3_venv, VecEnv)
    assert sb3_venv.seed(21) == [21, 22, 23]
    obs_v = sb3_venv.reset()
    obs_s = [env.reset(seed=21 + i)[0] for i, env in enumerate(singles)]
    assert all(np.array_equal(obs_v[i], obs_s[i]) for i in range(N))
    actions = _actions(25, N, seed=4)
    dones_seen = 0
    for t in range(25):
        obs_v, rew_v, done_v, info_v = sb3_venv.step(actions[t])
        for i, env in enumerate(singles):
            obs, reward, terminated, truncated, info = env.step(actions[t, i])
            assert rew_v[i] == np.float32(reward) and done_v[i] == (terminated or truncated)
            assert info_v[i]["TimeLimit.truncated"] == (truncated and not terminated)
            assert info_v[i]["reward_terms"] == info["reward_terms"]
            assert info_v[i]["yq_max"] == info["yq_max"]
            if done_v[i]:
                dones_seen += 1
                assert np.array_equal(info_v[i]["terminal_observation"], obs)
                obs, reset_info = env.reset()
                assert sb3_venv.reset_infos[i]["speed_kmh"] == reset_info["speed_kmh"]
            assert np.array_equal(obs_v[i], obs), (t, i)
    assert dones_seen == N


def test_sb3_attributes_and_methods(sb3_venv):
    assert sb3_venv.get_attr("actuator_count") == [4] * N
    assert sb3_venv.get_attr("episode_steps", indices=[1]) == [20]
    sb3_venv.set_attr("tag", "x", indices=[0, 2])
    assert [getattr(env, "tag", None) for env in sb3_venv.envs] == ["x", None, "x"]
    forces = sb3_venv.env_method("action_from_forces", [15e3, -30e3, 0.0, 0.0], indices=0)
    assert np.array_equal(forces[0], np.array([1.0, -1.0, 0.0, 0.0], np.float32))
    assert sb3_venv.env_is_wrapped(gym.Wrapper) == [False] * N
    with pytest.raises(ValueError, match="actions shape"):
        sb3_venv.step(np.zeros((N, 2), np.float32))


def test_sb3_ppo_runs_on_the_batched_env():
    import torch
    from stable_baselines3 import PPO

    from vtenv.env.sb3 import make_sb3_vec_env

    torch.set_num_threads(1)
    env = make_sb3_vec_env(2, **SHORT)
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=2, seed=0, device="cpu",
                policy_kwargs={"net_arch": [32, 32]})  # fmt: skip
    model.learn(total_timesteps=256)
    assert model.num_timesteps == 256
    obs = env.reset()
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (2, 4) and np.all(np.abs(action) <= 1.0)
    env.close()


def test_a_diverging_car_terminates_alone_as_a_single_env_would(venv, singles):
    from vtenv.physics.vehicle import layout as V

    venv.reset(seed=60)
    singles[1].reset(seed=61)
    for env in (venv.unwrapped.envs[1], singles[1].unwrapped):
        env.sim.perturb(V.CARBODY, V.LATERAL, 0.2)  # beyond the divergence limit (0.1 m)
    action = np.full((N, 4), 0.3, np.float32)
    obs_v, rew_v, term_v, trunc_v, info_v = venv.step(action)
    obs, reward, terminated, truncated, info = singles[1].step(action[1])
    assert list(term_v) == [False, True, False] and not trunc_v.any()
    assert info_v["termination"][1] == info["termination"] == "diverged"
    assert info_v["termination_message"][1] == info["termination_message"]
    assert "carbody lateral displacement" in info["termination_message"]
    assert np.array_equal(obs_v[1], obs) and rew_v[1] == reward
    assert info_v["termination"][0] is None and info_v["termination"][2] is None
    assert venv.step(action)[1][1] == 0.0  # next step: the diverged car is reset
