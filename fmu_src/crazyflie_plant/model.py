"""The Crazyflie 2.1 plant: 6-DOF rigid body, four rotors, battery and floor, in plain Python floats.

Facts: the paper's eqs. (2), (6)-(13) and Table 1 (docs/SEED_MODEL.md §3, params.py, rotors.py,
battery.py). Equations:
- rotation: Euler's equation ω̇ = I⁻¹(τ − ω × Iω) with the full inertia matrix;
- attitude: q̇ = ½ q ⊗ (0, ω), integrated with the rest by classical RK4 and renormalised after each substep
  ("quaternion-rk4"), or the seed model's own update (docs/SEED_MODEL.md §7.6, "seed-per-ms");
- translation (eqs. 8-11): v̇ = R(q)·(0, 0, ΣT/m) − (0, 0, g), ṗ = v, world frame NWU;
- rotors: ω_ss = eq. (13)·V/V_nominal, optionally through a first-order lag of time constant tau_motor;
- floor (ground.py): a unilateral contact at z = 0 that holds the vehicle at rest until thrust exceeds mg.

Integration: fixed-step classical RK4 with ceil(h/dt_max) equal substeps per do_step. Why RK4: the right-hand
side is smooth within a step (PWM is held, V(t) is smooth), so a 4th-order one-step method is accurate to
~1e-12 at 1 ms, needs no history (bit-exact state save/restore, any step length), and costs four
evaluations, which is what a pure-Python 230 000-tick flight can afford.

The hot path uses plain floats and closures only (no numpy): it runs once per 1 ms tick.
"""

from __future__ import annotations

import math
from functools import partial

from . import kernels
from .battery import Battery, make_battery
from .params import PlantParams, effects_on, params_for_preset, validate
from .rigid_body import quat_from_yaw, quat_to_euler
from .rotors import PWM_MAX, RPM_TO_RAD_S
from .rotors import body_wrench as _wrench

_rk4_substep = kernels.rk4_substep
_seed_substep = kernels.seed_substep

OUTPUT_NAMES = (
    "x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "roll", "pitch", "yaw",
    "p", "q", "r", "vbat", "omega1", "omega2", "omega3", "omega4",
)  # fmt: skip

_STATE_NAMES = (
    "_px", "_py", "_pz", "_vx", "_vy", "_vz", "_qw", "_qx", "_qy", "_qz", "_wp", "_wq", "_wr",
    "_o1", "_o2", "_o3", "_o4", "_on_ground", "_pwm", "_t_out", "_last_speeds",
)  # fmt: skip


def _invert3(a: tuple[tuple[float, float, float], ...]) -> tuple[float, ...]:
    """Inverse of a symmetric 3x3 matrix as (j11, j12, j13, j22, j23, j33), by cofactors."""
    (a11, a12, a13), (_, a22, a23), (_, _, a33) = a
    c11 = a22 * a33 - a23 * a23
    c12 = a13 * a23 - a12 * a33
    c13 = a12 * a23 - a13 * a22
    det = a11 * c11 + a12 * c12 + a13 * c13
    c22 = a11 * a33 - a13 * a13
    c23 = a12 * a13 - a11 * a23
    c33 = a11 * a22 - a12 * a12
    return (c11 / det, c12 / det, c13 / det, c22 / det, c23 / det, c33 / det)


def check_pwm(m1: float, m2: float, m3: float, m4: float) -> None:
    """Raise ValueError naming the first motor command that is not a number in 0..PWM_MAX."""
    if not (0 <= m1 <= PWM_MAX and 0 <= m2 <= PWM_MAX and 0 <= m3 <= PWM_MAX and 0 <= m4 <= PWM_MAX):
        for i, value in enumerate((m1, m2, m3, m4)):
            if not (isinstance(value, (int, float)) and 0 <= value <= PWM_MAX):
                raise ValueError(f"motor PWM m{i + 1} = {value!r} is not a number in 0..{PWM_MAX}")


class Plant:
    """The vehicle. Call set_pwm, then do_step(t, h); read the output attributes (OUTPUT_NAMES).

    Plant(params) with any plant effect on (params.effects_on) is an effects.EffectsPlant: the paper's
    code paths below stay as they are, bit for bit, for every preset without those effects."""

    def __new__(cls, params: PlantParams | None = None) -> Plant:
        if cls is Plant and effects_on(params_for_preset() if params is None else params):
            from .effects import EffectsPlant

            cls = EffectsPlant
        return super().__new__(cls)

    def __init__(self, params: PlantParams | None = None) -> None:
        self.params = params_for_preset() if params is None else validate(params)
        p = self.params
        self._battery = self._make_battery()
        self._lag = p.tau_motor > 0.0
        self._seed = p.attitude == "seed-per-ms"
        self._rates = self._make_rates()
        self._map = (float(p.rpm_per_pwm), float(p.rpm_offset), p.motor_stops_at_zero)
        self._kt, self._kq, self._arm = p.k_t, p.k_q, 0.5 * p.d
        # per substep: 1/V_nominal, k_t, k_q, (d/2)·k_t, weight, 1/tau_motor and J_rotor (with lag)
        self._step_constants = (
            1.0 / p.v_nominal,
            p.k_t,
            p.k_q,
            0.5 * p.d * p.k_t,
            p.mass * p.g,
            1.0 / p.tau_motor if self._lag else 0.0,
            p.j_rotor if self._lag else 0.0,
        )
        self._uses_load = self._battery.uses_load
        self._volt = self._battery.voltage
        if p.battery_hold_before_zero:
            law = self._battery.voltage

            def held(t: float, load_power: float = 0.0) -> float:
                return law(t if t > 0.0 else 0.0, load_power)

            self._volt = held
        self.reset()

    def _make_battery(self) -> Battery:
        return make_battery(self.params.battery, self.params.v_constant)

    def _make_rates(self):
        """The stage derivative (accelerations, q̇, ω̇) of the wrench, over the constant parameters."""
        p = self.params
        j11, j12, j13, j22, j23, j33 = _invert3(p.inertia())
        inertia = (p.ixx, p.iyy, p.izz, p.ixy, p.ixz, p.iyz)
        self._body = (*inertia, j11, j12, j13, j22, j23, j33, 1.0 / p.mass, p.g)
        return partial(kernels.rates, self._body)

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Back to the initial state of the parameters: level, moving at (vx0, vy0, vz0) with rates p0, q0, r0
        (at rest on the floor)."""
        p = self.params
        self._battery.set_state(None)
        self._px, self._py, self._pz = p.x0, p.y0, p.z0
        self._qw, self._qx, self._qy, self._qz = quat_from_yaw(p.yaw0)
        self._on_ground = p.ground and p.z0 <= 0.0
        if self._on_ground:
            self._vx = self._vy = self._vz = 0.0
            self._wp = self._wq = self._wr = 0.0
        else:
            self._vx, self._vy, self._vz = p.vx0, p.vy0, p.vz0
            self._wp, self._wq, self._wr = p.p0, p.q0, p.r0
        self.set_pwm(0, 0, 0, 0)
        s0 = self._battery.voltage(0.0, 0.0) / p.v_nominal
        self._o1, self._o2, self._o3, self._o4 = (b * s0 for b in self._base)
        self._last_speeds = (self._o1, self._o2, self._o3, self._o4)
        self._t_out = 0.0
        self._update_outputs(0.0)

    def get_state(self) -> tuple:
        """Every hidden and output value, picklable; set_state(get_state()) continues bit for bit."""
        return (
            tuple(getattr(self, n) for n in _STATE_NAMES),
            tuple(getattr(self, n) for n in OUTPUT_NAMES),
            self._battery.get_state(),
        )

    def set_state(self, state: tuple) -> None:
        hidden, outputs, battery = state
        for name, value in zip(_STATE_NAMES, hidden, strict=True):
            setattr(self, name, value)
        self.set_pwm(*self._pwm)
        for name, value in zip(OUTPUT_NAMES, outputs, strict=True):
            setattr(self, name, value)
        self._battery.set_state(battery)

    # ------------------------------------------------------------------ inputs
    def set_pwm(self, m1: float, m2: float, m3: float, m4: float) -> None:
        """Motor commands in PWM counts, 0..65535, held until the next call."""
        check_pwm(m1, m2, m3, m4)
        self._pwm = (m1, m2, m3, m4)
        slope, offset, stops = self._map
        # eq. (13) at V_nominal, rad/s (once per tick)
        b1 = 0.0 if stops and m1 <= 0 else (slope * m1 + offset) * RPM_TO_RAD_S
        b2 = 0.0 if stops and m2 <= 0 else (slope * m2 + offset) * RPM_TO_RAD_S
        b3 = 0.0 if stops and m3 <= 0 else (slope * m3 + offset) * RPM_TO_RAD_S
        b4 = 0.0 if stops and m4 <= 0 else (slope * m4 + offset) * RPM_TO_RAD_S
        self._base = (b1, b2, b3, b4)
        # body wrench at the nominal voltage; without motor lag it scales with (V/V_nominal)^2
        # Thrusts first, then their sums: the operation order of the reference results (bit-identity;
        # k_t * (s1 + s2 + s3 + s4) rounds differently).
        kt = self._kt
        t1, t2, t3, t4 = kt * b1 * b1, kt * b2 * b2, kt * b3 * b3, kt * b4 * b4
        self._wrench0 = _wrench(t1, t2, t3, t4, b1 * b1, b2 * b2, b3 * b3, b4 * b4, 1.0, self._arm, self._kq)
        _, _, kq, akt, weight, inv_tau, jr = self._step_constants
        self._motors = (*self._wrench0, b1, b2, b3, b4, kt, kq, akt, weight, inv_tau, jr)

    # ------------------------------------------------------------------ stepping
    def do_step(self, t: float, h: float) -> None:
        """Advance the state over [t, t+h); battery time is t. h = 0 does nothing."""
        if not (math.isfinite(t) and math.isfinite(h)):
            raise ValueError(f"do_step needs finite t and h, got t={t!r}, h={h!r}")
        if h < 0.0:
            raise ValueError(f"do_step length h = {h!r} s is negative")
        if h == 0.0:
            return
        n = max(1, math.ceil(h / self.params.dt_max - 1e-9))
        dt = h / n
        if self._seed:
            self._run_seed(t, dt, n)
        else:
            self._run_rk4(t, dt, n)
        self._update_outputs(t + h)

    def _run_rk4(self, t: float, dt: float, n: int) -> None:
        # the substep itself is kernels.rk4_substep, the source the batched engine compiles for its lanes
        self._run_kernel(_rk4_substep, t, dt, n)

    def _run_seed(self, t: float, dt: float, n: int) -> None:
        """docs/SEED_MODEL.md §7.6: ω, v, p by RK4; q_k = q_{k-1} ⊗ exp(ω(end)·dt) once per substep.

        Within a substep the thrust direction uses q_{k-1} advanced by the stage's own rate over the time
        since the substep start, as the seed's Memory-block update does at the solver's minor steps.
        The seed runs at 1 ms, the default dt_max. The substep is kernels.seed_substep, the source the
        batched engine compiles for its lanes.
        """
        self._run_kernel(_seed_substep, t, dt, n)

    def _run_kernel(self, substep, t: float, dt: float, n: int) -> None:  # noqa: ANN001 - a kernel
        volt, inv_vn, power = self._volt, self._step_constants[0], self._shaft_power()
        body, motors, lag, has_ground = self._body, self._motors, self._lag, self.params.ground
        y = (self._px, self._py, self._pz, self._vx, self._vy, self._vz,
             self._qw, self._qx, self._qy, self._qz, self._wp, self._wq, self._wr,
             self._o1, self._o2, self._o3, self._o4)  # fmt: skip
        on_ground = self._on_ground
        h2 = 0.5 * dt
        for k in range(n):
            tk = t + k * dt
            s1 = volt(tk, power) * inv_vn
            s2 = volt(tk + h2, power) * inv_vn
            s3 = volt(tk + dt, power) * inv_vn
            y, on_ground = substep(body, motors, y, s1, s2, s3, dt, lag, on_ground, has_ground)
        (self._px, self._py, self._pz, self._vx, self._vy, self._vz,
         self._qw, self._qx, self._qy, self._qz, self._wp, self._wq, self._wr,
         self._o1, self._o2, self._o3, self._o4) = y  # fmt: skip
        self._on_ground = on_ground

    # ------------------------------------------------------------------ outputs
    def _shaft_power(self) -> float:
        """Total rotor shaft power in W at the current speeds, for a load-dependent battery (else 0)."""
        if not self._uses_load:
            return 0.0
        o1, o2, o3, o4 = (self._o1, self._o2, self._o3, self._o4) if self._lag else self._last_speeds
        return self._kq * (abs(o1) ** 3 + abs(o2) ** 3 + abs(o3) ** 3 + abs(o4) ** 3)

    def _update_outputs(self, t: float) -> None:
        self._t_out = t
        self.x, self.y, self.z = self._px, self._py, self._pz
        self.vx, self.vy, self.vz = self._vx, self._vy, self._vz
        self.qw, self.qx, self.qy, self.qz = self._qw, self._qx, self._qy, self._qz
        self.roll, self.pitch, self.yaw = quat_to_euler(self._qw, self._qx, self._qy, self._qz)
        self.p, self.q, self.r = self._wp, self._wq, self._wr
        v = self._volt(t, self._shaft_power())
        self.vbat = v
        if self._lag:
            self.omega1, self.omega2, self.omega3, self.omega4 = self._o1, self._o2, self._o3, self._o4
        else:
            s = v / self.params.v_nominal
            b1, b2, b3, b4 = self._base
            self._last_speeds = (b1 * s, b2 * s, b3 * s, b4 * s)
            self.omega1, self.omega2, self.omega3, self.omega4 = self._last_speeds
