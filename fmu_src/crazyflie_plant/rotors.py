"""The four Crazyflie rotors: their geometry as data, and the body wrench they produce.

Sources: the paper's eq. (13), rpm = 0.2685·PWM + 4070.3, ω = rpm·2π/60 · V/3.7; F_i = k_t ω_i² and
Q_i = k_q ω_i² (Table 1); the body moments of eqs. (6)-(7) with the firmware's motor numbering
(docs/ARCHITECTURE.md).

``ROTORS`` is the one home of the geometry: each rotor's position in the body frame (x forward, y left) in
units of the moment arm d/2, and its spin seen from above. The moments follow from it: τx = Σ y_i·T_i,
τy = −Σ x_i·T_i, and each rotor's drag torque (and the reaction to its acceleration) acts against its spin,
τz = −Σ spin_i·Q_i. With the table below that is
    τx = (d/2)(-T1 - T2 + T3 + T4),  τy = (d/2)(-T1 + T2 + T3 - T4),  τz = -Q1 + Q2 - Q3 + Q4.
"""

from __future__ import annotations

import math
from typing import NamedTuple

RPM_TO_RAD_S = 2.0 * math.pi / 60.0
PWM_MAX = 65535


class Rotor(NamedTuple):
    name: str
    x: int  # position forward, in units of the arm d/2
    y: int  # position left, in units of the arm d/2
    spin: int  # +1 counter-clockwise seen from above, -1 clockwise


ROTORS: tuple[Rotor, ...] = (
    Rotor("M1 front-right", x=1, y=-1, spin=1),
    Rotor("M2 rear-right", x=-1, y=-1, spin=-1),
    Rotor("M3 rear-left", x=-1, y=1, spin=1),
    Rotor("M4 front-left", x=1, y=1, spin=-1),
)


def _signed_sum(signs: list[int], names: list[str]) -> str:
    """'-a1 - a2 + a3 + a4' for signs (-1, -1, 1, 1): the sum as plain adds and subtracts."""
    text = ""
    for sign, name in zip(signs, names, strict=True):
        if sign not in (1, -1):
            raise ValueError(f"rotor geometry sign {sign!r} is not +1 or -1")
        text += ("-" if sign < 0 else "") + name if not text else (" - " if sign < 0 else " + ") + name
    return text


def _compile_wrench() -> dict[str, object]:
    # The wrench runs up to four times per 1 ms substep. Written out from ROTORS as plain adds and
    # subtracts, it costs what a hand-written formula costs (multiplying by ±1 in a loop made each call
    # about 50 % slower) and rounds exactly as the reference trajectories were computed: ((-a - b) + c) + d.
    lift, drag = ["l1", "l2", "l3", "l4"], ["q1", "q2", "q3", "q4"]
    stage = {name: [f"{name}{i}" for i in range(1, 5)] for name in "abcd"}
    roll = _signed_sum([r.y for r in ROTORS], lift)
    pitch = _signed_sum([-r.x for r in ROTORS], lift)
    against_spin = [-r.spin for r in ROTORS]
    source = f"""
def body_wrench(
    l1: float, l2: float, l3: float, l4: float, q1: float, q2: float, q3: float, q4: float,
    force_gain: float, moment_gain: float, drag_gain: float,
) -> tuple[float, float, float, float]:
    \"\"\"{_WRENCH_DOC}\"\"\"
    return (
        force_gain * (l1 + l2 + l3 + l4),
        moment_gain * ({roll}),
        moment_gain * ({pitch}),
        drag_gain * ({_signed_sum(against_spin, drag)}),
    )


def yaw_sums(
    a1: float, a2: float, a3: float, a4: float, b1: float, b2: float, b3: float, b4: float,
    c1: float, c2: float, c3: float, c4: float, d1: float, d2: float, d3: float, d4: float,
) -> tuple[float, float, float, float]:
    \"\"\"{_YAW_DOC}\"\"\"
    return (
        {_signed_sum(against_spin, stage["a"])},
        {_signed_sum(against_spin, stage["b"])},
        {_signed_sum(against_spin, stage["c"])},
        {_signed_sum(against_spin, stage["d"])},
    )
"""
    namespace: dict[str, object] = {}
    exec(compile(source, "<crazyflie_plant.rotors>", "exec"), namespace)
    return namespace


_WRENCH_DOC = """(total thrust N, τx, τy, τz N.m) in the body frame: the one wrench computation of the plant.

    l_i and q_i are the rotors' lift and drag terms: F = force_gain·Σ l_i, τx and τy = moment_gain·(signed
    Σ l_i), τz = drag_gain·(signed Σ q_i), the signs from ROTORS. The plant passes squared speeds with the
    gains (k_t, (d/2)·k_t, k_q), or thrusts k_t·ω·ω and squared speeds with (1, d/2, k_q): the two operation
    orders its reference trajectories were computed with."""
_YAW_DOC = """(Σ −spin_i·a_i, Σ −spin_i·b_i, Σ −spin_i·c_i, Σ −spin_i·d_i): four sets of per-rotor values that
    act against the spin (the reaction to rotor acceleration at the four RK4 stages), each summed about body
    z with the drag torque's signs; one call for the four, as it runs every substep."""

_GENERATED = _compile_wrench()
body_wrench = _GENERATED["body_wrench"]
yaw_sums = _GENERATED["yaw_sums"]


def lag_stages(
    o1: float, o2: float, o3: float, o4: float,
    a1: float, a2: float, a3: float, a4: float,
    m1: float, m2: float, m3: float, m4: float,
    z1: float, z2: float, z3: float, z4: float,
    inv_tau: float, h2: float, dt: float,
) -> tuple[float, ...]:  # fmt: skip
    """The four classical-RK4 stages of the first-order rotor lag ω̇ = (ω_ss − ω)/τ over one substep.

    o: the speeds at the substep start; a, m, z: the steady-state speeds at its start, middle and end.
    Returns the stage derivatives and stage speeds in stage order: ω̇(a) ×4, ω(b) ×4, ω̇(b) ×4, ω(c) ×4,
    ω̇(c) ×4, ω(d) ×4, ω̇(d) ×4 (the rotors' ODE does not depend on the body, so these need no body state)."""
    d1a, d2a, d3a, d4a = (a1 - o1) * inv_tau, (a2 - o2) * inv_tau, (a3 - o3) * inv_tau, (a4 - o4) * inv_tau
    e1, e2, e3, e4 = o1 + h2 * d1a, o2 + h2 * d2a, o3 + h2 * d3a, o4 + h2 * d4a
    d1b, d2b, d3b, d4b = (m1 - e1) * inv_tau, (m2 - e2) * inv_tau, (m3 - e3) * inv_tau, (m4 - e4) * inv_tau
    g1, g2, g3, g4 = o1 + h2 * d1b, o2 + h2 * d2b, o3 + h2 * d3b, o4 + h2 * d4b
    d1c, d2c, d3c, d4c = (m1 - g1) * inv_tau, (m2 - g2) * inv_tau, (m3 - g3) * inv_tau, (m4 - g4) * inv_tau
    k1, k2, k3, k4 = o1 + dt * d1c, o2 + dt * d2c, o3 + dt * d3c, o4 + dt * d4c
    d1d, d2d, d3d, d4d = (z1 - k1) * inv_tau, (z2 - k2) * inv_tau, (z3 - k3) * inv_tau, (z4 - k4) * inv_tau
    return (
        d1a, d2a, d3a, d4a, e1, e2, e3, e4, d1b, d2b, d3b, d4b, g1, g2, g3, g4,
        d1c, d2c, d3c, d4c, k1, k2, k3, k4, d1d, d2d, d3d, d4d,
    )  # fmt: skip
