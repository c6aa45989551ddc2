"""A scenario's simulation, ready to run, and its time histories as files (npz, csv).

:func:`prepare_simulation` is :func:`vtenv.config.scenario.build` plus the notes that go into
``run.json``: the car starts from its static equilibrium on perfect track, so ``build`` fades the
irregularity in ahead of the front wheelset (zero up to 2 m ahead, then a 25 m cos^2 ramp).

:func:`simulate_scenario` is ``vtenv simulate``'s run as library code: a validated scenario (see
:func:`load_simulation_scenario`) run into a directory with every file of the command, or
``run.json`` alone for a run that derails or diverges.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import os
import shlex
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vtenv import __version__
from vtenv.analysis.quantities import (
    DOF_NAMES,
    WHEEL_OUTPUT_NAMES,
    body_offsets,
    named_timeseries,
)
from vtenv.analysis.records import json_bytes, json_value, machine, now_utc, write_files
from vtenv.physics.vehicle import layout as V

#: Fewest recorded samples a ``vtenv simulate`` run must have (its summary needs a record).
MIN_RECORDS = 10

#: Every file ``vtenv simulate`` may write (``timeseries.csv`` only with ``--csv``).
SIMULATE_FILES = (
    "scenario_resolved.yaml",
    "run.json",
    "timeseries.npz",
    "timeseries.csv",
    "summary.json",
    "wheelset_lateral.png",
    "wheel_forces.png",
    "derailment_quotient.png",
    "accelerations.png",
)


def prepare_simulation(scenario):
    """(``Simulation``, notes) of ``scenario``; notes record the irregularity's lead-in.

    Raises ValueError (bad input) as :func:`~vtenv.config.scenario.build` does.
    """
    from vtenv.config.scenario import build

    sim = build(scenario)
    if sim.irregularity_lead_in is None:
        return sim, {}
    start, end = sim.irregularity_lead_in
    notes = {
        "irregularity_fade_in": {
            "from_m": round(start, 3),
            "to_m": round(end, 3),
            "shape": "cos^2",
            "reason": "the car starts in equilibrium on perfect track; the irregularity is zero "
            "before from_m and faded in up to to_m",
        }
    }
    return sim, notes


# ------------------------------------------------------------------------------------------------
# Time histories as files
# ------------------------------------------------------------------------------------------------


def _layout_names(results, sim) -> tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...]]:
    """(coordinate names, body names, yaw-damper names) of the run's vehicle layout.

    The freight wagon (``vtenv.physics.freight``) records 59 coordinates and has no yaw
    dampers; its first 35 coordinates are named like the passenger car's bodies' (bolsters in
    the frame slots), so the named quantities below are the same for both.
    """
    dof_names = tuple(results.meta.get("dof_names", DOF_NAMES))
    layout = getattr(sim, "layout", V)
    dampers = tuple(V.YAW_DAMPER_NAMES[: results.damper_force.shape[1]])
    return dof_names, tuple(layout.BODY_NAMES), dampers


def timeseries_arrays(results, sim) -> dict[str, np.ndarray]:
    """Everything ``timeseries.npz`` holds: the raw records and the named quantities.

    Raw (SI, as :class:`~vtenv.physics.simulator.Results`): ``t``, ``s`` (car-centre position),
    ``q``, ``qd``, ``acc`` (n, 35), ``wheel`` (n, 8, columns ``wheel_columns``),
    ``damper_force`` (n, 4); names ``dof_names``, ``wheel_names``, ``wheel_columns``,
    ``yaw_damper_names``, ``body_names`` and ``body_x_m``; the named quantities of
    :func:`~vtenv.analysis.quantities.named_timeseries`.
    """
    dof_names, body_names, damper_names = _layout_names(results, sim)
    arrays = {
        "t": results.t,
        "s": results.s,
        "q": results.q,
        "qd": results.qd,
        "acc": results.acc,
        "wheel": results.wheel,
        "damper_force": results.damper_force,
        "dof_names": np.array(dof_names),
        "wheel_names": np.array(V.WHEEL_NAMES),
        "wheel_columns": np.array(WHEEL_OUTPUT_NAMES),
        "yaw_damper_names": np.array(damper_names, dtype=str),
        "body_names": np.array(body_names),
        "body_x_m": body_offsets(sim),
        "speed_m_s": np.array(results.speed),
        "static_wheel_load_N": np.array(results.static_wheel_load),
    }
    arrays.update(named_timeseries(results, sim))
    return arrays


def timeseries_npz(results, sim) -> bytes:
    """``timeseries.npz`` content (compressed; strings as unicode arrays, no pickle needed)."""
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **timeseries_arrays(results, sim))
    return buffer.getvalue()


def timeseries_columns(results, sim) -> dict[str, np.ndarray]:
    """``timeseries.csv`` columns: name (unit in the name) -> values."""
    named = named_timeseries(results, sim)
    columns = {"t_s": results.t, "s_m": results.s}
    for w in range(V.N_WHEELSETS):
        columns[f"wheelset{w + 1}_lateral_mm"] = named["wheelset_lateral_m"][:, w] * 1e3
    for k, name in enumerate(V.WHEEL_NAMES):
        columns[f"Y_{name}_kN"] = named["wheel_Y_N"][:, k] * 1e-3
    for k, name in enumerate(V.WHEEL_NAMES):
        columns[f"Q_{name}_kN"] = named["wheel_Q_N"][:, k] * 1e-3
    for k, name in enumerate(V.WHEEL_NAMES):
        columns[f"YQ_{name}"] = named["derailment_quotient"][:, k]
    for f in range(2):
        columns[f"frame{f + 1}_lateral_acc_ms2"] = named["frame_lateral_acc_ms2"][:, f]
    columns["carbody_lateral_acc_ms2"] = named["carbody_lateral_acc_ms2"]
    columns["carbody_vertical_acc_ms2"] = named["carbody_vertical_acc_ms2"]
    dof_names, _, damper_names = _layout_names(results, sim)
    for k, name in enumerate(damper_names):
        columns[f"yaw_damper_{name}_kN"] = results.damper_force[:, k] * 1e-3
    for i, name in enumerate(dof_names):
        coordinate = i % V.COORDS_PER_BODY
        translation = coordinate in (V.LATERAL, V.VERTICAL) or name.endswith(".longitudinal")
        unit = "m" if translation else "rad"
        columns[f"{name}_{unit}"] = results.q[:, i]
    return columns


#: What the ``timeseries.csv`` column prefixes mean (units are in the names).
CSV_NOTES = (
    "t_s time; s_m car-centre track position; wheelsetN_lateral_mm + left; Y_<wheel>_kN lateral "
    "force of the wheel on its rail, + towards that rail's field side; Q_<wheel>_kN vertical, + "
    "down; YQ_<wheel> signed Y/Q (empty where Q < 1 kN); accelerations relative to the track "
    "frame; <body>.<coordinate>_m|_rad the generalized coordinates (layout.py); wheels 1L..4R "
    "from the front, L/R facing the direction of travel"
)


def timeseries_csv(results, sim) -> bytes:
    """``timeseries.csv`` content: one header row, one row per record, empty for NaN."""
    columns = timeseries_columns(results, sim)
    values = np.column_stack(list(columns.values()))
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in values:
        writer.writerow(["" if not math.isfinite(v) else f"{v:.9g}" for v in row])
    return buffer.getvalue().encode()


def load_simulation_scenario(path: str, duration: float | None = None):
    """The validated scenario of ``path`` (a file or a built-in name), with ``duration`` (s)
    replacing its ``duration_s`` when given; ValueError with a one-line message otherwise."""
    from vtenv.config.scenario import load_scenario, validate

    scenario = load_scenario(path)
    if duration is not None:
        try:
            scenario = dataclasses.replace(scenario, duration_s=float(duration))
            validate(scenario)
        except ValueError as error:
            raise ValueError(f"{path} with --duration {duration:g}: {error}") from None
    shortest = MIN_RECORDS / scenario.record_rate_hz
    if scenario.duration_s < shortest - 1e-12:
        where = f"--duration {duration:g}" if duration is not None else f"{path}: duration_s"
        raise ValueError(
            f"{where} s: expected at least {shortest:g} s ({MIN_RECORDS} records at "
            f"{scenario.record_rate_hz:g} Hz)"
        )
    return scenario


def _run_record(command, scenario, path, status: str, extra: dict) -> dict:
    cfg = scenario.irregularity
    record = {
        "status": status,
        "command": shlex.join(command),
        "argv": list(command),
        "vtenv_version": __version__,
        "created_utc": now_utc(),
        "scenario": scenario.name,
        "scenario_file": os.fspath(Path(path).resolve()) if Path(path).is_file() else str(path),
        "duration_s": scenario.duration_s,
        "seeds": {"irregularity": cfg.seed if cfg.spectrum is not None else None},
        "machine": machine(),
    }
    record.update(extra)
    return json_value(record)


def _simulate_files(
    results, scenario, sim, summary, notes, command, path, csv_wanted, figures_wanted=True
) -> dict:
    import yaml

    from vtenv.analysis import figures

    files = {
        "scenario_resolved.yaml": yaml.safe_dump(
            scenario.resolved(), sort_keys=False, default_flow_style=False
        ).encode(),
        "timeseries.npz": timeseries_npz(results, sim),
    }
    if csv_wanted:
        files["timeseries.csv"] = timeseries_csv(results, sim)
    files["summary.json"] = json_bytes(summary)
    if figures_wanted:
        named = named_timeseries(results, sim)
        design = scenario.track.design_geometry()
        files["wheelset_lateral.png"] = figures.wheelset_lateral_png(named, summary, design)
        files["wheel_forces.png"] = figures.wheel_forces_png(named, summary, design)
        files["derailment_quotient.png"] = figures.derailment_quotient_png(named, summary, design)
        files["accelerations.png"] = figures.accelerations_png(results.t, named, summary)
    from vtenv.physics.step_rule import given_step

    extra = dict(notes)
    extra["wall_s"] = summary["wall_s"]
    # the integration step and the rule that chose it (dt_s: auto) or "given"
    extra["step"] = getattr(sim, "step_choice", None) or given_step(sim.dt)
    extra["step"] = extra["step"].to_dict()
    extra["files"] = ["run.json", *files]
    if csv_wanted:
        extra["timeseries_csv_notes"] = CSV_NOTES
    files["run.json"] = json_bytes(_run_record(command, scenario, path, "ok", extra))
    return files


def _remove_stale(out: Path, keep) -> None:
    """Remove the ``vtenv simulate`` files of an earlier run that this run did not write."""
    for name in SIMULATE_FILES:
        if name not in keep:
            (out / name).unlink(missing_ok=True)


@dataclass(frozen=True)
class SimulateOutcome:
    """What :func:`simulate_scenario` did: ``status`` "ok", "derailed" or "diverged"; the
    summary.json mapping (None unless ok); the error message (None when ok); the files written;
    the notes of :func:`~vtenv.analysis.simulate.prepare_simulation`."""

    status: str
    summary: dict | None
    error: str | None
    files: tuple[str, ...]
    notes: dict = field(default_factory=dict)


def simulate_scenario(
    scenario,
    source,
    out: Path,
    command: list[str],
    *,
    csv: bool = False,
    figures: bool = True,
    progress=None,
) -> SimulateOutcome:
    """``vtenv simulate``'s run of a validated ``scenario`` into ``out`` (``source``: the file or
    name it came from, for run.json): every file of the command, or run.json alone for a run that
    derails or diverges. Raises ValueError for bad input found when building or before the first
    step. ``vtenv sweep`` runs each of its runs through this function (``figures`` False leaves
    out the four PNGs, 85 % of a short run's time; the other files are the same)."""
    from vtenv.analysis.summary import summarize
    from vtenv.physics.simulator import SimulationDerailed, SimulationDiverged

    sim, notes = prepare_simulation(scenario)
    try:
        results = sim.run(
            scenario.duration_s, record_rate=scenario.record_rate_hz, progress=progress
        )
    except SimulationDiverged as error:
        status = "derailed" if isinstance(error, SimulationDerailed) else "diverged"
        record = _run_record(command, scenario, source, status, dict(notes))
        record["error"] = str(error)
        record["files"] = ["run.json"]
        write_files(out, {"run.json": json_bytes(record)})
        _remove_stale(out, ("run.json",))
        return SimulateOutcome(status, None, str(error), ("run.json",), notes)
    summary = summarize(results, scenario, sim.vehicle, sim)
    files = _simulate_files(results, scenario, sim, summary, notes, command, source, csv, figures)
    write_files(out, files)
    _remove_stale(out, files)
    return SimulateOutcome("ok", summary, None, tuple(files), notes)


__all__ = [
    "MIN_RECORDS",
    "SIMULATE_FILES",
    "SimulateOutcome",
    "load_simulation_scenario",
    "simulate_scenario",
    "CSV_NOTES",
    "prepare_simulation",
    "timeseries_arrays",
    "timeseries_columns",
    "timeseries_csv",
    "timeseries_npz",
]
