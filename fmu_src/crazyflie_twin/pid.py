"""The firmware's discrete PID (src/utils/src/pid.c, pid.h): pidInit, pidReset, pidUpdate.

Order of operations and types follow docs/FIRMWARE.md §6 and §16.4: the output is (((0 + outP) + outD) + outI)
+ outFF, then the output clamp. Two behaviours depend on the profile:
* the D term: on the measurement, -(m - prev)/dt with the yaw wrap inside (2024.10 and later, and the seed),
  or on the error, (e - prevError)/dt (2023.11 and earlier, whose third argument is `updateError`);
* the integral limit: the firmware clamps the `integ` state; the paper's Simulink model saturates the
  integrator's output and leaves the state free (docs/SEED_MODEL.md §7.1).
"""

from __future__ import annotations

from .filter import Lpf2pData, lpf2p_apply, lpf2p_init

DEFAULT_PID_INTEGRATION_LIMIT = 5000.0
DEFAULT_PID_OUTPUT_LIMIT = 0.0


def constrain(value, low, high):
    """fminf(high, fmaxf(low, value)): a NaN value gives `low`."""
    value = value if value > low else low
    return value if value < high else high


class PidObject:
    __slots__ = (
        "desired",
        "error",
        "prev",  # prevMeasured (D on measurement) or prevError (D on error)
        "integ",
        "deriv",
        "kp",
        "ki",
        "kd",
        "kff",
        "out_p",
        "out_i",
        "out_d",
        "out_ff",
        "i_limit",
        "output_limit",
        "dt",
        "d_filter",
        "enable_d_filter",
        "d_on_measurement",
        "integral_limit_on_state",
        "k180",
        "k360",
        "zero",
    )

    def __init__(self, num: type, d_on_measurement: bool, integral_limit_on_state: bool) -> None:
        zero = num(0.0)
        self.zero = zero
        self.k180 = num(180.0)
        self.k360 = num(360.0)
        self.d_on_measurement = d_on_measurement
        self.integral_limit_on_state = integral_limit_on_state
        self.desired = self.error = self.prev = self.integ = self.deriv = zero
        self.kp = self.ki = self.kd = self.kff = zero
        self.out_p = self.out_i = self.out_d = self.out_ff = zero
        self.i_limit = num(DEFAULT_PID_INTEGRATION_LIMIT)
        self.output_limit = num(DEFAULT_PID_OUTPUT_LIMIT)
        self.dt = zero
        self.d_filter = Lpf2pData(zero)
        self.enable_d_filter = False


def pid_init(
    pid: PidObject,
    desired,
    kp: float,
    ki: float,
    kd: float,
    kff: float,
    dt,
    sampling_rate: float,
    cutoff_freq: float,
    enable_d_filter: bool,
) -> None:
    num = type(pid.zero)
    pid.error = pid.prev = pid.integ = pid.deriv = pid.zero
    pid.desired = num(desired)
    pid.kp = num(kp)
    pid.ki = num(ki)
    pid.kd = num(kd)
    pid.kff = num(kff)
    pid.i_limit = num(DEFAULT_PID_INTEGRATION_LIMIT)
    pid.output_limit = num(DEFAULT_PID_OUTPUT_LIMIT)
    pid.dt = dt
    pid.enable_d_filter = enable_d_filter
    if enable_d_filter:
        lpf2p_init(pid.d_filter, sampling_rate, cutoff_freq, num)


def pid_reset(pid: PidObject, actual) -> None:
    """pidReset. 2026.08 stores `actual` as prevMeasured; the 2023.11 pidReset zeroes prevError (pass
    zero)."""
    pid.error = pid.zero
    pid.prev = actual
    pid.integ = pid.zero
    pid.deriv = pid.zero


def _wrap(v, k180, k360):
    if v > k180:
        return v - k360
    if v < -k180:
        return v + k360
    return v


def pid_update(pid: PidObject, measured, *, is_yaw_angle: bool = False, update_error: bool = True):
    """One pidUpdate. The firmware's third argument changed meaning with the D term, so it is two here:
    `is_yaw_angle` (D on measurement, 2024.10+): wrap the error and the measured change to +-180 deg;
    `update_error` (D on error, 2023.11): recompute the error from desired - measured, or keep the one
    pidSetError set. Each is ignored by the other kind of PID."""
    zero = pid.zero
    dt = pid.dt
    desired = pid.desired
    d_on_measurement = pid.d_on_measurement
    if d_on_measurement:
        error = desired - measured
        if is_yaw_angle:
            error = _wrap(error, pid.k180, pid.k360)
        pid.error = error
    else:
        if update_error:
            pid.error = desired - measured
        error = pid.error

    out_p = pid.kp * error
    output = zero + out_p

    if d_on_measurement:
        delta = -(measured - pid.prev)
        if is_yaw_angle:
            delta = _wrap(delta, pid.k180, pid.k360)
        rate = delta / dt
    else:
        rate = (error - pid.prev) / dt
    deriv = lpf2p_apply(pid.d_filter, rate) if pid.enable_d_filter else rate
    if deriv != deriv:
        deriv = zero
    out_d = pid.kd * deriv
    output = output + out_d

    integ = pid.integ + (error * dt)
    i_limit = pid.i_limit
    if pid.integral_limit_on_state:
        if i_limit != zero:
            integ = constrain(integ, -i_limit, i_limit)
        out_i = pid.ki * integ
    else:  # seed-simulink: the state winds up, the integrator's output is saturated
        out_i = pid.ki * (constrain(integ, -i_limit, i_limit) if i_limit != zero else integ)
    output = output + out_i

    out_ff = pid.kff * desired
    output = output + out_ff

    output_limit = pid.output_limit
    if output_limit != zero:
        output = constrain(output, -output_limit, output_limit)

    pid.deriv = deriv
    pid.integ = integ
    pid.out_p, pid.out_d, pid.out_i, pid.out_ff = out_p, out_d, out_i, out_ff
    pid.prev = measured if d_on_measurement else error
    return output
