"""The integration step a model needs, from the model's own frequencies (issue 16).

Zhai's explicit two-step method (solver.py, psi = phi = 0.5) on a mode x'' + 2 zeta omega x' +
omega^2 x = 0 is stable for omega dt < 2 undamped, and for a damping rate lambda = c / m alone
(x'' = -lambda x') for lambda dt <= 1 (its amplification matrix: spectral radius 1 at
lambda dt = 1, 1.69 at 1.5; tests/physics/test_step_rule.py). The rule takes the largest of
:data:`CANDIDATE_STEPS_S` (divisors of 1 ms, so the env's 1 kHz actuator updates and the usual
record rates stay whole numbers of steps) that keeps

* every **resolved oscillation** at ``omega dt <= RESOLVED_OMEGA_DT`` (0.3: about 20 steps a
  period, the accuracy bound): the wheelset's bounce on its two Hertz contacts (182 Hz on the
  Chinese passenger car, 206 Hz on the high-speed car) and the suspension, each coordinate's own
  stiffness over its mass ``sqrt(-dF_k/dq_k / M_k)`` at the static equilibrium; on the lumped
  track also its own modes and the **wheel-on-rail mode** (one wheel's contact stiffness between
  half the wheelset mass and the lumped rail mass, ~400 Hz), which carry the contact forces;
* every **damping rate** ``lambda_k = -dF_k/dqd_k / M_k`` at ``lambda dt <= DAMPING_RATE_DT``
  (0.6, well inside the stability bound): the creep damping at the run's speed (a wheelset's
  spin and yaw: proportional to 1 / V, so it sets the step only at low speed: 1e-4 s at
  20 km/h) and the suspension dampers;
* on the flexible track, its highest mode (the rail's top mode plus its pads, ~1.46 kHz) and the
  wheel-on-rail mode with the rail's instantaneous mass at the load (1 / head mobility, ~1.3 kHz)
  at ``omega dt <= TRACK_OMEGA_DT`` (1.0, half Zhai's undamped bound: the flexible track
  diverges at 1.25e-4 s, omega dt = 1.04 on its wheel-on-rail mode, damped and coupled). These
  are the modal basis's top end, no better resolved by the 1e-4 s reference (omega dt ~0.9):
  a stability bound, not an accuracy one.

Why 0.3: on the passenger car's 10 s trunk-line tangent (rigid track), the peak wheel forces at
5e-4 s (omega dt = 0.57 on the Hertz bounce) are 6.7 % (lateral) and 4.4 % (vertical) below the
1e-4 s reference, at 2.5e-4 s (0.29) 1.1 % and 0.1 %; on the lumped track 2e-4 s (omega dt 0.5
on its wheel-on-rail mode) is 3.8 % off. The 2 % checks are in tests/physics/test_step_rule.py.

Derivatives are central differences of the simulation's own forces (``Simulation.evaluate``,
steady creep) at its static equilibrium. The creep relaxation is integrated exactly over a step
(contact/wheel.py), so it sets no bound of its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vtenv.physics.vehicle import layout as V

#: Steps the rule chooses from (s), coarsest first: divisors of 1 ms; 1e-4 s is the explicit
#: reference the accuracy tests compare with (tests/physics/test_step_rule.py).
CANDIDATE_STEPS_S = (5.0e-4, 2.5e-4, 2.0e-4, 1.0e-4, 5.0e-5)
RESOLVED_OMEGA_DT = 0.3
DAMPING_RATE_DT = 0.6
TRACK_OMEGA_DT = 1.0
#: Central-difference steps (m or rad; m/s or rad/s).
_DQ = 1.0e-7
_DQD = 1.0e-5


@dataclass(frozen=True)
class StepChoice:
    """The chosen step and why.

    | field | unit | meaning |
    |---|---|---|
    | dt_s | s | the step |
    | governing | - | the bound that chose it (a key of ``bounds``), or "given" |
    | bounds | - | name -> (value, unit, largest step it allows in s) |
    | rule | - | the rule in one line |
    """

    dt_s: float
    governing: str
    bounds: dict = field(default_factory=dict)
    rule: str = ""

    def to_dict(self) -> dict:
        return {
            "dt_s": self.dt_s,
            "governing": self.governing,
            "rule": self.rule,
            "bounds": {
                name: {"value": value, "unit": unit, "max_dt_s": limit}
                for name, (value, unit, limit) in self.bounds.items()
            },
        }


RULE = (
    f"largest of {list(CANDIDATE_STEPS_S)} s with omega dt <= {RESOLVED_OMEGA_DT} (contact, "
    f"suspension, lumped track), damping rate dt <= {DAMPING_RATE_DT} (creep at the run's "
    f"speed, dampers), omega dt <= {TRACK_OMEGA_DT} (flexible track's top and wheel-on-rail "
    "modes)"
)


def given_step(dt: float) -> StepChoice:
    """A step set by the user (``dt_s``): recorded as such."""
    return StepChoice(float(dt), "given", {}, "dt_s given")


def vehicle_bounds(sim) -> dict:
    """Each coordinate's own frequency (Hz) and damping rate (1/s) at the static equilibrium,
    the largest of each kind over the bodies (name -> (value, unit, omega or rate))."""
    q0, qd0 = sim.q.copy(), sim.qd.copy()
    mass = sim.tables.mass
    best_omega, best_rate = (0.0, -1), (0.0, -1)
    wheelset_stiffness = 0.0
    try:
        for k in range(V.N_DOF):
            column = []
            for array, h in ((sim.q, _DQ), (sim.qd, _DQD)):
                values = []
                for sign in (1.0, -1.0):
                    sim.q[:], sim.qd[:] = q0, qd0
                    array[k] += sign * h
                    sim.evaluate()
                    values.append(sim.force[k])
                column.append(-(values[0] - values[1]) / (2.0 * h))
            stiffness, damping = column
            omega = math.sqrt(max(stiffness, 0.0) / mass[k])
            rate = max(damping, 0.0) / mass[k]
            if omega > best_omega[0]:
                best_omega = (omega, k)
            if rate > best_rate[0]:
                best_rate = (rate, k)
            if k == V.dof(V.WHEELSET_1, V.VERTICAL):
                wheelset_stiffness = stiffness
    finally:
        sim.q[:], sim.qd[:] = q0, qd0
        sim.evaluate()
    omega, k = best_omega
    rate, j = best_rate
    return {
        f"oscillation ({V.dof_name(k)})": (omega / (2 * math.pi), "Hz", omega),
        f"damping rate ({V.dof_name(j)})": (rate, "1/s", rate),
        "_wheelset_vertical_stiffness": (wheelset_stiffness, "N/m", 0.0),
    }


#: Wheelset lateral displacements (m) at which the contact's frequencies are taken: centred to
#: past flange contact (the flangeway clearance of S1002 / LMA on UIC60 / CHN60 is 7-10 mm).
FLANGE_SCAN_M = tuple(1.0e-3 * k for k in range(0, 12))


def contact_scan(sim, offsets=FLANGE_SCAN_M) -> tuple[float, float]:
    """The highest frequency (rad/s) of a wheelset on its two contacts over ``offsets``, and the
    offset (m) where it is: at each, the wheelset is seated (vertical and roll such that each
    wheel carries its static load, rigid rails) and the contacts' 3 x 3 stiffness over lateral,
    vertical and roll (central differences of their summed force and roll moment) is set
    against the wheelset's mass and roll inertia. Flange contact is stiffer than the tread
    (a hunting wheelset's flange impacts), which the equilibrium alone would miss."""
    from scipy.optimize import fsolve

    from vtenv.physics.contact import layout as CL

    pair, params, speed = sim.pair, sim.contact_params, sim.speed
    target = float(sim.tables.static_wheel_load)
    z0 = float(sim.tables.static_vertical)
    rail = np.zeros(CL.RS_STATE_SIZE)
    mass = sim.tables.mass
    inertia = np.array([mass[V.dof(V.WHEELSET_1, c)] for c in (V.LATERAL, V.VERTICAL, V.ROLL)])
    coords = (CL.WS_LATERAL, CL.WS_VERTICAL, CL.WS_ROLL)
    outputs = (CL.LOAD_FY, CL.LOAD_FZ, CL.LOAD_MX)

    def wheel_loads(ws):
        return (pair.contact(1.0, speed, ws, rail, params)[1],
                pair.contact(-1.0, speed, ws, rail, params)[1])  # fmt: skip

    def state(y, z, roll):
        ws = np.zeros(CL.WS_STATE_SIZE)
        ws[CL.WS_LATERAL], ws[CL.WS_VERTICAL], ws[CL.WS_ROLL] = y, z, roll
        return ws

    best, where = 0.0, 0.0
    guess = np.array([z0, 0.0])
    for y in offsets:

        def unbalance(x, y=y):
            left, right = wheel_loads(state(y, x[0], x[1]))
            return [left[CL.LOAD_FZ] / target - 1.0, right[CL.LOAD_FZ] / target - 1.0]

        x, _, found, _ = fsolve(unbalance, guess, full_output=True, xtol=1e-12)
        if found != 1 or max(abs(v) for v in unbalance(x)) > 1e-6:
            continue  # past where the wheelset can be seated (flange climbing): scan ends
        guess = x
        seated = state(y, x[0], x[1])
        stiffness = np.empty((3, 3))
        for j, c in enumerate(coords):
            total = []
            for sign in (1.0, -1.0):
                ws = seated.copy()
                ws[c] += sign * _DQ
                left, right = wheel_loads(ws)
                total.append(np.array([left[o] + right[o] for o in outputs]))
            stiffness[:, j] = -(total[0] - total[1]) / (2.0 * _DQ)
        omega2 = np.linalg.eigvals(stiffness / inertia[:, None]).real
        omega = math.sqrt(max(float(np.max(omega2)), 0.0))
        if omega > best:
            best, where = omega, float(y)
    return best, where


def track_bounds(sim, wheel_stiffness: float) -> dict:
    """The track's highest mode and the wheel-on-rail mode (omega in rad/s), for a lumped or
    flexible track; {} on rigid track."""
    if sim.track == "rigid":
        return {}
    from vtenv.physics.vehicle.model import BODY_MASS

    wheelset_mass = float(sim.tables.bodies[V.WHEELSET_1, BODY_MASS])
    if sim.track == "flexible":
        track = sim._flexible
        # unit-mass rail modes: omega_k^2, plus the pads' stiffness spread over the rail
        # (k_pad / (mu a) per unit modal mass), the fastest of the three beams
        p = track.params
        pads = (p.fastener.kh, p.fastener.kv, p.fastener.kr)
        inertia = (p.rail.mass, p.rail.mass, p.rail.polar_inertia)
        top = max(
            float(track.omega2[b, track.layout.modes[b] - 1])
            + pads[b] / (inertia[b] * track.spacing)
            for b in range(3)
        )
        track_omega = math.sqrt(top)
        rail_mass = 1.0 / track.head_mobility()[1]
    else:
        lumped = sim._lumped.params
        m, k = lumped.matrix("mass")[0], lumped.matrix("stiffness")[0]
        track_omega = float(np.sqrt(np.max(np.linalg.eigvals(np.linalg.solve(m, k)).real)))
        rail_mass = float(m[1, 1])
    # one wheel's contact stiffness (half the wheelset's vertical one) between half the
    # wheelset mass and the rail's mass at the load point
    k_wheel = 0.5 * wheel_stiffness
    coupled = math.sqrt(max(k_wheel, 0.0) * (2.0 / wheelset_mass + 1.0 / rail_mass))
    # the lumped track's modes carry its contact forces (resolved); the flexible track's are
    # its modal basis's top end (stability only): module docstring
    kind = "oscillation" if sim.track == "lumped" else "stability"
    return {
        f"{kind} ({sim.track} track top mode)": (track_omega / (2 * math.pi), "Hz", track_omega),
        f"{kind} (wheel-on-rail mode)": (coupled / (2 * math.pi), "Hz", coupled),
    }


def choose_step(sim, record_rate_hz: float | None = None) -> StepChoice:
    """The rule's step for ``sim`` (a built :class:`~vtenv.physics.simulator.Simulation` at its
    static equilibrium and speed); with ``record_rate_hz``, only steps dividing its period."""
    bounds = vehicle_bounds(sim)
    wheel_stiffness = bounds.pop("_wheelset_vertical_stiffness")[0]
    omega, offset = contact_scan(sim)
    name = f"oscillation (wheelset on its contacts, {offset * 1e3:.0f} mm lateral)"
    bounds[name] = (omega / (2 * math.pi), "Hz", omega)
    bounds.update(track_bounds(sim, wheel_stiffness))
    table = {}
    for name, (value, unit, speed) in bounds.items():
        if name.startswith("oscillation"):
            factor = RESOLVED_OMEGA_DT
        elif name.startswith("damping"):
            factor = DAMPING_RATE_DT
        else:
            factor = TRACK_OMEGA_DT
        table[name] = (float(value), unit, factor / speed if speed > 0.0 else math.inf)
    limit = min(entry[2] for entry in table.values())
    governing = min(table, key=lambda name: table[name][2])
    candidates = [
        dt
        for dt in CANDIDATE_STEPS_S
        if record_rate_hz is None or _divides(dt, 1.0 / record_rate_hz)
    ]
    if not candidates:
        raise ValueError(
            f"record_rate_hz = {record_rate_hz}: no step of {list(CANDIDATE_STEPS_S)} s divides "
            "its period; give dt_s"
        )
    dt = next((c for c in candidates if c <= limit), candidates[-1])
    return StepChoice(dt, governing, table, RULE)


def _divides(dt: float, period: float) -> bool:
    n = period / dt
    return abs(n - round(n)) < 1e-6 and round(n) >= 1
