"""``vtenv bench``: a benchmark script of the source repository (benchmarks/bench_NAME.py)."""

from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
from pathlib import Path

from vtenv import __version__
from vtenv.cli.common import PROG


def repository_root() -> Path | None:
    """The source repository holding this package (a directory with pyproject.toml and
    benchmarks/), or None for an installed package without one."""
    here = Path(__file__).resolve().parent
    for candidate in (here.parent, *here.parents):
        if (candidate / "pyproject.toml").is_file() and (candidate / "benchmarks").is_dir():
            return candidate
    return None


def register(commands, formatter) -> dict:
    """Add ``bench`` to the subparsers ``commands``; returns its name -> handler."""
    bench = commands.add_parser(
        "bench",
        help="run a benchmark script of the source repository (benchmarks/bench_NAME.py)",
        description="Runs benchmarks/bench_NAME.py of the source repository this package was "
        "installed from (editable installs); benchmarks are not shipped in wheels.",
    )
    bench.add_argument(
        "name",
        nargs="?",
        default="contact",
        help="benchmark name (default contact: benchmarks/bench_contact.py)",
    )
    return {"bench": _cmd_bench}


def _cmd_bench(args: argparse.Namespace, command: list[str]) -> int:
    root = repository_root()
    name = f"bench_{args.name}.py"
    if root is None:
        print(
            f"{PROG} bench: no source repository found above {Path(__file__).resolve().parent} "
            f"(benchmarks/{name} is not part of an installed package; run it from a checkout)",
            file=sys.stderr,
        )
        return 1
    script = root / "benchmarks" / name
    if not script.is_file():
        print(f"{PROG} bench: {script} not found", file=sys.stderr)
        return 1
    print(f"# {shlex.join(command)} (vtenv {__version__}): {script}", flush=True)
    return subprocess.run([sys.executable, str(script)], cwd=root, check=False).returncode


# ------------------------------------------------------------------------------------------------
