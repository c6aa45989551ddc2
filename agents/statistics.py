"""Statistics of RL results over training seeds, as Agarwal et al. (2021) recommend.

"Deep reinforcement learning at the edge of the statistical precipice" (NeurIPS 2021) asks for
the interquartile mean (IQM: the mean of the middle 50 % of the runs' scores, robust to an
outlier run yet less noisy than the median) with 95 % stratified-bootstrap confidence intervals,
over at least a handful of training seeds, and learning curves with their bands. Their package
``rliable`` does this; it does not install cleanly here (rliable 1.2 needs ``arch``, whose 7.2
release fails to import with pandas 3: ``deprecate_kwarg() missing 1 required positional
argument``), so this module computes the same estimates with numpy and scipy:

* :func:`iqm`: ``scipy.stats.trim_mean(x, 0.25)`` over all entries (rliable's
  ``metrics.aggregate_iqm``);
* :func:`interval_estimate`: the point estimate and a percentile bootstrap interval. Scores of
  shape (runs, tasks) are resampled as rliable's ``StratifiedBootstrap`` does: runs with
  replacement independently within each task (here a task is, e.g., a speed of a robustness
  table), so each resample keeps every task's share;
* :func:`curve_bands`: per env-step IQM and interval of learning curves whose evaluation steps
  differ between runs (each run interpolated linearly onto a common grid, never extrapolated).

With 5 runs the percentile interval is coarse (its coverage falls short of the nominal 95 %
for so few samples; Agarwal et al. use it all the same); the reports say how many runs each
estimate rests on.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats

STATISTICS = ("iqm", "mean", "median")


def iqm(scores) -> float:
    """Interquartile mean of all entries: the mean after trimming 25 % at each end."""
    x = np.asarray(scores, dtype=float).ravel()
    if x.size == 0:
        raise ValueError("iqm: expected at least one score")
    return float(stats.trim_mean(x, 0.25))


def _statistic(name: str):
    if name == "iqm":
        return lambda x, axis: stats.trim_mean(x, 0.25, axis=axis)
    if name == "mean":
        return lambda x, axis: np.mean(x, axis=axis)
    if name == "median":
        return lambda x, axis: np.median(x, axis=axis)
    raise ValueError(f"statistic = {name!r}: expected one of {STATISTICS}")


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its bootstrap interval, over ``runs`` runs (x ``tasks``)."""

    value: float
    low: float
    high: float
    runs: int
    tasks: int
    statistic: str
    confidence: float

    def as_dict(self) -> dict:
        return asdict(self)

    def overlaps(self, other: Estimate) -> bool:
        """Whether the two intervals share any value."""
        return self.low <= other.high and other.low <= self.high


def interval_estimate(scores, *, statistic: str = "iqm", confidence: float = 0.95,
                      reps: int = 2000, seed: int = 0) -> Estimate:  # fmt: skip
    """``statistic`` of ``scores`` (runs, or runs x tasks) and its percentile bootstrap interval.

    Each of ``reps`` resamples draws, for every task (column) on its own, as many runs as there
    are with replacement (stratified bootstrap), and applies the statistic to all entries; the
    interval is the (1 - confidence)/2 and (1 + confidence)/2 quantiles of the resamples.
    ``seed`` fixes the resampling, so a report is reproducible.
    """
    x = np.asarray(scores, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[0] < 1 or x.shape[1] < 1:
        raise ValueError(f"scores of shape {np.shape(scores)}: expected (runs,) or (runs, tasks)")
    if not np.all(np.isfinite(x)):
        raise ValueError("scores: expected finite values (a failed run is not a score)")
    if not (0.0 < confidence < 1.0):
        raise ValueError(f"confidence = {confidence!r}: expected 0 < confidence < 1")
    if reps < 100:
        raise ValueError(f"reps = {reps!r}: expected at least 100 bootstrap resamples")
    function = _statistic(statistic)
    runs, tasks = x.shape
    value = float(function(x.ravel(), axis=None))
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, runs, size=(reps, runs, tasks))
    samples = x[picks, np.arange(tasks)[None, None, :]].reshape(reps, runs * tasks)
    resampled = function(samples, axis=1)
    alpha = 0.5 * (1.0 - confidence)
    low, high = np.quantile(resampled, [alpha, 1.0 - alpha])
    return Estimate(value, float(low), float(high), runs, tasks, statistic, confidence)


def curve_bands(curves, *, points: int = 50, confidence: float = 0.95, reps: int = 1000,
                statistic: str = "iqm", seed: int = 0) -> dict:  # fmt: skip
    """Learning-curve band of several runs: ``curves`` is a list of (steps, values) pairs.

    The grid spans the steps every run reached (from the largest first step to the smallest
    last one, ``points`` values); each run is interpolated linearly onto it. Returns a dict of
    arrays ``steps``, ``value``, ``low``, ``high`` and the number of ``runs``.
    """
    pairs = []
    for i, (steps, values) in enumerate(curves):
        s = np.asarray(steps, dtype=float)
        v = np.asarray(values, dtype=float)
        if s.shape != v.shape or s.ndim != 1 or s.size < 1:
            raise ValueError(f"curve {i}: expected steps and values of one equal length")
        if np.any(np.diff(s) <= 0.0):
            raise ValueError(f"curve {i}: expected increasing steps")
        pairs.append((s, v))
    if not pairs:
        raise ValueError("curve_bands: expected at least one curve")
    first = max(s[0] for s, _ in pairs)
    last = min(s[-1] for s, _ in pairs)
    if last < first:
        raise ValueError("curve_bands: the runs' evaluation steps do not overlap")
    grid = np.linspace(first, last, points) if last > first else np.array([first])
    table = np.array([np.interp(grid, s, v) for s, v in pairs])  # runs x grid points
    out = {"steps": grid, "value": [], "low": [], "high": [], "runs": len(pairs)}
    for k in range(grid.size):
        e = interval_estimate(table[:, k], statistic=statistic, confidence=confidence, reps=reps,
                              seed=seed + k)  # fmt: skip
        out["value"].append(e.value)
        out["low"].append(e.low)
        out["high"].append(e.high)
    for key in ("value", "low", "high"):
        out[key] = np.array(out[key])
    return out
