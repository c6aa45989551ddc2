"""Running safety and hunting monitors, fed at the actuator update rate (default 1 kHz).

Safety (``SafetyMonitor``), from the per-wheel forces with the definitions of
:mod:`vtenv.metrics.safety` (Y side-local, positive towards the field side: flange-climbing risk
is Y/Q > 0; Q the vertical force on the rail):

* ``flange_climb``: Y/Q of a wheel above ``flange_climb_yq`` (default 1.2) in every sample over
  ``flange_climb_window_s`` (0.05 s: shorter flange impacts are allowed higher quotients, the
  JNR / GB 5599 short-duration rule (Y/Q)_lim = 0.04 / t for t < 0.05 s);
* ``derailment_quotient``: Y/Q of a wheel above ``yq_limit`` (0.8) in every sample over
  ``safety_window_m`` of track (2 m, EN 14363's sliding window; a sustained exceedance, not a
  2 m mean);
* ``wheel_lift_off``: Q of a wheel below ``lift_off_fraction`` (10 %) of the static wheel load
  over the same window.

Hunting (``HuntingMonitor``): the causal counterpart of
:func:`vtenv.metrics.hunting.hunting_detected` -- each bogie frame's lateral acceleration through
the same Butterworth 0.5-10 Hz band-pass run forwards only (``sosfilt`` with carried state, so
with phase lag and -3 dB at the band edges instead of the zero-phase -6 dB), one peak per
half-cycle (between sign changes), and hunting flagged while the latest run of successive
completed half-cycle peaks >= 8 m/s^2 has at least 6 of them. The hunting *indicator* is the
largest |filtered acceleration| of either frame over the last ``window_s`` (1 s).

Both run once per control step on its samples; their per-sample loops are jitted
(:func:`safety_scan`, :func:`hunting_scan`) with exactly the operations of the numpy definitions
they replace (``metrics.safety``'s Y, Q, Y/Q and unloading ratio with its NaN rules; scipy's
``sosfilt`` direct form II transposed, section by section in its operation order), so the
values are bit-identical (``tests/env/test_env_reference.py``, ``test_env_components.py``).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
from scipy import signal as sps

from vtenv._jit import njit
from vtenv.metrics.hunting import (
    HUNTING_BAND,
    HUNTING_FILTER_ORDER,
    HUNTING_MIN_CONSECUTIVE_PEAKS,
    HUNTING_THRESHOLD,
)
from vtenv.metrics.safety import DEFAULT_MIN_VERTICAL_FORCE
from vtenv.physics.vehicle import layout as V

#: +1 left, -1 right, in layout.WHEEL_NAMES order
WHEEL_SIDE = np.array([1.0 if name.endswith("L") else -1.0 for name in V.WHEEL_NAMES])

#: Termination causes (``info["termination"]``): the safety monitor's three, then the kernel's
#: stops: "derailed" (a wheelset beyond its flange, SimulationDerailed) and "diverged".
CAUSES = ("flange_climb", "derailment_quotient", "wheel_lift_off", "derailed", "diverged")

#: np.nan_to_num's replacement of +-inf (the largest finite float64).
_FLOAT_MAX = float(np.finfo(np.float64).max)
#: Rows of :func:`safety_scan`'s ``stats``.
_STAT_NAMES = ("yq_max", "yq_abs_max", "dq_q_max", "sum_y_max_n", "lateral_force_max_n",
               "vertical_force_min_n")  # fmt: skip


@njit
def _nan_to_num(x, nan):
    if math.isnan(x):
        return nan
    if math.isinf(x):
        return _FLOAT_MAX if x > 0.0 else -_FLOAT_MAX
    return x


@njit
def _max_nan(a, b):
    """np.max's reduction step: NaN propagates."""
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return a if a >= b else b


@njit
def _min_nan(a, b):
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return a if a <= b else b


@njit
def safety_scan(fy, fz, n, side, q_min, climb_yq, yq_limit, lift_off_load, climb_window,
                window, climb, over, light, first_hit, stats):  # fmt: skip
    """The safety monitor's per-sample work on samples ``fy[:n]``, ``fz[:n]`` (N, track frame).

    Y = -side F_y, Q = F_z (``metrics.safety.wheel_rail_forces``); Y/Q where Q >= ``q_min``, else
    0 (``derailment_quotient``'s NaN through ``nan_to_num``); the run lengths ``climb``,
    ``over``, ``light`` (per wheel, continued in place) of Y/Q > ``climb_yq``, Y/Q >
    ``yq_limit`` and Q < ``lift_off_load``; ``first_hit[c]`` the first sample at which a run of
    cause c reached its window (``climb_window``, ``window``, ``window``), or -1; ``stats`` the
    maxima of :data:`_STAT_NAMES` (the unloading ratio against the axle mean, NaN -> 1).
    """
    n_wheels = fy.shape[1]
    for c in range(3):
        first_hit[c] = -1
    yq_max = -math.inf
    yq_abs_max = -math.inf
    dq_max = -math.inf
    sum_y_max = -math.inf
    fy_abs_max = -math.inf
    q_low = math.inf
    for i in range(n):
        for w in range(n_wheels):
            f = fy[i, w]
            q = fz[i, w]
            y = -side[w] * f
            yq = _nan_to_num(y / q, 0.0) if q >= q_min else 0.0
            yq_max = _max_nan(yq_max, yq)
            yq_abs_max = _max_nan(yq_abs_max, abs(yq))
            fy_abs_max = _max_nan(fy_abs_max, abs(f))
            q_low = _min_nan(q_low, q)
            climb[w] = climb[w] + 1 if yq > climb_yq else 0
            over[w] = over[w] + 1 if yq > yq_limit else 0
            light[w] = light[w] + 1 if q < lift_off_load else 0
            if climb[w] >= climb_window and first_hit[0] < 0:
                first_hit[0] = i
            if over[w] >= window and first_hit[1] < 0:
                first_hit[1] = i
            if light[w] >= window and first_hit[2] < 0:
                first_hit[2] = i
        for a in range(n_wheels // 2):
            ql = fz[i, 2 * a]
            qr = fz[i, 2 * a + 1]
            mean = 0.5 * (ql + qr)
            if mean > 0.0:
                left = _nan_to_num((mean - ql) / mean, 1.0)
                right = _nan_to_num((mean - qr) / mean, 1.0)
            else:
                left = right = 1.0
            dq_max = _max_nan(_max_nan(dq_max, left), right)
            sum_y_max = _max_nan(sum_y_max, abs(-(fy[i, 2 * a] + fy[i, 2 * a + 1])))
    stats[0] = yq_max
    stats[1] = yq_abs_max
    stats[2] = dq_max
    stats[3] = sum_y_max
    stats[4] = fy_abs_max
    stats[5] = q_low


def _runs(flags: np.ndarray, count: np.ndarray, window: int):
    """Consecutive-sample run lengths of ``flags`` (n, k), continuing ``count`` (k,).

    Returns (the run lengths after the last sample, the first sample index at which any run
    reached ``window`` or None).
    """
    n = flags.shape[0]
    idx = np.arange(1, n + 1)[:, None]
    last_false = np.maximum.accumulate(np.where(flags, 0, idx), axis=0)
    run = np.where(flags, idx - last_false + np.where(last_false == 0, count, 0), 0)
    reached = np.flatnonzero((run >= window).any(axis=1))
    return run[-1].copy(), (int(reached[0]) if reached.size else None)


class SafetyMonitor:
    def __init__(self, static_wheel_load, yq_limit, flange_climb_yq, flange_climb_window_s,
                 lift_off_fraction, window_m, sample_s):  # fmt: skip
        self.q0 = float(static_wheel_load)
        self.yq_limit = float(yq_limit)
        self.flange_climb_yq = float(flange_climb_yq)
        self.climb_window = max(1, math.ceil(flange_climb_window_s / sample_s - 1e-9))
        self.lift_off_load = float(lift_off_fraction) * self.q0
        self.window_m = float(window_m)
        self.sample_s = float(sample_s)
        self.reset(1.0)

    def reset(self, speed: float) -> None:
        self.window = max(1, math.ceil(self.window_m / (speed * self.sample_s) - 1e-9))
        self.over = np.zeros(V.N_WHEELS, dtype=np.int64)
        self.light = np.zeros(V.N_WHEELS, dtype=np.int64)
        self.climb = np.zeros(V.N_WHEELS, dtype=np.int64)
        self._first_hit = np.zeros(3, dtype=np.int64)
        self._stats = np.zeros(len(_STAT_NAMES))

    def update(self, fy: np.ndarray, fz: np.ndarray) -> tuple[str | None, dict]:
        """Samples (n, 8) of the rail-on-wheel forces (track frame, N): (cause or None, stats)."""
        hit = self._first_hit
        safety_scan(fy, fz, fy.shape[0], WHEEL_SIDE, DEFAULT_MIN_VERTICAL_FORCE,
                    self.flange_climb_yq, self.yq_limit, self.lift_off_load, self.climb_window,
                    self.window, self.climb, self.over, self.light, hit,
                    self._stats)  # fmt: skip
        cause = None
        for c in range(3):  # CAUSES order: flange_climb, derailment_quotient, wheel_lift_off
            if hit[c] >= 0 and (cause is None or hit[c] < hit[cause]):  # ties: this order
                cause = c
        yq_max, yq_abs_max, dq_max, sum_y_max, fy_abs_max, q_low = self._stats.tolist()
        stats = {
            "yq_max": yq_max,
            "yq_abs_max": yq_abs_max,
            "dq_q_max": dq_max,
            "sum_y_max_n": sum_y_max,
            "lateral_force_max_n": fy_abs_max,
            # numpy's pairwise mean, not a loop: the same rounding as before
            "lateral_force_rms_n": math.sqrt(np.add.reduce(fy * fy, axis=None) / fy.size),
            "vertical_force_min_n": q_low,
        }
        return (None if cause is None else CAUSES[cause]), stats


@njit
def hunting_scan(sos, acc, zi, sign, peak, run, threshold):
    """The hunting monitor's per-sample work on ``acc`` (n, frames): returns max |filtered|.

    Each frame's samples go through the second-order sections ``sos`` with state ``zi``
    (sections, frames, 2) in place -- scipy's ``sosfilt`` (direct form II transposed, the
    operations of its ``_sosfilt`` kernel in its order) -- then the half-cycle bookkeeping: a
    sign change (exact zeros keep the sign before them) closes the half-cycle since the
    previous one, whose peak |filtered| extends ``run`` (>= ``threshold``) or resets it;
    ``sign``, ``peak`` and ``run`` (per frame) carry over to the next call.
    """
    n = acc.shape[0]
    largest = 0.0
    for f in range(acc.shape[1]):
        current = sign[f]
        half_peak = peak[f]
        count = run[f]
        segment = 0.0  # max |x| since the last sign change (or the call's start)
        for i in range(n):
            x_cur = acc[i, f]
            for k in range(sos.shape[0]):
                x_new = sos[k, 0] * x_cur + zi[k, f, 0]
                zi[k, f, 0] = sos[k, 1] * x_cur - sos[k, 4] * x_new + zi[k, f, 1]
                zi[k, f, 1] = sos[k, 2] * x_cur - sos[k, 5] * x_new
                x_cur = x_new
            s = 1.0 if x_cur > 0.0 else (-1.0 if x_cur < 0.0 else 0.0)
            if s != 0.0 and s != current:
                if current != 0.0:
                    half_peak = max(half_peak, segment)
                    count = count + 1 if half_peak >= threshold else 0
                half_peak = 0.0
                current = s
                segment = 0.0
            magnitude = abs(x_cur)
            segment = max(segment, magnitude)
            largest = max(largest, magnitude)
        sign[f] = current
        peak[f] = max(half_peak, segment)
        run[f] = count
    return largest


class HuntingMonitor:
    def __init__(self, fs: float, control_samples: int, window_s: float):
        self.sos = sps.butter(HUNTING_FILTER_ORDER, HUNTING_BAND, btype="bandpass", fs=fs,
                              output="sos")  # fmt: skip
        self.window = max(1, round(window_s * fs / control_samples))
        self.reset()

    def reset(self) -> None:
        self.zi = np.zeros((self.sos.shape[0], 2, 2))  # (sections, frames, 2)
        self.sign = np.zeros(2)
        self.peak = np.zeros(2)
        self.run = np.zeros(2, dtype=np.int64)
        self.recent = deque(maxlen=self.window)

    def update(self, acc: np.ndarray) -> tuple[bool, float]:
        """Samples (n, 2) of the frames' lateral acceleration: (hunting flag, indicator)."""
        largest = hunting_scan(self.sos, acc, self.zi, self.sign, self.peak, self.run,
                               HUNTING_THRESHOLD)  # fmt: skip
        self.recent.append(largest)
        hunting = bool(self.run[0] >= HUNTING_MIN_CONSECUTIVE_PEAKS
                       or self.run[1] >= HUNTING_MIN_CONSECUTIVE_PEAKS)  # fmt: skip
        return hunting, max(self.recent)
