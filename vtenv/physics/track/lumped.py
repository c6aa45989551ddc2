"""Lumped track: one rail mass under each wheel, moving with it, on equivalent springs/dampers.

The cheap coupled option of model.md section 6: under each of the 8 wheels a rail "mass" with
three coordinates (lateral, vertical, roll of the rail's torsion axis, track frame) that travels
with the wheel, on equivalent track stiffness and damping:

    M r'' + C r' + K r = f        (3 x 3 per wheel, one set per rail side)

with ``f`` the wheel's load ON the rail (``RAIL_LOAD_LATERAL``, ``RAIL_LOAD_VERTICAL``,
``RAIL_LOAD_MOMENT``, as for the flexible track). The state is the same at every wheel
position, so a run of any length costs the same, and there is no moving segment.

Equivalent values (:func:`lumped_from_flexible`): the flexible track's 3 x 3 point receptance
``H(omega)`` at a rail point (between the rail loads and the rail's lateral, vertical and roll
motion there) is averaged over the positions in a sleeper bay, and its inverse, the dynamic
stiffness ``D = H^-1``, is expanded at low frequency:

    D(omega) = K + i omega C - omega^2 M + O(omega^3)

so ``K`` is exactly the flexible track's static point stiffness (averaged over a bay), ``C``
its low-frequency damping and ``M`` the quasi-static participating mass (rail, sleepers and
ballast moving with the load). The lumped track therefore matches the flexible one's static
deflection exactly and its receptance up to the first track resonance (~95 Hz vertically for
CHN60); above it the flexible track's distributed masses, the pinned-pinned mode and the
sleeper passing are absent. Neighbouring wheels do not interact through the track (on CHN60 a
wheel 2.5 m away lifts the rail under the other wheel of its bogie by about 1 % of its own
static deflection).

Layout: ``q[3 w + c]`` for wheel w (order 1L, 1R, ..., 4R) and component c = ``BEAM_LATERAL``
(m, +Y), ``BEAM_VERTICAL`` (m, +Z), ``BEAM_TORSION`` (rad, about +X); measured from the
track's static equilibrium under its own weight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vtenv._jit import njit
from vtenv.physics.contact import layout as CL
from vtenv.physics.track.flexible import (
    BEAM_LATERAL,
    BEAM_TORSION,
    BEAM_VERTICAL,
    N_WHEELS,
    RAIL_LOAD_SIZE,
    FlexibleTrack,
    FlexibleTrackParams,
    load_track,
)

__all__ = [
    "BEAM_LATERAL",
    "BEAM_TORSION",
    "BEAM_VERTICAL",
    "N_LUMPED_DOF",
    "LumpedTrack",
    "LumpedTrackParams",
    "advance_lumped",
    "lumped_derivatives",
    "lumped_from_flexible",
    "lumped_index",
    "lumped_rail_motion",
]

COMPONENTS = 3
N_LUMPED_DOF = N_WHEELS * COMPONENTS


def lumped_index(wheel: int, component: int) -> int:
    """Index of ``component`` (``BEAM_*``) of ``wheel`` (0..7) in the 24-element state."""
    return COMPONENTS * wheel + component


@dataclass(frozen=True)
class LumpedTrackParams:
    """Equivalent rail mass, damping and stiffness under one wheel, per rail side.

    Matrices are 3 x 3 over (lateral, vertical, roll) of the rail, track frame; index
    ``[side_index]`` with 0 = left rail, 1 = right rail (mirror images of each other).

    | parameter | unit | meaning |
    |---|---|---|
    | mass | kg, kg m, kg m^2 | quasi-static participating mass (inertia for roll) |
    | damping | N s/m, N s, N m s/rad | low-frequency damping |
    | stiffness | N/m, N/rad, N m/rad | static point stiffness |
    | source | - | how the values were obtained |
    """

    mass: tuple
    damping: tuple
    stiffness: tuple
    source: str = ""

    def __post_init__(self):
        for name in ("mass", "damping", "stiffness"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (2, 3, 3) or not np.all(np.isfinite(value)):
                raise ValueError(f"{name}: expected finite 2 x 3 x 3 matrices (side, row, col)")
            sym = np.allclose(value, np.swapaxes(value, 1, 2), rtol=1e-9, atol=0.0)
            if not sym:
                raise ValueError(f"{name}: expected symmetric matrices")
            if name != "damping" and np.min(np.linalg.eigvalsh(value)) <= 0.0:
                raise ValueError(f"{name}: expected positive definite matrices")
            if name == "damping" and np.min(np.linalg.eigvalsh(value)) < 0.0:
                raise ValueError(f"{name}: expected positive semi-definite matrices")
            object.__setattr__(self, name, tuple(map(tuple, value.reshape(6, 3))))

    def matrix(self, name: str) -> np.ndarray:
        """One of "mass", "damping", "stiffness" as a (2, 3, 3) array."""
        return np.asarray(getattr(self, name), dtype=float).reshape(2, 3, 3)


def _symmetric(a):
    return 0.5 * (a + np.swapaxes(a, -1, -2))


def lumped_from_flexible(
    params: FlexibleTrackParams | None = None,
    frequency: float = 1.0,
    positions: int = 7,
) -> LumpedTrackParams:
    """Equivalent lumped values from the flexible track's point receptance (see the module).

    ``frequency`` (Hz) is the low frequency of the expansion; ``positions`` the number of load
    positions from a sleeper to mid-bay over which the receptance is averaged (uniform weights
    over the half bay, trapezoidal).
    """
    params = load_track() if params is None else params
    track = FlexibleTrack(params)
    a = track.spacing
    centre = a * round(0.5 * track.length / a)
    xs = centre + np.linspace(0.0, 0.5 * a, positions)
    weights = np.ones(positions)
    if positions > 1:
        weights[0] = weights[-1] = 0.5
    weights /= weights.sum()
    omega = 2.0 * math.pi * frequency
    points = [(side_index, x) for side_index in range(2) for x in xs]
    H0 = track.point_receptance_matrices(0.0, points).real.reshape(2, positions, 3, 3)
    Hw = track.point_receptance_matrices(frequency, points).reshape(2, positions, 3, 3)
    mass, damping, stiffness = [], [], []
    for side_index in range(2):
        K = np.linalg.inv(np.tensordot(weights, H0[side_index], axes=1))
        D = np.linalg.inv(np.tensordot(weights, Hw[side_index], axes=1))
        stiffness.append(K)
        damping.append(D.imag / omega)
        mass.append((K - D.real) / omega**2)
    return LumpedTrackParams(
        mass=_symmetric(np.array(mass)),
        damping=_symmetric(np.array(damping)),
        stiffness=_symmetric(np.array(stiffness)),
        source=(
            f"lumped_from_flexible({params.name}): point receptance averaged over {positions} "
            f"positions of a half bay, expanded at {frequency} Hz"
        ),
    )


class LumpedTrack:
    """Kernel arrays of the lumped track: ``model`` = (M^-1, M^-1 C, M^-1 K), each (2, 3, 3)."""

    def __init__(self, params: LumpedTrackParams | None = None):
        self.params = lumped_from_flexible() if params is None else params
        M = self.params.matrix("mass")
        C = self.params.matrix("damping")
        K = self.params.matrix("stiffness")
        minv = np.linalg.inv(M)
        self.model = (
            np.ascontiguousarray(minv),
            np.ascontiguousarray(minv @ C),
            np.ascontiguousarray(minv @ K),
        )
        self.n_dof = N_LUMPED_DOF

    def head_mobility(self) -> tuple[float, float, float]:
        """The rail masses' instantaneous mobility (lateral, vertical 1/kg; roll
        1/(kg m^2)): the diagonal of M^-1, the larger of the two sides (contact/wheel.py)."""
        diagonal = np.diagonal(self.model[0], axis1=1, axis2=2).max(axis=0)
        return tuple(float(v) for v in diagonal)

    def new_state(self):
        """Zeroed (q, qd, acc, acc_prev)."""
        z = np.zeros(N_LUMPED_DOF)
        return z.copy(), z.copy(), z.copy(), z.copy()

    def static_state(self, loads) -> np.ndarray:
        """Static rail displacements under constant wheel loads (8, 3)."""
        K = self.params.matrix("stiffness")
        loads = np.asarray(loads, dtype=float)
        q = np.zeros(N_LUMPED_DOF)
        for w in range(N_WHEELS):
            q[COMPONENTS * w : COMPONENTS * (w + 1)] = np.linalg.solve(K[w % 2], loads[w])
        return q


@njit
def lumped_derivatives(q, qd, loads, out_acc, model):
    """Accelerations of the 8 lumped rail masses from their state and the wheel loads ON the
    rail ``loads[w, RAIL_LOAD_*]`` (N, N, N m; track frame). No allocation."""
    minv, minv_c, minv_k = model
    for w in range(loads.shape[0]):
        s = w % 2
        i = COMPONENTS * w
        for r in range(COMPONENTS):
            acc = 0.0
            for c in range(COMPONENTS):
                acc += minv[s, r, c] * loads[w, c]
                acc -= minv_k[s, r, c] * q[i + c] + minv_c[s, r, c] * qd[i + c]
            out_acc[i + r] = acc


@njit
def lumped_rail_motion(q, qd, out):
    """Rail motion under each wheel, ``out[w, CL.RS_*]`` (lateral, vertical, roll and rates)."""
    for w in range(out.shape[0]):
        i = COMPONENTS * w
        for c in range(COMPONENTS):
            out[w, c] = q[i + c]  # BEAM_* = RS_LATERAL, RS_VERTICAL, RS_ROLL
            out[w, CL.RS_LATERAL_RATE + c] = qd[i + c]


@njit
def advance_lumped(n_steps, dt, step_counter, q, qd, acc, acc_prev, loads, model, rec_every,
                   rec_rail, rec_start):  # fmt: skip
    """Advance the lumped track alone ``n_steps`` Zhai steps under constant loads; every
    ``rec_every`` steps record the rail motion ``rec_rail[r, w, CL.RS_*]``. Returns records."""
    written = 0
    h2 = dt * dt
    for n in range(n_steps):
        step = step_counter + n
        lumped_derivatives(q, qd, loads, acc, model)
        if rec_every > 0 and step % rec_every == 0:
            r = rec_start + written
            if r < rec_rail.shape[0]:
                lumped_rail_motion(q, qd, rec_rail[r])
                written += 1
        psi = 0.0 if step == 0 else 0.5
        phi = psi
        for i in range(q.shape[0]):
            a_n = acc[i]
            a_p = acc_prev[i]
            q[i] += qd[i] * dt + ((0.5 + psi) * a_n - psi * a_p) * h2
            qd[i] += ((1.0 + phi) * a_n - phi * a_p) * dt
            acc_prev[i] = a_n
    return written


assert RAIL_LOAD_SIZE == COMPONENTS
