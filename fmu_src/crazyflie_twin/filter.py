"""The 2-pole Butterworth low-pass of the firmware (src/utils/src/filter.c: lpf2pInit, lpf2pApply).

Bilinear design with Q = 1/sqrt(2), direct form II, zero initial state; arithmetic and constants as in
docs/FIRMWARE.md §7 and §16.3. In float32 the coefficient design must call glibc's tanf (libm.py): numpy's tan
gives other bits for 1000/80, which changes 93 % of the filtered gyro samples.

Kernel form (docs/ARCHITECTURE.md "One source for both engines"): a filter is LPF_FIELDS consecutive entries
of an array of the profile's number type, at any offset o, so that a PID carries its D-filter inside its own
array. lpf2p_apply and lpf2p_clear run as plain Python in the FMU and compiled in the batched engine.
"""

from __future__ import annotations

import math

import numpy as np

from .libm import from_bits, tanf

FLT_MAX = np.float32(3.4028235e38)
LPF_A1, LPF_A2, LPF_B0, LPF_B1, LPF_B2, LPF_D1, LPF_D2 = range(7)
LPF_FIELDS = 7

_F32 = {
    "pi": from_bits(0x40490FDB),
    "k2c": from_bits(0x3FB504F3),  # 2.0f * cosf(M_PI_F / 4.0f), folded by gcc
    "one": np.float32(1.0),
    "two": np.float32(2.0),
    "zero": np.float32(0.0),
}
_F64 = {"pi": math.pi, "k2c": 2.0 * math.cos(math.pi / 4.0), "one": 1.0, "two": 2.0, "zero": 0.0}


def lpf2p_coefficients(sample_freq: float, cutoff_freq: float, num: type = np.float32) -> tuple | None:
    """lpf2pInit's (a1, a2, b0, b1, b2) for fs/fc in the number type; None when fc <= 0."""
    k = _F32 if num is np.float32 else _F64
    fs = num(sample_freq)
    fc = num(cutoff_freq)
    if fc <= k["zero"]:
        return None
    fr = fs / fc
    ohm = np.float32(tanf(k["pi"] / fr)) if num is np.float32 else math.tan(k["pi"] / fr)
    ohm2 = ohm * ohm
    c = (k["one"] + (k["k2c"] * ohm)) + ohm2
    b0 = ohm2 / c
    a1 = (k["two"] * (ohm2 - k["one"])) / c
    a2 = ((k["one"] - (k["k2c"] * ohm)) + ohm2) / c
    return a1, a2, b0, k["two"] * b0, b0


def lpf2p_init(a: np.ndarray, o: int, sample_freq: float, cutoff_freq: float) -> None:
    """lpf2pInit into a[o:o + LPF_FIELDS]: coefficients and a zero delay line; nothing when fc <= 0."""
    coeffs = lpf2p_coefficients(sample_freq, cutoff_freq, np.float32 if a.dtype == np.float32 else float)
    if coeffs is None:
        return
    a[o + LPF_A1], a[o + LPF_A2], a[o + LPF_B0], a[o + LPF_B1], a[o + LPF_B2] = coeffs
    a[o + LPF_D1] = 0
    a[o + LPF_D2] = 0


def new_lpf2p(num: type, sample_freq: float, cutoff_freq: float) -> np.ndarray:
    """A stand-alone filter (offset 0) in the number type, initialised."""
    a = np.zeros(LPF_FIELDS, dtype=np.float32 if num is np.float32 else np.float64)
    lpf2p_init(a, 0, sample_freq, cutoff_freq)
    return a


def lpf2p_apply(a, o, sample):  # noqa: ANN001, ANN201 - a kernel
    d1 = a[o + LPF_D1]
    d2 = a[o + LPF_D2]
    w0 = (sample - (d1 * a[o + LPF_A1])) - (d2 * a[o + LPF_A2])
    if not abs(w0) <= FLT_MAX:  # isfinite, inlined by gcc as |w0| <= FLT_MAX
        w0 = sample
    out = ((w0 * a[o + LPF_B0]) + (d1 * a[o + LPF_B1])) + (d2 * a[o + LPF_B2])
    a[o + LPF_D2] = d1
    a[o + LPF_D1] = w0
    return out


def lpf2p_clear(a, o):  # noqa: ANN001, ANN201 - a kernel
    """lpf2pInit with unchanged fs and fc: the coefficients come out the same, the delay line is zeroed."""
    a[o + LPF_D1] = 0
    a[o + LPF_D2] = 0
