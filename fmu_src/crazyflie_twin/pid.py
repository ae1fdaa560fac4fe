"""The firmware's discrete PID (src/utils/src/pid.c, pid.h): pidInit, pidReset, pidUpdate.

Order of operations and types follow docs/FIRMWARE.md §6 and §16.4: the output is (((0 + outP) + outD) + outI)
+ outFF, then the output clamp. Two behaviours depend on the profile:
* the D term: on the measurement, -(m - prev)/dt with the yaw wrap inside (2024.10 and later, and the seed),
  or on the error, (e - prevError)/dt (2023.11 and earlier, whose third argument is `updateError`);
* the integral limit: the firmware clamps the `integ` state; the paper's Simulink model saturates the
  integrator's output and leaves the state free (docs/SEED_MODEL.md §7.1).

Kernel form (docs/ARCHITECTURE.md "One source for both engines"): a PidObject is one array of PID_FIELDS
entries of the profile's number type, its D-filter included (filter.py, at PID_LPF). The constants the
arithmetic needs (0, 180, 360) and the profile's two flags live in the array too, so that one kernel serves
float32 and the seed's double, as plain Python in the FMU and compiled in the batched engine.
"""

from __future__ import annotations

import numpy as np

from .filter import LPF_FIELDS, lpf2p_apply, lpf2p_init

DEFAULT_PID_INTEGRATION_LIMIT = 5000.0
DEFAULT_PID_OUTPUT_LIMIT = 0.0

(
    DESIRED, ERROR, PREV, INTEG, DERIV, KP, KI, KD, KFF, OUT_P, OUT_I, OUT_D, OUT_FF, I_LIMIT, OUTPUT_LIMIT,
    DT, K180, K360, ZERO, D_FILTER_ON, D_ON_MEASUREMENT, LIMIT_ON_STATE,
) = range(22)  # fmt: skip
# PREV is prevMeasured (D on measurement) or prevError (D on error)
PID_LPF = 22
PID_FIELDS = PID_LPF + LPF_FIELDS
GAINS = {"kp": KP, "ki": KI, "kd": KD, "kff": KFF}


def new_pid(num: type, d_on_measurement: bool, integral_limit_on_state: bool) -> np.ndarray:
    """A zeroed PidObject in the number type (np.float32 or float) with the profile's D term and limit."""
    a = np.zeros(PID_FIELDS, dtype=np.float32 if num is np.float32 else np.float64)
    a[K180], a[K360] = 180.0, 360.0
    a[I_LIMIT] = DEFAULT_PID_INTEGRATION_LIMIT
    a[D_ON_MEASUREMENT] = 1.0 if d_on_measurement else 0.0
    a[LIMIT_ON_STATE] = 1.0 if integral_limit_on_state else 0.0
    return a


def pid_init(
    a: np.ndarray,
    desired: float,
    kp: float,
    ki: float,
    kd: float,
    kff: float,
    dt: float,
    sampling_rate: float,
    cutoff_freq: float,
    enable_d_filter: bool,
) -> None:
    """pidInit: gains, dt, default limits, a zero state and (when enabled) the D-filter."""
    a[ERROR] = a[PREV] = a[INTEG] = a[DERIV] = 0.0
    a[DESIRED], a[KP], a[KI], a[KD], a[KFF], a[DT] = desired, kp, ki, kd, kff, dt
    a[I_LIMIT] = DEFAULT_PID_INTEGRATION_LIMIT
    a[OUTPUT_LIMIT] = DEFAULT_PID_OUTPUT_LIMIT
    a[D_FILTER_ON] = 1.0 if enable_d_filter else 0.0
    if enable_d_filter:
        lpf2p_init(a, PID_LPF, sampling_rate, cutoff_freq)


def constrain(value, low, high):  # noqa: ANN001, ANN201 - a kernel
    """fminf(high, fmaxf(low, value)): a NaN value gives `low`."""
    value = value if value > low else low
    return value if value < high else high


def wrap180(v, k180, k360):  # noqa: ANN001, ANN201 - a kernel
    if v > k180:
        return v - k360
    if v < -k180:
        return v + k360
    return v


def pid_reset(a, actual):  # noqa: ANN001, ANN201 - a kernel
    """pidReset. 2026.08 stores `actual` as prevMeasured; the 2023.11 pidReset zeroes prevError (pass
    zero)."""
    a[ERROR] = 0
    a[PREV] = actual
    a[INTEG] = 0
    a[DERIV] = 0


def pid_update(a, desired, measured, is_yaw_angle, update_error):  # noqa: ANN001, ANN201 - a kernel
    """pid.desired = desired, then one pidUpdate. The firmware's third argument changed meaning with the D
    term, so it is two here: `is_yaw_angle` (D on measurement, 2024.10+): wrap the error and the measured
    change to +-180 deg; `update_error` (D on error, 2023.11): recompute the error from desired - measured,
    or keep the one pidSetError set. Each is ignored by the other kind of PID."""
    zero = a[ZERO]
    dt = a[DT]
    a[DESIRED] = desired
    desired = a[DESIRED]  # as stored: in the number type
    d_on_measurement = a[D_ON_MEASUREMENT] != zero
    if d_on_measurement:
        error = desired - measured
        if is_yaw_angle:
            error = wrap180(error, a[K180], a[K360])
        a[ERROR] = error
    elif update_error:
        a[ERROR] = desired - measured
    error = a[ERROR]

    out_p = a[KP] * error
    output = zero + out_p

    if d_on_measurement:
        delta = -(measured - a[PREV])
        if is_yaw_angle:
            delta = wrap180(delta, a[K180], a[K360])
        rate = delta / dt
    else:
        rate = (error - a[PREV]) / dt
    deriv = lpf2p_apply(a, PID_LPF, rate) if a[D_FILTER_ON] != zero else rate
    if deriv != deriv:
        deriv = zero
    out_d = a[KD] * deriv
    output = output + out_d

    integ = a[INTEG] + (error * dt)
    i_limit = a[I_LIMIT]
    if a[LIMIT_ON_STATE] != zero:
        if i_limit != zero:
            integ = constrain(integ, -i_limit, i_limit)
        out_i = a[KI] * integ
    else:  # seed-simulink: the state winds up, the integrator's output is saturated
        out_i = a[KI] * (constrain(integ, -i_limit, i_limit) if i_limit != zero else integ)
    output = output + out_i

    out_ff = a[KFF] * desired
    output = output + out_ff

    output_limit = a[OUTPUT_LIMIT]
    if output_limit != zero:
        output = constrain(output, -output_limit, output_limit)

    a[DERIV] = deriv
    a[INTEG] = integ
    a[OUT_P], a[OUT_D], a[OUT_I], a[OUT_FF] = out_p, out_d, out_i, out_ff
    a[PREV] = measured if d_on_measurement else error
    return output
