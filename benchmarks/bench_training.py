"""Training cost of the shipped yaw-damper policy: wall time and env steps to shipped quality.

Reads a ``vtenv train`` run directory (default: the shipped policy
``agents/policies/ppo_yaw_damper``, whose ``run.json`` and ``evaluations.json`` are the ones of
the run that produced it) and reports

* the whole run: env steps, wall time (validations included), env steps per second;
* the validation curve (held-out validation seeds, 10 s at 400 km/h);
* *to shipped quality*: the first validation at which the policy met the shipped-quality bar --
  no hunting episode and wheel lateral force r.m.s. below ``--passive-y-rms-kn`` (passive on the
  validation seeds) -- with its env steps and the wall time at that point.

With ``--train`` it first trains the experiment from scratch (``vtenv train EXPERIMENT --out
DIR``, the documented command) and reports that run instead.

    python benchmarks/bench_training.py [--run DIR] [--train [--experiment YAML] [--out DIR]]

Writes ``benchmarks/results/training.json``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import table, write  # noqa: E402

SHIPPED = ROOT / "agents" / "policies" / "ppo_yaw_damper"
#: Passive on the validation seeds 50000-50002 (10 s, 400 km/h, rigid track): the wheel lateral
#: force r.m.s. of ``vtenv evaluate --baseline passive --seed-start 50000 --episodes 3`` (17.80 kN;
#: frame acceleration r.m.s. 7.51 m/s^2, all 3 episodes hunting).
PASSIVE_VALIDATION_Y_RMS_KN = 17.80


def shipped_quality(row: dict, passive_y_rms_kn: float) -> bool:
    return row["hunting_share"] == 0.0 and row["lateral_force_rms_kN"] < passive_y_rms_kn


def report(run: Path, passive_y_rms_kn: float) -> dict:
    info = json.loads((run / "run.json").read_text())
    curve = json.loads((run / "evaluations.json").read_text())
    first = next((r for r in curve if shipped_quality(r, passive_y_rms_kn)), None)
    return {
        "run": str(run),
        "command": info.get("command"),
        "algo": info.get("algo"),
        "seed": info.get("seed"),
        "env_steps": info.get("env_steps"),
        "wall_time_s": info.get("wall_time_s"),
        "env_steps_per_s": info.get("env_steps_per_s"),
        "versions": info.get("versions"),
        "trained_on_cpus": info.get("machine"),
        "passive_validation_y_rms_kn": passive_y_rms_kn,
        "to_shipped_quality": None
        if first is None
        else {"env_steps": first["timesteps"], "wall_time_s": first["wall_s"]},
        "validation_curve": curve,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", type=Path, default=SHIPPED, help="run directory to report")
    parser.add_argument("--train", action="store_true", help="train from scratch first")
    parser.add_argument("--experiment", default="configs/experiments/ppo_yaw_damper.yaml")
    parser.add_argument("--out", type=Path, default=None, help="run directory of --train")
    parser.add_argument("--passive-y-rms-kn", type=float, default=PASSIVE_VALIDATION_Y_RMS_KN)
    args = parser.parse_args(argv)
    run = args.run
    if args.train:
        run = args.out or Path(tempfile.mkdtemp(prefix="vtenv-bench-train-")) / "run"
        vtenv = Path(sys.executable).parent / "vtenv"
        cmd = [str(vtenv), "train", args.experiment, "--out", str(run)]
        subprocess.run(cmd, check=True, cwd=ROOT)
    data = report(run, args.passive_y_rms_kn)
    rows = [
        {
            "steps": r["timesteps"],
            "wall": r["wall_s"],
            "ret": r["mean_return"],
            "hunt": r["hunting_share"],
            "y": r["lateral_force_rms_kN"],
            "acc": r["frame_accel_rms_ms2"],
            "f": r["actuator_force_rms_kN"],
        }
        for r in data["validation_curve"]
    ]
    columns = [("steps", "env steps", "d"), ("wall", "wall (s)", ".0f"),
               ("ret", "return", ".1f"), ("hunt", "hunting share", ".2f"),
               ("y", "Y rms (kN)", ".2f"), ("acc", "frame acc rms", ".2f"),
               ("f", "actuator F rms (kN)", ".2f")]  # fmt: skip
    print(table(rows, columns))
    print(
        f"\n{data['algo']} seed {data['seed']}: {data['env_steps']} env steps in "
        f"{data['wall_time_s']:.0f} s ({data['env_steps_per_s']:.0f} steps/s, validations "
        "included)"
    )
    q = data["to_shipped_quality"]
    print(
        "shipped quality (no hunting, Y rms below passive) first reached at "
        + (f"{q['env_steps']} env steps, {q['wall_time_s']:.0f} s" if q else "no validation")
    )
    print(f"wrote {write('training', data)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
