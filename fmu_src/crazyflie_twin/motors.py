"""Battery compensation of the motor commands (src/drivers/src/motors.c motorsCompensateBatteryVoltage).

Per release (docs/FIRMWARE.md §9, §14 item 7, §16.9):
* 2026.08 (since 2025.09): invert the cubic thrust(u) = c0 + c1 u + c2 u^2 + c3 u^3 with Cardano's formula for
  the per-motor thrust F = cmd/65535 * THRUST_MAX, and return 65535 * (u / v); commands below THRUST_MIN (cmd
  < 7000 for the 2.1+ set) and v < 2 V give 0. The coefficient sets are those of platform_defaults_cf2.h.
* 2023.11 (up to 2025.02): a quadratic in grams, g = cmd/65536 * 60, V = -0.0006239 g^2 + 0.088 g, return
  65535 * (V / v); v < 2 V returns the command unchanged.
* seed-simulink (docs/SEED_MODEL.md §2; not the firmware): the 2023.11 quadratic in double, saturated to [0,
  65535]. The folded float32 constants follow gcc's left-to-right folding (§16.9 table).
"""

from __future__ import annotations

import math

import numpy as np

from .libm import cbrtf
from .profiles import PROPELLERS

f32 = np.float32
_NAN = f32("nan")


_CACHE_LIMIT = 1 << 17


class CubicCompensation:
    """2025.09+ law, float32, with the constants folded as gcc folds them.

    The motor voltage u solved from the cubic depends on the command alone, so it is memoised per integer
    command (an exact shortcut: the same float32 operations run once per distinct command)."""

    __slots__ = (
        "c0", "thrust_min", "thrust_max", "k_3c3", "p", "r", "k_ppp", "k_c2c1", "k_6c3c3", "k_rp3",
        "v_min", "full", "zero", "_volts",
    )  # fmt: skip

    def __init__(self, propellers: str) -> None:
        self.v_min = f32(2.0)
        self.full = f32(65535.0)
        self.zero = f32(0.0)
        c0, c1, c2, c3, thrust_min, thrust_max = (f32(v) for v in PROPELLERS[propellers])
        self.c0 = c0
        self.thrust_min = thrust_min
        self.thrust_max = thrust_max
        self.k_3c3 = f32(3.0) * c3
        self.p = (-c2) / self.k_3c3
        self.r = c1 / self.k_3c3
        self.k_ppp = (self.p * self.p) * self.p
        self.k_c2c1 = c2 * c1
        self.k_6c3c3 = (f32(6.0) * c3) * c3
        rp = self.r - (self.p * self.p)
        self.k_rp3 = (rp * rp) * rp
        self._volts: dict[int, object] = {}

    def motor_voltage(self, ithrust):
        """The voltage u with thrust(u) = cmd/65535 * THRUST_MAX, or None below THRUST_MIN (motor off)."""
        thrust = (ithrust / self.full) * self.thrust_max
        if thrust < self.thrust_min:
            return None
        q = self.k_ppp + ((self.k_c2c1 - (self.k_3c3 * (self.c0 - thrust))) / self.k_6c3c3)
        radicand = (q * q) + self.k_rp3
        # sqrtf is one correctly rounded sqrtss; the double sqrt rounded to float32 is the same value.
        s = f32(math.sqrt(radicand)) if radicand >= 0 else _NAN
        # Two float32 values summed in double and rounded once equal the float32 sum.
        return f32(cbrtf(q + s) + cbrtf(q - s)) + self.p

    def motors_compensate_battery_voltage(self, ithrust: int, supply_voltage):
        """The int32 mixer value (converted to float as the caller does) -> compensated float PWM."""
        if supply_voltage < self.v_min:
            return self.zero
        volts = self._volts
        if ithrust in volts:
            u = volts[ithrust]
        else:
            if len(volts) > _CACHE_LIMIT:
                volts.clear()
            u = volts[ithrust] = self.motor_voltage(f32(ithrust))
        if u is None:
            return self.zero
        return self.full * (u / supply_voltage)


class QuadraticCompensation:
    """Up to 2025.02 (2023.11), float32; the required voltage is memoised per integer command."""

    __slots__ = ("a", "b", "v_min", "k65536", "k60", "full", "_volts")

    def __init__(self) -> None:
        self.a = f32(-0.0006239)
        self.b = f32(0.088)
        self.v_min = f32(2.0)
        self.k65536 = f32(65536.0)
        self.k60 = f32(60.0)
        self.full = f32(65535.0)
        self._volts: dict[int, object] = {}

    def motor_voltage(self, ithrust):
        thrust_g = (ithrust / self.k65536) * self.k60
        return ((self.a * thrust_g) * thrust_g) + (self.b * thrust_g)

    def motors_compensate_battery_voltage(self, ithrust: int, supply_voltage):
        if supply_voltage < self.v_min:
            return f32(ithrust)
        volts = self._volts
        if ithrust in volts:
            v_req = volts[ithrust]
        else:
            if len(volts) > _CACHE_LIMIT:
                volts.clear()
            v_req = volts[ithrust] = self.motor_voltage(f32(ithrust))
        return self.full * (v_req / supply_voltage)


class SeedCompensation:
    """seed-simulink: the quadratic in double with the model's battery voltage, saturated to [0, 65535].
    A supply voltage <= 0 (never produced by the paper's battery model) gives 0 instead of a division by
    zero."""

    __slots__ = ()

    def motors_compensate_battery_voltage(self, pwm: float, supply_voltage: float) -> float:
        if supply_voltage <= 0.0:
            return 0.0
        thrust_g = 60.0 * pwm / 65536.0
        volts = -0.0006239 * thrust_g * thrust_g + 0.088 * thrust_g
        out = 65535.0 * volts / supply_voltage
        return 0.0 if out < 0.0 else (65535.0 if out > 65535.0 else out)


def make_compensation(battery_law: str, propellers: str):
    if battery_law == "cubic":
        return CubicCompensation(propellers)
    if battery_law == "quadratic":
        return QuadraticCompensation()
    if battery_law == "seed":
        return SeedCompensation()
    raise ValueError(f"unknown battery law {battery_law!r}")
