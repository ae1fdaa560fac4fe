"""The plant's per-substep arithmetic as kernels over scalars: the one source for both engines.

The scalar Plant (model.py, inside the FMU) calls these as plain Python on floats. The batched engine
(harness/batch/compiled.py) compiles the very same functions with numba and loops them over its lanes, so a
lane is the scalar model by construction. To stay compilable they use only what numba's nopython mode
types: float and bool scalars, flat tuples of them, `math`, and calls to the other kernels by their module
global name (the batch compiles each callee first and hands it to its callers under that name). No closures,
no objects, no numpy: the FMU's run-time dependencies stay Python and numpy.

Argument layout (built once per plant, model.Plant._kernel_constants):
- body: (ixx, iyy, izz, ixy, ixz, iyz, j11, j12, j13, j22, j23, j33, 1/m, g), j the inverse inertia;
- motors: (F0, τx0, τy0, τz0, b1, b2, b3, b4, k_t, k_q, (d/2)·k_t, m·g, 1/tau_motor, J_rotor), the wrench
  and eq. (13) speeds at the nominal voltage for the held PWM, then the constants;
- y: (px, py, pz, vx, vy, vz, qw, qx, qy, qz, p, q, r, ω1, ω2, ω3, ω4).
"""

from __future__ import annotations

import math

from .ground import touchdown
from .rotors import body_wrench as _wrench
from .rotors import lag_stages as _lag_stages
from .rotors import yaw_sums as _against_spin

BODY_FIELDS = 14
MOTOR_FIELDS = 14
STATE_FIELDS = 17


def rates(body, f, tx, ty, tz, qw, qx, qy, qz, wp, wq, wr):  # noqa: ANN001, ANN201 - a kernel
    """(ax, ay, az, q̇w, q̇x, q̇y, q̇z, ṗ, q̇, ṙ): thrust along body z, gravity, Euler's equation."""
    ixx, iyy, izz, ixy, ixz, iyz, j11, j12, j13, j22, j23, j33, inv_m, g = body
    hx = ixx * wp + ixy * wq + ixz * wr
    hy = ixy * wp + iyy * wq + iyz * wr
    hz = ixz * wp + iyz * wq + izz * wr
    ex = tx - (wq * hz - wr * hy)
    ey = ty - (wr * hx - wp * hz)
    ez = tz - (wp * hy - wq * hx)
    # thrust along the body z axis of the normalised stage quaternion (RK4 stages leave |q| != 1)
    fs = f * inv_m / (qw * qw + qx * qx + qy * qy + qz * qz)
    return (
        fs * 2.0 * (qx * qz + qw * qy),
        fs * 2.0 * (qy * qz - qw * qx),
        fs * (qw * qw - qx * qx - qy * qy + qz * qz) - g,
        -0.5 * (qx * wp + qy * wq + qz * wr),
        0.5 * (qw * wp + qy * wr - qz * wq),
        0.5 * (qw * wq - qx * wr + qz * wp),
        0.5 * (qw * wr + qx * wq - qy * wp),
        j11 * ex + j12 * ey + j13 * ez,
        j12 * ex + j22 * ey + j23 * ez,
        j13 * ex + j23 * ey + j33 * ez,
    )


def rk4_substep(body, motors, y, s1, s2, s3, dt, lag, on_ground, has_ground):  # noqa: ANN001, ANN201, PLR0913
    """One classical-RK4 substep of length dt of the quaternion-rk4 plant without plant effects.

    s1, s2, s3: V/V_nominal at the substep's start, middle and end. lag: the first-order rotor lag is on.
    Returns (y after the substep, on_ground after it). On the floor with thrust <= m·g the body is held and
    only the rotors advance; a substep that ends below z = 0 touches down."""
    f0, tx0, ty0, tz0, b1, b2, b3, b4, kt, kq, akt, weight, inv_tau, jr = motors
    px, py, pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr, o1, o2, o3, o4 = y
    h2, h6 = 0.5 * dt, dt / 6.0
    if lag:
        # rotor speeds at the four RK4 stages (their ODE does not depend on the body)
        (d1a, d2a, d3a, d4a, e1, e2, e3, e4, d1b, d2b, d3b, d4b, g1, g2, g3, g4,
         d1c, d2c, d3c, d4c, k1, k2, k3, k4, d1d, d2d, d3d, d4d) = _lag_stages(
            o1, o2, o3, o4, b1 * s1, b2 * s1, b3 * s1, b4 * s1,
            b1 * s2, b2 * s2, b3 * s2, b4 * s2, b1 * s3, b2 * s3, b3 * s3, b4 * s3, inv_tau, h2, dt,
        )  # fmt: skip
        q1, q2, q3, q4 = o1 * o1, o2 * o2, o3 * o3, o4 * o4
        fa, txa, tya, tza = _wrench(q1, q2, q3, q4, q1, q2, q3, q4, kt, akt, kq)
        # the rotors advance whether or not the body leaves the floor
        n1 = o1 + h6 * (d1a + 2.0 * (d1b + d1c) + d1d)
        n2 = o2 + h6 * (d2a + 2.0 * (d2b + d2c) + d2d)
        n3 = o3 + h6 * (d3a + 2.0 * (d3b + d3c) + d3d)
        n4 = o4 + h6 * (d4a + 2.0 * (d4b + d4c) + d4d)
        if on_ground and fa <= weight:
            return (px, py, pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr, n1, n2, n3, n4), True
        q1, q2, q3, q4 = e1 * e1, e2 * e2, e3 * e3, e4 * e4
        fb, txb, tyb, tzb = _wrench(q1, q2, q3, q4, q1, q2, q3, q4, kt, akt, kq)
        q1, q2, q3, q4 = g1 * g1, g2 * g2, g3 * g3, g4 * g4
        fc, txc, tyc, tzc = _wrench(q1, q2, q3, q4, q1, q2, q3, q4, kt, akt, kq)
        q1, q2, q3, q4 = k1 * k1, k2 * k2, k3 * k3, k4 * k4
        fd, txd, tyd, tzd = _wrench(q1, q2, q3, q4, q1, q2, q3, q4, kt, akt, kq)
        if jr:
            # the motors' reaction to accelerating the rotors, signed like their drag torques:
            # τz += J·Σ −spin_i·ω̇_i
            ra, rb, rc, rd = _against_spin(
                d1a, d2a, d3a, d4a, d1b, d2b, d3b, d4b, d1c, d2c, d3c, d4c, d1d, d2d, d3d, d4d
            )
            tza += jr * ra
            tzb += jr * rb
            tzc += jr * rc
            tzd += jr * rd
    else:
        n1, n2, n3, n4 = o1, o2, o3, o4
        sa, sb, sd = s1 * s1, s2 * s2, s3 * s3
        fa = f0 * sa
        if on_ground and fa <= weight:
            return (px, py, pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr, n1, n2, n3, n4), True
        txa, tya, tza = tx0 * sa, ty0 * sa, tz0 * sa
        fb, txb, tyb, tzb = f0 * sb, tx0 * sb, ty0 * sb, tz0 * sb
        fc, txc, tyc, tzc = fb, txb, tyb, tzb
        fd, txd, tyd, tzd = f0 * sd, tx0 * sd, ty0 * sd, tz0 * sd
    a1x, a1y, a1z, c1w, c1x, c1y, c1z, r1p, r1q, r1r = rates(
        body, fa, txa, tya, tza, qw, qx, qy, qz, wp, wq, wr
    )
    a2x, a2y, a2z, c2w, c2x, c2y, c2z, r2p, r2q, r2r = rates(
        body, fb, txb, tyb, tzb,
        qw + h2 * c1w, qx + h2 * c1x, qy + h2 * c1y, qz + h2 * c1z,
        wp + h2 * r1p, wq + h2 * r1q, wr + h2 * r1r,
    )  # fmt: skip
    a3x, a3y, a3z, c3w, c3x, c3y, c3z, r3p, r3q, r3r = rates(
        body, fc, txc, tyc, tzc,
        qw + h2 * c2w, qx + h2 * c2x, qy + h2 * c2y, qz + h2 * c2z,
        wp + h2 * r2p, wq + h2 * r2q, wr + h2 * r2r,
    )  # fmt: skip
    a4x, a4y, a4z, c4w, c4x, c4y, c4z, r4p, r4q, r4r = rates(
        body, fd, txd, tyd, tzd,
        qw + dt * c3w, qx + dt * c3x, qy + dt * c3y, qz + dt * c3z,
        wp + dt * r3p, wq + dt * r3q, wr + dt * r3r,
    )  # fmt: skip
    hh6 = dt * h6
    px += dt * vx + hh6 * (a1x + a2x + a3x)
    py += dt * vy + hh6 * (a1y + a2y + a3y)
    pz += dt * vz + hh6 * (a1z + a2z + a3z)
    vx += h6 * (a1x + 2.0 * (a2x + a3x) + a4x)
    vy += h6 * (a1y + 2.0 * (a2y + a3y) + a4y)
    vz += h6 * (a1z + 2.0 * (a2z + a3z) + a4z)
    wp += h6 * (r1p + 2.0 * (r2p + r3p) + r4p)
    wq += h6 * (r1q + 2.0 * (r2q + r3q) + r4q)
    wr += h6 * (r1r + 2.0 * (r2r + r3r) + r4r)
    qw += h6 * (c1w + 2.0 * (c2w + c3w) + c4w)
    qx += h6 * (c1x + 2.0 * (c2x + c3x) + c4x)
    qy += h6 * (c1y + 2.0 * (c2y + c3y) + c4y)
    qz += h6 * (c1z + 2.0 * (c2z + c3z) + c4z)
    inv = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    qw, qx, qy, qz = qw * inv, qx * inv, qy * inv, qz * inv
    if has_ground and pz < 0.0:
        pz, vx, vy, vz, wp, wq, wr, qw, qx, qy, qz = touchdown(qw, qx, qy, qz)
        return (px, py, pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr, n1, n2, n3, n4), True
    return (px, py, pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr, n1, n2, n3, n4), False
