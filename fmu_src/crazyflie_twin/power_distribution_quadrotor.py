"""Motor mixing and capping (src/modules/src/power_distribution_quadrotor.c), the same in 2023.11 and 2026.08.

powerDistributionLegacy: quad-X mixer, roll and pitch halved and truncated to int16, each motor summed in
float32 left to right and truncated to int32 (docs/FIRMWARE.md §8, §16.8). powerDistributionCap: on the
battery-compensated values, subtract the excess over 65535 from all four motors, raise anything below
idleThrust (0 on CF2) to it, store as uint16.

The seed-simulink mixer (docs/SEED_MODEL.md §2, §7.4; not the firmware) halves with floor, sums in double and
does not clamp; its compensated output is saturated to [0, 65535] instead of capped.
"""

from __future__ import annotations

import math

import numpy as np

INT32_MIN = -(2**31)
UINT16_MAX = 65535
IDLE_THRUST = 0


def trunc_int32(value) -> int:
    """C's float -> int32 conversion on x86 (cvttss2si): toward zero, NaN and overflow give INT32_MIN."""
    try:
        out = int(value)
    except (ValueError, OverflowError):
        return INT32_MIN
    return out if -(2**31) <= out < 2**31 else INT32_MIN


class LegacyMixer:
    """powerDistributionLegacy with the int16 -> float conversions of the last command cached (they only
    change on attitude ticks)."""

    __slots__ = ("_key", "_r", "_p", "_y")

    def __init__(self) -> None:
        self._key = None
        self._r = self._p = self._y = np.float32(0.0)

    def power_distribution_legacy(self, control, motor_thrust_uncapped: list) -> None:
        key = (control.roll, control.pitch, control.yaw)
        if key != self._key:
            half = np.float32(2.0)
            self._r = np.float32(int(np.float32(control.roll) / half))
            self._p = np.float32(int(np.float32(control.pitch) / half))
            self._y = np.float32(control.yaw)
            self._key = key
        r, p, y = self._r, self._p, self._y
        t = control.thrust
        m1, m2, m3, m4 = ((t - r) + p) + y, ((t - r) - p) - y, ((t + r) - p) + y, ((t + r) + p) - y
        try:  # |value| < 2^18 whenever the thrust is finite: int() is the int32 truncation
            motor_thrust_uncapped[0] = int(m1)
            motor_thrust_uncapped[1] = int(m2)
            motor_thrust_uncapped[2] = int(m3)
            motor_thrust_uncapped[3] = int(m4)
        except (ValueError, OverflowError):
            for i, value in enumerate((m1, m2, m3, m4)):
                motor_thrust_uncapped[i] = trunc_int32(value)


def power_distribution_cap(motor_thrust_bat_comp_uncapped: list, motor_pwm: list) -> bool:
    """Uniform reduction of the excess over UINT16_MAX, then the idle clamp; returns whether it capped."""
    highest = 0
    for v in motor_thrust_bat_comp_uncapped:
        if v > highest:
            highest = v
    reduction = highest - UINT16_MAX if highest > UINT16_MAX else 0
    for i, v in enumerate(motor_thrust_bat_comp_uncapped):
        t = v - reduction
        motor_pwm[i] = IDLE_THRUST if t < IDLE_THRUST else t
    return highest > UINT16_MAX


def power_distribution_seed(control, motor_thrust_uncapped: list) -> None:
    """seed-simulink mixer: r = floor(R16 * 0.5), p = floor(P16 * 0.5), y = Y16, sums in double, no clamp."""
    r = math.floor(control.roll * 0.5)
    p = math.floor(control.pitch * 0.5)
    y = control.yaw
    t = float(control.thrust)
    motor_thrust_uncapped[0] = t - r + p + y
    motor_thrust_uncapped[1] = t - r - p - y
    motor_thrust_uncapped[2] = t + r - p + y
    motor_thrust_uncapped[3] = t + r + p - y
