"""Validation report of the passenger car (issues 3 and 4): writes benchmarks/VALIDATION.md.

    python benchmarks/validation_vehicle.py [--quick] [--report-only]

Sections: static equilibrium of the three configs; Klingel's kinematic wavelength; the paper's
curve case (R = 1000 m, 80 mm cant, 90 km/h) with LMA/UIC60 1:40 and S1002/UIC60 1:40 beside
the paper's NUCARS and coupled-model numbers; the curve case and the tangent run with Chinese
trunk-line irregularity on rigid, lumped and flexible track (table and plots); critical speeds.
Figures go to benchmarks/results/validation_vehicle.json and PNGs beside the report.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _common import machine, write  # noqa: E402

from vtenv.config.loader import read_yaml  # noqa: E402
from vtenv.config.scenario import (  # noqa: E402
    SCENARIO_DIR,
    VEHICLE_DIR,  # noqa: E402
    build,
    load_scenario,
)
from vtenv.physics.contact.characteristics import equivalent_conicity, geometry_table  # noqa: E402
from vtenv.physics.simulator import Simulation  # noqa: E402
from vtenv.physics.vehicle import layout as V  # noqa: E402
from vtenv.physics.vehicle import model as M  # noqa: E402
from vtenv.physics.vehicle.params import vehicle_from_dict  # noqa: E402
from vtenv.plotting import figure, save_png  # noqa: E402

VEHICLES = ("chinese_passenger_car", "manchester_vehicle1", "high_speed_car")
PAPER = {  # model.md section 9
    "nucars": {"lateral_mm": [8.2, 4.2, 5.2, 2.0], "outer_kN": 6.0, "inner_kN": 11.0},
    "paper": {"lateral_mm": [7.8, 5.0, 5.0, 2.5], "outer_kN": 7.0, "inner_kN": 10.0},
}
CIRCLE = (150.0, 250.0)  # m: the circular curve of paper_curve_R1000 (tangent 100, transition 50)


def vehicle(name):
    return vehicle_from_dict(read_yaml(VEHICLE_DIR / f"{name}.yaml"))


def static_equilibrium():
    rows = []
    for name in VEHICLES:
        car = vehicle(name)
        sim = Simulation(car, speed=30.0)
        res = sim.run(0.5, record_rate=500)
        share = 9.81 * car.total_mass / 8
        q = res.wheel[:, :, M.WO_VERTICAL_FORCE]
        lateral = [V.dof(b, V.LATERAL) for b in range(V.N_BODIES)]
        rows.append(
            {
                "vehicle": name,
                "wheel_load_share_kN": share / 1e3,
                "max_load_error_percent": float(np.max(np.abs(q / share - 1)) * 100),
                "max_lateral_drift_m": float(np.max(np.abs(res.q[:, lateral]))),
            }
        )
    return rows


def klingel():
    car = vehicle("manchester_vehicle1")
    soft = dataclasses.replace(car.primary, kx=1e3, ky=1e3, cx=0.0, cy=0.0)
    car = dataclasses.replace(car, primary=soft, wheel_profile="cone:0.05")
    speed = 10.0
    sim = Simulation(car, speed=speed)
    sim.perturb(V.WHEELSET_1, V.LATERAL, 0.002)
    res = sim.run(8.0, record_rate=200)
    y = res.dof(V.WHEELSET_1, V.LATERAL)
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    crossings = res.t[up] - y[up] * (res.t[up + 1] - res.t[up]) / (y[up + 1] - y[up])
    measured = float(np.mean(np.diff(crossings)) * speed)
    table = geometry_table(sim.pair, np.linspace(-0.004, 0.004, 81))
    lam = float(equivalent_conicity(table, np.array([0.002]))[0])
    b = table.half_contact_distance
    theory = 2 * math.pi * math.sqrt(car.geometry.wheel_radius * b / lam)
    return {
        "measured_m": measured,
        "klingel_m": theory,
        "conicity": lam,
        "b_m": b,
        "error_percent": (measured / theory - 1) * 100,
    }


TRACKS = ("rigid", "lumped", "flexible")
COMPARED = (  # summary keys in the track comparison: (key, label, reduction over wheels)
    ("wheelset_lateral_displacement_max_mm", "ws1 lateral max [mm]", "first"),
    ("wheel_lateral_force_max_kN", "wheel lateral force max [kN]", "max"),
    ("wheel_vertical_force_max_kN", "wheel vertical force max [kN]", "max"),
    ("derailment_quotient_max", "Y/Q max", None),
    ("unloading_ratio_raw_max", "dQ/Q max (1 ms, raw)", None),
    ("unloading_ratio_max", "dQ/Q max (20 Hz, 2 m: EN 14363)", None),
    ("axle_lateral_force_sum_2m_max_kN", "(Sum Y)2m max (EN 14363) [kN]", None),
    ("frame_lateral_accel_peak_ms2", "frame lateral accel peak [m/s^2]", None),
    ("sperling_lateral", "Sperling lateral", None),
    ("sperling_vertical", "Sperling vertical", None),
    ("wheel_lift_off_ms", "wheel lift-off, summed over wheels [ms]", None),
)


def on_track(scenario, track):
    """The scenario with another track model (the rest unchanged)."""
    return dataclasses.replace(scenario, track=dataclasses.replace(scenario.track, model=track))


def run_scenario(name, track=None):
    from vtenv.analysis.summary import summarize

    scenario = load_scenario(SCENARIO_DIR / f"{name}.yaml")
    if track is not None:
        scenario = on_track(scenario, track)
    sim = build(scenario)
    res = sim.run(scenario.duration_s, record_rate=scenario.record_rate_hz)
    return scenario, sim, res, summarize(res, scenario, sim.vehicle, sim)


def track_comparison():
    """The curve case (LMA) and the tangent irregularity run on the three track models."""
    out = {}
    for name in ("paper_curve_R1000", "tangent_irregularity"):
        runs = {track: run_scenario(name, track) for track in TRACKS}
        out[name] = {}
        for track, (_, _, res, summary) in runs.items():
            lifted = np.sum(res.wheel[:, :, M.WO_NORMAL_FORCE] == 0.0)
            out[name][track] = dict(summary, wheel_lift_off_ms=1e3 * lifted / res.sample_rate)
        window = CIRCLE if name == "paper_curve_R1000" else (150.0, 175.0)
        with figure(3, 1, width=9.0, height=8.5, title=f"{name}: rigid, lumped, flexible track") \
                as (fig, ax):  # fmt: skip
            for track, (_, sim, res, _) in runs.items():
                s_w = res.s + sim.tables.bodies[V.WHEELSET_1, M.BODY_X]
                keep = (
                    (s_w > window[0] - 40) & (s_w < window[1] + 40)
                    if name == "paper_curve_R1000"
                    else (s_w > window[0]) & (s_w < window[1])
                )
                ax[0].plot(s_w[keep], res.dof(V.WHEELSET_1, V.LATERAL)[keep] * 1e3, label=track)
                ax[1].plot(s_w[keep], res.wheel[keep, 1, M.WO_LATERAL_FORCE] / 1e3, label=track)
                ax[2].plot(s_w[keep], res.wheel[keep, 1, M.WO_VERTICAL_FORCE] / 1e3, label=track)
            ax[0].set_ylabel("wheelset 1 lateral [mm]")
            ax[1].set_ylabel("wheel 1R lateral force [kN]")
            ax[2].set_ylabel("wheel 1R vertical force [kN]")
            ax[2].set_xlabel("wheelset 1 position along the track [m]")
            for a in ax:
                a.legend(loc="best")
            save_png(fig, HERE / f"validation_tracks_{name}.png")
    return out


def circle_statistics(sim, res):
    """Means and maxima over the circular curve (10 m in from either end, each wheelset at its
    own position): lateral displacements (mm, + towards the inner rail), the leading wheels'
    lateral force magnitudes (kN; left-hand curve: 1L inner, 1R outer), frame yaw (mrad)."""
    out = {"lateral_mm": [], "lateral_max_mm": [], "frame_yaw_mrad": []}
    for k, w in enumerate(V.WHEELSETS):
        s_w = res.s + sim.tables.bodies[w, M.BODY_X]
        inside = (s_w > CIRCLE[0] + 10) & (s_w < CIRCLE[1] - 10)
        y = res.dof(w, V.LATERAL)[inside] * 1e3
        out["lateral_mm"].append(float(np.mean(y)))
        out["lateral_max_mm"].append(float(np.max(np.abs(y))))
        if k == 0:
            for j, key in ((0, "leading_inner"), (1, "leading_outer")):
                f = np.abs(res.wheel[inside, j, M.WO_LATERAL_FORCE]) / 1e3
                out[f"{key}_kN"] = float(np.mean(f))
                out[f"{key}_max_kN"] = float(np.max(f))
            out["flange_force_max_N"] = float(np.max(res.wheel[inside, :, M.WO_FLANGE_FORCE]))
    for f in V.FRAMES:
        s_f = res.s + sim.tables.bodies[f, M.BODY_X]
        inside = (s_f > CIRCLE[0] + 10) & (s_f < CIRCLE[1] - 10)
        out["frame_yaw_mrad"].append(float(np.mean(res.dof(f, V.YAW)[inside]) * 1e3))
    return out


def curve_case(name, track=None):
    scenario, sim, res, _ = run_scenario(name, track)
    stats = circle_statistics(sim, res)
    with figure(2, 1, width=9.0, height=6.5, title=f"{name}: {scenario.description}") as (fig, ax):
        for k, w in enumerate(V.WHEELSETS):
            ax[0].plot(
                res.s + sim.tables.bodies[w, M.BODY_X],
                res.dof(w, V.LATERAL) * 1e3,
                label=f"wheelset {k + 1}",
            )
        ax[0].set_ylabel("lateral displacement [mm]\n(+ left = inner rail)")
        for j, label in ((0, "1L (inner)"), (1, "1R (outer)")):
            ax[1].plot(
                res.s + sim.tables.bodies[V.WHEELSET_1, M.BODY_X],
                res.wheel[:, j, M.WO_LATERAL_FORCE] / 1e3,
                label=f"wheel {label}",
            )
        ax[1].set_ylabel("lateral force on wheel [kN]\n(+ to the left)")
        ax[1].set_xlabel("wheelset position along the track [m]")
        for a in ax:
            a.axvspan(*CIRCLE, color="0.9", zorder=0)
            a.legend(loc="best")
        save_png(fig, HERE / f"validation_{name}_{scenario.track.model}.png")
    return {
        "scenario": name,
        "track": scenario.track.model,
        "wheel_profile": sim.vehicle.wheel_profile,
        "rail": f"{sim.vehicle.rail_profile} {sim.vehicle.rail_inclination}",
        "normal_model": scenario.contact.normal,
        **stats,
        "wall_s": res.wall_s,
    }


# --- the bogie's rotational resistance (issue 14) ---------------------------------------------
CARBODY_WEIGHT = 40560 * 9.81  # N, chinese_passenger_car
SIDE_BEARERS_FULL = {  # upper bound: the whole car body on the side bearers, dry (choice)
    "centre_plate_share": 0.0, "centre_plate_radius": 0.15, "centre_plate_friction": 0.2,
    "side_bearer_semi_spacing": 0.8, "side_bearer_friction": 0.3,
    "presliding_stiffness": 1.0e7, "stick_damping": 4.0e4,
}  # fmt: skip
YAW_STIFFNESSES = (1.0e6, 2.0e6, 4.0e6, 6.0e6)  # N m/rad per bogie, secondary.yaw_stiffness


def _yaw_coupling_torques(sim):
    """Yaw moment (N m) the car body puts on each frame through the secondary's yaw coupling
    (longitudinal springs, yaw spring, friction elements) at the current state; + = leading
    end to the left (inwards on the paper's left-hand curve)."""
    design = sim._design_table
    s0, ds = sim._model[4], sim._model[5]

    def heading(x):
        u = (sim.position + x - s0) / ds
        i = int(np.floor(u))
        return design[M.TRACK_HEADING, i] + (u - i) * (
            design[M.TRACK_HEADING, i + 1] - design[M.TRACK_HEADING, i]
        )

    car = sim.vehicle
    sec = car.secondary
    springs = 2.0 * sec.kx * sec.lateral_semi_spacing**2 + sec.yaw_stiffness
    out = []
    for f in V.FRAMES:
        xb = sim.tables.bodies[f, M.BODY_X]
        rel = sim.q[V.dof(f, V.YAW)] - (sim.q[V.dof(V.CARBODY, V.YAW)] - heading(xb) + heading(0))
        torque = -springs * rel
        rows = sim.tables.elements
        on_frame = (rows[:, M.ELEM_KIND] == M.KIND_YAW_FRICTION) & (rows[:, M.ELEM_BODY_B] == f)
        friction = rows[on_frame]
        for row in friction:
            anchor = sim.damper_state[int(row[M.ELEM_INDEX])]
            torque -= row[M.ELEM_STIFFNESS] * (rel - anchor)
        out.append(float(torque))
    return out


def rotational_resistance():
    """The paper's case on LMA/CHN60, rigid track: what any bogie yaw resistance does to the
    wheelsets. Friction as configured (4 kN m), none, the upper bound of side-bearer support,
    and secondary yaw springs holding k a / R in the circle (a the half bogie distance)."""
    cases = [("none (bolster springs only)", {"body_support": None}),
             ("configured: centre plate", {}),
             ("all on side bearers, mu 0.3", {"body_support": SIDE_BEARERS_FULL})]  # fmt: skip
    cases += [(f"yaw spring {k / 1e6:g} MN m/rad", {"body_support": None,
               "secondary": {"yaw_stiffness": k}}) for k in YAW_STIFFNESSES]  # fmt: skip
    rows = []
    for label, overrides in cases:
        scenario = load_scenario(SCENARIO_DIR / "paper_curve_R1000_chn60.yaml")
        merged = dict(scenario.vehicle_overrides or {}, **overrides)
        scenario = dataclasses.replace(on_track(scenario, "rigid"), vehicle_overrides=merged)
        sim = build(scenario)
        # car centre at the middle of the circle (s = 200 m) after (200 - start) / V
        first = (200.0 - scenario.track.start_m) / sim.speed
        res_a = sim.run(first, record_rate=scenario.record_rate_hz)
        torques = _yaw_coupling_torques(sim)
        res_b = sim.run(scenario.duration_s - first, record_rate=scenario.record_rate_hz)
        res = dataclasses.replace(
            res_a, **{k: np.concatenate([getattr(res_a, k), getattr(res_b, k)])
                      for k in ("t", "s", "q", "qd", "acc", "wheel", "damper_force")})  # fmt: skip
        rows.append({"case": label, "torque_kNm": [t / 1e3 for t in torques],
                     **circle_statistics(sim, res)})  # fmt: skip
    return rows


def chn60_section():
    """CHN60 against UIC60 (upright heads, figure) and the equivalent conicity of LMA on each
    (1:40, 1353 mm back-to-back) and of S1002 on UIC60, from the contact pre-processor."""
    from vtenv.physics import profiles as P
    from vtenv.physics.simulator import mounted_pair

    chn, uic = P.chn60_upright(), P.uic60_upright()
    # the file's head axis: the mid-point of its two flanks 10 mm below the top
    lat, hgt = uic.lateral, uic.height
    level = hgt.max() - 0.010
    a = hgt - level
    k = np.flatnonzero((a[:-1] * a[1:] <= 0) & (a[:-1] != a[1:]))
    crossings = lat[k] - a[k] * (lat[k + 1] - lat[k]) / (a[k + 1] - a[k])
    axis = 0.5 * (crossings.min() + crossings.max())
    with figure(2, 1, width=8.0, height=7.0, title="CHN60 (built-in) against UIC60, upright") \
            as (fig, ax):  # fmt: skip
        ax[0].plot((uic.lateral - axis) * 1e3, uic.height * 1e3, label="UIC60 (benchmark file)")
        ax[0].plot(chn.lateral * 1e3, chn.height * 1e3, "--", label="CHN60 (R300-R80-R13, 73 mm)")
        ax[0].set_ylabel("height [mm]")
        ax[0].set_aspect("equal")
        ax[0].set_ylim(-30, 2)
        y = np.linspace(-34.0, 34.0, 681) * 1e-3  # the flanks below are no graph of lateral
        diff = np.interp(y, chn.lateral, chn.height) - np.interp(y + axis, uic.lateral, uic.height)
        ax[1].plot(y * 1e3, diff * 1e3)
        ax[1].set_ylabel("CHN60 - UIC60 height [mm]")
        ax[1].set_xlabel("lateral from the head axis [mm] (- gauge side)")
        for a_ in ax:
            a_.legend(loc="best") if a_ is ax[0] else None
        save_png(fig, HERE / "validation_chn60_uic60.png")
    amplitudes = np.array([1.0, 2.0, 3.0, 4.0, 6.0, 8.0]) * 1e-3
    rows = []
    for wheel, rail, b2b in (("LMA", "CHN60", 1.353), ("LMA", "UIC60", 1.353),
                             ("S1002", "UIC60", 1.360)):  # fmt: skip
        pair = mounted_pair(wheel, rail, "1/40", 1.435, b2b, 0.4575)
        t = geometry_table(pair, np.linspace(-0.010, 0.010, 201))
        lam = equivalent_conicity(t, amplitudes)
        rows.append({"pair": f"{wheel} / {rail} 1:40 (b2b {b2b * 1e3:.0f})",
                     "conicity": [float(v) for v in lam]})  # fmt: skip
    gauge_point = {"CHN60": P.gauge_point_lateral(chn) * 1e3, "UIC60 (constructed)":
                   P.gauge_point_lateral(P.uic60_constructed()) * 1e3}  # fmt: skip
    return {"amplitudes_mm": (amplitudes * 1e3).tolist(), "conicity": rows,
            "gauge_point_mm": gauge_point}  # fmt: skip


def pinned_pinned():
    """Vertical pinned-pinned frequency of the track's rail: Euler (the model) and Timoshenko
    (shear coefficient 0.4, nu 0.3) for a simply supported bay of one sleeper spacing."""
    from vtenv.physics.track.flexible import load_track

    track = load_track()
    rail, a = track.rail, track.sleeper.spacing
    e, i_v, m = rail.modulus, rail.inertia_vertical, rail.mass
    area = 77.45e-4  # m^2, CHN60 (configs/tracks/chn60_ballasted.yaml)
    rho = m / area
    k = math.pi / a
    euler = k * k * math.sqrt(e * i_v / m) / (2 * math.pi)
    kappa, g = 0.4, e / (2 * 1.3)
    c4 = rho * rho * i_v / (kappa * g)
    c2 = -(rho * area + rho * i_v * k * k * (1 + e / (kappa * g)))
    c0 = e * i_v * k**4
    w2 = (-c2 - math.sqrt(c2 * c2 - 4 * c4 * c0)) / (2 * c4)
    timoshenko = math.sqrt(w2) / (2 * math.pi)
    beta = 1.15  # 1/m, the track's static deflection decay (flexible.py, 0.804 mm under 70 kN)
    shear = e * i_v * beta * beta / (kappa * g * area)  # bending/shear compliance ratio there
    return {"euler_hz": euler, "timoshenko_hz": timoshenko, "spacing_m": a,
            "shear_parameter": shear}  # fmt: skip


def tangent_case():
    return run_scenario("tangent_irregularity")[3]


TANGENT_SPEEDS = (120.0, 160.0, 200.0)  # km/h
TANGENT_SEEDS = (1, 2, 3, 4, 5)
TANGENT_KEYS = (  # summary keys of the speed table
    ("unloading_ratio_raw_max", "dQ/Q max (1 ms, raw)"),
    ("unloading_ratio_max", "dQ/Q max (20 Hz, 2 m: EN 14363)"),
    ("derailment_quotient_raw_max", "Y/Q max (1 ms, raw)"),
    ("derailment_quotient_2m_max", "(Y/Q)2m max (20 Hz, 2 m: EN 14363)"),
    ("axle_lateral_force_sum_2m_max_kN", "(Sum Y)2m max (EN 14363) [kN]"),
    ("prudhomme_limit_kN", "Prud'homme limit [kN]"),
    ("frame_lateral_accel_peak_ms2", "frame lateral acc. peak [m/s^2]"),
    ("frame_lateral_accel_peak_filtered_ms2", "frame lateral acc. peak 0.5-10 Hz [m/s^2]"),
    ("carbody_lateral_accel_peak_ms2", "car body lateral acc. peak [m/s^2]"),
    ("carbody_vertical_accel_peak_ms2", "car body vertical acc. peak [m/s^2]"),
    ("sperling_lateral", "Sperling lateral"),
    ("sperling_vertical", "Sperling vertical"),
)


def _tangent_run(speed_kmh, seed, overrides=None):
    scenario = load_scenario(SCENARIO_DIR / "tangent_irregularity.yaml")
    irregularity = dataclasses.replace(scenario.irregularity, seed=seed)
    scenario = dataclasses.replace(scenario, speed_kmh=speed_kmh, irregularity=irregularity,
                                   vehicle_overrides=overrides)  # fmt: skip
    from vtenv.analysis.summary import summarize

    sim = build(scenario)
    res = sim.run(scenario.duration_s, record_rate=scenario.record_rate_hz)
    summary = summarize(res, scenario, sim.vehicle, sim)
    for axis, coordinate in (("lateral", V.LATERAL), ("vertical", V.VERTICAL)):
        acc = res.acc[:, V.dof(V.CARBODY, coordinate)]
        summary[f"carbody_{axis}_accel_peak_ms2"] = float(np.max(np.abs(acc)))
    return sim, res, summary


def tangent_speeds():
    """tangent_irregularity (trunk-line spectrum 1-50 m, flexible track) at 120 / 160 / 200
    km/h, seeds 1-5: each quantity's maximum over the run, per seed."""
    out = {}
    for kmh in TANGENT_SPEEDS:
        runs = [_tangent_run(kmh, seed)[2] for seed in TANGENT_SEEDS]
        out[f"{kmh:g}"] = {key: [r[key] for r in runs] for key, _ in TANGENT_KEYS}
    return out


def _band_share(x, fs, lo, hi):
    spectrum = np.abs(np.fft.rfft(x - np.mean(x))) ** 2
    f = np.fft.rfftfreq(x.size, 1.0 / fs)
    return float(np.sum(spectrum[(f >= lo) & (f < hi)]) / np.sum(spectrum[f > 0]))


FRAME_CY = (0.0, 2.0e4)  # N s/m per axle box: primary lateral damping, none (config) and some


def frame_acceleration_check():
    """Where the frame's unfiltered lateral acceleration peak comes from: its spectrum (share
    of the variance per band, frame 1) and the peak with a little primary lateral damping."""
    rows = []
    for cy in FRAME_CY:
        overrides = None if cy == 0.0 else {"primary": {"cy": cy}}
        sim, res, summary = _tangent_run(160.0, 1, overrides)
        acc = res.acc[:, V.dof(V.FRAME_1, V.LATERAL)]
        fs = res.sample_rate
        shares = {f"{lo:g}-{hi:g} Hz": _band_share(acc, fs, lo, hi)
                  for lo, hi in ((0.5, 10.0), (10.0, 30.0), (30.0, 250.0))}  # fmt: skip
        spectrum = np.abs(np.fft.rfft(acc - np.mean(acc))) ** 2
        f = np.fft.rfftfreq(acc.size, 1.0 / fs)
        smooth = np.convolve(spectrum, np.ones(25) / 25, mode="same")
        rows.append({"cy": cy, "peak_ms2": summary["frame_lateral_accel_peak_ms2"],
                     "filtered_peak_ms2": summary["frame_lateral_accel_peak_filtered_ms2"],
                     "dominant_hz": float(f[np.argmax(smooth)]),
                     "variance_share": shares})  # fmt: skip
    return rows


def p2_resonance():
    """The vertical wheel-on-track resonance (P2) of the default flexible track: the track's
    point receptance (both rails loaded in phase, over a sleeper and mid-bay), the Hertz
    contact linearised at the static load, the half wheelset's unsprung mass. Frequency and
    damping ratio (half-power bandwidth) of the track alone and of the wheel on it."""
    from vtenv.physics.track.flexible import BEAM_VERTICAL, FlexibleTrack, load_track

    car = vehicle("chinese_passenger_car")
    sim = Simulation(car, speed=30.0)
    q0 = sim.tables.static_wheel_load
    k_hertz = 1.5 * q0 / abs(sim.tables.static_vertical)  # N = (delta/G)^1.5: dN/d delta
    mass = car.wheelset.mass / 2.0
    import scipy.linalg

    track = FlexibleTrack(load_track())
    hz = np.concatenate(([0.0], np.arange(20.0, 90.25, 0.5)))  # both peaks lie in 20-90 Hz
    out = {"k_hertz_N_per_m": k_hertz, "unsprung_kg": mass, "points": []}
    centre = 0.5 * track.params.segment.length
    m_, c_, k_ = track.linear_matrices()
    for label, x in (("over a sleeper", centre),):  # mid-bay: within 0.1 % statically
        load = track.load_vector(0, x, BEAM_VERTICAL) + track.load_vector(1, x, BEAM_VERTICAL)
        rail = track.output_vector(0, x, BEAM_VERTICAL)
        w = 2 * np.pi * hz
        h = np.array([rail @ scipy.linalg.solve(k_ - wi * wi * m_ + 1j * wi * c_, load)
                      for wi in w])  # fmt: skip
        row = {"where": label, "static_stiffness_N_per_m": float(1.0 / abs(h[0]))}
        hz_, h, w = hz[1:], h[1:], w[1:]
        wheel = -1.0 / (mass * w * w)
        transfer = np.abs(1.0 / (h + 1.0 / k_hertz + wheel))  # N per m of irregularity
        for key, curve in (("track", np.abs(h)), ("wheel_on_track", transfer)):
            i = int(np.argmax(curve))
            half = curve >= curve[i] / math.sqrt(2.0)
            lo, hi = np.flatnonzero(half)[[0, -1]]
            row[f"{key}_hz"] = float(hz_[i])
            row[f"{key}_damping"] = float((hz_[hi] - hz_[lo]) / (2.0 * hz_[i]))
        out["points"].append(row)
    # The P2 track parameters per wheel commonly quoted from Jenkins et al. (1974) for concrete-
    # sleepered track: mass 245 kg, stiffness 150 MN/m, damping 55.5 kN s/m, with this car's
    # unsprung mass: the resonance and damping ratio of the two masses on that track.
    mt, kt, ct = 245.0, 1.5e8, 5.55e4
    out["jenkins"] = {"hz": math.sqrt(kt / (mass + mt)) / (2 * math.pi),
                      "damping": ct / (2.0 * math.sqrt(kt * (mass + mt)))}  # fmt: skip
    return out


def critical_speeds(quick: bool):
    from vtenv.analysis.critical_speed import critical_speed

    out = {}
    for name in ("manchester_vehicle1", "high_speed_car", "chinese_passenger_car"):
        result = critical_speed(vehicle(name), tolerance_kmh=10.0 if quick else 5.0)
        out[name] = dataclasses.asdict(result) if dataclasses.is_dataclass(result) else result
    return out


def report(data) -> str:
    lines = [
        "# Validation: passenger car on rigid and coupled track (issues 3, 4 and 14)",
        "",
        f"Generated by `python benchmarks/validation_vehicle.py` on {data['machine']['date']}"
        f" ({data['machine']['cpu']}, vtenv {data['machine']['vtenv']}).",
        "",
    ]
    lines += [
        "## Static equilibrium",
        "",
        "| vehicle | wheel load share [kN] | max load error [%] | max lateral drift [m] |",
        "|---|---|---|---|",
    ]
    for r in data["static"]:
        lines.append(
            f"| {r['vehicle']} | {r['wheel_load_share_kN']:.2f} | "
            f"{r['max_load_error_percent']:.2e} | {r['max_lateral_drift_m']:.1e} |"
        )
    k = data["klingel"]
    lines += [
        "",
        "## Klingel wavelength (free conical wheelset)",
        "",
        f"Cone 1:20 on UIC60 1:40, primary suspension 1 kN/m, 10 m/s: measured "
        f"{k['measured_m']:.2f} m, Klingel 2 pi sqrt(r0 b / lambda) = {k['klingel_m']:.2f} m"
        f" (lambda = {k['conicity']:.4f}, b = {k['b_m']:.4f} m): "
        f"{k['error_percent']:+.1f} %.",
        "",
    ]
    lines += [
        "## The paper's curve case (R = 1000 m, 80 mm cant, 90 km/h, passenger car)",
        "",
        "**Means over the circular curve** (10 m in from either end, each wheelset at its own "
        "position). The paper reads its numbers off plots of displacement and force against "
        "distance without saying whether they are peaks or the curve's plateau (section 4.1); "
        "at 90 km/h on R 1000 m the run is quasi-static in the circle, and the plateau is the "
        "steady-curving value that both NUCARS and the paper's model converge to, so the means "
        "are compared; the maxima over the circle follow in the second table (they differ by "
        "less than 1.5 mm). The paper ran the LM tread on Chinese 60 kg/m rail (CHN60): the "
        "headline rows run LMA (LM's public relative) on the built-in CHN60 (see CHN60 below); "
        "LMA and S1002 on UIC60 1:40 follow. Lateral forces are magnitudes on the leading "
        "wheelset's wheels. The car has its bogies' rotational resistance (centre-plate "
        "friction, `body_support` in chinese_passenger_car.yaml); the next section measures "
        "what any rotational resistance can do.",
        "",
        "| model | track | wheel/rail | ws1 [mm] | ws2 [mm] | ws3 [mm] | ws4 [mm] | outer [kN] |"
        " inner [kN] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for key, label in (("nucars", "NUCARS (paper)"), ("paper", "Chen-Zhai-Zuo (paper)")):
        p = PAPER[key]
        y = " | ".join(f"{v:.1f}" for v in p["lateral_mm"])
        track = "flexible" if key == "paper" else "rigid"
        lines.append(
            f"| {label} | {track} | LM / CHN60 | {y} | {p['outer_kN']:.0f} | {p['inner_kN']:.0f} |"
        )
    for c in data["curve"]:
        y = " | ".join(f"{abs(v):.1f}" for v in c["lateral_mm"])
        lines.append(
            f"| vtenv ({c['normal_model']}) | {c['track']} | {c['wheel_profile']} / {c['rail']} |"
            f" {y} | "
            f"{c['leading_outer_kN']:.1f} | {c['leading_inner_kN']:.1f} |"
        )
    lines += [
        "",
        "All wheelsets move towards the outer rail; no flange contact at this speed and "
        "radius (largest flange-zone normal force: "
        + ", ".join(f"{c['flange_force_max_N']:.0f} N" for c in data["curve"])
        + ").",
        "",
    ]
    nucars = PAPER["nucars"]
    lines += [
        "Maxima over the circle, and the differences of the means to NUCARS (target: within "
        "1.5 mm on every wheelset, leading-axle forces within 3 kN):",
        "",
        "| wheel/rail | track | max ws1-ws4 [mm] | max outer / inner [kN] | mean - NUCARS ws1-ws4"
        " [mm] | outer, inner - NUCARS [kN] | frame yaw 1, 2 [mrad] |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in data["curve"]:
        mx = " / ".join(f"{v:.1f}" for v in c["lateral_max_mm"])
        dy = " / ".join(f"{abs(v) - n:+.1f}" for v, n in zip(c["lateral_mm"], nucars["lateral_mm"],
                                                            strict=True))  # fmt: skip
        lines.append(
            f"| {c['wheel_profile']} / {c['rail']} | {c['track']} | {mx} | "
            f"{c['leading_outer_max_kN']:.1f} / {c['leading_inner_max_kN']:.1f} | {dy} | "
            f"{c['leading_outer_kN'] - nucars['outer_kN']:+.1f}, "
            f"{c['leading_inner_kN'] - nucars['inner_kN']:+.1f} | "
            + ", ".join(f"{v:.2f}" for v in c["frame_yaw_mrad"])
            + " |"
        )
    lines.append("")
    for c in data["curve"]:
        tag = f"{c['scenario']}_{c['track']}"
        lines.append(f"![{tag}](validation_{tag}.png)")
    if "rotation" in data:
        lines += [
            "",
            "### What the bogie's rotational resistance can do (LMA / CHN60 1:40, rigid track)",
            "",
            "In the circle the car body is turned against each bogie by a / R = 9 mrad (front "
            "bogie: the car body points outwards; rear: inwards), so any yaw coupling between "
            "them puts a torque on the frames that yaws the front bogie outwards and the rear "
            "one inwards. The configured centre-plate friction (209-type: 0.2 x 199 kN x (2/3) "
            "0.15 m = 4.0 kN m per bogie) is compared with none, with the upper bound of a "
            "car body carried wholly on dry side bearers (0.3 x 199 kN x 0.8 m = 48 kN m), and "
            "with secondary yaw springs that hold k a / R in the circle. Torque: the car body's "
            "yaw moment on frames 1 and 2 through the secondary (springs and friction) at the "
            "middle of the circle, + inwards.",
            "",
            "| yaw coupling | torque on frames 1, 2 [kN m] | ws1-ws4 mean [mm] | outer, inner "
            "[kN] | frame yaw 1, 2 [mrad] |",
            "|---|---|---|---|---|",
        ]
        for r in data["rotation"]:
            lines.append(
                f"| {r['case']} | "
                + ", ".join(f"{t:+.1f}" for t in r["torque_kNm"])
                + " | "
                + " / ".join(f"{abs(v):.2f}" for v in r["lateral_mm"])
                + " | "
                f"{r['leading_outer_kN']:.1f}, {r['leading_inner_kN']:.1f} | "
                + ", ".join(f"{v:.2f}" for v in r["frame_yaw_mrad"])
                + " |"
            )
        lines += ["", ROTATION_TEXT, "", HIGH_SPEED_TEXT, ""]
    if "chn60" in data:
        c = data["chn60"]
        amps = " | ".join(f"{a:g} mm" for a in c["amplitudes_mm"])
        lines += [
            "",
            "## CHN60 rail",
            "",
            CHN60_TEXT,
            "",
            "![CHN60 against UIC60](validation_chn60_uic60.png)",
            "",
            f"| equivalent conicity | {amps} |",
            "|---|" + "---|" * len(c["amplitudes_mm"]),
        ]
        for r in c["conicity"]:
            lines.append(f"| {r['pair']} | " + " | ".join(f"{v:.4f}" for v in r["conicity"]) + " |")
        lines += [
            "",
            "The same numbers from the contact command: `vtenv contact --wheel LMA --rail CHN60 "
            "--inclination 1/40 --back-to-back 1.353 --out results/lma_chn60` (its "
            "conicity.csv). Published for LMA on Chinese 60 kg/m rail: about 0.04 (nominal; J. "
            "Mech. Eng. 2025, 61(24):180, abstract, amplitude not stated); the built-in pair "
            "reaches 0.04 at 5-5.5 mm.",
        ]
    if "pinned_pinned" in data:
        pp = data["pinned_pinned"]
        lines += [
            "",
            "## The rails are Euler beams",
            "",
            f"The flexible track's rails are Euler-Bernoulli beams (no shear deformation, no "
            f"rotary inertia). Their vertical pinned-pinned frequency over a "
            f"{pp['spacing_m']:.1f} m bay is {pp['euler_hz']:.0f} Hz; a Timoshenko beam of the "
            f"same CHN60 section (shear coefficient 0.4, nu 0.3) gives "
            f"{pp['timoshenko_hz']:.0f} Hz, and measured receptances of ballasted track put it "
            "near 1 kHz for 0.6 m sleeper spacing (Knothe & Grassie, Veh. Syst. Dyn. 22 (1993) "
            "209-262; de Man, pin-pin resonance measurements, TU Delft). The difference is "
            "shear, which matters only for waves a few sleeper bays long or shorter: at the "
            f"track's static deflection scale (decay 1.15 /m) shear adds "
            f"{100 * pp['shear_parameter']:.1f} % to the bending compliance. So for vehicle "
            "dynamics below about 100 Hz (hunting, curving, ride, the wheel-track P2 "
            "resonance of 40-60 Hz) the Euler rail is adequate; rail corrugation, "
            "pinned-pinned and rolling-noise studies (400 Hz and up) need a Timoshenko rail, "
            "which vtenv does not have. Numbers: `pinned_pinned()` in this script.",
        ]
    if "tracks" in data:
        lines += [
            "",
            "## Rigid, lumped and flexible track (issue 4)",
            "",
            "The same scenario on the three track models: `rigid` (rails fixed, irregularity "
            "only), `lumped` (rail masses under each wheel on the flexible track's quasi-static "
            "point stiffness), `flexible` (modal rails on discrete pads, sleepers, ballast; the "
            "default). Wheel maxima are over all eight wheels; ws1 is the leading wheelset.",
            "",
        ]
        for name, runs in data["tracks"].items():
            lines += [f"### {name}", "", "| quantity | " + " | ".join(runs) + " |",
                      "|---|" + "---|" * len(runs)]  # fmt: skip
            for key, label, reduce in COMPARED:
                cells = []
                for summary in runs.values():
                    value = summary.get(key)
                    if reduce == "first" and value is not None:
                        value = value[0]
                    elif reduce == "max" and value is not None:
                        value = max(value.values())
                    cells.append("-" if value is None else f"{value:.3g}")
                lines.append(f"| {label} | " + " | ".join(cells) + " |")
            lines += ["", f"![{name} on three tracks](validation_tracks_{name}.png)", ""]
        lines += [
            "On the curve (quasi-static curving) the three tracks agree closely; the compliant "
            "rails take some of the leading wheel's lateral force (the table's maxima). On "
            "the tangent irregularity run the coupled tracks add the resonance of the "
            "unsprung mass on the track's point stiffness (P2 type; estimated sqrt(k_track / "
            "m) / 2 pi ~ 50 Hz for ~1e8 N/m and ~900 kg per wheel), which the spectrum's "
            "1-3 m waves excite at 160 km/h (15-44 Hz): higher vertical peaks and short "
            "unloadings to zero (the lift-off row) that the rigid track, with the wheel on the "
            "stiffer Hertz spring alone, does not show. The lumped track exaggerates them: "
            "its damping is the flexible track's at 1 Hz (a quasi-static expansion), so its "
            "vertical resonance is barely damped; use it for lateral dynamics and speed, not "
            "for vertical impact loads.",
            "",
        ]
    if "tangent" in data:
        t = data["tangent"]
        lines += [
            "",
            "## Tangent track, Chinese trunk-line irregularity (160 km/h, flexible track)",
            "",
            "| quantity | value |",
            "|---|---|",
        ]
        for key, value in t.items():
            if isinstance(value, float):
                value = f"{value:.4g}"
            lines.append(f"| {key} | {value} |")
    if "p2" in data:
        p2 = data["p2"]
        pt = p2["points"][0]
        jk = p2["jenkins"]
        lines += [
            "",
            "## Track damping at the P2 resonance",
            "",
            f"`p2_resonance()`: the default flexible track's vertical point receptance (both "
            f"rails loaded in phase, {pt['where']}; static stiffness "
            f"{pt['static_stiffness_N_per_m'] / 1e6:.1f} MN/m per rail), the Hertz contact "
            f"linearised at the static wheel load ({p2['k_hertz_N_per_m'] / 1e9:.2f} GN/m) and "
            f"half the wheelset ({p2['unsprung_kg']:.0f} kg); damping ratios from the "
            "half-power bandwidth of the receptance (track) and of the dynamic load per metre "
            "of irregularity (wheel on track).",
            "",
            "| | frequency [Hz] | damping ratio |",
            "|---|---|---|",
            f"| track alone (first vertical resonance) | {pt['track_hz']:.1f} | "
            f"{pt['track_damping']:.3f} |",
            f"| wheel on track (P2) | {pt['wheel_on_track_hz']:.1f} | "
            f"{pt['wheel_on_track_damping']:.3f} |",
            f"| P2 with the track values quoted from Jenkins et al. 1974 (245 kg, 150 MN/m, "
            f"55.5 kN s/m per wheel) | {jk['hz']:.1f} | {jk['damping']:.3f} |",
            "",
            P2_TEXT,
        ]
    if "speeds" in data:
        sp = data["speeds"]
        lines += [
            "",
            "## tangent_irregularity at 120, 160 and 200 km/h (5 seeds)",
            "",
            "Chinese trunk-line spectrum over its published 1-50 m band (CARS 1999 via Zhai, "
            "shared/data/track_irregularity_spectra.md: 'usual validity: wavelengths about 1 m "
            "to 50 m'), flexible track, 10 s per run, seeds 1-5: the maximum of each quantity "
            "over the run, min-max over the seeds (mean); raw 1 ms values and EN 14363's "
            "processing (`vtenv.metrics.running_safety`) side by side.",
            "",
            "| quantity | " + " | ".join(f"{k} km/h" for k in sp) + " |",
            "|---|" + "---|" * len(sp),
        ]
        for key, label in TANGENT_KEYS:
            cells = []
            for values in sp.values():
                v = np.array(values[key], dtype=float)
                cells.append(f"{v.min():.3g}-{v.max():.3g} ({v.mean():.3g})")
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        lines += ["", speeds_text(sp)]
    if "frame_check" in data:
        lines += [
            "",
            "The frame's unfiltered lateral acceleration peak (`frame_acceleration_check()`, "
            "160 km/h, seed 1, frame 1):",
            "",
            "| primary lateral damping per box | peak [m/s^2] | peak 0.5-10 Hz [m/s^2] | "
            "dominant frequency [Hz] | variance 0.5-10 / 10-30 / 30-250 Hz |",
            "|---|---|---|---|---|",
        ]
        for r in data["frame_check"]:
            shares = " / ".join(f"{100 * v:.0f} %" for v in r["variance_share"].values())
            lines.append(
                f"| {r['cy'] / 1e3:.0f} kN s/m | {r['peak_ms2']:.1f} | "
                f"{r['filtered_peak_ms2']:.1f} | {r['dominant_hz']:.1f} | {shares} |"
            )
        lines += ["", FRAME_TEXT]
    if "critical" in data:
        lines += [
            "",
            "## Nonlinear critical speed (tangent, perfect, rigid track)",
            "",
            "Bisection on the decay of a 5 mm lateral shift of every wheelset (5 s runs; hunting"
            " = wheelset 1 amplitude over the last second >= 0.2 mm and not decaying).",
            "",
            "| vehicle | wheels | critical speed [km/h] | limit cycle [mm] | frequency [Hz] |",
            "|---|---|---|---|---|",
        ]
        for name, c in data["critical"].items():
            if c.get("critical_speed_kmh") is None:
                speed = f"stable up to {c.get('high_kmh')}"
            else:
                speed = f"{c['critical_speed_kmh']:.0f}"
            amp = c.get("limit_cycle_amplitude_mm")
            freq = c.get("limit_cycle_frequency_hz")
            amp = "-" if amp is None else f"{amp:.2f}"
            freq = "-" if freq is None else f"{freq:.2f}"
            lines.append(f"| {name} | {c.get('wheel_profile')} | {speed} | {amp} | {freq} |")
    return "\n".join(lines) + "\n"


ROTATION_TEXT = (
    "The torque has the expected effect (front bogie yawed outwards, wheelsets 3 and 4 pulled "
    "in), but no rotational resistance reproduces NUCARS on every wheelset: the torque that "
    "moves wheelsets 3 and 4 in moves wheelset 2 out by about as much (and wheelset 1 a little),"
    " while NUCARS has wheelset 2 at 4.2 mm, 4 mm inside wheelset 1; and it raises the leading "
    "outer wheel's force from about 1 kN to 12-18 kN at 35-50 kN m while the inner one stays at "
    "6-7 kN (NUCARS 6 and 11). Wheelset 2 within 1.5 mm of NUCARS needs less than about 7 kN m, "
    "wheelset 3 within 1.5 mm more than about 45 kN m: no torque meets both. The documented 209 "
    "car (car body on the centre plate, side bearers with a clearance) slides at 4 kN m per "
    "bogie, which moves the means by less than 0.1 mm (and the front plate's friction reverses: "
    "the bogie slides against the car body through the transition and its relative yaw relaxes "
    "by a few tenths of a milliradian in the circle, more than the 0.4 mrad of stick travel); "
    "even the upper bound of a car body wholly on dry side bearers (48 kN m) leaves wheelsets "
    "2-4 1.7-2.3 mm off. So the difference to NUCARS is not the bogie's rotational resistance. "
    "The paper gives neither NUCARS' car nor its suspension data, and its own coupled model (7.8"
    " / 5.0 / 5.0 / 2.5 mm) is 2.4 mm off NUCARS on wheelset 3 itself; vtenv's remaining "
    "difference on wheelsets 3 and 4 is of the same kind."
)

HIGH_SPEED_TEXT = (
    "The same check of the high-speed car (`high_speed_car.yaml`, the environment's car): a "
    "bolsterless air-spring bogie has no centre plate or side bearers, so nothing slides; its "
    "car body-bogie yaw coupling is the air springs' shear, 2 kx b^2 = 2 x 0.15 MN/m x (1.0 m)^2"
    " = 0.30 MN m/rad (Zhai's kx; b a choice), plus the two yaw dampers per bogie (Maxwell: 4 "
    "MN/m in series at +-1.3 m, 13.5 MN m/rad at high frequency; 1.32 MN s/m below the 10 mm/s "
    "knee, 4.5 MN m s/rad), which relax to nothing in steady curving. That is the arrangement of"
    " the shared data's yaw-damper car (vehicle_parameters.md D and E); the config is not "
    "changed."
)

P2_TEXT = (
    "The track's first vertical resonance (55.5 Hz) sits at the low end of measured "
    "ballasted-track behaviour (the full track's resonance at 50-300 Hz in receptances: Knothe &"
    " Grassie, Veh. Syst. Dyn. 22 (1993), summarised by Kaewunruen & Remennikov, Dynamic "
    "properties of railway track and its components, 2008), and its damping ratio is close to "
    "the one the classic P2 track values give (Jenkins et al., Railway Engineering Journal 3 "
    "(1974); values as commonly quoted, not checked against the paper here). A measured "
    "yardstick for the support's damping: field and laboratory measurements of ballast dynamic "
    "stiffness give a damping loss factor of 0.15-0.3 for a 300 mm ballast layer ('Measurements "
    "of the high-frequency dynamic stiffness of railway ballast and subgrade', abstract at "
    "discovery.researcher.life/article/4002d94adf1a30d6a49a1836e34fe8d9), a damping ratio of "
    "about half of it (0.075-0.15) at a resonance: the model track's 0.158 lies at its upper "
    "end. So the flexible "
    "track's P2 is not unrealistically undamped by that yardstick: a P2 damping ratio of 5-7 % "
    "is what the standard P2 formula assumes. The resonance is softer (41 against 56 Hz) because"
    " Zhai's pad and ballast values give 87 MN/m per rail against the 150 MN/m of Jenkins' "
    "track; a stiffer or better damped track is a change of the track data "
    "(configs/tracks/chn60_ballasted.yaml, Zhai's values), not made here."
)


def speeds_text(sp) -> str:
    """The speed table's reading, its numbers taken from the stored figures."""

    def span(kmh, key, fmt=".2f"):
        v = np.array(sp[kmh][key], dtype=float)
        return f"{v.min():{fmt}}-{v.max():{fmt}}"

    def over(kmh, key, limit_key):
        v = np.array(sp[kmh][key], dtype=float)
        return int(np.sum(v > np.array(sp[kmh][limit_key], dtype=float)))

    speeds = list(sp)
    lines = [
        "Against EN 14363's limits with its processing (wheel forces low-pass filtered at 20 Hz, "
        "2 m sliding means: `vtenv.metrics.running_safety`; (Y/Q)2m 0.8, dQ/Q 0.6, (Sum Y)2m "
        "against Prud'homme's 10 + 2 Q0 / 3 kN) and GB 5599-1985's Sperling grades (2.5 "
        "'excellent', 2.75 'good', 3.0 'pass'):"
    ]
    for kmh in speeds:
        lines.append(
            f" at {kmh} km/h (Y/Q)2m {span(kmh, 'derailment_quotient_2m_max')}, dQ/Q "
            f"{span(kmh, 'unloading_ratio_max')}, (Sum Y)2m "
            f"{span(kmh, 'axle_lateral_force_sum_2m_max_kN', '.1f')} kN "
            f"({over(kmh, 'axle_lateral_force_sum_2m_max_kN', 'prudhomme_limit_kN')} of "
            f"{len(sp[kmh]['prudhomme_limit_kN'])} seeds over Prud'homme), Sperling lateral "
            f"{span(kmh, 'sperling_lateral')};"
        )
    lines.append(
        " so at the 209 car's service speeds (120 and 160 km/h) the car is well inside every "
        "limit (line tests of such cars report dQ/Q of roughly 0.2-0.4 after the standards' "
        "processing, issue 14's figure, not a checked source; the model's 160 km/h values lie "
        "at the low end of it). The raw 1 ms dQ/Q reaches 1.0 (a wheel unloaded to zero for a few "
        "milliseconds) from the P2 resonance that the spectrum's shortest waves excite (1-1.5 "
        "m: 30-44 Hz at 160 km/h); the standard's 20 Hz low-pass removes exactly this resonance, "
        "and the spectrum's band is its source's, so the raw value says nothing of the car's "
        "safety. The frame's 0.5-10 Hz peaks can pass 8 m/s^2 singly without the six successive "
        "peaks of the hunting rule: the frame vibration below, leaking through the filter's "
        "upper edge."
    )
    return "".join(lines)


FRAME_TEXT = (
    "The unfiltered peak is a bogie-frame lateral vibration at 15-20 Hz: the frame on its "
    "primary lateral springs (4 x 4.6 MN/m) with no primary lateral damping at all (the config's"
    " cy = 0, 'none on the 209 bogie'), excited by the wheel-rail forces of 2-3 m waves at 160 "
    "km/h. The hunting criterion filters it out (0.5-10 Hz, under the 8 m/s^2 limit). A real 209"
    " bogie is not undamped there: its axle boxes are guided by dry-friction pillars (209-series"
    " descriptions: elastic location with dry-friction guide pillars), whose friction damps "
    "this; 20 kN s/m of viscous primary lateral damping per box, as a stand-in, takes a third "
    "off the peak. The pillars' friction is not in the config (no value for it was found)."
)

CHN60_TEXT = (
    "Built in as `CHN60` (`vtenv/physics/profiles/rails.py`, `chn60_upright`): the GB/T 2585 60 "
    "kg/m head as an arc construction, crown R300, R80, gauge and field corners R13, tangent to "
    "head sides at 1:20 at the 73 mm head width (rail height 176 mm, head width 73 mm: the "
    "standard's dimensions as published by rail suppliers, e.g. railroad-fastener.com, 'Detailed "
    "explanation of 60kg/m rail parameters'). The same construction with 60E1's 72 mm head and "
    "20.456 mm crown chord gives 60E1's published R80/R13 chord (52.053 mm) and lies within 40 "
    "um of the benchmark's UIC60 file (tests/physics/test_profiles.py), so the construction is "
    "checked; what is not is CHN60's R300/R80 chord, for which no source was found: 60E1's "
    "20.456 mm is used (a choice, in the profile's source string). CHN60 is then 60E1 with its "
    "R80 carried 0.6 mm further out on each side to the wider head: the crown is the same, the "
    "gauge corner lies 0.5 mm further from the head's axis (figure). The Chinese gauge is "
    "measured 16 mm below the top of rail; the contact set-up measures it 14 mm down for every "
    "rail (vtenv/physics/contact/pair.py, not changed here)."
)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="coarser critical-speed search")
    parser.add_argument(
        "--report-only", action="store_true", help="rewrite VALIDATION.md from the stored JSON"
    )
    parser.add_argument(
        "--only",
        metavar="PARTS",
        help="comma-separated parts to measure again (e.g. speeds,tangent,tracks), the others "
        "kept from the stored JSON; VALIDATION.md is rewritten from the whole",
    )
    args = parser.parse_args()
    if args.only:
        import json

        parts = {
            "static": static_equilibrium, "klingel": klingel, "rotation": rotational_resistance,
            "p2": p2_resonance, "speeds": tangent_speeds, "frame_check": frame_acceleration_check,
            "chn60": chn60_section, "pinned_pinned": pinned_pinned, "tracks": track_comparison,
            "tangent": tangent_case, "critical": lambda: critical_speeds(args.quick),
        }  # fmt: skip
        chosen = [p.strip() for p in args.only.split(",") if p.strip()]
        unknown = [p for p in chosen if p not in parts]
        if unknown:
            parser.error(f"--only {args.only!r}: unknown part(s) {unknown}; expected some of "
                         f"{sorted(parts)}")  # fmt: skip
        stored = HERE / "results" / "validation_vehicle.json"
        data = json.loads(stored.read_text())
        for part in chosen:
            data[part] = parts[part]()
        data["machine"] = machine()
        data.setdefault("remeasured", {})
        for part in chosen:
            data["remeasured"][part] = data["machine"]["date"]
        stored.write_text(json.dumps(data, indent=2, default=float) + "\n")
        (HERE / "VALIDATION.md").write_text(report(data))
        print(f"measured {chosen} again; written {stored} and {HERE / 'VALIDATION.md'}")
        return 0
    if args.report_only:
        import json

        data = json.loads((HERE / "results" / "validation_vehicle.json").read_text())
        (HERE / "VALIDATION.md").write_text(report(data))
        print(f"written {HERE / 'VALIDATION.md'} from the stored figures")
        return 0
    started = time.perf_counter()
    data = {
        "machine": machine(),
        "static": static_equilibrium(),
        "klingel": klingel(),
        "curve": [
            curve_case("paper_curve_R1000_chn60", "rigid"),
            curve_case("paper_curve_R1000_chn60"),
            curve_case("paper_curve_R1000", "rigid"),
            curve_case("paper_curve_R1000"),
            curve_case("paper_curve_R1000_s1002", "rigid"),
            curve_case("paper_curve_R1000_s1002"),
        ],
        "rotation": rotational_resistance(),
        "p2": p2_resonance(),
        "speeds": tangent_speeds(),
        "frame_check": frame_acceleration_check(),
        "chn60": chn60_section(),
        "pinned_pinned": pinned_pinned(),
        "tracks": track_comparison(),
    }
    try:
        data["tangent"] = tangent_case()
    except ImportError as error:
        print(f"tangent case skipped: {error}")
    try:
        data["critical"] = critical_speeds(args.quick)
    except ImportError as error:
        print(f"critical speeds skipped: {error}")
    data["wall_s"] = time.perf_counter() - started
    (HERE / "VALIDATION.md").write_text(report(data))
    path = write("validation_vehicle", {k: v for k, v in data.items() if k != "machine"})
    print(report(data))
    print(f"written {HERE / 'VALIDATION.md'} and {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
