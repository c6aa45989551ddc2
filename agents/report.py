"""The README's agents tables, from the JSON of ``vtenv evaluate`` and ``vtenv speed-sweep``.

``vtenv readme-tables --evaluate results/evaluate.json --sweep results/sweep.json [--sweep ...]
--readme README.md`` replaces what lies between the README's markers

    <!-- vtenv readme-tables: comparison -->  ...  <!-- /vtenv readme-tables: comparison -->
    <!-- vtenv readme-tables: speed-sweep -->  ...  <!-- /vtenv readme-tables: speed-sweep -->
    <!-- vtenv readme-tables: study -->  ...  <!-- /vtenv readme-tables: study -->

(the last from ``--study DIR/study.json`` of ``vtenv study``: held out, the shipped policy,
robustness) with the tables built here, so the numbers in the README are those of the files,
never typed.
Several ``--sweep`` files (e.g. one run at 300-460 km/h, one at 500-540 km/h) are merged by speed;
the critical speed is recomputed over the merged speeds with the files' threshold.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from agents.evaluation import table_rows

MARKERS = ("comparison", "speed-sweep", "study")


class ReportError(ValueError):
    """A JSON file or the README is not what the tables need (message names the file and why)."""


def _load(path, what: str) -> dict:
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except FileNotFoundError:
        raise ReportError(f"{what} {str(p)!r}: no such file") from None
    except json.JSONDecodeError as error:
        raise ReportError(f"{what} {str(p)!r}: not JSON ({error})") from None
    if not isinstance(data, dict):
        raise ReportError(f"{what} {str(p)!r}: expected a JSON object")
    return data


def _markdown(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def comparison_table(path) -> str:
    """The Markdown comparison table of a ``vtenv evaluate --json`` file."""
    data = _load(path, "--evaluate")
    controllers = {k: v for k, v in data.items() if isinstance(v, dict) and "episodes" in v}
    if not controllers:
        raise ReportError(
            f"--evaluate {str(path)!r}: no controller entries (expected the JSON of "
            "vtenv evaluate --json: controller -> metrics with 'episodes')"
        )
    for name, m in controllers.items():
        if "safety_stops" not in m:
            raise ReportError(
                f"--evaluate {str(path)!r}: controller {name!r} has no 'safety_stops' (written "
                "before issue 13?); expected the JSON of the current vtenv evaluate"
            )
    ratios = {name: m.get("ratio_to_passive") or {} for name, m in controllers.items()}
    counts = {name: len(m["episodes"]) for name, m in controllers.items()}
    header, rows = table_rows(controllers, ratios, counts)
    return _markdown(header, rows)


def sweep_table(paths) -> str:
    """The Markdown speed-sweep table of one or more ``vtenv speed-sweep --json`` files: per
    speed ``hunting share / Y rms (kN) / safety stops``, then the critical speed."""
    from agents.commands import critical_speed

    if not paths:
        raise ReportError("--sweep: expected at least one vtenv speed-sweep JSON file")
    merged: dict[str, dict[float, dict]] = {}
    thresholds = set()
    for path in paths:
        data = _load(path, "--sweep")
        if "controllers" not in data:
            raise ReportError(
                f"--sweep {str(path)!r}: no 'controllers' (expected vtenv speed-sweep JSON)"
            )
        thresholds.add(float(data.get("threshold", 0.5)))
        for name, entry in data["controllers"].items():
            for speed, m in entry["metrics"].items():
                merged.setdefault(name, {})[float(speed)] = m
    if len(thresholds) != 1:
        raise ReportError(f"--sweep: the files use different thresholds {sorted(thresholds)}")
    threshold = thresholds.pop()
    speeds = sorted({v for per in merged.values() for v in per})
    header = ["controller", *[f"{v:g}" for v in speeds], "critical speed"]
    rows = []
    for name, per in merged.items():
        cells = [name]
        for v in speeds:
            m = per.get(v)
            if m is None:
                cells.append("-")
                continue
            stops = m.get("safety_stops")
            stop_text = "-" if stops is None else f"{stops}"
            cells.append(f"{m['hunting_share']:g} / {m['lateral_force_rms_kN']:.1f} / {stop_text}")
        swept = [v for v in speeds if v in per]
        crit = critical_speed(swept, [per[v]["hunting_share"] for v in swept], threshold)
        if crit is None:
            cells.append(f"> {swept[-1]:g} km/h")
        else:
            below = [v for v in swept if v < crit]
            between = f" (between {below[-1]:g} and {crit:g})" if below else " (or lower)"
            cells.append(f"{crit:g} km/h{between}")
        rows.append(cells)
    return _markdown(header, rows)


#: The study table's columns: (metric key, header, format).
STUDY_COLUMNS = (
    ("lateral_force_rms_kN", "Y rms (kN)", "{:.2f}"),
    ("frame_accel_rms_ms2", "frame acc rms (m/s2)", "{:.2f}"),
    ("safety_stops", "safety stops (share)", "{:.2f}"),
    ("derailment_quotient_2m_max", "(Y/Q)2m max", "{:.3f}"),
    ("actuator_force_rms_kN", "actuator F rms (kN)", "{:.2f}"),
)


def _estimate_cell(estimate: dict | None, fmt: str) -> str:
    if estimate is None:
        return "-"
    value, low, high = (fmt.format(estimate[k]) for k in ("value", "low", "high"))
    return f"{value} [{low}, {high}]"


def study_table(path) -> str:
    """Held-out and robustness tables of a ``vtenv study`` report (its study.json)."""
    data = _load(path, "--study")
    for key in ("heldout", "robustness", "training_seeds", "heldout_seeds"):
        if key not in data:
            raise ReportError(
                f"--study {str(path)!r}: no {key!r} (expected vtenv study's study.json)"
            )
    agents = [name for name in data["heldout"] if name in data.get("runs", {})]
    columns = [c for c in STUDY_COLUMNS if any(c[0] in v for v in data["heldout"].values())]
    header = ["controller", *[c[1] for c in columns]]
    rows = []
    for name, values in data["heldout"].items():
        if name in agents:
            runs = max((e.get("runs", 0) for e in values.values()), default=0)
            total = len(data["training_seeds"])
            label = (f"{name}, IQM of {runs} seeds" if runs == total
                     else f"{name}, {runs} of {total} seeds (not ranked yet)")  # fmt: skip
        else:
            label = f"{name}, mean of {len(data['heldout_seeds'])} episodes"
        rows.append([label, *[_estimate_cell(values.get(k), f) for k, _, f in columns]])
    shipped = data.get("shipped")
    if shipped:
        cells = [_estimate_cell(shipped["heldout"].get(k), f) for k, _, f in columns]
        rows.append([f"shipped: {shipped['experiment']} seed {shipped['seed']}, mean of "
                     f"{len(data['heldout_seeds'])} episodes", *cells])  # fmt: skip
    parts = [_markdown(header, rows)]
    controllers = list(data["heldout"])
    robustness = (("lateral_force_rms_kN", "Y rms (kN)"),
                  ("safety_stops", "safety stops (share of episodes)"))  # fmt: skip
    for key, title in robustness if data["robustness"] else ():
        rows = [[label, *[_estimate_cell(estimates.get(c, {}).get(key), "{:.2f}")
                          for c in controllers]]
                for label, estimates in data["robustness"].items()]  # fmt: skip
        parts += ["", f"Robustness, {title} [95 % CI]:", "",
                  _markdown(["condition", *controllers], rows)]  # fmt: skip
    return "\n".join(parts)


def replace_between_markers(text: str, marker: str, table: str, where: str = "README") -> str:
    """``text`` with the lines between ``<!-- vtenv readme-tables: marker -->`` and its closing
    marker replaced by ``table``; ReportError when the markers are missing."""
    start = f"<!-- vtenv readme-tables: {marker} -->"
    end = f"<!-- /vtenv readme-tables: {marker} -->"
    pattern = re.compile(re.escape(start) + r".*?" + re.escape(end), re.DOTALL)
    if not pattern.search(text):
        raise ReportError(f"{where}: no '{start}' ... '{end}' markers around the {marker} table")
    return pattern.sub(lambda _: f"{start}\n{table}\n{end}", text, count=1)


def update_readme(readme, evaluate=None, sweeps=None, study=None) -> list[str]:
    """Rewrite the tables of ``readme`` from the JSON files; returns the markers rewritten."""
    path = Path(readme)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ReportError(f"--readme {str(path)!r}: no such file") from None
    done = []
    if evaluate is not None:
        text = replace_between_markers(text, "comparison", comparison_table(evaluate), str(path))
        done.append("comparison")
    if sweeps:
        text = replace_between_markers(text, "speed-sweep", sweep_table(sweeps), str(path))
        done.append("speed-sweep")
    if study is not None:
        text = replace_between_markers(text, "study", study_table(study), str(path))
        done.append("study")
    if not done:
        raise ReportError("expected --evaluate, --sweep and/or --study")
    path.write_text(text)
    return done


__all__ = [
    "MARKERS",
    "ReportError",
    "comparison_table",
    "replace_between_markers",
    "study_table",
    "sweep_table",
    "update_readme",
]
