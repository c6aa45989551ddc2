"""The tables a :class:`~vtenv.physics.simulator.Simulation` is built from, cached where they are
immutable and costly (mounted wheel-rail pairs, flexible and lumped track arrays), and the track
design as kernel arrays. Every name is importable from :mod:`vtenv.physics.simulator` too."""

from __future__ import annotations

import functools

import numpy as np

from vtenv.physics.contact.pair import WheelRailPair, mount
from vtenv.physics.track import flexible as FT
from vtenv.physics.track import lumped as LT
from vtenv.physics.track.design import DesignArrays, TrackDesign
from vtenv.physics.vehicle import model as M


@functools.lru_cache(maxsize=128)
def mounted_pair(wheel: str, rail: str, inclination: str, gauge: float, back_to_back: float,
                 nominal_radius: float) -> WheelRailPair:  # fmt: skip
    """:func:`~vtenv.physics.contact.pair.mount`, cached: a pair is immutable and costs ~0.3 s."""
    return mount(wheel, rail, inclination, gauge=gauge, back_to_back=back_to_back,
                 nominal_radius=nominal_radius)  # fmt: skip


def vehicle_pair(vehicle, wheel_profile: str | None = None,
                 back_to_back: float | None = None) -> WheelRailPair:  # fmt: skip
    """The :func:`mounted_pair` of ``vehicle``'s wheel and rail, with another wheel profile or
    back-to-back distance (m) when given (the environment's wheel-wear randomisation)."""
    return mounted_pair(
        vehicle.wheel_profile if wheel_profile is None else wheel_profile,
        vehicle.rail_profile,
        str(vehicle.rail_inclination),
        float(vehicle.gauge),
        float(vehicle.back_to_back if back_to_back is None else back_to_back),
        float(vehicle.geometry.wheel_radius),
    )


def _design_table(design: DesignArrays) -> np.ndarray:
    """The kernel's design rows (TRACK_*): curvature, cant, their rates, H and G = int H ds."""
    table = np.zeros((M.TRACK_COLUMNS, design.curvature.size))
    table[M.TRACK_CURVATURE] = design.curvature
    table[M.TRACK_CANT] = design.cant_angle
    table[M.TRACK_CURVATURE_RATE] = design.dcurvature
    table[M.TRACK_CANT_RATE] = design.dcant_angle
    heading = np.asarray(design.heading, dtype=float)
    table[M.TRACK_HEADING] = heading
    steps = 0.5 * (heading[1:] + heading[:-1]) * np.diff(np.asarray(design.s, dtype=float))
    table[M.TRACK_OFFSET, 1:] = np.cumsum(steps)
    return table


@functools.lru_cache(maxsize=4)
def flexible_track(
    spec: str = "chn60_ballasted", segment_length: float | None = None
) -> FT.FlexibleTrack:
    """The flexible track's kernel arrays (cached; each simulation has its own state), on the
    spec's segment or on one of ``segment_length`` m with the same modes per metre."""
    params = FT.load_track(spec)
    if segment_length is not None:
        params = params.on_segment(segment_length)
    return FT.FlexibleTrack(params)


def check_segment_covers(track: FT.FlexibleTrack, geometry, field: str) -> None:
    """Raise ValueError (naming ``field``) if the flexible segment is too short for a vehicle
    of this ``geometry`` (half_bogie_distance, half_wheelbase): it must keep
    ``FT.SEGMENT_MARGIN_M`` of track beyond the outer wheels while it follows the vehicle."""
    half_span = float(geometry.half_bogie_distance + geometry.half_wheelbase)
    need = FT.shortest_segment(half_span, track.spacing)
    if track.length < need - 1e-9:
        raise ValueError(
            f"{field} = {track.length:g} m: expected at least {need:g} m for this vehicle "
            f"(outer wheels {2 * half_span:g} m apart, {FT.SEGMENT_MARGIN_M:g} m of track "
            f"beyond them, the segment centre up to {track.spacing:g} m off the vehicle's)"
        )


@functools.lru_cache(maxsize=4)
def lumped_track(spec: str = "chn60_ballasted") -> LT.LumpedTrack:
    """The lumped track equivalent to the flexible one (cached)."""
    return LT.LumpedTrack(LT.lumped_from_flexible(FT.load_track(spec)))


@functools.lru_cache(maxsize=1)
def _placeholder_tracks():
    """Tiny flexible and lumped tracks: their arrays type the kernel when a track is unused."""
    params = FT.load_track().with_segment(2.4, (1, 1, 1))
    eye = np.stack([np.eye(3), np.eye(3)])
    return FT.FlexibleTrack(params), LT.LumpedTrack(LT.LumpedTrackParams(eye, eye, eye, "-"))


def design_arrays(design: TrackDesign | DesignArrays | None) -> DesignArrays:
    """The design as kernel arrays; None is tangent track (a zero-curvature design of any
    length)."""
    if design is None:
        return DesignArrays(s0=-1.0e6, step=2.0e6, s=np.array([-1.0e6, 1.0e6]),
                            curvature=np.zeros(2), cant_angle=np.zeros(2),
                            dcurvature=np.zeros(2), dcant_angle=np.zeros(2),
                            superelevation=np.zeros(2), heading=np.zeros(2),
                            x=np.array([-1.0e6, 1.0e6]), y=np.zeros(2))  # fmt: skip
    if isinstance(design, TrackDesign):
        return design.to_arrays()
    return design
