"""Parameters of a freight wagon on two three-piece bogies: frozen, validated, SI.

Values live in ``configs/vehicles/c62_*.yaml`` with a source beside each; :func:`wagon_from_dict`
builds a :class:`FreightWagon` from such a mapping (``type: freight_wagon``) and rejects unknown
keys, missing keys, non-numeric or out-of-range values with the dotted path of the field.

A three-piece bogie (the Chinese 转8A, the American "Barber"/ASF type): two cast side frames
resting on the axle boxes of two wheelsets through pedestal adapters (no primary suspension; the
adapters sit in the pedestal jaws with clearances), a bolster across the middle carried by a
spring nest in each side frame's window, and two friction wedges per side between bolster and
side-frame columns, pushed up by their own wedge springs: the only damping of the bogie. The car
body sits on the bolster's centre plate (a flat disc pivot) and, once it rolls more than a few
millimetres, on the side bearers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from vtenv.config.loader import from_mapping
from vtenv.physics.vehicle.params import Body, Geometry

#: Value of the ``type`` key that marks a vehicle YAML as a freight wagon.
VEHICLE_TYPE = "freight_wagon"


def _check(path: str, value, allow_zero: bool = False, upper: float | None = None) -> None:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    ok = ok and (value >= 0.0 if allow_zero else value > 0.0)
    ok = ok and (upper is None or value < upper)
    if not ok:
        expected = "a finite number >= 0" if allow_zero else "a positive finite number"
        if upper is not None:
            expected += f" below {upper}"
        raise ValueError(f"{path} = {value!r}: expected {expected}")


@dataclass(frozen=True)
class SpringNest:
    """Central spring nest, one per side frame (between bolster and side frame).

    | parameter | unit | meaning |
    |---|---|---|
    | kx, ky | N/m | longitudinal and lateral (shear) stiffness of the nest |
    | kz | N/m | vertical stiffness of the whole nest, wedge springs included |
    | cz | N s/m | viscous damping of the coils (small; the wedges are the damping) |
    | lateral_semi_spacing | m | half the lateral distance between the two nests |
    | height | m | height of the nest's force plane above the top of rail |
    """

    kx: float
    ky: float
    kz: float
    cz: float
    lateral_semi_spacing: float
    height: float


@dataclass(frozen=True)
class Wedge:
    """Friction wedges: two per side (fore and aft of the bolster end), variable friction.

    Each wedge rides on a wedge spring (part of the nest) and is squeezed between the bolster's
    sloped pocket face (``angle_deg`` from the vertical) and the side frame's vertical column
    face; the column's normal force is N = P cot(angle), P the wedge spring force, so the
    friction (vertical and lateral on the column face, one Coulomb circle |F| <= mu N) follows
    the load. Regularisation: elastic-plastic (stick spring of ``presliding_stiffness`` plus
    ``stick_damping`` until the force reaches mu N, then sliding at exactly mu N).

    | parameter | unit | meaning |
    |---|---|---|
    | spring_stiffness | N/m | one wedge spring |
    | angle_deg | deg | slope of the bolster pocket face from the vertical (0 < angle < 90) |
    | friction | - | Coulomb coefficient on the column face |
    | longitudinal_semi_spacing | m | half the distance between the front and rear column faces |
    | presliding_stiffness | N/m | stick stiffness of the regularised friction, per direction |
    | stick_damping | N s/m | viscous damping while sticking (bounded by mu N) |
    """

    spring_stiffness: float
    angle_deg: float
    friction: float
    longitudinal_semi_spacing: float
    presliding_stiffness: float
    stick_damping: float


@dataclass(frozen=True)
class CentrePlate:
    """Centre plate (car body on bolster): a flat disc pivot with friction against bogie yaw.

    Its vertical stiffness is split over four compression-only points on the rim (front, rear,
    left, right), so the plate carries roll and pitch moments until its edge lifts. Yaw friction
    torque mu N (2/3) R (uniform pressure on a full disc), regularised as the wedges.

    | parameter | unit | meaning |
    |---|---|---|
    | radius | m | plate radius R |
    | height | m | height of the plate surface above the top of rail |
    | vertical_stiffness | N/m | whole plate |
    | vertical_damping | N s/m | whole plate |
    | lateral_stiffness | N/m | the plate's rim (car body to bolster, lateral) |
    | friction | - | Coulomb coefficient of the plate surfaces |
    | presliding_stiffness | N m/rad | stick stiffness of the yaw friction |
    | stick_damping | N m s/rad | viscous damping while sticking |
    """

    radius: float
    height: float
    vertical_stiffness: float
    vertical_damping: float
    lateral_stiffness: float
    friction: float
    presliding_stiffness: float
    stick_damping: float


@dataclass(frozen=True)
class SideBearer:
    """Side bearers (car body on bolster, left and right), with a vertical clearance.

    | parameter | unit | meaning |
    |---|---|---|
    | lateral_semi_spacing | m | half the lateral distance between the two bearers |
    | clearance | m | vertical gap at rest |
    | stiffness | N/m | once closed (compression only) |
    | damping | N s/m | once closed |
    | friction | - | Coulomb coefficient (longitudinal sliding: resists bogie yaw) |
    | presliding_stiffness | N/m | stick stiffness of that friction |
    """

    lateral_semi_spacing: float
    clearance: float
    stiffness: float
    damping: float
    friction: float
    presliding_stiffness: float


@dataclass(frozen=True)
class Pedestal:
    """Axle box (adapter) in the side frame's pedestal jaw, one per axle end.

    Inside the clearances the adapter slides on the pedestal roof under the side frame's load
    (Coulomb, regularised as the wedges, normal force the vertical load there); beyond them it
    meets the jaw's stiff stops.

    | parameter | unit | meaning |
    |---|---|---|
    | longitudinal_clearance, lateral_clearance | m | free travel either way |
    | stop_stiffness | N/m | jaw stops, beyond the clearance |
    | vertical_stiffness | N/m | adapter and bearing (compression) |
    | vertical_damping | N s/m | |
    | friction | - | adapter on the pedestal roof |
    | presliding_stiffness | N/m | stick stiffness of that friction, per direction |
    | stick_damping | N s/m | viscous damping while sticking |
    | roll_stiffness | N m/rad | side frame roll on the adapter (the adapter's width) |
    | lateral_semi_spacing | m | half the lateral distance between the side frames (and boxes) |
    """

    longitudinal_clearance: float
    lateral_clearance: float
    stop_stiffness: float
    vertical_stiffness: float
    vertical_damping: float
    friction: float
    presliding_stiffness: float
    stick_damping: float
    roll_stiffness: float
    lateral_semi_spacing: float


@dataclass(frozen=True)
class FreightWagon:
    """A freight wagon on two three-piece bogies (59 DOF, ``freight/layout.py``)."""

    name: str
    source: str
    type: str
    carbody: Body
    bolster: Body
    side_frame: Body
    wheelset: Body
    spring_nest: SpringNest
    wedge: Wedge
    centre_plate: CentrePlate
    side_bearer: SideBearer
    pedestal: Pedestal
    geometry: Geometry
    wheel_profile: str = "LMA"
    rail_profile: str = "UIC60"
    rail_inclination: str = "1/40"
    gauge: float = 1.435
    back_to_back: float = 1.353
    notes: str = field(default="", compare=False)

    #: No yaw dampers on a freight wagon (the simulator's common interface asks).
    yaw_damper = None

    def __post_init__(self):
        if self.type != VEHICLE_TYPE:
            raise ValueError(f"type = {self.type!r}: expected {VEHICLE_TYPE!r}")
        zero_ok = {"cz", "vertical_damping", "stick_damping", "damping"}
        for group in ("carbody", "bolster", "side_frame", "wheelset", "spring_nest", "wedge",
                      "centre_plate", "side_bearer", "pedestal", "geometry"):  # fmt: skip
            value = getattr(self, group)
            for f in fields(value):
                v = getattr(value, f.name)
                upper = 90.0 if f.name == "angle_deg" else None
                upper = 1.0 if f.name == "friction" else upper
                _check(f"{group}.{f.name}", v, allow_zero=f.name in zero_ok, upper=upper)
        _check("gauge", self.gauge)
        _check("back_to_back", self.back_to_back)
        g = self.geometry
        if g.half_wheelbase >= g.half_bogie_distance:
            raise ValueError(
                f"geometry.half_wheelbase = {g.half_wheelbase} m: expected less than "
                f"geometry.half_bogie_distance = {g.half_bogie_distance} m"
            )
        if abs(self.wheelset.cg_height - g.wheel_radius) > 1e-9:
            raise ValueError(
                f"wheelset.cg_height = {self.wheelset.cg_height} m: expected the wheel radius "
                f"{g.wheel_radius} m (the axle centre)"
            )
        if self.wedge.spring_stiffness * 2.0 >= self.spring_nest.kz:
            raise ValueError(
                f"wedge.spring_stiffness = {self.wedge.spring_stiffness} N/m: two wedge springs "
                f"must be less than the whole nest's spring_nest.kz = {self.spring_nest.kz} N/m"
            )
        mu_cot = self.wedge.friction / math.tan(math.radians(self.wedge.angle_deg))
        if mu_cot >= 1.0:
            raise ValueError(
                f"wedge.friction = {self.wedge.friction} with wedge.angle_deg = "
                f"{self.wedge.angle_deg}: expected mu cot(angle) < 1 (else the wedge locks)"
            )
        if self.side_bearer.lateral_semi_spacing <= self.centre_plate.radius:
            raise ValueError(
                f"side_bearer.lateral_semi_spacing = {self.side_bearer.lateral_semi_spacing} m:"
                f" expected more than centre_plate.radius = {self.centre_plate.radius} m"
            )
        if not (self.wheelset.cg_height < self.spring_nest.height < self.centre_plate.height):
            raise ValueError(
                f"spring_nest.height = {self.spring_nest.height} m: expected between the axle "
                f"({self.wheelset.cg_height} m) and centre_plate.height "
                f"({self.centre_plate.height} m)"
            )

    @property
    def total_mass(self) -> float:
        return (self.carbody.mass + 2 * self.bolster.mass + 4 * self.side_frame.mass
                + 4 * self.wheelset.mass)  # fmt: skip

    @property
    def static_wheel_load(self) -> float:
        """Q0, N: the wagon's weight shared equally by its eight wheels (g = 9.81)."""
        return 9.81 * self.total_mass / 8.0


def wagon_from_dict(data: dict) -> FreightWagon:
    """A :class:`FreightWagon` from a (YAML) mapping; errors name the dotted key."""
    return from_mapping(FreightWagon, data)


def is_freight(data: dict) -> bool:
    """Whether a vehicle mapping is a freight wagon (``type: freight_wagon``)."""
    return isinstance(data, dict) and data.get("type") == VEHICLE_TYPE
