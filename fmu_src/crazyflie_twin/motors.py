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


# the cubic law's constants, as gcc folds them (CubicCompensation builds them once): one float32 array
(
    K_C0, K_THRUST_MIN, K_THRUST_MAX, K_3C3, K_P, K_R, K_PPP, K_C2C1, K_6C3C3, K_RP3, K_V_MIN, K_FULL,
    K_ZERO,
) = range(13)  # fmt: skip
K_FIELDS = 13


def cubic_constants(propellers: str) -> np.ndarray:
    c0, c1, c2, c3, thrust_min, thrust_max = (f32(v) for v in PROPELLERS[propellers])
    k = np.zeros(K_FIELDS, dtype=np.float32)
    k[K_C0], k[K_THRUST_MIN], k[K_THRUST_MAX] = c0, thrust_min, thrust_max
    k_3c3 = f32(3.0) * c3
    p = (-c2) / k_3c3
    r = c1 / k_3c3
    rp = r - (p * p)
    k[K_3C3], k[K_P], k[K_R], k[K_PPP] = k_3c3, p, r, (p * p) * p
    k[K_C2C1], k[K_6C3C3], k[K_RP3] = c2 * c1, (f32(6.0) * c3) * c3, (rp * rp) * rp
    k[K_V_MIN], k[K_FULL] = 2.0, 65535.0
    return k


def cubic_motor_voltage(k, cmd):  # noqa: ANN001, ANN201 - a kernel
    """(u, True) with thrust(u) = cmd/65535 * THRUST_MAX, or (0, False) below THRUST_MIN (motor off)."""
    thrust = (cmd / k[K_FULL]) * k[K_THRUST_MAX]
    if thrust < k[K_THRUST_MIN]:
        return k[K_ZERO], False
    q = k[K_PPP] + ((k[K_C2C1] - (k[K_3C3] * (k[K_C0] - thrust))) / k[K_6C3C3])
    radicand = (q * q) + k[K_RP3]
    # sqrtf is one correctly rounded sqrtss; the double sqrt rounded to float32 is the same value
    s = f32(math.sqrt(radicand)) if radicand >= k[K_ZERO] else _NAN
    return (f32(cbrtf(q + s)) + f32(cbrtf(q - s))) + k[K_P], True


def cubic_compensate(k, u, on, supply_voltage):  # noqa: ANN001, ANN201 - a kernel
    """The compensated float PWM from the motor voltage u of cubic_motor_voltage."""
    if supply_voltage < k[K_V_MIN] or not on:
        return k[K_ZERO]
    return k[K_FULL] * (u / supply_voltage)


QUAD_A = f32(-0.0006239)
QUAD_B = f32(0.088)
QUAD_V_MIN = f32(2.0)
QUAD_65536 = f32(65536.0)
QUAD_60 = f32(60.0)
QUAD_FULL = f32(65535.0)


def quadratic_motor_voltage(cmd):  # noqa: ANN001, ANN201 - a kernel
    thrust_g = (cmd / QUAD_65536) * QUAD_60
    return ((QUAD_A * thrust_g) * thrust_g) + (QUAD_B * thrust_g)


def quadratic_compensate(cmd, v_req, supply_voltage):  # noqa: ANN001, ANN201 - a kernel
    if supply_voltage < QUAD_V_MIN:
        return cmd
    return QUAD_FULL * (v_req / supply_voltage)


class CubicCompensation:
    """2025.09+ law, float32, with the constants folded as gcc folds them (the kernels above).

    The motor voltage u solved from the cubic depends on the command alone, so it is memoised per integer
    command (an exact shortcut: the same float32 operations run once per distinct command)."""

    __slots__ = ("k", "_volts")

    def __init__(self, propellers: str) -> None:
        self.k = cubic_constants(propellers)
        self._volts: dict[int, object] = {}

    def motors_compensate_battery_voltage(self, ithrust: int, supply_voltage):  # noqa: ANN001, ANN201
        """The int32 mixer value (converted to float as the caller does) -> compensated float PWM."""
        volts = self._volts
        if ithrust in volts:
            u, on = volts[ithrust]
        else:
            if len(volts) > _CACHE_LIMIT:
                volts.clear()
            u, on = volts[ithrust] = cubic_motor_voltage(self.k, f32(ithrust))
        return cubic_compensate(self.k, u, on, supply_voltage)


class QuadraticCompensation:
    """Up to 2025.02 (2023.11), float32; the required voltage is memoised per integer command."""

    __slots__ = ("_volts",)

    def __init__(self) -> None:
        self._volts: dict[int, object] = {}

    def motors_compensate_battery_voltage(self, ithrust: int, supply_voltage):  # noqa: ANN001, ANN201
        volts = self._volts
        if ithrust in volts:
            v_req = volts[ithrust]
        else:
            if len(volts) > _CACHE_LIMIT:
                volts.clear()
            v_req = volts[ithrust] = quadratic_motor_voltage(f32(ithrust))
        return quadratic_compensate(f32(ithrust), v_req, supply_voltage)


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
