"""Smoothing and resampling: the smoothest C2 spline within the data's resolution
(:data:`~vtenv.physics.profiles.section.DEFAULT_RESOLUTION`) sampled on the uniform grid the
contact kernel reads (:func:`resample`)."""

from __future__ import annotations

import math

import numpy as np
from scipy import sparse
from scipy.interpolate import BSpline
from scipy.sparse import linalg as sparse_linalg

from vtenv.physics.profiles.section import (
    DEFAULT_MAX_SLOPE,
    DEFAULT_RESOLUTION,
    DEFAULT_STEP,
    MIN_POINTS,
    Profile,
    ProfileError,
    UniformProfile,
    _graph_range,
)

# ------------------------------------------------------------------------------------------------
# Smoothing and resampling
# ------------------------------------------------------------------------------------------------


class _SmoothingSpline:
    """Cubic smoothing spline of profile points (mm), with optional monotone runs imposed.

    Minimises ``sum w_i (f(x_i) - z_i)^2 + lam * int f''^2`` over cubic splines with a knot at
    every data point (the objective of ``scipy.interpolate.make_smoothing_spline``, whose
    minimiser is the natural smoothing spline; built here on B-splines so that bounds can be
    added). The weights ``w_i = (1 + s_i^2)^3`` (``s_i`` the local slope of the data) undo the
    penalty's bias against steep parts: there ``f'' = kappa (1 + s^2)^(3/2)`` for a geometric
    curvature ``kappa``, so without them a flank would be smoothed ``(1 + s^2)^3`` times harder
    than a tread of the same curvature. The result is C2, so height, slope and second derivative
    are one function and its derivatives.
    """

    def __init__(self, x: np.ndarray, z: np.ndarray):
        self.x, self.z = x, z
        t = np.concatenate((np.full(3, x[0]), x, np.full(3, x[-1])))
        self.knots = t
        n = t.size - 4  # coefficients
        self.n_coef = n
        self.design = BSpline.design_matrix(x, t, 3).tocsr()
        slope = np.gradient(z, x)
        weights = (1.0 + slope * slope) ** 3
        self.weights = weights / np.mean(weights)
        # f'' = sum_i c''_i H_i with linear B-splines (hats) H_i on t_i, t_i+1, t_i+2 (i = 2..n-1)
        # and c'' = S2 S1 c by the B-spline derivative formula; int f''^2 = c''^T G c'' with the
        # hats' Gram matrix G (tridiagonal, exact).
        i1 = np.arange(1, n)
        s1 = sparse.diags(
            [-3.0 / (t[i1 + 3] - t[i1]), 3.0 / (t[i1 + 3] - t[i1])], [0, 1], shape=(n - 1, n)
        )
        i2 = np.arange(2, n)
        s2 = sparse.diags(
            [-2.0 / (t[i2 + 2] - t[i2]), 2.0 / (t[i2 + 2] - t[i2])], [0, 1], shape=(n - 2, n - 1)
        )
        off_diagonal = (t[i2[:-1] + 2] - t[i2[:-1] + 1]) / 6.0
        gram = sparse.diags([(t[i2 + 2] - t[i2]) / 3.0, off_diagonal, off_diagonal], [0, 1, -1])
        second = s2 @ s1
        self.penalty = (second.T @ gram @ second).tocsc()
        weighted = sparse.diags(self.weights) @ self.design
        self.normal = (self.design.T @ weighted).tocsc()
        self.rhs = self.design.T @ (self.weights * z)

    def solve(self, lam: float, merged: np.ndarray | None = None) -> BSpline:
        """The fit for ``lam``; ``merged[j]`` forces ``c_j = c_(j-1)`` (a zero slope term)."""
        matrix = (self.normal + lam * self.penalty).tocsc()
        if merged is None or not merged.any():
            coef = sparse_linalg.spsolve(matrix, self.rhs)
        else:
            # c = L v, where L maps each run of merged coefficients to one unknown.
            group = np.arange(self.n_coef) - np.cumsum(merged)
            link = sparse.csc_matrix(
                (np.ones(self.n_coef), (np.arange(self.n_coef), group)),
                shape=(self.n_coef, int(group[-1]) + 1),
            )
            reduced = sparse_linalg.spsolve((link.T @ matrix @ link).tocsc(), link.T @ self.rhs)
            coef = link @ reduced
        return BSpline(self.knots, coef, 3, extrapolate=False)

    def residual(self, spline: BSpline) -> np.ndarray:
        return self.design @ spline.c - self.z


def _monotone_zones(x: np.ndarray, z: np.ndarray) -> list[tuple[float, float, float]]:
    """(lateral from, to, sign) where the data is monotone, less the segments beside extrema.

    The data's own extrema lie somewhere in the two segments beside an extreme point, so only the
    rest of each monotone run is a place where the spline must not turn (a new local extremum).
    """
    step_sign = np.sign(np.diff(z))
    nonzero = np.flatnonzero(step_sign)
    zones = []
    if nonzero.size == 0:
        return zones
    start = 0
    last = step_sign.size - 1
    for position in range(1, nonzero.size + 1):
        at_end = position == nonzero.size
        if not at_end and step_sign[nonzero[position]] == step_sign[nonzero[start]]:
            continue
        sign = float(step_sign[nonzero[start]])
        first_seg = 0 if start == 0 else nonzero[start]
        last_seg = last if at_end else nonzero[position] - 1
        lo = x[first_seg] if first_seg == 0 else x[first_seg + 1]
        hi = x[last_seg + 1] if last_seg == last else x[last_seg]
        if lo < hi:
            zones.append((float(lo), float(hi), sign))
        start = position
    return zones


def _fit_smoothing_spline(x_mm: np.ndarray, z_mm: np.ndarray, resolution_mm: float) -> BSpline:
    """The smoothest spline (:class:`_SmoothingSpline`) that stays within the data's resolution.

    ``lam`` is the largest (bisection on log lam) for which the RMS height residual is at most the
    resolution and the largest residual at most 3 resolutions (the 3-sigma band of a measurement
    with that resolution). Design data (exact to 0.1 um) then get a curvature that passes a
    curvature jump (arc to straight) as a smooth transition with a small (~4 %) overshoot, instead
    of the alternating ~15 % ringing of an interpolating spline (S1002's arc-to-straight junction
    at 32.16 mm: overshoot 0.15 1/m instead of 0.63 1/m on a jump of 4.2 1/m).

    Monotone-safe: where the fit turns inside a monotone run of the data (a new local extremum,
    e.g. the few-percent slope overshoot of any linear smoother beside a slope kink next to a flat
    part), it is refitted with the runs' monotonicity imposed (see the comments below).
    """
    fitter = _SmoothingSpline(x_mm, z_mm)
    zones = _monotone_zones(x_mm, z_mm)
    check = np.linspace(x_mm[0], x_mm[-1], 20 * x_mm.size)  # 20 looks per data interval
    zone_sign = np.zeros(check.size)
    for a, b, sign in zones:
        zone_sign[(check >= a) & (check <= b)] = sign
    # f' = sum_j 3 (c_j - c_(j-1)) / (t_(j+3) - t_j) N_j with quadratic B-splines N_j >= 0 on
    # [t_j, t_(j+3)], so coefficient differences of a zone's sign wherever N_j reaches into the
    # zone make the spline monotone there (shape-constrained splines, cf. Bollaerts, Eilers &
    # van Mechelen 2006).
    knots = fitter.knots
    j = np.arange(1, fitter.n_coef)
    rising = np.zeros(fitter.n_coef - 1, dtype=bool)
    falling = np.zeros(fitter.n_coef - 1, dtype=bool)
    for a, b, sign in zones:
        touches = (knots[j + 3] > a) & (knots[j] < b)
        (rising if sign > 0 else falling)[touches] = True

    def fit(log_lam: float) -> BSpline:
        """The fit for lam; if it turns inside a monotone zone of the data, the monotone fit.

        Coefficient differences of the wrong sign are set to zero (merged coefficients) and the
        fit repeated until none is left: an active-set iteration that only adds constraints, so
        it ends (a few passes in practice).
        """
        spline = fitter.solve(10.0**log_lam)
        if not np.any(zone_sign * spline.derivative(1)(check) < -1e-12):
            return spline
        merged = np.zeros(fitter.n_coef, dtype=bool)
        merged[1:] = rising & falling  # reaches into a rising and a falling zone: flat
        if merged.any():
            spline = fitter.solve(10.0**log_lam, merged)
        for _ in range(fitter.n_coef):
            difference = np.diff(spline.c)
            wrong = (rising & (difference < -1e-12)) | (falling & (difference > 1e-12))
            if not wrong.any():
                break
            merged[1:] |= wrong
            spline = fitter.solve(10.0**log_lam, merged)
        return spline

    def acceptable(spline: BSpline) -> bool:
        residual = fitter.residual(spline)
        return bool(
            np.sqrt(np.mean(residual**2)) <= resolution_mm
            and np.max(np.abs(residual)) <= 3.0 * resolution_mm
        )

    lo, hi = -10.0, 3.0  # log10 lam (mm units): lo ~ interpolation, hi far smoother than needed
    if acceptable(fitter.solve(10.0**hi)):
        return fit(hi)  # (nearly) a parabola: no smoothing level is too much
    best = fit(lo)
    if not acceptable(best):
        return best  # data rougher than the resolution everywhere: the near-interpolating fit
    while hi - lo > 0.05:
        mid = 0.5 * (lo + hi)
        candidate = fit(mid)
        if acceptable(candidate):
            lo, best = mid, candidate
        else:
            hi = mid
    return best


def resample(
    profile: Profile,
    step: float = DEFAULT_STEP,
    max_slope: float = DEFAULT_MAX_SLOPE,
    *,
    resolution: float = DEFAULT_RESOLUTION,
) -> UniformProfile:
    """Sample ``profile`` on a uniform lateral grid (multiples of ``step``) for the kernel.

    Domain: the graph part of the section (see :func:`_graph_range`): near-vertical parts, where
    |slope| > ``max_slope`` (default tan 80 deg) or the data is not a graph over lateral (the wheel
    flange back, the rail's gauge face below the gauge corner), are cut off, because no contact can
    occur there: a contact angle beyond ~75 deg means flange climb, which the contact search
    reports when its minimum sits at the domain edge. Grid samples whose slope still exceeds
    ``max_slope`` are trimmed from the ends.

    Values: for constructed profiles (``analytic`` set: LMA, cones, crowned rails) the exact
    height, slope and second derivative. For data (files, S1002, UIC60) one cubic smoothing spline
    (C2) fitted to the points of the domain, with the smoothing level set by ``resolution`` (see
    :func:`_fit_smoothing_spline`), so height, slope and curvature are one function and its
    derivatives and the spline stays within ~``3 * resolution`` of every point.

    Domains (m) with the defaults (0.1 mm grid): S1002 -0.0696 .. +0.0600 (its data end at
    -69.61 mm); LMA -0.0696 .. +0.0650 (R25 flange back cut where it reaches 80 deg, -69.62 mm;
    exact values, so its slope jumps at the 1:40/1:15 kink at 30 mm and the 45 deg chamfer at
    60 mm); cone -0.0350 .. +0.0650; UIC60 -0.0429 .. +0.0286 at 1:40, -0.0432 .. +0.0283
    upright, -0.0425 .. +0.0290 at 1:20 (gauge and field corners cut at 80 deg); crowned:<R>
    -0.0350 .. +0.0350 upright (the crown; the vertical flanks are cut).
    """
    if not (step > 0.0 and math.isfinite(step)):
        raise ProfileError(f"step must be positive, got {step}")
    if not max_slope > 0.0:
        raise ProfileError(f"max_slope must be positive, got {max_slope}")
    first, last = _graph_range(profile, max_slope)
    lat_lo, lat_hi = profile.lateral[first], profile.lateral[last]
    if profile.analytic is not None:
        lat_lo = max(lat_lo, profile.analytic.lateral_min)
        lat_hi = min(lat_hi, profile.analytic.lateral_max)
    k_lo = math.ceil(lat_lo / step - 1e-6)
    k_hi = math.floor(lat_hi / step + 1e-6)
    if k_hi - k_lo + 1 < MIN_POINTS:
        raise ProfileError(f"profile {profile.name!r}: domain too short for step {step}")
    grid = np.arange(k_lo, k_hi + 1) * step

    if profile.analytic is not None:
        height, slope, curvature = profile.analytic.evaluate(grid)
    else:
        x_mm = profile.lateral[first : last + 1] * 1e3
        z_mm = profile.height[first : last + 1] * 1e3
        spline = _fit_smoothing_spline(x_mm, z_mm, resolution * 1e3)
        g_mm = np.clip(grid * 1e3, x_mm[0], x_mm[-1])  # the spline's base interval exactly
        height = spline(g_mm) * 1e-3
        slope = spline.derivative(1)(g_mm)
        curvature = spline.derivative(2)(g_mm) * 1e3

    ok = np.abs(slope) <= max_slope
    i0 = int(np.argmax(ok))
    i1 = ok.size - int(np.argmax(ok[::-1]))
    if not ok.any() or i1 - i0 < MIN_POINTS:
        raise ProfileError(f"profile {profile.name!r}: no domain with |slope| <= {max_slope}")
    return UniformProfile(
        start=float(k_lo + i0) * step,
        step=float(step),
        height=np.ascontiguousarray(height[i0:i1]),
        slope=np.ascontiguousarray(slope[i0:i1]),
        curvature=np.ascontiguousarray(curvature[i0:i1]),
        name=profile.name,
        kind=profile.kind,
    )
