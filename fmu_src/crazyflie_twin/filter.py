"""The 2-pole Butterworth low-pass of the firmware (src/utils/src/filter.c: lpf2pInit, lpf2pApply).

Bilinear design with Q = 1/sqrt(2), direct form II, zero initial state; arithmetic and constants as in
docs/FIRMWARE.md §7 and §16.3. In float32 the coefficient design must call glibc's tanf (libm.py): numpy's tan
gives other bits for 1000/80, which changes 93 % of the filtered gyro samples.
"""

from __future__ import annotations

import math

import numpy as np

from .libm import from_bits, tanf

FLT_MAX = np.float32(3.4028235e38)
_F32 = {
    "pi": from_bits(0x40490FDB),
    "k2c": from_bits(0x3FB504F3),  # 2.0f * cosf(M_PI_F / 4.0f), folded by gcc
    "one": np.float32(1.0),
    "two": np.float32(2.0),
    "zero": np.float32(0.0),
}
_F64 = {"pi": math.pi, "k2c": 2.0 * math.cos(math.pi / 4.0), "one": 1.0, "two": 2.0, "zero": 0.0}


class Lpf2pData:
    __slots__ = ("a1", "a2", "b0", "b1", "b2", "delay_element_1", "delay_element_2")

    def __init__(self, zero) -> None:
        self.a1 = self.a2 = self.b0 = self.b1 = self.b2 = zero
        self.delay_element_1 = self.delay_element_2 = zero


def lpf2p_init(lpf: Lpf2pData, sample_freq: float, cutoff_freq: float, num: type = np.float32) -> None:
    """Set the coefficients for fs/fc and zero the delay line; does nothing when fc <= 0, as the firmware."""
    k = _F32 if num is np.float32 else _F64
    fs = num(sample_freq)
    fc = num(cutoff_freq)
    if fc <= k["zero"]:
        return
    fr = fs / fc
    if num is np.float32:
        ohm = np.float32(tanf(k["pi"] / fr))
    else:
        ohm = math.tan(k["pi"] / fr)
    ohm2 = ohm * ohm
    c = (k["one"] + (k["k2c"] * ohm)) + ohm2
    lpf.b0 = ohm2 / c
    lpf.b1 = k["two"] * lpf.b0
    lpf.b2 = lpf.b0
    lpf.a1 = (k["two"] * (ohm2 - k["one"])) / c
    lpf.a2 = ((k["one"] - (k["k2c"] * ohm)) + ohm2) / c
    lpf.delay_element_1 = k["zero"]
    lpf.delay_element_2 = k["zero"]


def lpf2p_apply(lpf: Lpf2pData, sample):
    d1 = lpf.delay_element_1
    d2 = lpf.delay_element_2
    w0 = (sample - (d1 * lpf.a1)) - (d2 * lpf.a2)
    if not abs(w0) <= FLT_MAX:  # isfinite, inlined by gcc as |w0| <= FLT_MAX
        w0 = sample
    out = ((w0 * lpf.b0) + (d1 * lpf.b1)) + (d2 * lpf.b2)
    lpf.delay_element_2 = d1
    lpf.delay_element_1 = w0
    return out
