"""The firmware's small scalar float helpers as kernels (plain Python and numba alike): math3d.h `clamp`,
num.c `constrain` (glibc `fminf`/`fmaxf`), `radians`/`degrees`, and C's float -> int16_t conversion.

Each is explicit about NaN and signed zeros, because the firmware's results there come from the exact
instruction sequence, not from an ideal min/max (docs/FIRMWARE.md §19.2):

- `clamp` compares `value < min`, then `value > max`: NaN passes through unchanged.
- `constrain` is `fminf(max, fmaxf(min, value))`. glibc 2.36 on x86-64 (the vectors' host) returns the
  other argument when one is NaN and the SECOND argument when both compare equal (maxss/minss), so
  `constrain(-0.0, 0, 1)` is -0.0 and a NaN value gives `min`.
- `f32_to_int16`: gcc converts float -> int16_t with cvttss2si (truncation toward zero to int32) and keeps the
  low 16 bits. NaN and values outside the int32 range give 0x80000000, whose low 16 bits are 0.
"""

from __future__ import annotations

import numpy as np

f32 = np.float32
M_PI_F = f32(3.14159265358979323846)
RAD_PER_DEG = M_PI_F / f32(180.0)  # radians(): (M_PI_F / 180.0f) * degrees, folded by gcc in float
DEG_PER_RAD = f32(180.0) / M_PI_F  # degrees(): (180.0f / M_PI_F) * radians
INT32_LOW = f32(-2147483648.0)  # -2^31, exact in float32
INT32_END = f32(2147483648.0)  # 2^31: the first float past INT32_MAX


def radians(deg):  # noqa: ANN001, ANN201 - a kernel
    return RAD_PER_DEG * deg


def degrees(rad):  # noqa: ANN001, ANN201 - a kernel
    return DEG_PER_RAD * rad


def clamp(value, lo, hi):  # noqa: ANN001, ANN201 - a kernel
    """math3d.h clamp: `if (value < min) return min; if (value > max) return max; return value;`"""
    if value < lo:
        return lo
    if value > hi:
        return hi
    return value


def fmaxf(x, y):  # noqa: ANN001, ANN201 - a kernel
    """glibc fmaxf (x86-64): the non-NaN argument if one is NaN, else maxss(x, y): x if x > y, else y."""
    if x != x:  # NaN
        return y
    if y != y:
        return x
    if x > y:
        return x
    return y


def fminf(x, y):  # noqa: ANN001, ANN201 - a kernel
    """glibc fminf (x86-64): the non-NaN argument if one is NaN, else minss(x, y): x if x < y, else y."""
    if x != x:
        return y
    if y != y:
        return x
    if x < y:
        return x
    return y


def constrain(value, lo, hi):  # noqa: ANN001, ANN201 - a kernel
    """num.c constrain: `fminf(maxVal, fmaxf(minVal, value))`."""
    return fminf(hi, fmaxf(lo, value))


def f32_to_int16(x):  # noqa: ANN001, ANN201 - a kernel
    """C's float -> int16_t as the host build does it: truncate toward 0 to int32, keep the low 16 bits.
    NaN and |x| >= 2^31 give 0 (cvttss2si's 0x80000000). Returns a Python int (numba: int64)."""
    if not (x >= INT32_LOW and x < INT32_END):  # also true for NaN
        return 0
    i = int(x)
    return ((i + 32768) & 0xFFFF) - 32768


def fmax_double(x, y):  # noqa: ANN001, ANN201 - a kernel
    """C `fmax` of two floats promoted to double, the result converted back to float: exact, since it is one
    of the two. glibc's x86-64 fmax treats NaN and ties as fmaxf does."""
    return fmaxf(x, y)
