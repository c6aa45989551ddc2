"""Linear stability of a car on tangent perfect track: eigenvalues of the linearised equations.

The classical companion of the nonlinear critical speed (:mod:`vtenv.analysis.critical_speed`),
as NUCARS, SIMPACK and VAMPIRE offer it: the equations of motion, y' = f(y) with y = (q, qd,
yaw-damper strokes) (:func:`~vtenv.physics.simulator.first_order_rhs`, the integrator's own
``vehicle_forces`` with steady Kalker creep on the rigid track), are linearised about the car's
running equilibrium (static equilibrium, centred, rolling at the speed) by central differences,
A = df/dy, and A's eigenvalues lambda = sigma +- i omega give each mode's frequency omega / 2 pi
and damping ratio zeta = -sigma / |lambda|. The hunting modes are the lateral ones (most of
their displacement in the wheelsets' and frames' lateral displacement and yaw); the **linear
critical speed** is where the least-damped of them reaches zeta = 0, found on a speed grid and
refined by bisection.

What linearisation cannot say: the nonlinear critical speed (a limit cycle that a finite
disturbance reaches) may lie below the linear one (a subcritical Hopf bifurcation, the usual case
with flange contact), and the contact geometry is taken at the centred wheelset, where S1002 on
UIC60 has a contact-point jump within tenths of a millimetre: the linear result is the
small-amplitude (high-conicity) limit, the nonlinear one the 1-3 mm regime. Coulomb friction
(body_support) and creep relaxation are not smooth / not in the first-order state and are refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vtenv.physics.vehicle import layout as V

#: Central-difference steps: positions (m, rad) and the damper strokes; velocities.
STEP_POSITION = 1.0e-7
STEP_VELOCITY = 1.0e-6
#: A mode is lateral when at least this share of its displacement (sum of squares over all
#: coordinates but the wheelsets' spin) is the wheelsets' and frames' lateral displacement and yaw.
LATERAL_SHARE = 0.5
#: Modes between these frequencies (Hz) are considered (rigid-body drift and Hertz bounce out).
FREQUENCY_BAND_HZ = (0.2, 25.0)


@dataclass(frozen=True)
class Mode:
    """One eigenvalue pair: frequency (Hz), damping ratio, lateral share (0-1)."""

    frequency_hz: float
    damping_ratio: float
    lateral_share: float


@dataclass
class SpeedPoint:
    """The least-damped lateral mode at one speed (and every lateral mode found)."""

    speed_kmh: float
    least_damped: Mode | None
    modes: list[Mode] = field(default_factory=list)


def _lateral_coordinates() -> np.ndarray:
    index = [V.dof(b, c) for b in (*V.FRAMES, *V.WHEELSETS) for c in (V.LATERAL, V.YAW)]
    return np.array(index)


def _spin_coordinates() -> np.ndarray:
    return np.array([V.dof(w, V.PITCH) for w in V.WHEELSETS])


def jacobian(rhs, y0: np.ndarray) -> np.ndarray:
    """A = df/dy at y0 by central differences (STEP_POSITION / STEP_VELOCITY per component)."""
    n = V.N_DOF
    steps = np.full(y0.size, STEP_POSITION)
    steps[n : 2 * n] = STEP_VELOCITY
    a = np.empty((y0.size, y0.size))
    for j in range(y0.size):
        up = y0.copy()
        down = y0.copy()
        up[j] += steps[j]
        down[j] -= steps[j]
        a[:, j] = (rhs(0.0, up) - rhs(0.0, down)) / (2.0 * steps[j])
    return a


def lateral_modes(a: np.ndarray) -> list[Mode]:
    """The lateral modes of A (module docstring), least damped first."""
    values, vectors = np.linalg.eig(a)
    n = V.N_DOF
    lateral = _lateral_coordinates()
    keep = np.ones(n, dtype=bool)
    keep[_spin_coordinates()] = False
    modes = []
    for k, lam in enumerate(values):
        if lam.imag <= 0.0:  # one of each conjugate pair; real eigenvalues are not oscillations
            continue
        f = lam.imag / (2.0 * math.pi)
        if not FREQUENCY_BAND_HZ[0] <= f <= FREQUENCY_BAND_HZ[1]:
            continue
        shape = np.abs(vectors[:n, k]) ** 2
        total = float(shape[keep].sum())
        share = float(shape[lateral].sum()) / total if total > 0.0 else 0.0
        if share < LATERAL_SHARE:
            continue
        modes.append(Mode(f, float(-lam.real / abs(lam)), share))
    return sorted(modes, key=lambda m: m.damping_ratio)


def steady_creep_simulation(vehicle, speed_kmh: float, *, contact=None, pair=None,
                            yaw_dampers: bool = True):  # fmt: skip
    """A Simulation of ``vehicle`` (a PassengerCar) at ``speed_kmh`` on tangent perfect rigid
    track with steady creep (``contact`` without relaxation): what the linearisation needs
    (:func:`~vtenv.physics.simulator.first_order_rhs`)."""
    import dataclasses

    from vtenv.physics.contact.model import ContactModel
    from vtenv.physics.simulator import Simulation

    if contact is None:
        contact = ContactModel(relaxation=False)
    elif contact.relaxation:
        contact = dataclasses.replace(contact, relaxation=False)
    return Simulation(vehicle, speed_kmh / 3.6, contact=contact, pair=pair,
                      passive_yaw_dampers=yaw_dampers)  # fmt: skip


def speed_point(vehicle, speed_kmh: float, *, contact=None, pair=None,
                yaw_dampers: bool = True) -> SpeedPoint:  # fmt: skip
    """The lateral modes of ``vehicle`` (a PassengerCar) at ``speed_kmh`` on tangent perfect
    rigid track with steady creep."""
    from vtenv.physics.simulator import first_order_rhs

    sim = steady_creep_simulation(vehicle, speed_kmh, contact=contact, pair=pair,
                                  yaw_dampers=yaw_dampers)  # fmt: skip
    rhs, y0 = first_order_rhs(sim, "linear stability")
    modes = lateral_modes(jacobian(rhs, y0))
    return SpeedPoint(float(speed_kmh), modes[0] if modes else None, modes)


@dataclass
class LinearCriticalSpeed:
    """The scan (one SpeedPoint per speed) and the linear critical speed (None: stable over the
    scan; the lowest speed when unstable there already)."""

    points: list[SpeedPoint]
    critical_kmh: float | None
    frequency_hz: float | None
    unstable_at_start: bool


def linear_critical_speed(
    vehicle,
    speeds_kmh,
    *,
    contact=None,
    tolerance_kmh: float = 1.0,
    yaw_dampers: bool = True,
    on_point=None,
) -> LinearCriticalSpeed:
    """Least-damped lateral mode over ``speeds_kmh`` (ascending) and the speed where its damping
    first reaches zero, refined by bisection to ``tolerance_kmh``."""
    from vtenv.physics.simulator import Simulation

    speeds = [float(v) for v in speeds_kmh]
    if len(speeds) < 2 or any(b <= a for a, b in zip(speeds, speeds[1:], strict=False)):
        raise ValueError(f"speeds_kmh = {speeds!r}: expected at least two, ascending")
    if not (math.isfinite(tolerance_kmh) and tolerance_kmh > 0.0):
        raise ValueError(f"tolerance_kmh = {tolerance_kmh!r}: expected a number > 0")
    pair = Simulation(vehicle, speeds[0] / 3.6, contact=contact).pair  # mounted once

    def zeta(point: SpeedPoint) -> float:
        return math.inf if point.least_damped is None else point.least_damped.damping_ratio

    points = []
    for v in speeds:
        point = speed_point(vehicle, v, contact=contact, pair=pair, yaw_dampers=yaw_dampers)
        points.append(point)
        if on_point is not None:
            on_point(point)
    if zeta(points[0]) <= 0.0:
        first = points[0].least_damped
        return LinearCriticalSpeed(points, speeds[0], first.frequency_hz, True)
    for low, high in zip(points, points[1:], strict=False):
        if zeta(high) <= 0.0:
            a, b = low, high
            while b.speed_kmh - a.speed_kmh > tolerance_kmh:
                middle = speed_point(vehicle, 0.5 * (a.speed_kmh + b.speed_kmh), contact=contact,
                                     pair=pair, yaw_dampers=yaw_dampers)  # fmt: skip
                if on_point is not None:
                    on_point(middle)
                if zeta(middle) <= 0.0:
                    b = middle
                else:
                    a = middle
            # linear interpolation of zeta inside the final bracket
            za, zb = zeta(a), zeta(b)
            v = a.speed_kmh + (b.speed_kmh - a.speed_kmh) * za / (za - zb)
            return LinearCriticalSpeed(points, float(v), b.least_damped.frequency_hz, False)
    return LinearCriticalSpeed(points, None, None, False)


def to_dict(result: LinearCriticalSpeed) -> dict:
    """JSON form: the linear critical speed and, per speed, the least-damped lateral mode."""
    return {
        "method": "eigenvalues of the equations linearised about the running equilibrium "
        "(vtenv.analysis.linear_stability; rigid track, steady creep)",
        "linear_critical_speed_kmh": result.critical_kmh,
        "frequency_hz": result.frequency_hz,
        "unstable_at_lowest_speed": result.unstable_at_start,
        "points": [
            {"speed_kmh": p.speed_kmh,
             "damping_ratio": None if p.least_damped is None else p.least_damped.damping_ratio,
             "frequency_hz": None if p.least_damped is None else p.least_damped.frequency_hz,
             "lateral_share": None if p.least_damped is None else p.least_damped.lateral_share}
            for p in sorted(result.points, key=lambda p: p.speed_kmh)
        ],
    }  # fmt: skip


def damping_png(result: LinearCriticalSpeed, title: str, nonlinear_kmh: float | None = None):
    """PNG bytes: the least-damped lateral mode's damping ratio and frequency against speed."""
    from vtenv import plotting

    points = sorted((p for p in result.points if p.least_damped is not None),
                    key=lambda p: p.speed_kmh)  # fmt: skip
    v = [p.speed_kmh for p in points]
    with plotting.figure(2, 1, width=7.0, height=5.6, sharex=True, title=title) as (fig, axes):
        axes[0].plot(v, [p.least_damped.damping_ratio for p in points], "o-", ms=3)
        axes[0].axhline(0.0, color="k", lw=0.8)
        axes[0].set_ylabel("damping ratio, least-damped\nlateral mode")
        axes[1].plot(v, [p.least_damped.frequency_hz for p in points], "o-", ms=3)
        axes[1].set_ylabel("its frequency (Hz)")
        axes[1].set_xlabel("speed (km/h)")
        for ax in axes:
            if result.critical_kmh is not None:
                ax.axvline(result.critical_kmh, color="tab:red", ls="--", lw=1.0,
                           label=f"linear {result.critical_kmh:.0f} km/h")  # fmt: skip
            if nonlinear_kmh is not None:
                ax.axvline(nonlinear_kmh, color="tab:purple", ls=":", lw=1.2,
                           label=f"nonlinear {nonlinear_kmh:.0f} km/h")  # fmt: skip
        axes[0].legend(loc="upper right")
        return plotting.png_bytes(fig)
