"""``vtenv/YawDamper-v0``: active yaw dampers against bogie hunting, as a Gymnasium environment.

Composition only: a :class:`~vtenv.physics.simulator.Simulation` (built once), an actuator model
(:mod:`~vtenv.env.actuator`), a sensor model (:mod:`~vtenv.env.sensors`), safety and hunting
monitors (:mod:`~vtenv.env.monitors`), reward terms and rendering. Every option is a key of
:class:`~vtenv.env.config.EnvConfig`; ``vtenv/env/README.md`` has the tables.

One control step (1 / ``control_rate_hz``) is ``actuator_update_hz / control_rate_hz`` actuator
updates, each holding the actuator force over its physics steps; the monitors read the wheel
forces and frame accelerations after every update. The whole step -- actuator law, physics and
per-update samples -- is one jitted call (:func:`~vtenv.physics.solver.control_step`, the
batched environment's :func:`~vtenv.physics.solver.control_step_batch` runs the same code per
car); Python then runs the monitors, the observation and the reward once per control step.

Reward (``info["reward_terms"]``, each term already weighted; the reward is their sum), with
means over the step's actuator updates (samples), Q0 the static wheel load:

| term | value |
|---|---|
| alive | +w, on every step that does not terminate |
| lateral_force | -w mean over wheels and samples of (Y_wheel / Q0)^2 |
| frame_acceleration | -w mean over frames and samples of (frame lateral acc / 8 m/s^2)^2 |
| wheelset_lateral | -w mean over wheelsets and samples of (wheelset lateral / 3 mm)^2 |
| effort | -w mean over actuators and samples of (F / force_limit)^2 |
| safety | -w min(4, max(0, (u - 0.5) / 0.5))^2, u the largest share of its limit any running- |
| | safety criterion used in the step (``info["safety_utilisation"]``, the termination's 2 m |
| | windows; the margin used beyond half) |
| termination | -w on a step that terminates (safety or divergence), else 0 |

Termination (``info["termination"]``, a :class:`~vtenv.env.monitors.Termination`: a str equal to
the cause's name, with its wheel, value and limit; else None): the running-safety criteria of
``summary.json`` (:mod:`vtenv.metrics.running_safety`, via :mod:`~vtenv.env.monitors`):
``flange_climb``, ``derailment_quotient``, ``track_shift_force``, ``unloading_ratio``,
``wheel_lift_off``; ``derailed`` (a wheelset beyond its flange, ``SimulationDerailed``) and
``diverged`` (the integration left the physical range: ``SimulationDiverged``); for these two the
last valid observation is returned. ``info["termination_message"]`` says when and where.
Truncation at ``episode_length_s``.
"""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from vtenv.env import domain as D
from vtenv.env import render as R
from vtenv.env.actuator import Actuators
from vtenv.env.config import EnvConfig, check_seed
from vtenv.env.domain import DomainRandomisation, EpisodeDomain
from vtenv.env.monitors import HuntingMonitor, SafetyMonitor, Termination
from vtenv.env.sensors import OBS_BOUND, SensorModel
from vtenv.metrics.hunting import HUNTING_THRESHOLD
from vtenv.metrics.running_safety import limits_for_simulation
from vtenv.physics.simulator import (
    Simulation,
    SimulationDerailed,
    SimulationDiverged,
    vehicle_pair,
)
from vtenv.physics.solver import STATUS_DIVERGED, control_step
from vtenv.physics.track import irregularity as IR
from vtenv.physics.vehicle import layout as V
from vtenv.physics.vehicle import model as M

#: Normalisation of the reward terms.
WHEELSET_LATERAL_SCALE = 3.0e-3  # m
FRAME_ACC_SCALE = HUNTING_THRESHOLD  # m/s^2
#: Irregularity generated this far behind the rear and ahead of the front wheelset (m).
IRREGULARITY_MARGIN_M = 10.0

_FRAME_LATERAL = np.array([V.dof(V.FRAME_1, V.LATERAL), V.dof(V.FRAME_2, V.LATERAL)],
                          dtype=np.int64)  # fmt: skip
_WHEELSET_LATERAL = np.array([V.dof(w, V.LATERAL) for w in V.WHEELSETS], dtype=np.int64)


def _mean(x: np.ndarray) -> float:
    """``float(np.mean(x))`` without its Python wrapper: numpy's (pairwise) sum over all
    entries divided by the count, the same operations and so the same value."""
    return float(np.add.reduce(x, axis=None) / x.size)


def _is_integer(x: float) -> bool:
    return abs(x - round(x)) < 1e-6 and round(x) >= 1


def _rates(cfg: EnvConfig, dt: float) -> tuple[int, int]:
    """(physics steps per control step, actuator updates per control step) of ``cfg`` at the
    physics step ``dt``; ValueError naming the rate otherwise."""
    per_control = 1.0 / (cfg.control_rate_hz * dt)
    updates = cfg.actuator_update_hz / cfg.control_rate_hz
    if not _is_integer(per_control):
        raise ValueError(
            f"control_rate_hz = {cfg.control_rate_hz}: expected a divisor of 1/dt = {1.0 / dt:g} Hz"
        )
    if not (_is_integer(updates) and _is_integer(round(per_control) / round(updates))):
        raise ValueError(
            f"actuator_update_hz = {cfg.actuator_update_hz}: expected a multiple of "
            f"control_rate_hz = {cfg.control_rate_hz} Hz that divides 1/dt = {1.0 / dt:g} Hz"
        )
    return int(round(per_control)), int(round(updates))


def check_config(config=None, **kwargs) -> EnvConfig:
    """The :class:`EnvConfig` of these options, checked as ``YawDamperEnv`` checks them (keys,
    values, the scenario they resolve, rates, noise channels) without building the model; a
    ValueError names the key, the value and what was expected."""
    from vtenv.env.sensors import SENSOR_CHANNELS, _full_state_channels

    cfg = EnvConfig.from_mapping(config, **kwargs)
    scenario = cfg.resolve_scenario()
    if scenario.dt_s != "auto":  # the step rule picks a step dividing the actuator update
        _rates(cfg, scenario.dt_s)
    if isinstance(cfg.observation_noise, dict):
        channels = _full_state_channels(cfg.force_limit_n) if cfg.full_state else SENSOR_CHANNELS
        names = [c.name for c in channels]
        for name in cfg.observation_noise:
            if name not in names:
                raise ValueError(
                    f"observation_noise: unknown channel {name!r}; expected one of {names}"
                )
    return cfg


class YawDamperEnv(gym.Env):
    """Active yaw dampers on a high-speed car (see the module docstring and vtenv/env/README.md).

    ``YawDamperEnv(config=None, render_mode=None, **options)``: ``options`` and the ``config``
    mapping take the keys of :class:`~vtenv.env.config.EnvConfig` (keyword arguments win).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 100}

    def __init__(self, config=None, render_mode: str | None = None, **kwargs):
        cfg = EnvConfig.from_mapping(config, **kwargs)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode = {render_mode!r}: expected one of {self.metadata['render_modes']}"
            )
        self.config = cfg
        self.render_mode = render_mode
        scenario = cfg.resolve_scenario()
        self.scenario = scenario
        vehicle = scenario.vehicle_params()
        self.vehicle = vehicle
        self.episode_length_s = scenario.duration_s
        self.episode_steps = max(1, int(round(scenario.duration_s * cfg.control_rate_hz)))
        if cfg.speed_range_kmh is not None:
            lo, hi = cfg.speed_range_kmh
        else:
            lo = hi = scenario.speed_kmh
        self.speed_range = (lo / 3.6, hi / 3.6)
        self.metadata = dict(self.metadata, render_fps=float(cfg.control_rate_hz))

        self.sim = Simulation(
            vehicle,
            self.speed_range[1],
            design=scenario.track.design_geometry(),
            irregularity=None,
            contact=scenario.contact,
            dt=1.0e-4 if scenario.dt_s == "auto" else scenario.dt_s,
            start=scenario.track.start_m,
            passive_yaw_dampers=cfg.mode == "hybrid",
            track=scenario.track.model,
            track_spec=scenario.track.spec,
        )
        sim = self.sim
        if scenario.dt_s == "auto":
            # the rule at the lowest speed of the range (creep damping grows as 1 / V), with a
            # step dividing the actuator update
            sim.set_speed(self.speed_range[0])
            sim.choose_step(cfg.actuator_update_hz)
            sim.set_speed(self.speed_range[1])
        dt = sim.dt
        per_control, updates = _rates(cfg, dt)
        self.dt = dt
        self.control_dt = 1.0 / cfg.control_rate_hz
        self.updates_per_step = updates
        self.physics_per_update = per_control // self.updates_per_step
        self.static_wheel_load = sim.tables.static_wheel_load
        self._passive = 1.0 if sim.passive_yaw_dampers else 0.0

        # --- actuators and action ------------------------------------------------------------
        self.force_limit = cfg.force_limit_n
        self.actuators = Actuators(V.N_YAW_DAMPERS, cfg.force_limit_n, cfg.actuator_bandwidth_hz,
                                   cfg.actuator_rate_limit_n_s,
                                   self.physics_per_update * dt)  # fmt: skip
        self.actuator_count = cfg.actuators
        if cfg.actuators == 4:
            self.action_names = V.YAW_DAMPER_NAMES
            self._action_map = np.eye(4)
        else:
            # bogie b: +F on its left damper, -F on its right one (a yaw moment 2 d F)
            self.action_names = ("bogie1", "bogie2")
            self._action_map = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
        self.action_index = {name: i for i, name in enumerate(self.action_names)}
        self.action_space = spaces.Box(-1.0, 1.0, shape=(cfg.actuators,), dtype=np.float32)

        # --- sensors and observation ---------------------------------------------------------
        self.sensors = SensorModel(sim, cfg.full_state, cfg.force_limit_n)
        self.observation_channels = self.sensors.channels
        self.observation_names = self.sensors.names
        self.observation_index = dict(self.sensors.index)
        self.observation_nominal = self.sensors.nominal.copy()
        self.damper_semi_spacing = self.sensors.damper_semi_spacing
        self.half_bogie_distance = self.sensors.half_bogie_distance
        n_obs = len(self.observation_names)
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, shape=(n_obs,),
                                            dtype=np.float32)  # fmt: skip
        noise = cfg.observation_noise
        self._noise = np.zeros(n_obs)
        if isinstance(noise, dict):
            for name, value in noise.items():
                if name not in self.observation_index:
                    raise ValueError(
                        f"observation_noise: unknown channel {name!r}; expected one of "
                        f"{list(self.observation_names)}"
                    )
                self._noise[self.observation_index[name]] = value
        else:
            self._noise[:] = noise
        self._noisy = bool(np.any(self._noise > 0.0))
        delay = cfg.observation_delay_steps
        self._delay_range = delay if isinstance(delay, tuple) else (delay, delay)
        self._domain = DomainRandomisation(cfg)
        self.episode_domain = EpisodeDomain()
        self._check_wheel_wear_range()

        # --- monitors ------------------------------------------------------------------------
        sample_s = self.physics_per_update * dt
        self._safety_sample_s = sample_s
        self._safety_overrides = dict(
            derailment_quotient=cfg.yq_limit,
            flange_climb=cfg.flange_climb_yq,
            unloading_ratio=cfg.unloading_ratio_limit,
            track_shift_force_n=cfg.track_shift_force_limit_n,
            lift_off_fraction=cfg.lift_off_fraction,
            window_m=cfg.safety_window_m,
            filter_hz=cfg.safety_filter_hz,
        )
        self._set_up_safety()
        self.hunting = HuntingMonitor(1.0 / sample_s, self.updates_per_step, cfg.hunting_window_s)
        n = self.updates_per_step
        self._fy = np.zeros((n, V.N_WHEELS))
        self._fz = np.zeros((n, V.N_WHEELS))
        self._facc = np.zeros((n, 2))
        self._wsy = np.zeros((n, V.N_WHEELSETS))
        self._force = np.zeros((n, V.N_YAW_DAMPERS))
        self._command = np.zeros(V.N_YAW_DAMPERS)  # N, written in place (batch views)
        self._weights = cfg.reward_weights

        # --- track extent of an episode ------------------------------------------------------
        g = vehicle.geometry
        self._reach = g.half_bogie_distance + g.half_wheelbase
        self._irregularity_cfg = scenario.irregularity
        self.history = R.History(cfg.control_rate_hz)
        self._window = R.HumanWindow() if render_mode == "human" else None
        self._renderer = R.Renderer(self.sim) if render_mode is not None else None
        self._done = True
        self._steps = 0
        self._last_obs = np.zeros(n_obs, dtype=np.float32)
        self.episode_speed = self.speed_range[1]

    def _set_up_safety(self) -> None:
        """The running-safety limits of the simulation's car, wheel and friction, and the
        monitor that judges them."""
        self.safety_limits = limits_for_simulation(self.sim, **self._safety_overrides)
        self.safety = SafetyMonitor(self.safety_limits, self._safety_sample_s,
                                    self.config.safety_settle_s)  # fmt: skip

    def _check_wheel_wear_range(self) -> None:
        """Mount both ends of a wheel-wear range now, so that a range the profiles cannot take
        fails before any episode runs (the error names the key)."""
        for key in ("back_to_back_range_m", "conicity_range"):
            bounds = getattr(self.config, key)
            if bounds is None:
                continue
            for value in bounds:
                try:
                    self._mounted_pair(**{D.REPLACES[key]: value})
                except ValueError as error:
                    raise ValueError(f"{key} = {list(bounds)}: {value:g} cannot be mounted: "
                                     f"{error}") from None  # fmt: skip

    def _mounted_pair(self, back_to_back_m: float | None = None, conicity: float | None = None):
        """The vehicle's wheel-rail pair with a drawn back-to-back and/or cone slope."""
        wheel = None if conicity is None else D.cone_profile(conicity)
        return vehicle_pair(self.vehicle, wheel, back_to_back_m)

    def _apply_domain(self, domain: EpisodeDomain) -> None:
        """Set this episode's drawn wheel-rail pair, friction, actuator lag and noise level."""
        sim = self.sim
        pair = contact = None
        if domain.back_to_back_m is not None or domain.conicity is not None:
            pair = self._mounted_pair(domain.back_to_back_m, domain.conicity)
            pair = None if pair is sim.pair else pair
        if domain.friction is not None and domain.friction != sim.contact.friction:
            contact = dataclasses.replace(sim.contact, friction=domain.friction)
        if pair is not None or contact is not None:
            sim.set_wheel_rail(pair, contact)
            self._set_up_safety()  # Nadal's limit depends on the wheel and the friction
        if domain.actuator_bandwidth_hz is not None:
            self.actuators.set_bandwidth(domain.actuator_bandwidth_hz)
        if domain.observation_noise is not None:
            self._noise[:] = domain.observation_noise
            self._noisy = bool(np.any(self._noise > 0.0))

    # --- helpers exported to controllers ---------------------------------------------------------
    def observation_value(self, obs, name: str) -> float:
        """The SI value of channel ``name`` in a (scaled) observation vector."""
        i = self.observation_index[name]
        return float(obs[i]) * float(self.observation_nominal[i])

    def action_from_forces(self, forces) -> np.ndarray:
        """Normalised action for desired actuator forces (N, 1L, 1R, 2L, 2R), clipped to +-1.

        With ``actuators=2`` the antisymmetric part ``(F_L - F_R) / 2`` of each bogie is used.
        """
        f = np.asarray(forces, dtype=float) / self.force_limit
        if self.actuator_count == 2:
            f = np.array([0.5 * (f[0] - f[1]), 0.5 * (f[2] - f[3])])
        return np.clip(f, -1.0, 1.0).astype(np.float32)

    # --- episode ----------------------------------------------------------------------------------
    def _irregularity(self, seed_seq: np.random.SeedSequence, speed: float):
        """This episode's realisation (the spectrum and level of ``episode_domain`` if drawn)."""
        cfg = self._irregularity_cfg
        domain = self.episode_domain
        if domain.irregularity_spectrum is not None:
            # a drawn spectrum: its own wavelength band unless irregularity_band_m is given
            name = domain.irregularity_spectrum
            cfg = dataclasses.replace(cfg, spectrum=None if name == "none" else name,
                                      band_m=self.config.irregularity_band_m)  # fmt: skip
        if domain.irregularity_scale is not None:
            cfg = dataclasses.replace(cfg, scale=domain.irregularity_scale)
        if cfg.spectrum is None:
            return None
        start = self.sim.start
        origin = start - self._reach - IRREGULARITY_MARGIN_M
        end = start + speed * self.episode_length_s + self._reach + IRREGULARITY_MARGIN_M
        entropy = int.from_bytes(seed_seq.generate_state(4, np.uint32).tobytes(), "little")
        irr = IR.generate(cfg.spectrum, length_m=end - origin, wavelength_band=cfg.band_m,
                          seed=entropy)  # fmt: skip
        irr = IR.Irregularity(s=irr.s + origin, table=irr.table * cfg.scale,
                              spectrum=irr.spectrum, band=irr.band, seed=irr.seed)  # fmt: skip
        fade = self.config.irregularity_fade_m
        if fade > 0.0:
            # zero under the car at t = 0, then a cos^2 fade-in: the car starts from its
            # equilibrium on perfect track, not from a sudden misalignment under the wheels
            irr = IR.fade_in(irr, start + self._reach + 1.0, fade)
        return irr

    def _evaluate_forces(self) -> None:
        """Forces, accelerations and wheel outputs at the current state (no time step)."""
        self.sim.evaluate()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        seed = check_seed(seed)  # before any state changes, gymnasium's seeding included
        if options:
            raise ValueError(f"reset options {sorted(options)}: this environment takes none")
        super().reset(seed=seed)
        if seed is not None:
            root = np.random.SeedSequence(seed)
        else:  # a fresh episode from the environment's generator (itself seeded once)
            root = np.random.SeedSequence(int(self.np_random.integers(0, 2**63)))
        # (a fifth child for the randomisation: the first four are those of earlier versions)
        ss_irregularity, ss_perturbation, ss_speed, ss_sensor, ss_domain = root.spawn(5)
        lo, hi = self.speed_range
        speed = float(np.random.default_rng(ss_speed).uniform(lo, hi)) if hi > lo else lo
        self.episode_speed = speed
        domain = self._domain.draw(ss_domain) if self._domain.active else EpisodeDomain()
        self.episode_domain = domain
        self._apply_domain(domain)
        sim = self.sim
        sim.set_speed(speed)
        sim.set_irregularity(self._irregularity(ss_irregularity, speed))
        sim.reset()
        sim.check_covered(self.episode_length_s)
        rng = np.random.default_rng(ss_perturbation)
        a = self.config.initial_lateral_mm * 1e-3
        perturbation = rng.uniform(-a, a, V.N_WHEELSETS) if a > 0.0 else np.zeros(4)
        for w, value in zip(V.WHEELSETS, perturbation, strict=True):
            sim.perturb(w, V.LATERAL, float(value))
        self._sensor_rng = np.random.default_rng(ss_sensor)
        lo_d, hi_d = self._delay_range
        self.delay = int(self._sensor_rng.integers(lo_d, hi_d + 1)) if hi_d > lo_d else lo_d
        self.actuators.reset()
        self.safety.reset(speed)
        self._start_m = float(sim.position)
        self.hunting.reset()
        self.history.clear()
        self._steps = 0
        self._done = False
        self._evaluate_forces()
        measured, clipped = self._measure()
        self._buffer = [measured] * (self.delay + 1)
        obs = self._buffer[0].copy()
        self._last_obs = obs
        self._record_history()
        info = {
            "speed_kmh": speed * 3.6,
            "initial_wheelset_lateral_mm": perturbation * 1e3,
            "observation_delay_steps": self.delay,
            "domain": domain.as_dict(),
            "obs_clipped": clipped,
            "time_s": 0.0,
        }
        return obs.copy(), info

    def _measure(self) -> tuple[np.ndarray, int]:
        raw = self.sensors.measure(self.sim, self.actuators.force) / self.observation_nominal
        if self._noisy:
            raw = raw + self._noise * self._sensor_rng.standard_normal(raw.size)
        clipped = int(np.count_nonzero(np.abs(raw) > OBS_BOUND))
        return np.clip(raw, -OBS_BOUND, OBS_BOUND).astype(np.float32), clipped

    def _record_history(self) -> None:
        if self.render_mode is not None:
            sim = self.sim
            self.history.append(sim.time, sim.q, sim.wheel_out[:, M.WO_LATERAL_FORCE],
                                self.actuators.force)  # fmt: skip

    def _check_action(self, action) -> tuple[np.ndarray, bool]:
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as error:
            raise ValueError(f"action = {action!r}: expected {self.action_space}") from error
        if a.shape != self.action_space.shape:
            raise ValueError(
                f"action shape {a.shape}: expected {self.action_space.shape} "
                f"({', '.join(self.action_names)})"
            )
        if not np.isfinite(a).all():
            i = int(np.flatnonzero(~np.isfinite(a))[0])
            raise ValueError(
                f"action[{i}] ({self.action_names[i]}) = {a[i]}: expected a finite number in "
                "[-1, 1]"
            )
        clipped = np.clip(a, -1.0, 1.0)
        return clipped, bool(np.any(clipped != a))

    def step(self, action):
        self._begin_step(action)
        sim, act = self.sim, self.actuators
        status, updates = control_step(
            self.updates_per_step, self.physics_per_update, sim.dt, sim.steps, sim.start,
            sim.speed, sim.q, sim.qd, sim.acc_prev, sim.damper_state, sim.damper_rate_prev,
            sim.active_force, self._passive, sim._model, sim.force, sim.acc, sim.damper_rate,
            sim.damper_force, sim.wheel_out, sim.creep_state, sim._relax, sim._work,
            sim._track_tuple(), act.force, self._command, act.decay, act.max_change,
            act.force_limit, _FRAME_LATERAL, _WHEELSET_LATERAL, self._fy, self._fz, self._facc,
            self._wsy, self._force, sim._info,
        )  # fmt: skip
        sim.advanced(updates * self.physics_per_update)  # the completed updates' steps count
        self._updates_done(updates, sim.divergence(sim._info) if status == STATUS_DIVERGED
                           else None)  # fmt: skip
        return self._end_step()

    # One control step in phases, so that the batched environment (vtenv/env/vector.py) runs
    # exactly this code around its one batched call (control_step_batch) for all vehicles.
    def _begin_step(self, action) -> None:
        """Check the action and set the step's actuator command (in place)."""
        if self._done:
            raise RuntimeError("step() called on a finished episode: call reset() first")
        a, self._action_clipped = self._check_action(action)
        np.multiply(self._action_map @ a, self.force_limit, out=self._command)
        self._cause, self._message, self._samples = None, None, 0

    def _updates_done(self, updates: int, error: SimulationDiverged | None) -> None:
        """Take a control-step kernel's result: ``updates`` completed actuator updates (their
        samples in rows 0..updates-1, the simulation's step count already advanced) and its
        divergence ``error`` (or None)."""
        self._samples = int(updates)
        if error is not None:
            cause = "derailed" if isinstance(error, SimulationDerailed) else "diverged"
            self._cause, self._message = cause, str(error)

    def _end_step(self):
        """Monitors, observation, reward and info of the step (the return of ``step``)."""
        sim = self.sim
        cause, message, n = self._cause, self._message, self._samples
        self._steps += 1
        stats: dict = {}
        hunting, indicator = False, 0.0
        if cause is not None:  # the kernel's stop: derailed or diverged
            cause = Termination(cause, time_s=float(sim.time), position_m=float(sim.position),
                                message=message)  # fmt: skip
        if n:
            safety_cause, stats = self.safety.update(self._fy[:n], self._fz[:n], self._start_m)
            hunting, indicator = self.hunting.update(self._facc[:n])
            if cause is None and safety_cause is not None:
                cause, message = safety_cause, safety_cause.message
        stopped = cause in ("derailed", "diverged")  # the kernel stopped inside the step
        if not stopped:
            obs_now, clipped = self._measure()
            if not np.all(np.isfinite(obs_now)):
                message, stopped = "non-finite observation", True
                cause = Termination("diverged", time_s=float(sim.time),
                                    position_m=float(sim.position), message=message)  # fmt: skip
        if stopped:
            obs, clipped = self._last_obs.copy(), 0
        else:
            self._buffer.append(obs_now)
            del self._buffer[0]
            obs = self._buffer[0].copy()
        terminated = cause is not None
        truncated = not terminated and self._steps >= self.episode_steps
        self._done = terminated or truncated
        self._last_obs = obs
        terms = self._reward_terms(n, stats, terminated)
        reward = float(sum(terms.values()))
        self._record_history()
        info = {
            "reward_terms": terms,
            "termination": cause,
            "termination_message": message,
            "time_s": float(sim.time),
            "position_m": float(sim.position),
            "speed_kmh": self.episode_speed * 3.6,
            "yq_max": stats.get("yq_max", 0.0),
            "yq_abs_max": stats.get("yq_abs_max", 0.0),
            "dq_q_max": stats.get("dq_q_max", 0.0),
            "sum_y_max_n": stats.get("sum_y_max_n", 0.0),
            "derailment_quotient_2m_max": stats.get("derailment_quotient_2m_max", 0.0),
            "unloading_ratio_max": stats.get("unloading_ratio_max", 0.0),
            "axle_lateral_force_sum_2m_max_n": stats.get("axle_lateral_force_sum_2m_max_n", 0.0),
            "lift_off_load_fraction_min": stats.get("lift_off_load_fraction_min", 1.0),
            "safety_utilisation": stats.get("safety_utilisation", 0.0),
            "lateral_force_max_n": stats.get("lateral_force_max_n", 0.0),
            "lateral_force_rms_n": stats.get("lateral_force_rms_n", 0.0),
            "hunting": hunting,
            "hunting_indicator": indicator,
            "frame_lateral_acc": self._facc[:n].mean(axis=0) if n else np.zeros(2),
            "frame_acc_peak": float(np.abs(self._facc[:n]).max()) if n else 0.0,
            "actuator_force_n": self.actuators.force.copy(),
            "action_clipped": self._action_clipped,
            "obs_clipped": clipped,
        }
        if self.render_mode == "human" and self._renderer.human_due():
            self.render()
        return obs, reward, terminated, truncated, info

    def _reward_terms(self, n: int, stats: dict, terminated: bool) -> dict[str, float]:
        w = self._weights
        if n:
            q0 = self.static_wheel_load
            lateral = _mean((self._fy[:n] / q0) ** 2)
            frame = _mean((self._facc[:n] / FRAME_ACC_SCALE) ** 2)
            wheelset = _mean((self._wsy[:n] / WHEELSET_LATERAL_SCALE) ** 2)
            effort = _mean((self._force[:n] / self.force_limit) ** 2)
            margin = (stats["safety_utilisation"] - 0.5) / 0.5
            safety = min(4.0, max(0.0, margin)) ** 2
        else:
            lateral = frame = wheelset = effort = safety = 0.0
        return {
            "alive": 0.0 if terminated else w["alive"],
            "lateral_force": -w["lateral_force"] * lateral,
            "frame_acceleration": -w["frame_acceleration"] * frame,
            "wheelset_lateral": -w["wheelset_lateral"] * wheelset,
            "effort": -w["effort"] * effort,
            "safety": -w["safety"] * safety,
            "termination": -w["termination"] if terminated else 0.0,
        }

    # --- rendering ----------------------------------------------------------------------------
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: pass render_mode='rgb_array'")
            return None
        title = (f"{self.scenario.name}, {self.episode_speed * 3.6:.0f} km/h, "
                 f"{self.scenario.track.model} track, mode {self.config.mode}")  # fmt: skip
        if self.render_mode == "rgb_array":
            return self._renderer.image(self.history, title)
        if R.display_available():
            self._window.show(self._renderer.image(self.history, title))
        return None

    def close(self):
        if self._window is not None:
            self._window.close()

    def __repr__(self) -> str:
        return f"<YawDamperEnv scenario={self.scenario.name!r} mode={self.config.mode!r}>"
