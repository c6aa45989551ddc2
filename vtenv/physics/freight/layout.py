"""The freight wagon's degrees of freedom: the one place that names them (59 DOF).

Eleven rigid bodies with five coordinates each, in the passenger car's per-body order (lateral
Y, vertical Z, roll, pitch -- a wheelset's spin perturbation --, yaw; see
:mod:`vtenv.physics.vehicle.layout`), then the longitudinal displacement of each of the four side
frames:

| index | body / coordinate |
|---|---|
| 0-4 | car body |
| 5-9, 10-14 | bolster 1 (front bogie), bolster 2 |
| 15-34 | wheelsets 1-4 from the front (5 each, PITCH = spin perturbation) |
| 35-54 | side frames 1L, 1R, 2L, 2R (5 each; L = left, +Y, facing the direction of travel) |
| 55-58 | longitudinal displacement X (m, + forward) of side frames 1L, 1R, 2L, 2R |

The first 35 indices name the same kinds of body as the passenger car's (car body, the two
"frames" -- here the bolsters, the part of a three-piece bogie that carries the car body --, the
four wheelsets), so every per-body quantity (wheelset lateral displacement, bogie lateral
acceleration, car-body acceleration) is read with the same index. A three-piece bogie has no
rigid frame: its two side frames rest on the axle boxes (pedestals with clearances), the bolster
rests on the side frames' spring nests and friction wedges. The side frames' longitudinal
freedom is what lets the bogie lozenge (warp): the side frames shift fore and aft against each
other while both wheelsets yaw, resisted only by the wedges' friction.

Every coordinate is measured from the static equilibrium relative to the track-following frame
at the body's own position along the track, as in the passenger car.
"""

from __future__ import annotations

from vtenv.physics.vehicle.layout import (  # the per-body coordinate order is the same
    COORDINATES,
    COORDS_PER_BODY,
    LATERAL,
    PITCH,
    ROLL,
    VERTICAL,
    WHEEL_NAMES,
    YAW,
)

CARBODY = 0
BOLSTER_1 = 1
BOLSTER_2 = 2
WHEELSET_1 = 3
WHEELSET_2 = 4
WHEELSET_3 = 5
WHEELSET_4 = 6
SIDEFRAME_1L = 7
SIDEFRAME_1R = 8
SIDEFRAME_2L = 9
SIDEFRAME_2R = 10
N_BODIES = 11
BOLSTERS = (BOLSTER_1, BOLSTER_2)
WHEELSETS = (WHEELSET_1, WHEELSET_2, WHEELSET_3, WHEELSET_4)
SIDEFRAMES = (SIDEFRAME_1L, SIDEFRAME_1R, SIDEFRAME_2L, SIDEFRAME_2R)
N_WHEELSETS = 4
N_WHEELS = 8
BODY_NAMES = ("carbody", "bolster1", "bolster2", "wheelset1", "wheelset2", "wheelset3",
              "wheelset4", "sideframe1L", "sideframe1R", "sideframe2L", "sideframe2R")  # fmt: skip

#: First index of the side frames' longitudinal coordinates (one per side frame).
SIDEFRAME_X0 = N_BODIES * COORDS_PER_BODY
N_DOF = SIDEFRAME_X0 + len(SIDEFRAMES)

#: The passenger car's "frame" slots hold the bolsters (bogie lateral acceleration is theirs).
FRAMES = BOLSTERS


def dof(body: int, coordinate: int) -> int:
    """Index of ``coordinate`` (LATERAL ... YAW) of ``body`` in the 59-element state."""
    return body * COORDS_PER_BODY + coordinate


def sideframe_x(sideframe: int) -> int:
    """Index of a side frame's longitudinal displacement (``sideframe`` in SIDEFRAMES)."""
    return SIDEFRAME_X0 + SIDEFRAMES.index(sideframe)


def dof_name(index: int) -> str:
    """'sideframe1L.longitudinal', 'wheelset2.spin' style name of a state index."""
    if index >= SIDEFRAME_X0:
        return f"{BODY_NAMES[SIDEFRAMES[index - SIDEFRAME_X0]]}.longitudinal"
    body, coordinate = divmod(index, COORDS_PER_BODY)
    name = COORDINATES[coordinate]
    if body in WHEELSETS and coordinate == PITCH:
        name = "spin"
    return f"{BODY_NAMES[body]}.{name}"


DOF_NAMES = tuple(dof_name(i) for i in range(N_DOF))

__all__ = [
    "BODY_NAMES", "BOLSTERS", "BOLSTER_1", "BOLSTER_2", "CARBODY", "COORDINATES",
    "COORDS_PER_BODY", "DOF_NAMES", "FRAMES", "LATERAL", "N_BODIES", "N_DOF", "N_WHEELS",
    "N_WHEELSETS", "PITCH", "ROLL", "SIDEFRAMES", "SIDEFRAME_1L", "SIDEFRAME_1R",
    "SIDEFRAME_2L", "SIDEFRAME_2R", "SIDEFRAME_X0", "VERTICAL", "WHEELSETS", "WHEELSET_1",
    "WHEELSET_2", "WHEELSET_3", "WHEELSET_4", "WHEEL_NAMES", "YAW", "dof", "dof_name",
    "sideframe_x",
]  # fmt: skip
