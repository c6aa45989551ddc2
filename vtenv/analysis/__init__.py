"""Post-processing and studies on top of the simulator: run summaries, the critical speed.

* :mod:`vtenv.analysis.summary` -- :func:`summarize`, the ``summary.json`` of ``vtenv simulate``;
* :mod:`vtenv.analysis.simulate` -- a scenario's simulation ready to run, time-history files;
* :mod:`vtenv.analysis.quantities` -- named quantities (Y, Q, accelerations) from ``Results``;
* :mod:`vtenv.analysis.figures` -- the PNGs of ``vtenv simulate`` and ``vtenv critical-speed``;
* :mod:`vtenv.analysis.critical_speed` -- nonlinear critical speed by bisection
  (``from vtenv.analysis.critical_speed import critical_speed``);
* :mod:`vtenv.analysis.contact_study` -- ``vtenv contact``: geometry table, equivalent conicity,
  flange-climb shift, their files (figures: :mod:`vtenv.analysis.contact_figures`);
* :mod:`vtenv.analysis.records` -- JSON with NaN as null, atomic files, the machine record.
"""

from __future__ import annotations

import importlib

# Loaded when first asked for (PEP 562): importing a light module of the package (the contact
# study, records) must not load the simulator, numba and scipy with it (``vtenv --help``).
_LAZY = {
    "SUMMARY_KEYS": "vtenv.analysis.summary",
    "prepare_simulation": "vtenv.analysis.simulate",
    "summarize": "vtenv.analysis.summary",
}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    try:
        return importlib.import_module(f"{__name__}.{name}")
    except ModuleNotFoundError as error:
        if error.name != f"{__name__}.{name}":
            raise
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None


__all__ = [
    "SUMMARY_KEYS",
    "prepare_simulation",
    "summarize",
]
