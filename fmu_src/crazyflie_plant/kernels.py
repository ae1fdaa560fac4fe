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
from .rigid_body import normalised, quat_exp_rate, quat_mul
from .rotors import ROTORS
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


# ------------------------------------------------------------------------------- the seed's attitude update
def seed_stage(body, motors, sv, age, q0, sp, sq, sr, s1, s2, s3, s4, lag):  # noqa: ANN001, ANN201, PLR0913
    """(ax, ay, az, ṗ, q̇, ṙ, rotor accelerations) at one RK4 stage of the seed path: the thrust direction is
    q0 advanced by the stage's own rate over `age`, the time since the substep started."""
    f0, tx0, ty0, tz0, b1, b2, b3, b4, kt, kq, akt, weight, inv_tau, jr = motors
    if lag:
        q1, q2, q3, q4 = s1 * s1, s2 * s2, s3 * s3, s4 * s4
        f, tx, ty, tz = _wrench(q1, q2, q3, q4, q1, q2, q3, q4, kt, akt, kq)
        d1, d2, d3, d4 = (
            (b1 * sv - s1) * inv_tau, (b2 * sv - s2) * inv_tau,
            (b3 * sv - s3) * inv_tau, (b4 * sv - s4) * inv_tau,
        )  # fmt: skip
    else:
        s2v = sv * sv
        f, tx, ty, tz = f0 * s2v, tx0 * s2v, ty0 * s2v, tz0 * s2v
        d1 = d2 = d3 = d4 = 0.0
    qw, qx, qy, qz = quat_mul(q0, quat_exp_rate(sp, sq, sr, age))
    ax, ay, az, _, _, _, _, dp, dq, dr = rates(body, f, tx, ty, tz, qw, qx, qy, qz, sp, sq, sr)
    return ax, ay, az, dp, dq, dr, d1, d2, d3, d4


def seed_substep(body, motors, y, va, vb, vd, dt, lag, on_ground, has_ground):  # noqa: ANN001, ANN201, PLR0913
    """One substep of docs/SEED_MODEL.md §7.6: ω, v, p by RK4; q_k = q_{k-1} ⊗ exp(ω(end)·dt) once.

    va, vb, vd: V/V_nominal at the substep's start, middle and end. Returns (y, on_ground) as rk4_substep:
    on the floor with thrust <= m·g the body is held and only the rotors advance (one Euler step)."""
    f0, tx0, ty0, tz0, b1, b2, b3, b4, kt, kq, akt, weight, inv_tau, jr = motors
    px, py, pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr, o1, o2, o3, o4 = y
    h2, h6 = 0.5 * dt, dt / 6.0
    if on_ground:
        if lag:
            q1, q2, q3, q4 = o1 * o1, o2 * o2, o3 * o3, o4 * o4
            f = _wrench(q1, q2, q3, q4, q1, q2, q3, q4, kt, akt, kq)[0]
        else:
            f = f0 * va * va
        if f <= weight:
            if lag:
                o1 += dt * (b1 * va - o1) * inv_tau
                o2 += dt * (b2 * va - o2) * inv_tau
                o3 += dt * (b3 * va - o3) * inv_tau
                o4 += dt * (b4 * va - o4) * inv_tau
            return (px, py, pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr, o1, o2, o3, o4), True
    q = (qw, qx, qy, qz)
    a1x, a1y, a1z, r1p, r1q, r1r, e1, e2, e3, e4 = seed_stage(
        body, motors, va, 0.0, q, wp, wq, wr, o1, o2, o3, o4, lag
    )
    a2x, a2y, a2z, r2p, r2q, r2r, f1, f2, f3, f4 = seed_stage(
        body, motors, vb, h2, q, wp + h2 * r1p, wq + h2 * r1q, wr + h2 * r1r,
        o1 + h2 * e1, o2 + h2 * e2, o3 + h2 * e3, o4 + h2 * e4, lag,
    )  # fmt: skip
    a3x, a3y, a3z, r3p, r3q, r3r, g1, g2, g3, g4 = seed_stage(
        body, motors, vb, h2, q, wp + h2 * r2p, wq + h2 * r2q, wr + h2 * r2r,
        o1 + h2 * f1, o2 + h2 * f2, o3 + h2 * f3, o4 + h2 * f4, lag,
    )  # fmt: skip
    a4x, a4y, a4z, r4p, r4q, r4r, k1, k2, k3, k4 = seed_stage(
        body, motors, vd, dt, q, wp + dt * r3p, wq + dt * r3q, wr + dt * r3r,
        o1 + dt * g1, o2 + dt * g2, o3 + dt * g3, o4 + dt * g4, lag,
    )  # fmt: skip
    # p, v, ω, rotors: the classical RK4 combination, ṗ = v at the four stages, summed as the reference
    # results were (dt*v + dt*h6*(a1 + a2 + a3) rounds differently)
    px += h6 * (vx + 2.0 * ((vx + h2 * a1x) + (vx + h2 * a2x)) + (vx + dt * a3x))
    py += h6 * (vy + 2.0 * ((vy + h2 * a1y) + (vy + h2 * a2y)) + (vy + dt * a3y))
    pz += h6 * (vz + 2.0 * ((vz + h2 * a1z) + (vz + h2 * a2z)) + (vz + dt * a3z))
    vx += h6 * (a1x + 2.0 * (a2x + a3x) + a4x)
    vy += h6 * (a1y + 2.0 * (a2y + a3y) + a4y)
    vz += h6 * (a1z + 2.0 * (a2z + a3z) + a4z)
    wp += h6 * (r1p + 2.0 * (r2p + r3p) + r4p)
    wq += h6 * (r1q + 2.0 * (r2q + r3q) + r4q)
    wr += h6 * (r1r + 2.0 * (r2r + r3r) + r4r)
    if lag:
        o1 += h6 * (e1 + 2.0 * (f1 + g1) + k1)
        o2 += h6 * (e2 + 2.0 * (f2 + g2) + k2)
        o3 += h6 * (e3 + 2.0 * (f3 + g3) + k3)
        o4 += h6 * (e4 + 2.0 * (f4 + g4) + k4)
    qw, qx, qy, qz = normalised(*quat_mul(q, quat_exp_rate(wp, wq, wr, dt)))
    if has_ground and pz < 0.0:
        pz, vx, vy, vz, wp, wq, wr, qw, qx, qy, qz = touchdown(qw, qx, qy, qz)
        return (px, py, pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr, o1, o2, o3, o4), True
    return (px, py, pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr, o1, o2, o3, o4), False


# ---------------------------------------------------------------------------------------- the plant effects
# effects.py: every effect acts inside each RK4 stage. Its constants (effects.EffectsPlant._effect_constants):
# (k_xy, k_z, c_par, s1..s4, c1..c4, τx_offset, τy_offset, τz_offset, d/2, 1/tau_motor, J_rotor), where
# k_xy = k_aero_xy·drag_scale/m, k_z likewise, c_par = ½ρ·C_dA/m, s_i = k_t·thrust_scale_i and
# c_i = κ·torque_scale_i. The stage structure (lag, drag, parasitic: effects.StageStructure) decides which
# operations run: a setting that is off leaves its operations out (a `+ 0.0` would turn −0.0 into +0.0).
EFFECT_FIELDS = 17
# per rotor: its τx, τy, τz signs (rotors.ROTORS); a global tuple, a constant to numba
ARM_SIGNS = tuple((r.y, -r.x, -r.spin) for r in ROTORS)


def effects_derivative(effects, body, lag, drag, parasitic, b, y):  # noqa: ANN001, ANN201, PLR0913
    """(ṗ = v, v̇, q̇, ω̇, rotor ω̇ ×4, total thrust) at one stage: b the steady-state speeds at the stage's
    voltage, y the stage state (its rotor speeds are ignored without lag: ω = b)."""
    kxy, kz, cpar, s1, s2, s3, s4, c1, c2, c3, c4, ox, oy, oz, arm, inv_tau, jr = effects
    px, py, pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr, o1, o2, o3, o4 = y
    b1, b2, b3, b4 = b
    (x1, y1, z1), (x2, y2, z2), (x3, y3, z3), (x4, y4, z4) = ARM_SIGNS
    if lag:
        d1, d2, d3, d4 = (b1 - o1) * inv_tau, (b2 - o2) * inv_tau, (b3 - o3) * inv_tau, (b4 - o4) * inv_tau
    else:
        o1, o2, o3, o4 = b1, b2, b3, b4
        d1 = d2 = d3 = d4 = 0.0
    w1, w2, w3, w4 = o1 * o1, o2 * o2, o3 * o3, o4 * o4
    t1, t2, t3, t4 = s1 * w1, s2 * w2, s3 * w3, s4 * w4
    f = t1 + t2 + t3 + t4
    tx = arm * (x1 * t1 + x2 * t2 + x3 * t3 + x4 * t4) + ox
    ty = arm * (y1 * t1 + y2 * t2 + y3 * t3 + y4 * t4) + oy
    tz = (
        z1 * (c1 * w1 + jr * d1)
        + z2 * (c2 * w2 + jr * d2)
        + z3 * (c3 * w3 + jr * d3)
        + z4 * (c4 * w4 + jr * d4)
        + oz
    )
    ax, ay, az, cw, cx, cy, cz, rp, rq, rr = rates(body, f, tx, ty, tz, qw, qx, qy, qz, wp, wq, wr)
    if drag:
        inv_n2 = 1.0 / (qw * qw + qx * qx + qy * qy + qz * qz)  # R(q) of the unnormalised stage q
        r11 = (qw * qw + qx * qx - qy * qy - qz * qz) * inv_n2
        r12 = 2.0 * (qx * qy - qw * qz) * inv_n2
        r13 = 2.0 * (qx * qz + qw * qy) * inv_n2
        r21 = 2.0 * (qx * qy + qw * qz) * inv_n2
        r22 = (qw * qw - qx * qx + qy * qy - qz * qz) * inv_n2
        r23 = 2.0 * (qy * qz - qw * qx) * inv_n2
        r31 = 2.0 * (qx * qz - qw * qy) * inv_n2
        r32 = 2.0 * (qy * qz + qw * qx) * inv_n2
        r33 = (qw * qw - qx * qx - qy * qy + qz * qz) * inv_n2
        sw = abs(o1) + abs(o2) + abs(o3) + abs(o4)
        fx = -sw * kxy * (r11 * vx + r21 * vy + r31 * vz)
        fy = -sw * kxy * (r12 * vx + r22 * vy + r32 * vz)
        fz = -sw * kz * (r13 * vx + r23 * vy + r33 * vz)
        ax += r11 * fx + r12 * fy + r13 * fz
        ay += r21 * fx + r22 * fy + r23 * fz
        az += r31 * fx + r32 * fy + r33 * fz
    if parasitic:
        sp = math.sqrt(vx * vx + vy * vy + vz * vz) * cpar
        ax -= sp * vx
        ay -= sp * vy
        az -= sp * vz
    return vx, vy, vz, ax, ay, az, cw, cx, cy, cz, rp, rq, rr, d1, d2, d3, d4, f


def advance(y, h, k):  # noqa: ANN001, ANN201 - a kernel
    """An RK4 stage's state, y + h·k, component by component (k may carry more components than y)."""
    return (
        y[0] + h * k[0], y[1] + h * k[1], y[2] + h * k[2], y[3] + h * k[3], y[4] + h * k[4],
        y[5] + h * k[5], y[6] + h * k[6], y[7] + h * k[7], y[8] + h * k[8], y[9] + h * k[9],
        y[10] + h * k[10], y[11] + h * k[11], y[12] + h * k[12], y[13] + h * k[13], y[14] + h * k[14],
        y[15] + h * k[15], y[16] + h * k[16],
    )  # fmt: skip


def combine(y, h6, a, b, c, d):  # noqa: ANN001, ANN201 - a kernel
    """The classical RK4 combination y + h/6·(k1 + 2·(k2 + k3) + k4), component by component."""
    return (
        y[0] + h6 * (a[0] + 2.0 * (b[0] + c[0]) + d[0]), y[1] + h6 * (a[1] + 2.0 * (b[1] + c[1]) + d[1]),
        y[2] + h6 * (a[2] + 2.0 * (b[2] + c[2]) + d[2]), y[3] + h6 * (a[3] + 2.0 * (b[3] + c[3]) + d[3]),
        y[4] + h6 * (a[4] + 2.0 * (b[4] + c[4]) + d[4]), y[5] + h6 * (a[5] + 2.0 * (b[5] + c[5]) + d[5]),
        y[6] + h6 * (a[6] + 2.0 * (b[6] + c[6]) + d[6]), y[7] + h6 * (a[7] + 2.0 * (b[7] + c[7]) + d[7]),
        y[8] + h6 * (a[8] + 2.0 * (b[8] + c[8]) + d[8]), y[9] + h6 * (a[9] + 2.0 * (b[9] + c[9]) + d[9]),
        y[10] + h6 * (a[10] + 2.0 * (b[10] + c[10]) + d[10]),
        y[11] + h6 * (a[11] + 2.0 * (b[11] + c[11]) + d[11]),
        y[12] + h6 * (a[12] + 2.0 * (b[12] + c[12]) + d[12]),
        y[13] + h6 * (a[13] + 2.0 * (b[13] + c[13]) + d[13]),
        y[14] + h6 * (a[14] + 2.0 * (b[14] + c[14]) + d[14]),
        y[15] + h6 * (a[15] + 2.0 * (b[15] + c[15]) + d[15]),
        y[16] + h6 * (a[16] + 2.0 * (b[16] + c[16]) + d[16]),
    )  # fmt: skip


def held(k):  # noqa: ANN001, ANN201 - a kernel
    """A stage derivative with the body's 13 rates of change zero: the floor holds the body."""
    return (
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, k[13], k[14], k[15], k[16], k[17]
    )  # fmt: skip


def effects_substep(effects, body, structure, y, sa, sb, sc, dt, weight, on_ground, has_ground):  # noqa: ANN001, ANN201, PLR0913
    """One classical-RK4 substep of the plant with plant effects; structure = (lag, drag, parasitic).

    sa, sb, sc: the four steady-state speeds at the substep's start, middle and end. On the floor with the
    stage-1 thrust <= m·g the body is held (its rates of change are zero) while the rotors move. Returns
    (y after the substep, on_ground after it)."""
    lag, drag, parasitic = structure
    h2, h6 = 0.5 * dt, dt / 6.0
    k1 = effects_derivative(effects, body, lag, drag, parasitic, sa, y)
    rest = on_ground and k1[17] <= weight
    if rest:
        # the rotor rates of change do not read the body's arguments, so y + h·0 serves as y does
        k1 = held(k1)
        k2 = held(effects_derivative(effects, body, lag, drag, parasitic, sb, advance(y, h2, k1)))
        k3 = held(effects_derivative(effects, body, lag, drag, parasitic, sb, advance(y, h2, k2)))
        k4 = held(effects_derivative(effects, body, lag, drag, parasitic, sc, advance(y, dt, k3)))
    else:
        k2 = effects_derivative(effects, body, lag, drag, parasitic, sb, advance(y, h2, k1))
        k3 = effects_derivative(effects, body, lag, drag, parasitic, sb, advance(y, h2, k2))
        k4 = effects_derivative(effects, body, lag, drag, parasitic, sc, advance(y, dt, k3))
    px, py, pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr, o1, o2, o3, o4 = combine(y, h6, k1, k2, k3, k4)
    if not lag:
        o1, o2, o3, o4 = sc
    if rest:
        return (px, py, pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr, o1, o2, o3, o4), True
    inv = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    qw, qx, qy, qz = qw * inv, qx * inv, qy * inv, qz * inv
    if has_ground and pz < 0.0:
        pz, vx, vy, vz, wp, wq, wr, qw, qx, qy, qz = touchdown(qw, qx, qy, qz)
        return (px, py, pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr, o1, o2, o3, o4), True
    return (px, py, pz, vx, vy, vz, qw, qx, qy, qz, wp, wq, wr, o1, o2, o3, o4), False
