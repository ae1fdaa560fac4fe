"""The plant with the plant effects: rotor drag, parasitic drag, cubic thrust map, thrust-to-torque yaw,
per-motor imbalance, transport delay and the ocv-ir battery (parameters and sources: params.py).

Every effect acts inside each RK4 stage (it depends on that stage's v, q or ω), through one stage derivative
(kernels.effects_derivative, with the substep kernels.effects_substep):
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
from dataclasses import astuple, dataclass

from . import kernels
from .battery import Battery, OcvIrBattery
from .model import Plant, check_pwm
from .params import PlantParams, torque_coefficient
from .thrust import steady_speed

_substep = kernels.effects_substep
_derivative = kernels.effects_derivative


def _scales(p: PlantParams, kind: str) -> tuple[float, ...]:
    return tuple(getattr(p, f"{kind}_scale_{i}") for i in range(1, 5))


@dataclass(frozen=True)
class StageStructure:
    """Which operations the stage derivative does: the motor lag, the rotor drag, the parasitic drag.

    A lane set that shares them runs one compiled derivative (harness/batch/compiled.py); a setting that is
    off leaves its operations out, not added as zeros (a `+ 0.0` would turn −0.0 into +0.0)."""

    lag: bool
    drag: bool
    parasitic: bool

    @staticmethod
    def of(params: PlantParams) -> StageStructure:
        p = params
        inv_m = 1.0 / p.mass
        # the products effect_constants forms, formed the same way (a product may round to zero)
        kxy = p.k_aero_xy * p.drag_scale * inv_m
        kz = p.k_aero_z * p.drag_scale * inv_m
        cpar = 0.5 * p.rho_air * p.cda * inv_m
        return StageStructure(p.tau_motor > 0.0, kxy != 0.0 or kz != 0.0, bool(cpar))


def effect_constants(params: PlantParams) -> tuple[float, ...]:
    """The constants of kernels.effects_derivative (its layout: kernels.py), each formed as the stage
    derivative has always formed it (a product may round to zero, which StageStructure tests)."""
    p = params
    lag = p.tau_motor > 0.0
    inv_m, kt, kap = 1.0 / p.mass, p.k_t, torque_coefficient(p)
    return (
        p.k_aero_xy * p.drag_scale * inv_m,
        p.k_aero_z * p.drag_scale * inv_m,
        0.5 * p.rho_air * p.cda * inv_m,
        *(kt * s for s in _scales(p, "thrust")),
        *(kap * s for s in _scales(p, "torque")),
        p.torque_offset_x,
        p.torque_offset_y,
        p.torque_offset_z,
        0.5 * p.d,
        1.0 / p.tau_motor if lag else 0.0,
        p.j_rotor if lag else 0.0,
    )


def shaft_power(gains, o1, o2, o3, o4):  # noqa: ANN001, ANN201 - a kernel
    """Σ g_i·|ω_i|³: the rotors' total shaft power for the load-dependent battery."""
    g1, g2, g3, g4 = gains
    o1, o2, o3, o4 = abs(o1), abs(o2), abs(o3), abs(o4)
    return g1 * o1 * o1 * o1 + g2 * o2 * o2 * o2 + g3 * o3 * o3 * o3 + g4 * o4 * o4 * o4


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
        self._effects = effect_constants(self.params)
        self._structure = astuple(StageStructure.of(self.params))
        return rates

    def _deriv(self, b1: float, b2: float, b3: float, b4: float, *y: float) -> tuple[float, ...]:
        """kernels.effects_derivative at steady speeds b and state y (for tests and inspection)."""
        return _derivative(self._effects, self._body, *self._structure, (b1, b2, b3, b4), y)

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
        return shaft_power(self._power_gains, self._o1, self._o2, self._o3, self._o4)

    def _update_outputs(self, t: float) -> None:
        super()._update_outputs(t)
        # the base class derives unlagged speeds from eq. (13); here they are the state (set each substep)
        self.omega1, self.omega2, self.omega3, self.omega4 = self._o1, self._o2, self._o3, self._o4

    def _run_rk4(self, t: float, dt: float, n: int) -> None:
        # state y = (p, v, q, ω, rotor speeds); the substep is kernels.effects_substep, the source the
        # batched engine compiles for its lanes
        volt, speeds = self._battery.voltage, self._speeds
        effects, body, structure = self._effects, self._body, self._structure
        weight = self.params.mass * self.params.g
        y = (self._px, self._py, self._pz, self._vx, self._vy, self._vz,
             self._qw, self._qx, self._qy, self._qz, self._wp, self._wq, self._wr,
             self._o1, self._o2, self._o3, self._o4)  # fmt: skip
        on_ground, has_ground = self._on_ground, self.params.ground
        power = self._shaft_power()
        h2 = 0.5 * dt
        for k in range(n):
            tk = t + k * dt
            sa, sb, sc = speeds(volt(tk, power)), speeds(volt(tk + h2, power)), speeds(volt(tk + dt, power))
            y, on_ground = _substep(
                effects, body, structure, y, sa, sb, sc, dt, weight, on_ground, has_ground
            )
        (self._px, self._py, self._pz, self._vx, self._vy, self._vz,
         self._qw, self._qx, self._qy, self._qz, self._wp, self._wq, self._wr,
         self._o1, self._o2, self._o3, self._o4) = y  # fmt: skip
        self._on_ground = on_ground
