"""Earlier versions of a kernel module, loaded from git, to time side by side with today's.

A speed target is a ratio against a named commit measured in one run on one machine
(README, "Working on the code"). :func:`legacy_module` reads the module's source at that commit
(``git show``: the benchmarks run from a clone), writes it to a private directory and imports it
under another name; layout constants it names that the layout no longer has are supplied from
``missing`` (a module that used them is given them as they were).
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import tempfile
import types
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def legacy_module(commit: str, path: str, layout_extra: dict[str, int] | None = None):
    """The module at ``path`` (relative to the repository) as it was at ``commit``."""
    source = subprocess.run(["git", "-C", str(ROOT), "show", f"{commit}:{path}"],
                            capture_output=True, text=True, check=True).stdout  # fmt: skip
    from vtenv.physics.contact import layout

    shim_name = f"_legacy_layout_{commit}"
    shim = types.ModuleType(shim_name)
    for name in dir(layout):
        if name.isupper():
            setattr(shim, name, getattr(layout, name))
    for name, value in (layout_extra or {}).items():
        setattr(shim, name, value)
    sys.modules[shim_name] = shim
    source = source.replace("from vtenv.physics.contact import layout as L",
                            f"import {shim_name} as L")  # fmt: skip
    directory = Path(tempfile.mkdtemp(prefix=f"vtenv-legacy-{commit}-"))
    name = f"legacy_{Path(path).stem}_{commit}"
    file = directory / f"{name}.py"
    file.write_text(source)
    spec = importlib.util.spec_from_file_location(name, file)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
