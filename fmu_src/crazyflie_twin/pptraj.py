"""Piecewise 4-D polynomial trajectories (src/modules/src/pptraj.c): the 7th-order no-jerk pieces the
high-level commander plans and their evaluation with the differentially flat omega.

Coefficients are stored with ascending powers of the time since the piece starts, as in the firmware. Float32
arithmetic in the C's order of evaluation, glibc cosf/sinf for the heading (docs/FIRMWARE.md §17.3). The
2026.08 differences (the jerk output, traj_eval_transform after every evaluation) are switched by `fw2026`.
"""

from __future__ import annotations

import numpy as np

from .libm import cosf, sinf
from .math3d import (
    ONE,
    VZERO,
    ZERO,
    mrotz,
    mvmul,
    normalize_radians,
    vadd,
    vcross,
    vdot,
    visnan,
    vmag,
    vnormalize,
    vorthunit,
    vscl,
)

f32 = np.float32
PP_DEGREE = 7
PP_SIZE = 8
GRAV = f32(9.81)
NAN = f32("nan")
NAN3 = (NAN, NAN, NAN)
_I = [f32(i) for i in range(PP_SIZE)]  # the int factor of polyder, converted to float
_C = {n: f32(n) for n in (2, 5, 6, 7, 8, 10, 13, 14, 15, 39, 45, 68, 72, 84, 140)}


class TrajEval:
    """struct traj_eval: pos, vel, acc, jerk (2026.08), yaw (rad), omega (rad/s); vectors as tuples."""

    __slots__ = ("pos", "vel", "acc", "jerk", "yaw", "omega")

    def __init__(self, pos=VZERO, vel=VZERO, acc=VZERO, jerk=VZERO, yaw=ZERO, omega=VZERO) -> None:
        self.pos = pos
        self.vel = vel
        self.acc = acc
        self.jerk = jerk
        self.yaw = yaw
        self.omega = omega

    def copy(self) -> TrajEval:
        return TrajEval(self.pos, self.vel, self.acc, self.jerk, self.yaw, self.omega)


def traj_eval_invalid() -> TrajEval:
    # The firmware sets only pos to NaN and leaves the other members uninitialised; NaN stands in for them.
    return TrajEval(NAN3, NAN3, NAN3, NAN3, NAN, NAN3)


def is_traj_eval_valid(ev: TrajEval) -> bool:
    return not visnan(ev.pos)


class Poly4d:
    """struct poly4d: p[4][8] (x, y, z, yaw) and the piece's duration (s)."""

    __slots__ = ("p", "duration")

    def __init__(self, p: list[list], duration) -> None:
        self.p = p
        self.duration = duration

    def copy(self) -> Poly4d:
        return Poly4d([list(row) for row in self.p], self.duration)


class PiecewiseTraj:
    """struct piecewise_traj for the one planned piece: t_begin, timescale, shift, shift_yaw (2026.08)."""

    __slots__ = ("t_begin", "timescale", "shift", "shift_yaw", "pieces")

    def __init__(self) -> None:
        self.t_begin = ZERO
        self.timescale = ONE
        self.shift = VZERO
        self.shift_yaw = ZERO
        self.pieces: list[Poly4d] = []

    def copy(self) -> PiecewiseTraj:
        t = PiecewiseTraj()
        t.t_begin, t.timescale = self.t_begin, self.timescale
        t.shift, t.shift_yaw = self.shift, self.shift_yaw
        t.pieces = [piece.copy() for piece in self.pieces]
        return t


def polyval(p: list, t):
    """Horner from the highest power, starting from x = 0."""
    x = ZERO
    for i in range(PP_DEGREE, -1, -1):
        x = x * t + p[i]
    return x


def polyder(p: list) -> None:
    """In place: p[i - 1] = i * p[i], p[7] = 0."""
    for i in range(1, PP_DEGREE + 1):
        p[i - 1] = _I[i] * p[i]
    p[PP_DEGREE] = ZERO


def poly7_nojerk(poly: list, T, x0, dx0, ddx0, xf, dxf, ddxf) -> None:
    """The rest-to-rest-style 7th-order polynomial with zero jerk at both ends (C's operation order)."""
    c = _C
    if T <= ZERO:  # degenerate: constant at the goal
        poly[0] = xf
        poly[1] = dxf
        poly[2] = ddxf / c[2]
        for i in range(3, PP_SIZE):
            poly[i] = ZERO
        return
    T2 = T * T
    T3 = T2 * T
    T4 = T3 * T
    T5 = T4 * T
    T6 = T5 * T
    T7 = T6 * T
    poly[0] = x0
    poly[1] = dx0
    poly[2] = ddx0 / c[2]
    poly[3] = ZERO
    s4 = c[14] * x0 - c[14] * xf + c[8] * T * dx0 + c[6] * T * dxf + c[2] * T2 * ddx0 - T2 * ddxf
    poly[4] = -(c[5] * s4) / (c[2] * T4)
    s5 = c[84] * x0 - c[84] * xf + c[45] * T * dx0 + c[39] * T * dxf + c[10] * T2 * ddx0 - c[7] * T2 * ddxf
    poly[5] = s5 / T5
    s6 = c[140] * x0 - c[140] * xf + c[72] * T * dx0 + c[68] * T * dxf + c[15] * T2 * ddx0 - c[13] * T2 * ddxf
    poly[6] = -s6 / (c[2] * T6)
    s7 = c[10] * x0 - c[10] * xf + c[5] * T * dx0 + c[5] * T * dxf + T2 * ddx0 - T2 * ddxf
    poly[7] = (c[2] * s7) / T7


def piecewise_plan_7th_order_no_jerk(
    pp: PiecewiseTraj, duration, p0, y0, v0, dy0, a0, p1, y1, v1, dy1, a1
) -> None:
    """One piece from (p0, yaw y0, v0, yaw rate dy0, a0) to (p1, y1, v1, dy1, a1); timescale 1, no shift."""
    rows = [[ZERO] * PP_SIZE for _ in range(4)]
    pp.timescale = ONE
    pp.shift = VZERO
    for d in range(3):
        poly7_nojerk(rows[d], duration, p0[d], v0[d], a0[d], p1[d], v1[d], a1[d])
    poly7_nojerk(rows[3], duration, y0, dy0, ZERO, y1, dy1, ZERO)
    pp.pieces = [Poly4d(rows, duration)]


def poly4d_eval(piece: Poly4d, t, fw2026: bool) -> TrajEval:
    """Position, yaw and their derivatives at t, and omega from the flat outputs (Mellinger-Kumar)."""
    p = [list(row) for row in piece.p]  # the firmware's scratch copy poly4d_tmp
    out = TrajEval()
    out.pos = (polyval(p[0], t), polyval(p[1], t), polyval(p[2], t))
    out.yaw = polyval(p[3], t)
    for row in p:
        polyder(row)
    out.vel = (polyval(p[0], t), polyval(p[1], t), polyval(p[2], t))
    dyaw = polyval(p[3], t)
    for row in p:
        polyder(row)
    out.acc = (polyval(p[0], t), polyval(p[1], t), polyval(p[2], t))
    for row in p:
        polyder(row)
    jerk = (polyval(p[0], t), polyval(p[1], t), polyval(p[2], t))
    if fw2026:
        out.jerk = jerk

    acc = out.acc
    thrust = (acc[0] + ZERO, acc[1] + ZERO, acc[2] + GRAV)
    z_body = vnormalize(thrust)
    x_world = (f32(cosf(out.yaw)), f32(sinf(out.yaw)), ZERO)
    y_body = vnormalize(vcross(z_body, x_world))
    x_body = vcross(y_body, z_body)
    h_w = vscl(ONE / vmag(thrust), vorthunit(jerk, z_body))
    out.omega = (-vdot(h_w, y_body), vdot(h_w, x_body), z_body[2] * dyaw)
    return out


def traj_eval_transform(ev: TrajEval, shift, rotation) -> None:
    """2026.08: rotate pos/vel/acc about z by the normalised rotation, add it to yaw, shift pos."""
    rot_angle = normalize_radians(rotation)
    rot = mrotz(rot_angle)
    ev.pos = mvmul(rot, ev.pos)
    ev.vel = mvmul(rot, ev.vel)
    ev.acc = mvmul(rot, ev.acc)
    ev.yaw = ev.yaw + normalize_radians(rotation)
    ev.pos = vadd(ev.pos, shift)


def _stretched(piece: Poly4d, s) -> Poly4d:
    """poly4d_stretchtime: coefficient i times (1/s)^i, duration times s (a no-op for s = 1)."""
    out = piece.copy()
    if s != ONE:
        recip = ONE / s
        for row in out.p:
            scale = recip
            for i in range(1, PP_SIZE):
                row[i] = row[i] * scale
                scale = scale * recip
    out.duration = out.duration * s
    return out


def piecewise_eval(traj: PiecewiseTraj, t, fw2026: bool) -> TrajEval:
    """The piece that contains t - t_begin; past the end the last piece at its duration, at rest."""
    t = t - traj.t_begin
    for piece in traj.pieces:
        span = piece.duration * traj.timescale
        if t <= span:
            tmp = piece.copy()
            if not fw2026:  # 2023.11 adds the shift to the constant terms (x, y, z; yaw gets 0)
                sx, sy, sz = traj.shift
                tmp.p[0][0] = tmp.p[0][0] + sx
                tmp.p[1][0] = tmp.p[1][0] + sy
                tmp.p[2][0] = tmp.p[2][0] + sz
                tmp.p[3][0] = tmp.p[3][0] + ZERO
            tmp = _stretched(tmp, traj.timescale)
            ev = poly4d_eval(tmp, t, fw2026)
            if fw2026:
                traj_eval_transform(ev, traj.shift, traj.shift_yaw)
            return ev
        t = t - span
    end = traj.pieces[-1]
    ev = poly4d_eval(end, end.duration, fw2026)
    if fw2026:
        traj_eval_transform(ev, traj.shift, traj.shift_yaw)
    else:
        ev.pos = vadd(ev.pos, traj.shift)
    ev.vel = VZERO
    ev.acc = VZERO
    ev.omega = VZERO
    if fw2026:
        ev.jerk = VZERO
    return ev
