"""What every run writes beside its results: JSON with NaN as null, files replaced atomically,
the machine and the time (``run.json``, ``summary.json`` and the studies' records)."""

from __future__ import annotations

import json
import math
import os
import tempfile
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from vtenv.errors import InputError

#: The command's name, as the records write its command lines.
PROG = "vtenv"


def json_value(value):
    """``value`` with numpy scalars as Python numbers and non-finite floats as None (JSON null)."""
    if isinstance(value, dict):
        return {k: json_value(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_value(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def json_bytes(data) -> bytes:
    """``data`` as indented JSON (:func:`json_value`), newline-terminated."""
    return (json.dumps(json_value(data), indent=2) + "\n").encode()


def check_out(out: str | os.PathLike, option: str = "--out") -> Path:
    """``out`` as a Path; :class:`InputError` when it exists and is not a directory."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise InputError(option, out, "expected a directory (it exists and is not one)")
    return path


def write_files(out: Path, files: dict[str, bytes]) -> None:
    """Write ``files`` into ``out`` (created if needed), each file replaced atomically."""
    out.mkdir(parents=True, exist_ok=True)
    umask = os.umask(0)
    os.umask(umask)
    for name, content in files.items():
        handle, temporary = tempfile.mkstemp(prefix=f".{name}.", dir=out)
        try:
            with os.fdopen(handle, "wb") as stream:
                stream.write(content)
            os.chmod(temporary, 0o666 & ~umask)  # as open() would create it, not mkstemp's 0600
            os.replace(temporary, out / name)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise


def machine() -> dict:
    """Host, platform, CPU count and the versions of Python, numpy, scipy and numba."""
    import platform

    import numba
    import scipy

    return {
        "hostname": platform.node(),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
    }


def now_utc() -> str:
    """The current time, UTC, as ``2026-01-31T12:00:00Z``."""
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


__all__ = ["PROG", "check_out", "json_bytes", "json_value", "machine", "now_utc", "write_files"]
