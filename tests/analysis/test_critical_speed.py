"""Critical-speed search: the bisection on synthetic stability functions, and one real check."""

from __future__ import annotations

import json
import math

import pytest

from vtenv.analysis import critical_speed as CS
from vtenv.analysis.figures import critical_speed_png


def _synthetic(critical: float, calls: list | None = None):
    """A stability function with a sharp boundary: limit cycle of 1 mm + 0.1 mm per km/h above."""

    def evaluate(speed: float) -> CS.Trial:
        if calls is not None:
            calls.append(speed)
        hunting = speed >= critical
        amplitude = 1.0 + 0.1 * (speed - critical) if hunting else 1e-3
        return CS.Trial(speed, hunting, amplitude, frequency_hz=2.0 if hunting else None)

    return evaluate


@pytest.mark.parametrize("critical", [100.5, 151.3, 223.4, 499.0])
def test_bisection_brackets_the_boundary_within_the_tolerance(critical):
    calls = []
    status, stable, hunting, trials = CS.bisect_critical_speed(
        _synthetic(critical, calls), 100.0, 500.0, 2.0
    )
    assert status == "bracketed"
    assert stable < critical <= hunting and hunting - stable <= 2.0
    assert calls[:2] == [500.0, 100.0]  # high end first, then low end
    assert len(trials) == len(calls) == 2 + math.ceil(math.log2(400.0 / 2.0))  # 10
    assert all(t.hunting == (t.speed_kmh >= critical) for t in trials)


def test_bisection_outside_the_range():
    status, stable, hunting, trials = CS.bisect_critical_speed(_synthetic(600.0), 100, 500, 2)
    assert (status, stable, hunting, len(trials)) == ("above_high", 500.0, None, 1)
    status, stable, hunting, trials = CS.bisect_critical_speed(_synthetic(50.0), 100, 500, 2)
    assert (status, stable, hunting, len(trials)) == ("below_low", None, 100.0, 2)


@pytest.mark.parametrize(
    "low, high, tolerance", [(300.0, 100.0, 2.0), (100.0, 100.0, 2.0), (0.0, 100.0, 1.0),
                             (100.0, 200.0, 0.0), (100.0, math.inf, 1.0)]
)  # fmt: skip
def test_bisection_rejects_bad_ranges(low, high, tolerance):
    with pytest.raises(ValueError):
        CS.bisect_critical_speed(_synthetic(150.0), low, high, tolerance)


def test_critical_speed_result_from_synthetic_trials(monkeypatch):
    """critical_speed() assembles the result (midpoint, limit cycle of the lowest hunting speed)
    and it serialises and plots; the trials are synthetic (no simulation is run)."""
    from vtenv.config.loader import read_yaml
    from vtenv.config.scenario import VEHICLE_DIR
    from vtenv.physics.vehicle.params import vehicle_from_dict

    synthetic = _synthetic(187.0)
    monkeypatch.setattr(CS, "hunting_trial", lambda vehicle, speed, **kw: synthetic(speed))
    vehicle = vehicle_from_dict(read_yaml(VEHICLE_DIR / "manchester_vehicle1.yaml"))
    seen = []
    result = CS.critical_speed(vehicle, on_trial=seen.append)
    assert result.status == "bracketed" and len(seen) == len(result.trials) == 10
    assert result.critical_speed_kmh == pytest.approx(
        0.5 * (result.stable_kmh + result.hunting_kmh)
    )
    assert abs(result.critical_speed_kmh - 187.0) <= 1.0
    assert result.limit_cycle_amplitude_mm == pytest.approx(1.0 + 0.1 * (result.hunting_kmh - 187))
    assert result.limit_cycle_frequency_hz == 2.0
    data = json.loads(json.dumps(result.to_dict()))
    assert data["vehicle"] == "manchester_vehicle1" and len(data["trials"]) == 10
    assert "bisection" in data["method"] and "187" not in result.describe().split("(")[0]
    assert critical_speed_png(result)[:4] == b"\x89PNG"


@pytest.mark.slow
def test_manchester_vehicle_critical_speed_is_between_100_and_300_kmh():
    from vtenv.cli import resolve_vehicle

    vehicle, contact, dt, _ = resolve_vehicle("manchester_vehicle1")
    result = CS.critical_speed(
        vehicle, contact=contact, dt=dt, low_kmh=100.0, high_kmh=300.0, tolerance_kmh=10.0
    )
    assert result.status == "bracketed"
    assert 100.0 < result.critical_speed_kmh < 300.0
    assert result.limit_cycle_amplitude_mm > CS.THRESHOLD_MM
    assert 0.5 < result.limit_cycle_frequency_hz < 15.0


def test_a_scenarios_auto_step_gives_the_step_rules_step_and_a_wagon_a_clear_error():
    from vtenv.analysis.critical_speed import new_simulation
    from vtenv.config.loader import read_yaml
    from vtenv.config.scenario import VEHICLE_DIR
    from vtenv.physics.freight.params import wagon_from_dict
    from vtenv.physics.step_rule import choose_step
    from vtenv.physics.vehicle.params import vehicle_from_dict

    car = vehicle_from_dict(read_yaml(VEHICLE_DIR / "high_speed_car.yaml"))
    sim = new_simulation(car, 300 / 3.6, dt="auto")
    assert sim.dt == choose_step(new_simulation(car, 300 / 3.6), 500.0).dt_s
    assert sim.step_choice.governing != "given"
    wagon = wagon_from_dict(read_yaml(VEHICLE_DIR / "c62_loaded.yaml"))
    with pytest.raises(ValueError, match="dt_s = 'auto': the step rule covers the passenger"):
        new_simulation(wagon, 60 / 3.6, dt="auto")
