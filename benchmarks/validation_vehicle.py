"""Validation report of the passenger car (issues 3 and 4): writes benchmarks/VALIDATION.md.

    python benchmarks/validation_vehicle.py [--quick]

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
    ("unloading_ratio_max", "dQ/Q max", None),
    ("axle_lateral_force_sum_max_kN", "Sum Y (2 m) max [kN]", None),
    ("frame_lateral_accel_peak_ms2", "frame lateral accel peak [m/s^2]", None),
    ("sperling_lateral", "Sperling lateral", None),
    ("sperling_vertical", "Sperling vertical", None),
    ("wall_s", "wall time [s]", None),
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
        out[name] = {track: run[3] for track, run in runs.items()}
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


def curve_case(name, track=None):
    scenario, sim, res, _ = run_scenario(name, track)
    lateral, inner, outer = [], None, None
    for k, w in enumerate(V.WHEELSETS):
        s_w = res.s + sim.tables.bodies[w, M.BODY_X]
        inside = (s_w > CIRCLE[0] + 10) & (s_w < CIRCLE[1] - 10)
        lateral.append(float(np.mean(res.dof(w, V.LATERAL)[inside]) * 1e3))
        if k == 0:
            # left-hand curve: the inner rail is the left one (wheel 1L), the outer the right
            inner = float(np.mean(np.abs(res.wheel[inside, 0, M.WO_LATERAL_FORCE])) / 1e3)
            outer = float(np.mean(np.abs(res.wheel[inside, 1, M.WO_LATERAL_FORCE])) / 1e3)
            flange = float(np.max(res.wheel[inside, :, M.WO_FLANGE_FORCE]))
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
        "lateral_mm": lateral,
        "leading_inner_kN": inner,
        "leading_outer_kN": outer,
        "flange_force_max_N": flange,
        "wall_s": res.wall_s,
    }


def tangent_case():
    return run_scenario("tangent_irregularity")[3]


def critical_speeds(quick: bool):
    from vtenv.analysis.critical_speed import critical_speed

    out = {}
    for name in ("manchester_vehicle1", "high_speed_car", "chinese_passenger_car"):
        result = critical_speed(vehicle(name), tolerance_kmh=10.0 if quick else 5.0)
        out[name] = dataclasses.asdict(result) if dataclasses.is_dataclass(result) else result
    return out


def report(data) -> str:
    lines = [
        "# Validation: passenger car on rigid and coupled track (issues 3 and 4)",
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
        "Mean over the circular curve. The paper ran the LM tread on Chinese 60 kg/m rail; "
        "no LM or CHN60 coordinates are public, so the case runs LMA on UIC60 inclined 1:40 "
        "(the nearest Chinese pair available) and S1002 on UIC60 1:40. Lateral forces are "
        "magnitudes on the leading wheelset's wheels.",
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
    for c in data["curve"]:
        tag = f"{c['scenario']}_{c['track']}"
        lines.append(f"![{tag}](validation_{tag}.png)")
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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="coarser critical-speed search")
    args = parser.parse_args()
    started = time.perf_counter()
    data = {
        "machine": machine(),
        "static": static_equilibrium(),
        "klingel": klingel(),
        "curve": [
            curve_case("paper_curve_R1000", "rigid"),
            curve_case("paper_curve_R1000"),
            curve_case("paper_curve_R1000_s1002", "rigid"),
            curve_case("paper_curve_R1000_s1002"),
        ],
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
