"""Per-episode domain randomisation (vtenv/env/domain.py).

The oracle of each draw is the environment built with that value fixed: the same seed then gives
the same episode, bit for bit (same process), so the draw is applied exactly as the fixed key
would be, wherever in the model the key acts.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ENV_ID, gym

from vtenv.env.domain import DOMAIN_KEYS, REPLACES, DomainRandomisation
from vtenv.env.vector import YawDamperBatch

RIGID = {"track": "rigid", "episode_length_s": 0.05}
RANDOMISED = {
    "back_to_back_range_m": [1.355, 1.362],
    "friction_range": [0.2, 0.45],
    "irregularity_scale_range": [0.5, 2.0],
    "irregularity_spectra": ["chinese_high_speed", "chinese_trunk_line", "none"],
    "actuator_bandwidth_range_hz": [4.0, 16.0],
    "observation_noise_range": [0.0, 0.05],
}


def _episode(env, seed, steps=5):
    obs, info = env.reset(seed=seed)
    out = [obs]
    action = np.full(env.action_space.shape, 0.3, dtype=np.float32)
    for _ in range(steps):
        obs, reward, *_ = env.step(action)
        out.append(obs)
        out.append(np.array([reward]))
    return np.concatenate(out), info


@pytest.mark.parametrize("seed", [3, 11])
def test_a_randomised_episode_is_the_fixed_environment_with_the_drawn_values(seed):
    env = gym.make(ENV_ID, **RIGID, **RANDOMISED).unwrapped
    got, info = _episode(env, seed)
    drawn = info["domain"]
    assert set(drawn) == {REPLACES[k] for k in RANDOMISED}
    fixed = dict(drawn)
    fixed["irregularity_spectrum"] = drawn["irregularity_spectrum"]
    reference = gym.make(ENV_ID, **RIGID, **fixed).unwrapped
    want, _ = _episode(reference, seed)
    np.testing.assert_array_equal(got, want)
    assert env.sim.pair.back_to_back == pytest.approx(drawn["back_to_back_m"], abs=0)
    assert env.sim.contact.friction == drawn["friction"]
    assert env.actuators.bandwidth_hz == drawn["actuator_bandwidth_hz"]
    # Nadal's limit follows the drawn friction: the safety monitor judges this episode's wheel
    assert env.safety.limits.flange_climb == reference.safety.limits.flange_climb


def test_draws_repeat_with_the_seed_and_each_key_has_its_own_stream():
    both = gym.make(ENV_ID, **RIGID, friction_range=[0.2, 0.4],
                    irregularity_scale_range=[0.5, 1.5]).unwrapped  # fmt: skip
    alone = gym.make(ENV_ID, **RIGID, friction_range=[0.2, 0.4]).unwrapped
    a = both.reset(seed=7)[1]["domain"]
    b = alone.reset(seed=7)[1]["domain"]
    assert a["friction"] == b["friction"]  # adding a key leaves the others' draws alone
    assert both.reset(seed=7)[1]["domain"] == a
    assert both.reset(seed=8)[1]["domain"] != a


def test_an_environment_without_randomisation_draws_nothing_and_is_unchanged():
    plain = gym.make(ENV_ID, **RIGID).unwrapped
    obs, info = plain.reset(seed=5)
    assert info["domain"] == {}
    assert plain._domain.active == ()


def test_draws_cover_their_ranges_uniformly_and_round_to_their_grids():
    class Config:  # only the randomisation keys are read
        pass

    cfg = Config()
    for key in DOMAIN_KEYS:
        setattr(cfg, key, None)
    cfg.back_to_back_range_m = (1.355, 1.362)
    cfg.friction_range = (0.2, 0.4)
    cfg.actuator_bandwidth_range_hz = (4.0, 16.0)
    domain = DomainRandomisation(cfg)
    draws = [domain.draw(np.random.SeedSequence(s)) for s in range(2000)]
    mu = np.array([d.friction for d in draws])
    b2b = np.array([d.back_to_back_m for d in draws])
    bw = np.array([d.actuator_bandwidth_hz for d in draws])
    # uniform on [0.2, 0.4]: mean 0.3, s.d. of the mean 0.058/sqrt(2000) = 0.0013 (4 s.d.)
    assert abs(mu.mean() - 0.3) < 0.0052
    assert mu.min() >= 0.2 and mu.max() <= 0.4 and mu.min() < 0.201 and mu.max() > 0.399
    # 0.1 mm grid, both ends reachable
    np.testing.assert_allclose(np.round(b2b / 1e-4) * 1e-4, b2b, atol=1e-12)
    assert b2b.min() == pytest.approx(1.355) and b2b.max() == pytest.approx(1.362)
    # log-uniform: the median is the geometric mean, 8 Hz (+-0.1 in log2 units)
    assert abs(np.log2(np.median(bw)) - 3.0) < 0.1


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"friction_range": [0.2, 0.4], "friction": 0.3}, "friction_range or friction"),
        ({"friction_range": [0.4, 0.2]}, "friction_range = [0.4, 0.2]"),
        ({"friction_range": [0.2, 1.5]}, "high <= 1"),
        ({"friction_range": 0.3}, "expected [low, high]"),
        ({"irregularity_spectra": ["moon"]}, "unknown spectrum 'moon'"),
        ({"irregularity_spectra": "chinese_high_speed"}, "expected a list"),
        ({"conicity_range": [0.1, 0.2], "wheel_profile": "S1002"}, "or wheel_profile"),
        ({"observation_noise_range": [0.0, 0.1], "observation_noise": 0.02}, "not both"),
        ({"back_to_back_range_m": [1.30, 1.36]}, "back_to_back_range_m = [1.3, 1.36]"),
    ],
)
def test_bad_randomisation_is_named_before_any_episode(options, message):
    with pytest.raises(ValueError) as error:
        gym.make(ENV_ID, **RIGID, **options)
    assert message in str(error.value)


def test_the_batched_environment_refuses_what_its_cars_cannot_each_have():
    with pytest.raises(ValueError, match="friction_range: the batched environment"):
        YawDamperBatch(2, **RIGID, friction_range=[0.2, 0.4])
    batch = YawDamperBatch(2, **RIGID, irregularity_scale_range=[0.5, 1.5])
    assert batch is not None
