"""The command line is a client of the library: vtenv.cli and agents import each other in one
direction only, and every command module stays small (issue 19)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Longest module (lines) outside the jitted kernels.
MAX_LINES = 600

#: Modules allowed past MAX_LINES, with the reason; an entry that is no longer past it fails the
#: test below, so the list stays true.
LONG_MODULES = {
    "vtenv/physics/contact/geometry.py": "jitted contact-geometry kernels (22 njit functions)",
    "vtenv/physics/track/flexible_kernels.py": "the flexible track's jitted kernels",
    "vtenv/metrics/running_safety.py": "EN 14363 processing and its jitted sliding means",
}

#: Library modules that still import vtenv.cli (inside a function), with the reason.
CLI_CLIENTS: dict[str, str] = {}


def _modules(*folders: str):
    for folder in folders:
        yield from sorted((ROOT / folder).rglob("*.py"))


def _imported(tree: ast.AST):
    """Every module an import statement anywhere in ``tree`` names (``from a import b``: a, a.b)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module
            yield from (f"{node.module}.{alias.name}" for alias in node.names)


def _imports_cli(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [
        name for name in _imported(tree) if name == "vtenv.cli" or name.startswith("vtenv.cli.")
    ]


def test_agents_never_import_the_command_line():
    """agents -> vtenv (the library, vtenv.errors.InputError), never vtenv.cli: the command
    line calls agents, so an import back would close a circle."""
    for path in _modules("agents"):
        assert not _imports_cli(path), (path.relative_to(ROOT), _imports_cli(path))


def test_the_library_does_not_import_the_command_line():
    for path in _modules("vtenv"):
        relative = path.relative_to(ROOT).as_posix()
        if relative.startswith("vtenv/cli/") or relative == "vtenv/__main__.py":
            continue  # the command line itself (python -m vtenv)
        if relative in CLI_CLIENTS:
            assert _imports_cli(path), f"{relative} no longer imports vtenv.cli: drop it"
            continue
        assert not _imports_cli(path), (relative, _imports_cli(path))


def test_no_import_circle_at_run_time():
    """Building the parser loads no agents module (nor numba, scipy or matplotlib: ``vtenv
    --help`` stays quick), and the agents' commands load no vtenv.cli."""
    code = (
        "import sys\n"
        "import vtenv.cli\n"
        "vtenv.cli.build_parser()\n"
        "assert not [m for m in sys.modules if m.split('.')[0] == 'agents'], 'agents loaded'\n"
        "heavy = {m.split('.')[0] for m in sys.modules} & {'numba', 'scipy', 'matplotlib'}\n"
        "assert not heavy, heavy\n"
        "from vtenv.cli import load_simulation_scenario, resolve_vehicle, simulate_scenario\n"
        "for m in [m for m in sys.modules if m.startswith('vtenv.cli')]:\n"
        "    del sys.modules[m]\n"
        "import agents.commands, agents.report, agents.tune\n"
        "assert not [m for m in sys.modules if m.startswith('vtenv.cli')], 'vtenv.cli loaded'\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, cwd=ROOT)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


@pytest.mark.parametrize("module", ["vtenv", "vtenv.cli"])
def test_python_dash_m_runs_the_command(module):
    out = subprocess.run([sys.executable, "-m", module, "--version"], capture_output=True,
                         text=True, timeout=120, cwd=ROOT)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("vtenv ")


def test_modules_stay_small():
    long = {}
    for path in _modules("vtenv", "agents"):
        relative = path.relative_to(ROOT).as_posix()
        lines = len(path.read_text(encoding="utf-8").splitlines())
        if relative in LONG_MODULES:
            assert lines > MAX_LINES, f"{relative} has {lines} lines now: drop it from LONG_MODULES"
        elif lines > MAX_LINES:
            long[relative] = lines
    assert not long, f"modules over {MAX_LINES} lines (split them, or say why in LONG_MODULES)"


def test_the_long_modules_exist():
    for relative in (*LONG_MODULES, *CLI_CLIENTS):
        assert (ROOT / relative).is_file(), relative
