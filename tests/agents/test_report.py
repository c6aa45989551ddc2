"""``vtenv readme-tables``: the README's agents tables from the evaluate / speed-sweep JSON."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from agents.evaluation import Comparison, Episode
from agents.report import (
    ReportError,
    comparison_table,
    replace_between_markers,
    study_table,
    sweep_table,
)
from vtenv.cli import main


def _episode(seed, y, termination=None, n=500):
    t = np.arange(1, n + 1) / 100.0
    frame = np.sin(2 * np.pi * 6.0 * t)
    return Episode(
        seed=seed, speed_kmh=400.0, control_rate_hz=100.0, time_s=t,
        lateral_force_rms_n=np.full(n, y), lateral_force_max_n=np.full(n, 2 * y),
        yq_max=np.full(n, 0.1), frame_lateral_acc=np.column_stack([frame, frame]),
        frame_acc_peak=np.full(n, 1.0), actuator_force_n=np.zeros((n, 4)),
        carbody_lateral_acc=0.1 * np.sin(2 * np.pi * t), reward=0.0, termination=termination,
        derailment_quotient_2m=np.full(n, 0.3), unloading_ratio_2m=np.full(n, 0.2),
        axle_lateral_force_sum_2m_n=np.full(n, 40e3),
    )  # fmt: skip


def _sweep(path, speeds, stops):
    controllers = {
        "passive": {
            "metrics": {
                f"{v:g}": {"hunting_share": float(s > 0), "lateral_force_rms_kN": 10.0 + i,
                           "safety_stops": s}
                for i, (v, s) in enumerate(zip(speeds, stops, strict=True))
            }
        }
    }  # fmt: skip
    path.write_text(json.dumps({"threshold": 0.5, "controllers": controllers}))
    return path


def test_tables_come_from_the_json_and_replace_the_marked_blocks(tmp_path):
    comparison = Comparison(
        seeds=[1, 2],
        env_kwargs={},
        episodes={
            "passive": [_episode(1, 4e3, "track_shift_force"), _episode(2, 4e3, "unloading_ratio")],
            "ppo": [_episode(1, 1e3), _episode(2, 1e3)],
        },
    )
    evaluate = tmp_path / "evaluate.json"
    evaluate.write_text(json.dumps(comparison.to_json()))
    table = comparison_table(evaluate)
    assert "| passive | 2 of 2 (track_shift_force 1, unloading_ratio 1) | 0.30 |" in table
    assert "| ppo | 0 of 2 | 0.30 (1.00) |" in table
    low = _sweep(tmp_path / "low.json", [300, 340], [0, 0])
    high = _sweep(tmp_path / "high.json", [380], [2])
    sweep = sweep_table([low, high])
    assert sweep.splitlines()[0] == "| controller | 300 | 340 | 380 | critical speed |"
    assert "| passive | 0 / 10.0 / 0 | 0 / 11.0 / 0 | 1 / 10.0 / 2 | 380 km/h (between 340" in sweep
    readme = tmp_path / "README.md"
    readme.write_text(
        "intro\n<!-- vtenv readme-tables: comparison -->\nold\n"
        "<!-- /vtenv readme-tables: comparison -->\nmiddle\n"
        "<!-- vtenv readme-tables: speed-sweep -->\n<!-- /vtenv readme-tables: speed-sweep -->\n"
        "end\n"
    )
    argv = ["readme-tables", "--evaluate", str(evaluate), "--sweep", str(low), "--sweep",
            str(high), "--readme", str(readme)]  # fmt: skip
    assert main(argv) == 0
    text = readme.read_text()
    assert "old" not in text and table in text and sweep in text
    assert text.startswith("intro\n") and "\nmiddle\n" in text and text.endswith("end\n")
    assert main(argv) == 0 and readme.read_text() == text  # idempotent


def test_bad_input_is_one_clear_error(tmp_path, capsys):
    with pytest.raises(ReportError, match="no '<!-- vtenv readme-tables: comparison -->' ... "):
        replace_between_markers("no markers", "comparison", "x")
    with pytest.raises(ReportError, match="--evaluate 'missing.json': no such file"):
        comparison_table("missing.json")
    old = tmp_path / "old.json"
    old.write_text(json.dumps({"passive": {"episodes": [], "lateral_force_rms_kN": 1.0}}))
    with pytest.raises(ReportError, match="has no 'safety_stops'"):
        comparison_table(old)
    readme = tmp_path / "README.md"
    readme.write_text("nothing\n")
    assert main(["readme-tables", "--sweep", str(old), "--readme", str(readme)]) == 2
    assert "no 'controllers'" in capsys.readouterr().err


def _estimate(value, low, high):
    return {"value": value, "low": low, "high": high, "runs": 5, "tasks": 1,
            "statistic": "iqm", "confidence": 0.95}  # fmt: skip


def test_the_study_tables_come_from_study_json(tmp_path):
    heldout = {
        "ppo_coupled": {"lateral_force_rms_kN": _estimate(3.18, 3.08, 3.33),
                        "safety_stops": _estimate(0.0, 0.0, 0.0)},
        "passive": {"lateral_force_rms_kN": _estimate(9.55, 9.19, 9.9),
                    "safety_stops": _estimate(1.0, 1.0, 1.0)},
    }  # fmt: skip
    data = {
        "heldout": heldout,
        "robustness": {"speed_460": heldout},
        "training_seeds": [1, 2, 3, 4, 5],
        "heldout_seeds": list(range(100000, 100010)),
        "runs": {"ppo_coupled": [{"seed": s} for s in range(1, 6)]},
        "shipped": {"experiment": "ppo_coupled", "seed": 5,
                    "heldout": {"lateral_force_rms_kN": _estimate(3.1, 3.06, 3.14)}},
    }  # fmt: skip
    path = tmp_path / "study.json"
    path.write_text(json.dumps(data))
    table = study_table(path)
    lines = table.splitlines()
    assert lines[0] == "| controller | Y rms (kN) | safety stops (share) |"
    assert "| ppo_coupled, IQM of 5 seeds | 3.18 [3.08, 3.33] | 0.00 [0.00, 0.00] |" in lines
    assert "| passive, mean of 10 episodes | 9.55 [9.19, 9.90] | 1.00 [1.00, 1.00] |" in lines
    assert "| shipped: ppo_coupled seed 5, mean of 10 episodes | 3.10 [3.06, 3.14] | - |" in lines
    assert "| speed_460 | 3.18 [3.08, 3.33] | 9.55 [9.19, 9.90] |" in lines
    readme = tmp_path / "README.md"
    readme.write_text(
        "a\n<!-- vtenv readme-tables: study -->\n<!-- /vtenv readme-tables: study -->\n"
    )
    assert main(["readme-tables", "--study", str(path), "--readme", str(readme)]) == 0
    assert table in readme.read_text()
    path.write_text(json.dumps({"heldout": {}}))
    with pytest.raises(ReportError, match="no 'robustness'"):
        study_table(path)


ROOT = Path(__file__).resolve().parents[2]
#: The committed results each README table is written from (the README names them too).
README_TABLE_SOURCES = {
    "comparison": lambda: comparison_table(ROOT / "agents/results/evaluate.json"),
    "speed-sweep": lambda: sweep_table(
        [ROOT / "agents/results/sweep.json", ROOT / "agents/results/sweep_high.json"]
    ),
    "study": lambda: study_table(ROOT / "agents/results/coupled_track_agents/study.json"),
}


@pytest.mark.parametrize("marker", sorted(README_TABLE_SOURCES))
def test_the_readme_tables_are_the_committed_results(marker):
    """A published number is the one its committed result file gives: a README table that was
    not rewritten (`vtenv readme-tables`) after its results changed fails here."""
    readme = (ROOT / "README.md").read_text()
    table = README_TABLE_SOURCES[marker]()
    assert replace_between_markers(readme, marker, table) == readme, (
        f"README's {marker} table is stale: run vtenv readme-tables"
    )
