"""The environment's options: one frozen, validated :class:`EnvConfig`.

``YawDamperEnv(config={...}, **kwargs)`` and ``gymnasium.make("vtenv/YawDamper-v0", ...)`` take
the same keys, either as keyword arguments or in a ``config=`` mapping (keyword arguments win
over the mapping). An unknown key is an error that names it. Every key, with its unit and
default, is in the :class:`EnvConfig` docstring (and in ``vtenv/env/README.md``).

Keys left at ``None`` take the scenario's value (``configs/scenarios/<scenario>.yaml``): the
scenario says which car runs on which track at which speed; the environment's keys change one
thing at a time.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from vtenv.config.scenario import (
    MAX_SPEED_KMH,
    SCENARIO_DIR,
    TRACK_MODELS,
    IrregularityConfig,
    Scenario,
    check_speed,
    load_scenario,
    validate,
)
from vtenv.physics.track import irregularity as IR

MODES = ("hybrid", "active")
ACTUATOR_COUNTS = (2, 4)
REWARD_TERMS = (
    "alive",
    "lateral_force",
    "frame_acceleration",
    "wheelset_lateral",
    "effort",
    "safety",
    "termination",
)


def _number(key: str, value: Any, *, positive: bool = True, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{key} = {value!r}: expected a number")
    value = float(value)
    ok = math.isfinite(value) and (value > 0.0 or (allow_zero and value == 0.0) or not positive)
    if not ok:
        expected = ">= 0" if allow_zero else "> 0" if positive else "finite"
        raise ValueError(f"{key} = {value!r}: expected a finite number {expected}")
    return value


def _integer(key: str, value: Any, minimum: int = 0) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ValueError(f"{key} = {value!r}: expected an integer >= {minimum}")
    return int(value)


def check_seed(seed: Any, key: str = "reset seed") -> int | None:
    """A reset seed as an int (None stays None); ValueError naming it otherwise. Checked before
    an environment changes any state: numpy's SeedSequence and gymnasium take no negative seed."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise ValueError(f"{key} = {seed!r}: expected None or an integer >= 0")
    return int(seed)


def _pair(key: str, value: Any) -> tuple[float, float]:
    if isinstance(value, str) or not hasattr(value, "__len__") or len(value) != 2:
        raise ValueError(f"{key} = {value!r}: expected two numbers [low, high]")
    lo, hi = (_number(f"{key}[{i}]", v, positive=False) for i, v in enumerate(value))
    return lo, hi


@dataclass(frozen=True)
class EnvConfig:
    """Options of ``vtenv/YawDamper-v0`` (keyword arguments or ``config=`` keys).

    "scen." = the scenario file's value. Longer explanations: ``vtenv/env/README.md``.

    | key | unit | default | meaning |
    |---|---|---|---|
    | scenario | - | "tangent_worn_wheels" | name (configs/scenarios) or path of a scenario |
    | vehicle | - | scen. | built-in vehicle name or vehicle YAML path |
    | track | - | scen. | "flexible", "lumped", "rigid" (see the README's track coupling); |
    |  |  |  | the default scenario's is "flexible" |
    | speed_kmh | km/h | scen. | fixed forward speed, 0 < v <= 600 |
    | speed_range_kmh | km/h | none | [low, high], drawn uniformly per episode (reset seed) |
    | irregularity_spectrum | - | scen. | name in ``irregularity.SPECTRA``; "none": perfect track |
    | irregularity_scale | - | scen. | amplitude factor on the realisation (level) |
    | irregularity_band_m | m | scen. | [shortest, longest] wavelength generated |
    | irregularity_fade_m | m | 20.0 | cos^2 fade-in length of the irregularity ahead of the car |
    | wheel_profile | - | vehicle's | "S1002", "LMA", "cone:<slope>" or a profile file |
    | conicity | - | none | worn-wheel stand-in: conical tread of this slope, cone:<x> |
    | back_to_back_m | m | vehicle's | wheelset back-to-back distance |
    | friction | - | scen. | wheel-rail friction coefficient, 0 < mu <= 1 |
    | episode_length_s | s | scen. duration_s | simulated time of an episode, then truncated |
    | control_rate_hz | Hz | 100 | agent steps per second; 1/(rate dt) an integer |
    | dt_s | s | scen. (1e-4) | physics step (Zhai's method); "auto": the step rule's |
    | actuator_update_hz | Hz | 1000 | actuator model and safety monitors' rate |
    | mode | - | "hybrid" | "hybrid": passive yaw dampers kept; "active": removed |
    | actuators | - | 4 | 4: 1L, 1R, 2L, 2R; 2: per bogie, +F left and -F right |
    | force_limit_n | N | 15000 | actuator force at action +-1, and its saturation |
    | actuator_bandwidth_hz | Hz | 8.0 | first-order lag corner frequency, tau = 1/(2 pi f) |
    | actuator_rate_limit_n_s | N/s | 500000 | force slew-rate limit (15 kN in 30 ms) |
    | initial_lateral_mm | mm | 2.0 | each wheelset starts shifted by U(-a, a) (reset seed) |
    | start_m | m | scen. | track position of the car centre at t = 0 |
    | observation_noise | - | 0.0 | noise std / nominal range: a number or {channel: value} |
    | observation_delay_steps | steps | 0 | sensor delay; [low, high]: drawn per episode |
    | back_to_back_range_m | m | none | [low, high]: back-to-back drawn per episode (wheel wear) |
    | conicity_range | - | none | [low, high]: cone slope drawn per episode |
    | friction_range | - | none | [low, high]: wheel-rail friction drawn per episode |
    | irregularity_scale_range | - | none | [low, high]: irregularity level drawn per episode |
    | irregularity_spectra | - | none | [names]: spectrum drawn per episode ("none" allowed) |
    | actuator_bandwidth_range_hz | Hz | none | [low, high]: lag corner, log-uniform per episode |
    | observation_noise_range | - | none | [low, high]: noise std / nominal drawn per episode |
    | full_state | - | false | observe q, qd (70) and actuator forces (4) instead |
    | hunting_window_s | s | 1.0 | window of the hunting indicator |
    | yq_limit | - | 0.8 | (Y/Q)_2m limit (EN 14363, R >= 250 m) |
    | flange_climb_yq | - | None | (Y/Q)_2m of flange climbing; None: Nadal (flange angle, mu) |
    | flange_climb_window_s | s | None | removed (issue 13: the 2 m window); a value is an error |
    | unloading_ratio_limit | - | 0.6 | dQ/Q_2m limit (EN 14363's quasi-static dQ/Q0) |
    | track_shift_force_limit_n | N | None | (Sum Y)_2m limit; None: Prud'homme |
    | lift_off_fraction | - | 0.1 | lift-off: Q < this share of Q0 over a whole window (0: off) |
    | safety_window_m | m | 2.0 | sliding-mean window of every criterion (EN 14363's 2 m) |
    | safety_filter_hz | Hz | 20.0 | low-pass of the wheel forces before the windows (EN 14363) |
    | safety_settle_s | s | 0.1 | criteria not judged this long after a reset (start-up bounce) |
    | reward_alive | - | 1.0 | weight: per-step survival bonus |
    | reward_lateral_force | - | 1.0 | weight: mean (wheel lateral force / static load)^2 |
    | reward_frame_acceleration | - | 0.5 | weight: mean (frame lateral acc. / 8 m/s^2)^2 |
    | reward_wheelset_lateral | - | 0.1 | weight: mean (wheelset lateral / 3 mm)^2 |
    | reward_effort | - | 0.05 | weight: mean (actuator force / force_limit_n)^2 |
    | reward_safety | - | 1.0 | weight: squared Y/Q margin used beyond half the limit |
    | reward_termination | - | 50.0 | penalty on a terminating step |
    """

    scenario: str = "tangent_worn_wheels"
    vehicle: str | None = None
    track: str | None = None  # the scenario's track.model (the default scenario's: flexible)
    speed_kmh: float | None = None
    speed_range_kmh: tuple[float, float] | None = None
    irregularity_spectrum: str | None = None
    irregularity_scale: float | None = None
    irregularity_band_m: tuple[float, float] | None = None
    irregularity_fade_m: float = 20.0
    wheel_profile: str | None = None
    conicity: float | None = None
    back_to_back_m: float | None = None
    friction: float | None = None
    episode_length_s: float | None = None
    control_rate_hz: float = 100.0
    dt_s: float | str | None = None
    actuator_update_hz: float = 1000.0
    mode: str = "hybrid"
    actuators: int = 4
    force_limit_n: float = 15.0e3
    actuator_bandwidth_hz: float = 8.0
    actuator_rate_limit_n_s: float = 500.0e3
    initial_lateral_mm: float = 2.0
    start_m: float | None = None
    observation_noise: float | dict | None = 0.0
    observation_delay_steps: int | tuple[int, int] = 0
    # domain randomisation per episode (vtenv/env/domain.py)
    back_to_back_range_m: tuple[float, float] | None = None
    conicity_range: tuple[float, float] | None = None
    friction_range: tuple[float, float] | None = None
    irregularity_scale_range: tuple[float, float] | None = None
    irregularity_spectra: tuple[str, ...] | None = None
    actuator_bandwidth_range_hz: tuple[float, float] | None = None
    observation_noise_range: tuple[float, float] | None = None
    full_state: bool = False
    hunting_window_s: float = 1.0
    yq_limit: float = 0.8
    flange_climb_yq: float | None = None  # Nadal's limit at the flange angle and friction
    flange_climb_window_s: float | None = None  # removed: the 2 m window applies (issue 13)
    unloading_ratio_limit: float = 0.6
    track_shift_force_limit_n: float | None = None  # Prud'homme
    lift_off_fraction: float = 0.1
    safety_window_m: float = 2.0
    safety_filter_hz: float = 20.0
    safety_settle_s: float = 0.1
    reward_alive: float = 1.0
    reward_lateral_force: float = 1.0
    reward_frame_acceleration: float = 0.5
    reward_wheelset_lateral: float = 0.1
    reward_effort: float = 0.05
    reward_safety: float = 1.0
    reward_termination: float = 50.0

    # --- construction ------------------------------------------------------------------------
    @classmethod
    def keys(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    @classmethod
    def from_mapping(cls, config: Any = None, **kwargs) -> EnvConfig:
        """From a ``config`` mapping (or an EnvConfig) updated by keyword arguments."""
        if config is None:
            data: dict = {}
        elif isinstance(config, EnvConfig):
            data = dataclasses.asdict(config)
        elif isinstance(config, dict):
            data = dict(config)
        else:
            raise ValueError(f"config = {config!r}: expected a mapping of option keys")
        data.update(kwargs)
        names = cls.keys()
        for key in data:
            if key not in names:
                raise ValueError(
                    f"unknown config key {key!r} for vtenv/YawDamper-v0: expected one of "
                    f"{sorted(names)}"
                )
        return cls(**data)

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        if not isinstance(self.scenario, str | Path):
            raise ValueError(f"scenario = {self.scenario!r}: expected a scenario name or path")
        set_("scenario", str(self.scenario))
        for key in ("vehicle", "wheel_profile", "irregularity_spectrum"):
            value = getattr(self, key)
            if value is not None and not isinstance(value, str | Path):
                raise ValueError(f"{key} = {value!r}: expected text")
            if value is not None:
                set_(key, str(value))
        if self.track is not None and self.track not in TRACK_MODELS:
            raise ValueError(f"track = {self.track!r}: expected one of {TRACK_MODELS}")
        if self.speed_kmh is not None and self.speed_range_kmh is not None:
            raise ValueError("give speed_kmh or speed_range_kmh, not both")
        if self.speed_kmh is not None:
            set_("speed_kmh", _number("speed_kmh", self.speed_kmh))
            check_speed("speed_kmh", self.speed_kmh)
        if self.speed_range_kmh is not None:
            lo, hi = _pair("speed_range_kmh", self.speed_range_kmh)
            if not (0.0 < lo <= hi <= MAX_SPEED_KMH):
                raise ValueError(
                    f"speed_range_kmh = {self.speed_range_kmh!r}: expected 0 < low <= high <= "
                    f"{MAX_SPEED_KMH:g} (km/h)"
                )
            set_("speed_range_kmh", (lo, hi))
        if self.irregularity_spectrum is not None and self.irregularity_spectrum != "none":
            IR.get_spectrum(self.irregularity_spectrum)  # raises naming the valid ones
        if self.irregularity_scale is not None:
            set_("irregularity_scale", _number("irregularity_scale", self.irregularity_scale))
        if self.irregularity_band_m is not None:
            lo, hi = _pair("irregularity_band_m", self.irregularity_band_m)
            if not (0.0 < lo < hi):
                raise ValueError(f"irregularity_band_m = {(lo, hi)}: expected 0 < min < max (m)")
            set_("irregularity_band_m", (lo, hi))
        set_("irregularity_fade_m", _number("irregularity_fade_m", self.irregularity_fade_m,
                                            allow_zero=True))  # fmt: skip
        if self.wheel_profile is not None and self.conicity is not None:
            raise ValueError("give wheel_profile or conicity, not both")
        if self.conicity is not None:
            c = _number("conicity", self.conicity)
            if c > 0.5:
                raise ValueError(f"conicity = {c!r}: expected 0 < conicity <= 0.5 (cone slope)")
            set_("conicity", c)
        for key in ("back_to_back_m", "friction", "episode_length_s", "dt_s", "start_m"):
            value = getattr(self, key)
            if value is not None and not (key == "dt_s" and value == "auto"):
                set_(key, _number(key, value, positive=key != "start_m"))
        if self.friction is not None and self.friction > 1.0:
            raise ValueError(f"friction = {self.friction!r}: expected 0 < mu <= 1")
        for key in ("control_rate_hz", "actuator_update_hz", "force_limit_n",
                    "actuator_bandwidth_hz", "actuator_rate_limit_n_s", "hunting_window_s",
                    "yq_limit", "unloading_ratio_limit", "safety_window_m",
                    "safety_filter_hz"):  # fmt: skip
            set_(key, _number(key, getattr(self, key)))
        for key in ("flange_climb_yq", "track_shift_force_limit_n"):
            if getattr(self, key) is not None:
                set_(key, _number(key, getattr(self, key)))
        set_("safety_settle_s", _number("safety_settle_s", self.safety_settle_s, allow_zero=True))
        if not self.safety_filter_hz < 0.5 * self.actuator_update_hz:
            raise ValueError(
                f"safety_filter_hz = {self.safety_filter_hz!r}: expected below half the "
                f"actuator_update_hz ({0.5 * self.actuator_update_hz:g} Hz)"
            )
        if self.flange_climb_window_s is not None:
            raise ValueError(
                f"flange_climb_window_s = {self.flange_climb_window_s!r}: no longer an option "
                "(issue 13: flange climbing is judged on the 2 m sliding mean of Y/Q, "
                "safety_window_m, against flange_climb_yq); expected it left out"
            )
        set_("initial_lateral_mm", _number("initial_lateral_mm", self.initial_lateral_mm,
                                           allow_zero=True))  # fmt: skip
        lf = _number("lift_off_fraction", self.lift_off_fraction, allow_zero=True)
        if lf >= 1.0:
            raise ValueError(f"lift_off_fraction = {lf!r}: expected 0 <= fraction < 1")
        set_("lift_off_fraction", lf)
        if self.mode not in MODES:
            raise ValueError(f"mode = {self.mode!r}: expected one of {MODES}")
        if self.actuators not in ACTUATOR_COUNTS or isinstance(self.actuators, bool):
            raise ValueError(f"actuators = {self.actuators!r}: expected one of {ACTUATOR_COUNTS}")
        set_("actuators", int(self.actuators))
        noise = self.observation_noise
        if noise is None:
            noise = 0.0
        if isinstance(noise, dict):
            set_("observation_noise", {str(k): _number(f"observation_noise[{k!r}]", v,
                                                       allow_zero=True)
                                       for k, v in noise.items()})  # fmt: skip
        else:
            set_("observation_noise", _number("observation_noise", noise, allow_zero=True))
        delay = self.observation_delay_steps
        if isinstance(delay, list | tuple):
            if len(delay) != 2:
                raise ValueError(
                    f"observation_delay_steps = {delay!r}: expected an integer or [low, high]"
                )
            lo = _integer("observation_delay_steps[0]", delay[0])
            hi = _integer("observation_delay_steps[1]", delay[1])
            if hi < lo:
                raise ValueError(f"observation_delay_steps = {delay!r}: expected low <= high")
            set_("observation_delay_steps", (lo, hi))
        else:
            set_("observation_delay_steps", _integer("observation_delay_steps", delay))
        self._check_domain(set_)
        if not isinstance(self.full_state, bool):
            raise ValueError(f"full_state = {self.full_state!r}: expected true or false")
        for term in REWARD_TERMS:
            key = f"reward_{term}"
            set_(key, _number(key, getattr(self, key), allow_zero=True))
        if self.dt_s not in (None, "auto") and self.dt_s > 1.0e-3:
            raise ValueError(f"dt_s = {self.dt_s!r}: expected 0 < dt <= 1e-3 s (about 1e-4)")

    def _check_domain(self, set_) -> None:
        """The randomisation keys (vtenv/env/domain.py): ranges valid, none given together with
        the fixed key it replaces (or a wheel profile, for the two wheel-wear keys)."""
        from vtenv.env import domain as D

        for key in D.DOMAIN_KEYS:
            value = getattr(self, key)
            if value is None:
                continue
            fixed = D.REPLACES[key]
            given = getattr(self, fixed)
            if given != _DEFAULTS[fixed]:  # a fixed key left at its default is not given
                raise ValueError(f"give {key} or {fixed}, not both ({fixed} = {given!r})")
            if key in ("back_to_back_range_m", "conicity_range") and self.wheel_profile:
                raise ValueError(f"give {key} or wheel_profile, not both")
            if key == "irregularity_spectra":
                set_(key, D.check_spectra(value))
            else:
                set_(key, D.check_range(key, value))

    # --- derived -----------------------------------------------------------------------------
    @property
    def reward_weights(self) -> dict[str, float]:
        return {term: getattr(self, f"reward_{term}") for term in REWARD_TERMS}

    def resolve_scenario(self) -> Scenario:
        """The scenario file with this configuration's overrides applied (validated)."""
        path = Path(self.scenario)
        if not path.is_file() and not (SCENARIO_DIR / f"{self.scenario}.yaml").is_file():
            built_in = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))
            raise ValueError(
                f"scenario = {self.scenario!r}: not a file and not a built-in scenario {built_in}"
            )
        scenario = load_scenario(self.scenario)
        changes: dict[str, Any] = {}
        if self.vehicle is not None:
            changes["vehicle"] = self.vehicle
        overrides = dict(scenario.vehicle_overrides or {})
        if self.wheel_profile is not None:
            overrides["wheel_profile"] = self.wheel_profile
        if self.conicity is not None:
            from vtenv.env.domain import cone_profile

            overrides["wheel_profile"] = cone_profile(self.conicity)
        if self.back_to_back_m is not None:
            overrides["back_to_back"] = self.back_to_back_m
        if overrides:
            changes["vehicle_overrides"] = overrides
        if self.speed_kmh is not None:
            changes["speed_kmh"] = self.speed_kmh
        elif self.speed_range_kmh is not None:
            changes["speed_kmh"] = self.speed_range_kmh[1]
        if self.episode_length_s is not None:
            changes["duration_s"] = self.episode_length_s
        if self.dt_s == "auto":
            changes["dt_s"] = self.dt_s  # the step rule's step, chosen by the environment
        elif self.dt_s is not None:
            changes["dt_s"] = self.dt_s
            # the scenario's record rate is for `vtenv simulate`; keep it valid for this dt
            changes["record_rate_hz"] = 1.0 / self.dt_s
        if self.friction is not None:
            changes["contact"] = dataclasses.replace(scenario.contact, friction=self.friction)
        track = scenario.track
        if self.track is not None:
            track = dataclasses.replace(track, model=self.track)
        if self.start_m is not None:
            track = dataclasses.replace(track, start_m=self.start_m)
        changes["track"] = track
        irr = scenario.irregularity
        if self.irregularity_spectrum is not None:
            spectrum = None if self.irregularity_spectrum == "none" else self.irregularity_spectrum
            irr = IrregularityConfig(spectrum=spectrum, band_m=irr.band_m if spectrum else None,
                                     seed=irr.seed, scale=irr.scale)  # fmt: skip
        if self.irregularity_band_m is not None:
            irr = dataclasses.replace(irr, band_m=self.irregularity_band_m)
        if self.irregularity_scale is not None:
            irr = dataclasses.replace(irr, scale=self.irregularity_scale)
        if irr.csv is not None:
            raise ValueError(
                f"scenario {scenario.name!r}: a measured irregularity (csv) cannot be redrawn "
                "per episode; use a spectrum or irregularity_spectrum='none'"
            )
        changes["irregularity"] = irr
        try:
            resolved = dataclasses.replace(scenario, **changes)
            validate(resolved)
        except ValueError as error:
            raise ValueError(f"scenario {scenario.name!r} with the environment's options: "
                             f"{error}") from None  # fmt: skip
        return resolved


#: Each key's default (what "not given" is for a fixed key a randomisation key replaces).
_DEFAULTS = {f.name: f.default for f in fields(EnvConfig)}
