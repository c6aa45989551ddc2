"""The one place kernels are jitted.

Every physics kernel is a plain function on SI floats and arrays decorated with :func:`njit`.
Caching is on so that a second process does not pay the compile time again; ``NUMBA_DISABLE_JIT=1``
turns every kernel back into Python (for coverage and debugging) without changing any other code.
``parallel=True`` is deliberately never used: kernels may run inside vector-env worker processes
that Ray or multiprocessing fork (numba's OpenMP layer is not fork-safe, its workqueue layer not
thread-safe). A batch uses all cores through plain threads instead: its kernels are jitted with
``nogil=True`` and :class:`~vtenv.physics.batch.SimulationBatch` runs blocks of cars on them.

numba invalidates a cached kernel only when *its own* source file changes, not when a function it
calls (and inlines) from another module does, so an edited contact kernel would silently keep
running inside a cached vehicle kernel. The cache therefore lives in a directory named by a
fingerprint of every source file of the package (``<base>/vtenv-<fingerprint>``, base
``$NUMBA_CACHE_DIR`` or ``$XDG_CACHE_HOME/vtenv/numba``, default ``~/.cache/vtenv/numba``): any
edit starts a fresh cache, and of the older fingerprints only the three most recent, or those
used within a day, are kept.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import time
from pathlib import Path

import numba

#: Cache directories of earlier source fingerprints kept beside the current one; older ones go
#: once unused for a day.
_KEEP_OLD_CACHES = 3
_STALE_AFTER_S = 86_400.0


def source_fingerprint() -> str:
    """Hash of the package's Python sources (names and contents), 16 hex digits."""
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _cache_directory() -> Path:
    base = os.environ.get("NUMBA_CACHE_DIR")
    if not base:
        xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        base = str(Path(xdg) / "vtenv" / "numba")
    return Path(base) / f"vtenv-{source_fingerprint()}"


def _use_fingerprinted_cache() -> None:
    directory = _cache_directory()
    try:
        directory.mkdir(parents=True, exist_ok=True)
        os.utime(directory)
        older = sorted((d for d in directory.parent.glob("vtenv-*") if d != directory),
                       key=lambda d: d.stat().st_mtime)  # fmt: skip
        day_ago = time.time() - _STALE_AFTER_S
        for stale in older[:-_KEEP_OLD_CACHES] if _KEEP_OLD_CACHES else older:
            if stale.stat().st_mtime < day_ago:  # never one another process may be using
                shutil.rmtree(stale, ignore_errors=True)
    except OSError:
        return  # an unwritable home: numba's own locator (next to the sources) still works
    numba.config.CACHE_DIR = str(directory)


_use_fingerprinted_cache()

__all__ = ["njit"]


def njit(*args, **kwargs):
    """``numba.njit`` with the project's defaults (``cache=True``, ``fastmath=False``).

    fastmath stays off: the contact search compares gaps of a few micrometres and the tests
    compare against closed forms to 1e-6, so reassociation is not worth its risk.
    """
    kwargs.setdefault("cache", True)
    kwargs.setdefault("fastmath", False)
    kwargs.setdefault("error_model", "numpy")
    if args and callable(args[0]) and len(args) == 1:
        return numba.njit(**kwargs)(args[0])
    return numba.njit(*args, **kwargs)
