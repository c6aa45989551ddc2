"""A brute-force reference for the contact search: the vertical gap of every wheel grid section.

Plain numpy, written apart from the kernel (geometry.py) from the definitions in its docstrings:
on each section u of the wheel grid the trace-line point (the point of the section circle whose
normal, rotated by Rz(yaw) Rx(roll), has no X component) is solved with arctan2, rotated, moved
into the displaced and twisted rail's frame, and compared with the rail's height, a cubic Hermite
of the rail's tabulated heights and slopes. Every section is evaluated; nothing is skipped. Near
each grid minimum the gap is also sampled 50 times finer, on the wheel's own Hermite, so that
the deepest penetration is known below the grid's resolution.

Vectorised over states: ``states`` is an (n, 7) array of (lateral, vertical, roll, yaw,
rail lateral, rail vertical, rail roll) in SI, track frame, as ``WheelRailPair.patches`` takes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vtenv.physics.contact.pair import WheelRailPair

OUTSIDE = np.inf  # gap of a section whose point is beyond the rail's lateral extent


def _hermite(x, start, step, height, slope):
    """Cubic Hermite through (height, slope) samples on a uniform grid; NaN outside."""
    n = height.size
    s = (x - start) / step
    inside = (s >= 0.0) & (s <= n - 1)
    i = np.clip(np.floor(np.where(inside, s, 0.0)).astype(np.int64), 0, n - 2)
    t = np.where(inside, s, 0.0) - i
    h0, h1 = height[i], height[i + 1]
    m0, m1 = slope[i] * step, slope[i + 1] * step
    t2, t3 = t * t, t * t * t
    value = (2 * t3 - 3 * t2 + 1) * h0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * h1
    value = value + (t3 - t2) * m1
    return np.where(inside, value, np.nan)


def _hermite_slope(x, start, step, height, slope):
    n = height.size
    s = np.clip((x - start) / step, 0.0, n - 1 - 1e-12)
    i = np.floor(s).astype(np.int64)
    t = s - i
    h0, h1 = height[i], height[i + 1]
    m0, m1 = slope[i] * step, slope[i + 1] * step
    d = (6 * t * t - 6 * t) * h0 + (3 * t * t - 4 * t + 1) * m0 + (-6 * t * t + 6 * t) * h1
    return (d + (3 * t * t - 2 * t) * m1) / step


def section_gaps(pair: WheelRailPair, side: float, states: np.ndarray, u: np.ndarray,
                 h: np.ndarray, dh: np.ndarray) -> np.ndarray:  # fmt: skip
    """Gap (minus the reference gap dZ_0) of the wheel sections at profile laterals ``u`` with
    heights ``h`` and slopes ``dh`` (each (m,) or (n, m)), for every state: an (n, m) array."""
    states = np.atleast_2d(states)
    lat, z, roll, yaw, rail_lat, rail_z, rail_roll = (states[:, k : k + 1] for k in range(7))
    # side-local mirror image (layout.py): lateral, roll, yaw, rail lateral and roll flip
    lat, roll, yaw = side * lat, side * roll, side * yaw
    rail_lat, rail_roll = side * rail_lat, side * rail_roll
    r0 = pair.nominal_radius
    r = r0 + h
    # trace line: cos(psi) sin(t) - sin(psi) sin(phi) cos(t) = -sin(psi) cos(phi) h'(u)
    a = np.cos(yaw)
    b = -np.sin(yaw) * np.sin(roll)
    c = -np.sin(yaw) * np.cos(roll) * dh
    rho = np.hypot(a, b)
    theta = np.arcsin(np.clip(c / rho, -1.0, 1.0)) - np.arctan2(b, a)
    px, py, pz = r * np.sin(theta), pair.tape_lateral + u, -r * np.cos(theta)
    # R = Rz(psi) Rx(phi)
    qy = np.cos(roll) * py - np.sin(roll) * pz
    qz = np.sin(roll) * py + np.cos(roll) * pz
    dy = np.sin(yaw) * px + np.cos(yaw) * qy
    depth = pair.torsion_depth
    origin = pair.rail_origin_lateral + rail_lat
    el = lat + dy - origin
    ez = r0 + z + qz - (rail_z - depth)
    v = np.cos(rail_roll) * el + np.sin(rail_roll) * ez
    w = -np.sin(rail_roll) * el + np.cos(rail_roll) * ez - depth
    rail = pair.rail
    rail_height = _hermite(v, rail.start, rail.step, rail.height, rail.slope)
    gap = w - rail_height - pair.rail_meta[pair_reference_index()]
    return np.where(np.isnan(rail_height), OUTSIDE, gap)


def pair_reference_index() -> int:
    from vtenv.physics.contact import layout as L

    return L.RAIL_GAP_REFERENCE


@dataclass
class BruteForce:
    """Per state: the grid gaps, the deepest penetration (refined), and the penetrating regions."""

    lateral: np.ndarray  # (m,) wheel grid laterals
    gaps: np.ndarray  # (n, m)
    deepest: np.ndarray  # (n,) the lowest gap, refined 50x finer than the grid around each minimum
    deepest_lateral: np.ndarray  # (n,)

    def regions(self, k: int, depth: float = 0.0) -> list[tuple[float, float, float]]:
        """Separate penetrating regions of state k (runs of sections with gap < 0) whose lowest
        grid gap is below -``depth``: (first lateral, last lateral, lowest gap)."""
        g = self.gaps[k]
        below = g < 0.0
        out = []
        i = 0
        m = g.size
        while i < m:
            if not below[i]:
                i += 1
                continue
            j = i
            while j + 1 < m and below[j + 1]:
                j += 1
            low = float(g[i : j + 1].min())
            if low < -depth:
                out.append((float(self.lateral[i]), float(self.lateral[j]), low))
            i = j + 1
        return out


def brute_force(pair: WheelRailPair, side: float, states: np.ndarray, fine: int = 50) -> BruteForce:
    """Every grid section's gap for every state, and the deepest penetration refined."""
    wheel = pair.wheel
    m = wheel.height.size
    u = wheel.start + wheel.step * np.arange(m)
    states = np.atleast_2d(np.asarray(states, dtype=float))
    gaps = np.empty((states.shape[0], m))
    chunk = max(1, 2_000_000 // m)
    for lo in range(0, states.shape[0], chunk):
        gaps[lo : lo + chunk] = section_gaps(pair, side, states[lo : lo + chunk], u,
                                             wheel.height, wheel.slope)  # fmt: skip
    # refine around the lowest grid section: the wheel's Hermite sampled `fine` times per step
    k_min = np.argmin(gaps, axis=1)
    offsets = np.linspace(-1.0, 1.0, 2 * fine + 1) * wheel.step
    uf = u[k_min][:, None] + offsets[None, :]
    uf = np.clip(uf, u[0], u[-1])
    hf = _hermite(uf, wheel.start, wheel.step, wheel.height, wheel.slope)
    dhf = _hermite_slope(uf, wheel.start, wheel.step, wheel.height, wheel.slope)
    fine_gaps = np.empty_like(uf)
    for k in range(states.shape[0]):
        fine_gaps[k] = section_gaps(pair, side, states[k : k + 1], uf[k], hf[k], dhf[k])[0]
    j = np.argmin(fine_gaps, axis=1)
    rows = np.arange(states.shape[0])
    deepest = np.minimum(fine_gaps[rows, j], gaps[rows, k_min])
    deepest_lateral = np.where(fine_gaps[rows, j] < gaps[rows, k_min], uf[rows, j], u[k_min])
    return BruteForce(u, gaps, deepest, deepest_lateral)
