"""Per-episode domain randomisation of ``vtenv/YawDamper-v0``: what a controller must transfer over.

A yaw-damper controller trained on one wheel, one friction and one track quality meets others in
service. Each key below, when given, replaces its fixed counterpart (:class:`~vtenv.env.config.
EnvConfig`) by a value drawn at every reset from the reset's seed (its own child of the episode's
``SeedSequence``, so that adding a key never changes the others' draws, nor the irregularity,
perturbation, speed and sensor streams of an episode without randomisation):

| key | unit | replaces | draw |
|---|---|---|---|
| back_to_back_range_m | m | back_to_back_m | uniform on [low, high], rounded to 0.1 mm |
| conicity_range | - | conicity | cone slope uniform on [low, high], rounded to 0.001 |
| friction_range | - | friction | uniform on [low, high] |
| irregularity_scale_range | - | irregularity_scale | uniform on [low, high] |
| irregularity_spectra | - | irregularity_spectrum | one of the names, equally likely |
| actuator_bandwidth_range_hz | Hz | actuator_bandwidth_hz | log-uniform on [low, high] |
| observation_noise_range | - | observation_noise | every channel's std / nominal, uniform |

Wheel wear changes the equivalent conicity. With S1002 wheels on UIC60 1:40 the back-to-back
distance sets it (the default scenario's 1.360 m gives 0.38 / 0.23 / 0.19 at 1 / 2 / 3 mm
amplitude, the high small-amplitude conicity of worn treads: configs/scenarios/
tangent_worn_wheels.yaml); ``conicity_range`` uses the cone stand-in instead (no flange).
Back-to-back and cone slope are rounded so that the mounted pairs (~0.1-0.3 s each) are cached
(``vtenv.physics.simulator.mounted_pair``) rather than rebuilt at every reset. A new pair or
friction recomputes the car's static equilibrium on its track at that reset (ms on rigid and
lumped track, about a second on the flexible one) and the running-safety limits (Nadal's limit
depends on both). The batched environment shares one pair, friction and actuator law between its
cars and refuses the keys that change them (``BATCH_UNSUPPORTED``); training uses SB3's vector
environments of single environments, which take every key.

The episode's drawn values are in the reset's ``info["domain"]`` and in ``env.episode_domain``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

#: The randomisation keys, in the order their SeedSequence children are spawned (append only:
#: a new key at the end leaves every earlier key's draws unchanged).
DOMAIN_KEYS = (
    "back_to_back_range_m",
    "conicity_range",
    "friction_range",
    "irregularity_scale_range",
    "irregularity_spectra",
    "actuator_bandwidth_range_hz",
    "observation_noise_range",
)
#: The fixed key each randomisation key replaces (giving both is an error).
REPLACES = {
    "back_to_back_range_m": "back_to_back_m",
    "conicity_range": "conicity",
    "friction_range": "friction",
    "irregularity_scale_range": "irregularity_scale",
    "irregularity_spectra": "irregularity_spectrum",
    "actuator_bandwidth_range_hz": "actuator_bandwidth_hz",
    "observation_noise_range": "observation_noise",
}
#: Keys the batched environment cannot take (its cars share the pair, friction and actuators).
BATCH_UNSUPPORTED = (
    "back_to_back_range_m",
    "conicity_range",
    "friction_range",
    "actuator_bandwidth_range_hz",
)
#: (low, high) bounds each range must lie in, and whether its low end may be 0.
RANGE_BOUNDS = {
    "back_to_back_range_m": (1.30, 1.40, False),
    "conicity_range": (0.0, 0.5, False),
    "friction_range": (0.0, 1.0, False),
    "irregularity_scale_range": (0.0, 10.0, True),
    "actuator_bandwidth_range_hz": (0.0, 500.0, False),
    "observation_noise_range": (0.0, 1.0, True),
}
BACK_TO_BACK_STEP_M = 1.0e-4
CONICITY_STEP = 1.0e-3


@dataclass(frozen=True)
class EpisodeDomain:
    """The randomised values of one episode; None where the key is not randomised."""

    back_to_back_m: float | None = None
    conicity: float | None = None
    friction: float | None = None
    irregularity_scale: float | None = None
    irregularity_spectrum: str | None = None
    actuator_bandwidth_hz: float | None = None
    observation_noise: float | None = None

    def as_dict(self) -> dict:
        """The drawn values only (the keys randomised)."""
        return {k: v for k, v in asdict(self).items() if v is not None}


def cone_profile(slope: float) -> str:
    """The wheel-profile name of the conical stand-in of slope ``slope`` (``conicity``)."""
    return f"cone:{slope:g}"


def check_range(key: str, value) -> tuple[float, float]:
    """``value`` as a validated (low, high) of randomisation key ``key``; errors name both."""
    low_bound, high_bound, zero_ok = RANGE_BOUNDS[key]
    if not (isinstance(value, list | tuple) and len(value) == 2):
        raise ValueError(f"{key} = {value!r}: expected [low, high]")
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{key} = {value!r}: expected [low, high], two numbers") from None
    low_ok = lo >= low_bound if zero_ok else lo > low_bound
    if not (math.isfinite(lo) and math.isfinite(hi) and low_ok and lo <= hi <= high_bound):
        sign = "<=" if zero_ok else "<"
        raise ValueError(
            f"{key} = {value!r}: expected {low_bound:g} {sign} low <= high <= {high_bound:g}"
        )
    return lo, hi


def check_spectra(value) -> tuple[str, ...]:
    """``irregularity_spectra`` as a validated tuple of spectrum names ("none": perfect track)."""
    from vtenv.physics.track import irregularity as IR

    if isinstance(value, str) or not isinstance(value, list | tuple) or len(value) == 0:
        raise ValueError(
            f"irregularity_spectra = {value!r}: expected a list of one or more spectrum names "
            f"from {sorted(IR.SPECTRA)} or 'none'"
        )
    names = []
    for name in value:
        if not isinstance(name, str):
            raise ValueError(f"irregularity_spectra: {name!r} is not a spectrum name")
        if name != "none":
            try:
                IR.get_spectrum(name)
            except ValueError as error:
                raise ValueError(f"irregularity_spectra: {error}") from None
        names.append(name)
    return tuple(names)


def _rounded(x: float, step: float, lo: float, hi: float) -> float:
    """``x`` on the grid of ``step``, kept inside [lo, hi] (the grid point nearest within)."""
    value = round(x / step) * step
    if value < lo - 1e-12:
        value += step
    if value > hi + 1e-12:
        value -= step
    return float(min(max(round(value, 10), lo), hi))


class DomainRandomisation:
    """The episode draws of an :class:`~vtenv.env.config.EnvConfig`'s randomisation keys."""

    def __init__(self, config):
        self.ranges = {key: getattr(config, key) for key in DOMAIN_KEYS}
        self.active = tuple(key for key, value in self.ranges.items() if value is not None)

    def draw(self, seed_seq: np.random.SeedSequence) -> EpisodeDomain:
        """This episode's values from its randomisation child ``seed_seq``."""
        children = dict(zip(DOMAIN_KEYS, seed_seq.spawn(len(DOMAIN_KEYS)), strict=True))
        values: dict = {}
        for key in self.active:
            rng = np.random.default_rng(children[key])
            spec = self.ranges[key]
            if key == "irregularity_spectra":
                values["irregularity_spectrum"] = spec[int(rng.integers(len(spec)))]
                continue
            lo, hi = spec
            if key == "actuator_bandwidth_range_hz":  # a corner frequency: log-uniform
                x = math.exp(rng.uniform(math.log(lo), math.log(hi))) if hi > lo else lo
            else:
                x = float(rng.uniform(lo, hi)) if hi > lo else lo
            if key == "back_to_back_range_m":
                x = _rounded(x, BACK_TO_BACK_STEP_M, lo, hi)
            elif key == "conicity_range":
                x = _rounded(x, CONICITY_STEP, lo, hi)
            values[REPLACES[key]] = float(x)
        return EpisodeDomain(**values)
