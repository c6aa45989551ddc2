"""A wheel profile and a rail profile mounted as a wheelset on a track: the kernels' inputs.

:class:`WheelRailPair` is built once (profiles resampled onto uniform grids, the rails placed at
the gauge, the wheels at the back-to-back distance, the reference gap dZ_0 of the centred
wheelset found) and then hands the numba kernels their plain arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vtenv.physics import profiles as P
from vtenv.physics.contact import layout as L
from vtenv.physics.contact.geometry import wheel_rail_geometry
from vtenv.physics.contact.kalker import KALKER_TABLE
from vtenv.physics.contact.wheel import wheel_contact

LEFT = 1.0
RIGHT = -1.0

#: Depth of the rail's torsion axis below the top of rail: UIC60 (60E1) is 172 mm high with its
#: centroid 80.95 mm above the foot (EN 13674-1), so 91 mm below the top. The paper twists the
#: rail about its centroid (section 2.1).
UIC60_TORSION_DEPTH = 0.091

#: A wheel point belongs to the flange zone once the profile's contact angle reaches this (rad)
#: going from the tape circle towards the flange; tread contact on S1002/LMA stays below ~10 deg
#: and flange contact is at 60-70 deg, so the split is insensitive to the exact value.
FLANGE_ZONE_ANGLE = math.radians(45.0)


def _table(profile: P.UniformProfile) -> np.ndarray:
    """The (PROFILE_ROWS, n) table of a profile: samples and each interval's Hermite cubic."""
    table = np.zeros((L.PROFILE_ROWS, profile.height.size))
    h, m = profile.height, profile.slope * profile.step
    table[L.PROFILE_HEIGHT] = h
    table[L.PROFILE_SLOPE] = profile.slope
    table[L.PROFILE_SECOND_DERIVATIVE] = profile.curvature
    d = h[1:] - h[:-1]
    table[L.PROFILE_CUBIC_0, :-1] = h[:-1]
    table[L.PROFILE_CUBIC_1, :-1] = m[:-1]
    table[L.PROFILE_CUBIC_2, :-1] = 3.0 * d - 2.0 * m[:-1] - m[1:]
    table[L.PROFILE_CUBIC_3, :-1] = m[:-1] + m[1:] - 2.0 * d
    low, high = second_derivative_range(table, profile.step)
    table[L.PROFILE_SECOND_DERIVATIVE_MIN] = low
    table[L.PROFILE_SECOND_DERIVATIVE_MAX] = high
    table.flags.writeable = False
    return table


def second_derivative_range(table: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Per sample, the least and greatest d2 height / d lateral2 of the profile within
    +-``BOUND_HALF_WIDTH``: of the stored cubics (linear in t, so their extremes are at the
    interval ends, 2 c2 and 2 c2 + 6 c3 over step^2) and of the tabulated second derivative.
    The contact search bounds the dip of the gap between two scanned sections with them."""
    c2 = table[L.PROFILE_CUBIC_2, :-1]
    c3 = table[L.PROFILE_CUBIC_3, :-1]
    ends = np.stack([2.0 * c2, 2.0 * c2 + 6.0 * c3]) / step**2
    tabulated = table[L.PROFILE_SECOND_DERIVATIVE]
    low = tabulated.copy()
    high = tabulated.copy()
    for k in (0, 1):  # each interval's extremes count for both of its samples
        low[:-1] = np.minimum(low[:-1], ends[k])
        low[1:] = np.minimum(low[1:], ends[k])
        high[:-1] = np.maximum(high[:-1], ends[k])
        high[1:] = np.maximum(high[1:], ends[k])
    half = int(math.ceil(L.BOUND_HALF_WIDTH / step))
    window = 2 * half + 1
    view = np.lib.stride_tricks.sliding_window_view
    return (view(np.pad(low, half, mode="edge"), window).min(axis=1),
            view(np.pad(high, half, mode="edge"), window).max(axis=1))  # fmt: skip


def flange_zone_end(profile: P.UniformProfile, angle: float = FLANGE_ZONE_ANGLE) -> float:
    """Profile lateral where the flange zone ends: the first point from the tape circle towards
    the flange whose contact angle atan(-dh/du) reaches ``angle``; below the domain if none."""
    lateral = profile.start + profile.step * np.arange(profile.height.size)
    towards_flange = np.nonzero((lateral <= 0.0) & (np.arctan(-profile.slope) >= angle))[0]
    if towards_flange.size == 0:
        return profile.start - profile.step
    return float(lateral[towards_flange.max()])


@dataclass(frozen=True)
class WheelRailPair:
    """Wheel and rail profiles mounted on a wheelset and a track.

    Build it with :func:`mount` from profile specs; the fields are what the kernels need.

    | parameter | unit | meaning |
    |---|---|---|
    | wheel, rail | - | resampled profiles (:func:`vtenv.physics.profiles.resample`) |
    | nominal_radius | m | rolling radius r0 at the tape circle |
    | tape_lateral | m | distance of each tape circle from the wheelset centre |
    | rail_origin_lateral | m | distance of each rail profile's origin from the track centre |
    | torsion_depth | m | depth of the rail's torsion axis below its top |
    | gauge, back_to_back | m | what the placement was made from (for reports) |
    """

    wheel: P.UniformProfile
    rail: P.UniformProfile
    nominal_radius: float
    tape_lateral: float
    rail_origin_lateral: float
    torsion_depth: float = UIC60_TORSION_DEPTH
    gauge: float = 1.435
    back_to_back: float = 1.360
    wheel_table: np.ndarray = field(init=False, repr=False)
    rail_table: np.ndarray = field(init=False, repr=False)
    wheel_meta: np.ndarray = field(init=False, repr=False)
    rail_meta: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        for name in ("nominal_radius", "tape_lateral", "rail_origin_lateral", "torsion_depth"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r}: expected a positive finite length in m")
        if self.wheel.kind != "wheel" or self.rail.kind != "rail":
            raise ValueError(
                f"wheel profile kind {self.wheel.kind!r} and rail profile kind "
                f"{self.rail.kind!r}: expected 'wheel' and 'rail'"
            )
        wheel_meta = np.zeros(L.WHEEL_META_SIZE)
        wheel_meta[L.WHEEL_START] = self.wheel.start
        wheel_meta[L.WHEEL_STEP] = self.wheel.step
        wheel_meta[L.WHEEL_NOMINAL_RADIUS] = self.nominal_radius
        wheel_meta[L.WHEEL_TAPE_LATERAL] = self.tape_lateral
        wheel_meta[L.WHEEL_FLANGE_ZONE_END] = flange_zone_end(self.wheel)
        rail_meta = np.zeros(L.RAIL_META_SIZE)
        rail_meta[L.RAIL_START] = self.rail.start
        rail_meta[L.RAIL_STEP] = self.rail.step
        rail_meta[L.RAIL_ORIGIN_LATERAL] = self.rail_origin_lateral
        rail_meta[L.RAIL_TORSION_DEPTH] = self.torsion_depth
        object.__setattr__(self, "wheel_table", _table(self.wheel))
        object.__setattr__(self, "rail_table", _table(self.rail))
        for meta, table, slot in (
            (wheel_meta, self.wheel_table, L.WHEEL_SECOND_DERIVATIVE_MAX),
            (rail_meta, self.rail_table, L.RAIL_SECOND_DERIVATIVE_MAX),
        ):
            meta[slot] = max(np.max(np.abs(table[L.PROFILE_SECOND_DERIVATIVE_MIN])),
                             np.max(np.abs(table[L.PROFILE_SECOND_DERIVATIVE_MAX])))  # fmt: skip
        object.__setattr__(self, "wheel_meta", wheel_meta)
        object.__setattr__(self, "rail_meta", rail_meta)
        # dZ_0 of the paper: the centred wheelset at Z = 0 just touches (gap 0 both sides).
        patch = self.patches(LEFT)
        reference = np.min(patch[:, L.GAP])
        if reference >= 1.0:
            raise ValueError(
                f"wheel {self.wheel.name!r} on rail {self.rail.name!r} with gauge {self.gauge} m "
                f"and back-to-back {self.back_to_back} m: the centred wheel does not reach the "
                "rail head (check the gauge, back-to-back distance and profiles)"
            )
        rail_meta[L.RAIL_GAP_REFERENCE] = reference
        rail_meta.flags.writeable = False
        wheel_meta.flags.writeable = False

    def patches(
        self,
        side: float,
        lateral: float = 0.0,
        vertical: float = 0.0,
        roll: float = 0.0,
        yaw: float = 0.0,
        rail_lateral: float = 0.0,
        rail_vertical: float = 0.0,
        rail_roll: float = 0.0,
    ) -> np.ndarray:
        """Geometry of one wheel (``side`` = LEFT or RIGHT) as a (MAX_PATCHES, GEOMETRY_SIZE)
        array indexed by :mod:`~vtenv.physics.contact.layout` names."""
        values = (lateral, vertical, roll, yaw, rail_lateral, rail_vertical, rail_roll)
        names = ("lateral", "vertical", "roll", "yaw", "rail_lateral", "rail_vertical")
        for name, value in zip(names + ("rail_roll",), values, strict=True):
            if not math.isfinite(value):
                raise ValueError(f"{name} = {value!r}: expected a finite number (SI units)")
        if side not in (LEFT, RIGHT):
            raise ValueError(f"side = {side!r}: expected LEFT (+1) or RIGHT (-1)")
        patch = np.zeros((L.MAX_PATCHES, L.GEOMETRY_SIZE))
        wheel_rail_geometry(
            float(side),
            *map(float, values),
            self.wheel_table,
            self.wheel_meta,
            self.rail_table,
            self.rail_meta,
            patch,
        )
        return patch

    def contact(
        self,
        side: float,
        speed: float,
        wheelset_state: np.ndarray,
        rail_state: np.ndarray,
        contact_params: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Full contact of one wheel (Python entry to :func:`~.wheel.wheel_contact`).

        Returns ``(patch, load)``: the (MAX_PATCHES, PATCH_SIZE) patch array and the wheel's
        force and moment on the wheelset (LOAD_SIZE), named in the layout module.
        """
        if side not in (LEFT, RIGHT):
            raise ValueError(f"side = {side!r}: expected LEFT (+1) or RIGHT (-1)")
        if not (math.isfinite(speed) and speed > 0.0):
            raise ValueError(f"speed = {speed!r} m/s: expected a positive forward speed")
        ws = np.ascontiguousarray(wheelset_state, dtype=float)
        rs = np.ascontiguousarray(rail_state, dtype=float)
        for name, array, size in (
            ("wheelset_state", ws, L.WS_STATE_SIZE),
            ("rail_state", rs, L.RS_STATE_SIZE),
        ):
            if array.shape != (size,):
                raise ValueError(f"{name}: expected shape ({size},), got {array.shape}")
            if not np.all(np.isfinite(array)):
                raise ValueError(f"{name} = {array}: expected finite values (SI units)")
        patch = np.zeros((L.MAX_PATCHES, L.PATCH_SIZE))
        load = np.zeros(L.LOAD_SIZE)
        t = KALKER_TABLE
        wheel_contact(
            float(side), float(speed), ws, rs, self.wheel_table, self.wheel_meta,
            self.rail_table, self.rail_meta, contact_params, t.log_ratio, t.nu,
            t.values, t.slopes, patch, load,
        )  # fmt: skip
        return patch, load


def mount(
    wheel: str | P.Profile = "S1002",
    rail: str | P.Profile = "UIC60",
    inclination: str | float = "1/40",
    gauge: float = 1.435,
    back_to_back: float = 1.360,
    nominal_radius: float = 0.46,
    torsion_depth: float = UIC60_TORSION_DEPTH,
    step: float = P.DEFAULT_STEP,
) -> WheelRailPair:
    """Mount a wheel and a rail profile (built-in names, file paths or :class:`Profile`).

    The rails are placed with their gauge points (14 mm below the top of rail) at +-gauge/2 and
    the wheels with their flange backs at +-back_to_back/2 (EN 13715 / EN 13674 conventions).
    ``inclination`` applies to built-in rails and to rail files alike (a file is taken as an
    upright section unless it is the shipped UIC60, whose README says it is already at 1:40).
    """
    for name, value in (("gauge", gauge), ("back_to_back", back_to_back)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} = {value!r}: expected a positive finite length in m")
    wheel_profile = wheel if isinstance(wheel, P.Profile) else P.load_wheel(wheel)
    rail_profile = rail if isinstance(rail, P.Profile) else P.load_rail(rail, inclination)
    tape_lateral = 0.5 * back_to_back - P.flange_back_lateral(wheel_profile)
    rail_origin = 0.5 * gauge - P.gauge_point_lateral(rail_profile)
    return WheelRailPair(
        wheel=P.resample(wheel_profile, step=step),
        rail=P.resample(rail_profile, step=step),
        nominal_radius=float(nominal_radius),
        tape_lateral=float(tape_lateral),
        rail_origin_lateral=float(rail_origin),
        torsion_depth=float(torsion_depth),
        gauge=float(gauge),
        back_to_back=float(back_to_back),
    )
