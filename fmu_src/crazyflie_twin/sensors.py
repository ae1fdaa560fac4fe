"""The gyro path of the sensor driver (src/hal/src/sensors_bmi088_bmp3xx.c), and the paper's stand-in for it.

Firmware (docs/FIRMWARE.md §10, §16.3): each axis in deg/s goes through lpf2p(1000 Hz, 80 Hz), initialised
once at start-up with a zero state and never reset; the result is sensorData.gyro. The BMI088's on-chip 116 Hz
bandwidth is upstream of this and is the plant's business.

seed-simulink (docs/SEED_MODEL.md §4, §7.3; not the firmware): the paper's "116 Hz" block is the discrete
transfer function (1 - a) / (z + a) with a = exp(-2*pi*116/1000): y[k] = (1 - a) x[k], x[k+1] = -a x[k] +
u[k]. It is not a low-pass: its DC gain is (1 - a)/(1 + a) = 0.349 and its gain at 500 Hz is 1.
"""

from __future__ import annotations

import math

import numpy as np

from .filter import LPF_FIELDS, lpf2p_apply, lpf2p_init

GYRO_LPF_SAMPLE_FREQ = 1000.0
GYRO_LPF_CUTOFF_FREQ = 80.0
SEED_GYRO_BANDWIDTH = 116.0
SEED_GYRO_A = math.exp(-2.0 * math.pi * SEED_GYRO_BANDWIDTH / GYRO_LPF_SAMPLE_FREQ)


class GyroFilter:
    """The three per-axis filters; `apply` takes the raw deg/s values and writes the filtered ones."""

    __slots__ = ("kind", "lpf", "seed_x", "seed_y", "seed_z")

    def __init__(self, kind: str, num: type) -> None:
        self.kind = kind
        # the three axes' filters, one after the other in one array (filter.py's kernel form)
        self.lpf = np.zeros(3 * LPF_FIELDS, dtype=np.float32 if num is np.float32 else np.float64)
        self.seed_x = self.seed_y = self.seed_z = 0.0
        if kind == "lpf2p":
            for axis in range(3):
                lpf2p_init(self.lpf, axis * LPF_FIELDS, GYRO_LPF_SAMPLE_FREQ, GYRO_LPF_CUTOFF_FREQ)
        elif kind != "seed116":
            raise ValueError(f"unknown gyro filter kind {kind!r}")

    def apply(self, gyro, gx, gy, gz) -> None:
        if self.kind == "lpf2p":
            lpf = self.lpf
            gyro.x = lpf2p_apply(lpf, 0, gx)
            gyro.y = lpf2p_apply(lpf, LPF_FIELDS, gy)
            gyro.z = lpf2p_apply(lpf, 2 * LPF_FIELDS, gz)
        else:
            a = SEED_GYRO_A
            b = 1.0 - a
            gyro.x = b * self.seed_x
            gyro.y = b * self.seed_y
            gyro.z = b * self.seed_z
            self.seed_x = -a * self.seed_x + gx
            self.seed_y = -a * self.seed_y + gy
            self.seed_z = -a * self.seed_z + gz
