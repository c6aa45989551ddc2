"""The observation: what sensors a real bogie could carry, scaled by documented nominal ranges.

Each channel is measured in SI from the simulator's state, divided by its nominal range and
clipped to ``[-OBS_BOUND, OBS_BOUND]`` (so 1.0 is a large but ordinary value and the bound is
reached only in extreme states; clipping is counted in ``info["obs_clipped"]``).

| index | name | unit | nominal | measured as |
|---|---|---|---|---|
| 0, 1 | frame1/2_lateral_acc | m/s^2 | 10 | bogie frame lateral acceleration at its centre |
| 2, 3 | frame1/2_yaw_rate | rad/s | 0.2 | bogie frame yaw rate, a gyro: relative rate + V kappa |
| 4 | carbody_lateral_acc_front | m/s^2 | 2 | car body above bogie 1: acc_y + l_c acc_yaw |
| 5 | carbody_lateral_acc_rear | m/s^2 | 2 | car body above bogie 2: acc_y - l_c acc_yaw |
| 6-9 | damper_stroke_1L .. _2R | m | 0.01 | yaw-damper stroke (frame minus car body, along x) |
| 10-13 | damper_stroke_rate_1L .. _2R | m/s | 0.1 | its rate |
| 14 | speed | m/s | 100 | forward speed (odometry) |

The strokes use the kinematics of the suspension kernel (``vehicle/model.py``, ``_motion_x``):
at a damper point (x_d, y_d, z_d) a body's longitudinal displacement is
``-(psi - kappa (x_d - x_body)) y_d + beta (z_d - z_body)`` (yaw psi, pitch beta, curvature kappa
at the damper), and the stroke is frame minus car body, the deformation whose positive sign is
the damper's tension. Accelerations are relative to the track-following frame, as ``sim.acc``:
on tangent track these are what an accelerometer reads; on a curve its quasi-static centripetal
and cant part is not included.

With ``full_state=True`` the observation is instead the 35 coordinates from the static
equilibrium (``q.<body>.<coordinate>``), their 35 rates (``qd.<...>``) and the 4 actuator forces
(``force.<1L..2R>``), with the nominal ranges of :data:`FULL_STATE_NOMINAL` (0.01 m / rad, the
wheelset spin angle 1 rad; 0.5 m/s lateral, 0.2 m/s or rad/s otherwise, the spin rate 1 rad/s;
the force limit).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vtenv.physics.vehicle import layout as V
from vtenv.physics.vehicle import model as M

#: Bound of every observation entry after scaling by its nominal range.
OBS_BOUND = 10.0

# state indices read by SensorModel.measure (computed once, not per step)
_FRAME_1_LATERAL = V.dof(V.FRAME_1, V.LATERAL)
_FRAME_2_LATERAL = V.dof(V.FRAME_2, V.LATERAL)
_FRAME_YAWS = np.array([V.dof(V.FRAME_1, V.YAW), V.dof(V.FRAME_2, V.YAW)])
_CARBODY_LATERAL = V.dof(V.CARBODY, V.LATERAL)
_CARBODY_YAW = V.dof(V.CARBODY, V.YAW)


@dataclass(frozen=True)
class Channel:
    """One observation entry: name, SI unit, nominal range (the scale), what it measures."""

    name: str
    unit: str
    nominal: float
    description: str


def _sensor_channels() -> tuple[Channel, ...]:
    ch = [
        Channel("frame1_lateral_acc", "m/s^2", 10.0, "bogie frame 1 lateral acceleration"),
        Channel("frame2_lateral_acc", "m/s^2", 10.0, "bogie frame 2 lateral acceleration"),
        Channel("frame1_yaw_rate", "rad/s", 0.2, "bogie frame 1 yaw rate (gyro)"),
        Channel("frame2_yaw_rate", "rad/s", 0.2, "bogie frame 2 yaw rate (gyro)"),
        Channel("carbody_lateral_acc_front", "m/s^2", 2.0, "car body lateral acc. above bogie 1"),
        Channel("carbody_lateral_acc_rear", "m/s^2", 2.0, "car body lateral acc. above bogie 2"),
    ]
    for name in V.YAW_DAMPER_NAMES:
        ch.append(Channel(f"damper_stroke_{name}", "m", 0.01, f"yaw damper {name} stroke"))
    for name in V.YAW_DAMPER_NAMES:
        ch.append(Channel(f"damper_stroke_rate_{name}", "m/s", 0.1,
                          f"yaw damper {name} stroke rate"))  # fmt: skip
    ch.append(Channel("speed", "m/s", 100.0, "forward speed"))
    return tuple(ch)


SENSOR_CHANNELS = _sensor_channels()

#: Nominal ranges of the full state, per coordinate: (q, qd).
FULL_STATE_NOMINAL = {
    V.LATERAL: (0.01, 0.5),
    V.VERTICAL: (0.01, 0.2),
    V.ROLL: (0.01, 0.2),
    V.PITCH: (0.01, 0.2),
    V.YAW: (0.01, 0.2),
}
WHEELSET_SPIN_NOMINAL = (1.0, 1.0)


def _full_state_channels(force_limit: float) -> tuple[Channel, ...]:
    ch = []
    for kind, col, unit_t, unit_r in (("q", 0, "m", "rad"), ("qd", 1, "m/s", "rad/s")):
        for index in range(V.N_DOF):
            body, coordinate = divmod(index, V.COORDS_PER_BODY)
            spin = body >= V.WHEELSET_1 and coordinate == V.PITCH
            nominal = WHEELSET_SPIN_NOMINAL[col] if spin else FULL_STATE_NOMINAL[coordinate][col]
            unit = unit_t if coordinate <= V.VERTICAL else unit_r
            what = "from the static equilibrium" if kind == "q" else "rate"
            ch.append(Channel(f"{kind}.{V.dof_name(index)}", unit, nominal,
                              f"{V.dof_name(index)} {what}"))  # fmt: skip
    for name in V.YAW_DAMPER_NAMES:
        ch.append(Channel(f"force.{name}", "N", force_limit, f"actuator {name} force"))
    return tuple(ch)


class SensorModel:
    """Measures the channels from a :class:`~vtenv.physics.simulator.Simulation` (SI values).

    The stroke map is built once from the element table's Maxwell (yaw damper) rows: stroke =
    G q + kappa terms, stroke rate = G qd + V dkappa/ds terms.
    """

    def __init__(self, sim, full_state: bool, force_limit: float):
        self.full_state = bool(full_state)
        self.channels = _full_state_channels(force_limit) if full_state else SENSOR_CHANNELS
        self.names = tuple(c.name for c in self.channels)
        self.index = {name: i for i, name in enumerate(self.names)}
        self.nominal = np.array([c.nominal for c in self.channels], dtype=float)
        bodies = sim.tables.bodies
        self.body_x = bodies[:, M.BODY_X].copy()
        self.half_bogie_distance = float(bodies[V.FRAME_1, M.BODY_X])
        self.equilibrium = np.zeros(V.N_DOF)
        for body in range(V.N_BODIES):
            self.equilibrium[V.dof(body, V.VERTICAL)] = sim.tables.static_vertical
        rows = [r for r in sim.tables.elements if int(r[M.ELEM_KIND]) == M.KIND_MAXWELL_X]
        rows.sort(key=lambda r: int(r[M.ELEM_INDEX]))
        if len(rows) != V.N_YAW_DAMPERS:
            raise ValueError(f"expected {V.N_YAW_DAMPERS} yaw-damper rows, got {len(rows)}")
        self.stroke_map = np.zeros((V.N_YAW_DAMPERS, V.N_DOF))
        self.damper_x = np.zeros(V.N_YAW_DAMPERS)
        self.damper_y = np.zeros(V.N_YAW_DAMPERS)
        self.curve_arm = np.zeros(V.N_YAW_DAMPERS)  # y_d (dx_b - dx_a): times kappa
        for j, row in enumerate(rows):
            a, b = int(row[M.ELEM_BODY_A]), int(row[M.ELEM_BODY_B])
            px, py, pz = row[M.ELEM_X], row[M.ELEM_Y], row[M.ELEM_Z]
            self.damper_x[j], self.damper_y[j] = px, py
            for body, sign in ((b, 1.0), (a, -1.0)):
                dz = pz - bodies[body, M.BODY_HEIGHT]
                self.stroke_map[j, V.dof(body, V.YAW)] += -sign * py
                self.stroke_map[j, V.dof(body, V.PITCH)] += sign * dz
            self.curve_arm[j] = py * ((px - bodies[b, M.BODY_X]) - (px - bodies[a, M.BODY_X]))
        #: half the lateral distance between the two yaw dampers of a bogie (m)
        self.damper_semi_spacing = float(abs(self.damper_y[0]))
        design = sim.design
        self._curved = bool(np.any(design.curvature != 0.0))
        self._design = design
        self._frames = np.array([V.FRAME_1, V.FRAME_2])

    def _curvature(self, s):
        d = self._design
        return np.interp(s, d.s, d.curvature), np.interp(s, d.s, d.dcurvature)

    def strokes(self, sim) -> tuple[np.ndarray, np.ndarray]:
        """(stroke, stroke rate) of the four yaw dampers, m and m/s, in layout order."""
        stroke = self.stroke_map @ sim.q
        rate = self.stroke_map @ sim.qd
        if self._curved:
            kappa, dkappa = self._curvature(sim.position + self.damper_x)
            stroke += kappa * self.curve_arm
            rate += sim.speed * dkappa * self.curve_arm
        return stroke, rate

    def measure(self, sim, actuator_force: np.ndarray) -> np.ndarray:
        """All channels in SI units (float64)."""
        if self.full_state:
            return np.concatenate([sim.q - self.equilibrium, sim.qd, actuator_force])
        out = np.empty(len(self.channels))
        acc, qd = sim.acc, sim.qd
        out[0] = acc[_FRAME_1_LATERAL]
        out[1] = acc[_FRAME_2_LATERAL]
        yaw_rate = qd[_FRAME_YAWS]
        if self._curved:
            kappa, _ = self._curvature(sim.position + self.body_x[self._frames])
            yaw_rate = yaw_rate + sim.speed * kappa
        out[2:4] = yaw_rate
        ay = acc[_CARBODY_LATERAL]
        ayaw = acc[_CARBODY_YAW]
        lc = self.half_bogie_distance
        out[4] = ay + lc * ayaw
        out[5] = ay - lc * ayaw
        stroke, rate = self.strokes(sim)
        out[6:10] = stroke
        out[10:14] = rate
        out[14] = sim.speed
        return out


def markdown_table(channels=SENSOR_CHANNELS) -> str:
    """The observation table as markdown (for the README)."""
    lines = ["| index | name | unit | nominal | meaning |", "|---|---|---|---|---|"]
    for i, c in enumerate(channels):
        lines.append(f"| {i} | {c.name} | {c.unit} | {c.nominal:g} | {c.description} |")
    return "\n".join(lines)
