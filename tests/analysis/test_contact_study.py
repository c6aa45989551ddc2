"""The contact study as library code (vtenv.analysis.contact_study): the numbers of
``vtenv contact`` from Python, the flange-climb shift against its definition, bad input."""

from __future__ import annotations

import csv
import io
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from vtenv.analysis import contact_figures
from vtenv.analysis.contact_study import (
    CLIMB_ANGLE_TOLERANCE,
    ContactJob,
    compute_contact,
    contact_files,
    flange_climb_shift,
    flange_contact_onset,
    run_contact,
)
from vtenv.cli import main
from vtenv.errors import InputError

CONE = ContactJob("cone:0.05", "UIC60", "1/40", roll="zero", range_mm=8.0, step_mm=0.1)


@pytest.fixture(scope="module")
def cone():
    return compute_contact(CONE)


def test_a_cone_without_roll_has_its_slope_as_conicity_and_no_flange(cone):
    """Oracle: a cone of slope k with the roll held at zero has delta r = 2 k y exactly, so
    lambda_e = k at every amplitude; it has no flange to reach or climb."""
    y = cone.table.lateral
    assert np.allclose(cone.table.rolling_radius_difference, 2 * 0.05 * y, rtol=0, atol=1e-9)
    assert cone.amplitudes[0] == pytest.approx(0.5e-3) and cone.amplitudes[-1] == pytest.approx(
        8e-3
    )
    assert np.allclose(cone.conicity, 0.05, rtol=1e-3, atol=0)
    assert cone.conicity_at(3e-3) == pytest.approx(0.05, rel=1e-3)
    assert cone.conicity_at(9e-3) is None  # beyond the table
    assert cone.flange_climb is None and cone.flange_onset is None


def test_the_study_from_python_writes_what_the_command_writes(cone, tmp_path):
    by_command = tmp_path / "command"
    assert main([*CONE.command(by_command)[1:]]) == 0
    by_python = tmp_path / "python"
    result = run_contact(CONE, by_python, CONE.command(by_python))
    for name in ("geometry.csv", "conicity.csv"):
        assert (by_command / name).read_bytes() == (by_python / name).read_bytes(), name
    rows = list(csv.DictReader(io.StringIO((by_python / "conicity.csv").read_text())))
    assert [float(r["equivalent_conicity"]) for r in rows] == pytest.approx(list(cone.conicity))
    summary = json.loads((by_command / "summary.json").read_text())
    assert summary["equivalent_conicity_3mm"] == pytest.approx(result.conicity_at(3e-3), rel=1e-12)
    assert summary["flange_climb_mm"] is None


def test_the_files_and_figures_are_made_in_memory(cone):
    files = contact_files(cone, ["python"])
    assert set(files) == {"geometry.csv", "conicity.csv", "summary.json", "geometry.png",
                          "conicity.png", "contact_points.png"}  # fmt: skip
    assert all(files[n].startswith(b"\x89PNG") for n in files if n.endswith(".png"))
    assert contact_figures.conicity_png(cone, "cone").startswith(b"\x89PNG")


def _synthetic(angles_left: np.ndarray, flange_deg: float):
    """A wheel whose flange (lateral < 0) is steepest at ``flange_deg`` and a table whose left
    contact angle runs through ``angles_left`` for y >= 0 (the right side mirrored)."""
    lateral = np.linspace(-0.03, 0.03, 61)
    slope = np.where(lateral < 0, -np.tan(np.radians(flange_deg)) * (-lateral / 0.03), -0.05)
    pair = SimpleNamespace(wheel=SimpleNamespace(lateral=lateral, slope=slope))
    y = np.linspace(0.0, 0.01, angles_left.size)
    y = np.concatenate([-y[:0:-1], y])
    left = np.concatenate([np.full(angles_left.size - 1, 0.05), angles_left])
    table = SimpleNamespace(lateral=y, contact_angle_left=left, contact_angle_right=left[::-1])
    return pair, table


def test_the_flange_climb_shift_is_the_first_shift_at_the_steepest_flange_angle():
    """By its definition: the smallest |y| whose contact angle is within 1 deg of the flange's
    steepest angle (70 deg here); the flange contact onset is the first above 45 deg."""
    angles = np.radians(np.linspace(2.0, 80.0, 101))
    pair, table = _synthetic(angles, 70.0)
    y = np.linspace(0.0, 0.01, 101)
    expected = y[np.argmax(angles >= np.radians(70.0) - CLIMB_ANGLE_TOLERANCE)]
    assert flange_climb_shift(pair, table) == pytest.approx(expected, abs=1e-15)
    assert flange_contact_onset(table) == pytest.approx(y[np.argmax(angles > math.radians(45))])
    low = np.radians(np.linspace(2.0, 60.0, 101))  # never reaches the steepest angle
    assert flange_climb_shift(*_synthetic(low, 70.0)) is None
    assert flange_climb_shift(*_synthetic(angles, 30.0)) is None  # no flange steeper than 45


@pytest.mark.parametrize(
    ("change", "option"),
    [
        ({"back_to_back": 1.5}, "--back-to-back"),
        ({"step_mm": 6.0}, "--step-mm"),
        ({"roll": "half"}, "--roll"),
        ({"wheel": "NoSuchWheel"}, "--wheel"),
        ({"inclination": "1:2"}, "--inclination"),
    ],
)
def test_bad_input_from_python_names_the_option(change, option):
    job = ContactJob(**{**CONE.__dict__, **change})
    with pytest.raises(InputError, match=f"argument {option} "):
        compute_contact(job)
