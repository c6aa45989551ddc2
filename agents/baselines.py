"""Classical yaw-damper controllers with the SB3 ``predict`` signature.

Every controller is built on an environment (``gymnasium.make("vtenv/YawDamper-v0", ...)`` or
its unwrapped ``YawDamperEnv``) and reads the observation through the names the environment
exports (``env.unwrapped.observation_index``, nominal ranges ``observation_nominal``), never by
position; it returns actions through ``env.unwrapped.action_from_forces`` (forces in N in the
yaw-damper order 1L, 1R, 2L, 2R), so it works with ``actuators=4`` and ``actuators=2``.

    action, state = controller.predict(obs, state=None, episode_start=None, deterministic=True)

``obs`` may be one observation (n,) or a batch (b, n) (as from a VecEnv); the action has the
matching shape. The controllers here are memoryless: ``state`` is returned unchanged (the LQR
controller keeps its observer's estimate itself and restarts it on ``episode_start``).

| controller | law | default gains |
|---|---|---|
| PassiveController | zero active force (``mode="hybrid"``: passive dampers alone) | - |
| SkyhookController | M_i = -c_sky psi_dot_i (frame yaw-rate gyro) | c_sky = 400 kN m s/rad |
| RelativeYawPDController | M_i = -(k_p theta_i + k_d theta_dot_i) | k_d = 400 kN m s/rad, k_p 0 |
| LqrController (agents.lqr) | LQR on a Kalman estimate of the linearised lateral state | rho = 10 |
|  | (the kernels' Jacobian at the running equilibrium); it keeps that estimate |  |

Each bogie's moment M_i is split as +M/(2d) on its left and -M/(2d) on its right damper. The
relative-yaw PD is an active yaw spring-damper between bogie and body: theta_i =
(s_iR - s_iL) / (2 d) from the damper strokes s (the pitch terms cancel between the sides).
d is the dampers' lateral semi-spacing (``env.unwrapped.damper_semi_spacing``). Sign: a force
+F on a bogie's left damper and -F on its right one turn the frame's front to the left with the
yaw moment 2 d F (``vtenv/env/actuator.py``), so F = M / (2 d).
"""

from __future__ import annotations

import numpy as np

__all__ = ["PassiveController", "RelativeYawPDController", "SkyhookController"]


def _unwrapped(env):
    env = getattr(env, "unwrapped", env)
    for attr in ("observation_index", "observation_nominal", "action_from_forces"):
        if not hasattr(env, attr):
            raise TypeError(f"{env!r} is not a vtenv YawDamperEnv (no {attr!r})")
    return env


class _Controller:
    """Shared plumbing: named observation channels in SI units, forces -> actions."""

    #: observation channels the law needs
    channels: tuple[str, ...] = ()

    def __init__(self, env):
        self.env = _unwrapped(env)
        missing = [c for c in self.channels if c not in self.env.observation_index]
        if missing:
            raise ValueError(
                f"{type(self).__name__} needs the observation channels {missing}; this "
                "environment observes something else (full_state=True?)"
            )
        self._index = np.array([self.env.observation_index[c] for c in self.channels], dtype=int)
        self._scale = np.asarray(self.env.observation_nominal, dtype=float)[self._index]
        self.action_shape = self.env.action_space.shape

    def values(self, obs: np.ndarray) -> dict[str, float]:
        """The needed channels of one observation, in SI units."""
        v = np.asarray(obs, dtype=float)[self._index] * self._scale
        return dict(zip(self.channels, v, strict=True))

    def forces(self, obs: np.ndarray) -> np.ndarray:
        """Actuator forces (N, 1L 1R 2L 2R) for one observation."""
        raise NotImplementedError

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = np.asarray(observation, dtype=np.float32)
        if obs.ndim == 1:
            return self.env.action_from_forces(self.forces(obs)), state
        actions = np.stack([self.env.action_from_forces(self.forces(o)) for o in obs])
        return actions, state

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


def _bogie_forces(moments, semi_spacing: float) -> np.ndarray:
    """Forces (1L, 1R, 2L, 2R) giving yaw moments (bogie 1, bogie 2): +-M / (2 d)."""
    f1, f2 = (m / (2.0 * semi_spacing) for m in moments)
    return np.array([f1, -f1, f2, -f2])


class PassiveController(_Controller):
    """Zero active force: with ``mode="hybrid"`` the car runs on its passive yaw dampers."""

    def forces(self, obs):
        return np.zeros(4)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = np.asarray(observation)
        shape = self.action_shape if obs.ndim == 1 else (obs.shape[0], *self.action_shape)
        return np.zeros(shape, dtype=np.float32), state


class SkyhookController(_Controller):
    """Skyhook yaw damping: M_i = -c_sky psi_dot_i on each bogie (c_sky in N m s/rad)."""

    channels = ("frame1_yaw_rate", "frame2_yaw_rate")

    def __init__(self, env, c_sky: float = 400.0e3):
        super().__init__(env)
        self.c_sky = float(c_sky)

    def forces(self, obs):
        v = self.values(obs)
        moments = (-self.c_sky * v["frame1_yaw_rate"], -self.c_sky * v["frame2_yaw_rate"])
        return _bogie_forces(moments, self.env.damper_semi_spacing)

    def __repr__(self) -> str:
        return f"SkyhookController(c_sky={self.c_sky:g})"


class RelativeYawPDController(_Controller):
    """PD on the bogie-body relative yaw measured by the damper strokes (an active yaw damper).

    theta_i = (stroke_iR - stroke_iL) / (2 d) is the frame's yaw relative to the car body
    (the strokes' pitch terms cancel between the sides); M_i = -(k_p theta_i + k_d theta_dot_i).
    """

    channels = tuple(f"damper_stroke_{n}" for n in ("1L", "1R", "2L", "2R")) + tuple(
        f"damper_stroke_rate_{n}" for n in ("1L", "1R", "2L", "2R")
    )

    def __init__(self, env, k_p: float = 0.0, k_d: float = 400.0e3):
        super().__init__(env)
        self.k_p = float(k_p)
        self.k_d = float(k_d)

    def forces(self, obs):
        v = self.values(obs)
        two_d = 2.0 * self.env.damper_semi_spacing
        moments = []
        for b in ("1", "2"):
            theta = (v[f"damper_stroke_{b}R"] - v[f"damper_stroke_{b}L"]) / two_d
            rate = (v[f"damper_stroke_rate_{b}R"] - v[f"damper_stroke_rate_{b}L"]) / two_d
            moments.append(-(self.k_p * theta + self.k_d * rate))
        return _bogie_forces(moments, self.env.damper_semi_spacing)

    def __repr__(self) -> str:
        return f"RelativeYawPDController(k_p={self.k_p:g}, k_d={self.k_d:g})"
