"""Attitude and rate PIDs (src/modules/src/controller/attitude_pid_controller.c).

Gains, limits and dt from docs/FIRMWARE.md §5 and §16.2; arithmetic from §16.5. The attitude PIDs map deg to
deg/s, the rate PIDs map deg/s to int16 "PWM difference" counts. Releases differ only in the yaw handling:
2023.11 wraps the yaw error outside the PID and injects it (pidSetError), so D acts on the wrapped error;
2026.08 calls the PID with isYawAngle and D acts on the wrapped change of the measured yaw. The seed-simulink
profile casts with floor and saturates to [-32768, 32767] (docs/SEED_MODEL.md §7.4).

Kernel form (docs/ARCHITECTURE.md): the controller's twelve PIDs are the rows of one array (rows ROLL ..
YAW_RATE here, X .. VZ in position_controller_pid.py); the functions below without annotations are kernels.
"""

from __future__ import annotations

import math

import numpy as np

from .pid import DESIRED, ERROR, I_LIMIT, K180, K360, pid_init, pid_reset, pid_update, wrap180

ATTITUDE_RATE = 500

PID_ROLL_INTEGRATION_LIMIT = 20.0
PID_PITCH_INTEGRATION_LIMIT = 20.0
PID_YAW_INTEGRATION_LIMIT = 360.0
PID_ROLL_RATE_INTEGRATION_LIMIT = 33.3
PID_PITCH_RATE_INTEGRATION_LIMIT = 33.3
PID_YAW_RATE_INTEGRATION_LIMIT = 166.7
ATTITUDE_LPF_CUTOFF_FREQ = 15.0
ATTITUDE_RATE_LPF_CUTOFF_FREQ = 30.0

INT16_MAX = 32767

# rows of the controller's PID array
ROLL, PITCH, YAW, ROLL_RATE, PITCH_RATE, YAW_RATE = range(6)
ATTITUDE_PIDS = {
    "pid_roll": ROLL, "pid_pitch": PITCH, "pid_yaw": YAW,
    "pid_roll_rate": ROLL_RATE, "pid_pitch_rate": PITCH_RATE, "pid_yaw_rate": YAW_RATE,
}  # fmt: skip
_INIT = (
    (ROLL_RATE, "pid_rate.roll", PID_ROLL_RATE_INTEGRATION_LIMIT, ATTITUDE_RATE_LPF_CUTOFF_FREQ),
    (PITCH_RATE, "pid_rate.pitch", PID_PITCH_RATE_INTEGRATION_LIMIT, ATTITUDE_RATE_LPF_CUTOFF_FREQ),
    (YAW_RATE, "pid_rate.yaw", PID_YAW_RATE_INTEGRATION_LIMIT, ATTITUDE_RATE_LPF_CUTOFF_FREQ),
    (ROLL, "pid_attitude.roll", PID_ROLL_INTEGRATION_LIMIT, ATTITUDE_LPF_CUTOFF_FREQ),
    (PITCH, "pid_attitude.pitch", PID_PITCH_INTEGRATION_LIMIT, ATTITUDE_LPF_CUTOFF_FREQ),
    (YAW, "pid_attitude.yaw", PID_YAW_INTEGRATION_LIMIT, ATTITUDE_LPF_CUTOFF_FREQ),
)


def saturate_signed_int16(value):  # noqa: ANN001, ANN201 - a kernel
    """Firmware: > 32767 -> 32767, < -32767 -> -32767, else truncation toward zero (NaN -> 0, as on x86)."""
    if value > INT16_MAX:
        return INT16_MAX
    if value < -INT16_MAX:
        return -INT16_MAX
    if value != value:
        return 0
    return int(value)


def saturate_int16_floor(value):  # noqa: ANN001, ANN201 - a kernel
    """seed-simulink: Simulink's int16 conversion with Floor rounding, saturating to [-32768, 32767]."""
    if value != value:
        return 0
    if value >= INT16_MAX:
        return INT16_MAX
    if value <= -32768:
        return -32768
    return math.floor(value)


def attitude_controller_init(pids: np.ndarray, update_dt: float, params: dict[str, float]) -> None:
    """Gains from the pid_rate / pid_attitude parameters; attitude and rate D-filters are off (CF2)."""
    rate = float(ATTITUDE_RATE)
    for row, g, limit, cutoff in _INIT:
        pid = pids[row]
        pid_init(
            pid, 0.0, params[g + "_kp"], params[g + "_ki"], params[g + "_kd"], params[g + "_kff"],
            update_dt, rate, cutoff, False,
        )  # fmt: skip
        pid[I_LIMIT] = limit


def attitude_controller_correct_attitude_pid(pids, roll, pitch, yaw, d_roll, d_pitch, d_yaw, d_meas):  # noqa: ANN001, ANN201
    """Attitude angles (deg) and desired angles -> desired rates (deg/s); d_meas: the D term on the
    measurement (2024.10+)."""
    rate_roll = pid_update(pids[ROLL], d_roll, roll, False, True)
    rate_pitch = pid_update(pids[PITCH], d_pitch, pitch, False, True)
    pid = pids[YAW]
    if d_meas:
        rate_yaw = pid_update(pid, d_yaw, yaw, True, True)
    else:
        # 2023.11: the wrapped error is set from outside (pidSetError); desired stays 0.
        pid[ERROR] = wrap180(d_yaw - yaw, pid[K180], pid[K360])
        rate_yaw = pid_update(pid, pid[DESIRED], yaw, False, False)
    return rate_roll, rate_pitch, rate_yaw


def attitude_controller_correct_rate_pid(pids, p, q, r, d_roll, d_pitch, d_yaw, cast_floor):  # noqa: ANN001, ANN201
    """Rates p, q, r (deg/s) and desired rates -> the int16 roll, pitch and yaw outputs."""
    roll = pid_update(pids[ROLL_RATE], d_roll, p, False, True)
    pitch = pid_update(pids[PITCH_RATE], d_pitch, q, False, True)
    yaw = pid_update(pids[YAW_RATE], d_yaw, r, False, True)
    if cast_floor:
        # The seed negates the double before its int16 conversion, the firmware negates the int16 afterwards
        # (controller_pid); returning -cast(-yaw) lets that one negation serve both.
        return saturate_int16_floor(roll), saturate_int16_floor(pitch), -saturate_int16_floor(-yaw)
    return saturate_signed_int16(roll), saturate_signed_int16(pitch), saturate_signed_int16(yaw)


def attitude_controller_reset_all_pid(pids, roll, pitch, yaw, zero):  # noqa: ANN001, ANN201 - a kernel
    """2026.08 signature: the angle PIDs keep the state as prevMeasured, the rate PIDs 0.
    2023.11 callers pass zeros (its pidReset zeroes everything)."""
    pid_reset(pids[ROLL], roll)
    pid_reset(pids[PITCH], pitch)
    pid_reset(pids[YAW], yaw)
    pid_reset(pids[ROLL_RATE], zero)
    pid_reset(pids[PITCH_RATE], zero)
    pid_reset(pids[YAW_RATE], zero)
