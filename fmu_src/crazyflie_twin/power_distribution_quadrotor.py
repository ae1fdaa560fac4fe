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
HALVING = np.float32(2.0)


def trunc_int32(value):  # noqa: ANN001, ANN201 - a kernel
    """C's float -> int32 conversion on x86 (cvttss2si): toward zero, NaN and overflow give INT32_MIN."""
    if not (-2147483648.0 <= value < 2147483648.0):  # NaN fails both comparisons
        return INT32_MIN
    return int(value)


def to_int32_4(v1, v2, v3, v4):  # noqa: ANN001, ANN201 - a kernel
    """Four floats to ints as the twin converts a lane's four motors: truncation when all four are finite
    (|value| < 2^18 there), else trunc_int32 on all four."""
    if math.isfinite(v1) and math.isfinite(v2) and math.isfinite(v3) and math.isfinite(v4):
        return int(v1), int(v2), int(v3), int(v4)
    return trunc_int32(v1), trunc_int32(v2), trunc_int32(v3), trunc_int32(v4)


def power_distribution_legacy(roll, pitch, yaw, thrust):  # noqa: ANN001, ANN201 - a kernel
    """powerDistributionLegacy: the int16 roll, pitch, yaw and the float thrust -> the four int32 motor
    values (roll and pitch halved in float and truncated, each motor summed left to right)."""
    r = np.float32(int(np.float32(roll) / HALVING))
    p = np.float32(int(np.float32(pitch) / HALVING))
    y = np.float32(yaw)
    t = thrust
    return to_int32_4(((t - r) + p) + y, ((t - r) - p) - y, ((t + r) - p) + y, ((t + r) + p) - y)


def power_distribution_cap_4(b1, b2, b3, b4):  # noqa: ANN001, ANN201 - a kernel
    """powerDistributionCap: uniform reduction of the excess over UINT16_MAX, then the idle clamp;
    (m1, m2, m3, m4, capped)."""
    highest = 0
    for v in (b1, b2, b3, b4):
        if v > highest:
            highest = v
    reduction = highest - UINT16_MAX if highest > UINT16_MAX else 0
    m1, m2, m3, m4 = b1 - reduction, b2 - reduction, b3 - reduction, b4 - reduction
    return (
        IDLE_THRUST if m1 < IDLE_THRUST else m1,
        IDLE_THRUST if m2 < IDLE_THRUST else m2,
        IDLE_THRUST if m3 < IDLE_THRUST else m3,
        IDLE_THRUST if m4 < IDLE_THRUST else m4,
        highest > UINT16_MAX,
    )


class LegacyMixer:
    """powerDistributionLegacy on control_t, for the scalar stabilizer (the kernel above)."""

    __slots__ = ()

    def power_distribution_legacy(self, control, motor_thrust_uncapped: list) -> None:  # noqa: ANN001
        motor_thrust_uncapped[:] = power_distribution_legacy(
            control.roll, control.pitch, control.yaw, control.thrust
        )


def power_distribution_cap(motor_thrust_bat_comp_uncapped: list, motor_pwm: list) -> bool:
    """Uniform reduction of the excess over UINT16_MAX, then the idle clamp; returns whether it capped."""
    b1, b2, b3, b4 = motor_thrust_bat_comp_uncapped
    m1, m2, m3, m4, capped = power_distribution_cap_4(b1, b2, b3, b4)
    motor_pwm[:] = (m1, m2, m3, m4)
    return capped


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
