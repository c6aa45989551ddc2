"""IQM and bootstrap intervals (agents/statistics.py) against independent computations."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from agents.statistics import curve_bands, interval_estimate, iqm


def test_iqm_is_the_mean_of_the_middle_half():
    # 8 scores: the middle half is the 3rd to 6th smallest
    x = np.array([100.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, -50.0])
    assert iqm(x) == pytest.approx(np.mean([2.0, 3.0, 4.0, 5.0]))
    # 5 runs: one trimmed at each end (int(0.25 * 5) = 1)
    assert iqm([5.0, 1.0, 3.0, 2.0, 4.0]) == pytest.approx(3.0)


def test_the_interval_matches_scipys_percentile_bootstrap():
    rng = np.random.default_rng(1)
    x = rng.lognormal(0.0, 0.5, size=40)
    ours = interval_estimate(x, statistic="mean", reps=20000, seed=2)
    ref = stats.bootstrap((x,), np.mean, n_resamples=20000, method="percentile",
                          confidence_level=0.95, random_state=3).confidence_interval  # fmt: skip
    # Monte Carlo error of a 2.5 % quantile from 2e4 resamples: ~1 % of the interval's width
    width = ref.high - ref.low
    assert ours.low == pytest.approx(ref.low, abs=0.05 * width)
    assert ours.high == pytest.approx(ref.high, abs=0.05 * width)
    assert ours.value == pytest.approx(np.mean(x))


def test_stratified_resampling_keeps_each_tasks_share():
    # two tasks of very different level: an unstratified bootstrap would mix them and widen
    # the interval; the stratified one keeps 3 runs of each task in every resample
    x = np.array([[0.0, 100.0], [0.1, 100.1], [0.2, 100.2]])
    e = interval_estimate(x, statistic="mean", reps=2000)
    assert e.tasks == 2 and e.runs == 3
    assert 50.0 <= e.low <= e.value <= e.high <= 50.2


def test_the_interval_covers_the_true_value_at_about_its_confidence():
    rng = np.random.default_rng(4)
    hits = 0
    trials = 300
    for t in range(trials):
        e = interval_estimate(rng.normal(1.0, 1.0, 30), statistic="mean", reps=500, seed=t)
        hits += e.low <= 1.0 <= e.high
    # percentile bootstrap at n = 30: coverage a little under 95 %; 300 trials: s.d. 1.3 %
    assert 0.88 <= hits / trials <= 0.99


def test_overlap_and_bad_input():
    a = interval_estimate([1.0, 1.1, 1.2, 1.3, 1.4])
    b = interval_estimate([2.0, 2.1, 2.2, 2.3, 2.4])
    assert not a.overlaps(b) and a.overlaps(a)
    with pytest.raises(ValueError, match="expected finite values"):
        interval_estimate([1.0, np.nan])
    with pytest.raises(ValueError, match="statistic = 'best'"):
        interval_estimate([1.0, 2.0], statistic="best")


def test_curve_bands_interpolate_onto_the_common_steps():
    curves = [([0, 100, 200], [0.0, 1.0, 2.0]), ([50, 150, 250], [0.5, 1.5, 2.5])]
    band = curve_bands(curves, points=3, reps=200)
    np.testing.assert_allclose(band["steps"], [50.0, 125.0, 200.0])
    # both runs lie on the line value = step / 100: every band is that line
    np.testing.assert_allclose(band["value"], [0.5, 1.25, 2.0])
    assert band["runs"] == 2
    with pytest.raises(ValueError, match="do not overlap"):
        curve_bands([([0, 1], [0, 1]), ([5, 6], [0, 1])])
