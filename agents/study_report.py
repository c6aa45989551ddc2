"""The report of a study (agents/study.py): estimates, ranking, the shipped choice, study.md,
the learning curves, and the copy of the shipped policy (issue 17).

Statistics: an agent's score for a metric is its run's pooled value over the held-out episodes
(what ``vtenv evaluate`` reports; ``safety_stops`` as a share of the episodes); the estimate is
the IQM over training seeds and its interval resamples the seeds. A baseline has no training
seed: its estimate is the mean over the held-out episodes (each episode's own value) and its
interval resamples the episodes. Only an experiment with every training seed evaluated is
ranked (by the IQM of the first metric). The shipped policy is, of the best experiment, the
training seed with the best validation return (never the held-out seeds), judged like a
baseline against each baseline; :func:`ship_policy` copies it with its run files, results and a
README. Everything here reads the study directory and writes the report; nothing trains.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import TYPE_CHECKING

from agents.statistics import Estimate, curve_bands, interval_estimate

if TYPE_CHECKING:
    from agents.study import Study

#: Counts over a run's episodes: reported as a share of the episodes, for agents (the pooled
#: count over the held-out episodes, divided by their number) and baselines (the mean of each
#: episode's 0 or 1) alike.
COUNT_METRICS = ("safety_stops",)
#: Learning-curve keys of evaluations.json plotted with their bands.
CURVE_KEYS = ("mean_return", "lateral_force_rms_kN")


class ShipError(ValueError):
    """The study has no policy to ship yet (the message says why)."""


def result_file(label: str) -> str:
    """The file of an evaluation: "heldout", or the robustness condition ``label``."""
    return "heldout.json" if label == "heldout" else f"robustness_{label}.json"


def _write_json(path: Path, data) -> None:
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    tmp.replace(path)  # never a half-written file


def _metric(values: dict, key: str) -> float | None:
    value = values.get(key)
    return None if value is None else float(value)


def _estimates(study: Study, out: Path, label: str) -> dict:
    """controller -> metric -> Estimate dict, for the held-out set or a robustness condition."""
    name = result_file(label)
    result: dict = {}
    for experiment in study.experiments:
        scores: dict[str, list[float]] = {m: [] for m in study.metrics}
        runs = 0
        for seed in study.seeds:
            path = study.run_dir(out, experiment, seed) / name
            if not path.is_file():
                continue
            runs += 1
            data = json.loads(path.read_text())
            pooled = data["controllers"]["agent"]["pooled"]
            for m in study.metrics:
                value = _metric(pooled, m)
                if value is not None:
                    if m in COUNT_METRICS:
                        value /= len(data["seeds"])
                    scores[m].append(value)
        if runs:
            result[study.experiment_name(experiment)] = {
                m: interval_estimate(
                    v,
                    statistic="iqm",
                    confidence=study.confidence,
                    reps=study.reps,
                    seed=study.bootstrap_seed,
                ).as_dict()
                for m, v in scores.items()
                if v  # fmt: skip
            }
    path = out / "baselines" / name
    if path.is_file():
        for baseline, data in json.loads(path.read_text())["controllers"].items():
            result[baseline] = _episode_estimates(study, data["episodes"])
    return result


def _runs_summary(study: Study, out: Path) -> dict:
    summary = {}
    for experiment in study.experiments:
        rows = []
        for seed in study.seeds:
            path = study.run_dir(out, experiment, seed) / "run.json"
            if path.is_file():
                info = json.loads(path.read_text())
                rows.append({"seed": seed, "status": info.get("status"),
                             "wall_time_s": info.get("wall_time_s"),
                             "env_steps": info.get("env_steps")})  # fmt: skip
        summary[study.experiment_name(experiment)] = rows
    return summary


def _curves(study: Study, out: Path) -> dict:
    bands = {}
    for experiment in study.experiments:
        name = study.experiment_name(experiment)
        per_key: dict[str, list] = {k: [] for k in CURVE_KEYS}
        for seed in study.seeds:
            path = study.run_dir(out, experiment, seed) / "evaluations.json"
            if not path.is_file():
                continue
            history = json.loads(path.read_text())
            steps = [h["timesteps"] for h in history]
            for key in CURVE_KEYS:
                per_key[key].append((steps, [float(h[key]) for h in history]))
        bands[name] = {}
        for key, curves in per_key.items():
            if curves:
                try:
                    band = curve_bands(curves, confidence=study.confidence, reps=500,
                                       seed=study.bootstrap_seed)  # fmt: skip
                except ValueError:
                    continue
                bands[name][key] = {k: (v.tolist() if hasattr(v, "tolist") else v)
                                    for k, v in band.items()}  # fmt: skip
    return bands


def _separations(estimates: dict, metrics, agents, baselines) -> list[dict]:
    """Each agent against each baseline: whether its interval lies wholly below the baseline's
    (every metric of the report is better smaller: forces, accelerations, stops, hunting)."""
    rows = []
    for agent in agents:
        for baseline in baselines:
            for m in metrics:
                a, b = estimates.get(agent, {}).get(m), estimates.get(baseline, {}).get(m)
                if a is None or b is None:
                    continue
                rows.append({"agent": agent, "baseline": baseline, "metric": m,
                             "agent_better_without_overlap": a["high"] < b["low"],
                             "overlap": Estimate(**a).overlaps(Estimate(**b))})  # fmt: skip
    return rows


def _validation_best(run_dir: Path) -> float | None:
    """The best validation mean return of a run (what chose its best/ policy)."""
    path = run_dir / "evaluations.json"
    if not path.is_file():
        return None
    history = json.loads(path.read_text())
    return max((float(h["mean_return"]) for h in history), default=None)


def _episode_estimates(study: Study, episodes: list[dict]) -> dict:
    """metric -> the mean over held-out episodes and its interval resampling the episodes."""
    out = {}
    for m in study.metrics:
        values = [v for v in (_metric(e, m) for e in episodes) if v is not None]
        if values:
            out[m] = interval_estimate(
                values, statistic="mean", confidence=study.confidence, reps=study.reps,
                seed=study.bootstrap_seed,
            ).as_dict()  # fmt: skip
    return out


def _stops_where_passive_stable(out: Path, run_dir: Path, label: str) -> dict | None:
    """On the seeds of one condition where passive ran without a safety stop, how many the
    agent stopped on: the must-show's "no safety stop where passive is stable", which the held
    out seeds alone may leave empty (passive stops on all of them at 400 km/h)."""
    agent_path, base_path = run_dir / result_file(label), out / "baselines" / result_file(label)
    if not (agent_path.is_file() and base_path.is_file()):
        return None
    passive = json.loads(base_path.read_text())["controllers"].get("passive")
    if passive is None:
        return None
    agent = json.loads(agent_path.read_text())["controllers"]["agent"]["episodes"]
    stable = [a for a, p in zip(agent, passive["episodes"], strict=True)
              if p.get("safety_stops", 0) == 0]  # fmt: skip
    return {"passive_stable_episodes": len(stable),
            "stops": sum(1 for a in stable if a.get("safety_stops", 0) > 0)}  # fmt: skip


def _shipped(study: Study, out: Path, best_agent: str | None, heldout: dict) -> dict | None:
    """The one policy to ship: of the best experiment (by held-out IQM), the training seed with
    the best validation return. The held-out seeds never choose it (they would flatter it); it
    is then judged like a baseline, by the mean over the held-out episodes and an interval that
    resamples them, against each baseline, with its safety stops on the seeds where passive ran
    without one."""
    experiment = next((e for e in study.experiments
                       if study.experiment_name(e) == best_agent), None)  # fmt: skip
    if experiment is None:
        return None
    scored = [(score, seed) for seed in study.seeds
              if (score := _validation_best(study.run_dir(out, experiment, seed))) is not None
              and (study.run_dir(out, experiment, seed) / "heldout.json").is_file()]  # fmt: skip
    if not scored:
        return None
    score, seed = max(scored, key=lambda t: (t[0], -t[1]))
    run_dir = study.run_dir(out, experiment, seed)
    data = json.loads((run_dir / "heldout.json").read_text())
    episodes = data["controllers"]["agent"]["episodes"]
    estimates = _episode_estimates(study, episodes)
    separation = _separations({"shipped": estimates, **heldout}, study.metrics, ["shipped"],
                              study.baselines)  # fmt: skip
    where_passive_stable = {}
    for label in ("heldout", *study.robustness):
        if counts := _stops_where_passive_stable(out, run_dir, label):
            where_passive_stable[label] = counts
    name = study.experiment_name(experiment)
    return {
        "experiment": name,
        "seed": seed,
        "run_dir": str(run_dir.relative_to(out)),
        "policy": study.policy,
        "selected_by": "best validation mean return of the experiment's training seeds "
        f"({score:.1f}); the held-out seeds do not choose",
        "heldout": estimates,
        "separation": separation,
        "safety_stops_where_passive_stable": where_passive_stable.get("heldout", {}).get("stops"),
        "where_passive_stable": where_passive_stable,
        "reproduce": f"vtenv train {name} --seed {seed} --out runs/{name}_seed{seed}",
    }


def write_report(study: Study, out: str | Path) -> dict:
    """study.json, study.md and learning_curves.png from what ``out`` holds."""
    out = Path(out)
    agents = [study.experiment_name(e) for e in study.experiments]
    heldout = _estimates(study, out, "heldout")
    robustness = {label: _estimates(study, out, label) for label in study.robustness}
    primary = study.metrics[0]
    # only an experiment with every training seed evaluated competes: one lucky seed of an
    # unfinished experiment must not outrank five
    complete = [a for a in agents
                if heldout.get(a, {}).get(primary, {}).get("runs") == len(study.seeds)]  # fmt: skip
    ranked = sorted(complete, key=lambda a: heldout[a][primary]["value"])
    report = {
        "name": study.name,
        "evaluation_env_kwargs": study.evaluation_env_kwargs(None),
        "heldout_seeds": study.heldout_seeds,
        "training_seeds": list(study.seeds),
        "statistics": {
            "agents": "IQM over training seeds, percentile bootstrap over seeds",
            "baselines": "mean over held-out episodes, bootstrap over episodes",
            "confidence": study.confidence,
            "reps": study.reps,
        },  # fmt: skip
        "heldout": heldout,
        "separation": _separations(heldout, study.metrics, agents, study.baselines),
        "robustness": robustness,
        "runs": _runs_summary(study, out),
        "best_agent": ranked[0] if ranked else None,
        # the best against the other ranked experiments, as an agent against a baseline: a
        # ranking by IQM alone would call a difference inside the intervals a win
        "best_against_agents": _separations(heldout, study.metrics, ranked[:1], ranked[1:]),
        "incomplete_agents": [a for a in agents if a not in complete],
        "shipped": _shipped(study, out, ranked[0] if ranked else None, heldout),
        "learning_curves": _curves(study, out),
    }
    _write_json(out / "study.json", report)
    (out / "study.md").write_text(format_report(report, study) + "\n")
    plot_learning_curves(report, out / "learning_curves.png")
    return report


#: Files of a run copied into a shipped policy directory beside its policy files.
SHIPPED_RUN_FILES = ("run.json", "evaluations.json")


def ship_policy(
    study: Study, out: str | Path, dest: str | Path, report: dict | None = None
) -> Path:
    """Copy the report's shipped policy into ``dest`` (e.g. ``agents/policies/NAME``): the
    policy files of its run's ``best/`` (or final) directory, the run's run.json and
    evaluations.json, its held-out and robustness results under ``study/``, command.txt (the
    command that trains it again) and a README naming the study, the choice and its numbers.
    ``dest`` is replaced whole, written beside it first, so a failed copy leaves the old one."""
    out, dest = Path(out), Path(dest)
    report = report if report is not None else json.loads((out / "study.json").read_text())
    shipped = report.get("shipped")
    if not shipped:
        raise ShipError(f"{out}: the study has no shipped policy yet (no finished run of its "
                         "best experiment with a held-out evaluation)")  # fmt: skip
    run_dir = out / shipped["run_dir"]
    policy_dir = run_dir / "best" if shipped["policy"] == "best" else run_dir
    if not (policy_dir / "model.zip").is_file():
        raise ShipError(
            f"{policy_dir / 'model.zip'}: the shipped run's policy is not here (a study's "
            f"committed results keep no policies): ship from the machine that trained it, or "
            f"remove {run_dir} and run the study again to train and evaluate it here"
        )
    tmp = dest.with_name(dest.name + ".tmp")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    for name in ("model.zip", "vecnormalize.pkl", "config.yaml"):
        if (policy_dir / name).is_file():
            shutil.copy2(policy_dir / name, tmp / name)
    for name in SHIPPED_RUN_FILES:
        shutil.copy2(run_dir / name, tmp / name)
    (tmp / "study").mkdir()
    for label in ("heldout", *study.robustness):
        path = run_dir / result_file(label)
        if path.is_file():
            shutil.copy2(path, tmp / "study" / path.name)
    (tmp / "command.txt").write_text(shipped["reproduce"] + "\n")
    (tmp / "README.md").write_text(_shipped_readme(study, report, dest.name) + "\n")
    if dest.exists():
        shutil.rmtree(dest)
    tmp.replace(dest)
    return dest


def _shipped_readme(study: Study, report: dict, name: str) -> str:
    shipped = report["shipped"]
    lines = [f"# Shipped policy `{name}`: {shipped['experiment']}, training seed {shipped['seed']}",
             "",
             f"Study `{study.name}` (`vtenv study {study.name} --out DIR`): "
             f"{study.description}.",
             f"The best experiment by the held-out IQM of {study.metrics[0]} over training seeds "
             f"{list(study.seeds)}; of its seeds, the one chosen by {shipped['selected_by']}.",
             *([f"Not ranked yet (training seeds still to evaluate): "
                f"{', '.join(report['incomplete_agents'])}; the choice may change when they are "
                "in."] if report.get("incomplete_agents") else []),
             "",
             "Files: `model.zip`, `vecnormalize.pkl` and `config.yaml` (the run's "
             f"`{shipped['policy']}/`), `run.json` (versions, git commit, seeds, wall time, env "
             "steps; its `command` is the study's), `evaluations.json` (the validation curve), "
             "`study/` (its held-out and robustness results), `command.txt`.",
             "",
             "Held out (mean over episodes, 95 % interval resampling them):",
             ""]  # fmt: skip
    rows = {"shipped": shipped["heldout"]}
    rows.update({b: report["heldout"].get(b, {}) for b in study.baselines})
    lines += _metric_table(study, rows)
    lines += ["", "Train it again (the study trained it with the same experiment and seed):", "",
              f"    {shipped['reproduce']}", "",
              f"and use `runs/{shipped['experiment']}_seed{shipped['seed']}/{shipped['policy']}/`. "
              "Evaluate this one on the held-out seeds:", "",
              f"    vtenv evaluate --policy agents/policies/{name} --baseline passive "
              "--baseline skyhook --baseline lqr"]  # fmt: skip
    return "\n".join(lines)


def _cell(e: dict | None) -> str:
    if e is None:
        return "-"
    return f"{e['value']:.3g} [{e['low']:.3g}, {e['high']:.3g}] (n={e['runs']})"


def _metric_table(study: Study, rows: dict[str, dict]) -> list[str]:
    """Markdown lines: a row per controller (label -> metric -> estimate), a column per metric."""
    lines = ["| controller | " + " | ".join(study.metrics) + " |",
             "|---" * (len(study.metrics) + 1) + "|"]  # fmt: skip
    for label, values in rows.items():
        lines.append(f"| {label} | " + " | ".join(_cell(values.get(m)) for m in study.metrics)
                     + " |")  # fmt: skip
    return lines


def _separation_lines(rows: list[dict], agent_column: bool = True) -> list[str]:
    """The Markdown rows of a separation table (_separations), agent column first or left out."""
    return [("| " + (f"{r['agent']} | " if agent_column else "") + f"{r['baseline']} | "
             f"{r['metric']} | {'yes' if r['agent_better_without_overlap'] else 'no'} |")
            for r in rows]  # fmt: skip


def format_report(report: dict, study: Study) -> str:
    """The Markdown tables of study.md."""
    lines = [f"# Study {report['name']}", "",
             f"Held-out seeds {report['heldout_seeds'][0]}..{report['heldout_seeds'][-1]} on "
             f"{report['evaluation_env_kwargs']}; agents: {report['statistics']['agents']}; "
             f"baselines: {report['statistics']['baselines']}; "
             f"{report['statistics']['confidence']:.0%} intervals.", ""]  # fmt: skip
    lines += ["## Held out", "", *_metric_table(study, report["heldout"])]
    lines += [
        "",
        "## Separation (agent interval wholly better than the baseline's)",
        "",
        "| agent | baseline | metric | better, no overlap |",
        "|---|---|---|---|",
    ]
    lines += _separation_lines(report["separation"])
    for label, estimates in report["robustness"].items():
        lines += ["", f"## Robustness: {label} {study.robustness[label]}", "",
                  *_metric_table(study, estimates)]  # fmt: skip
    lines += [
        "",
        "## Runs",
        "",
        "| experiment | seed | status | wall s | env steps |",
        "|---|---|---|---|---|",
    ]
    for name, rows in report["runs"].items():
        for r in rows:
            wall = f"{r['wall_time_s']:.0f}" if r["wall_time_s"] is not None else "-"
            lines.append(f"| {name} | {r['seed']} | {r['status']} | {wall} | {r['env_steps']} |")
    lines += ["", f"Best agent by the IQM of {study.metrics[0]}: {report['best_agent']}"]
    if report.get("best_against_agents"):
        lines += ["", "| best agent | other agent | metric | best better, no overlap |",
                  "|---|---|---|---|"]  # fmt: skip
        lines += _separation_lines(report["best_against_agents"])
    if report.get("incomplete_agents"):
        lines += ["", "Not ranked, not every training seed evaluated yet: "
                  + ", ".join(report["incomplete_agents"])]  # fmt: skip
    shipped = report.get("shipped")
    if shipped:
        lines += ["", f"## Shipped policy: {shipped['experiment']} seed {shipped['seed']}", "",
                  f"Chosen by {shipped['selected_by']}. On the held-out seeds: mean over the "
                  "episodes, interval resampling them (as for the baselines).", "",
                  *_metric_table(study, {"shipped": shipped["heldout"]}), "",
                  "| baseline | metric | shipped better, no overlap |",
                  "|---|---|---|"]  # fmt: skip
        lines += _separation_lines(shipped["separation"], agent_column=False)
        if shipped.get("where_passive_stable"):
            lines += ["", "Safety stops of the shipped policy on the seeds where passive ran "
                      "without one:", "", "| condition | passive stable | shipped stops there |",
                      "|---|---|---|"]  # fmt: skip
            for label, counts in shipped["where_passive_stable"].items():
                lines.append(f"| {label} | {counts['passive_stable_episodes']} of "
                             f"{len(report['heldout_seeds'])} | {counts['stops']} |")  # fmt: skip
        lines += ["", f"Reproduce: `{shipped['reproduce']}` (then its `{shipped['policy']}/`)"]
    return "\n".join(lines)


def plot_learning_curves(report: dict, path: Path) -> Path | None:
    """Each experiment's IQM learning curve with its band, one panel per CURVE_KEYS entry."""
    curves = report["learning_curves"]
    if not any(curves.values()):
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(CURVE_KEYS), figsize=(5.5 * len(CURVE_KEYS), 3.6))
    for ax, key in zip(axes, CURVE_KEYS, strict=True):
        for name, bands in curves.items():
            band = bands.get(key)
            if band is None:
                continue
            ax.plot(band["steps"], band["value"], label=f"{name} (n={band['runs']})")
            ax.fill_between(band["steps"], band["low"], band["high"], alpha=0.25)
        ax.set_xlabel("env steps")
        ax.set_ylabel(key)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    confidence = report["statistics"]["confidence"]
    fig.suptitle(f"{report['name']}: validation IQM and {confidence:.0%} band over training seeds")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["COUNT_METRICS", "CURVE_KEYS", "ShipError", "format_report", "plot_learning_curves",
           "result_file", "ship_policy", "write_report"]  # fmt: skip
