"""``vtenv demo`` (what ``make demo`` runs): the contact study of the built-in pairs, a table."""

from __future__ import annotations

import argparse
import json
import shlex
from datetime import UTC, datetime
from pathlib import Path

from vtenv import __version__
from vtenv.analysis.contact_study import ContactJob, run_contact
from vtenv.analysis.records import json_value, write_files
from vtenv.cli.common import check_out

#: (folder, label, job) of the demo's contact part.
DEMO_PAIRS = (
    ("s1002_uic60", "S1002 / UIC60 1:40", ContactJob("S1002", "UIC60", "1/40", 1.435, 1.360)),
    ("lma_uic60", "LMA / UIC60 1:40 (b2b 1353)", ContactJob("LMA", "UIC60", "1/40", 1.435, 1.353)),
    (
        "cone20_uic60",
        "cone 1:20 / UIC60 1:40",
        ContactJob("cone:1/20", "UIC60", "1/40", 1.435, 1.360),
    ),
)
DEMO_AMPLITUDES_MM = (1.0, 2.0, 3.0, 4.0, 6.0)


def demo_contact(out: Path, command: list[str]) -> list[dict]:
    """The contact part of the demo: each pair into ``out/<folder>``; one row per pair."""
    rows = []
    for folder, label, job in DEMO_PAIRS:
        target = out / folder
        extra = {"equivalent_command": shlex.join(job.command(target))}
        result = run_contact(job, target, command, extra)
        onset = result.flange_onset
        rows.append(
            {
                "pair": label,
                "folder": folder,
                "equivalent_conicity": {
                    f"{a:g}mm": result.conicity_at(a * 1e-3) for a in DEMO_AMPLITUDES_MM
                },
                "half_contact_distance_b_mm": result.table.half_contact_distance * 1e3,
                "contact_point_jumps": len(result.jumps),
                "flange_contact_onset_mm": (
                    None if onset is None else round(float(onset) * 1e3, 2)
                ),
            }
        )
    return rows


def format_contact_table(rows: list[dict]) -> str:
    """The demo's contact table as text."""
    amplitudes = "".join(f"{f'{a:g} mm':>8}" for a in DEMO_AMPLITUDES_MM)
    width = max(len(r["pair"]) for r in rows) + 2
    span = 8 * len(DEMO_AMPLITUDES_MM)
    lines = [
        f"{'':{width}}{'equivalent conicity at amplitude':^{span}}"
        f"{'b':>9}{'jumps':>8}{'flange contact':>17}",
        f"{'pair':{width}}{amplitudes}{'[mm]':>9}{'':>8}{'from |y| [mm]':>17}",
    ]
    lines.append("-" * len(lines[0]))
    for r in rows:
        values = "".join(
            f"{'-' if v is None else f'{v:.4f}':>8}" for v in r["equivalent_conicity"].values()
        )
        onset = r["flange_contact_onset_mm"]
        lines.append(
            f"{r['pair']:{width}}{values}{r['half_contact_distance_b_mm']:>9.1f}"
            f"{r['contact_point_jumps']:>8d}{'none' if onset is None else f'{onset:.1f}':>17}"
        )
    return "\n".join(lines)


def register(commands, formatter) -> dict:
    """Add ``demo`` to the subparsers ``commands``; returns its name -> handler."""
    demo = commands.add_parser(
        "demo",
        help="the default job (make demo): contact geometry of the built-in pairs, a table",
        description="Runs the contact pre-processor for S1002 / UIC60 1:40 (1.435 / 1.360), "
        "LMA / UIC60 1:40 (back-to-back 1.353) and a 1:20 cone on UIC60 1:40, each into a "
        "subfolder of DIR, and prints a table of equivalent conicity, b, contact-point jumps "
        "and flange-contact onset.",
        formatter_class=formatter,
    )
    demo.add_argument(
        "--out",
        default="results/demo",
        metavar="DIR",
        help="output directory (default results/demo)",
    )
    return {"demo": _cmd_demo}


def _cmd_demo(args: argparse.Namespace, command: list[str]) -> int:
    out = check_out(args.out)
    rows = demo_contact(out, command)
    head = (
        f"vtenv {__version__} demo: wheel-rail contact geometry (rigid, roll free, r0 460 mm, "
        f"gauge 1435 mm, y = +-10 mm at 0.1 mm)"
    )
    table = format_contact_table(rows)
    foot = (
        "flange contact: first |y| with a contact angle above 45 deg; "
        "'-': amplitude beyond flange contact"
    )
    text = f"{head}\n\n{table}\n\n{foot}\nwrote {out}/ ({', '.join(f for f, _, _ in DEMO_PAIRS)})"
    print(text)
    record = {
        "vtenv_version": __version__,
        "command": shlex.join(command),
        "created_utc": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "contact": rows,
    }
    write_files(
        out,
        {
            "demo.txt": (
                f"{table}\n\n{foot}\n\n# {shlex.join(command)} (vtenv {__version__})\n"
            ).encode(),
            "demo.json": (json.dumps(json_value(record), indent=2) + "\n").encode(),
        },
    )
    return 0


# ------------------------------------------------------------------------------------------------
# Benchmarks
