"""Parameter studies: a grid or random set of runs of one base scenario, one table of results.

``vtenv sweep SWEEP.yaml --out DIR`` reads a study (:func:`load_sweep`), validates every run
before any starts (:func:`expand`: each run's scenario is built and checked as ``vtenv simulate``
would, and an error names the sweep key, the value and what was expected), runs those not done
yet (:func:`run_sweep`) on an executor -- one after another in this process, or as Ray tasks
(:mod:`vtenv.analysis.sweep_ray`, the only module that imports ``ray``) -- and streams one row per
finished run into ``DIR/results.csv`` (and ``DIR/results.jsonl``, the typed record the next
invocation resumes from).

SWEEP.yaml (every key checked; unknown keys are errors):

| key | meaning |
|---|---|
| name | the study's name (default: the file's stem) |
| kind | ``simulate`` (default: each run is ``vtenv simulate`` of its scenario, writing the same |
|  | files and summary.json), ``critical_speed`` (each run is the bisection of |
|  | :mod:`vtenv.analysis.critical_speed` on the run's vehicle and contact model, with the |
|  | equivalent conicity of its wheel-rail pair) or ``evaluate`` (each run is ``vtenv |
|  | evaluate`` of one controller on held-out seeds of the Gymnasium env: see below) |
| scenario | the base scenario: a built-in name or a YAML path (relative to SWEEP.yaml); with |
|  | kind evaluate optional: the env key ``scenario`` of every run |
| experiment | kind evaluate only: the experiment (built-in name or YAML path, default |
|  | ``ppo_yaw_damper``) whose evaluation env (env id, env_kwargs, first held-out seed) the |
|  | study starts from, as ``vtenv evaluate --experiment`` does |
| set | ``{key: value}`` applied to every run (a dotted scenario key, as below) |
| grid | ``{key: [values]}``: every combination, the first key varying slowest |
| random | ``{samples: N, seed: S, parameters: {key: DISTRIBUTION}}``; a distribution is |
|  | ``{uniform: [lo, hi]}``, ``{loguniform: [lo, hi]}``, ``{randint: [lo, hi]}`` (hi included) |
|  | or ``{choice: [values]}``; with a grid too, every sample is combined with every grid point |
| files | kind simulate: ``{figures: false, csv: false}`` (default): whether each run also |
|  | writes ``vtenv simulate``'s four PNGs (about 5 s a run) and timeseries.csv |
| critical_speed | with kind critical_speed: ``low_kmh``, ``high_kmh``, ``tolerance_kmh``, |
|  | ``duration_s``, ``perturbation_mm``, ``yaw_dampers`` (as ``vtenv critical-speed``) |

A key is a dotted path into the scenario mapping: ``speed_kmh``, ``duration_s``,
``track.model``, ``irregularity.seed``, ``contact.friction``,
``vehicle_overrides.back_to_back``, ``vehicle_overrides.yaw_damper.series_stiffness``.

Kind ``evaluate`` (a study over env keys): the keys of ``set``, ``grid`` and ``random`` are the
env's own config keys (:class:`vtenv.env.config.EnvConfig`, e.g. ``speed_kmh``, ``track``,
``irregularity_scale``, ``irregularity_spectrum``, ``conicity``, ``wheel_profile``,
``friction``, ``observation_noise``, ``observation_delay_steps``, ``actuator_bandwidth_hz``;
not dotted), plus three run keys: ``controller`` (required: a baseline of
:data:`agents.evaluation.BASELINES` -- ``passive``, ``skyhook``, ``pd``, ``lqr`` -- or a policy
directory of ``vtenv train``, relative to SWEEP.yaml), ``seed_start`` (first held-out
seed, default the experiment's ``test_seed_start``) and ``episodes`` (default 5). A run's env is
the experiment's evaluation env with those keys set (a ``speed_kmh`` replaces the experiment's
``speed_range_kmh``); every run is checked as the env checks its options
(:func:`vtenv.env.yaw_damper.check_config`: unknown key, bad value, the scenario it resolves,
rates, noise channels) and a policy's observation and action spaces (``actuators``,
``full_state``) against the run's env before any run starts. A run is
:func:`evaluate_controller`, the comparison ``vtenv evaluate`` runs
(:func:`agents.evaluation.compare`); its row holds the pooled metrics of ``vtenv evaluate
--json`` (``lateral_force_rms_kN``, ``frame_accel_rms_ms2``, ``hunting_share``,
``derailment_quotient_2m_max``, ``safety_stops``, ...; ``safety_stop_causes.<criterion>``),
``episode_count``, ``env_steps`` and the env's ``yq_limit``; ``runs/<run_id>/comparison.json``
is ``vtenv evaluate``'s JSON (per-episode rows included). Safety stops are results, not
failures: the run's status is ``ok``; a run that raises (a policy that cannot be loaded) is
``error``. The plots: held-out metrics against ``speed_kmh`` (or the first swept env key) per
controller, and the hunting map of x key against controller.

Each run has an id, the first 12 hex digits of the SHA-256 of its kind, its options and its
resolved scenario (canonical JSON; kind evaluate: its env config with every default filled
in, the controller as written, the seeds), so the same run has the same id in every invocation
and on every machine; its files go into ``DIR/runs/<run_id>/``. Status ``ok``, ``derailed`` or
``diverged`` (the run's own outcome, as ``vtenv simulate`` reports it) is final and the run is
skipped next time; ``error`` (an exception: the message is in the ``error`` column, the traceback
in ``runs/<run_id>/error.txt``) is retried.

The modules: :mod:`vtenv.analysis.sweep_spec` reads SWEEP.yaml (:func:`load_sweep`),
:mod:`vtenv.analysis.sweep_expand` makes and checks its runs (:func:`expand`),
:mod:`vtenv.analysis.sweep_runs` executes one (:func:`execute_run`), and this module keeps the
table and the driver (:func:`run_sweep`, :func:`sweep_command`) and re-exports every public name.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from vtenv.analysis.sweep_expand import expand, parameter_sets, run_id, set_key
from vtenv.analysis.sweep_runs import (
    CONICITY_AMPLITUDES_MM,
    OMITTED_KEYS,
    evaluate_controller,
    execute_run,
    flatten,
)
from vtenv.analysis.sweep_spec import (
    CRITICAL_OPTIONS,
    DEFAULT_EPISODES,
    DEFAULT_EXPERIMENT,
    DISTRIBUTIONS,
    EVALUATE_KEYS,
    KINDS,
    SPACE_KEYS,
    Run,
    Sweep,
    SweepError,
    check_distribution,
    load_sweep,
    number_text,
    sweep_from_dict,
)

#: Statuses after which a run is not run again.
FINAL_STATUSES = ("ok", "derailed", "diverged")
#: Columns every row starts with, before the parameters and the results.
LEAD_COLUMNS = ("run_id", "status", "error", "task_wall_s", "worker")
TABLE = "results.csv"
RECORD = "results.jsonl"


# ------------------------------------------------------------------------------------------------
# The table
# ------------------------------------------------------------------------------------------------


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if not math.isfinite(value) else repr(value)
    if isinstance(value, dict | list | tuple):
        return json.dumps(value)
    return str(value)


class ResultTable:
    """``DIR/results.jsonl`` (appended, one JSON row per finished run, the latest row of a run
    wins) and ``DIR/results.csv`` (rewritten atomically after every row: the latest row of each
    run, columns LEAD_COLUMNS, the swept keys, then the results in first-seen order)."""

    def __init__(self, out: Path, parameter_keys: list[str]):
        self.out = Path(out)
        self.parameter_keys = list(parameter_keys)
        self.rows: dict[str, dict] = {}
        record = self.out / RECORD
        if record.is_file():
            for line in record.read_text(encoding="utf-8").splitlines():
                if line.strip():
                    try:
                        row = json.loads(line)
                    except json.JSONDecodeError:  # a line cut by a killed run
                        continue
                    self.rows[row["run_id"]] = row

    def done(self) -> set[str]:
        """Ids of runs with a final status (not run again)."""
        return {k for k, row in self.rows.items() if row.get("status") in FINAL_STATUSES}

    def add(self, row: dict) -> None:
        self.out.mkdir(parents=True, exist_ok=True)
        with open(self.out / RECORD, "a", encoding="utf-8") as stream:
            stream.write(json.dumps(row, default=str) + "\n")
            stream.flush()
            os.fsync(stream.fileno())
        self.rows[row["run_id"]] = row
        self.write_csv()

    def columns(self) -> list[str]:
        columns = list(LEAD_COLUMNS) + [k for k in self.parameter_keys if k not in LEAD_COLUMNS]
        seen = set(columns)
        for row in self.rows.values():
            for key in row:
                if key not in seen:
                    seen.add(key)
                    columns.append(key)
        return columns

    def write_csv(self) -> None:
        columns = self.columns()
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(columns)
        for row in self.rows.values():
            writer.writerow([_cell(row.get(c)) for c in columns])
        temporary = self.out / f".{TABLE}.tmp"
        temporary.write_text(buffer.getvalue(), encoding="utf-8")
        os.replace(temporary, self.out / TABLE)


def read_table(path: str | Path) -> list[dict]:
    """Rows of a results.csv (or of the DIR holding it) with numbers, booleans and empty cells
    (None) converted back."""
    path = Path(path)
    if path.is_dir():
        path = path / TABLE

    def convert(text: str):
        if text == "":
            return None
        if text in ("True", "False"):
            return text == "True"
        try:
            return int(text)
        except ValueError:
            pass
        try:
            return float(text)
        except ValueError:
            return text

    with open(path, newline="", encoding="utf-8") as stream:
        return [{k: convert(v) for k, v in row.items()} for row in csv.DictReader(stream)]


# ------------------------------------------------------------------------------------------------
# Executors and the driver
# ------------------------------------------------------------------------------------------------

#: An executor maps tasks to rows, yielding each row as its run finishes (any order).
Executor = Callable[[list[dict], str], Iterator[dict]]


def serial_executor(tasks: list[dict], out_dir: str) -> Iterator[dict]:
    """The runs one after another in this process."""
    for task in tasks:
        yield execute_run(task, out_dir)


@dataclass
class SweepReport:
    """What :func:`run_sweep` did: runs in the study, skipped (done before), run now, and the
    statuses of those run now; the wall time of the executor (s)."""

    total: int
    skipped: int
    ran: int
    statuses: dict
    wall_s: float
    out: str


def _progress(total: int, initial: int, enabled: bool):
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, initial=initial, unit="run", dynamic_ncols=True, desc="sweep")


def run_sweep(
    sweep: Sweep,
    out: str | Path,
    executor: Executor = serial_executor,
    *,
    progress: bool = False,
    on_row: Callable[[dict], None] | None = None,
    runs: list[Run] | None = None,
) -> SweepReport:
    """Run the runs of ``sweep`` not done in ``out`` yet on ``executor``; every finished run's row
    is appended to the table as it arrives. Writes ``out/sweep.json`` (the study, its runs)."""
    out = Path(out)
    runs = expand(sweep) if runs is None else runs
    out.mkdir(parents=True, exist_ok=True)
    plan = {
        "name": sweep.name,
        "kind": sweep.kind,
        "scenario": sweep.scenario,
        "source": sweep.source,
        "set": sweep.fixed,
        "grid": sweep.grid,
        "random": sweep.random,
        "options": sweep.options,
        "parameter_keys": sweep.parameter_keys(),
        "runs": [{"run_id": r.run_id, "params": r.params} for r in runs],
    }
    (out / "sweep.json").write_text(json.dumps(plan, indent=2, default=str) + "\n")
    table = ResultTable(out, sweep.parameter_keys())
    done = table.done()
    todo = [r for r in runs if r.run_id not in done]
    statuses: dict[str, int] = {}
    bar = _progress(len(runs), len(runs) - len(todo), progress)
    started = time.perf_counter()
    try:
        if todo:
            for row in executor([r.to_task() for r in todo], str(out)):
                table.add(row)
                statuses[row["status"]] = statuses.get(row["status"], 0) + 1
                if bar is not None:
                    bar.update(1)
                    failed = sum(v for k, v in statuses.items() if k != "ok")
                    bar.set_postfix(failed=failed, refresh=False)
                if on_row is not None:
                    on_row(row)
    finally:
        if bar is not None:
            bar.close()
    table.write_csv()
    return SweepReport(
        total=len(runs),
        skipped=len(runs) - len(todo),
        ran=sum(statuses.values()),
        statuses=statuses,
        wall_s=time.perf_counter() - started,
        out=str(out),
    )


def sweep_command(
    path: str,
    out: str,
    *,
    address: str | None = None,
    num_cpus: int | None = None,
    serial: bool = False,
    quiet: bool = False,
    plots: bool = True,
    stream=None,
) -> int:
    """``vtenv sweep``: exit code 0 (every run final and ok), 1 (some run failed, derailed or
    diverged: see the table), 2 (bad input, nothing run)."""
    import sys

    stream = sys.stderr if stream is None else stream
    try:
        sweep = load_sweep(path)
        runs = expand(sweep)
    except SweepError as error:
        print(f"vtenv sweep: error: {error}", file=stream)
        return 2
    if serial:
        executor = serial_executor
        where = "in this process, one after another"
    else:
        from vtenv.analysis.sweep_ray import ray_executor

        executor = ray_executor(address=address, num_cpus=num_cpus)
        where = f"on Ray ({'a local cluster' if address is None else address})"
    table = ResultTable(Path(out), sweep.parameter_keys())
    done = table.done() & {r.run_id for r in runs}
    if not quiet:
        print(
            f"vtenv sweep: {sweep.name}: {len(runs)} runs of {sweep.kind} "
            f"({len(done)} done before, skipped), {where}; table {Path(out) / TABLE}",
            file=stream,
        )

    def on_row(row: dict) -> None:
        if row["status"] != "ok" and not quiet:
            params = ", ".join(f"{k} = {row.get(k)!r}" for k in sweep.parameter_keys())
            print(f"\nrun {row['run_id']} ({params}): {row['status']}: {row['error']}", file=stream)

    report = run_sweep(sweep, out, executor, progress=not quiet, on_row=on_row, runs=runs)
    rows = ResultTable(Path(out), sweep.parameter_keys()).rows
    final = [rows.get(r.run_id, {}).get("status") for r in runs]
    failed = sum(s != "ok" for s in final)
    written = []
    if plots:
        from vtenv.analysis.sweep_plots import write_plots

        written = write_plots(Path(out), sweep.parameter_keys(), sweep.kind)
    if not quiet:
        counts = ", ".join(f"{v} {k}" for k, v in sorted(report.statuses.items())) or "nothing"
        print(
            f"vtenv sweep: ran {report.ran} in {report.wall_s:.1f} s ({counts}); "
            f"{len(runs) - failed}/{len(runs)} ok in {Path(out) / TABLE}"
            + (f"; plots: {', '.join(written)}" if written else ""),
            file=stream,
        )
    return 0 if failed == 0 else 1


__all__ = [
    "CONICITY_AMPLITUDES_MM",
    "CRITICAL_OPTIONS",
    "DEFAULT_EPISODES",
    "DEFAULT_EXPERIMENT",
    "DISTRIBUTIONS",
    "EVALUATE_KEYS",
    "FINAL_STATUSES",
    "KINDS",
    "OMITTED_KEYS",
    "SPACE_KEYS",
    "ResultTable",
    "Run",
    "Sweep",
    "SweepError",
    "SweepReport",
    "check_distribution",
    "evaluate_controller",
    "execute_run",
    "expand",
    "flatten",
    "load_sweep",
    "number_text",
    "parameter_sets",
    "read_table",
    "run_id",
    "run_sweep",
    "serial_executor",
    "set_key",
    "sweep_command",
    "sweep_from_dict",
]
