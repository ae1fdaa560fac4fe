"""What the aircraft's sensors would report: the BMI088 IMU as the firmware's driver reads it, and a
motion-capture position stream. Seeded, and off unless asked for; nothing in the plant calls this yet.

IMU (sensors_bmi088_bmp3xx.c, both releases): the gyro at ±2000 °/s and the accelerometer at ±24 g, 16-bit
two's complement samples (BMI088 data sheet BST-BMI088-DS001, register descriptions: ±32767 LSB at full
scale), scaled by the driver's `SENSORS_BMI088_DEG_PER_LSB_CFG` = 2·2000/65536 °/s and
`SENSORS_BMI088_G_PER_LSB_CFG` = 2·24/65536 g per LSB. Both factors are exact binary fractions (125/2048 and
3/4096), so a count times its factor is the same number in float32 and in double. The body frame is the
firmware's (x forward, z up; at rest the accelerometer reads +1 g on z, the data sheet's "sensing axes
orientation"). The driver's gyro-bias calibration, accelerometer scale and low-pass filters are the
twin's (crazyflie_twin.sensors), not modelled here. Noise: white per sample, with a bias that random-walks;
all three are per-sample standard deviations given by the caller, 0 by default. The data sheet's noise-density
figures were not available to this project when this was written, so no default claims them (a sample's
white-noise deviation is the density times the square root of the bandwidth the driver configures: 116 Hz for
the gyro, the OSR4 setting at 1600 Hz for the accelerometer).

Motion capture (crtp_localization_service.c's external position): the true position, delayed by a latency and
sampled at a fixed period, plus white noise.

Kernel form (docs/ARCHITECTURE.md): plain Python over floats and ints; the random numbers are drawn outside
(make_normals, a seeded numpy Generator) and handed in, so plain Python and a compiled lane give the same
values.
"""

from __future__ import annotations

import math

import numpy as np

GYRO_FULL_SCALE_DPS = 2000.0
ACC_FULL_SCALE_G = 24.0
GYRO_DPS_PER_LSB = (2.0 * GYRO_FULL_SCALE_DPS) / 65536.0  # SENSORS_BMI088_DEG_PER_LSB_CFG
ACC_G_PER_LSB = (2.0 * ACC_FULL_SCALE_G) / 65536.0  # SENSORS_BMI088_G_PER_LSB_CFG
GRAVITY = 9.81  # the firmware's GRAVITY_MAGNITUDE: the driver's 1 g
INT16_MAX = 32767
INT16_MIN = -32768
RAD_TO_DEG = 180.0 / math.pi


def adc_count(value, lsb):  # noqa: ANN001, ANN201 - a kernel
    """The int16 sample nearest to value/lsb, saturated at the int16 range; NaN reads as 0 (a converter has
    no NaN). The converter's own rounding is not documented; halves go away from zero here (an assumption)."""
    if value != value:
        return 0
    c = value / lsb
    if c >= INT16_MAX:
        return INT16_MAX
    if c <= INT16_MIN:
        return INT16_MIN
    return int(math.floor(c + 0.5)) if c >= 0.0 else -int(math.floor(-c + 0.5))


def gyro_sample(wx, wy, wz, bx, by, bz, nx, ny, nz, sigma_dps):  # noqa: ANN001, ANN201, PLR0913 - a kernel
    """(counts x, y, z, deg/s x, y, z): body rates (rad/s) plus bias (deg/s) and sigma_dps times the standard
    normal draws, sampled at ±2000 °/s and scaled as the driver scales them."""
    cx = adc_count(wx * RAD_TO_DEG + bx + sigma_dps * nx, GYRO_DPS_PER_LSB)
    cy = adc_count(wy * RAD_TO_DEG + by + sigma_dps * ny, GYRO_DPS_PER_LSB)
    cz = adc_count(wz * RAD_TO_DEG + bz + sigma_dps * nz, GYRO_DPS_PER_LSB)
    return cx, cy, cz, cx * GYRO_DPS_PER_LSB, cy * GYRO_DPS_PER_LSB, cz * GYRO_DPS_PER_LSB


def acc_sample(fx, fy, fz, bx, by, bz, nx, ny, nz, sigma_g):  # noqa: ANN001, ANN201, PLR0913 - a kernel
    """(counts x, y, z, g x, y, z): specific force (m/s², body) in g plus bias (g) and sigma_g times the
    standard normal draws, sampled at ±24 g and scaled as the driver scales them."""
    cx = adc_count(fx / GRAVITY + bx + sigma_g * nx, ACC_G_PER_LSB)
    cy = adc_count(fy / GRAVITY + by + sigma_g * ny, ACC_G_PER_LSB)
    cz = adc_count(fz / GRAVITY + bz + sigma_g * nz, ACC_G_PER_LSB)
    return cx, cy, cz, cx * ACC_G_PER_LSB, cy * ACC_G_PER_LSB, cz * ACC_G_PER_LSB


def bias_walk(bx, by, bz, nx, ny, nz, sigma_step):  # noqa: ANN001, ANN201, PLR0913 - a kernel
    """One sample's random-walk step of a bias: b + sigma_step * n per axis."""
    return bx + sigma_step * nx, by + sigma_step * ny, bz + sigma_step * nz


def mocap_due(now_ms, period_ms, phase_ms):  # noqa: ANN001, ANN201 - a kernel
    """Whether a motion-capture sample arrives in tick now_ms (every period_ms, offset by phase_ms)."""
    return period_ms > 0 and (now_ms - phase_ms) % period_ms == 0


def mocap_sample(px, py, pz, nx, ny, nz, sigma_m):  # noqa: ANN001, ANN201, PLR0913 - a kernel
    """A measured position: the (delayed) true position plus sigma_m times the standard normal draws."""
    return px + sigma_m * nx, py + sigma_m * ny, pz + sigma_m * nz


def make_normals(seed: int, samples: int, channels: int) -> np.ndarray:
    """Standard normal draws (samples, channels) from numpy's default_rng(seed): the same for every engine."""
    if samples < 0 or channels < 1:
        raise ValueError(f"need samples >= 0 and channels >= 1, got {samples} and {channels}")
    return np.random.default_rng(seed).standard_normal((samples, channels))


class MocapDelay:
    """The true positions of the last latency_ms ticks, so that a sample in tick n reports tick n - latency.

    Plain Python around the kernels (a ring buffer); before the first latency_ms ticks it reports the first
    position it was given."""

    def __init__(self, latency_ms: int) -> None:
        if latency_ms < 0:
            raise ValueError(f"motion-capture latency must be >= 0 ms, got {latency_ms}")
        self.latency_ms = latency_ms
        self._ring: list[tuple[float, float, float]] = []
        self._head = 0

    def push(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        """Store this tick's true position; return the one latency_ms ticks ago."""
        if self.latency_ms == 0:
            return (x, y, z)
        if not self._ring:
            self._ring = [(x, y, z)] * self.latency_ms
        old = self._ring[self._head]
        self._ring[self._head] = (x, y, z)
        self._head = (self._head + 1) % self.latency_ms
        return old
