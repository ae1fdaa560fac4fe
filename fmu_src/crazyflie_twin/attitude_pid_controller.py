"""Attitude and rate PIDs (src/modules/src/controller/attitude_pid_controller.c).

Gains, limits and dt from docs/FIRMWARE.md §5 and §16.2; arithmetic from §16.5. The attitude PIDs map deg to
deg/s, the rate PIDs map deg/s to int16 "PWM difference" counts. Releases differ only in the yaw handling:
2023.11 wraps the yaw error outside the PID and injects it (pidSetError), so D acts on the wrapped error;
2026.08 calls the PID with isYawAngle and D acts on the wrapped change of the measured yaw. The seed-simulink
profile casts with floor and saturates to [-32768, 32767] (docs/SEED_MODEL.md §7.4).
"""

from __future__ import annotations

import math

from .pid import DESIRED, ERROR, I_LIMIT, K180, K360, new_pid, pid_init, pid_reset, pid_update, wrap180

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


def saturate_signed_int16(value) -> int:
    """Firmware: > 32767 -> 32767, < -32767 -> -32767, else truncation toward zero (NaN -> 0, as on x86)."""
    if value > INT16_MAX:
        return INT16_MAX
    if value < -INT16_MAX:
        return -INT16_MAX
    if value != value:
        return 0
    return int(value)


def saturate_int16_floor(value) -> int:
    """seed-simulink: Simulink's int16 conversion with Floor rounding, saturating to [-32768, 32767]."""
    if value != value:
        return 0
    if value >= INT16_MAX:
        return INT16_MAX
    if value <= -32768:
        return -32768
    return math.floor(value)


class AttitudePidController:
    __slots__ = (
        "pid_roll",
        "pid_pitch",
        "pid_yaw",
        "pid_roll_rate",
        "pid_pitch_rate",
        "pid_yaw_rate",
        "roll_output",
        "pitch_output",
        "yaw_output",
        "d_on_measurement",
        "cast_floor",
        "zero",
    )

    def __init__(self, profile) -> None:
        num = profile.num
        self.zero = num(0.0)
        self.d_on_measurement = profile.d_on_measurement
        self.cast_floor = profile.cast_floor

        def new():
            return new_pid(num, profile.d_on_measurement, profile.integral_limit_on_state)

        self.pid_roll, self.pid_pitch, self.pid_yaw = new(), new(), new()
        self.pid_roll_rate, self.pid_pitch_rate, self.pid_yaw_rate = new(), new(), new()
        self.roll_output = self.pitch_output = self.yaw_output = 0

    def attitude_controller_init(self, update_dt, params: dict[str, float]) -> None:
        """Gains from the pid_rate / pid_attitude parameters; attitude and rate D-filters are off (CF2)."""
        rate = float(ATTITUDE_RATE)
        for pid, group, axis, limit, cutoff in (
            (
                self.pid_roll_rate,
                "pid_rate",
                "roll",
                PID_ROLL_RATE_INTEGRATION_LIMIT,
                ATTITUDE_RATE_LPF_CUTOFF_FREQ,
            ),
            (
                self.pid_pitch_rate,
                "pid_rate",
                "pitch",
                PID_PITCH_RATE_INTEGRATION_LIMIT,
                ATTITUDE_RATE_LPF_CUTOFF_FREQ,
            ),
            (
                self.pid_yaw_rate,
                "pid_rate",
                "yaw",
                PID_YAW_RATE_INTEGRATION_LIMIT,
                ATTITUDE_RATE_LPF_CUTOFF_FREQ,
            ),
            (self.pid_roll, "pid_attitude", "roll", PID_ROLL_INTEGRATION_LIMIT, ATTITUDE_LPF_CUTOFF_FREQ),
            (self.pid_pitch, "pid_attitude", "pitch", PID_PITCH_INTEGRATION_LIMIT, ATTITUDE_LPF_CUTOFF_FREQ),
            (self.pid_yaw, "pid_attitude", "yaw", PID_YAW_INTEGRATION_LIMIT, ATTITUDE_LPF_CUTOFF_FREQ),
        ):
            g = f"{group}.{axis}"
            pid_init(
                pid, 0.0, params[g + "_kp"], params[g + "_ki"], params[g + "_kd"], params[g + "_kff"],
                update_dt, rate, cutoff, False,
            )  # fmt: skip
            pid[I_LIMIT] = limit

    def attitude_controller_correct_attitude_pid(
        self, roll_actual, pitch_actual, yaw_actual, desired, rate_out
    ):
        """Attitude angles (deg) and desired angles -> desired rates (deg/s), written into rate_out."""
        rate_out.roll = pid_update(self.pid_roll, desired.roll, roll_actual, False, True)
        rate_out.pitch = pid_update(self.pid_pitch, desired.pitch, pitch_actual, False, True)
        pid = self.pid_yaw
        if self.d_on_measurement:
            rate_out.yaw = pid_update(pid, desired.yaw, yaw_actual, True, True)
        else:
            # 2023.11: the wrapped error is set from outside (pidSetError); desired stays 0.
            pid[ERROR] = wrap180(desired.yaw - yaw_actual, pid[K180], pid[K360])
            rate_out.yaw = pid_update(pid, pid[DESIRED], yaw_actual, False, False)

    def attitude_controller_correct_rate_pid(
        self, roll_rate_actual, pitch_rate_actual, yaw_rate_actual, desired
    ):
        cast = saturate_int16_floor if self.cast_floor else saturate_signed_int16
        roll = pid_update(self.pid_roll_rate, desired.roll, roll_rate_actual, False, True)
        self.roll_output = cast(roll)
        pitch = pid_update(self.pid_pitch_rate, desired.pitch, pitch_rate_actual, False, True)
        self.pitch_output = cast(pitch)
        yaw = pid_update(self.pid_yaw_rate, desired.yaw, yaw_rate_actual, False, True)
        # The seed negates the double before its int16 conversion, the firmware negates the int16 afterwards
        # (controller_pid); storing -cast(-yaw) lets that one negation serve both.
        self.yaw_output = -cast(-yaw) if self.cast_floor else cast(yaw)

    def attitude_controller_reset_all_pid(self, roll_actual, pitch_actual, yaw_actual) -> None:
        """2026.08 signature: the angle PIDs keep the state as prevMeasured, the rate PIDs 0.
        2023.11 callers pass zeros (its pidReset zeroes everything)."""
        pid_reset(self.pid_roll, roll_actual)
        pid_reset(self.pid_pitch, pitch_actual)
        pid_reset(self.pid_yaw, yaw_actual)
        pid_reset(self.pid_roll_rate, self.zero)
        pid_reset(self.pid_pitch_rate, self.zero)
        pid_reset(self.pid_yaw_rate, self.zero)

    def attitude_controller_get_actuator_output(self) -> tuple[int, int, int]:
        return self.roll_output, self.pitch_output, self.yaw_output
