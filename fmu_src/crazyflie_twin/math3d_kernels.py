"""The math3d.h vector and quaternion operations the Mellinger and Brescianini controllers use, as kernels.

A vector is a tuple (x, y, z) of np.float32, a quaternion a tuple (x, y, z, w) (the header's field order).
Every function does the header's operations in its order: sums left to right, `vdiv(v, s)` as a multiply
by `1.0f / s`, `vnormalize` as `vdiv(v, sqrtf(vdot(v, v)))`, no fused multiply-add. They run as plain Python
(numpy float32 scalars) and compile with numba unchanged (docs/FIRMWARE.md §19.2 has the arithmetic rules).
"""

from __future__ import annotations

import math

import numpy as np

from .libm import atan2f, cosf, sinf

f32 = np.float32
ZERO = f32(0.0)
ONE = f32(1.0)
TWO = f32(2.0)
# sqrtf of a negative number: the x86 default NaN (sign bit set), as glibc's sqrtf returns it
NEG_NAN = np.array([0xFFC00000], dtype=np.uint32).view(np.float32)[0]


def sqrtf(x):  # noqa: ANN001, ANN201 - a kernel
    """sqrtf: correctly rounded, so the double square root of the float rounds to the same float. math.sqrt
    would raise for x < 0 in plain Python; sqrtf gives the default NaN there."""
    if x < ZERO:
        return NEG_NAN
    return f32(math.sqrt(x))


def vdot(a, b):  # noqa: ANN001, ANN201 - a kernel
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def vnormalize(v):  # noqa: ANN001, ANN201 - a kernel
    """vdiv(v, vmag(v)) = vscl(1.0f / sqrtf(vdot(v, v)), v)."""
    s = ONE / sqrtf(vdot(v, v))
    return (s * v[0], s * v[1], s * v[2])


def vcross(a, b):  # noqa: ANN001, ANN201 - a kernel
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def mvmul_rows(r0, r1, r2, v):  # noqa: ANN001, ANN201 - a kernel
    """mvmul(a, v) with the matrix given by its rows: each row's dot product, left to right."""
    return (
        r0[0] * v[0] + r0[1] * v[1] + r0[2] * v[2],
        r1[0] * v[0] + r1[1] * v[1] + r1[2] * v[2],
        r2[0] * v[0] + r2[1] * v[1] + r2[2] * v[2],
    )


def quat2rotmat(q):  # noqa: ANN001, ANN201 - a kernel
    """The rotation matrix of q = (x, y, z, w), row-major 9-tuple, with the header's expressions."""
    x, y, z, w = q
    return (
        ONE - TWO * y * y - TWO * z * z,
        TWO * x * y - TWO * z * w,
        TWO * x * z + TWO * y * w,
        TWO * x * y + TWO * z * w,
        ONE - TWO * x * x - TWO * z * z,
        TWO * y * z - TWO * x * w,
        TWO * x * z - TWO * y * w,
        TWO * y * z + TWO * x * w,
        ONE - TWO * x * x - TWO * y * y,
    )


def qqmul(q, p):  # noqa: ANN001, ANN201 - a kernel
    """The Hamilton product q p of (x, y, z, w) quaternions, in the header's term order."""
    qx, qy, qz, qw = q
    px, py, pz, pw = p
    return (
        qw * px + qz * py - qy * pz + qx * pw,
        -qz * px + qw * py + qx * pz + qy * pw,
        qy * px - qx * py + qw * pz + qz * pw,
        -qx * px - qy * py - qz * pz + qw * pw,
    )


def qinv(q):  # noqa: ANN001, ANN201 - a kernel
    return (-q[0], -q[1], -q[2], q[3])


def qneg(q):  # noqa: ANN001, ANN201 - a kernel
    return (-q[0], -q[1], -q[2], -q[3])


def qnormalize(q):  # noqa: ANN001, ANN201 - a kernel
    """`s = 1.0f / sqrtf(qdot(q, q))`, qdot summing x, y, z, w in that order."""
    s = ONE / sqrtf(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (s * q[0], s * q[1], s * q[2], s * q[3])


def rpy2quat(roll, pitch, yaw):  # noqa: ANN001, ANN201 - a kernel
    """The quaternion of roll, pitch, yaw (rad): half-angle cosf/sinf, then the header's four sums."""
    cr = f32(cosf(roll / TWO))
    sr = f32(sinf(roll / TWO))
    cp = f32(cosf(pitch / TWO))
    sp = f32(sinf(pitch / TWO))
    cy = f32(cosf(yaw / TWO))
    sy = f32(sinf(yaw / TWO))
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def quat2yaw(q):  # noqa: ANN001, ANN201 - a kernel
    """quat2rpy(q).z: `atan2f(2.0f * (w*z + x*y), 1 - 2 * (fsqr(y) + fsqr(z)))` (the roll and pitch the
    header also computes are unused by the controllers)."""
    x, y, z, w = q
    return f32(atan2f(TWO * (w * z + x * y), ONE - TWO * (y * y + z * z)))
