"""powerDistributionForceTorque (src/modules/src/power_distribution_quadrotor.c) in kernel form: the mixer of
controlModeForceTorque (Brescianini's output), from thrustSi (N) and the body torques (N m) to the four
uncapped motor commands (int32), before battery compensation and powerDistributionCap.

Both releases: arm = 0.707106781f * ARM_LENGTH, rollPart = (0.25f / arm) * torqueX, pitchPart = (0.25f /
arm) * torqueY, thrustPart = 0.25f * thrustSi, yawPart = (0.25f * torqueZ) / THRUST2TORQUE; the forces
m1 = t - r - p - y, m2 = t - r + p + y, m3 = t + r + p - y, m4 = t + r - p + y, each summed left to right and
raised to 0 when negative (NaN passes). Then the command:
- 2023.11: the root of the fit thrust = A pwm^2 + B pwm, pwm = (-B + sqrtf(B*B + (4A) F)) / (2A), times
  65535.0f;
- 2026.08: (F / THRUST_MAX) * 65535.0f (the cubic battery compensation then inverts the thrust curve).
The float -> int32_t store is the x86 truncation (NaN and out of range give INT32_MIN). docs/FIRMWARE.md
§19.7.
"""

from __future__ import annotations

import numpy as np

from .controller_arrays import CTRL_THRUST_SI, CTRL_TORQUE_X, CTRL_TORQUE_Y, CTRL_TORQUE_Z
from .math3d_kernels import sqrtf
from .platform_defaults import (
    ARM_LENGTH,
    PWM_TO_THRUST_A,
    PWM_TO_THRUST_B,
    THRUST2TORQUE,
    THRUST_TO_TORQUE_2023,
    thrust_max,
)

f32 = np.float32
ZERO = f32(0.0)
QUARTER = f32(0.25)
UINT16_MAX_F = f32(65535.0)  # UINT16_MAX converted to float
INT32_MIN = -(2**31)
TWO_POW_31 = f32(2147483648.0)

# the constants array (float32): the release variant's values, precomputed as the C code computes them
K_ARM_PART = 0  # 0.25f / (0.707106781f * ARM_LENGTH)
K_THRUST_TO_TORQUE = 1
K_B = 2  # pwmToThrustB
K_BB = 3  # pwmToThrustB * pwmToThrustB
K_4A = 4  # 4.0f * pwmToThrustA
K_2A = 5  # 2.0f * pwmToThrustA
K_THRUST_MAX = 6
K_VARIANT = 7  # 0: 2023.11 (pwm fit), 1: 2026.08 (linear in THRUST_MAX)
CONSTANT_FIELDS = 8


def force_torque_constants(release: str, propellers: str) -> np.ndarray:
    """The mixer's constants for the release's build with the propeller set (2023.11 has one set)."""
    if release not in ("2023.11", "2026.08"):
        raise ValueError(f"no force/torque mixer for release {release!r}; known: 2023.11, 2026.08")
    k = np.zeros(CONSTANT_FIELDS, dtype=np.float32)
    k[K_ARM_PART] = QUARTER / (f32(0.707106781) * f32(ARM_LENGTH))
    a, b = f32(PWM_TO_THRUST_A), f32(PWM_TO_THRUST_B)
    k[K_B], k[K_BB], k[K_4A], k[K_2A] = b, b * b, f32(4.0) * a, f32(2.0) * a
    if release == "2023.11":
        k[K_THRUST_TO_TORQUE] = f32(THRUST_TO_TORQUE_2023)
        k[K_VARIANT] = f32(0.0)
    else:
        k[K_THRUST_TO_TORQUE] = f32(THRUST2TORQUE[propellers])
        k[K_THRUST_MAX] = f32(thrust_max(propellers))
        k[K_VARIANT] = f32(1.0)
    return k


def f32_to_int32(x):  # noqa: ANN001, ANN201 - a kernel
    """cvttss2si: toward zero; NaN, +-inf and |x| >= 2^31 give INT32_MIN."""
    if x != x or x >= TWO_POW_31 or x < -TWO_POW_31:
        return INT32_MIN
    return int(x)


def power_distribution_force_torque(k, control, out):  # noqa: ANN001, ANN201 - a kernel
    """The four uncapped motor commands into `out` (int64 array of 4, values in int32's range)."""
    arm_part = k[K_ARM_PART]
    roll_part = arm_part * control[CTRL_TORQUE_X]
    pitch_part = arm_part * control[CTRL_TORQUE_Y]
    thrust_part = QUARTER * control[CTRL_THRUST_SI]
    yaw_part = (QUARTER * control[CTRL_TORQUE_Z]) / k[K_THRUST_TO_TORQUE]
    forces = (
        ((thrust_part - roll_part) - pitch_part) - yaw_part,
        ((thrust_part - roll_part) + pitch_part) + yaw_part,
        ((thrust_part + roll_part) + pitch_part) - yaw_part,
        ((thrust_part + roll_part) - pitch_part) + yaw_part,
    )
    linear = k[K_VARIANT] > ZERO
    for i in range(4):
        force = forces[i]
        if force < ZERO:
            force = ZERO
        if linear:
            cmd = (force / k[K_THRUST_MAX]) * UINT16_MAX_F
        else:
            pwm = (-k[K_B] + sqrtf(k[K_BB] + k[K_4A] * force)) / k[K_2A]
            cmd = pwm * UINT16_MAX_F
        out[i] = f32_to_int32(cmd)
