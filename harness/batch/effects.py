"""The plant with the plant effects over N lanes: crazyflie_plant.effects.EffectsPlant on float64 arrays.

The RK4 substep with its stage derivative is the scalar model's own kernel
(crazyflie_plant.kernels.effects_substep), compiled and run per lane (harness/batch/compiled.py), with the
constants per lane from the scalar code itself (effects.effect_constants). The laws around it are the
scalar model's kernels too, compiled with lane loops: the steady speeds (thrust.eq13_speed, cubic_speed),
the ocv-ir battery's voltage (battery.ocv_ir_voltage) and the shaft power (effects.shaft_power). Here, on
arrays: the motor transport delay, one FIFO of (time, PWM arrays) per batch (the delay is part of
PlantKind).
Constants that the scalar plant derives once are columns too: κ and the battery's r, 1/η and hover drop from
the scalar code itself, the power gains, 1/k_t and eq. (13)'s gain from the columns by the scalar's one
operation each (_derive).
"""

from __future__ import annotations

import math

import numpy as np
from crazyflie_plant.battery import OcvIrBattery
from crazyflie_plant.effects import effect_constants, hover_shaft_power
from crazyflie_plant.params import PlantParams, torque_coefficient
from crazyflie_plant.rotors import RPM_TO_RAD_S
from crazyflie_plant.thrust import CUBIC_THRUST, PWM_FULL_SCALE

from harness.batch.compiled import cubic_lanes, effects_lanes, eq13_lanes, ocv_ir_lanes, shaft_power_lanes
from harness.batch.lanes import column
from harness.batch.plant import STATE, BatchPlant, PlantKind, quat_to_euler

# the PlantParams floats of the shaft power besides BatchPlant's columns
_STAGE_FLOATS = tuple(f"torque_scale_{i}" for i in range(1, 5))


class BatchEffectsPlant(BatchPlant):
    """N EffectsPlants of one PlantKind (effects on). set_pwm(m1..m4 arrays), do_step(t, h)."""

    models_effects = True

    def __init__(self, params: list[PlantParams]) -> None:
        self.stage = {
            name: column([float(getattr(p, name)) for p in params], np.float64) for name in _STAGE_FLOATS
        }
        self.kappa = column([torque_coefficient(p) for p in params], np.float64)
        # kernels.effects_derivative's constants per lane, (N, 17), by the scalar plant's own function
        self.effects = np.array([effect_constants(p) for p in params], dtype=np.float64)
        batteries = [
            OcvIrBattery(p.r_internal, p.p_elec_hover, p.v_nominal, hover_shaft_power(p) / p.p_elec_hover)
            for p in params
        ]
        self.ocv_r = column([b.r for b in batteries], np.float64)
        self.ocv_inv_eta = column([b.inv_eta for b in batteries], np.float64)
        self.ocv_drop = column([b.hover_drop for b in batteries], np.float64)
        kind = PlantKind.of(params[0])
        self._delay = kind.delay_ms / 1000.0  # EffectsPlant: round(motor_delay * 1000) / 1000
        self._cubic = None if kind.thrust_map == "eq13" else CUBIC_THRUST[kind.thrust_map]
        super().__init__(params)

    def _derive(self) -> None:
        super()._derive()
        # EffectsPlant's per-plant constants, each the scalar code's one operation, per lane
        self.power_gains = tuple(self.kappa * self.stage[f"torque_scale_{i}"] for i in range(1, 5))
        self.inv_kt = 1.0 / self.k_t
        self.gain = RPM_TO_RAD_S / self.v_nominal

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        self._reset_body()
        self._t_out = 0.0
        self.fifo: list = []
        zero = np.zeros(self.mass.shape)
        self.pwm = (zero, zero, zero, zero)
        with np.errstate(invalid="ignore"):  # the cubic map's sqrt of f <= 0, not selected
            self.o1, self.o2, self.o3, self.o4 = self._speeds(self.volt(0.0, 0.0))
            self.update_outputs(0.0)

    # ------------------------------------------------------------------ inputs
    def set_pwm(self, m1, m2, m3, m4) -> None:
        """PWM per lane; with motor_delay they act that much later (queued with the last output time)."""
        pwm = tuple(np.array(m, dtype=np.float64) for m in (m1, m2, m3, m4))  # a copy: the queue keeps it
        if self._delay > 0.0:
            self.fifo.append((self._t_out, pwm))
        else:
            self.pwm = pwm

    # ------------------------------------------------------------------ the laws
    def volt(self, t: float, power: float | np.ndarray) -> float | np.ndarray:
        """The battery voltage per lane at the shaft power (battery.ocv_ir_voltage), or the time-only
        law's."""
        if self.kind.battery != "ocv-ir":
            return self.voltage(t)
        out = np.empty(self.mass.shape)
        power = np.broadcast_to(np.asarray(power, dtype=np.float64), out.shape)
        ocv_ir_lanes(float(self._volt(t)), self.ocv_drop, self.ocv_r, self.ocv_inv_eta, power, out)
        return out

    def shaft_power(self) -> float | np.ndarray:
        """EffectsPlant._shaft_power (effects.shaft_power) for the ocv-ir battery, else 0."""
        if self.kind.battery != "ocv-ir":
            return 0.0
        out = np.empty(self.mass.shape)
        shaft_power_lanes(np.array(self.power_gains), self.o1, self.o2, self.o3, self.o4, out)
        return out

    def _speeds(self, v: float | np.ndarray) -> np.ndarray:
        """thrust.steady_speed per motor at voltage v, (4, N): eq. (13) with its motor stop, or the cubic
        map."""
        pwm = np.array(self.pwm, dtype=np.float64)
        v = np.ascontiguousarray(np.broadcast_to(np.asarray(v, dtype=np.float64), self.mass.shape))
        out = np.empty((4, self.mass.shape[0]))
        if self._cubic is None:
            eq13_lanes(pwm, v, self.rpm_per_pwm, self.rpm_offset, self.gain, self.stops, out)
        else:
            cubic_lanes(pwm, v, self._cubic, self.inv_kt, 1.0 / PWM_FULL_SCALE, out)
        return out

    # ------------------------------------------------------------------ stepping
    def do_step(self, t: float, h: float) -> None:
        fifo = self.fifo
        # EffectsPlant.do_step: a command received at t_r acts from t_r + delay (1 µs slack)
        while fifo and fifo[0][0] + self._delay <= t + 1e-6:
            self.pwm = fifo.pop(0)[1]
        n = max(1, math.ceil(h / self.kind.dt_max - 1e-9))
        dt = h / n
        with np.errstate(all="ignore"):  # a diverging lane may overflow; it is stopped by the engine
            self.update_outputs(t + h, self._run_rk4(t, dt, n))

    def _run_rk4(self, t: float, dt: float, n: int) -> np.ndarray:
        # the scalar model's own substep (crazyflie_plant.kernels.effects_substep), compiled, on every lane;
        # the steady-state speeds at the stage voltages come in from the laws above
        volt, speeds, k = self.volt, self._speeds, self.kind
        power = self.shaft_power()
        h2 = 0.5 * dt
        stage_speeds = np.empty((n, 3, 4, self.mass.shape[0]))
        for j in range(n):
            tk = t + j * dt
            stage_speeds[j, 0] = speeds(volt(tk, power))
            stage_speeds[j, 1] = speeds(volt(tk + h2, power))
            stage_speeds[j, 2] = speeds(volt(tk + dt, power))
        y = np.array([getattr(self, name) for name in STATE])
        on_ground = self.on_ground.copy()
        structure = (k.lag, k.drag, k.parasitic)
        euler = np.empty((3, self.mass.shape[0]))
        effects_lanes(
            self.effects, self.body, structure, y, on_ground, stage_speeds, dt, self.weight, k.ground, euler
        )
        for name, row in zip(STATE, y, strict=True):
            setattr(self, name, row)
        self.on_ground = on_ground
        return euler

    # ------------------------------------------------------------------ outputs
    def update_outputs(self, t: float, euler: np.ndarray | None = None) -> None:
        self._t_out = t
        self.x, self.y, self.z = self.px, self.py, self.pz
        self.roll, self.pitch, self.yaw = (
            quat_to_euler(self.qw, self.qx, self.qy, self.qz) if euler is None else euler
        )
        self.p, self.q, self.r = self.wp, self.wq, self.wr
        v = self.volt(t, self.shaft_power())
        self.vbat = v if isinstance(v, np.ndarray) else np.full(self.mass.shape, v)
        self.omega1, self.omega2, self.omega3, self.omega4 = self.o1, self.o2, self.o3, self.o4


def make_batch_plant(params: list[PlantParams]) -> BatchPlant:
    """The batch plant of the lanes' kind: BatchEffectsPlant with any plant effect on, else BatchPlant."""
    return (BatchEffectsPlant if PlantKind.of(params[0]).effects else BatchPlant)(params)
