"""A scenario's simulation, ready to run, and its time histories as files (npz, csv).

:func:`prepare_simulation` is :func:`vtenv.config.scenario.build` plus the notes that go into
``run.json``: the car starts from its static equilibrium on perfect track, so ``build`` fades the
irregularity in ahead of the front wheelset (zero up to 2 m ahead, then a 25 m cos^2 ramp).
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from vtenv.analysis.quantities import (
    DOF_NAMES,
    WHEEL_OUTPUT_NAMES,
    body_offsets,
    named_timeseries,
)
from vtenv.physics.vehicle import layout as V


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


__all__ = [
    "CSV_NOTES",
    "prepare_simulation",
    "timeseries_arrays",
    "timeseries_columns",
    "timeseries_csv",
    "timeseries_npz",
]
