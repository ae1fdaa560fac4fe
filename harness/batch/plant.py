"""The Crazyflie plant over N lanes: crazyflie_plant.model.Plant's arithmetic on float64 arrays.

Every expression below is the scalar model's, term for term and in the same order (Python evaluates left to
right; numpy's float64 element-wise +, -, *, / and sqrt are the same IEEE operations), so each lane is
bit-identical to a scalar Plant with that lane's parameters. The scalar branches become masks: the floor
(resting lanes keep their state, touchdown lanes are levelled), the motor stop at PWM 0, the rotor
inertia. sin, cos, atan2 and asin are glibc's through harness.batch.vlibm, as math's are.

Structural settings (attitude update, motor lag on or off, battery model, floor, dt_max) are one per batch;
run_batch groups lanes by them. The battery models are functions of time only, so each voltage is computed
once per stage for all lanes, by the same scalar expression as crazyflie_plant.battery.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from crazyflie_plant.battery import DOUBLE_EXP, POLY_COEFFS
from crazyflie_plant.params import PlantParams
from crazyflie_plant.rotors import RPM_TO_RAD_S

from harness.batch.lanes import Lanes, column
from harness.batch.vlibm import vlibm

_LANE_FLOATS = (
    "mass", "g", "d", "k_t", "k_q", "ixx", "iyy", "izz", "ixy", "ixz", "iyz", "rpm_per_pwm", "rpm_offset",
    "v_nominal", "tau_motor", "j_rotor", "v_constant", "x0", "y0", "z0", "yaw0", "p0", "q0", "r0",
)  # fmt: skip


@dataclass(frozen=True)
class PlantKind:
    """What must be equal across the lanes of one batch plant."""

    attitude: str
    lag: bool
    battery: str
    ground: bool
    dt_max: float

    @staticmethod
    def of(p: PlantParams) -> PlantKind:
        return PlantKind(p.attitude, p.tau_motor > 0.0, p.battery, p.ground, p.dt_max)


def _voltage_fn(battery: str):
    """V(t) of a time-only battery model, as crazyflie_plant.battery computes it (None: per-lane constant)."""
    if battery == "polynomial":
        c5, c4, c3, c2, c1, c0 = POLY_COEFFS

        def poly(t: float) -> float:
            return ((((c5 * t + c4) * t + c3) * t + c2) * t + c1) * t + c0

        return poly
    if battery == "double-exponential":
        a1, b1, a2, b2 = DOUBLE_EXP

        def double_exp(t: float) -> float:
            return a1 * math.exp(-b1 * t) + a2 * math.exp(-b2 * t)

        return double_exp
    if battery == "constant":
        return None
    raise ValueError(f"the batch plant has no battery model {battery!r}")


def _wrench(w1, w2, w3, w4, k_t, k_q, arm_kt):
    """rotors.body_wrench; arm_kt = arm * k_t, the product its `arm * k_t * (...)` forms first."""
    s1, s2, s3, s4 = w1 * w1, w2 * w2, w3 * w3, w4 * w4
    return (
        k_t * (s1 + s2 + s3 + s4),
        arm_kt * (-s1 - s2 + s3 + s4),
        arm_kt * (-s1 + s2 + s3 - s4),
        k_q * (-s1 + s2 - s3 + s4),
    )


def quat_to_euler(qw, qx, qy, qz):
    """rigid_body.quat_to_euler per lane; the clamp keeps Python's min/max semantics (NaN -> -1)."""
    lm = vlibm()
    r31 = 2.0 * (qx * qz - qw * qy)
    r32 = 2.0 * (qy * qz + qw * qx)
    r33 = 1.0 - 2.0 * (qx * qx + qy * qy)
    r21 = 2.0 * (qx * qy + qw * qz)
    r11 = 1.0 - 2.0 * (qy * qy + qz * qz)
    r31 = np.where(r31 > -1.0, r31, -1.0)  # max(-1.0, r31)
    r31 = np.where(r31 < 1.0, r31, 1.0)  # min(1.0, .)
    return lm.atan2(r32, r33), -lm.asin(r31), lm.atan2(r21, r11)


def quat_from_yaw(yaw):
    lm = vlibm()
    half = 0.5 * yaw
    zero = np.zeros_like(yaw)
    return lm.cos(half), zero, zero.copy(), lm.sin(half)


def quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def quat_exp_rate(p, q, r, dt):
    """rigid_body.quat_exp_rate per lane (identity where the rate is 0)."""
    lm = vlibm()
    rate = np.sqrt(p * p + q * q + r * r)
    still = rate == 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        half = 0.5 * rate * dt
        s = lm.sin(half) / rate
        out = (lm.cos(half), s * p, s * q, s * r)
    if still.any():
        out = tuple(np.where(still, v, c) for v, c in zip((1.0, 0.0, 0.0, 0.0), out, strict=True))
    return out


def normalised(qw, qx, qy, qz):
    n = 1.0 / np.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    return qw * n, qx * n, qy * n, qz * n


class BatchPlant(Lanes):
    """N plants of one PlantKind. set_pwm(m1..m4 arrays), do_step(t, h); outputs are array attributes."""

    def __init__(self, params: list[PlantParams]) -> None:
        kind = PlantKind.of(params[0])
        for i, p in enumerate(params):
            if PlantKind.of(p) != kind:
                raise ValueError(f"lane {i}: plant kind {PlantKind.of(p)} differs from lane 0's {kind}")
        if kind.attitude not in ("quaternion-rk4", "seed-per-ms"):
            raise ValueError(f"unknown attitude mode {kind.attitude!r}")
        self.kind = kind
        self._volt = _voltage_fn(kind.battery)
        for name in _LANE_FLOATS:
            setattr(self, name, column([float(getattr(p, name)) for p in params], np.float64))
        self.stops = np.array([p.motor_stops_at_zero for p in params], dtype=bool)
        self._jr_lanes = self.j_rotor != 0.0 if kind.lag else np.zeros(len(params), dtype=bool)
        self._jr_mode = "all" if self._jr_lanes.all() else ("some" if self._jr_lanes.any() else "none")
        self._any_stops = bool(self.stops.any())
        self._derive()
        self.reset()

    def _derive(self) -> None:
        # _invert3 of model.py, per lane
        a11, a12, a13, a22, a23, a33 = self.ixx, self.ixy, self.ixz, self.iyy, self.iyz, self.izz
        c11 = a22 * a33 - a23 * a23
        c12 = a13 * a23 - a12 * a33
        c13 = a12 * a23 - a13 * a22
        det = a11 * c11 + a12 * c12 + a13 * c13
        c22 = a11 * a33 - a13 * a13
        c23 = a12 * a13 - a11 * a23
        c33 = a11 * a22 - a12 * a12
        self.j11, self.j12, self.j13 = c11 / det, c12 / det, c13 / det
        self.j22, self.j23, self.j33 = c22 / det, c23 / det, c33 / det
        self.inv_m = 1.0 / self.mass
        self.arm = 0.5 * self.d
        self.arm_kt = self.arm * self.k_t
        self.weight = self.mass * self.g
        self.inv_vn = 1.0 / self.v_nominal
        self.inv_tau = 1.0 / self.tau_motor if self.kind.lag else np.zeros_like(self.mass)

    def keep(self, index: np.ndarray) -> None:
        super().keep(index)
        self._jr_mode = "all" if self._jr_lanes.all() else ("some" if self._jr_lanes.any() else "none")

    # ------------------------------------------------------------------ state
    def voltage(self, t: float):
        return self.v_constant if self._volt is None else self._volt(t)

    def reset(self) -> None:
        self.px, self.py, self.pz = self.x0.copy(), self.y0.copy(), self.z0.copy()
        zero = np.zeros_like(self.mass)
        self.vx, self.vy, self.vz = zero.copy(), zero.copy(), zero.copy()
        self.qw, self.qx, self.qy, self.qz = quat_from_yaw(self.yaw0)
        self.on_ground = np.full(self.mass.shape, self.kind.ground) & (self.z0 <= 0.0)
        self.wp = np.where(self.on_ground, 0.0, self.p0)
        self.wq = np.where(self.on_ground, 0.0, self.q0)
        self.wr = np.where(self.on_ground, 0.0, self.r0)
        m0 = np.zeros(self.mass.shape, dtype=np.int64)
        self.set_pwm(m0, m0, m0, m0)
        s0 = self.voltage(0.0) / self.v_nominal
        self.o1, self.o2, self.o3, self.o4 = (b * s0 for b in self.base)
        self.update_outputs(0.0)

    # ------------------------------------------------------------------ inputs
    def set_pwm(self, m1, m2, m3, m4) -> None:
        """PWM counts per lane (int or float arrays, 0..65535: the twin produces no others)."""
        slope, offset, stops = self.rpm_per_pwm, self.rpm_offset, self.stops
        base = []
        for m in (m1, m2, m3, m4):
            b = (slope * m + offset) * RPM_TO_RAD_S
            if self._any_stops:
                off = stops & (m <= 0)
                if off.any():
                    b = np.where(off, 0.0, b)
            base.append(b)
        b1, b2, b3, b4 = self.base = tuple(base)
        kt, arm = self.k_t, self.arm
        t1, t2, t3, t4 = kt * b1 * b1, kt * b2 * b2, kt * b3 * b3, kt * b4 * b4
        self.wrench0 = (
            t1 + t2 + t3 + t4,
            arm * (-t1 - t2 + t3 + t4),
            arm * (-t1 + t2 + t3 - t4),
            self.k_q * (-b1 * b1 + b2 * b2 - b3 * b3 + b4 * b4),
        )

    # ------------------------------------------------------------------ stepping
    def do_step(self, t: float, h: float) -> None:
        n = max(1, math.ceil(h / self.kind.dt_max - 1e-9))
        dt = h / n
        with np.errstate(all="ignore"):  # a diverging lane may overflow; it is stopped by the engine
            if self.kind.attitude == "seed-per-ms":
                self._run_seed(t, dt, n)
            else:
                self._run_rk4(t, dt, n)
            self.update_outputs(t + h)

    def _rates(self, f, tx, ty, tz, qw, qx, qy, qz, wp, wq, wr):
        hx = self.ixx * wp + self.ixy * wq + self.ixz * wr
        hy = self.ixy * wp + self.iyy * wq + self.iyz * wr
        hz = self.ixz * wp + self.iyz * wq + self.izz * wr
        ex = tx - (wq * hz - wr * hy)
        ey = ty - (wr * hx - wp * hz)
        ez = tz - (wp * hy - wq * hx)
        ww, xx, yy, zz = qw * qw, qx * qx, qy * qy, qz * qz  # each square once: the same values
        fs = f * self.inv_m / (ww + xx + yy + zz)
        return (
            fs * 2.0 * (qx * qz + qw * qy),
            fs * 2.0 * (qy * qz - qw * qx),
            fs * (ww - xx - yy + zz) - self.g,
            -0.5 * (qx * wp + qy * wq + qz * wr),
            0.5 * (qw * wp + qy * wr - qz * wq),
            0.5 * (qw * wq - qx * wr + qz * wp),
            0.5 * (qw * wr + qx * wq - qy * wp),
            self.j11 * ex + self.j12 * ey + self.j13 * ez,
            self.j12 * ex + self.j22 * ey + self.j23 * ez,
            self.j13 * ex + self.j23 * ey + self.j33 * ez,
        )

    def _add_jr(self, tz, jr_term):
        if self._jr_mode == "none":
            return tz
        new = tz + self.j_rotor * jr_term
        return new if self._jr_mode == "all" else np.where(self._jr_lanes, new, tz)

    def _run_rk4(self, t: float, dt: float, n: int) -> None:
        inv_vn, kt, kq, arm, weight = self.inv_vn, self.k_t, self.k_q, self.arm_kt, self.weight
        lag, inv_tau = self.kind.lag, self.inv_tau
        f0, tx0, ty0, tz0 = self.wrench0
        b1, b2, b3, b4 = self.base
        h2, h6 = 0.5 * dt, dt / 6.0
        for k in range(n):
            tk = t + k * dt
            s1 = self.voltage(tk) * inv_vn
            s2 = self.voltage(tk + h2) * inv_vn
            s3 = self.voltage(tk + dt) * inv_vn
            o1, o2, o3, o4 = self.o1, self.o2, self.o3, self.o4
            if lag:
                d1a, d2a, d3a, d4a = (
                    (b1 * s1 - o1) * inv_tau, (b2 * s1 - o2) * inv_tau,
                    (b3 * s1 - o3) * inv_tau, (b4 * s1 - o4) * inv_tau,
                )  # fmt: skip
                e1, e2, e3, e4 = o1 + h2 * d1a, o2 + h2 * d2a, o3 + h2 * d3a, o4 + h2 * d4a
                c1, c2, c3, c4 = b1 * s2, b2 * s2, b3 * s2, b4 * s2  # used by stages b and c
                d1b, d2b, d3b, d4b = (
                    (c1 - e1) * inv_tau, (c2 - e2) * inv_tau, (c3 - e3) * inv_tau, (c4 - e4) * inv_tau,
                )  # fmt: skip
                g1, g2, g3, g4 = o1 + h2 * d1b, o2 + h2 * d2b, o3 + h2 * d3b, o4 + h2 * d4b
                d1c, d2c, d3c, d4c = (
                    (c1 - g1) * inv_tau, (c2 - g2) * inv_tau, (c3 - g3) * inv_tau, (c4 - g4) * inv_tau,
                )  # fmt: skip
                k1, k2, k3, k4 = o1 + dt * d1c, o2 + dt * d2c, o3 + dt * d3c, o4 + dt * d4c
                d1d, d2d, d3d, d4d = (
                    (b1 * s3 - k1) * inv_tau, (b2 * s3 - k2) * inv_tau,
                    (b3 * s3 - k3) * inv_tau, (b4 * s3 - k4) * inv_tau,
                )  # fmt: skip
                fa, txa, tya, tza = _wrench(o1, o2, o3, o4, kt, kq, arm)
                fb, txb, tyb, tzb = _wrench(e1, e2, e3, e4, kt, kq, arm)
                fc, txc, tyc, tzc = _wrench(g1, g2, g3, g4, kt, kq, arm)
                fd, txd, tyd, tzd = _wrench(k1, k2, k3, k4, kt, kq, arm)
                tza = self._add_jr(tza, -d1a + d2a - d3a + d4a)
                tzb = self._add_jr(tzb, -d1b + d2b - d3b + d4b)
                tzc = self._add_jr(tzc, -d1c + d2c - d3c + d4c)
                tzd = self._add_jr(tzd, -d1d + d2d - d3d + d4d)
                # resting lanes update their rotors by the same combination, so this is unconditional
                self.o1 = o1 + h6 * (d1a + 2.0 * (d1b + d1c) + d1d)
                self.o2 = o2 + h6 * (d2a + 2.0 * (d2b + d2c) + d2d)
                self.o3 = o3 + h6 * (d3a + 2.0 * (d3b + d3c) + d3d)
                self.o4 = o4 + h6 * (d4a + 2.0 * (d4b + d4c) + d4d)
            else:
                sa, sb, sd = s1 * s1, s2 * s2, s3 * s3
                fa = f0 * sa
                txa, tya, tza = tx0 * sa, ty0 * sa, tz0 * sa
                fb, txb, tyb, tzb = f0 * sb, tx0 * sb, ty0 * sb, tz0 * sb
                fc, txc, tyc, tzc = fb, txb, tyb, tzb
                fd, txd, tyd, tzd = f0 * sd, tx0 * sd, ty0 * sd, tz0 * sd
            rest = self.on_ground & (fa <= weight) if self.on_ground.any() else None
            if rest is not None and rest.all():
                continue
            qw, qx, qy, qz = self.qw, self.qx, self.qy, self.qz
            wp, wq, wr = self.wp, self.wq, self.wr
            rates = self._rates
            a1x, a1y, a1z, c1w, c1x, c1y, c1z, r1p, r1q, r1r = rates(
                fa, txa, tya, tza, qw, qx, qy, qz, wp, wq, wr
            )
            a2x, a2y, a2z, c2w, c2x, c2y, c2z, r2p, r2q, r2r = rates(
                fb, txb, tyb, tzb,
                qw + h2 * c1w, qx + h2 * c1x, qy + h2 * c1y, qz + h2 * c1z,
                wp + h2 * r1p, wq + h2 * r1q, wr + h2 * r1r,
            )  # fmt: skip
            a3x, a3y, a3z, c3w, c3x, c3y, c3z, r3p, r3q, r3r = rates(
                fc, txc, tyc, tzc,
                qw + h2 * c2w, qx + h2 * c2x, qy + h2 * c2y, qz + h2 * c2z,
                wp + h2 * r2p, wq + h2 * r2q, wr + h2 * r2r,
            )  # fmt: skip
            a4x, a4y, a4z, c4w, c4x, c4y, c4z, r4p, r4q, r4r = rates(
                fd, txd, tyd, tzd,
                qw + dt * c3w, qx + dt * c3x, qy + dt * c3y, qz + dt * c3z,
                wp + dt * r3p, wq + dt * r3q, wr + dt * r3r,
            )  # fmt: skip
            hh6 = dt * h6
            vx, vy, vz = self.vx, self.vy, self.vz
            new = {
                "px": self.px + (dt * vx + hh6 * (a1x + a2x + a3x)),
                "py": self.py + (dt * vy + hh6 * (a1y + a2y + a3y)),
                "pz": self.pz + (dt * vz + hh6 * (a1z + a2z + a3z)),
                "vx": vx + h6 * (a1x + 2.0 * (a2x + a3x) + a4x),
                "vy": vy + h6 * (a1y + 2.0 * (a2y + a3y) + a4y),
                "vz": vz + h6 * (a1z + 2.0 * (a2z + a3z) + a4z),
                "wp": wp + h6 * (r1p + 2.0 * (r2p + r3p) + r4p),
                "wq": wq + h6 * (r1q + 2.0 * (r2q + r3q) + r4q),
                "wr": wr + h6 * (r1r + 2.0 * (r2r + r3r) + r4r),
            }
            qw = qw + h6 * (c1w + 2.0 * (c2w + c3w) + c4w)
            qx = qx + h6 * (c1x + 2.0 * (c2x + c3x) + c4x)
            qy = qy + h6 * (c1y + 2.0 * (c2y + c3y) + c4y)
            qz = qz + h6 * (c1z + 2.0 * (c2z + c3z) + c4z)
            inv = 1.0 / np.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
            new["qw"], new["qx"], new["qy"], new["qz"] = qw * inv, qx * inv, qy * inv, qz * inv
            self._commit(new, rest)

    def _commit(self, new: dict, rest) -> None:
        """Store a substep's body state: resting lanes keep theirs, lanes below the floor touch down."""
        if rest is not None:
            for name, value in new.items():
                new[name] = np.where(rest, getattr(self, name), value)
        if self.kind.ground:
            down = new["pz"] < 0.0
            if rest is not None:
                down &= ~rest
            if down.any():
                qw, qx, qy, qz = new["qw"], new["qx"], new["qy"], new["qz"]
                _, _, yaw = quat_to_euler(qw[down], qx[down], qy[down], qz[down])
                level = quat_from_yaw(yaw)
                for name in ("pz", "vx", "vy", "vz", "wp", "wq", "wr"):
                    new[name][down] = 0.0
                for name, value in zip(("qw", "qx", "qy", "qz"), level, strict=True):
                    new[name][down] = value
            self.on_ground = down if rest is None else (rest | down)
        for name, value in new.items():
            setattr(self, name, value)

    def _run_seed(self, t: float, dt: float, n: int) -> None:
        inv_vn, kt, kq, arm, weight = self.inv_vn, self.k_t, self.k_q, self.arm_kt, self.weight
        lag, inv_tau = self.kind.lag, self.inv_tau
        f0, tx0, ty0, tz0 = self.wrench0
        b1, b2, b3, b4 = self.base
        h2, h6 = 0.5 * dt, dt / 6.0

        def stage(sv, age, sp, sq, sr, s1, s2, s3, s4, q):
            if lag:
                f, tx, ty, tz = _wrench(s1, s2, s3, s4, kt, kq, arm)
                d1, d2, d3, d4 = (
                    (b1 * sv - s1) * inv_tau, (b2 * sv - s2) * inv_tau,
                    (b3 * sv - s3) * inv_tau, (b4 * sv - s4) * inv_tau,
                )  # fmt: skip
            else:
                s2v = sv * sv
                f, tx, ty, tz = f0 * s2v, tx0 * s2v, ty0 * s2v, tz0 * s2v
                d1 = d2 = d3 = d4 = 0.0
            qw, qx, qy, qz = quat_mul(q, quat_exp_rate(sp, sq, sr, age))
            ax, ay, az, _, _, _, _, dp, dq, dr = self._rates(f, tx, ty, tz, qw, qx, qy, qz, sp, sq, sr)
            return ax, ay, az, dp, dq, dr, d1, d2, d3, d4

        for k in range(n):
            tk = t + k * dt
            va = self.voltage(tk) * inv_vn
            o1, o2, o3, o4 = self.o1, self.o2, self.o3, self.o4
            rest = None
            if self.on_ground.any():
                f = _wrench(o1, o2, o3, o4, kt, kq, arm)[0] if lag else f0 * va * va
                rest = self.on_ground & (f <= weight)
                if lag:
                    # resting lanes: one Euler step of the rotors
                    r1 = o1 + dt * (b1 * va - o1) * inv_tau
                    r2 = o2 + dt * (b2 * va - o2) * inv_tau
                    r3 = o3 + dt * (b3 * va - o3) * inv_tau
                    r4 = o4 + dt * (b4 * va - o4) * inv_tau
                    rested = (r1, r2, r3, r4)
                if rest.all():
                    if lag:
                        self.o1, self.o2, self.o3, self.o4 = rested
                    continue
            vb = self.voltage(tk + h2) * inv_vn
            vd = self.voltage(tk + dt) * inv_vn
            q = (self.qw, self.qx, self.qy, self.qz)
            wp, wq, wr = self.wp, self.wq, self.wr
            a1x, a1y, a1z, r1p, r1q, r1r, e1, e2, e3, e4 = stage(va, 0.0, wp, wq, wr, o1, o2, o3, o4, q)
            a2x, a2y, a2z, r2p, r2q, r2r, f1, f2, f3, f4 = stage(
                vb, h2, wp + h2 * r1p, wq + h2 * r1q, wr + h2 * r1r,
                o1 + h2 * e1, o2 + h2 * e2, o3 + h2 * e3, o4 + h2 * e4, q,
            )  # fmt: skip
            a3x, a3y, a3z, r3p, r3q, r3r, g1, g2, g3, g4 = stage(
                vb, h2, wp + h2 * r2p, wq + h2 * r2q, wr + h2 * r2r,
                o1 + h2 * f1, o2 + h2 * f2, o3 + h2 * f3, o4 + h2 * f4, q,
            )  # fmt: skip
            a4x, a4y, a4z, r4p, r4q, r4r, k1, k2, k3, k4 = stage(
                vd, dt, wp + dt * r3p, wq + dt * r3q, wr + dt * r3r,
                o1 + dt * g1, o2 + dt * g2, o3 + dt * g3, o4 + dt * g4, q,
            )  # fmt: skip
            vx, vy, vz = self.vx, self.vy, self.vz
            new = {
                "px": self.px + h6 * (vx + 2.0 * ((vx + h2 * a1x) + (vx + h2 * a2x)) + (vx + dt * a3x)),
                "py": self.py + h6 * (vy + 2.0 * ((vy + h2 * a1y) + (vy + h2 * a2y)) + (vy + dt * a3y)),
                "pz": self.pz + h6 * (vz + 2.0 * ((vz + h2 * a1z) + (vz + h2 * a2z)) + (vz + dt * a3z)),
                "vx": vx + h6 * (a1x + 2.0 * (a2x + a3x) + a4x),
                "vy": vy + h6 * (a1y + 2.0 * (a2y + a3y) + a4y),
                "vz": vz + h6 * (a1z + 2.0 * (a2z + a3z) + a4z),
                "wp": wp + h6 * (r1p + 2.0 * (r2p + r3p) + r4p),
                "wq": wq + h6 * (r1q + 2.0 * (r2q + r3q) + r4q),
                "wr": wr + h6 * (r1r + 2.0 * (r2r + r3r) + r4r),
            }
            if lag:
                o1n = o1 + h6 * (e1 + 2.0 * (f1 + g1) + k1)
                o2n = o2 + h6 * (e2 + 2.0 * (f2 + g2) + k2)
                o3n = o3 + h6 * (e3 + 2.0 * (f3 + g3) + k3)
                o4n = o4 + h6 * (e4 + 2.0 * (f4 + g4) + k4)
                if rest is not None:
                    moved = (o1n, o2n, o3n, o4n)
                    o1n, o2n, o3n, o4n = (np.where(rest, r, o) for r, o in zip(rested, moved, strict=True))
                self.o1, self.o2, self.o3, self.o4 = o1n, o2n, o3n, o4n
            qn = normalised(*quat_mul(q, quat_exp_rate(new["wp"], new["wq"], new["wr"], dt)))
            new["qw"], new["qx"], new["qy"], new["qz"] = qn
            self._commit(new, rest)

    # ------------------------------------------------------------------ outputs
    def update_outputs(self, t: float) -> None:
        self.x, self.y, self.z = self.px, self.py, self.pz
        self.roll, self.pitch, self.yaw = quat_to_euler(self.qw, self.qx, self.qy, self.qz)
        self.p, self.q, self.r = self.wp, self.wq, self.wr
        v = self.voltage(t)
        self.vbat = v if isinstance(v, np.ndarray) else np.full(self.mass.shape, v)
        if self.kind.lag:
            self.omega1, self.omega2, self.omega3, self.omega4 = self.o1, self.o2, self.o3, self.o4
        else:
            s = v / self.v_nominal
            b1, b2, b3, b4 = self.base
            self.omega1, self.omega2, self.omega3, self.omega4 = b1 * s, b2 * s, b3 * s, b4 * s
