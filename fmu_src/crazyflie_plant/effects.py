"""The plant with the plant effects: rotor drag, parasitic drag, cubic thrust map, thrust-to-torque yaw,
per-motor imbalance, transport delay and the ocv-ir battery (parameters and sources: params.py).

Every effect acts inside each RK4 stage (it depends on that stage's v, q or ω), through one stage derivative:
- rotor drag: F_b = −(Σ|ω_i|)·diag(k_xy, k_xy, k_z)·drag_scale·v_b with v_b = Rᵀ(q)·v, applied at the CoM;
- parasitic drag: F_w = −½ρ·C_dA·|v|·v, world frame;
- thrust T_i = s_i·k_t·ω_i², yaw torque Q_i = c_i·κ·ω_i² with κ = r·k_t or k_q (params.torque_coefficient),
  plus the constant body torques (torque_offset_*) and the rotors' reaction J·Σ −spin_i·ω̇_i;
- ω_ss from thrust.steady_speed at the stage's battery voltage, through the first-order lag (tau_motor > 0);
- the PWM commands reach the motors motor_delay later (a FIFO in the state, resolution: the step length).

Plant (model.py) keeps the paper's two code paths: they sum the wrench in a fixed order that the reference
results depend on, and adding a zero effect would change −0.0 to +0.0. So Plant(params) builds this
class only when params.effects_on(params) is true; with every effect off nothing here runs.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import astuple, dataclass

from . import ground
from .battery import Battery, OcvIrBattery
from .model import Plant, check_pwm
from .params import PlantParams, torque_coefficient
from .rotors import ROTORS
from .thrust import steady_speed

_ARM_SIGNS = tuple((r.y, -r.x, -r.spin) for r in ROTORS)  # per rotor: τx, τy, τz signs (rotors.py)


_HELD = (0.0,) * 13  # the body's rates of change while the floor holds it


def _scales(p: PlantParams, kind: str) -> tuple[float, ...]:
    return tuple(getattr(p, f"{kind}_scale_{i}") for i in range(1, 5))


@dataclass(frozen=True)
class StageStructure:
    """Which operations the stage derivative does: the motor lag, the rotor drag, the parasitic drag.

    A lane set that shares them can run one derivative over arrays (harness/batch/effects.py); a setting
    that is off leaves its operations out, not added as zeros (a `+ 0.0` would turn −0.0 into +0.0)."""

    lag: bool
    drag: bool
    parasitic: bool

    @staticmethod
    def of(params: PlantParams) -> StageStructure:
        p = params
        inv_m = 1.0 / p.mass
        # the products make_stage_derivative tests, formed the same way (a product may round to zero)
        kxy = p.k_aero_xy * p.drag_scale * inv_m
        kz = p.k_aero_z * p.drag_scale * inv_m
        cpar = 0.5 * p.rho_air * p.cda * inv_m
        return StageStructure(p.tau_motor > 0.0, kxy != 0.0 or kz != 0.0, bool(cpar))


def make_stage_derivative(  # noqa: ANN201 - a closure (hot path)
    params: PlantParams,
    rates: Callable,
    structure: StageStructure | None = None,
    kappa: float | None = None,
    sqrt: Callable = math.sqrt,
):
    """deriv(b1..b4, p, v, q, ω, o1..o4) -> (ṗ = v, v̇, q̇, ω̇, rotor ω̇ ×4, total thrust): b are the steady-state
    speeds at the stage's voltage, o the rotor states (ignored without lag: ω = b). rates: Plant's rigid-body
    derivative (thrust along body z, gravity, Euler's equation) from the wrench.

    The body is plain arithmetic and `sqrt`, so the same function serves per-lane float64 arrays
    (harness/batch/effects.py): params then holds one array per field, `structure` (the branches, shared by
    the lanes), `kappa` (torque_coefficient per lane) and `sqrt` (numpy's, correctly rounded like math's)
    are given; by default all three come from the scalar params."""
    p = params
    lag, drag, parasitic = astuple(StageStructure.of(p) if structure is None else structure)
    inv_m, kt, arm = 1.0 / p.mass, p.k_t, 0.5 * p.d
    kap = torque_coefficient(p) if kappa is None else kappa
    kxy = p.k_aero_xy * p.drag_scale * inv_m
    kz = p.k_aero_z * p.drag_scale * inv_m
    cpar = 0.5 * p.rho_air * p.cda * inv_m
    s1, s2, s3, s4 = (kt * s for s in _scales(p, "thrust"))
    c1, c2, c3, c4 = (kap * s for s in _scales(p, "torque"))
    ox, oy, oz = p.torque_offset_x, p.torque_offset_y, p.torque_offset_z
    (x1, y1, z1), (x2, y2, z2), (x3, y3, z3), (x4, y4, z4) = _ARM_SIGNS
    inv_tau = 1.0 / p.tau_motor if lag else 0.0
    jr = p.j_rotor if lag else 0.0

    def deriv(b1, b2, b3, b4, px, py, pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr, o1, o2, o3, o4):  # noqa
        if lag:
            d1, d2, d3, d4 = (
                (b1 - o1) * inv_tau,
                (b2 - o2) * inv_tau,
                (b3 - o3) * inv_tau,
                (b4 - o4) * inv_tau,
            )
        else:
            o1, o2, o3, o4 = b1, b2, b3, b4
            d1 = d2 = d3 = d4 = 0.0
        w1, w2, w3, w4 = o1 * o1, o2 * o2, o3 * o3, o4 * o4
        t1, t2, t3, t4 = s1 * w1, s2 * w2, s3 * w3, s4 * w4
        f = t1 + t2 + t3 + t4
        tx = arm * (x1 * t1 + x2 * t2 + x3 * t3 + x4 * t4) + ox
        ty = arm * (y1 * t1 + y2 * t2 + y3 * t3 + y4 * t4) + oy
        tz = (
            z1 * (c1 * w1 + jr * d1)
            + z2 * (c2 * w2 + jr * d2)
            + z3 * (c3 * w3 + jr * d3)
            + z4 * (c4 * w4 + jr * d4)
            + oz
        )
        ax, ay, az, cw, cx, cy, cz, rp, rq, rr = rates(f, tx, ty, tz, qw, qx, qy, qz, wp, wq, wr)
        if drag:
            inv_n2 = 1.0 / (qw * qw + qx * qx + qy * qy + qz * qz)  # R(q) of the unnormalised stage q
            r11 = (qw * qw + qx * qx - qy * qy - qz * qz) * inv_n2
            r12 = 2.0 * (qx * qy - qw * qz) * inv_n2
            r13 = 2.0 * (qx * qz + qw * qy) * inv_n2
            r21 = 2.0 * (qx * qy + qw * qz) * inv_n2
            r22 = (qw * qw - qx * qx + qy * qy - qz * qz) * inv_n2
            r23 = 2.0 * (qy * qz - qw * qx) * inv_n2
            r31 = 2.0 * (qx * qz - qw * qy) * inv_n2
            r32 = 2.0 * (qy * qz + qw * qx) * inv_n2
            r33 = (qw * qw - qx * qx - qy * qy + qz * qz) * inv_n2
            sw = abs(o1) + abs(o2) + abs(o3) + abs(o4)
            fx = -sw * kxy * (r11 * vx + r21 * vy + r31 * vz)
            fy = -sw * kxy * (r12 * vx + r22 * vy + r32 * vz)
            fz = -sw * kz * (r13 * vx + r23 * vy + r33 * vz)
            ax += r11 * fx + r12 * fy + r13 * fz
            ay += r21 * fx + r22 * fy + r23 * fz
            az += r31 * fx + r32 * fy + r33 * fz
        if parasitic:
            sp = sqrt(vx * vx + vy * vy + vz * vz) * cpar
            ax -= sp * vx
            ay -= sp * vy
            az -= sp * vz
        return vx, vy, vz, ax, ay, az, cw, cx, cy, cz, rp, rq, rr, d1, d2, d3, d4, f

    return deriv


def hover_shaft_power(params: PlantParams) -> float:
    """Shaft power of the four rotors in hover, 4·κ·ω_h³ = 4·r·T·ω_h with a thrust-to-torque ratio r, W."""
    omega_h = math.sqrt(params.mass * params.g / (4.0 * params.k_t))
    return 4.0 * torque_coefficient(params) * omega_h**3


class EffectsPlant(Plant):
    """Plant with the plant effects; Plant(params) returns one when params.effects_on(params)."""

    def _make_battery(self) -> Battery:
        p = self.params
        self._ss = steady_speed(p)
        kap = torque_coefficient(p)
        self._power_gains = tuple(kap * s for s in _scales(p, "torque"))
        self._delay = round(p.motor_delay * 1000.0) / 1000.0
        self._fifo: deque = deque()
        if p.battery != "ocv-ir":
            return super()._make_battery()
        return OcvIrBattery(p.r_internal, p.p_elec_hover, p.v_nominal, hover_shaft_power(p) / p.p_elec_hover)

    def _make_rates(self):  # noqa: ANN202
        rates = super()._make_rates()
        self._deriv = make_stage_derivative(self.params, rates)
        return rates

    def reset(self) -> None:
        # Plant.reset goes through set_pwm(0, 0, 0, 0) and the eq. (13) speeds; both are replaced below
        self._t_out, self._base = 0.0, (0.0, 0.0, 0.0, 0.0)
        super().reset()
        self._fifo, self._pwm = deque(), (0, 0, 0, 0)
        self._o1, self._o2, self._o3, self._o4 = self._speeds(self._battery.voltage(0.0, 0.0))
        self._update_outputs(0.0)

    def get_state(self) -> tuple:
        return super().get_state(), tuple(self._fifo)

    def set_state(self, state: tuple) -> None:
        plant, fifo = state
        super().set_state(plant)
        self._fifo = deque(fifo)

    def set_pwm(self, m1: float, m2: float, m3: float, m4: float) -> None:
        """Motor commands; with motor_delay they reach the motors that much later (queued with their time)."""
        check_pwm(m1, m2, m3, m4)
        if self._delay > 0.0:
            self._fifo.append((self._t_out, (m1, m2, m3, m4)))
        else:
            self._pwm = (m1, m2, m3, m4)

    def do_step(self, t: float, h: float) -> None:
        fifo = self._fifo
        # a command received at t_r acts from t_r + delay; 1 µs slack for the float times of an FMI master
        while fifo and fifo[0][0] + self._delay <= t + 1e-6:
            self._pwm = fifo.popleft()[1]
        super().do_step(t, h)

    def _speeds(self, v: float) -> tuple[float, float, float, float]:
        ss = self._ss
        m1, m2, m3, m4 = self._pwm
        return ss(m1, v), ss(m2, v), ss(m3, v), ss(m4, v)

    def _shaft_power(self) -> float:
        if not self._uses_load:
            return 0.0
        g1, g2, g3, g4 = self._power_gains
        o1, o2, o3, o4 = abs(self._o1), abs(self._o2), abs(self._o3), abs(self._o4)
        return g1 * o1 * o1 * o1 + g2 * o2 * o2 * o2 + g3 * o3 * o3 * o3 + g4 * o4 * o4 * o4

    def _update_outputs(self, t: float) -> None:
        super()._update_outputs(t)
        # the base class derives unlagged speeds from eq. (13); here they are the state (set each substep)
        self.omega1, self.omega2, self.omega3, self.omega4 = self._o1, self._o2, self._o3, self._o4

    def _run_rk4(self, t: float, dt: float, n: int) -> None:
        # state y = (p, v, q, ω, rotor speeds); its derivative (v, a, q̇, ω̇, rotor ω̇) from the one stage
        # derivative. On the floor the body is held (zero body rates of change) while the rotors move.
        deriv, volt, speeds = self._deriv, self._battery.voltage, self._speeds
        weight = self.params.mass * self.params.g
        lag = self._lag
        y = [self._px, self._py, self._pz, self._vx, self._vy, self._vz,
             self._qw, self._qx, self._qy, self._qz, self._wp, self._wq, self._wr,
             self._o1, self._o2, self._o3, self._o4]  # fmt: skip
        on_ground, has_ground = self._on_ground, self.params.ground
        power = self._shaft_power()
        h2, h6 = 0.5 * dt, dt / 6.0

        for k in range(n):
            tk = t + k * dt
            sa, sb, sc = speeds(volt(tk, power)), speeds(volt(tk + h2, power)), speeds(volt(tk + dt, power))
            k1 = deriv(*sa, *y)
            if on_ground and k1[17] <= weight:
                # only the rotors move; the body is held (as in Plant), so its rates of change are zero
                k1 = (*_HELD, *k1[13:17])
                k2 = (
                    *_HELD,
                    *deriv(*sb, *y[:13], *[a + h2 * b for a, b in zip(y[13:], k1[13:17], strict=False)])[
                        13:17
                    ],
                )
                k3 = (
                    *_HELD,
                    *deriv(*sb, *y[:13], *[a + h2 * b for a, b in zip(y[13:], k2[13:17], strict=False)])[
                        13:17
                    ],
                )
                k4 = (
                    *_HELD,
                    *deriv(*sc, *y[:13], *[a + dt * b for a, b in zip(y[13:], k3[13:17], strict=False)])[
                        13:17
                    ],
                )
                held = True
            else:
                k2 = deriv(*sb, *[a + h2 * b for a, b in zip(y, k1, strict=False)])
                k3 = deriv(*sb, *[a + h2 * b for a, b in zip(y, k2, strict=False)])
                k4 = deriv(*sc, *[a + dt * b for a, b in zip(y, k3, strict=False)])
                held = False
            y = [a + h6 * (b + 2.0 * (c + d) + e) for a, b, c, d, e in zip(y, k1, k2, k3, k4, strict=False)]
            if not lag:
                y[13:17] = sc
            if held:
                continue
            on_ground = False
            qw, qx, qy, qz = y[6:10]
            inv = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
            y[6:10] = qw * inv, qx * inv, qy * inv, qz * inv
            if has_ground and y[2] < 0.0:
                pz, vx, vy, vz, wp, wq, wr, qw, qx, qy, qz = ground.touchdown(*y[6:10])
                y[2:13] = pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr
                on_ground = True
        (self._px, self._py, self._pz, self._vx, self._vy, self._vz,
         self._qw, self._qx, self._qy, self._qz, self._wp, self._wq, self._wr,
         self._o1, self._o2, self._o3, self._o4) = y  # fmt: skip
        self._on_ground = on_ground
