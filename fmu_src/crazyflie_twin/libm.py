"""The C library's single-precision functions that the firmware calls, and float32 helpers.

The host-built firmware that produced the test vectors calls glibc's `tanf` (lpf2pInit), `sinf`/`cosf` (merged
into `sincosf` by gcc; glibc gives the same bits) in the position controller and `cbrtf` in the 2026.08
battery compensation (docs/FIRMWARE.md §16.10). numpy's float32 versions differ by an ulp on 11-38 % of
arguments, so these are called through ctypes. §16.10 also gives a fingerprint that tells glibc 2.36 apart
from numpy.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import struct

import numpy as np

f32 = np.float32


def _load_libm() -> ctypes.CDLL:
    for name in ("libm.so.6", ctypes.util.find_library("m")):
        if name:
            try:
                return ctypes.CDLL(name)
            except OSError:
                continue
    raise ImportError("crazyflie_twin needs the C math library (libm.so.6) for tanf, sinf, cosf and cbrtf")


_libm = _load_libm()


def _float_function(name: str):
    fn = getattr(_libm, name)
    fn.restype = ctypes.c_float
    fn.argtypes = [ctypes.c_float]
    return fn


def _float_function2(name: str):
    fn = getattr(_libm, name)
    fn.restype = ctypes.c_float
    fn.argtypes = [ctypes.c_float, ctypes.c_float]
    return fn


# Each returns a Python float that holds the binary32 result exactly.
tanf = _float_function("tanf")
sinf = _float_function("sinf")
cosf = _float_function("cosf")
cbrtf = _float_function("cbrtf")
# Brescianini's attitude error angle (acosf); kalmanCoreExternalizeState's Euler angles (asinf, atan2f,
# docs/FIRMWARE.md §18); atan2f also for Mellinger's yaw from a setpoint quaternion (quat2rpy).
acosf = _float_function("acosf")
asinf = _float_function("asinf")
atan2f = _float_function2("atan2f")


def bits(x: float) -> int:
    """The binary32 bit pattern of x (rounded to float32 first)."""
    return struct.unpack("<I", struct.pack("<f", float(x)))[0]


def from_bits(b: int) -> np.float32:
    """The float32 whose bit pattern is b."""
    return f32(struct.unpack("<f", struct.pack("<I", b))[0])


# (function, argument bits, glibc 2.36 result bits), docs/FIRMWARE.md §16.10.
FINGERPRINT = (
    ("tanf", 0x3E80ADFD, 0x3E837592),
    ("sinf", 0x3E896BC3, 0x3E87C6E6),
    ("cosf", 0xBF53DE3A, 0x3F2D3822),
    ("cbrtf", 0x41845EE6, 0x402315C1),
    ("cbrtf", 0x4230ECA2, 0x40625650),
)


def fingerprint_mismatches() -> list[str]:
    """The fingerprint calls whose result differs from glibc 2.36's; empty when the vectors' libm is here."""
    fns = {"tanf": tanf, "sinf": sinf, "cosf": cosf, "cbrtf": cbrtf}
    out = []
    for name, arg, expected in FINGERPRINT:
        got = bits(fns[name](float(from_bits(arg))))
        if got != expected:
            out.append(f"{name}({arg:08x}) = {got:08x}, glibc 2.36 gives {expected:08x}")
    return out
