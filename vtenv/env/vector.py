"""The batched environment: B cars of ``vtenv/YawDamper-v0`` stepped in one jitted call.

:class:`YawDamperBatch` holds B :class:`~vtenv.env.yaw_damper.YawDamperEnv` (each with its own
actuators, sensors, monitors and seeding) whose simulations are joined in one
:class:`~vtenv.physics.batch.SimulationBatch`. A control step runs each environment's own step
phases (``_begin_step``, ``_updates_done``, ``_end_step``) around one batched call for all cars
(:func:`~vtenv.physics.solver.control_step_batch`: per car the single environment's
:func:`~vtenv.physics.solver.control_step_core` -- actuator law, physics steps and per-update
samples), so car b's observations, rewards and infos are exactly
those of a single environment with the same seed and actions (bit for bit; the tests hold
this). No second copy of the physics, the reward or the monitors.

Two front ends:

* :class:`YawDamperVectorEnv`, a ``gymnasium.vector.VectorEnv`` with next-step autoreset
  (gymnasium 1.x, ``metadata["autoreset_mode"] = AutoresetMode.NEXT_STEP``): the step after a
  sub-environment terminated or truncated resets it (its action ignored, reward 0, the reset's
  info); infos are gymnasium's dict of arrays with ``_key`` masks.
  ``gymnasium.make_vec("vtenv/YawDamper-v0", num_envs=8, **options)`` builds it (the ids
  register it as their ``vector_entry_point``).
* :func:`make_sb3_vec_env` (``vtenv/env/sb3.py``), a stable-baselines3 ``VecEnv``.

Seeding: ``reset(seed=s)`` seeds sub-environment i with ``s + i`` (a list gives each its own),
like gymnasium's ``SyncVectorEnv``; later autoresets draw from each sub-environment's own
generator, as a single environment's unseeded resets do.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from vtenv.env.config import check_seed
from vtenv.env.domain import BATCH_UNSUPPORTED
from vtenv.env.yaw_damper import _FRAME_LATERAL, _WHEELSET_LATERAL, YawDamperEnv
from vtenv.physics.batch import SimulationBatch


def sub_env_seeds(seed, num_envs: int) -> list[int | None]:
    """Per-sub-environment seeds: None, an int s (s + i for sub-env i) or a list of B."""
    if seed is None:
        return [None] * num_envs
    if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
        return [check_seed(seed) + i for i in range(num_envs)]
    if isinstance(seed, Sequence) and not isinstance(seed, str) and len(seed) == num_envs:
        return [check_seed(s, f"seed[{i}]") for i, s in enumerate(seed)]
    raise ValueError(
        f"seed = {seed!r}: expected None, an integer or a list of {num_envs} seeds (one per "
        "sub-environment)"
    )


def replicate(env: YawDamperEnv) -> YawDamperEnv:
    """A fresh copy of a just-built environment that shares its read-only set-up.

    Equal to constructing ``YawDamperEnv`` with the same options (the tests compare them bit
    for bit) at ~10 ms instead of ~2 s: the coupled static equilibrium (three dense solves of
    the flexible track) and the mounted profiles, vehicle and track tables are the same for
    every car and are shared, not recomputed; the state arrays, actuators, sensors, monitors and
    generators are the copy's own.
    """
    if env._np_random is not None or not env._done:
        raise ValueError("replicate: expected an environment that has not been reset yet")
    sim = env.sim
    shared = (sim.pair, sim._flexible, sim._lumped, sim._flex_arrays, sim._lumped_arrays,
              sim.vehicle, sim.contact, sim.tables, sim.design, sim._static, env.scenario,
              env.vehicle, env.config)  # fmt: skip
    memo = {id(obj): obj for obj in shared if obj is not None}
    return copy.deepcopy(env, memo)


class YawDamperBatch:
    """B environments with one batched physics call per actuator update (module docstring).

    ``YawDamperBatch(num_envs, config=None, render_mode=None, **options)``: every environment
    takes the same options (:class:`~vtenv.env.config.EnvConfig` keys); they differ by seed.
    """

    def __init__(self, num_envs: int, config=None, render_mode: str | None = None, **options):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) or num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r}: expected an integer >= 1")
        self.num_envs = int(num_envs)
        first = YawDamperEnv(config, render_mode=render_mode, **options)
        shared = [key for key in BATCH_UNSUPPORTED if getattr(first.config, key) is not None]
        if shared:
            raise ValueError(
                f"{', '.join(shared)}: the batched environment's cars share one wheel-rail pair, "
                "friction and actuator law; expected these left out here (SB3's DummyVecEnv or "
                "SubprocVecEnv of single environments, as `vtenv train` uses, take them)"
            )
        self.envs = [first] + [replicate(first) for _ in range(1, self.num_envs)]
        self.batch = SimulationBatch([env.sim for env in self.envs])
        self.updates_per_step = first.updates_per_step
        self.physics_per_update = first.physics_per_update
        # the actuators' state and command and the monitors' sample buffers, stacked along the
        # batch axis; each environment's own arrays become views of its row (written in place)
        self._stacked = {}
        for owner, name in ((lambda e: e.actuators, "force"), (lambda e: e, "_command"),
                            (lambda e: e, "_fy"), (lambda e: e, "_fz"), (lambda e: e, "_facc"),
                            (lambda e: e, "_wsy"), (lambda e: e, "_force")):  # fmt: skip
            stacked = np.ascontiguousarray(np.stack([getattr(owner(e), name) for e in self.envs]))
            for env, row in zip(self.envs, stacked, strict=True):
                setattr(owner(env), name, row)
            self._stacked[name] = stacked
        act = first.actuators
        self._actuators = (self._stacked["force"], self._stacked["_command"], act.decay,
                           act.max_change, act.force_limit)  # fmt: skip
        self._samples = (_FRAME_LATERAL, _WHEELSET_LATERAL, self._stacked["_fy"],
                         self._stacked["_fz"], self._stacked["_facc"], self._stacked["_wsy"],
                         self._stacked["_force"])  # fmt: skip

    def reset(self, index: int, seed: int | None = None, options: dict | None = None):
        """Reset sub-environment ``index``: (observation, info) as ``YawDamperEnv.reset``."""
        return self.envs[index].reset(seed=seed, options=options)

    def step(self, actions, indices: Sequence[int]) -> list[tuple]:
        """Step the sub-environments ``indices`` with ``actions[i]`` each (a row per index).

        Returns their ``(obs, reward, terminated, truncated, info)`` in ``indices`` order. Every
        action is checked before any physics runs (a bad one raises naming the sub-env).
        """
        indices = list(indices)
        envs = [self.envs[i] for i in indices]
        for i, env, action in zip(indices, envs, actions, strict=True):
            try:
                env._begin_step(action)
            except (ValueError, RuntimeError) as error:
                raise type(error)(f"sub-environment {i}: {error}") from None
        running = np.zeros(self.num_envs, dtype=np.bool_)
        running[indices] = True
        errors = self.batch.control_step(self.updates_per_step, self.physics_per_update, running,
                                         self._actuators, self._samples)  # fmt: skip
        updates = self.batch.updates
        for i, env in zip(indices, envs, strict=True):
            env._updates_done(updates[i], errors[i])
        return [env._end_step() for env in envs]

    def close(self) -> None:
        for env in self.envs:
            env.close()


class YawDamperVectorEnv(gym.vector.VectorEnv):
    """``vtenv/YawDamper-v0`` as a gymnasium vector env of ``num_envs`` cars (module docstring).

    ``YawDamperVectorEnv(num_envs=1, config=None, render_mode=None, **options)``; also
    ``gymnasium.make_vec(id, num_envs, **options)``. ``envs`` lists the sub-environments
    (:class:`~vtenv.env.yaw_damper.YawDamperEnv`, for their helpers and attributes).
    ``render()`` (``render_mode="rgb_array"``) returns one frame per sub-environment.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"],
                "render_fps": 100}  # fmt: skip

    def __init__(self, num_envs: int = 1, config=None, render_mode: str | None = None,
                 **options):  # fmt: skip
        if render_mode not in (None, "rgb_array"):
            raise ValueError(
                f"render_mode = {render_mode!r}: expected None or 'rgb_array' for the vector env"
            )
        self.core = YawDamperBatch(num_envs, config, render_mode=render_mode, **options)
        self.envs = self.core.envs
        first = self.envs[0]
        self.num_envs = self.core.num_envs
        self.render_mode = render_mode
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(first.observation_space, self.num_envs)
        self.action_space = batch_space(first.action_space, self.num_envs)
        self.metadata = dict(self.metadata, render_fps=first.metadata["render_fps"])
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)
        self._obs = np.zeros(self.observation_space.shape, dtype=np.float32)

    def reset(self, *, seed=None, options: dict | None = None):
        """Reset every sub-env (or those of ``options={"reset_mask": mask}``)."""
        seeds = sub_env_seeds(seed, self.num_envs)
        options = dict(options or {})
        mask = np.asarray(options.pop("reset_mask", np.ones(self.num_envs, np.bool_)))
        if options:
            raise ValueError(f"reset options {sorted(options)}: expected only 'reset_mask'")
        if mask.dtype != np.bool_ or mask.shape != (self.num_envs,):
            raise ValueError(f"reset_mask: expected a bool array of shape ({self.num_envs},)")
        if seed is not None:
            self._np_random_seed = seeds[0]
        infos: dict = {}
        for i in np.flatnonzero(mask):
            obs, info = self.core.reset(int(i), seed=seeds[i])
            self._obs[i] = obs
            infos = self._add_info(infos, info, int(i))
            self._autoreset[i] = False
        return self._obs.copy(), infos

    def step(self, actions):
        actions = np.asarray(actions)
        if actions.shape != self.action_space.shape:
            raise ValueError(
                f"actions shape {actions.shape}: expected {self.action_space.shape} "
                f"(num_envs, actuators)"
            )
        rewards = np.zeros(self.num_envs, dtype=np.float64)
        terminated = np.zeros(self.num_envs, dtype=np.bool_)
        truncated = np.zeros(self.num_envs, dtype=np.bool_)
        infos: dict = {}
        stepping = [i for i in range(self.num_envs) if not self._autoreset[i]]
        results = self.core.step(actions[stepping], stepping)
        for i in np.flatnonzero(self._autoreset):
            obs, info = self.core.reset(int(i))
            self._obs[i] = obs
            infos = self._add_info(infos, info, int(i))
        for i, (obs, reward, term, trunc, info) in zip(stepping, results, strict=True):
            self._obs[i] = obs
            rewards[i], terminated[i], truncated[i] = reward, term, trunc
            infos = self._add_info(infos, info, i)
        self._autoreset = terminated | truncated
        return self._obs.copy(), rewards, terminated, truncated, infos

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: pass render_mode='rgb_array'")
            return None
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs) -> None:
        self.core.close()
