"""The batched environment as a stable-baselines3 ``VecEnv`` (needs the RL extra).

``make_sb3_vec_env(num_envs, config=None, **options)`` returns a ``VecEnv`` over a
:class:`~vtenv.env.vector.YawDamperBatch`: one jitted physics call per actuator update for all
cars, each car's step exactly a single ``YawDamperEnv`` step. SB3's conventions, as its
``DummyVecEnv``: a finished sub-environment is reset inside ``step_wait`` and returns the reset
observation, with ``infos[i]["terminal_observation"]`` (the last observation of the episode)
and ``infos[i]["TimeLimit.truncated"]`` (truncated and not terminated); the reset's info goes
to ``reset_infos[i]``; ``seed(s)`` seeds sub-env i with ``s + i`` at the next ``reset()``;
rewards are float32. ``get_attr``, ``set_attr`` and ``env_method`` reach the sub-environments
(:class:`~vtenv.env.yaw_damper.YawDamperEnv`).

stable_baselines3 is imported when the first VecEnv is made, never on ``import vtenv``.
"""

from __future__ import annotations

import functools

import numpy as np


def make_sb3_vec_env(num_envs: int, config=None, render_mode: str | None = None, **options):
    """A stable-baselines3 VecEnv of ``num_envs`` batched ``vtenv/YawDamper-v0`` cars."""
    return sb3_vec_env_class()(num_envs, config, render_mode=render_mode, **options)


@functools.cache
def sb3_vec_env_class():
    """The VecEnv subclass (defined on first use, so that SB3 is imported only then)."""
    from stable_baselines3.common.vec_env import VecEnv

    from vtenv.env.vector import YawDamperBatch

    class YawDamperSB3VecEnv(VecEnv):
        """``vtenv/YawDamper-v0`` x ``num_envs`` as an SB3 VecEnv (see vtenv/env/sb3.py)."""

        def __init__(self, num_envs: int, config=None, render_mode: str | None = None,
                     **options):  # fmt: skip
            if render_mode not in (None, "rgb_array"):
                raise ValueError(
                    f"render_mode = {render_mode!r}: expected None or 'rgb_array' for a VecEnv"
                )
            self.core = YawDamperBatch(num_envs, config, render_mode=render_mode, **options)
            self.envs = self.core.envs
            first = self.envs[0]
            super().__init__(self.core.num_envs, first.observation_space, first.action_space)
            self.render_mode = render_mode
            # SB3's own render modes (it tiles rgb_array frames for "human"), the env's fps
            self.metadata = dict(self.metadata, render_fps=first.metadata["render_fps"])
            self._actions = None
            self._obs = np.zeros((self.num_envs, *first.observation_space.shape), np.float32)

        def reset(self):
            for i in range(self.num_envs):
                options = self._options[i] or None
                self._obs[i], self.reset_infos[i] = self.core.reset(i, seed=self._seeds[i],
                                                                    options=options)  # fmt: skip
            self._reset_seeds()
            self._reset_options()
            return self._obs.copy()

        def step_async(self, actions) -> None:
            actions = np.asarray(actions)
            shape = (self.num_envs, *self.action_space.shape)
            if actions.shape != shape:
                raise ValueError(f"actions shape {actions.shape}: expected {shape}")
            self._actions = actions

        def step_wait(self):
            if self._actions is None:
                raise RuntimeError("step_wait() without step_async(actions)")
            actions, self._actions = self._actions, None
            results = self.core.step(actions, range(self.num_envs))
            rewards = np.zeros(self.num_envs, dtype=np.float32)
            dones = np.zeros(self.num_envs, dtype=np.bool_)
            infos = []
            for i, (obs, reward, terminated, truncated, info) in enumerate(results):
                rewards[i] = reward
                dones[i] = terminated or truncated
                info["TimeLimit.truncated"] = truncated and not terminated
                if dones[i]:
                    info["terminal_observation"] = obs
                    obs, self.reset_infos[i] = self.core.reset(i)
                self._obs[i] = obs
                infos.append(info)
            return self._obs.copy(), rewards, dones, infos

        def close(self) -> None:
            self.core.close()

        def get_images(self):
            if self.render_mode != "rgb_array":
                return [None] * self.num_envs
            return [env.render() for env in self.envs]

        def _targets(self, indices):
            return [self.envs[i] for i in self._get_indices(indices)]

        def get_attr(self, attr_name: str, indices=None) -> list:
            return [getattr(env, attr_name) for env in self._targets(indices)]

        def set_attr(self, attr_name: str, value, indices=None) -> None:
            for env in self._targets(indices):
                setattr(env, attr_name, value)

        def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
            return [getattr(env, method_name)(*method_args, **method_kwargs)
                    for env in self._targets(indices)]  # fmt: skip

        def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
            # the sub-environments are the bare YawDamperEnv: no gymnasium wrapper around them
            return [isinstance(env, wrapper_class) for env in self._targets(indices)]

    return YawDamperSB3VecEnv
