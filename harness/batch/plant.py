"""The Crazyflie plant over N lanes: crazyflie_plant.model.Plant on float64 arrays.

The substeps are the scalar model's own kernels (crazyflie_plant.kernels.rk4_substep and seed_substep, the
paper's seed-per-ms attitude update), compiled and run per lane (harness/batch/compiled.py), so each lane
is bit-identical to a scalar Plant with that lane's parameters. What stays here over arrays is the set-up
and the per-call parts around the substep: the PWM to steady-state speed map and the wrench at the nominal
voltage (set_pwm, in model.Plant.set_pwm's order), the start state and the outputs; sin and cos are glibc's
through harness.batch.vlibm, as math's are, and model._invert3 (plain arithmetic) takes the arrays as it is.

Structural settings (attitude update, motor lag on or off, battery model, floor, dt_max, and the effects'
structure: PlantKind) are one per batch; run_batch groups lanes by them. The paper's battery models are
functions of time only, so each voltage is computed once per stage for all lanes, by the same scalar
expression as crazyflie_plant.battery. The plant with plant effects (crazyflie_plant.effects) is
harness/batch/effects.py, built on this class.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from crazyflie_plant.battery import DOUBLE_EXP, POLY_COEFFS
from crazyflie_plant.effects import StageStructure
from crazyflie_plant.model import _invert3
from crazyflie_plant.params import PlantParams, effects_on
from crazyflie_plant.rotors import RPM_TO_RAD_S

from harness.batch.compiled import rk4_lanes, seed_lanes
from harness.batch.lanes import Lanes, column
from harness.batch.vlibm import vlibm

_LANE_FLOATS = (
    "mass", "g", "d", "k_t", "k_q", "ixx", "iyy", "izz", "ixy", "ixz", "iyz", "rpm_per_pwm", "rpm_offset",
    "v_nominal", "tau_motor", "j_rotor", "v_constant", "x0", "y0", "z0", "yaw0", "vx0", "vy0", "vz0",
    "p0", "q0", "r0",
)  # fmt: skip


STATE = ("px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wp", "wq", "wr", "o1", "o2", "o3", "o4")


@dataclass(frozen=True)
class PlantKind:
    """What must be equal across the lanes of one batch plant: the settings that decide which operations run.

    effects: any plant effect on (params.effects_on; harness/batch/effects.py models them); drag and
    parasitic: the stage derivative's branches (crazyflie_plant.effects.StageStructure); delay_ms: the motor
    transport delay, whole ms."""

    attitude: str
    lag: bool
    battery: str
    ground: bool
    dt_max: float
    effects: bool = False
    drag: bool = False
    parasitic: bool = False
    thrust_map: str = "eq13"
    delay_ms: int = 0

    @staticmethod
    def of(p: PlantParams) -> PlantKind:
        stage = StageStructure.of(p)
        return PlantKind(
            p.attitude, p.tau_motor > 0.0, p.battery, p.ground, p.dt_max,
            effects_on(p), stage.drag, stage.parasitic, p.thrust_map, round(p.motor_delay * 1000.0),
        )  # fmt: skip


def _voltage_fn(battery: str):
    """V(t) of a time-only battery model, as crazyflie_plant.battery computes it (None: per-lane constant).
    For ocv-ir: eq. (12), the time part of its open-circuit voltage (the load term: batch/effects.py)."""
    if battery in ("polynomial", "ocv-ir"):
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


# The four sums of the quad-X rotor layout (rotors.py), left to right as the scalar model adds.
def _total(t: tuple):
    return t[0] + t[1] + t[2] + t[3]


def _roll_mix(t: tuple):
    return -t[0] - t[1] + t[2] + t[3]


def _pitch_mix(t: tuple):
    return -t[0] + t[1] + t[2] - t[3]


def _yaw_reaction(d: tuple):
    """−d1 + d2 − d3 + d4: the drag torques' and rotor reactions' sign, M1 and M3 spin counter-clockwise."""
    return -d[0] + d[1] - d[2] + d[3]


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


def quat_from_yaw(yaw: np.ndarray) -> tuple:
    """rigid_body.quat_from_yaw per lane (the start attitude), with glibc's cos and sin."""
    lm = vlibm()
    half = 0.5 * yaw
    zero = np.zeros_like(yaw)
    return lm.cos(half), zero, zero.copy(), lm.sin(half)


class BatchPlant(Lanes):
    """N plants of one PlantKind without effects (the paper's plant; effects: harness/batch/effects.py).
    set_pwm(m1..m4 arrays), do_step(t, h); outputs are array attributes."""

    models_effects = False

    def __init__(self, params: list[PlantParams]) -> None:
        kind = PlantKind.of(params[0])
        for i, p in enumerate(params):
            if PlantKind.of(p) != kind:
                raise ValueError(f"lane {i}: plant kind {PlantKind.of(p)} differs from lane 0's {kind}")
        if kind.effects and not self.models_effects:
            raise ValueError("these lanes have plant effects on: use harness.batch.effects.BatchEffectsPlant")
        if kind.attitude not in ("quaternion-rk4", "seed-per-ms"):
            raise ValueError(f"unknown attitude mode {kind.attitude!r}")
        self.kind = kind
        self._volt = _voltage_fn(kind.battery)
        for name in _LANE_FLOATS:
            setattr(self, name, column([float(getattr(p, name)) for p in params], np.float64))
        self.stops = np.array([p.motor_stops_at_zero for p in params], dtype=bool)
        self._any_stops = bool(self.stops.any())
        self._derive()
        self.reset()

    def _derive(self) -> None:
        # the inverse inertia by the scalar model's own cofactor formula (plain arithmetic: it takes arrays)
        matrix = (
            (self.ixx, self.ixy, self.ixz), (self.ixy, self.iyy, self.iyz), (self.ixz, self.iyz, self.izz)
        )  # fmt: skip
        self.j11, self.j12, self.j13, self.j22, self.j23, self.j33 = _invert3(matrix)
        self.inv_m = 1.0 / self.mass
        self.arm = 0.5 * self.d
        self.arm_kt = self.arm * self.k_t
        self.weight = self.mass * self.g
        self.inv_vn = 1.0 / self.v_nominal
        self.inv_tau = 1.0 / self.tau_motor if self.kind.lag else np.zeros_like(self.mass)
        # kernels.rates' constants per lane, (N, 14): the scalar Plant's _body tuple
        inertia = (self.ixx, self.iyy, self.izz, self.ixy, self.ixz, self.iyz)
        body = (*inertia, self.j11, self.j12, self.j13, self.j22, self.j23, self.j33, self.inv_m, self.g)
        self.body = np.stack(body, axis=1)
        self.body_columns = body

    # ------------------------------------------------------------------ state
    def voltage(self, t: float):
        return self.v_constant if self._volt is None else self._volt(t)

    def reset(self) -> None:
        self._reset_body()
        m0 = np.zeros(self.mass.shape, dtype=np.int64)
        self.set_pwm(m0, m0, m0, m0)
        s0 = self.voltage(0.0) / self.v_nominal
        self.o1, self.o2, self.o3, self.o4 = (b * s0 for b in self.base)
        self.update_outputs(0.0)

    def _reset_body(self) -> None:
        """Position, velocity, attitude, rates and floor contact at their initial values (Plant.reset)."""
        self.px, self.py, self.pz = self.x0.copy(), self.y0.copy(), self.z0.copy()
        self.qw, self.qx, self.qy, self.qz = quat_from_yaw(self.yaw0)
        self.on_ground = np.full(self.mass.shape, self.kind.ground) & (self.z0 <= 0.0)
        # the scalar plant's start (model.Plant.reset): moving at (vx0, vy0, vz0) unless it rests on the floor
        self.vx = np.where(self.on_ground, 0.0, self.vx0)
        self.vy = np.where(self.on_ground, 0.0, self.vy0)
        self.vz = np.where(self.on_ground, 0.0, self.vz0)
        self.wp = np.where(self.on_ground, 0.0, self.p0)
        self.wq = np.where(self.on_ground, 0.0, self.q0)
        self.wr = np.where(self.on_ground, 0.0, self.r0)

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
        self.base = tuple(base)
        # the wrench at the nominal voltage: thrusts first, then their sums (model.Plant.set_pwm's order)
        thrusts = tuple(self.k_t * b * b for b in base)
        self.wrench0 = (
            _total(thrusts),
            self.arm * _roll_mix(thrusts),
            self.arm * _pitch_mix(thrusts),
            self.k_q * _yaw_reaction(tuple(b * b for b in base)),
        )

    # ------------------------------------------------------------------ stepping
    def do_step(self, t: float, h: float) -> None:
        n = max(1, math.ceil(h / self.kind.dt_max - 1e-9))
        dt = h / n
        with np.errstate(all="ignore"):  # a diverging lane may overflow; it is stopped by the engine
            run = self._run_seed if self.kind.attitude == "seed-per-ms" else self._run_rk4
            self.update_outputs(t + h, run(t, dt, n))

    def _run_rk4(self, t: float, dt: float, n: int) -> np.ndarray:
        """The substeps; returns (roll, pitch, yaw) after them, (3, N), computed in the same compiled loop."""
        # the scalar model's own substep (crazyflie_plant.kernels.rk4_substep), compiled, on every lane
        return self._run_compiled(rk4_lanes, t, dt, n)

    def _run_seed(self, t: float, dt: float, n: int) -> np.ndarray:
        """docs/SEED_MODEL.md §7.6: the scalar model's kernels.seed_substep, compiled, on every lane."""
        return self._run_compiled(seed_lanes, t, dt, n)

    def _run_compiled(self, lanes_loop, t: float, dt: float, n: int) -> np.ndarray:  # noqa: ANN001
        inv_vn, h2, lanes = self.inv_vn, 0.5 * dt, self.mass.shape[0]
        s = np.empty((n, 3, lanes))
        for k in range(n):
            tk = t + k * dt
            s[k, 0] = self.voltage(tk) * inv_vn
            s[k, 1] = self.voltage(tk + h2) * inv_vn
            s[k, 2] = self.voltage(tk + dt) * inv_vn
        lag = self.kind.lag
        jr = self.j_rotor if lag else np.zeros(lanes)
        motors = np.stack(
            (*self.wrench0, *self.base, self.k_t, self.k_q, self.arm_kt, self.weight, self.inv_tau, jr),
            axis=1,
        )
        y = np.array([getattr(self, name) for name in STATE])
        on_ground = self.on_ground.copy()
        euler = np.empty((3, lanes))
        lanes_loop(self.body, motors, y, on_ground, s, dt, lag, self.kind.ground, euler)
        for name, row in zip(STATE, y, strict=True):
            setattr(self, name, row)
        self.on_ground = on_ground
        return euler

    # ------------------------------------------------------------------ outputs
    def update_outputs(self, t: float, euler: np.ndarray | None = None) -> None:
        """The outputs at t; euler: (roll, pitch, yaw) from the compiled loop, else computed here."""
        self.x, self.y, self.z = self.px, self.py, self.pz
        self.roll, self.pitch, self.yaw = (
            quat_to_euler(self.qw, self.qx, self.qy, self.qz) if euler is None else euler
        )
        self.p, self.q, self.r = self.wp, self.wq, self.wr
        v = self.voltage(t)
        self.vbat = v if isinstance(v, np.ndarray) else np.full(self.mass.shape, v)
        if self.kind.lag:
            self.omega1, self.omega2, self.omega3, self.omega4 = self.o1, self.o2, self.o3, self.o4
        else:
            s = v / self.v_nominal
            b1, b2, b3, b4 = self.base
            self.omega1, self.omega2, self.omega3, self.omega4 = b1 * s, b2 * s, b3 * s, b4 * s
