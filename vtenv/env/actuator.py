"""Actuator model: commanded force -> first-order lag -> rate limit -> saturation.

Each actuator sits in a yaw-damper position and pushes longitudinally between car body and
bogie frame (``Simulation.active_force``, N, tension positive as the kernel's Maxwell element:
``+F`` on the car body and ``-F`` on the frame along x at the damper point, so ``+F`` on the
left damper of a bogie and ``-F`` on the right one turn the frame's front to the left with the
yaw moment ``2 d F``, d the dampers' lateral semi-spacing).

Per actuator update of length h (``actuator_update_hz``, default 1 kHz; the force is held over
the h / dt physics steps of the update, a zero-order hold):

1. lag, exactly integrated over h for the held command u:  F* = u + (F - u) exp(-h / tau),
   tau = 1 / (2 pi f_bw) (a first-order servo of bandwidth f_bw, default 8 Hz);
2. rate limit: |F* - F| <= R h (R = ``actuator_rate_limit_n_s``);
3. saturation: |F| <= F_max (``force_limit_n``; the command is already within it).
"""

from __future__ import annotations

import math

import numpy as np


class Actuators:
    """A bank of identical first-order actuators (state: the force, N)."""

    def __init__(self, count: int, force_limit: float, bandwidth_hz: float, rate_limit: float,
                 update_s: float):  # fmt: skip
        self.count = int(count)
        self.force_limit = float(force_limit)
        self.update_s = float(update_s)
        self.set_bandwidth(bandwidth_hz)
        self.max_change = float(rate_limit) * float(update_s)
        self.force = np.zeros(self.count)

    def set_bandwidth(self, bandwidth_hz: float) -> None:
        """The first-order lag's corner frequency (Hz): tau = 1 / (2 pi f), exact decay per
        update exp(-update_s / tau)."""
        if not (math.isfinite(bandwidth_hz) and bandwidth_hz > 0.0):
            raise ValueError(f"bandwidth_hz = {bandwidth_hz!r}: expected a positive frequency")
        self.bandwidth_hz = float(bandwidth_hz)
        self.tau = 1.0 / (2.0 * math.pi * self.bandwidth_hz)
        self.decay = math.exp(-self.update_s / self.tau)

    def reset(self) -> None:
        self.force[:] = 0.0

    def update(self, command: np.ndarray) -> np.ndarray:
        """Advance one update towards ``command`` (N); returns the force (the state, in place)."""
        target = command + (self.force - command) * self.decay
        change = np.clip(target - self.force, -self.max_change, self.max_change)
        np.clip(self.force + change, -self.force_limit, self.force_limit, out=self.force)
        return self.force
