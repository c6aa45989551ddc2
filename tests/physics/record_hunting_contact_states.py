"""Record wheel-rail contact inputs from passive hunting runs, for the contact-search property test.

The passive car at 400 km/h hunts flange to flange on every track model (issue 12). Each physics
step of a run gives eight wheels' contact inputs: the wheelset's lateral, vertical, roll and yaw
and the rail's lateral, vertical and roll under the wheel (its own motion plus the irregularity),
exactly what the vehicle kernel hands the contact search. A sample of them, weighted towards the
largest lateral excursions (flange contact) and towards the instants the wheel load changes
fastest, is written to ``data/hunting_contact_states.npz``:

    python tests/physics/record_hunting_contact_states.py

(only on purpose: the test reads the stored file, so that it checks the search on the same
states on every machine; the file records the commit it came from).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import gymnasium as gym
import numpy as np

import vtenv  # noqa: F401  (registers the env)
from vtenv.physics.contact import layout as CL
from vtenv.physics.track import irregularity as IR
from vtenv.physics.vehicle import layout as V
from vtenv.physics.vehicle import model as M

DATA = Path(__file__).resolve().parent / "data" / "hunting_contact_states.npz"
TRACKS = ("rigid", "lumped", "flexible")
SEED = 100_001
STEPS = 30_000  # 3 s at 1e-4 s, after the 1 s the env's reset already ran up to speed
KEEP = 3_000  # states kept per track and side


def record(track: str) -> dict[str, np.ndarray]:
    env = gym.make("vtenv/YawDamper-v0", track=track, speed_kmh=400.0, episode_length_s=6.0)
    env.reset(seed=SEED)
    sim = env.unwrapped.sim
    bodies = sim._model[0]
    i_s0, i_ds, irr = sim._model[7], sim._model[8], sim._model[9]
    out = np.zeros(IR.IRR_SIZE)
    rows = []
    for _ in range(STEPS):
        sim.advance(1)
        for w_index, body in enumerate(V.WHEELSETS):
            s_w = sim.position + bodies[body, M.BODY_X]
            IR.irregularity_at(s_w, i_s0, i_ds, irr, out)
            q = sim.q
            for side_index, side in enumerate((1.0, -1.0)):
                wheel = 2 * w_index + side_index
                own = sim.rail_motion[wheel]
                row_z = IR.IRR_VERTICAL_LEFT if side_index == 0 else IR.IRR_VERTICAL_RIGHT
                row_y = IR.IRR_LATERAL_LEFT if side_index == 0 else IR.IRR_LATERAL_RIGHT
                rail = (out[row_y] + own[CL.RS_LATERAL], out[row_z] + own[CL.RS_VERTICAL],
                        own[CL.RS_ROLL])  # fmt: skip
                pose = tuple(q[V.dof(body, c)] for c in (V.LATERAL, V.VERTICAL, V.ROLL, V.YAW))
                rows.append((side, *pose, *rail, sim.wheel_out[wheel, M.WO_VERTICAL_FORCE]))
    env.close()
    table = np.array(rows)
    result = {}
    rng = np.random.default_rng(0)
    for side in (1.0, -1.0):
        mine = table[table[:, 0] == side]
        # a third the largest outward excursions, a third the fastest load changes, a third at
        # random
        outward = np.argsort(-side * mine[:, 1])[: KEEP // 3]
        load_rate = np.abs(np.diff(mine[:, 8], prepend=mine[0, 8]))
        fastest = np.argsort(-load_rate)[: KEEP // 3]
        chosen = np.unique(np.concatenate([outward, fastest]))
        rest = np.setdiff1d(np.arange(mine.shape[0]), chosen)
        chosen = np.concatenate([chosen, rng.choice(rest, KEEP - chosen.size, replace=False)])
        result[f"{track}/{'left' if side > 0 else 'right'}"] = mine[np.sort(chosen), 1:8]
    return result


def main() -> None:
    arrays: dict[str, np.ndarray] = {}
    for track in TRACKS:
        arrays.update(record(track))
        print(track, {k: v.shape for k, v in arrays.items() if k.startswith(track)})
    commit = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True,
                            text=True, cwd=DATA.parent).stdout.strip()  # fmt: skip
    DATA.parent.mkdir(exist_ok=True)
    np.savez_compressed(DATA, commit=np.array(commit), **arrays)
    print("wrote", DATA)


if __name__ == "__main__":
    main()
