"""Evaluation of yaw-damper controllers on held-out irregularity seeds (``vtenv evaluate``).

Every controller runs on the same environment instance and the same seeds: ``reset(seed=s)``
reproduces the irregularity, initial perturbation, speed and sensor noise of episode ``s`` bit
for bit (vtenv/env/README.md, Seeding), so the controllers see identical track.

Metrics of one controller over its episodes (:data:`METRIC_KEYS`, the JSON keys of
``--json``), from the environment's per-step ``info`` (each step = 10 actuator samples of 1 ms):

* ``lateral_force_rms_kN``: r.m.s. of the wheel-rail lateral force Y over the 8 wheels and the
  1 ms samples of all episodes (``info["lateral_force_rms_n"]`` per step, pooled);
* ``lateral_force_peak_kN``: largest |Y| of any wheel, sample and episode
  (``lateral_force_max_n``; raw 1 ms samples, unfiltered);
* ``derailment_quotient_max``: raw, the largest instantaneous Y/Q of any wheel (side-local,
  flange-climbing sign; ``yq_max`` of the 1 ms samples, not the EN 14363 2 m mean); the same
  value as ``derailment_quotient_raw_max``;
* running safety as EN 14363 evaluates it (:mod:`vtenv.metrics.running_safety`, the quantities
  the environment terminates on and ``summary.json`` reports: wheel forces low-passed at 20 Hz,
  2 m sliding means): ``derailment_quotient_2m_max`` (largest (Y/Q)_2m), ``unloading_ratio_max``
  (largest dQ/Q_2m against the static wheel load), ``axle_lateral_force_sum_2m_max_kN``
  (largest |(Sum Y)_2m| of any wheelset); ``safety_stops``: episodes that ended on a running
  safety criterion or on derailment/divergence (not truncated), ``safety_stop_causes`` how many
  on each;
* ``frame_accel_rms_ms2``: r.m.s. of both bogie frames' lateral acceleration (step means,
  100 Hz; the 10 ms mean attenuates a 6 Hz hunting cycle by < 1 %);
* ``frame_accel_peak_ms2``: largest |frame lateral acceleration| of any 1 ms sample;
* ``hunting_share``: share of episodes meeting the hunting criterion
  (:func:`vtenv.metrics.hunting_detected`: 0.5-10 Hz zero-phase, >= 6 successive peaks
  >= 8 m/s^2, on either frame's 100 Hz series) or ending early (Y/Q, flange climbing, lift-off,
  divergence): a controller that derails gets no credit for not hunting;
* ``actuator_force_rms_kN``: r.m.s. of the 4 actuator forces (end of each step; 0 for passive);
* ``sperling_lateral``: car-body lateral Sperling index W (:func:`vtenv.metrics.sperling_index`,
  GB/T 5599 5 s sections, the largest section, 0.5-40 Hz) of the car-body centre lateral
  acceleration sampled at the control rate, mean over episodes.

The ratio to passive of each metric is the controller's value divided by the passive one (None
when passive is not evaluated or its value is 0).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vtenv.metrics import hunting_detected, sperling_index_segments
from vtenv.physics.vehicle import layout as V

#: The JSON keys of ``vtenv evaluate --json`` (issue 6), in table order.
METRIC_KEYS = (
    "lateral_force_rms_kN",
    "lateral_force_peak_kN",
    "derailment_quotient_max",
    "frame_accel_rms_ms2",
    "frame_accel_peak_ms2",
    "hunting_share",
    "actuator_force_rms_kN",
    "sperling_lateral",
)

#: The running-safety keys (issue 13), after :data:`METRIC_KEYS` in the JSON.
SAFETY_KEYS = (
    "derailment_quotient_2m_max",
    "unloading_ratio_max",
    "axle_lateral_force_sum_2m_max_kN",
    "derailment_quotient_raw_max",
    "safety_stops",
)

#: The table's columns, in order: the standard's quantities first.
TABLE_KEYS = (
    "safety_stops",
    "derailment_quotient_2m_max",
    "unloading_ratio_max",
    "axle_lateral_force_sum_2m_max_kN",
    "lateral_force_rms_kN",
    "frame_accel_rms_ms2",
    "frame_accel_peak_ms2",
    "hunting_share",
    "actuator_force_rms_kN",
    "sperling_lateral",
)

#: Keys whose ratio to passive is reported (the counts have none).
RATIO_KEYS = tuple(k for k in (*METRIC_KEYS, *SAFETY_KEYS) if k != "safety_stops")

#: Table headers (unit in the label).
METRIC_LABELS = {
    "lateral_force_rms_kN": "Y rms (kN)",
    "lateral_force_peak_kN": "Y peak (kN)",
    "derailment_quotient_max": "Y/Q max",
    "frame_accel_rms_ms2": "frame acc rms (m/s2)",
    "frame_accel_peak_ms2": "frame acc peak (m/s2)",
    "hunting_share": "hunting share",
    "actuator_force_rms_kN": "actuator F rms (kN)",
    "sperling_lateral": "Sperling W lat",
    "derailment_quotient_2m_max": "(Y/Q)2m max",
    "unloading_ratio_max": "dQ/Q max",
    "axle_lateral_force_sum_2m_max_kN": "(Sum Y)2m max (kN)",
    "derailment_quotient_raw_max": "Y/Q raw max",
    "safety_stops": "safety stops",
}

BASELINES = ("passive", "skyhook", "pd", "lqr")
SPERLING_SECTION_S = 5.0  # GB/T 5599-2019 sections
_CARBODY_LATERAL = V.dof(V.CARBODY, V.LATERAL)


def make_baseline(name: str, env):
    """A classical controller of :mod:`agents.baselines` by its short name."""
    from agents.baselines import PassiveController, RelativeYawPDController, SkyhookController
    from agents.lqr import LqrController

    factories = {
        "passive": PassiveController,
        "skyhook": SkyhookController,
        "pd": RelativeYawPDController,
        "lqr": LqrController,
    }
    if name not in factories:
        raise ValueError(f"baseline = {name!r}: expected one of {list(factories)}")
    return factories[name](env)


# ------------------------------------------------------------------------------------------------
# One episode
# ------------------------------------------------------------------------------------------------


@dataclass
class Episode:
    """Per-step series of one episode (100 Hz) and its end."""

    seed: int
    speed_kmh: float
    control_rate_hz: float
    time_s: np.ndarray
    lateral_force_rms_n: np.ndarray  # (n,) r.m.s. over the step's samples and 8 wheels
    lateral_force_max_n: np.ndarray  # (n,)
    yq_max: np.ndarray  # (n,)
    frame_lateral_acc: np.ndarray  # (n, 2) step means
    frame_acc_peak: np.ndarray  # (n,)
    actuator_force_n: np.ndarray  # (n, 4)
    carbody_lateral_acc: np.ndarray  # (n,)
    reward: float
    termination: str | None  # the criterion (info["termination"]), None when truncated
    hunting: bool = field(default=False)
    # running safety per step (vtenv.metrics.running_safety via the env's monitor)
    derailment_quotient_2m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    unloading_ratio_2m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    axle_lateral_force_sum_2m_n: np.ndarray = field(default_factory=lambda: np.zeros(0))
    termination_detail: dict | None = None

    @property
    def steps(self) -> int:
        return int(self.time_s.size)


def run_episode(env, controller, seed: int, deterministic: bool = True) -> Episode:
    """Run one episode of ``controller`` (SB3 ``predict`` signature) from ``reset(seed=seed)``."""
    base = env.unwrapped
    obs, _ = env.reset(seed=int(seed))
    state, start = None, np.ones((1,), dtype=bool)
    keys = ("t", "yrms", "ymax", "yq", "facc", "fpk", "f", "cb", "yq2", "dq2", "sy2")
    cols: dict[str, list] = {k: [] for k in keys}
    total = 0.0
    while True:
        action, state = controller.predict(
            obs, state=state, episode_start=start, deterministic=deterministic
        )
        start = np.zeros((1,), dtype=bool)
        obs, reward, terminated, truncated, info = env.step(np.asarray(action).reshape(-1))
        total += float(reward)
        cols["t"].append(info["time_s"])
        cols["yrms"].append(info["lateral_force_rms_n"])
        cols["ymax"].append(info["lateral_force_max_n"])
        cols["yq"].append(info["yq_max"])
        cols["facc"].append(np.asarray(info["frame_lateral_acc"], dtype=float))
        cols["fpk"].append(info["frame_acc_peak"])
        cols["f"].append(np.asarray(info["actuator_force_n"], dtype=float))
        cols["cb"].append(float(base.sim.acc[_CARBODY_LATERAL]))
        cols["yq2"].append(info["derailment_quotient_2m_max"])
        cols["dq2"].append(info["unloading_ratio_max"])
        cols["sy2"].append(info["axle_lateral_force_sum_2m_max_n"])
        if terminated or truncated:
            break
    facc = np.array(cols["facc"]).reshape(-1, 2)
    rate = float(base.config.control_rate_hz)
    episode = Episode(
        seed=int(seed),
        speed_kmh=float(base.episode_speed * 3.6),
        control_rate_hz=rate,
        time_s=np.array(cols["t"]),
        lateral_force_rms_n=np.array(cols["yrms"]),
        lateral_force_max_n=np.array(cols["ymax"]),
        yq_max=np.array(cols["yq"]),
        frame_lateral_acc=facc,
        frame_acc_peak=np.array(cols["fpk"]),
        actuator_force_n=np.array(cols["f"]).reshape(-1, 4),
        carbody_lateral_acc=np.array(cols["cb"]),
        reward=total,
        termination=None if info["termination"] is None else str(info["termination"]),
        derailment_quotient_2m=np.array(cols["yq2"]),
        unloading_ratio_2m=np.array(cols["dq2"]),
        axle_lateral_force_sum_2m_n=np.array(cols["sy2"]),
        termination_detail=_detail(info["termination"]),
    )
    episode.hunting = episode_hunts(episode)
    return episode


def _detail(termination) -> dict | None:
    """JSON-ready criterion, wheel, value, limit, time, position of ``info["termination"]``."""
    if termination is None:
        return None
    if hasattr(termination, "as_dict"):
        return termination.as_dict()
    return {"criterion": str(termination)}


def episode_hunts(episode: Episode) -> bool:
    """The hunting criterion on either frame's 100 Hz series (needs > ~0.3 s of record)."""
    if episode.steps < 32:  # the zero-phase filter's padding needs a few dozen samples
        return False
    fs = episode.control_rate_hz
    return any(hunting_detected(episode.frame_lateral_acc[:, k], fs).detected for k in range(2))


def _sperling(episode: Episode) -> float:
    fs = episode.control_rate_hz
    x = episode.carbody_lateral_acc
    if x.size < int(SPERLING_SECTION_S * fs):
        segment = x.size / fs
    else:
        segment = SPERLING_SECTION_S
    if x.size < 4:
        return math.nan
    band = (0.5, min(40.0, 0.45 * fs))
    w = sperling_index_segments(x, fs, "lateral", segment_s=segment, band=band)
    return float(np.max(w))


def aggregate(episodes: list[Episode]) -> dict:
    """The :data:`METRIC_KEYS` over a controller's episodes (module docstring)."""
    if not episodes:
        raise ValueError("aggregate() needs at least one episode")
    yrms = np.concatenate([e.lateral_force_rms_n for e in episodes])
    facc = np.concatenate([e.frame_lateral_acc for e in episodes])
    force = np.concatenate([e.actuator_force_n for e in episodes])
    failed = [e.termination is not None for e in episodes]
    causes: dict[str, int] = {}
    for e in episodes:
        if e.termination is not None:
            causes[e.termination] = causes.get(e.termination, 0) + 1
    raw_yq = max(float(e.yq_max.max()) for e in episodes)
    return {
        "lateral_force_rms_kN": float(np.sqrt(np.mean(yrms**2))) / 1e3,
        "lateral_force_peak_kN": max(float(e.lateral_force_max_n.max()) for e in episodes) / 1e3,
        "derailment_quotient_max": max(float(e.yq_max.max()) for e in episodes),
        "frame_accel_rms_ms2": float(np.sqrt(np.mean(facc**2))),
        "frame_accel_peak_ms2": max(float(e.frame_acc_peak.max()) for e in episodes),
        "hunting_share": float(
            np.mean([e.hunting or f for e, f in zip(episodes, failed, strict=True)])
        ),
        "actuator_force_rms_kN": float(np.sqrt(np.mean(force**2))) / 1e3,
        "sperling_lateral": float(np.nanmean([_sperling(e) for e in episodes])),
        "derailment_quotient_2m_max": _series_max(e.derailment_quotient_2m for e in episodes),
        "unloading_ratio_max": _series_max(e.unloading_ratio_2m for e in episodes),
        "axle_lateral_force_sum_2m_max_kN": _series_max(
            e.axle_lateral_force_sum_2m_n for e in episodes
        )
        / 1e3,
        "derailment_quotient_raw_max": raw_yq,
        "safety_stops": int(sum(failed)),
        "safety_stop_causes": causes,
    }


def _series_max(series) -> float:
    """Largest value of per-step maxima over episodes (0 for an empty record)."""
    values = [float(np.max(s)) for s in series if np.size(s)]
    return max(values) if values else 0.0


def episode_summary(episode: Episode) -> dict:
    m = aggregate([episode])
    return {
        "seed": episode.seed,
        "speed_kmh": episode.speed_kmh,
        "steps": episode.steps,
        "return": episode.reward,
        "termination": episode.termination,
        "termination_detail": episode.termination_detail,
        "hunting": episode.hunting,
        **m,
    }


# ------------------------------------------------------------------------------------------------
# Several controllers on the same seeds
# ------------------------------------------------------------------------------------------------


@dataclass
class Comparison:
    """Results of ``vtenv evaluate``: controller name -> episodes, on shared seeds."""

    seeds: list[int]
    env_kwargs: dict
    episodes: dict[str, list[Episode]]

    @property
    def metrics(self) -> dict[str, dict]:
        return {name: aggregate(eps) for name, eps in self.episodes.items()}

    def ratios(self) -> dict[str, dict]:
        metrics = self.metrics
        ref = metrics.get("passive")
        out = {}
        for name, m in metrics.items():
            out[name] = {
                k: (m[k] / ref[k] if ref is not None and ref[k] not in (0.0,) else None)
                for k in RATIO_KEYS
            }
        return out

    def to_json(self) -> dict:
        """Controller name -> metrics (the issue's keys) + ratio_to_passive and per-episode rows."""
        ratios = self.ratios()
        out = {}
        for name, m in self.metrics.items():
            out[name] = {
                **m,
                "ratio_to_passive": ratios[name],
                "episodes": [episode_summary(e) for e in self.episodes[name]],
                "seeds": list(self.seeds),
            }
        return _finite(out)


def _finite(value):
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def compare(env, controllers: dict, seeds: list[int], deterministic: bool = True, log=None):
    """Run every controller (name -> object with ``predict``) on ``seeds`` of one environment."""
    episodes: dict[str, list[Episode]] = {}
    for name, controller in controllers.items():
        episodes[name] = []
        for seed in seeds:
            episode = run_episode(env, controller, seed, deterministic=deterministic)
            episodes[name].append(episode)
            if log is not None:
                log(
                    f"{name:>10s} seed {seed}: {episode.steps} steps, "
                    f"hunting {'yes' if episode.hunting else 'no'}, "
                    f"end {episode.termination or 'truncated'}"
                )
    config = dict(getattr(env.unwrapped, "_vtenv_kwargs", {}))
    return Comparison(seeds=list(seeds), env_kwargs=config, episodes=episodes)


def _fmt(value, key: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if key == "hunting_share":
        return f"{value:.2f}"
    if key in ("derailment_quotient_max", "derailment_quotient_2m_max", "unloading_ratio_max",
               "derailment_quotient_raw_max"):  # fmt: skip
        return f"{value:.2f}"
    if key == "safety_stops":
        return f"{value:d}"
    return f"{value:.2f}" if abs(value) < 100 else f"{value:.0f}"


def table_rows(metrics: dict, ratios: dict, episodes: dict[str, int]) -> tuple[list, list]:
    """(header, rows) of the comparison table from controller -> metrics (the ``--json``
    mapping), controller -> ratio_to_passive and controller -> number of episodes."""
    header = ["controller", *[METRIC_LABELS[k] for k in TABLE_KEYS]]
    rows = []
    for name, m in metrics.items():
        cells = [name]
        for k in TABLE_KEYS:
            if k == "safety_stops":
                causes = m.get("safety_stop_causes") or {}
                text = ", ".join(f"{c} {n}" for c, n in sorted(causes.items()))
                cells.append(f"{m[k]} of {episodes[name]}" + (f" ({text})" if text else ""))
                continue
            r = ratios[name].get(k)
            ratio = "" if r is None or name == "passive" else f" ({r:.2f})"
            cells.append(_fmt(m[k], k) + ratio)
        rows.append(cells)
    return header, rows


def format_table(comparison: Comparison, markdown: bool = False) -> str:
    """One row per controller: each metric as ``absolute (ratio to passive)``; safety stops as
    ``count of episodes (count per criterion)``."""
    metrics, ratios = comparison.metrics, comparison.ratios()
    counts = {name: len(eps) for name, eps in comparison.episodes.items()}
    header, rows = table_rows(metrics, ratios, counts)
    if markdown:
        lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        return "\n".join(lines)
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    fmt = lambda cells: "  ".join(c.rjust(w) for c, w in zip(cells, widths, strict=True))  # noqa: E731
    return "\n".join([fmt(header), fmt(["-" * w for w in widths]), *map(fmt, rows)])


def plot_representative(comparison: Comparison, path: str | Path, index: int = 0) -> Path:
    """Time histories of episode ``index`` (same seed) of every controller, one figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
    seed = comparison.seeds[index]
    for name, eps in comparison.episodes.items():
        e = eps[index]
        axes[0].plot(e.time_s, e.frame_lateral_acc[:, 0], label=name, lw=0.8)
        axes[1].plot(e.time_s, e.lateral_force_max_n / 1e3, label=name, lw=0.8)
        axes[2].plot(e.time_s, e.actuator_force_n[:, 0] / 1e3, label=name, lw=0.8)
        axes[3].plot(e.time_s, e.carbody_lateral_acc, label=name, lw=0.8)
    axes[0].axhline(8.0, color="k", ls=":", lw=0.6)
    axes[0].axhline(-8.0, color="k", ls=":", lw=0.6)
    axes[0].set_ylabel("frame 1 lat. acc.\n(m/s$^2$)")
    axes[1].set_ylabel("max wheel |Y|\n(kN)")
    axes[2].set_ylabel("actuator 1L\nforce (kN)")
    axes[3].set_ylabel("car body lat.\nacc. (m/s$^2$)")
    axes[3].set_xlabel("time (s)")
    axes[0].legend(loc="upper right", ncol=len(comparison.episodes))
    speed = next(iter(comparison.episodes.values()))[index].speed_kmh
    fig.suptitle(f"held-out seed {seed}, {speed:.0f} km/h: representative episode")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_json(comparison: Comparison, path: str | Path, extra: dict | None = None) -> Path:
    data = comparison.to_json()
    if extra:
        data = {**data, **extra}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")
    return path


__all__ = [
    "BASELINES",
    "METRIC_KEYS",
    "SAFETY_KEYS",
    "TABLE_KEYS",
    "Comparison",
    "Episode",
    "aggregate",
    "compare",
    "episode_hunts",
    "format_table",
    "make_baseline",
    "plot_representative",
    "run_episode",
    "table_rows",
    "write_json",
]
