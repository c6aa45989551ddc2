"""Shared reporting for the benchmarks: machine, versions, date, a table and a JSON file.

Every benchmark runs as ``python benchmarks/bench_NAME.py``, prints a readable table and writes
its figures to ``benchmarks/results/NAME.json``.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def machine() -> dict:
    """What the figures were measured on."""
    import numba
    import numpy
    import scipy

    import vtenv

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "numpy": numpy.__version__,
        "numba": numba.__version__,
        "scipy": scipy.__version__,
        "vtenv": vtenv.__version__,
        "numba_disable_jit": os.environ.get("NUMBA_DISABLE_JIT", "0"),
    }


def git_commit() -> dict:
    """The commit the figures were measured on, and whether tracked files differed from it."""

    def run(*args):
        try:
            out = subprocess.run(["git", *args], cwd=RESULTS.parent, capture_output=True, text=True,
                                 check=True)  # fmt: skip
            return out.stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return None

    status = run("status", "--porcelain", "--untracked-files=no")
    return {"commit": run("rev-parse", "HEAD"), "dirty": bool(status) if status is not None
            else None}  # fmt: skip


def table(rows: list[dict], columns: list[tuple[str, str, str]]) -> str:
    """Format rows as a plain-text table; ``columns`` are (key, header, format)."""
    headers = [header for _, header, _ in columns]
    cells = [[format(row[key], fmt) if key in row else "-" for key, _, fmt in columns]
             for row in rows]  # fmt: skip
    widths = [max(len(h), *(len(c[i]) for c in cells)) for i, h in enumerate(headers)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(headers, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    for c in cells:
        justified = [
            v.ljust(w) if fmt == "s" else v.rjust(w)
            for v, w, (_, _, fmt) in zip(c, widths, columns, strict=True)
        ]
        lines.append("  ".join(justified))
    return "\n".join(lines)


def write(name: str, payload: dict) -> Path:
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"{name}.json"
    path.write_text(json.dumps({"machine": machine(), **payload}, indent=2) + "\n")
    return path
