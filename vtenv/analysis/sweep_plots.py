"""The plots a stability engineer reads off a sweep's table (``DIR/results.csv``).

* :func:`critical_speed_conicity_png` -- kind critical_speed: critical speed against equivalent
  conicity (3 mm amplitude, EN 15302's reference), one line per combination of the other swept
  keys; a run stable at the top of its range is drawn as a triangle up at ``high_kmh``, one
  hunting at the bottom as a triangle down at ``low_kmh``.
* :func:`safety_vs_speed_png` -- kind simulate: max Y/Q and max (Y/Q)_2m, and max (Sum Y)_2m
  with the Prud'homme limit, against speed; per speed and combination of the other swept keys
  the mean over the seeds (keys ending in ``seed``) with their range as a bar.
* :func:`hunting_map_png` -- kind simulate: speed against the first other swept key (not a
  seed), each cell the share of the seeds whose run met the hunting criterion
  (``hunting_detected``), with k/n written in it; derailed or diverged runs count as hunting.

* :func:`evaluation_vs_key_png` -- kind evaluate: the held-out metrics of ``vtenv evaluate``
  (wheel lateral force r.m.s., frame acceleration r.m.s., max (Y/Q)_2m against the env's
  ``yq_limit``, hunting share) against the study's x key (``speed_kmh`` when swept, else the
  first swept env key), one line per controller (and combination of the other swept env keys),
  the mean over the ``seed_start`` blocks with their range as a bar.
* :func:`evaluation_map_png` -- kind evaluate: the safety/hunting map of an env study: the x key
  against controller (x the other swept env keys), each cell the hunting share over the cell's
  episodes (hunting or a safety stop, as ``vtenv evaluate`` counts it) with its safety stops.

Only rows with status ok enter the numbers (derailed/diverged runs enter the hunting map).
:func:`write_plots` writes those that the table allows into ``DIR/plots/``.
"""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from vtenv import plotting

#: Keys that set the wheel-rail geometry (and with it the conicity): not a series of their own
#: in the critical speed-conicity plot.
GEOMETRY_KEYS = ("wheel_profile", "rail_profile", "rail_inclination", "back_to_back", "gauge")


def _is_seed(key: str) -> bool:
    return key.split(".")[-1].endswith("seed")


def _label(keys, values) -> str:
    def text(key, value):
        if isinstance(value, int | float):
            return f"{key.split('.')[-1]} {value:g}"
        if key == "controller" and isinstance(value, str) and "/" in value:
            return f"policy {Path(value).name}"  # a policy directory by its name
        return f"{key.split('.')[-1]} {value}"

    return ", ".join(text(k, v) for k, v in zip(keys, values, strict=True))


def _number(value) -> float:
    if value is None or isinstance(value, str):
        return math.nan
    return float(value)


def _groups(rows: list[dict], keys: list[str]) -> dict[tuple, list[dict]]:
    out: dict[tuple, list[dict]] = defaultdict(list)
    for row in rows:
        out[tuple(row.get(k) for k in keys)].append(row)
    return dict(sorted(out.items(), key=lambda item: tuple(str(v) for v in item[0])))


def critical_speed_conicity_png(rows: list[dict], parameter_keys: list[str]) -> bytes:
    """Critical speed (km/h) against equivalent conicity at 3 mm (see the module docstring)."""
    rows = [r for r in rows if r.get("status") == "ok"]
    series = [k for k in parameter_keys if k.split(".")[-1] not in GEOMETRY_KEYS]
    with plotting.figure(
        1, 1, width=6.5, height=4.2, title="Critical speed against equivalent conicity"
    ) as (fig, ax):
        for values, group in _groups(rows, series).items():
            x = np.array([_number(r.get("equivalent_conicity_3mm")) for r in group])
            order = np.argsort(x)
            x = x[order]
            group = [group[i] for i in order]
            y = np.array([_number(r.get("critical_speed_kmh")) for r in group])
            label = _label(series, values) or None
            (line,) = ax.plot(x, y, "o-", label=label)
            colour = line.get_color()
            for xi, r in zip(x, group, strict=True):
                state = r.get("critical_speed_status")
                if state == "above_high":
                    ax.plot(xi, _number(r.get("high_kmh")), "^", color=colour, mfc="none")
                elif state == "below_low":
                    ax.plot(xi, _number(r.get("low_kmh")), "v", color=colour, mfc="none")
        ax.set_xlabel("equivalent conicity at 3 mm amplitude [-]")
        ax.set_ylabel("nonlinear critical speed [km/h]")
        if series:
            ax.legend()
        ax.set_title(
            "open triangles: stable at the top of the range (up), hunting at its bottom (down)",
            fontsize=7,
        )
        return plotting.png_bytes(fig)


def _by_speed(group: list[dict], key: str):
    speeds = sorted({_number(r.get("speed_kmh")) for r in group})
    mean, lo, hi = [], [], []
    for v in speeds:
        values = np.array([_number(r.get(key)) for r in group if _number(r.get("speed_kmh")) == v])
        values = values[np.isfinite(values)]
        mean.append(values.mean() if values.size else math.nan)
        lo.append(values.min() if values.size else math.nan)
        hi.append(values.max() if values.size else math.nan)
    return np.array(speeds), np.array(mean), np.array(lo), np.array(hi)


def safety_vs_speed_png(rows: list[dict], parameter_keys: list[str]) -> bytes:
    """Max Y/Q, max (Y/Q)_2m and max (Sum Y)_2m against speed (see the module docstring)."""
    rows = [r for r in rows if r.get("status") == "ok"]
    series = [k for k in parameter_keys if k != "speed_kmh" and not _is_seed(k)]
    seeds = [k for k in parameter_keys if _is_seed(k)]
    title = "Running safety against speed" + (
        f" (mean and range over {', '.join(seeds)})" if seeds else ""
    )
    with plotting.figure(3, 1, width=6.5, height=8.0, sharex=True, title=title) as (fig, axes):
        for values, group in _groups(rows, series).items():
            label = _label(series, values) or None
            for ax, key in zip(
                axes,
                (
                    "derailment_quotient_max",
                    "derailment_quotient_max_2m",
                    "axle_lateral_force_sum_max_kN",
                ),
                strict=True,
            ):
                v, mean, lo, hi = _by_speed(group, key)
                ax.errorbar(v, mean, yerr=[mean - lo, hi - mean], fmt="o-", capsize=3, label=label)
        limits = [_number(r.get("derailment_quotient_limit")) for r in rows]
        prudhomme = [_number(r.get("prudhomme_limit_kN")) for r in rows]
        if limits and np.isfinite(limits).any():
            axes[1].axhline(
                np.nanmin(limits), color="k", ls="--", lw=1, label=f"limit {np.nanmin(limits):g}"
            )
        if prudhomme and np.isfinite(prudhomme).any():
            axes[2].axhline(
                np.nanmin(prudhomme),
                color="k",
                ls="--",
                lw=1,
                label=f"Prud'homme {np.nanmin(prudhomme):.1f} kN",
            )
        axes[0].set_ylabel("max Y/Q [-]")
        axes[1].set_ylabel("max (Y/Q)$_{2m}$ [-]")
        axes[2].set_ylabel("max |($\\Sigma$Y)$_{2m}$| [kN]")
        axes[2].set_xlabel("speed [km/h]")
        for ax in axes:
            handles, _ = ax.get_legend_handles_labels()
            if handles:
                ax.legend()
        return plotting.png_bytes(fig)


def hunting_map_png(rows: list[dict], parameter_keys: list[str]) -> bytes:
    """Hunting share over the seeds on speed x the first other swept key (module docstring)."""
    rows = [r for r in rows if r.get("status") in ("ok", "derailed", "diverged")]
    others = [k for k in parameter_keys if k != "speed_kmh" and not _is_seed(k)]
    second = others[0] if others else None
    speeds = sorted({_number(r.get("speed_kmh")) for r in rows})
    ys = sorted({r.get(second) for r in rows}, key=str) if second else [None]
    if second and all(isinstance(y, int | float) for y in ys):
        ys = sorted(ys)
    share = np.full((len(ys), len(speeds)), np.nan)
    counts = {}
    for i, y in enumerate(ys):
        for j, v in enumerate(speeds):
            cell = [
                r
                for r in rows
                if _number(r.get("speed_kmh")) == v and (second is None or r.get(second) == y)
            ]
            if cell:
                hunting = sum(
                    bool(r.get("hunting_detected")) or r.get("status") != "ok" for r in cell
                )
                share[i, j] = hunting / len(cell)
                counts[i, j] = (hunting, len(cell))
    with plotting.figure(
        1,
        1,
        width=6.5,
        height=1.2 + 0.55 * len(ys) + 1.5,
        title="Hunting map (share of runs meeting the criterion)",
    ) as (fig, ax):
        ax.grid(False)
        image = ax.imshow(share, origin="lower", aspect="auto", cmap="RdYlGn_r", vmin=0, vmax=1)
        for (i, j), (k, n) in counts.items():
            ax.text(j, i, f"{k}/{n}", ha="center", va="center", fontsize=8)
        ax.set_xticks(range(len(speeds)), [f"{v:g}" for v in speeds])
        ax.set_yticks(
            range(len(ys)),
            ["" if y is None else (f"{y:g}" if isinstance(y, float) else str(y)) for y in ys],
        )
        ax.set_xlabel("speed [km/h]")
        ax.set_ylabel(second or "")
        fig.colorbar(image, ax=ax, label="hunting share [-]")
        return plotting.png_bytes(fig)


#: kind evaluate: run keys that are not env keys (as vtenv.analysis.sweep.EVALUATE_KEYS).
_RUN_KEYS = ("controller", "seed_start", "episodes")
#: kind evaluate: the panels of :func:`evaluation_vs_key_png` (metric key, axis label).
EVALUATION_PANELS = (
    ("lateral_force_rms_kN", "wheel lateral force\nr.m.s. [kN]"),
    ("frame_accel_rms_ms2", "frame lateral acc.\nr.m.s. [m/s$^2$]"),
    ("derailment_quotient_2m_max", "max (Y/Q)$_{2m}$ [-]"),
    ("hunting_share", "hunting share [-]"),
)


def _evaluation_axes(parameter_keys: list[str]) -> tuple[str | None, list[str]]:
    """(x key, series keys) of an evaluate study: x is speed_kmh when swept, else the first
    swept env key; the series are the controller and the other env keys (not the seeds)."""
    env_keys = [k for k in parameter_keys if k not in _RUN_KEYS]
    x = "speed_kmh" if "speed_kmh" in env_keys else (env_keys[0] if env_keys else None)
    series = [k for k in parameter_keys if k not in (x, "seed_start", "episodes")]
    return x, series


def _positions(values: list) -> tuple[dict, list[str] | None]:
    """x positions of the x key's values: the numbers themselves, or 0, 1, ... for text."""
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        return {v: float(v) for v in values}, None
    ordered = sorted(set(values), key=str)
    return {v: float(i) for i, v in enumerate(ordered)}, [str(v) for v in ordered]


def evaluation_vs_key_png(rows: list[dict], parameter_keys: list[str]) -> bytes:
    """Held-out metrics against the x key, one line per controller (module docstring)."""
    rows = [r for r in rows if r.get("status") == "ok"]
    x_key, series = _evaluation_axes(parameter_keys)
    xs = [r.get(x_key) for r in rows] if x_key else [0] * len(rows)
    where, ticks = _positions(xs)
    seeds = " (mean and range over seed_start)" if "seed_start" in parameter_keys else ""
    with plotting.figure(
        len(EVALUATION_PANELS),
        1,
        width=6.5,
        height=9.0,
        sharex=True,
        title=f"Controllers on held-out seeds{seeds}",
    ) as (fig, axes):
        for values, group in _groups(rows, series).items():
            label = _label(series, values) or None
            positions = sorted({where[r.get(x_key) if x_key else 0] for r in group})
            for ax, (key, _) in zip(axes, EVALUATION_PANELS, strict=True):
                mean, lo, hi = [], [], []
                for p in positions:
                    cell = [r for r in group if where[r.get(x_key) if x_key else 0] == p]
                    v = np.array([_number(r.get(key)) for r in cell])
                    v = v[np.isfinite(v)]
                    mean.append(v.mean() if v.size else math.nan)
                    lo.append(v.min() if v.size else math.nan)
                    hi.append(v.max() if v.size else math.nan)
                mean, lo, hi = np.array(mean), np.array(lo), np.array(hi)
                ax.errorbar(
                    positions, mean, yerr=[mean - lo, hi - mean], fmt="o-", capsize=3, label=label
                )
        limits = {_number(r.get("yq_limit")) for r in rows} - {math.nan}
        limit = min(limits) if limits else 0.8  # the env's default yq_limit (EN 14363)
        axes[2].axhline(limit, color="k", ls="--", lw=1, label=f"(Y/Q)$_{{2m}}$ limit {limit:g}")
        for ax, (_, ylabel) in zip(axes, EVALUATION_PANELS, strict=True):
            ax.set_ylabel(ylabel)
        axes[-1].set_xlabel(x_key or "")
        if ticks is not None:
            axes[-1].set_xticks(range(len(ticks)), ticks)
        axes[0].legend(fontsize=7)
        axes[2].legend(fontsize=7)
        return plotting.png_bytes(fig)


def evaluation_map_png(rows: list[dict], parameter_keys: list[str]) -> bytes:
    """Hunting share (and safety stops) on x key x controller (module docstring)."""
    rows = [r for r in rows if r.get("status") == "ok"]
    x_key, series = _evaluation_axes(parameter_keys)
    xs = [r.get(x_key) for r in rows] if x_key else [0] * len(rows)
    where, ticks = _positions(xs)
    columns = sorted(set(where.values()))
    groups = _groups(rows, series)
    share = np.full((len(groups), len(columns)), np.nan)
    text = {}
    for i, group in enumerate(groups.values()):
        for j, p in enumerate(columns):
            cell = [r for r in group if where[r.get(x_key) if x_key else 0] == p]
            if not cell:
                continue
            weights = np.array([int(r.get("episode_count") or 1) for r in cell], dtype=float)
            shares = np.array([_number(r.get("hunting_share")) for r in cell])
            share[i, j] = float(np.sum(weights * shares) / np.sum(weights))
            stops = sum(int(r.get("safety_stops") or 0) for r in cell)
            text[i, j] = f"{share[i, j]:.2f}\n{stops}/{int(np.sum(weights))} stops"
    labels = [_label(series, values) for values in groups]
    with plotting.figure(
        1,
        1,
        width=6.5,
        height=1.5 + 0.6 * len(groups) + 1.2,
        title="Hunting map of the env study (share of held-out episodes hunting or stopped)",
    ) as (fig, ax):
        ax.grid(False)
        image = ax.imshow(share, origin="lower", aspect="auto", cmap="RdYlGn_r", vmin=0, vmax=1)
        for (i, j), label in text.items():
            ax.text(j, i, label, ha="center", va="center", fontsize=7)
        if ticks is not None:
            names = ticks
        else:
            names = [f"{p:g}" for p in columns]
        ax.set_xticks(range(len(columns)), names)
        ax.set_yticks(range(len(labels)), labels, fontsize=7)
        ax.set_xlabel(x_key or "")
        fig.colorbar(image, ax=ax, label="hunting share [-]")
        return plotting.png_bytes(fig)


def write_plots(out: Path, parameter_keys: list[str], kind: str) -> list[str]:
    """Write the plots the table in ``out`` allows into ``out/plots``; the files' names."""
    from vtenv.analysis.sweep import TABLE, read_table

    table = Path(out) / TABLE
    if not table.is_file():
        return []
    rows = read_table(table)
    ok = [r for r in rows if r.get("status") == "ok"]
    files = {}
    if kind == "evaluate":
        if ok:
            files["evaluation_vs_key.png"] = evaluation_vs_key_png(rows, parameter_keys)
            files["evaluation_map.png"] = evaluation_map_png(rows, parameter_keys)
    elif kind == "critical_speed":
        if any(r.get("equivalent_conicity_3mm") is not None for r in ok):
            files["critical_speed_conicity.png"] = critical_speed_conicity_png(rows, parameter_keys)
    elif rows:
        if ok:
            files["safety_vs_speed.png"] = safety_vs_speed_png(rows, parameter_keys)
        files["hunting_map.png"] = hunting_map_png(rows, parameter_keys)
    if files:
        plots = Path(out) / "plots"
        plots.mkdir(parents=True, exist_ok=True)
        for name, content in files.items():
            (plots / name).write_bytes(content)
    return [f"plots/{name}" for name in files]


__all__ = [
    "EVALUATION_PANELS",
    "critical_speed_conicity_png",
    "evaluation_map_png",
    "evaluation_vs_key_png",
    "hunting_map_png",
    "safety_vs_speed_png",
    "write_plots",
]
