"""Nonlinear critical speed on tangent, perfect track, by bisection on the decay of a perturbation.

Method (:func:`critical_speed`):

1. **Trial** at speed V (:func:`hunting_trial`): the car starts from its static equilibrium on
   tangent track without irregularity, with every wheelset shifted laterally by
   ``perturbation_mm`` (default 5 mm, about the flange clearance, so a large-amplitude limit
   cycle is reached where one exists), and runs ``duration_s`` (default 5 s). Wheelset 1's
   lateral amplitude A (half peak-to-peak, ``metrics.limit_cycle_amplitude``) is taken over the
   last ``window_s`` (1 s) and over the ``window_s`` before it (A_prev).
2. **Criterion**: the trial is *hunting* (a limit cycle) when A >= ``threshold_mm`` (0.2 mm) and
   the oscillation is not dying out, A >= ``sustain_ratio`` * A_prev (0.9: it lost less than 10 %
   in the last second). A decayed perturbation is at ~1e-3 mm after 5 s; the smallest limit
   cycles found (Manchester vehicle 1 just above its critical speed) are ~0.55 mm. A run that
   diverges counts as hunting.
3. **Bisection** (:func:`bisect_critical_speed`) between ``low_kmh`` and ``high_kmh``: the high
   end is tried first (stable there: the critical speed is above the range), then the low end
   (hunting there: below the range), then the midpoint of the bracket until it is at most
   ``tolerance_kmh`` wide: 2 + ceil(log2((high - low) / tolerance)) trials (10 for the defaults
   100-500 km/h, 2 km/h).
4. **Result**: the critical speed is the midpoint of the final bracket (highest stable, lowest
   hunting speed tried); the limit cycle reported is that of the lowest hunting trial (amplitude
   A and its dominant frequency over the last 2 windows).

This finds the speed above which a *large* perturbation no longer decays, i.e. the nonlinear
critical speed (the lower end of the limit-cycle branch) when that branch is reached from the
chosen perturbation; the linear (Hopf) critical speed can be higher for a subcritical
bifurcation. Trials are independent runs (no hysteresis from a speed ramp).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vtenv import metrics
from vtenv.physics.profiles import mounted_inclination
from vtenv.physics.vehicle import layout as V

LOW_KMH = 100.0
HIGH_KMH = 500.0
TOLERANCE_KMH = 2.0
PERTURBATION_MM = 5.0
DURATION_S = 5.0
WINDOW_S = 1.0
THRESHOLD_MM = 0.2
SUSTAIN_RATIO = 0.9
RECORD_RATE_HZ = 500.0


@dataclass(frozen=True)
class Trial:
    """One run at ``speed_kmh``: wheelset-1 lateral amplitude (mm) over the last window and the
    window before it, the dominant frequency (Hz, None for a decayed or diverged run)."""

    speed_kmh: float
    hunting: bool
    amplitude_mm: float
    previous_amplitude_mm: float = math.nan
    frequency_hz: float | None = None
    diverged: bool = False
    wall_s: float = 0.0
    message: str = ""

    def to_dict(self) -> dict:
        out = dataclasses.asdict(self)
        for key, value in out.items():
            if isinstance(value, float) and not math.isfinite(value):
                out[key] = None
        return out


@dataclass(frozen=True)
class CriticalSpeedResult:
    """Outcome of :func:`critical_speed` (speeds km/h, amplitudes mm).

    ``status``: "bracketed" (critical speed within [low, high]), "above_high" (stable at the
    high end: ``critical_speed_kmh`` None, the critical speed is above ``high_kmh``) or
    "below_low" (hunting at the low end). ``stable_kmh`` / ``hunting_kmh``: the final bracket
    (highest stable and lowest hunting speed tried).
    """

    status: str
    critical_speed_kmh: float | None
    stable_kmh: float | None
    hunting_kmh: float | None
    limit_cycle_amplitude_mm: float | None
    limit_cycle_frequency_hz: float | None
    trials: tuple[Trial, ...]
    vehicle: str
    wheel_profile: str
    rail_profile: str
    rail_inclination: str
    low_kmh: float
    high_kmh: float
    tolerance_kmh: float
    perturbation_mm: float
    duration_s: float
    window_s: float
    threshold_mm: float
    sustain_ratio: float
    yaw_dampers_removed: bool = False
    wall_s: float = 0.0
    meta: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON-ready mapping (``critical_speed.json``)."""
        out = {
            f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "trials"
        }
        out["trials"] = [t.to_dict() for t in self.trials]
        out["method"] = (
            f"bisection between {self.low_kmh:g} and {self.high_kmh:g} km/h to "
            f"{self.tolerance_kmh:g} km/h; trial: tangent perfect track, all wheelsets shifted "
            f"{self.perturbation_mm:g} mm, {self.duration_s:g} s; hunting when wheelset 1's "
            f"lateral amplitude over the last {self.window_s:g} s is >= {self.threshold_mm:g} mm "
            f"and >= {self.sustain_ratio:g} x that of the {self.window_s:g} s before (or the "
            "run diverged); critical speed = midpoint of the final bracket"
        )
        return out

    def describe(self) -> str:
        """A few lines for the terminal."""
        head = (
            f"{self.vehicle} ({self.wheel_profile} / {self.rail_profile} {self.rail_inclination}"
            f"{', yaw dampers removed' if self.yaw_dampers_removed else ''}): "
        )
        if self.status == "above_high":
            return head + f"stable up to {self.high_kmh:g} km/h (critical speed above the range)"
        if self.status == "below_low":
            text = head + f"hunting already at {self.low_kmh:g} km/h (critical speed below it)"
        else:
            text = (
                head + f"critical speed {self.critical_speed_kmh:.1f} km/h (stable at "
                f"{self.stable_kmh:.1f}, hunting at {self.hunting_kmh:.1f} km/h)"
            )
        diverged = next(
            (t for t in self.trials if t.diverged and t.speed_kmh == self.hunting_kmh), None
        )
        if diverged is not None:
            text += f"\nthe run at {self.hunting_kmh:.1f} km/h diverged: {diverged.message}"
        if self.limit_cycle_amplitude_mm is not None:
            freq = self.limit_cycle_frequency_hz
            text += (
                f"\nlimit cycle at {self.hunting_kmh:.1f} km/h: wheelset 1 lateral amplitude "
                f"{self.limit_cycle_amplitude_mm:.2f} mm"
                + ("" if freq is None else f", {freq:.2f} Hz")
            )
        return text


def _check(low: float, high: float, tolerance: float) -> None:
    for name, value in (("low", low), ("high", high), ("tolerance", tolerance)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} = {value!r} km/h: expected a positive speed")
    if not low < high:
        raise ValueError(f"low = {low:g} km/h: expected below high = {high:g} km/h")


def bisect_critical_speed(
    evaluate: Callable[[float], Trial], low: float, high: float, tolerance: float
) -> tuple[str, float | None, float | None, list[Trial]]:
    """Bisection of a stable/hunting boundary: ``(status, stable, hunting, trials)``.

    ``evaluate(speed)`` returns a :class:`Trial` (only ``hunting`` is used). High first, then
    low, then midpoints until ``hunting - stable <= tolerance``. ``status`` "bracketed" (stable
    < critical <= hunting), "above_high" (stable = high, hunting None) or "below_low"
    (hunting = low, stable None). Assumes one boundary: stable below it, hunting above.
    """
    _check(low, high, tolerance)
    trials = [evaluate(float(high))]
    if not trials[-1].hunting:
        return "above_high", float(high), None, trials
    trials.append(evaluate(float(low)))
    if trials[-1].hunting:
        return "below_low", None, float(low), trials
    stable, hunting = float(low), float(high)
    while hunting - stable > tolerance:
        middle = 0.5 * (stable + hunting)
        trials.append(evaluate(middle))
        if trials[-1].hunting:
            hunting = middle
        else:
            stable = middle
    return "bracketed", stable, hunting, trials


def simulation_class(vehicle):
    """The simulator of a vehicle: FreightSimulation for a FreightWagon, else Simulation."""
    from vtenv.physics.freight.params import FreightWagon

    if isinstance(vehicle, FreightWagon):
        from vtenv.physics.freight.simulator import FreightSimulation

        return FreightSimulation
    from vtenv.physics.simulator import Simulation

    return Simulation


def new_simulation(vehicle, speed: float, *, contact=None, dt=1.0e-4, **options):
    """The vehicle's simulator at ``speed`` (m/s) and step ``dt`` (s), or, with ``dt = "auto"``
    (a scenario's ``dt_s: auto``), at the step rule's step for this car and speed
    (:mod:`vtenv.physics.step_rule`; passenger cars only, as in a scenario)."""
    from vtenv.config.scenario import AUTO_STEP, check_step_rule_covers

    auto = dt == AUTO_STEP
    if auto:
        check_step_rule_covers(vehicle)
    sim = simulation_class(vehicle)(vehicle, speed, contact=contact, dt=1.0e-4 if auto else dt,
                                    **options)  # fmt: skip
    if auto:
        sim.choose_step(RECORD_RATE_HZ)
    return sim


def hunting_trial(
    vehicle,
    speed_kmh: float,
    *,
    contact=None,
    dt: float = 1.0e-4,
    perturbation_mm: float = PERTURBATION_MM,
    duration_s: float = DURATION_S,
    window_s: float = WINDOW_S,
    threshold_mm: float = THRESHOLD_MM,
    sustain_ratio: float = SUSTAIN_RATIO,
    yaw_dampers: bool = True,
    pair=None,
) -> Trial:
    """One trial of the method (module docstring) at ``speed_kmh`` on tangent perfect track."""
    from vtenv.physics.simulator import SimulationDiverged

    started = time.perf_counter()
    sim = new_simulation(vehicle, speed_kmh / 3.6, contact=contact, dt=dt,
                         passive_yaw_dampers=yaw_dampers, pair=pair)  # fmt: skip
    for w in V.WHEELSETS:
        sim.perturb(w, V.LATERAL, perturbation_mm * 1e-3)
    try:
        res = sim.run(duration_s, record_rate=RECORD_RATE_HZ)
    except SimulationDiverged as exc:
        wall = time.perf_counter() - started
        return Trial(float(speed_kmh), True, math.nan, diverged=True, wall_s=wall, message=str(exc))
    y = res.dof(V.WHEELSET_1, V.LATERAL)
    t = res.t
    amplitude = metrics.limit_cycle_amplitude(y, t, window_s) * 1e3
    before = t < t[-1] - window_s
    previous = metrics.limit_cycle_amplitude(y[before], t[before], window_s) * 1e3
    hunting = amplitude >= threshold_mm and amplitude >= sustain_ratio * previous
    frequency = None
    if hunting:
        last = t >= t[-1] - 2.0 * window_s
        frequency = metrics.dominant_frequency(y[last], res.sample_rate, band=(0.2, 20.0))
    return Trial(
        speed_kmh=float(speed_kmh),
        hunting=bool(hunting),
        amplitude_mm=float(amplitude),
        previous_amplitude_mm=float(previous),
        frequency_hz=None if frequency is None else float(frequency),
        wall_s=time.perf_counter() - started,
    )


def critical_speed(
    vehicle,
    *,
    contact=None,
    dt: float = 1.0e-4,
    low_kmh: float = LOW_KMH,
    high_kmh: float = HIGH_KMH,
    tolerance_kmh: float = TOLERANCE_KMH,
    perturbation_mm: float = PERTURBATION_MM,
    duration_s: float = DURATION_S,
    window_s: float = WINDOW_S,
    threshold_mm: float = THRESHOLD_MM,
    sustain_ratio: float = SUSTAIN_RATIO,
    yaw_dampers: bool = True,
    on_trial: Callable[[Trial], None] | None = None,
) -> CriticalSpeedResult:
    """Nonlinear critical speed of ``vehicle`` (a PassengerCar or a FreightWagon) on tangent
    perfect track.

    See the module docstring for the method and its criteria; ``contact`` is a ContactModel
    (default: the default model), ``on_trial`` is called after each trial (progress).
    """
    _check(low_kmh, high_kmh, tolerance_kmh)
    if not (math.isfinite(duration_s) and duration_s >= 2.0 * window_s > 0.0):
        raise ValueError(
            f"duration_s = {duration_s!r}: expected at least two windows of {window_s:g} s"
        )
    if not (math.isfinite(perturbation_mm) and 0.0 < perturbation_mm <= 20.0):
        raise ValueError(f"perturbation_mm = {perturbation_mm!r}: expected 0 < mm <= 20")
    started = time.perf_counter()
    pair = new_simulation(vehicle, low_kmh / 3.6, contact=contact, dt=dt).pair  # mounted once

    def evaluate(speed: float) -> Trial:
        trial = hunting_trial(
            vehicle,
            speed,
            contact=contact,
            dt=dt,
            perturbation_mm=perturbation_mm,
            duration_s=duration_s,
            window_s=window_s,
            threshold_mm=threshold_mm,
            sustain_ratio=sustain_ratio,
            yaw_dampers=yaw_dampers,
            pair=pair,
        )
        if on_trial is not None:
            on_trial(trial)
        return trial

    status, stable, hunting, trials = bisect_critical_speed(
        evaluate, low_kmh, high_kmh, tolerance_kmh
    )
    critical = None if stable is None or hunting is None else 0.5 * (stable + hunting)
    cycle = next((t for t in trials if t.hunting and t.speed_kmh == hunting), None)
    amplitude = None
    if cycle is not None and np.isfinite(cycle.amplitude_mm):
        amplitude = cycle.amplitude_mm
    return CriticalSpeedResult(
        status=status,
        critical_speed_kmh=critical,
        stable_kmh=stable,
        hunting_kmh=hunting,
        limit_cycle_amplitude_mm=amplitude,
        limit_cycle_frequency_hz=None if cycle is None else cycle.frequency_hz,
        trials=tuple(trials),
        vehicle=vehicle.name,
        wheel_profile=vehicle.wheel_profile,
        rail_profile=vehicle.rail_profile,
        rail_inclination=mounted_inclination(vehicle.rail_profile, vehicle.rail_inclination),
        low_kmh=float(low_kmh),
        high_kmh=float(high_kmh),
        tolerance_kmh=float(tolerance_kmh),
        perturbation_mm=float(perturbation_mm),
        duration_s=float(duration_s),
        window_s=float(window_s),
        threshold_mm=float(threshold_mm),
        sustain_ratio=float(sustain_ratio),
        yaw_dampers_removed=bool(not yaw_dampers and vehicle.yaw_damper is not None),
        wall_s=time.perf_counter() - started,
    )


def resolve_vehicle(spec: str):
    """(vehicle, contact model, dt, what) from a vehicle name or file, or a scenario file/name.

    A YAML file with a ``carbody`` key is a vehicle, any other a scenario (its vehicle with
    overrides, contact model and step; its track, speed and irregularity are not used).
    ValueError with a one-line message when it is neither.
    """
    from vtenv.config.loader import read_yaml
    from vtenv.config.scenario import SCENARIO_DIR, VEHICLE_DIR, check_profiles, load_scenario
    from vtenv.physics.vehicle.params import vehicle_from_dict

    path = Path(spec)
    if not path.is_file():
        for candidate in (VEHICLE_DIR / f"{spec}.yaml", SCENARIO_DIR / f"{spec}.yaml"):
            if candidate.is_file():
                path = candidate
                break
        else:
            vehicles = sorted(p.stem for p in VEHICLE_DIR.glob("*.yaml"))
            scenarios = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))
            raise ValueError(
                f"{spec!r}: not a file, not a built-in vehicle {vehicles} or scenario {scenarios}"
            )
    data = read_yaml(path)
    if "carbody" in data:
        from vtenv.physics.freight.params import is_freight, wagon_from_dict

        parse = wagon_from_dict if is_freight(data) else vehicle_from_dict
        try:
            vehicle = parse(data)
            check_profiles(vehicle, lambda key: key)
        except ValueError as error:
            raise ValueError(f"{path}: {error}") from None
        return vehicle, None, 1.0e-4, f"vehicle {path}"
    scenario = load_scenario(path)
    return scenario.vehicle_params(), scenario.contact, scenario.dt_s, f"scenario {path}"


__all__ = [
    "CriticalSpeedResult",
    "Trial",
    "bisect_critical_speed",
    "critical_speed",
    "hunting_trial",
    "resolve_vehicle",
    "simulation_class",
]
