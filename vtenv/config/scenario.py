"""Scenarios: vehicle + track + speed + irregularity + duration, as users write them in YAML.

:func:`load_scenario` reads and validates a file completely before anything runs (unknown key,
wrong type, non-positive speed, a run longer than the designed track ...); :func:`build` turns
a :class:`Scenario` into a ready :class:`~vtenv.physics.simulator.Simulation`.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vtenv.config.loader import finite_positive, from_mapping, read_yaml
from vtenv.physics.contact.model import ContactModel
from vtenv.physics.track import irregularity as IR
from vtenv.physics.track.design import Section, TrackDesign, paper_curve_R1000
from vtenv.physics.vehicle.params import PassengerCar, vehicle_from_dict

CONFIG_DIR = Path(__file__).resolve().parents[1] / "configs"
VEHICLE_DIR = CONFIG_DIR / "vehicles"
SCENARIO_DIR = CONFIG_DIR / "scenarios"

TRACK_MODELS = ("rigid", "lumped", "flexible")
#: Largest forward speed accepted (km/h): above the wheel-on-rail record (574.8 km/h, TGV V150,
#: 2007); the models' data (creep, suspension, aerodynamics left out) are not meant beyond it.
MAX_SPEED_KMH = 600.0
#: The irregularity lead-in (m): zero up to this far ahead of the front wheelset at t = 0, then
#: faded in over IRREGULARITY_FADE_M, because the car starts in equilibrium on perfect track.
IRREGULARITY_LEAD_M = 2.0
IRREGULARITY_FADE_M = 25.0
DESIGNS = ("tangent", "paper_curve_R1000", "sections")


@dataclass(frozen=True)
class TrackConfig:
    """Track of a scenario.

    | key | unit | default | meaning |
    |---|---|---|---|
    | model | - | "flexible" | "rigid", "lumped" or "flexible" (modal rails, sleepers, ballast) |
    | spec | - | "chn60_ballasted" | flexible/lumped track parameters (configs/tracks/SPEC.yaml) |
    | design | - | "tangent" | "tangent", "paper_curve_R1000" or "sections" |
    | sections | - | none | with design "sections": list of {kind, length_m, radius_m, cant_m} |
    | start_m | m | 0.0 | position of the car centre along the design at t = 0 |
    | segment_length_m | m | none | flexible track: the moving segment's length (none: the |
    |  |  |  | spec's 36 m); same modes per metre; at least the vehicle's wheel span + 2 x 7.2 m; |
    |  |  |  | the rigid and lumped models have no segment and ignore it |
    """

    model: str = "flexible"
    spec: str = "chn60_ballasted"
    design: str = "tangent"
    sections: tuple[Any, ...] | None = None
    start_m: float = 0.0
    segment_length_m: float | None = None

    def __post_init__(self):
        if self.model not in TRACK_MODELS:
            raise ValueError(f"track.model = {self.model!r}: expected one of {TRACK_MODELS}")
        if self.design not in DESIGNS:
            raise ValueError(f"track.design = {self.design!r}: expected one of {DESIGNS}")
        if (self.design == "sections") != (self.sections is not None):
            raise ValueError(
                "track.sections: give a list of sections exactly when track.design is 'sections'"
            )
        if not math.isfinite(self.start_m):
            raise ValueError(f"track.start_m = {self.start_m!r}: expected a finite distance")
        length = self.segment_length_m
        if length is not None:
            if isinstance(length, bool) or not (
                isinstance(length, int | float) and math.isfinite(length) and length > 0.0
            ):
                raise ValueError(
                    f"track.segment_length_m = {length!r}: expected a positive length in m"
                )

    def design_geometry(self) -> TrackDesign | None:
        """The design (None for an unlimited tangent)."""
        if self.design == "tangent":
            return None
        if self.design == "paper_curve_R1000":
            return paper_curve_R1000()
        sections = []
        for i, item in enumerate(self.sections):
            if not isinstance(item, dict):
                raise ValueError(f"track.sections[{i}]: expected a mapping {{kind, length_m, ...}}")
            sections.append(from_mapping(Section, item, f"track.sections[{i}]"))
        return TrackDesign(tuple(sections))


@dataclass(frozen=True)
class IrregularityConfig:
    """Random or measured track irregularity.

    | key | unit | default | meaning |
    |---|---|---|---|
    | spectrum | - | none | a name of ``vtenv.physics.track.irregularity.SPECTRA``; none: perfect |
    | band_m | m | spectrum's | (shortest, longest) wavelength generated |
    | seed | - | 0 | seed of the realisation |
    | scale | - | 1.0 | amplitude factor on the realisation |
    | csv | - | none | measured geometry instead (columns s_m, vertical_left_m, ...) |
    """

    spectrum: str | None = None
    band_m: tuple[float, float] | None = None
    seed: int = 0
    scale: float = 1.0
    csv: str | None = None

    def __post_init__(self):
        if self.spectrum is not None and self.csv is not None:
            raise ValueError("irregularity: give either spectrum or csv, not both")
        if self.spectrum is not None:
            IR.get_spectrum(self.spectrum)
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise ValueError(f"irregularity.seed = {self.seed!r}: expected an integer >= 0")
        finite_positive("irregularity.scale", self.scale)
        if self.band_m is not None:
            lo, hi = self.band_m
            if not (0 < lo < hi):
                raise ValueError(f"irregularity.band_m = {self.band_m}: expected 0 < min < max")


@dataclass(frozen=True)
class InitialConfig:
    """Initial perturbation from the static equilibrium.

    | key | unit | default | meaning |
    |---|---|---|---|
    | wheelset_lateral_mm | mm | 0.0 | lateral shift of every wheelset |
    | carbody_lateral_mm | mm | 0.0 | lateral shift of the car body |
    """

    wheelset_lateral_mm: float = 0.0
    carbody_lateral_mm: float = 0.0


@dataclass(frozen=True)
class Scenario:
    """A run of the plain simulator.

    | key | unit | default | meaning |
    |---|---|---|---|
    | name | - | - | scenario name (output folder, plots) |
    | vehicle | - | - | built-in vehicle (configs/vehicles) or a path to a vehicle YAML |
    | speed_kmh | km/h | - | forward speed, 0 < v <= 600 (MAX_SPEED_KMH) |
    | duration_s | s | - | simulated time |
    | description | - | "" | free text |
    | vehicle_overrides | - | none | keys of the vehicle YAML to replace (nested mappings merge) |
    | dt_s | s | 1e-4 | integration step; "auto": the step rule's (vtenv/physics/step_rule.py) |
    | record_rate_hz | Hz | 500 | recording rate (a divisor of 1/dt) |
    | track, irregularity, contact, initial | - | - | see their classes |
    """

    name: str
    vehicle: str
    speed_kmh: float
    duration_s: float
    description: str = ""
    vehicle_overrides: dict | None = None
    dt_s: float | str = 1.0e-4
    record_rate_hz: float = 500.0
    track: TrackConfig = field(default_factory=TrackConfig)
    irregularity: IrregularityConfig = field(default_factory=IrregularityConfig)
    contact: ContactModel = field(default_factory=ContactModel)
    initial: InitialConfig = field(default_factory=InitialConfig)
    base_dir: str = field(default=".", compare=False)

    def __post_init__(self):
        check_speed("speed_kmh", self.speed_kmh)
        finite_positive("duration_s", self.duration_s)
        finite_positive("record_rate_hz", self.record_rate_hz)
        if self.dt_s == AUTO_STEP:
            return  # the rule picks a step that divides the record period (build)
        if isinstance(self.dt_s, str) or not (0.0 < self.dt_s <= 1.0e-3):
            raise ValueError(
                f"dt_s = {self.dt_s!r}: expected 0 < dt <= 1e-3 s (about 1e-4) or {AUTO_STEP!r}"
            )
        steps = 1.0 / (self.record_rate_hz * self.dt_s)
        if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
            raise ValueError(
                f"record_rate_hz = {self.record_rate_hz}: expected a divisor of 1/dt_s = "
                f"{1.0 / self.dt_s:g} Hz"
            )

    @property
    def speed(self) -> float:
        """m/s"""
        return self.speed_kmh / 3.6

    def vehicle_params(self) -> PassengerCar:
        """The vehicle: a PassengerCar, or a FreightWagon for a ``type: freight_wagon`` YAML."""
        data = read_yaml(_vehicle_path(self.vehicle, Path(self.base_dir)))
        if self.vehicle_overrides:
            data = _merge(data, self.vehicle_overrides)
        from vtenv.physics.freight.params import is_freight, wagon_from_dict

        if is_freight(data):
            return wagon_from_dict(data)
        return vehicle_from_dict(data)

    def run_length(self, vehicle: PassengerCar) -> tuple[float, float]:
        """Track positions (m) the wheelsets cover: (first, last)."""
        reach = vehicle.geometry.half_bogie_distance + vehicle.geometry.half_wheelbase
        start = self.track.start_m
        return start - reach, start + self.speed * self.duration_s + reach

    def resolved(self) -> dict:
        """The scenario with every default filled in, for writing next to the outputs."""
        data = dataclasses.asdict(self)
        data.pop("base_dir")
        return _plain(data)


def check_speed(path: str, value: float) -> None:
    """0 < ``value`` <= MAX_SPEED_KMH (km/h), else ValueError naming ``path``."""
    if not (isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
            and 0.0 < value <= MAX_SPEED_KMH):  # fmt: skip
        raise ValueError(
            f"{path} = {value!r}: expected a speed in km/h, 0 < v <= {MAX_SPEED_KMH:g}"
        )


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _merge(base: dict, override: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def _vehicle_path(spec: str, base_dir: Path) -> Path:
    candidates = [Path(spec), base_dir / spec, VEHICLE_DIR / f"{spec}.yaml"]
    for path in candidates:
        if path.is_file():
            return path
    built_in = sorted(p.stem for p in VEHICLE_DIR.glob("*.yaml"))
    raise ValueError(f"vehicle = {spec!r}: not a file and not a built-in vehicle {built_in}")


def scenario_from_dict(data: dict, base_dir: str | Path = ".") -> Scenario:
    """A :class:`Scenario` from a mapping; ``track: flexible`` is short for ``track: {model:
    flexible}``."""
    data = dict(data, base_dir=str(base_dir))
    if isinstance(data.get("track"), str):
        data["track"] = {"model": data["track"]}
    return from_mapping(Scenario, data)


def load_scenario(path: str | Path) -> Scenario:
    """Read and fully validate a scenario file (including its vehicle and track length)."""
    path = Path(path)
    if not path.is_file() and (SCENARIO_DIR / f"{path}.yaml").is_file():
        path = SCENARIO_DIR / f"{path}.yaml"
    try:
        scenario = scenario_from_dict(read_yaml(path), path.parent)
        validate(scenario)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None
    return scenario


def _profile_field(scenario: Scenario, key: str) -> str:
    """Where a vehicle's profile key was set: the scenario's override or the vehicle file."""
    if key in (scenario.vehicle_overrides or {}):
        return f"vehicle_overrides.{key}"
    return f"vehicle {scenario.vehicle!r}: {key}"


def check_profiles(vehicle, field_of) -> None:
    """Load the vehicle's wheel and rail profiles (as the run will), naming the field that gave a
    missing or unreadable one (``field_of(key)``: where ``key`` was set), so that a bad profile
    stops the run before anything is written."""
    from vtenv.physics import profiles as P

    def expected(key, value, builtins, error):
        if isinstance(error, OSError) or "not a file and not a built-in" in str(error):
            return ValueError(
                f"{field_of(key)} = {value!r}: expected an existing profile file or a built-in "
                f"name ({', '.join(builtins)})"
            )
        return ValueError(f"{field_of(key)} = {value!r}: {error}")

    try:
        P.load_wheel(vehicle.wheel_profile)
    except (P.ProfileError, OSError) as error:
        raise expected("wheel_profile", vehicle.wheel_profile, P.BUILTIN_WHEELS, error) from None
    inclination = field_of("rail_inclination")
    try:
        P.parse_inclination(vehicle.rail_inclination)
    except P.ProfileError as error:
        raise ValueError(f"{inclination} = {vehicle.rail_inclination!r}: {error}") from None
    try:
        P.load_rail(vehicle.rail_profile, vehicle.rail_inclination)
    except P.InclinedSectionError as error:
        raise ValueError(f"{inclination} = {vehicle.rail_inclination!r}: {error}") from None
    except (P.ProfileError, OSError) as error:
        raise expected("rail_profile", vehicle.rail_profile, P.BUILTIN_RAILS, error) from None


def validate(scenario: Scenario) -> None:
    """Checks that need the vehicle and the track together (before anything runs)."""
    vehicle = scenario.vehicle_params()
    check_profiles(vehicle, lambda key: _profile_field(scenario, key))
    design = scenario.track.design_geometry()
    first, last = scenario.run_length(vehicle)
    if design is not None and (first < 0.0 or last > design.length):
        raise ValueError(
            f"the run covers s = {first:.1f}..{last:.1f} m (start {scenario.track.start_m} m, "
            f"{scenario.speed_kmh} km/h for {scenario.duration_s} s, wheelsets +-"
            f"{last - scenario.track.start_m - scenario.speed * scenario.duration_s:.2f} m) but "
            f"the designed track is 0..{design.length:.1f} m: shorten duration_s, move "
            "track.start_m or lengthen the track"
        )
    if scenario.track.model == "flexible":
        from vtenv.physics.simulator import check_segment_covers, flexible_track

        field = "track.segment_length_m"
        try:
            track = flexible_track(scenario.track.spec, scenario.track.segment_length_m)
        except ValueError as error:
            raise ValueError(f"{field}: {error}") from None
        if scenario.track.segment_length_m is None:
            field = f"segment.length of track spec {scenario.track.spec!r}"
        check_segment_covers(track, vehicle.geometry, field)


#: ``dt_s`` value that asks for the step rule's step (:mod:`vtenv.physics.step_rule`).
AUTO_STEP = "auto"


def check_step_rule_covers(vehicle) -> None:
    """ValueError unless the step rule (``dt_s: auto``) covers ``vehicle``'s model: the
    passenger cars', not the freight wagon's."""
    from vtenv.physics.freight.params import FreightWagon

    if isinstance(vehicle, FreightWagon):
        raise ValueError(
            f"dt_s = {AUTO_STEP!r}: the step rule covers the passenger cars' model; give dt_s "
            "(about 1e-4 s) for a freight wagon"
        )


def build(scenario: Scenario):
    """The :class:`~vtenv.physics.simulator.Simulation` of a scenario, perturbed as asked.

    An irregularity is zero up to IRREGULARITY_LEAD_M ahead of the front wheelset and faded in
    (cos^2) over IRREGULARITY_FADE_M: the car starts in its static equilibrium on perfect track.
    The fade is recorded as ``sim.irregularity_lead_in``.
    """
    from vtenv.physics.simulator import Simulation
    from vtenv.physics.vehicle import layout as V

    vehicle = scenario.vehicle_params()
    design = scenario.track.design_geometry()
    first, last = scenario.run_length(vehicle)
    irregularity = None
    cfg = scenario.irregularity
    if cfg.spectrum is not None:
        # generated on [0, L], then moved to start 10 m behind the rear wheelset
        origin = first - 10.0
        generated = IR.generate(cfg.spectrum, length_m=last - origin + 10.0,
                                wavelength_band=cfg.band_m, seed=cfg.seed)  # fmt: skip
        irregularity = IR.Irregularity(
            s=generated.s + origin, table=generated.table, spectrum=generated.spectrum,
            band=generated.band, seed=generated.seed,
        )  # fmt: skip
    elif cfg.csv is not None:
        irregularity = IR.read_csv(Path(scenario.base_dir) / cfg.csv)
    if irregularity is not None and cfg.scale != 1.0:
        irregularity = IR.Irregularity(
            s=irregularity.s, table=np.asarray(irregularity.table) * cfg.scale,
            spectrum=irregularity.spectrum, band=irregularity.band, seed=irregularity.seed,
        )  # fmt: skip
    lead_in = None
    if irregularity is not None:
        reach = vehicle.geometry.half_bogie_distance + vehicle.geometry.half_wheelbase
        fade_start = scenario.track.start_m + reach + IRREGULARITY_LEAD_M
        irregularity = IR.fade_in(irregularity, fade_start, IRREGULARITY_FADE_M)
        lead_in = (fade_start, fade_start + IRREGULARITY_FADE_M)
    from vtenv.physics.freight.params import FreightWagon

    simulation = Simulation
    if isinstance(vehicle, FreightWagon):  # the wagon's own model (vtenv/physics/freight)
        from vtenv.physics.freight.simulator import FreightSimulation as simulation
    sim = simulation(
        vehicle,
        scenario.speed,
        design=design,
        irregularity=irregularity,
        contact=scenario.contact,
        dt=1.0e-4 if scenario.dt_s == AUTO_STEP else scenario.dt_s,
        start=scenario.track.start_m,
        track=scenario.track.model,
        track_spec=scenario.track.spec,
        track_segment_m=(
            scenario.track.segment_length_m if scenario.track.model == "flexible" else None
        ),
    )
    from vtenv.physics.step_rule import given_step

    if scenario.dt_s != AUTO_STEP:
        sim.step_choice = given_step(scenario.dt_s)
    else:
        check_step_rule_covers(vehicle)
        sim.choose_step(scenario.record_rate_hz)  # at the static equilibrium, before the kick
    for w in V.WHEELSETS:
        sim.perturb(w, V.LATERAL, scenario.initial.wheelset_lateral_mm * 1e-3)
    sim.perturb(V.CARBODY, V.LATERAL, scenario.initial.carbody_lateral_mm * 1e-3)
    sim.evaluate()  # forces and the creep relaxation's state at the perturbed start
    sim.irregularity_lead_in = lead_in  # (from_m, to_m) of the cos^2 fade-in, or None
    return sim
