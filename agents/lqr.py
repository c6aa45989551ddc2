"""LQR yaw-moment controller designed on the linearised model, with a Kalman observer.

The model-based classical baseline of issue 17, beside skyhook (:mod:`agents.baselines`):

1. **Plant.** The car's equations y' = f(y, F), y = (q, qd, yaw-damper strokes), with the
   integrator's own kernels on tangent perfect rigid track with steady creep
   (:func:`vtenv.physics.simulator.first_order_rhs`), linearised about the running equilibrium
   (static equilibrium, centred, rolling at the speed) by central differences: A = df/dy
   (:func:`vtenv.analysis.linear_stability.jacobian`, the matrix whose eigenvalues give
   ``vtenv critical-speed --linear``) and B = df/dF, F the four active yaw-damper forces (they
   enter f linearly). On tangent track the symmetric car's lateral motion (lateral, roll and yaw
   of the seven bodies, their rates, the four damper strokes: 46 states) decouples from the
   vertical one to first order; the design uses that lateral block. The coupling it leaves out
   (3e-5 of the block's largest entry at 400 km/h) is the frames' pitch in the sum of a bogie's
   two damper strokes; the block's oscillations are the full linearisation's to 1e-13.
2. **Actuator.** Two inputs, one antisymmetric force pair per bogie (+F_b on the left damper,
   -F_b on the right one: the yaw moment 2 d F_b, the only part of the forces that yaws a
   frame), each through the env's first-order lag, tau = 1 / (2 pi actuator_bandwidth_hz),
   as two more states (48). The slew-rate limit and the +-force_limit_n saturation are not in
   the linear model (the command is clipped, and the observer is told the clipped command).
3. **Sampling.** Zero-order hold at the control rate (the env holds each action for one
   control step): Ad, Bd = expm([[A, B], [0, 0]] dt).
4. **LQR.** u_k = -G x_k minimising sum x' Q x + u' R u (discrete Riccati equation), with
   z' z = x' Q x / dt, z = (the wheelsets' lateral displacements and yaw angles / 3 mm (rad
   scaled alike), the frames' lateral velocity / 0.1 m/s and yaw rate / 0.05 rad/s) and
   R = rho dt / force_limit_n^2 (rho = :data:`CONTROL_WEIGHT`).
5. **Observer.** Only what the env's sensors give (``vtenv/env/sensors.py``): the frames'
   lateral accelerations and yaw rates, the car body's lateral accelerations above the bogies,
   and per bogie the difference of the right and left damper strokes and of their rates (the
   relative yaw 2 d theta: the strokes' pitch terms cancel in it, so the vertical motion the
   lateral model leaves out does not enter). The measurement matrix C comes from the same
   linearisation (accelerations are rows of A). A steady-state Kalman filter (discrete Riccati
   equation; process noise on the wheelsets' lateral and yaw accelerations, the track
   irregularity's way in; sensor noise :data:`SENSOR_NOISE`, plus the env's own
   ``observation_noise``) estimates the state: x- = Ad x + Bd u, x = x- + K (y - C x-).

The design is made for the episode's speed, read from the ``speed`` channel on the first step
of an episode (on a 5 km/h grid, cached), with the env's mode (hybrid: passive dampers in
the plant), actuator bandwidth, control rate and force limit. The vehicle, wheel-rail pair and
contact model are the env's; the linearisation is always on rigid track (the flexible and lumped
tracks have no smooth first-order form), which is what the env's rigid track runs and an
approximation on the others. ``observation_delay_steps`` is not in the model.

Measured (``vtenv evaluate --baseline lqr``, README): at 400 km/h on the rigid track it never
hunts or stops where passive stops on every seed, with the lowest frame acceleration of the
classical controllers but more wheel lateral force than skyhook and an actuator force r.m.s. of
~10 kN (of 15 kN). The reason is the design point: centred, the worn-wheel pair's conicity is
its small-amplitude 0.38, the linear hunting mode grows at 9 1/s (damping ratio -0.135 at
10.6 Hz), and even the cheapest stabilising feedback (rho large: the gain tends to the
minimum-energy one, which mirrors the unstable poles) needs strong forces; at the 1-3 mm of
running the conicity is 0.19-0.23 and skyhook's weaker damping suffices. rho = 1, 10, 100 gave
12.1, 11.8, 11.7 kN force r.m.s. (2 seeds, 3 s, an earlier observer tuning).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from agents.baselines import _Controller
from vtenv.physics.vehicle import layout as V

#: LQR control weight rho: R = rho dt / force_limit_n^2 against the state weights (module doc).
CONTROL_WEIGHT = 10.0
#: State weights: the wheelsets' lateral displacement (m) and yaw (rad) scale, the frames'
#: lateral velocity (m/s) and yaw rate (rad/s) scale.
WHEELSET_SCALE = 3.0e-3
FRAME_LATERAL_VELOCITY_SCALE = 0.1
FRAME_YAW_RATE_SCALE = 0.05
#: Kalman process noise: std of the wheelsets' lateral (m/s^2) and yaw (rad/s^2) accelerations
#: the irregularity drives, as white noise over a control step.
PROCESS_NOISE_LATERAL = 5.0
PROCESS_NOISE_YAW = 5.0
#: Kalman sensor noise std per measurement (SI) beside the env's observation_noise: what the
#: lateral model does not explain (the accelerometers see the irregularity's high frequencies).
SENSOR_NOISE = {
    "frame_lateral_acc": 3.0,
    "frame_yaw_rate": 0.005,
    "carbody_lateral_acc": 1.0,
    "relative_yaw_stroke": 1.0e-4,
    "relative_yaw_stroke_rate": 1.0e-3,
}
#: Designs are made on this speed grid (km/h): an episode runs the nearest one (a design costs a
#: linearisation, ~3 s; 2.5 km/h off changes the creep damping by < 1 %).
DESIGN_SPEED_STEP_KMH = 5.0
#: Central-difference step of the active force for B (N); f is linear in it.
FORCE_STEP_N = 100.0

#: The env's sensor channels the observer reads as they are.
DIRECT_CHANNELS = (
    "frame1_lateral_acc",
    "frame2_lateral_acc",
    "frame1_yaw_rate",
    "frame2_yaw_rate",
    "carbody_lateral_acc_front",
    "carbody_lateral_acc_rear",
)
MEASUREMENTS = (
    *DIRECT_CHANNELS,
    "bogie1_stroke_difference",
    "bogie2_stroke_difference",
    "bogie1_stroke_rate_difference",
    "bogie2_stroke_rate_difference",
)
_NOISE_KIND = (
    "frame_lateral_acc",
    "frame_lateral_acc",
    "frame_yaw_rate",
    "frame_yaw_rate",
    "carbody_lateral_acc",
    "carbody_lateral_acc",
    "relative_yaw_stroke",
    "relative_yaw_stroke",
    "relative_yaw_stroke_rate",
    "relative_yaw_stroke_rate",
)
#: The coordinates of the lateral block (lateral, roll, yaw of every body).
LATERAL_COORDINATES = tuple(
    V.dof(b, c) for b in range(V.N_BODIES) for c in (V.LATERAL, V.ROLL, V.YAW)
)
#: Bogie b's actuator pair in the layout's force order (1L, 1R, 2L, 2R).
PAIR_MAP = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])


@dataclass(frozen=True)
class LateralModel:
    """The linearised lateral dynamics at one speed: x' = a x + b u, y = c x.

    x: positions of :data:`LATERAL_COORDINATES` (21), their rates (21), the four damper strokes
    (4), the two bogie pair forces (N, the actuators' lag states); u: the commanded pair forces
    (N); y: :data:`MEASUREMENTS` (SI). ``open_loop`` are the eigenvalues (1/s) of the full
    linearisation without actuators (that of ``vtenv critical-speed --linear``).
    """

    speed_kmh: float
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    coupling: float  # largest |A| entry between the lateral block and the rest, over the block's
    open_loop: np.ndarray

    @property
    def size(self) -> int:
        return self.a.shape[0]

    def index(self, body: int, coordinate: int, rate: bool = False) -> int:
        """Position of a body's coordinate (or its rate) in x."""
        k = LATERAL_COORDINATES.index(V.dof(body, coordinate))
        return k + (len(LATERAL_COORDINATES) if rate else 0)


def lateral_model(
    vehicle,
    speed_kmh: float,
    *,
    contact=None,
    pair=None,
    passive_yaw_dampers: bool = True,
    actuator_bandwidth_hz: float = 8.0,
) -> LateralModel:
    """Linearise the car at ``speed_kmh`` (tangent perfect rigid track, steady creep) and build
    the lateral block with the actuator lag and the sensors (module docstring, 1-2, 5)."""
    from vtenv.analysis.linear_stability import jacobian, steady_creep_simulation
    from vtenv.env.sensors import SensorModel
    from vtenv.physics.simulator import first_order_rhs

    sim = steady_creep_simulation(vehicle, speed_kmh, contact=contact, pair=pair,
                                  yaw_dampers=passive_yaw_dampers)  # fmt: skip
    rhs, y0 = first_order_rhs(sim, "LQR design")
    full_a = jacobian(rhs, y0)
    full_b = np.zeros((y0.size, V.N_YAW_DAMPERS))
    for j in range(V.N_YAW_DAMPERS):
        sides = []
        for sign in (1.0, -1.0):
            sim.active_force[:] = 0.0
            sim.active_force[j] = sign * FORCE_STEP_N
            f, _ = first_order_rhs(sim, "LQR design")
            sides.append(f(0.0, y0))
        full_b[:, j] = (sides[0] - sides[1]) / (2.0 * FORCE_STEP_N)
    sim.active_force[:] = 0.0
    n = V.N_DOF
    positions = list(LATERAL_COORDINATES)
    keep = np.array(positions + [n + i for i in positions] + list(range(2 * n, 2 * n + 4)))
    rest = np.setdiff1d(np.arange(y0.size), keep)
    block = full_a[np.ix_(keep, keep)]
    coupling = max(
        float(np.abs(full_a[np.ix_(keep, rest)]).max()),
        float(np.abs(full_a[np.ix_(rest, keep)]).max()),
    ) / float(np.abs(block).max())
    pair_b = full_b[keep] @ PAIR_MAP
    m = keep.size
    tau = 1.0 / (2.0 * math.pi * actuator_bandwidth_hz)
    a = np.zeros((m + 2, m + 2))
    a[:m, :m] = block
    a[:m, m:] = pair_b
    a[m:, m:] = -np.eye(2) / tau
    b = np.zeros((m + 2, 2))
    b[m:, :] = np.eye(2) / tau

    sensors = SensorModel(sim, False, 1.0)
    lc = sensors.half_bogie_distance
    model = LateralModel(float(speed_kmh), a, b, np.zeros((0, m + 2)), coupling,
                         np.linalg.eigvals(full_a))  # fmt: skip
    velocity = lambda body, coord: model.index(body, coord, rate=True)  # noqa: E731
    c = np.zeros((len(MEASUREMENTS), m + 2))
    c[0] = a[velocity(V.FRAME_1, V.LATERAL)]
    c[1] = a[velocity(V.FRAME_2, V.LATERAL)]
    c[2, velocity(V.FRAME_1, V.YAW)] = 1.0
    c[3, velocity(V.FRAME_2, V.YAW)] = 1.0
    body_lateral, body_yaw = a[velocity(V.CARBODY, V.LATERAL)], a[velocity(V.CARBODY, V.YAW)]
    c[4] = body_lateral + lc * body_yaw
    c[5] = body_lateral - lc * body_yaw
    for k, (left, right) in enumerate(((0, 1), (2, 3))):
        difference = sensors.stroke_map[right] - sensors.stroke_map[left]
        outside = np.delete(difference, positions)
        if np.abs(outside).max() > 1e-12 * np.abs(difference).max():
            raise ValueError("the stroke difference depends on coordinates outside the lateral "
                             "block (an asymmetric damper layout)")  # fmt: skip
        c[6 + k, : len(positions)] = difference[positions]
        c[8 + k, len(positions) : 2 * len(positions)] = difference[positions]
    return dataclasses.replace(model, c=c)


def _discretise(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    from scipy.linalg import expm

    n, k = b.shape
    block = np.zeros((n + k, n + k))
    block[:n, :n] = a
    block[:n, n:] = b
    e = expm(block * dt)
    return e[:n, :n], e[:n, n:]


@dataclass(frozen=True)
class LqrDesign:
    """Discrete LQR gain and Kalman gain of a :class:`LateralModel` at the control step dt."""

    model: LateralModel
    dt: float
    ad: np.ndarray
    bd: np.ndarray
    gain: np.ndarray  # (2, n): u = -gain x
    kalman: np.ndarray  # (n, len(MEASUREMENTS))

    def closed_loop_eigenvalues(self) -> np.ndarray:
        """Eigenvalues (1/s, continuous equivalents log(z) / dt) of the state feedback."""
        z = np.linalg.eigvals(self.ad - self.bd @ self.gain)
        return np.log(z.astype(complex)) / self.dt

    def observer_eigenvalues(self) -> np.ndarray:
        """Eigenvalues (1/s) of the estimation error's dynamics, (I - K C) Ad."""
        n = self.ad.shape[0]
        z = np.linalg.eigvals((np.eye(n) - self.kalman @ self.model.c) @ self.ad)
        return np.log(z.astype(complex)) / self.dt

    def output_feedback_eigenvalues(self) -> np.ndarray:
        """Eigenvalues (1/s) of plant + observer + gain in one loop (separation: the union of
        the two sets above, computed without assuming it)."""
        ad, bd, g, k, c = self.ad, self.bd, self.gain, self.kalman, self.model.c
        n = ad.shape[0]
        # (x, xhat): x+ = Ad x - Bd G xhat; xhat+ = (I - K C)(Ad xhat + Bd u) + K C x+
        #          = K C Ad x + ((I - K C) Ad - Bd G) xhat
        top = np.hstack([ad, -bd @ g])
        bottom = np.hstack([k @ c @ ad, (np.eye(n) - k @ c) @ ad - bd @ g])
        z = np.linalg.eigvals(np.vstack([top, bottom]))
        return np.log(z.astype(complex)) / self.dt


def design(
    model: LateralModel,
    dt: float,
    force_limit_n: float,
    *,
    control_weight: float = CONTROL_WEIGHT,
    measurement_noise: np.ndarray | None = None,
) -> LqrDesign:
    """The LQR and Kalman gains (module docstring, 3-5); ``measurement_noise`` the std of the
    env's own noise per :data:`MEASUREMENTS` (SI), added to :data:`SENSOR_NOISE`."""
    from scipy.linalg import solve_discrete_are

    ad, bd = _discretise(model.a, model.b, dt)
    n = model.size
    z = []
    for w in V.WHEELSETS:
        for coordinate in (V.LATERAL, V.YAW):
            row = np.zeros(n)
            row[model.index(w, coordinate)] = 1.0 / WHEELSET_SCALE
            z.append(row)
    for f in V.FRAMES:
        row = np.zeros(n)
        row[model.index(f, V.LATERAL, rate=True)] = 1.0 / FRAME_LATERAL_VELOCITY_SCALE
        z.append(row)
        row = np.zeros(n)
        row[model.index(f, V.YAW, rate=True)] = 1.0 / FRAME_YAW_RATE_SCALE
        z.append(row)
    z = np.array(z)
    q = z.T @ z * dt
    r = np.eye(2) * control_weight * dt / force_limit_n**2
    p = solve_discrete_are(ad, bd, q, r)
    gain = np.linalg.solve(r + bd.T @ p @ bd, bd.T @ p @ ad)

    w = np.zeros((n, n))
    for wheelset in V.WHEELSETS:
        for coordinate, std in ((V.LATERAL, PROCESS_NOISE_LATERAL), (V.YAW, PROCESS_NOISE_YAW)):
            k = model.index(wheelset, coordinate, rate=True)
            w[k, k] = (std * dt) ** 2  # a velocity change per step
    own = np.array([SENSOR_NOISE[kind] for kind in _NOISE_KIND])
    extra = np.zeros(len(MEASUREMENTS)) if measurement_noise is None else measurement_noise
    v = np.diag(own**2 + np.asarray(extra, dtype=float) ** 2)
    c = model.c
    pk = solve_discrete_are(ad.T, c.T, w, v)  # a priori error covariance
    kalman = pk @ c.T @ np.linalg.inv(c @ pk @ c.T + v)
    return LqrDesign(model, float(dt), ad, bd, gain, kalman)


class LqrController(_Controller):
    """LQR on the Kalman estimate of the lateral state (module docstring): forces (N) +-F_b per
    bogie from u = -G xhat, designed for the episode's speed on its first step."""

    channels = (
        *DIRECT_CHANNELS,
        *(f"damper_stroke_{n}" for n in V.YAW_DAMPER_NAMES),
        *(f"damper_stroke_rate_{n}" for n in V.YAW_DAMPER_NAMES),
        "speed",
    )

    def __init__(self, env, control_weight: float = CONTROL_WEIGHT):
        super().__init__(env)
        if not math.isfinite(control_weight) or control_weight <= 0.0:
            raise ValueError(f"control_weight = {control_weight!r}: expected a number > 0")
        self.control_weight = float(control_weight)
        cfg = self.env.config
        self.force_limit = float(cfg.force_limit_n)
        self.dt = 1.0 / float(cfg.control_rate_hz)
        noise = cfg.observation_noise
        nominal = dict(zip(self.env.observation_names, self.env.observation_nominal, strict=True))

        def std(name: str) -> float:
            """The env's sensor noise std of a channel (SI): its share times the nominal."""
            share = noise.get(name, 0.0) if isinstance(noise, dict) else float(noise)
            return share * nominal[name]

        def difference(bogie: int, kind: str) -> float:
            return math.hypot(std(f"{kind}_{bogie}L"), std(f"{kind}_{bogie}R"))

        self.measurement_noise = np.array([
            std("frame1_lateral_acc"), std("frame2_lateral_acc"),
            std("frame1_yaw_rate"), std("frame2_yaw_rate"),
            std("carbody_lateral_acc_front"), std("carbody_lateral_acc_rear"),
            difference(1, "damper_stroke"), difference(2, "damper_stroke"),
            difference(1, "damper_stroke_rate"), difference(2, "damper_stroke_rate"),
        ])  # fmt: skip
        self._designs: dict[float, LqrDesign] = {}
        self._estimates: list[np.ndarray | None] = []
        self._commands: list[np.ndarray] = []
        self._active: list[LqrDesign | None] = []

    def design_for(self, speed_kmh: float) -> LqrDesign:
        """The design at ``speed_kmh`` rounded to DESIGN_SPEED_STEP_KMH (cached)."""
        key = float(DESIGN_SPEED_STEP_KMH * round(speed_kmh / DESIGN_SPEED_STEP_KMH))
        if key not in self._designs:
            env = self.env
            model = lateral_model(
                env.vehicle,
                key,
                contact=env.scenario.contact,
                pair=env.sim.pair,
                passive_yaw_dampers=bool(env.sim.passive_yaw_dampers),
                actuator_bandwidth_hz=float(env.config.actuator_bandwidth_hz),
            )
            self._designs[key] = design(model, self.dt, self.force_limit,
                                        control_weight=self.control_weight,
                                        measurement_noise=self.measurement_noise)  # fmt: skip
        return self._designs[key]

    def _measurements(self, v: dict) -> np.ndarray:
        return np.array([
            v["frame1_lateral_acc"], v["frame2_lateral_acc"],
            v["frame1_yaw_rate"], v["frame2_yaw_rate"],
            v["carbody_lateral_acc_front"], v["carbody_lateral_acc_rear"],
            v["damper_stroke_1R"] - v["damper_stroke_1L"],
            v["damper_stroke_2R"] - v["damper_stroke_2L"],
            v["damper_stroke_rate_1R"] - v["damper_stroke_rate_1L"],
            v["damper_stroke_rate_2R"] - v["damper_stroke_rate_2L"],
        ])  # fmt: skip

    def _step(self, i: int, obs: np.ndarray, start: bool) -> np.ndarray:
        while len(self._estimates) <= i:
            self._estimates.append(None)
            self._commands.append(np.zeros(2))
            self._active.append(None)
        v = self.values(obs)
        if start or self._estimates[i] is None:
            self._active[i] = self.design_for(v["speed"] * 3.6)
            self._estimates[i] = np.zeros(self._active[i].model.size)
            self._commands[i] = np.zeros(2)
            predicted = self._estimates[i]
        else:
            d = self._active[i]
            predicted = d.ad @ self._estimates[i] + d.bd @ self._commands[i]
        d = self._active[i]
        y = self._measurements(v)
        estimate = predicted + d.kalman @ (y - d.model.c @ predicted)
        command = np.clip(-d.gain @ estimate, -self.force_limit, self.force_limit)
        self._estimates[i], self._commands[i] = estimate, command
        return PAIR_MAP @ command

    def reset(self) -> None:
        """Forget the estimates (the next step starts an episode)."""
        self._estimates, self._commands, self._active = [], [], []

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = np.asarray(observation, dtype=np.float32)
        batch = obs.reshape(-1, obs.shape[-1])
        if episode_start is None:  # a row without an estimate yet starts its episode anyway
            starts = np.zeros(len(batch), dtype=bool)
        else:
            starts = np.asarray(episode_start, dtype=bool).reshape(-1)
        actions = np.stack([
            self.env.action_from_forces(self._step(i, o, bool(starts[i])))
            for i, o in enumerate(batch)
        ])  # fmt: skip
        return (actions[0] if obs.ndim == 1 else actions), state

    def __repr__(self) -> str:
        return f"LqrController(control_weight={self.control_weight:g})"
