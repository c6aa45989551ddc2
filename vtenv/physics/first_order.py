"""The simulation's equations as a first-order system, for linearisation and cross-checks.

:func:`first_order_rhs` wraps the integrator's own ``vehicle_forces`` kernel (Python per
evaluation); :func:`reference_run` integrates it with scipy's DOP853. Both are importable from
:mod:`vtenv.physics.simulator` too."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from vtenv.physics.contact import layout as CL
from vtenv.physics.track import flexible as FT
from vtenv.physics.vehicle import layout as V
from vtenv.physics.vehicle import model as M

if TYPE_CHECKING:
    from vtenv.physics.simulator import Simulation


def first_order_rhs(sim: Simulation, caller: str = "first_order_rhs"):
    """The simulation's equations as a first-order system y' = f(t, y), y = (q, qd, yaw-damper
    strokes), with the rigid track and steady creep; returns (f, y0 at the current state).

    The same vehicle_forces kernel as the integrator (Python per evaluation: for cross-checks
    and linearisation, not for running). Raises ValueError naming ``caller`` for what it cannot
    express smoothly: a flexible or lumped track, friction elements, creep relaxation.
    """
    from vtenv.physics.vehicle.model import vehicle_forces

    if sim.track != "rigid":
        raise ValueError(f"{caller}: rigid track only (this simulation has {sim.track!r})")
    if sim.tables.n_internal != V.N_YAW_DAMPERS:
        raise ValueError(
            f"{caller}: no friction elements (this car has body_support: its Coulomb "
            "friction's return mapping is not a smooth right-hand side)"
        )
    if sim.contact.relaxation:
        raise ValueError(
            f"{caller}: steady creep only (the simulation's contact has relaxation=True; "
            "use ContactModel(relaxation=False))"
        )
    (bodies, elements, dv, dfv, d_s0, d_ds, design, i_s0, i_ds, irr, wheel, wheel_meta, rail,
     rail_meta, cp, klr, knu, kval, ksl, mass) = sim._model  # fmt: skip
    rail_motion = np.zeros((V.N_WHEELS, CL.RS_STATE_SIZE))
    rail_loads = np.zeros((V.N_WHEELS, FT.RAIL_LOAD_SIZE))
    creep_state = np.zeros((V.N_WHEELS, CL.MAX_PATCHES, CL.CREEP_STATE_SIZE))
    n, nd = V.N_DOF, V.N_YAW_DAMPERS
    force = np.zeros(n)
    rate = np.zeros(nd)
    dforce = np.zeros(nd)
    wheel_out = np.zeros((V.N_WHEELS, M.WO_COLUMNS))
    passive = 1.0 if sim.passive_yaw_dampers else 0.0
    time0, position0, speed = sim.time, sim.position, sim.speed
    active = sim.active_force.copy()

    def rhs(t, y):
        q, qd, damper = y[:n], y[n : 2 * n], y[2 * n :].copy()
        s = position0 + speed * (t - time0)
        vehicle_forces(q, qd, damper, active, passive, s, speed, bodies, elements,
                       dv, dfv, d_s0, d_ds, design, i_s0, i_ds, irr, wheel, wheel_meta, rail,
                       rail_meta, cp, klr, knu, kval, ksl, rail_motion, force, rate, dforce,
                       wheel_out, rail_loads, creep_state, sim._steady, *sim._work)  # fmt: skip
        return np.concatenate([qd, force / mass, rate])

    return rhs, np.concatenate([sim.q, sim.qd, sim.damper_state])


def reference_run(sim: Simulation, duration: float, rtol: float = 1e-9, atol: float = 1e-12):
    """Integrate the same equations with scipy's DOP853 from the simulation's current state.

    A cross-check of Zhai's method for tests (slow: Python per evaluation). Returns
    (q, qd) at ``sim.time + duration``; ``sim`` is left unchanged.
    """
    from scipy.integrate import solve_ivp

    rhs, y0 = first_order_rhs(sim, "reference_run")
    n = V.N_DOF
    out = solve_ivp(rhs, (sim.time, sim.time + duration), y0, method="DOP853", rtol=rtol,
                    atol=atol)  # fmt: skip
    if not out.success:
        raise RuntimeError(f"reference integration failed: {out.message}")
    return out.y[:n, -1], out.y[n : 2 * n, -1]
