"""Turn a :class:`~vtenv.physics.freight.params.FreightWagon` into the kernel's tables.

Body table (``BODY_*`` columns of :mod:`vtenv.physics.freight.model`), bogie element table
(``FE_*``) with the friction contacts' anchor slots, the diagonal mass matrix, and the static
equilibrium: every load path is preloaded with its share of the weight above it, so that with
every body lowered by the static wheel-rail compression all forces balance and all eight wheels
carry Q0 = weight / 8. The shares, from the top (g = 9.81 m/s^2):

| element | static force |
|---|---|
| centre plate (4 rim points) | m_c g / 2 per bogie, m_c g / 8 per point |
| side bearers | 0 (clearance open) |
| nest + 2 wedge springs, per side | P_n = (m_c g / 2 + m_b g) / 2, compression s_0 = P_n / k_z |
| pedestal (adapter) | (P_n + m_sf g) / 2 |
| wheel | (P_n + m_sf g + m_w g) / 2 = Q0 |

Of P_n each wedge spring carries k_w s_0 and the coils the rest, (k_z - 2 k_w) s_0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vtenv.physics.contact.pair import WheelRailPair
from vtenv.physics.freight import layout as F
from vtenv.physics.freight import model as M
from vtenv.physics.freight.params import FreightWagon
from vtenv.physics.vehicle.build import static_compression
from vtenv.physics.vehicle.model import GRAVITY


@dataclass(frozen=True)
class FreightTables:
    """Everything the step kernel needs about the wagon (plain arrays)."""

    bodies: np.ndarray  # (N_BODIES, BODY_COLUMNS)
    elements: np.ndarray  # (n_elements, FE_COLUMNS)
    mass: np.ndarray  # (N_DOF,) diagonal mass matrix
    n_friction: int  # friction anchor slots
    static_vertical: float  # m, static wheel-rail compression: every body's Z at rest
    static_wheel_load: float  # N
    nest_static_compression: float  # m, s_0


def body_table(wagon: FreightWagon) -> np.ndarray:
    g = wagon.geometry
    lc, lt = g.half_bogie_distance, g.half_wheelbase
    b = wagon.pedestal.lateral_semi_spacing
    table = np.zeros((F.N_BODIES, M.BODY_COLUMNS))
    table[:, M.BODY_XDOF] = -1.0

    def put(body, params, x, y=0.0):
        table[body, M.BODY_X] = x
        table[body, M.BODY_Y] = y
        table[body, M.BODY_HEIGHT] = params.cg_height
        table[body, M.BODY_MASS] = params.mass
        table[body, M.BODY_IX] = params.roll_inertia
        table[body, M.BODY_IY] = params.pitch_inertia
        table[body, M.BODY_IZ] = params.yaw_inertia

    put(F.CARBODY, wagon.carbody, 0.0)
    put(F.BOLSTER_1, wagon.bolster, lc)
    put(F.BOLSTER_2, wagon.bolster, -lc)
    for body, x in zip(F.WHEELSETS, (lc + lt, lc - lt, -lc + lt, -lc - lt), strict=True):
        put(body, wagon.wheelset, x)
        table[body, M.BODY_BEARING] = 1.0
    for sf in F.SIDEFRAMES:
        front = sf in (F.SIDEFRAME_1L, F.SIDEFRAME_1R)
        left = sf in (F.SIDEFRAME_1L, F.SIDEFRAME_2L)
        put(sf, wagon.side_frame, lc if front else -lc, b if left else -b)
        table[sf, M.BODY_XDOF] = F.sideframe_x(sf)
    table.flags.writeable = False
    return table


def sideframe_of(bogie: int, side: float) -> int:
    """Side frame of bogie 0 (front) / 1 on side +1 (left) / -1."""
    return F.SIDEFRAMES[2 * bogie + (0 if side > 0 else 1)]


def element_table(wagon: FreightWagon, bodies: np.ndarray) -> tuple[np.ndarray, int, float]:
    """(element table, number of friction slots, static nest compression s_0 in m)."""
    rows: list[list[float]] = []
    slots = [0]

    def add(kind, a, b, x, y, z, k=0.0, c=0.0, preload=0.0, clearance=0.0, clearance_y=0.0,
            friction=0.0, stick_k=0.0, stick_c=0.0, param=0.0, sign=0.0, static=0.0):  # fmt: skip
        row = [0.0] * M.FE_COLUMNS
        row[M.FE_KIND] = kind
        row[M.FE_BODY_A], row[M.FE_BODY_B] = a, b
        row[M.FE_X], row[M.FE_Y], row[M.FE_Z] = x, y, z
        row[M.FE_STIFFNESS], row[M.FE_DAMPING], row[M.FE_PRELOAD] = k, c, preload
        row[M.FE_CLEARANCE], row[M.FE_CLEARANCE_Y] = clearance, clearance_y
        row[M.FE_FRICTION], row[M.FE_STICK_STIFFNESS], row[M.FE_STICK_DAMPING] = (
            friction, stick_k, stick_c)  # fmt: skip
        row[M.FE_PARAM], row[M.FE_SIGN], row[M.FE_STATIC] = param, sign, static
        n_slots = M.FRICTION_SLOTS.get(kind, 0)
        row[M.FE_STATE] = slots[0] if n_slots else -1.0
        slots[0] += n_slots
        rows.append(row)

    g = GRAVITY
    cp, sb, nest, wedge, ped = (wagon.centre_plate, wagon.side_bearer, wagon.spring_nest,
                                wagon.wedge, wagon.pedestal)  # fmt: skip
    plate_load = wagon.carbody.mass * g / 2.0
    nest_load = (plate_load + wagon.bolster.mass * g) / 2.0
    s0 = nest_load / nest.kz
    main_k = nest.kz - 2.0 * wedge.spring_stiffness
    pedestal_load = (nest_load + wagon.side_frame.mass * g) / 2.0
    cot = 1.0 / math.tan(math.radians(wedge.angle_deg))
    b = ped.lateral_semi_spacing
    r0 = wagon.geometry.wheel_radius
    for bogie, bolster in enumerate(F.BOLSTERS):
        xb = bodies[bolster, M.BODY_X]
        # centre plate: four compression-only rim points, the rim's lateral stop, yaw friction
        for dx, dy in ((cp.radius, 0.0), (-cp.radius, 0.0), (0.0, cp.radius), (0.0, -cp.radius)):
            add(M.K_CONTACT_Z, F.CARBODY, bolster, xb + dx, dy, cp.height,
                k=cp.vertical_stiffness / 4.0, c=cp.vertical_damping / 4.0,
                preload=plate_load / 4.0)  # fmt: skip
        add(M.K_SPRING_Y, F.CARBODY, bolster, xb, 0.0, cp.height, k=cp.lateral_stiffness)
        add(M.K_CENTRE_YAW, F.CARBODY, bolster, xb, 0.0, cp.height, preload=plate_load,
            static=cp.vertical_stiffness, friction=cp.friction,
            stick_k=cp.presliding_stiffness, stick_c=cp.stick_damping,
            param=2.0 / 3.0 * cp.radius)  # fmt: skip
        for side in (1.0, -1.0):
            add(M.K_BEARER, F.CARBODY, bolster, xb, side * sb.lateral_semi_spacing, cp.height,
                k=sb.stiffness, c=sb.damping, clearance=sb.clearance, friction=sb.friction,
                stick_k=sb.presliding_stiffness, stick_c=0.0)  # fmt: skip
        for side in (1.0, -1.0):
            sf = sideframe_of(bogie, side)
            y = side * b
            # spring nest (bolster on side frame)
            add(M.K_SPRING_Z, bolster, sf, xb, y, nest.height, k=main_k, c=nest.cz,
                preload=main_k * s0)  # fmt: skip
            add(M.K_SPRING_Y, bolster, sf, xb, y, nest.height, k=nest.ky)
            add(M.K_SPRING_X, bolster, sf, xb, y, nest.height, k=nest.kx)
            # friction wedges, front (sigma = +1) and rear
            for sigma in (1.0, -1.0):
                add(M.K_WEDGE, bolster, sf, xb + sigma * wedge.longitudinal_semi_spacing, y,
                    nest.height, k=wedge.spring_stiffness, friction=wedge.friction,
                    stick_k=wedge.presliding_stiffness, stick_c=wedge.stick_damping,
                    param=cot, sign=sigma, static=s0)  # fmt: skip
            # pedestals: the side frame on the two axle boxes of its side
            for w in (F.WHEELSETS[2 * bogie], F.WHEELSETS[2 * bogie + 1]):
                xw = bodies[w, M.BODY_X]
                add(M.K_PEDESTAL, sf, w, xw, y, r0, k=ped.vertical_stiffness,
                    c=ped.vertical_damping, preload=pedestal_load,
                    clearance=ped.longitudinal_clearance, clearance_y=ped.lateral_clearance,
                    friction=ped.friction, stick_k=ped.presliding_stiffness,
                    stick_c=ped.stick_damping, param=ped.stop_stiffness)  # fmt: skip
                add(M.K_ROLL, sf, w, xw, y, r0, k=ped.roll_stiffness)
    table = np.array(rows, dtype=float)
    table.flags.writeable = False
    return table, slots[0], s0


def static_wheel_load(wagon: FreightWagon) -> float:
    """Q0 (N), the share of each wheel in the static equilibrium (the table's load paths)."""
    g = GRAVITY
    return (wagon.carbody.mass / 8 + wagon.bolster.mass / 4 + wagon.side_frame.mass / 2
            + wagon.wheelset.mass / 2) * g  # fmt: skip


def build(wagon: FreightWagon, pair: WheelRailPair, contact_params: np.ndarray) -> FreightTables:
    bodies = body_table(wagon)
    elements, n_friction, s0 = element_table(wagon, bodies)
    wheel_load = static_wheel_load(wagon)
    return FreightTables(
        bodies=bodies,
        elements=elements,
        mass=M.mass_vector(bodies),
        n_friction=n_friction,
        static_vertical=static_compression(pair, contact_params, wheel_load),
        static_wheel_load=wheel_load,
        nest_static_compression=s0,
    )
