"""Wheel-rail contact geometry characteristics, as a contact pre-processor reports them.

Against the wheelset's lateral shift y (to the left, +Y): rolling radius difference
Delta r = r_L - r_R, contact angles and the Delta tan(gamma) function (ISO 18318 / EN 15302), the
contact-angle parameter epsilon = b (tan gamma_L - tan gamma_R) / (2 y) and the roll-angle
parameter sigma = b phi / y (Garg & Dukkipati, Dynamics of Railway Vehicle Systems, 1984, ch. 3;
b half the distance between the contact points of the centred wheelset), contact-point jumps,
two-point contact; and the equivalent conicity against amplitude by harmonic linearisation of
Delta r (the EN 15302 "harmonic" definition: the first Fourier coefficient of Delta r over a
sinusoidal wheelset motion, lambda_e(A) = (1 / (2 pi A)) * integral Delta r(A sin t) sin t dt,
which returns the cone slope exactly for a cone).

Two kinematic conditions are offered. ``roll="free"`` is the usual table: the wheelset's vertical
position and roll are found so that both wheels just touch (gap 0 on both sides, rigid contact);
``roll="zero"`` holds the roll at zero and lowers the wheelset until the first wheel touches,
which isolates the profile shape from the roll (a cone then gives Delta r = 2 lambda y exactly).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vtenv.physics.contact import layout as L
from vtenv.physics.contact.pair import LEFT, RIGHT, WheelRailPair

#: Contact-point jumps: the wheel contact point moving more than this between neighbouring
#: lateral positions of the table (m) is reported as a jump.
JUMP_THRESHOLD = 2.0e-3

# Newton step limits of the rigid-contact solve (m, rad): a tenth of a millimetre of wheelset
# drop, or 0.2 mrad of roll, moves a contact point on a 70 deg flange by well under a millimetre.
_MAX_STEP_VERTICAL = 1.0e-4
_MAX_STEP_ROLL = 2.0e-4


def _touching(patches: np.ndarray) -> tuple[int, float]:
    """Index of the patch with the smallest gap and that gap."""
    k = int(np.argmin(patches[:, L.GAP]))
    return k, float(patches[k, L.GAP])


@dataclass(frozen=True)
class ContactState:
    """Rigid kinematic contact of a wheelset at one lateral shift."""

    lateral: float  # m
    vertical: float  # m, wheelset centre displacement that makes the contact rigid
    roll: float  # rad
    left: np.ndarray  # (MAX_PATCHES, GEOMETRY_SIZE)
    right: np.ndarray

    def primary(self, side: float) -> np.ndarray:
        """The touching patch (the one with the smallest gap) of a side."""
        patches = self.left if side == LEFT else self.right
        return patches[_touching(patches)[0]]

    def two_point(self, side: float, tolerance: float = 1.0e-6) -> bool:
        """True when a tread and a flange patch of the side are both within ``tolerance`` of
        touching (m): two-point contact in the usual (tread + flange) sense; two tread minima
        touching together is the moment of a contact-point jump, not two-point contact."""
        patches = self.left if side == LEFT else self.right
        touching = (patches[:, L.IN_SEARCH] > 0.5) & (patches[:, L.GAP] < tolerance)
        on_flange = patches[:, L.FLANGE_ZONE] > 0.5
        return bool(np.any(touching & on_flange) and np.any(touching & ~on_flange))


def rigid_contact(
    pair: WheelRailPair,
    lateral: float,
    roll: str = "free",
    yaw: float = 0.0,
    tolerance: float = 1.0e-10,
    max_iterations: int = 200,
    initial: tuple[float, float] = (0.0, 0.0),
) -> ContactState:
    """Vertical position (and roll, if free) at which the wheelset touches the rails rigidly.

    Newton's method on (gap_L, gap_R) = 0 with the Jacobian [[1, y_L], [1, y_R]] (a roll lifts
    each wheel by the lateral arm of its contact point); the gaps are continuous but kinked at
    contact-point jumps, and very steep on the flange, so every step is limited (to
    ``_MAX_STEP_VERTICAL`` and ``_MAX_STEP_ROLL``); ``initial`` (vertical, roll) lets a sweep
    continue from its neighbouring solution.
    """
    if roll not in ("free", "zero"):
        raise ValueError(f"roll = {roll!r}: expected 'free' or 'zero'")
    vertical, phi = initial
    if roll == "zero":
        phi = 0.0
    for _ in range(max_iterations):
        left = pair.patches(LEFT, lateral, vertical, phi, yaw)
        right = pair.patches(RIGHT, lateral, vertical, phi, yaw)
        kl, gl = _touching(left)
        kr, gr = _touching(right)
        if roll == "zero":
            step_vertical = -min(gl, gr)
            step_vertical = min(max(step_vertical, -_MAX_STEP_VERTICAL), _MAX_STEP_VERTICAL)
            vertical += step_vertical
            if abs(step_vertical) < tolerance:
                break
            continue
        arm_left = left[kl, L.OFFSET_Y]
        arm_right = right[kr, L.OFFSET_Y]
        determinant = arm_left - arm_right
        d_roll = (gr - gl) / determinant
        d_vertical = -gl - arm_left * d_roll
        scale = min(
            1.0,
            _MAX_STEP_VERTICAL / max(abs(d_vertical), 1e-300),
            _MAX_STEP_ROLL / max(abs(d_roll), 1e-300),
        )
        vertical += scale * d_vertical
        phi += scale * d_roll
        if abs(gl) < tolerance and abs(gr) < tolerance:
            break
    else:
        raise RuntimeError(
            f"rigid contact at lateral shift {lateral * 1e3:.3f} mm did not converge in "
            f"{max_iterations} iterations (gaps {gl:.3e} m, {gr:.3e} m)"
        )
    left = pair.patches(LEFT, lateral, vertical, phi, yaw)
    right = pair.patches(RIGHT, lateral, vertical, phi, yaw)
    return ContactState(lateral, vertical, phi, left, right)


@dataclass(frozen=True)
class GeometryTable:
    """Contact geometry against lateral shift; arrays in SI units (m, rad)."""

    lateral: np.ndarray
    rolling_radius_left: np.ndarray
    rolling_radius_right: np.ndarray
    contact_angle_left: np.ndarray  # track frame (side-local: positive towards the track centre)
    contact_angle_right: np.ndarray
    wheel_contact_lateral_left: np.ndarray  # on the wheel profile
    wheel_contact_lateral_right: np.ndarray
    rail_contact_lateral_left: np.ndarray  # on the rail profile
    rail_contact_lateral_right: np.ndarray
    vertical: np.ndarray
    roll: np.ndarray
    two_point_left: np.ndarray  # bool
    two_point_right: np.ndarray
    half_contact_distance: float  # b, m: half the distance between contact points, centred

    @property
    def rolling_radius_difference(self) -> np.ndarray:
        return self.rolling_radius_left - self.rolling_radius_right

    @property
    def tan_contact_angle_difference(self) -> np.ndarray:
        return np.tan(self.contact_angle_left) - np.tan(self.contact_angle_right)

    def _per_lateral(self, values: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            out = values / self.lateral
        return np.where(np.abs(self.lateral) > 1e-9, out, np.nan)

    @property
    def contact_angle_parameter(self) -> np.ndarray:
        """epsilon = b (tan gamma_L - tan gamma_R) / (2 y); NaN at y = 0."""
        b = self.half_contact_distance
        return self._per_lateral(0.5 * b * self.tan_contact_angle_difference)

    @property
    def roll_angle_parameter(self) -> np.ndarray:
        """sigma = b phi / y; NaN at y = 0."""
        return self._per_lateral(self.half_contact_distance * self.roll)

    def jumps(self, threshold: float = JUMP_THRESHOLD) -> list[tuple[str, float, float]]:
        """Contact-point jumps: (side, lateral shift where it happens, jump on the wheel), m."""
        found = []
        for side, points in (
            ("left", self.wheel_contact_lateral_left),
            ("right", self.wheel_contact_lateral_right),
        ):
            steps = np.diff(points)
            for i in np.nonzero(np.abs(steps) > threshold)[0]:
                found.append((side, 0.5 * (self.lateral[i] + self.lateral[i + 1]), steps[i]))
        return found


def geometry_table(pair: WheelRailPair, lateral: np.ndarray, roll: str = "free") -> GeometryTable:
    """Tabulate the rigid contact geometry at the given lateral shifts (m)."""
    lateral = np.asarray(lateral, dtype=float)
    if lateral.ndim != 1 or lateral.size < 2 or not np.all(np.isfinite(lateral)):
        raise ValueError(f"lateral: expected a 1-D array of finite shifts in m, got {lateral!r}")
    n = lateral.size
    columns = {name: np.zeros(n) for name in (
        "rrl", "rrr", "cal", "car", "wll", "wlr", "rll", "rlr", "vertical", "roll")}  # fmt: skip
    two_left = np.zeros(n, dtype=bool)
    two_right = np.zeros(n, dtype=bool)
    # Continuation: sweep outwards from the shift nearest zero, each solve starting from its
    # neighbour's solution, so that the flange region is reached gradually.
    order = np.argsort(np.abs(lateral), kind="stable")
    solved: dict[int, ContactState] = {}
    for i in order:
        y = float(lateral[i])
        neighbours = [j for j in solved if np.sign(lateral[j]) in (np.sign(y), 0.0)]
        guess = (0.0, 0.0)
        if neighbours:
            j = min(neighbours, key=lambda j: abs(lateral[j] - y))
            guess = (solved[j].vertical, solved[j].roll)
        solved[i] = rigid_contact(pair, y, roll, initial=guess)
    for i in range(n):
        state = solved[i]
        pl = state.primary(LEFT)
        pr = state.primary(RIGHT)
        columns["rrl"][i] = pl[L.ROLLING_RADIUS]
        columns["rrr"][i] = pr[L.ROLLING_RADIUS]
        columns["cal"][i] = pl[L.CONTACT_ANGLE]
        columns["car"][i] = pr[L.CONTACT_ANGLE]
        columns["wll"][i] = pl[L.WHEEL_LATERAL]
        columns["wlr"][i] = pr[L.WHEEL_LATERAL]
        columns["rll"][i] = pl[L.RAIL_LATERAL]
        columns["rlr"][i] = pr[L.RAIL_LATERAL]
        columns["vertical"][i] = state.vertical
        columns["roll"][i] = state.roll
        two_left[i] = state.two_point(LEFT)
        two_right[i] = state.two_point(RIGHT)
    centred = rigid_contact(pair, 0.0, roll)
    half_distance = 0.5 * (centred.primary(LEFT)[L.OFFSET_Y] - centred.primary(RIGHT)[L.OFFSET_Y])
    return GeometryTable(
        lateral=lateral,
        rolling_radius_left=columns["rrl"],
        rolling_radius_right=columns["rrr"],
        contact_angle_left=columns["cal"],
        contact_angle_right=columns["car"],
        wheel_contact_lateral_left=columns["wll"],
        wheel_contact_lateral_right=columns["wlr"],
        rail_contact_lateral_left=columns["rll"],
        rail_contact_lateral_right=columns["rlr"],
        vertical=columns["vertical"],
        roll=columns["roll"],
        two_point_left=two_left,
        two_point_right=two_right,
        half_contact_distance=float(half_distance),
    )


def equivalent_conicity(
    table: GeometryTable, amplitudes: np.ndarray, samples: int = 720
) -> np.ndarray:
    """Equivalent conicity against amplitude (m) by harmonic linearisation of Delta r(y).

    lambda_e(A) = (1 / (2 pi A)) * integral_0^{2 pi} Delta r(A sin t) sin t dt, with Delta r
    interpolated linearly in the table (which must cover +-A) and the integral by the
    trapezoidal rule over ``samples`` points (exact for a trigonometric polynomial).
    """
    amplitudes = np.asarray(amplitudes, dtype=float)
    lo, hi = table.lateral.min(), table.lateral.max()
    if np.any(amplitudes <= 0) or np.any(amplitudes > min(-lo, hi) + 1e-12):
        raise ValueError(
            f"amplitudes: expected values in (0, {min(-lo, hi) * 1e3:.3f}] mm (the table's "
            f"range), got {amplitudes * 1e3} mm"
        )
    order = np.argsort(table.lateral)
    y = table.lateral[order]
    delta_r = table.rolling_radius_difference[order]
    t = np.linspace(0.0, 2.0 * math.pi, samples, endpoint=False)
    sin_t = np.sin(t)
    out = np.empty(amplitudes.size)
    for i, amplitude in enumerate(amplitudes):
        values = np.interp(amplitude * sin_t, y, delta_r)
        out[i] = np.mean(values * sin_t) / amplitude  # (1/(2 pi A)) * 2 pi * mean
    return out
