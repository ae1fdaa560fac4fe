"""The firmware's PID and 2-pole low-pass (crazyflie_twin pid.py, filter.py) over N lanes.

Same operations in the same order as the scalar twin, on arrays of the profile's number type (float32 for the
firmware, float64 for seed-simulink). A PID update can be restricted to the lanes of a mask (the position
PIDs run only in modeAbs): the others keep their state untouched, as if the scalar code had not called it.
"""

from __future__ import annotations

import math

import numpy as np

from harness.batch.lanes import Lanes, where
from harness.batch.vlibm import vlibm

FLT_MAX = np.float32(3.4028235e38)
PI_F32_BITS = 0x40490FDB
K2C_F32_BITS = 0x3FB504F3  # 2.0f * cosf(M_PI_F / 4.0f), folded by gcc (docs/FIRMWARE.md §16.3)


def f32_from_bits(b: int) -> np.float32:
    return np.array([b], dtype=np.uint32).view(np.float32)[0]


def lpf2p_coefficients(sample_freq: float, cutoff_freq: float, num: type) -> tuple:
    """(a1, a2, b0, b1, b2) of lpf2pInit in the number type (the same for every lane)."""
    if num is np.float32:
        one, two = np.float32(1.0), np.float32(2.0)
        pi, k2c = f32_from_bits(PI_F32_BITS), f32_from_bits(K2C_F32_BITS)
        fr = np.float32(sample_freq) / np.float32(cutoff_freq)
        ohm = vlibm().tanf(np.array([pi / fr], dtype=np.float32))[0]
    else:
        one, two, pi, k2c = 1.0, 2.0, math.pi, 2.0 * math.cos(math.pi / 4.0)
        ohm = math.tan(pi / (float(sample_freq) / float(cutoff_freq)))
    ohm2 = ohm * ohm
    c = (one + (k2c * ohm)) + ohm2
    b0 = ohm2 / c
    return (two * (ohm2 - one)) / c, ((one - (k2c * ohm)) + ohm2) / c, b0, two * b0, b0


class Lpf2p(Lanes):
    def __init__(self, n: int, coeffs: tuple, dtype: type) -> None:
        self.a1, self.a2, self.b0, self.b1, self.b2 = coeffs
        self.d1 = np.zeros(n, dtype=dtype)
        self.d2 = np.zeros(n, dtype=dtype)

    def apply(self, sample: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        d1, d2 = self.d1, self.d2
        w0 = (sample - (d1 * self.a1)) - (d2 * self.a2)
        w0 = np.where(np.abs(w0) <= FLT_MAX, w0, sample)  # isfinite as gcc inlines it
        out = ((w0 * self.b0) + (d1 * self.b1)) + (d2 * self.b2)
        self.d2 = where(mask, d1, d2)
        self.d1 = where(mask, w0, d1)
        return out

    def clear(self, mask: np.ndarray) -> None:
        """lpf2pInit's zeroing of the delay line on the lanes of mask (the coefficients do not change)."""
        self.d1 = np.where(mask, 0, self.d1).astype(self.d1.dtype)
        self.d2 = np.where(mask, 0, self.d2).astype(self.d2.dtype)


def constrain(value, low, high):
    """fminf(high, fmaxf(low, value)) as pid.constrain: a NaN value gives low."""
    value = np.where(value > low, value, low)
    return np.where(value < high, value, high)


def wrap180(v, k180, k360):
    return np.where(v > k180, v - k360, np.where(v < -k180, v + k360, v))


class BatchPid(Lanes):
    """One PID per lane: gains per lane, dt and integral limit shared, output limit per lane or 0."""

    def __init__(
        self,
        gains: dict[str, np.ndarray],
        dt,
        i_limit,
        *,
        num: type,
        d_on_measurement: bool,
        integral_limit_on_state: bool,
        d_filter: Lpf2p | None = None,
    ) -> None:
        n = gains["kp"].shape[0]
        self.num = num
        self.zero = num(0.0)
        self.k180, self.k360 = num(180.0), num(360.0)
        self.kp, self.ki, self.kd, self.kff = gains["kp"], gains["ki"], gains["kd"], gains["kff"]
        self.dt = dt
        self.i_limit = i_limit
        self.output_limit = self.zero  # a scalar 0 (no limit) or a per-lane array
        self.d_on_measurement = d_on_measurement
        self.integral_limit_on_state = integral_limit_on_state
        self.d_filter = d_filter
        dtype = gains["kp"].dtype
        self.error = np.zeros(n, dtype=dtype)
        self.prev = np.zeros(n, dtype=dtype)
        self.integ = np.zeros(n, dtype=dtype)

    def reset(self, actual, mask: np.ndarray | None) -> None:
        """pidReset on the lanes of mask: error, integral 0, prev = actual."""
        zero = self.zero
        dtype = self.prev.dtype
        self.error = where(mask, np.full_like(self.error, zero), self.error)
        self.prev = where(mask, np.broadcast_to(np.asarray(actual, dtype=dtype), self.prev.shape), self.prev)
        self.integ = where(mask, np.full_like(self.integ, zero), self.integ)

    def update(self, desired, measured, flag: bool, mask: np.ndarray | None = None):
        """pidUpdate; flag is isYawAngle (D on measurement) or updateError (D on error)."""
        zero = self.zero
        dt = self.dt
        if self.d_on_measurement:
            error = desired - measured
            if flag:
                error = wrap180(error, self.k180, self.k360)
            self.error = where(mask, error, self.error)
        else:
            if flag:
                self.error = where(mask, desired - measured, self.error)
            error = self.error
        if not self.d_on_measurement:
            rate = (error - self.prev) / dt
        elif flag:
            rate = wrap180(-(measured - self.prev), self.k180, self.k360) / dt
        else:
            rate = -(measured - self.prev) / dt
        deriv = self.d_filter.apply(rate, mask) if self.d_filter is not None else rate
        deriv = np.where(deriv != deriv, zero, deriv)
        # (((0 + P) + D) + I) + FF, the firmware's order
        output = (zero + (self.kp * error)) + (self.kd * deriv)
        integ = self.integ + (error * dt)
        limited = constrain(integ, -self.i_limit, self.i_limit) if self.i_limit != zero else integ
        if self.integral_limit_on_state:  # the firmware clamps the state; the seed lets it wind up
            integ = limited
        output = output + (self.ki * limited)
        output = output + (self.kff * desired)
        limit = self.output_limit
        if isinstance(limit, np.ndarray):
            output = np.where(limit != zero, constrain(output, -limit, limit), output)
        elif limit != zero:
            output = constrain(output, -limit, limit)
        self.integ = where(mask, integ, self.integ)
        self.prev = where(mask, measured if self.d_on_measurement else error, self.prev)
        return output
