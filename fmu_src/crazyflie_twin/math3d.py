"""The float32 vector and angle helpers the planner uses (src/modules/interface/math3d.h).

A vector is a tuple (x, y, z) of np.float32. Each function does the header's operations in its order (no fused
multiply-add, left-to-right sums), so the results are the firmware's bits; docs/FIRMWARE.md §17.2. fmodf and
floorf are exact operations, so the double versions of math give the float32 result exactly.
"""

from __future__ import annotations

import math

import numpy as np

from .libm import cosf, sinf

f32 = np.float32
ZERO = f32(0.0)
ONE = f32(1.0)
M_PI_F = f32(3.14159265358979323846)
TWO_PI_F = f32(2) * M_PI_F  # `2 * M_PI_F`: the int 2 converted to float, then one float multiply
DEG_PER_RAD = f32(180.0) / M_PI_F  # degrees(): (180.0f / M_PI_F) * radians
RAD_PER_DEG = M_PI_F / f32(180.0)  # radians(): (M_PI_F / 180.0f) * degrees
VZERO = (ZERO, ZERO, ZERO)


def radians(deg):
    return RAD_PER_DEG * deg


def degrees(rad):
    return DEG_PER_RAD * rad


def _fmodf(x, y):
    x, y = float(x), float(y)
    if math.isinf(x) or math.isnan(x) or math.isnan(y) or y == 0.0:
        return f32("nan")  # fmodf's domain errors; math.fmod would raise
    return f32(math.fmod(x, y))  # exact: fmod's result is representable


def normalize_radians(rad):
    """fmodf(rad + copysignf(pi, rad), 2 pi) - copysignf(pi, rad): changes in-range values by rounding."""
    signed_pi = f32(math.copysign(float(M_PI_F), float(rad)))
    return _fmodf(rad + signed_pi, TWO_PI_F) - signed_pi


def fmodf_floored(x, n):
    q = x / n
    return x - f32(math.floor(q)) * n if math.isfinite(q) else x - q * n


def shortest_signed_angle_radians(start, goal):
    diff = goal - start
    return fmodf_floored(diff + M_PI_F, TWO_PI_F) - M_PI_F


def vadd(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def vsub(a, b):
    # vadd(a, vneg(b)): a + (-b) is exactly a - b in IEEE arithmetic
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def vscl(s, v):
    return (s * v[0], s * v[1], s * v[2])


def vdiv(v, s):
    return vscl(ONE / s, v)


def vdot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def vmag(v):
    return np.sqrt(vdot(v, v))  # sqrtf is correctly rounded, as numpy's float32 sqrt


def vnormalize(v):
    return vdiv(v, vmag(v))


def vcross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def vorthunit(a, b_unit):
    return vsub(a, vscl(vdot(a, b_unit), b_unit))


def visnan(v) -> bool:
    return math.isnan(v[0]) or math.isnan(v[1]) or math.isnan(v[2])


# -- 3x3 matrices (rows of float32), only what mrotz and mvmul need -----------------------------------------


def _mscl(s, m):
    return [[s * e for e in row] for row in m]


def _madd(a, b):
    return [[x + y for x, y in zip(ra, rb, strict=True)] for ra, rb in zip(a, b, strict=True)]


def _mmul(a, b):
    out = []
    for i in range(3):
        row = []
        for j in range(3):
            acc = ZERO
            for k in range(3):
                acc = acc + a[i][k] * b[k][j]
            row.append(acc)
        out.append(row)
    return out


_MROTZ_CACHE: dict[int, list] = {}


def mrotz(angle):
    """maxisangle((0, 0, 1), angle): Rodrigues, I + sinf(a) K + (1 - cosf(a)) K K, with K = [e_z]x.
    A pure function of the angle, so it is cached by the angle's bits."""
    key = int(f32(angle).view(np.uint32))
    m = _MROTZ_CACHE.get(key)
    if m is None:
        k = [[ZERO, -ONE, ZERO], [ONE, ZERO, -ZERO], [-ZERO, ZERO, ZERO]]  # mcrossmat((0, 0, 1))
        eye = [[ONE, ZERO, ZERO], [ZERO, ONE, ZERO], [ZERO, ZERO, ONE]]
        s = f32(sinf(angle))
        c = f32(cosf(angle))
        m = _madd(_madd(eye, _mscl(s, k)), _mscl(ONE - c, _mmul(k, k)))
        if len(_MROTZ_CACHE) < 4096:
            _MROTZ_CACHE[key] = m
    return m


def mvmul(m, v):
    return tuple(row[0] * v[0] + row[1] * v[1] + row[2] * v[2] for row in m)
