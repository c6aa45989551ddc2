"""The flexible track's parameters (configs/tracks, with units and sources) and its state
layout: the constants the kernels index with and the frozen parameter groups (rail, fastener,
sleeper, ballast, subgrade, segment) of :class:`FlexibleTrackParams`. The model is described in
:mod:`vtenv.physics.track.flexible`, which re-exports every public name here.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from vtenv.config.loader import from_mapping, read_yaml

CONFIG_DIR = Path(__file__).resolve().parents[2] / "configs" / "tracks"

#: m, track the segment must hold beyond a vehicle's outer wheels when its centre is a sleeper
#: spacing off the vehicle's (``follow_vehicle``): the static rail deflection has decayed to
#: < 1e-3 of its value under the wheel there (vertically exp(-beta x), beta = 1.15 /m).
SEGMENT_MARGIN_M = 6.6


def shortest_segment(half_wheel_span: float, spacing: float) -> float:
    """The shortest segment (m, whole sleeper spacings) that keeps ``SEGMENT_MARGIN_M`` beyond
    the outer wheels of a vehicle whose outer wheels are ``half_wheel_span`` m from its centre:
    2 (half span + spacing + margin), rounded up to a whole number of spacings."""
    need = 2.0 * (half_wheel_span + spacing + SEGMENT_MARGIN_M)
    return spacing * math.ceil(need / spacing - 1e-9)


# --- beams of one rail, loads of one wheel (same order as the contact's RS_* slots) ------------
BEAM_LATERAL = 0
BEAM_VERTICAL = 1
BEAM_TORSION = 2
N_BEAMS = 3

RAIL_LOAD_LATERAL = 0  # N, on the rail, +Y (left)
RAIL_LOAD_VERTICAL = 1  # N, on the rail, +Z (up): a wheel pressing down is negative
RAIL_LOAD_MOMENT = 2  # N m, on the rail, about +X through its torsion axis
RAIL_LOAD_SIZE = 3

N_WHEELS = 8  # order 1L, 1R, 2L, ..., 4R: even index on the left rail, odd on the right

# --- the moving segment's state (``segment``) -------------------------------------------------
SEG_ORIGIN = 0  # m, track coordinate of the segment's x = 0
SEG_SHIFTS = 1  # number of shifts so far (forward positive), a float
SEG_SIZE = 2

# --- packed parameters (``tp``) ---------------------------------------------------------------
TP_LENGTH = 0  # m, segment length L
TP_SPACING = 1  # m, sleeper spacing a
TP_PAD_KV = 2
TP_PAD_CV = 3
TP_PAD_KH = 4
TP_PAD_CH = 5
TP_PAD_KR = 6
TP_PAD_CR = 7
TP_PAD_LEVER = 8
TP_SEAT = 9  # m, rail-seat half distance b
TP_SLEEPER_MASS = 10
TP_SLEEPER_INERTIA = 11
TP_SLEEPER_KH = 12
TP_SLEEPER_CH = 13
TP_BALLAST_MASS = 14
TP_BALLAST_K = 15
TP_BALLAST_C = 16
TP_SHEAR_K = 17
TP_SHEAR_C = 18
TP_SUBGRADE_K = 19
TP_SUBGRADE_C = 20
TP_SIZE = 21


# ================================================================================================
# Parameters
# ================================================================================================


@dataclass(frozen=True)
class Rail:
    """One rail (both rails alike).

    | parameter | unit | meaning |
    |---|---|---|
    | mass | kg/m | mass per metre |
    | modulus | Pa | Young's modulus E |
    | inertia_vertical | m^4 | second moment for vertical bending (Iy) |
    | inertia_lateral | m^4 | second moment for lateral bending (Iz) |
    | torsional_stiffness | N m^2 | GK |
    | polar_inertia | kg m^2/m | rho I0, polar mass moment per metre about the torsion axis |
    """

    mass: float
    modulus: float
    inertia_vertical: float
    inertia_lateral: float
    torsional_stiffness: float
    polar_inertia: float


@dataclass(frozen=True)
class Fastener:
    """Rail pad and fastening, per rail per sleeper.

    | parameter | unit | meaning |
    |---|---|---|
    | kv, cv | N/m, N s/m | vertical stiffness, damping |
    | kh, ch | N/m, N s/m | lateral stiffness, damping (at the pad plane) |
    | kr, cr | N m/rad, N m s/rad | rotational (roll) stiffness, damping |
    | lateral_lever | m | height of the rail's torsion axis above the pad plane |
    """

    kv: float
    cv: float
    kh: float
    ch: float
    kr: float
    cr: float
    lateral_lever: float


@dataclass(frozen=True)
class Sleeper:
    """Rigid sleeper (vertical, lateral, roll).

    | parameter | unit | meaning |
    |---|---|---|
    | spacing | m | sleeper spacing a |
    | mass | kg | whole sleeper |
    | roll_inertia | kg m^2 | about the track axis X, through the sleeper centre |
    | rail_seat_half_distance | m | lateral distance of each rail seat from the track centre |
    | lateral_stiffness, lateral_damping | N/m, N s/m | ballast's lateral restraint, per sleeper |
    """

    spacing: float
    mass: float
    roll_inertia: float
    rail_seat_half_distance: float
    lateral_stiffness: float
    lateral_damping: float


@dataclass(frozen=True)
class Ballast:
    """Ballast block under one rail seat (vertical), Zhai's five-parameter model.

    | parameter | unit | meaning |
    |---|---|---|
    | mass | kg | one block (under one rail seat) |
    | stiffness, damping | N/m, N s/m | sleeper to block |
    | shear_stiffness, shear_damping | N/m, N s/m | block to the next block of the same rail |
    """

    mass: float
    stiffness: float
    damping: float
    shear_stiffness: float
    shear_damping: float


@dataclass(frozen=True)
class Subgrade:
    """Subgrade under one ballast block.

    | parameter | unit | meaning |
    |---|---|---|
    | stiffness, damping | N/m, N s/m | block to ground |
    """

    stiffness: float
    damping: float


@dataclass(frozen=True)
class Segment:
    """The modelled length of track (moving with the vehicle).

    | parameter | unit | meaning |
    |---|---|---|
    | length | m | segment length L, a whole number (>= 4) of sleeper spacings |
    | modes_lateral | - | simply supported modes of each rail in lateral bending |
    | modes_vertical | - | the same in vertical bending |
    | modes_torsion | - | the same in torsion |
    """

    length: float
    modes_lateral: int
    modes_vertical: int
    modes_torsion: int

    @property
    def modes(self) -> tuple[int, int, int]:
        """(lateral, vertical, torsion), the ``BEAM_*`` order."""
        return (self.modes_lateral, self.modes_vertical, self.modes_torsion)


@dataclass(frozen=True)
class FlexibleTrackParams:
    """A flexible ballasted track. Defaults: ``configs/tracks/chn60_ballasted.yaml``.

    | parameter | unit | default | source |
    |---|---|---|---|
    | rail.mass | kg/m | 60.64 | CHN60, Zhai (model.md s6) |
    | rail.modulus | Pa | 2.059e11 | Zhai (model.md s6) |
    | rail.inertia_vertical | m^4 | 3.217e-5 | CHN60 Iy, Zhai (model.md s6) |
    | rail.inertia_lateral | m^4 | 5.24e-6 | CHN60 Iz, Zhai (model.md s6) |
    | rail.torsional_stiffness | N m^2 | 1.9587e5 | GK, Zhai (model.md s6) |
    | rail.polar_inertia | kg m^2/m | 0.2929 | computed: (m/A)(Iy+Iz), A = 77.45 cm^2 |
    | fastener.kv, cv | N/m, N s/m | 6.0e7, 5.0e4 | Zhai (model.md s6) |
    | fastener.kh, ch | N/m, N s/m | 3.0e7, 5.0e4 | Zhai (model.md s6) |
    | fastener.kr, cr | N m/rad, N m s/rad | 1.125e5, 93.75 | choice: kv, cv x w^2/12, w = 0.15 m |
    | fastener.lateral_lever | m | 0.081 | CHN60 centroid above foot, Iy / W_foot |
    | sleeper.spacing | m | 0.6 | Zhai (model.md s6) |
    | sleeper.mass | kg | 237 | whole sleeper, Zhai (model.md s6) |
    | sleeper.roll_inertia | kg m^2 | 123.4 | choice: uniform bar M l^2/12, l = 2.5 m |
    | sleeper.rail_seat_half_distance | m | 0.7525 | half the 1.505 m rail centre distance |
    | sleeper.lateral_stiffness, damping | N/m, N s/m | 5.0e7, 4.0e4 | choice (see YAML) |
    | ballast.mass | kg | 341 | Zhai (model.md s6) |
    | ballast.stiffness, damping | N/m, N s/m | 2.4e8, 5.88e4 | Zhai (model.md s6) |
    | ballast.shear_stiffness, damping | N/m, N s/m | 7.84e7, 8.0e4 | Zhai, Wang & Lin 2004 |
    | subgrade.stiffness, damping | N/m, N s/m | 6.5e7, 3.1e4 | Zhai (model.md s6) |
    | segment.length | m | 36.0 | choice: covers a car (21.6 m of wheels) + 2 x 6.6 m |
    | segment.modes_lateral | - | 90 | choice: convergence (see the YAML) |
    | segment.modes_vertical | - | 60 | choice: L/a, the pinned-pinned mode; time step |
    | segment.modes_torsion | - | 120 | choice: convergence (see the YAML) |
    """

    name: str
    source: str
    rail: Rail
    fastener: Fastener
    sleeper: Sleeper
    ballast: Ballast
    subgrade: Subgrade
    segment: Segment
    notes: str = field(default="", compare=False)

    def __post_init__(self):
        zero_ok = {"cv", "ch", "cr", "lateral_lever", "lateral_damping", "damping",
                   "shear_stiffness", "shear_damping"}  # fmt: skip
        for group in ("rail", "fastener", "sleeper", "ballast", "subgrade"):
            value = getattr(self, group)
            for f in fields(value):
                v = getattr(value, f.name)
                ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                ok = ok and (v >= 0.0 if f.name in zero_ok else v > 0.0)
                if not ok:
                    expected = "a finite number >= 0" if f.name in zero_ok else "a positive number"
                    raise ValueError(f"{group}.{f.name} = {v!r}: expected {expected}")
        for name in ("modes_lateral", "modes_vertical", "modes_torsion"):
            modes = getattr(self.segment, name)
            if isinstance(modes, bool) or not isinstance(modes, int) or modes < 1:
                raise ValueError(f"segment.{name} = {modes!r}: expected a whole number >= 1")
        length = self.segment.length
        if not (isinstance(length, int | float) and math.isfinite(length) and length > 0.0):
            raise ValueError(f"segment.length = {length!r}: expected a positive number")
        bays = length / self.sleeper.spacing
        if abs(bays - round(bays)) > 1e-9 * bays or round(bays) < 4:
            raise ValueError(
                f"segment.length = {length} m: expected a whole number (>= 4) of sleeper "
                f"spacings ({self.sleeper.spacing} m)"
            )

    @property
    def n_bays(self) -> int:
        return int(round(self.segment.length / self.sleeper.spacing))

    @property
    def n_sleepers(self) -> int:
        return self.n_bays - 1

    def with_segment(self, length: float | None = None, modes=None):
        """The same track on another segment: length (m); modes an int (all three beams) or
        a (lateral, vertical, torsion) tuple."""
        if modes is None:
            modes = self.segment.modes
        elif isinstance(modes, int):
            modes = (modes, modes, modes)
        seg = Segment(
            length=self.segment.length if length is None else float(length),
            modes_lateral=int(modes[0]),
            modes_vertical=int(modes[1]),
            modes_torsion=int(modes[2]),
        )
        return dataclasses.replace(self, segment=seg)

    def on_segment(self, length: float):
        """The same track on a segment of another ``length`` (m, a whole number of sleeper
        spacings) with the same discretisation: vertical modes L / a (the pinned-pinned mode,
        as the default), lateral and torsion modes at the same number per metre (rounded)."""
        if not (isinstance(length, int | float) and math.isfinite(length) and length > 0.0):
            raise ValueError(f"segment.length = {length!r}: expected a positive number")
        ratio = float(length) / self.segment.length
        bays = float(length) / self.sleeper.spacing
        modes = (
            max(int(round(self.segment.modes_lateral * ratio)), 1),
            max(int(round(bays)), 1) if self.segment.modes_vertical == self.n_bays
            else max(int(round(self.segment.modes_vertical * ratio)), 1),
            max(int(round(self.segment.modes_torsion * ratio)), 1),
        )  # fmt: skip
        return self.with_segment(float(length), modes)

    def replace(self, group: str, **changes):
        """A copy with fields of one group changed: ``replace("ballast", shear_stiffness=0)``."""
        return dataclasses.replace(
            self, **{group: dataclasses.replace(getattr(self, group), **changes)}
        )


def track_from_dict(data: dict) -> FlexibleTrackParams:
    """Build and validate :class:`FlexibleTrackParams` (unknown or missing keys named by path)."""
    return from_mapping(FlexibleTrackParams, data)


def load_track(spec: str | Path = "chn60_ballasted") -> FlexibleTrackParams:
    """A built-in track (``configs/tracks/<name>.yaml``) or a track YAML file."""
    path = Path(spec)
    if not path.is_file():
        candidate = CONFIG_DIR / f"{spec}.yaml"
        if not candidate.is_file():
            built_in = sorted(p.stem for p in CONFIG_DIR.glob("*.yaml"))
            raise ValueError(f"track = {spec!r}: not a file and not a built-in track {built_in}")
        path = candidate
    try:
        return track_from_dict(read_yaml(path))
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None


# ================================================================================================
# Layout
# ================================================================================================


@dataclass(frozen=True)
class TrackLayout:
    """Index helpers for the flat track state (see the module docstring for the order).

    ``modes`` = (Nl, Nv, Nt), modes per rail in the ``BEAM_*`` order.
    """

    modes: tuple[int, int, int]
    n_sleepers: int

    @property
    def n_rail_modes(self) -> int:
        """Modal coordinates of one rail, R = Nl + Nv + Nt."""
        return sum(self.modes)

    @property
    def n_rail_dof(self) -> int:
        return 2 * self.n_rail_modes

    @property
    def n_dof(self) -> int:
        return self.n_rail_dof + 5 * self.n_sleepers

    @property
    def max_modes(self) -> int:
        return max(self.modes)

    def rail(self, side_index: int, beam: int) -> slice:
        """Modal coordinates of one beam; side_index 0 = left, 1 = right; beam ``BEAM_*``."""
        start = side_index * self.n_rail_modes + sum(self.modes[:beam])
        return slice(start, start + self.modes[beam])

    def _block(self, k: int) -> slice:
        start = self.n_rail_dof + k * self.n_sleepers
        return slice(start, start + self.n_sleepers)

    @property
    def sleeper_vertical(self) -> slice:
        return self._block(0)

    @property
    def sleeper_lateral(self) -> slice:
        return self._block(1)

    @property
    def sleeper_roll(self) -> slice:
        return self._block(2)

    def ballast(self, side_index: int) -> slice:
        return self._block(3 + side_index)

    def beam_table(self) -> np.ndarray:
        """The kernels' (6, 2) int table: [offset, count] of beam 3 * side_index + beam."""
        table = np.zeros((6, 2), dtype=np.int64)
        for side_index in range(2):
            for beam in range(N_BEAMS):
                sl = self.rail(side_index, beam)
                table[3 * side_index + beam] = (sl.start, sl.stop - sl.start)
        return table

    def name(self, index: int) -> str:
        """'left.vertical.mode3' / 'sleeper12.roll' / 'ballast_right5' style names (1-based)."""
        if index < self.n_rail_dof:
            side, rest = divmod(index, self.n_rail_modes)
            for beam in range(N_BEAMS):
                if rest < self.modes[beam]:
                    break
                rest -= self.modes[beam]
            beam_name = ("lateral", "vertical", "torsion")[beam]
            return f"{('left', 'right')[side]}.{beam_name}.mode{rest + 1}"
        block, j = divmod(index - self.n_rail_dof, self.n_sleepers)
        names = ("sleeper{}.vertical", "sleeper{}.lateral", "sleeper{}.roll", "ballast_left{}",
                 "ballast_right{}")  # fmt: skip
        return names[block].format(j + 1)
