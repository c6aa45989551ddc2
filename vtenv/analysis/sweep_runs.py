"""One run of a study, in whichever process executes it: :func:`execute_run` of a task of
:meth:`~vtenv.analysis.sweep_spec.Run.to_task` (kind simulate, critical_speed or evaluate) into
its row of the table, never raising. No Ray here: the Ray executor
(:mod:`vtenv.analysis.sweep_ray`) ships :func:`execute_run` to its workers. Re-exported by
:mod:`vtenv.analysis.sweep`.
"""

from __future__ import annotations

import json
import os
import time
import traceback
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import yaml

#: summary.json keys left out of the table (documentation text, the same in every run).
OMITTED_KEYS = ("conventions", "wheel_names")
#: Amplitudes (mm) of the equivalent conicity reported with kind critical_speed.
CONICITY_AMPLITUDES_MM = (1.0, 2.0, 3.0)


def flatten(summary: dict, omit: Iterable[str] = OMITTED_KEYS) -> dict:
    """summary.json as table columns: a mapping's entries as ``key.sub`` (``wheel_..._kN.1L``),
    a list's as ``key.1``, ``key.2``, ... (wheelsets from the front); other values as they are."""
    out = {}
    for key, value in summary.items():
        if key in omit:
            continue
        if isinstance(value, dict):
            for sub, item in value.items():
                out[f"{key}.{sub}"] = item
        elif isinstance(value, list | tuple):
            for i, item in enumerate(value):
                out[f"{key}.{i + 1}"] = item
        else:
            out[key] = value
    return out


def _conicity(sim) -> dict:
    """Equivalent conicity of the run's mounted pair at CONICITY_AMPLITUDES_MM (None if the
    table cannot be made)."""
    from vtenv.physics.contact.characteristics import equivalent_conicity, geometry_table

    lateral = np.arange(-80, 81) * 1.0e-4  # +-8 mm, 0.1 mm
    try:
        table = geometry_table(sim.pair, lateral, roll="free")
        values = equivalent_conicity(table, np.array(CONICITY_AMPLITUDES_MM) * 1e-3)
    except (RuntimeError, ValueError):
        return {f"equivalent_conicity_{a:g}mm": None for a in CONICITY_AMPLITUDES_MM}
    return {
        f"equivalent_conicity_{a:g}mm": float(v)
        for a, v in zip(CONICITY_AMPLITUDES_MM, values, strict=True)
    }


def _run_critical_speed(scenario, out: Path, task: dict) -> dict:
    from vtenv.analysis import critical_speed as CS
    from vtenv.analysis.records import json_bytes as _json_bytes
    from vtenv.analysis.records import write_files

    vehicle = scenario.vehicle_params()
    options = dict(task["options"])
    kwargs = {k: options[k] for k in options if k != "yaw_dampers"}
    low = kwargs.get("low_kmh", CS.LOW_KMH)
    sim = CS.new_simulation(vehicle, low / 3.6, contact=scenario.contact, dt=scenario.dt_s)
    result = CS.critical_speed(
        vehicle,
        contact=scenario.contact,
        dt=scenario.dt_s,
        yaw_dampers=options.get("yaw_dampers", True),
        **kwargs,
    )
    record = result.to_dict()
    record.update(_conicity(sim))
    record["scenario"] = scenario.resolved()
    write_files(out, {"critical_speed.json": _json_bytes(record)})
    row = {k: v for k, v in record.items() if k not in ("trials", "method", "meta", "scenario")}
    row["critical_speed_status"] = row.pop("status")  # the run's status is the table's own
    row["trials"] = len(result.trials)
    return row


def evaluate_controller(env_id: str, env_kwargs: dict, controller: dict, seeds: list[int]):
    """kind evaluate: ``vtenv evaluate``'s comparison of one controller (``{"baseline": name}``
    or ``{"policy": directory}``) on ``seeds`` of the env ``env_id(**env_kwargs)``: the
    :class:`agents.evaluation.Comparison` (name "baseline name" or "policy")."""
    from agents.evaluation import compare, make_baseline
    from agents.training import TrainedPolicy, make_env

    env = make_env(env_id, env_kwargs)
    try:
        if "baseline" in controller:
            name, law = controller["baseline"], make_baseline(controller["baseline"], env)
        else:
            name, law = "policy", TrainedPolicy(controller["policy"])
        return compare(env, {name: law}, list(seeds))
    finally:
        env.close()


def _run_evaluate(task: dict, out: Path) -> dict:
    """kind evaluate: the run's row (pooled metrics of ``vtenv evaluate --json``, the safety
    stop causes as ``safety_stop_causes.<criterion>``, ``episode_count``, ``env_steps``, the
    env's ``yq_limit``); writes comparison.json
    (as ``vtenv evaluate --out``, per-episode rows included) and evaluation.json."""
    from agents.evaluation import write_json

    options = task["options"]
    seeds = list(range(options["seed_start"], options["seed_start"] + options["episodes"]))
    comparison = evaluate_controller(
        options["env_id"], task["scenario"], options["controller"], seeds
    )
    write_json(comparison, out / "comparison.json")
    meta = {
        "env_id": options["env_id"],
        "env_kwargs": task["scenario"],
        "controller": options["controller"],
        "seeds": seeds,
        "function": "vtenv.analysis.sweep.evaluate_controller",
    }
    (out / "evaluation.json").write_text(json.dumps(meta, indent=2, default=str) + "\n")
    ((name, record),) = comparison.to_json().items()
    row = {k: v for k, v in record.items() if k not in ("episodes", "seeds", "ratio_to_passive")}
    row = flatten(row)
    row["episode_count"] = len(seeds)
    row["env_steps"] = sum(e.steps for e in comparison.episodes[name])
    from vtenv.env.config import EnvConfig

    row["yq_limit"] = EnvConfig.from_mapping(task["scenario"]).yq_limit  # the plots' limit line
    return row


def execute_run(task: dict, out_dir: str) -> dict:
    """Run one task of :meth:`Run.to_task` into ``out_dir/runs/<run_id>/``; never raises: a
    failure is a row with status "error" and its message (traceback in error.txt).

    Kind simulate goes through :func:`vtenv.analysis.simulate.simulate_scenario`, the function
    ``vtenv simulate`` runs, so summary.json holds the same numbers as ``vtenv simulate`` of the
    run's scenario (written there as ``scenario_resolved.yaml``).
    """
    started = time.perf_counter()
    out = Path(out_dir) / "runs" / task["run_id"]
    row = {
        "run_id": task["run_id"],
        "status": "error",
        "error": None,
        "worker": f"{os.uname().nodename}:{os.getpid()}",
    }
    row.update(task["params"])
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / "error.txt").unlink(missing_ok=True)
        if task["kind"] == "evaluate":
            row.update(_run_evaluate(task, out))
            row["status"] = "ok"
            row["task_wall_s"] = round(time.perf_counter() - started, 3)
            return row
        from vtenv.config.scenario import scenario_from_dict

        scenario = scenario_from_dict(task["scenario"], task["base_dir"])
        if task["kind"] == "critical_speed":
            row.update(_run_critical_speed(scenario, out, task))
            row["status"] = "ok"
        else:
            from vtenv.analysis.records import PROG
            from vtenv.analysis.simulate import simulate_scenario

            source = out / "scenario.yaml"
            source.write_text(yaml.safe_dump(task["scenario"], sort_keys=False))
            command = [PROG, "simulate", str(source), "--out", str(out)]
            files = task.get("files", {})
            if files.get("csv"):
                command.append("--csv")
            outcome = simulate_scenario(
                scenario,
                str(source),
                out,
                command,
                csv=files.get("csv", False),
                figures=files.get("figures", True),
            )
            row["status"] = outcome.status
            row["error"] = outcome.error
            if outcome.summary is not None:
                row.update(flatten(outcome.summary))
    except Exception as error:  # noqa: BLE001 -- a failed run is a row; the others go on
        row["status"] = "error"
        row["error"] = f"{type(error).__name__}: {error}"
        try:
            out.mkdir(parents=True, exist_ok=True)
            (out / "error.txt").write_text(traceback.format_exc())
        except OSError:
            pass
    row["task_wall_s"] = round(time.perf_counter() - started, 3)
    return row
