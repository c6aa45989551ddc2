"""``vtenv simulate``: output files, summary.json keys/types/values, bad input, divergence."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from vtenv import __version__
from vtenv.analysis.summary import SUMMARY_KEYS
from vtenv.cli import ProgressBar, load_simulation_scenario, main
from vtenv.config.scenario import SCENARIO_DIR, load_scenario

WHEELS = ["1L", "1R", "2L", "2R", "3L", "3R", "4L", "4R"]
REQUIRED_KEYS = (
    "wheelset_lateral_displacement_max_mm", "wheel_lateral_force_max_kN",
    "wheel_vertical_force_max_kN", "curve_outer_side", "derailment_quotient_max",
    "derailment_quotient_max_2m", "unloading_ratio_max", "axle_lateral_force_sum_max_kN",
    "prudhomme_limit_kN", "frame_lateral_accel_peak_ms2",
    "frame_lateral_accel_peak_filtered_ms2", "hunting_detected", "sperling_lateral",
    "sperling_vertical", "simulated_s", "wall_s",
)  # fmt: skip
OUTPUTS = (
    "scenario_resolved.yaml", "run.json", "timeseries.npz", "timeseries.csv", "summary.json",
    "wheelset_lateral.png", "wheel_forces.png", "derailment_quotient.png", "accelerations.png",
)  # fmt: skip
DURATION = 1.5


def _scenario(tmp_path: Path, name: str = "short", **changes) -> Path:
    """A copy of tangent_irregularity.yaml with ``changes`` (top-level keys) into tmp_path."""
    data = yaml.safe_load((SCENARIO_DIR / "tangent_irregularity.yaml").read_text())
    data.update(changes)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """One short run of the tangent-irregularity scenario (irregularity at 0.1 of its size: at
    full size the rigid-track wheels hop off the rails, which is not what this test is about)."""
    tmp = tmp_path_factory.mktemp("simulate")
    irregularity = yaml.safe_load((SCENARIO_DIR / "tangent_irregularity.yaml").read_text())[
        "irregularity"
    ]
    path = _scenario(tmp, irregularity=dict(irregularity, scale=0.1))
    out = tmp / "out"
    argv = ["simulate", str(path), "--out", str(out), "--duration", f"{DURATION}", "--csv"]
    return main(argv), out, argv


def test_simulate_writes_every_file(run, capsys):
    code, out, _ = run
    assert code == 0
    for name in OUTPUTS:
        assert (out / name).stat().st_size > 0, name
    for name in OUTPUTS:
        if name.endswith(".png"):
            assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUTS)  # no temporaries left


def test_summary_has_the_required_keys_types_and_sane_values(run):
    _, out, _ = run
    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS == REQUIRED_KEYS
    assert list(summary)[: len(REQUIRED_KEYS)] == list(REQUIRED_KEYS)
    lateral = summary["wheelset_lateral_displacement_max_mm"]
    assert isinstance(lateral, list) and len(lateral) == 4
    assert all(isinstance(v, float) and 0.0 <= v < 15.0 for v in lateral)
    for key in ("wheel_lateral_force_max_kN", "wheel_vertical_force_max_kN"):
        assert list(summary[key]) == WHEELS
        assert all(isinstance(v, float) and math.isfinite(v) for v in summary[key].values())
    assert summary["curve_outer_side"] is None  # tangent
    assert isinstance(summary["hunting_detected"], bool) and not summary["hunting_detected"]
    for key in REQUIRED_KEYS:
        if key not in ("wheelset_lateral_displacement_max_mm", "curve_outer_side",
                       "hunting_detected") and not key.startswith("wheel_"):  # fmt: skip
            assert isinstance(summary[key], float), key
    q0 = summary["static_wheel_load_kN"]
    assert q0 == pytest.approx(9.81 * (40560 + 2 * 3175 + 4 * 1900) / 8 / 1e3, rel=1e-3)
    for value in summary["wheel_vertical_force_max_kN"].values():
        assert q0 <= value < 1.5 * q0
    assert 0.0 < summary["derailment_quotient_max"] < 0.8
    assert summary["derailment_quotient_max_2m"] <= summary["derailment_quotient_max"]
    assert 0.0 < summary["unloading_ratio_max"] < 0.6
    assert 0.0 < summary["axle_lateral_force_sum_max_kN"] < summary["prudhomme_limit_kN"]
    # Prud'homme: 10 + 2 Q0 / 3 kN
    assert summary["prudhomme_limit_kN"] == pytest.approx(10.0 + 2.0 * q0 / 3.0, rel=1e-3)
    peak = summary["frame_lateral_accel_peak_ms2"]
    assert 0.0 < summary["frame_lateral_accel_peak_filtered_ms2"] <= peak < 50.0
    assert 0.0 < summary["sperling_lateral"] < 5.0 and 0.0 < summary["sperling_vertical"] < 5.0
    assert summary["simulated_s"] == pytest.approx(DURATION)
    assert summary["wall_s"] > 0.0 and summary["speed_kmh"] == pytest.approx(160.0)
    assert summary["vehicle"] == "chinese_passenger_car"


def test_running_stability_keys_of_a_run_shorter_than_100_m(run):
    """1.5 s at 160 km/h is 67 m of track: no 100 m r.m.s. (null, not NaN), the passenger car's
    hunting verdict is the peak-count rule's."""
    _, out, _ = run
    text = (out / "summary.json").read_text()
    assert "NaN" not in text
    summary = json.loads(text)
    assert summary["track_shift_force_rms_max_kN"] is None
    assert summary["track_shift_force_rms_max_per_wheelset_kN"] == [None] * 4
    assert summary["hunting_detected_track_shift_force"] is None
    assert summary["instability_frequency_hz"] is None
    assert all(0.5 <= f <= 10.0 for f in summary["instability_frequency_per_wheelset_hz"])
    assert summary["prudhomme_alpha"] == 1.0
    limit = summary["track_shift_force_rms_limit_kN"]
    assert limit == pytest.approx(summary["prudhomme_limit_kN"] / 2.0, abs=1e-3)
    assert summary["hunting_criterion"] == "frame_acceleration"
    assert summary["hunting_detected"] is summary["hunting_detected_frame_acceleration"] is False


def test_run_record_timeseries_and_resolved_scenario(run):
    _, out, argv = run
    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "ok" and record["vtenv_version"] == __version__
    assert record["command"].startswith("vtenv simulate ") and record["argv"][1:] == argv
    assert record["seeds"] == {"irregularity": 1}
    assert {"hostname", "platform", "python", "numpy", "numba"} <= set(record["machine"])
    assert record["created_utc"].endswith("Z")
    assert record["step"] == {"dt_s": 1e-4, "governing": "given", "rule": "dt_s given",
                              "bounds": {}}  # fmt: skip
    resolved = yaml.safe_load((out / "scenario_resolved.yaml").read_text())
    assert resolved["duration_s"] == DURATION and resolved["speed_kmh"] == 160
    assert resolved["irregularity"]["seed"] == 1 and resolved["dt_s"] == 1e-4
    again = load_scenario(out / "scenario_resolved.yaml")  # reruns the same scenario
    assert again == load_simulation_scenario(argv[1], DURATION)

    data = np.load(out / "timeseries.npz")  # no pickle needed
    n = data["t"].size
    assert n == round(DURATION * 500)
    assert data["q"].shape == data["qd"].shape == data["acc"].shape == (n, 35)
    assert data["wheel"].shape[:2] == (n, 8) and data["damper_force"].shape == (n, 4)
    assert list(data["wheel_names"]) == WHEELS and data["dof_names"][15] == "wheelset1.lateral"
    assert data["wheelset_lateral_m"].shape == (n, 4)
    assert data["wheel_Y_N"].shape == data["wheel_Q_N"].shape == (n, 8)
    assert data["frame_lateral_acc_ms2"].shape == (n, 2)
    assert data["carbody_lateral_acc_ms2"].shape == data["carbody_vertical_acc_ms2"].shape == (n,)
    np.testing.assert_array_equal(data["wheelset_lateral_m"][:, 0], data["q"][:, 15])

    rows = list(csv.reader(io.StringIO((out / "timeseries.csv").read_text())))
    header = rows[0]
    assert len(rows) == n + 1 and len(set(header)) == len(header)
    for column in ("t_s", "s_m", "wheelset1_lateral_mm", "Y_1L_kN", "Q_4R_kN", "YQ_2R",
                   "frame2_lateral_acc_ms2", "carbody_vertical_acc_ms2"):  # fmt: skip
        assert column in header
    q = np.array([float(r[header.index("Q_1L_kN")]) for r in rows[1:]])
    np.testing.assert_allclose(q, data["wheel_Q_N"][:, 0] * 1e-3, rtol=1e-8)


def _fails_cleanly(tmp_path, capsys, path, *extra) -> str:
    out = tmp_path / "never"
    assert main(["simulate", str(path), "--out", str(out), *extra]) == 2
    assert not out.exists()
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("vtenv simulate: error:")
    return err


def test_bad_scenarios_exit_2_and_write_nothing(tmp_path, capsys):
    err = _fails_cleanly(tmp_path, capsys, _scenario(tmp_path, "unknown", sped_kmh=10))
    assert "sped_kmh" in err
    err = _fails_cleanly(tmp_path, capsys, _scenario(tmp_path, "zero", speed_kmh=0))
    assert "speed_kmh" in err
    sections = {"model": "rigid", "design": "sections",
                "sections": [{"kind": "tangent", "length_m": 100.0}]}  # fmt: skip
    err = _fails_cleanly(tmp_path, capsys, _scenario(tmp_path, "long", track=sections))
    assert "designed track is 0..100.0 m" in err
    short = _scenario(tmp_path, "fits", track=dict(sections, start_m=20.0), duration_s=0.5)
    err = _fails_cleanly(tmp_path, capsys, short, "--duration", "5")  # fits, but not for 5 s
    assert "--duration 5" in err and "designed track" in err
    _fails_cleanly(tmp_path, capsys, tmp_path / "missing.yaml")
    assert "10 records" in _fails_cleanly(tmp_path, capsys, short, "--duration", "0.001")
    assert main(["simulate", str(short), "--out", str(tmp_path / "x"), "--duration", "0"]) == 2
    assert not (tmp_path / "x").exists()


def test_diverging_run_exits_3_and_writes_only_run_json(tmp_path, capsys):
    # a 5 kg wheelset on Hertz contact: far too stiff for the 1e-4 s step (diverges at once)
    light = {"wheelset": {"mass": 5.0, "roll_inertia": 1.0, "yaw_inertia": 1.0,
                          "pitch_inertia": 1.0}}  # fmt: skip
    path = _scenario(
        tmp_path, "light", vehicle_overrides=light, irregularity={"spectrum": None},
        initial={"wheelset_lateral_mm": 4.0}, duration_s=2.0,
    )  # fmt: skip
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("{}")  # from an earlier run: must not survive
    assert main(["simulate", str(path), "--out", str(out), "--quiet"]) == 3
    assert sorted(p.name for p in out.iterdir()) == ["run.json"]
    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "diverged" and "diverged at t =" in record["error"]
    assert "diverged" in capsys.readouterr().err


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_bar_only_on_a_terminal_and_after_the_delay():
    stream = _Terminal()
    bar = ProgressBar("run", stream=stream, delay=0.0)
    bar(5.0, 10.0)
    bar(10.0, 10.0)
    bar.close()
    text = stream.getvalue()
    assert "100.0%" in text and "#" * 30 in text and text.endswith("\n")
    quiet = io.StringIO()  # not a terminal
    bar = ProgressBar("run", stream=quiet, delay=0.0)
    bar(10.0, 10.0)
    bar.close()
    assert quiet.getvalue() == ""
    late = _Terminal()
    bar = ProgressBar("run", stream=late, delay=60.0)  # short runs stay silent
    bar(10.0, 10.0)
    assert late.getvalue() == ""


@pytest.mark.parametrize("model", ["rigid", "lumped", "flexible"])
def test_the_scenario_track_model_reaches_the_simulation(model):
    """``track.model`` selects the coupled track (flexible by default) and its spec; the start
    state is evaluated after the scenario's initial shifts (the creep state included)."""
    import dataclasses

    from vtenv.config.scenario import TrackConfig, build

    scenario = load_scenario(SCENARIO_DIR / "paper_curve_R1000.yaml")
    assert TrackConfig().model == "flexible"
    sim = build(dataclasses.replace(scenario, track=dataclasses.replace(scenario.track,
                                                                         model=model)))  # fmt: skip
    assert sim.track == model and sim.track_spec == scenario.track.spec
    if model != "rigid":
        assert np.max(np.abs(sim.rail_motion[:, 1])) > 1e-4  # the rails sag under the wheels
