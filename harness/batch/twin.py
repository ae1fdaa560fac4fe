"""The firmware twin over N lanes: crazyflie_twin.stabilizer.Stabilizer's tick on arrays, one release.

Each block follows its scalar module (sensors, controller_pid, position_controller_pid,
attitude_pid_controller, power_distribution_quadrotor, motors) operation for operation, in the profile's
number type (float32 for the firmware releases, float64 for seed-simulink). What the scalar code decides with
an `if` on a value decides here per lane with a mask: sp_active and the null setpoint, the 2026.08 mode-change
reinitialisation, the zero-thrust resets, saturations, integrator clamps, the int16/uint16/int32 casts, the
thrust cap and the battery compensation's branches. The 500/100 Hz gates depend on the tick counter only, and
all lanes tick together, so they are plain `if`s. glibc's sinf/cosf/cbrtf come from harness.batch.vlibm.

The PIDs and the low-pass filters are the scalar twin's own kernels (pid.py, filter.py), one array row per
lane, run by harness.batch.compiled's lane loops. The rest (the gates, modes and resets of controller_pid,
the body-frame rotation, the casts, the mixer and the battery laws) is still a second implementation over
arrays; tests/batch/test_batch_bit_identity.py locks it to the scalar twin.
"""

from __future__ import annotations

import math

import numpy as np
from crazyflie_twin import pid as P
from crazyflie_twin.filter import new_lpf2p
from crazyflie_twin.libm import from_bits
from crazyflie_twin.params import check_parameters, parameter_defaults
from crazyflie_twin.pid import new_pid, pid_init
from crazyflie_twin.profiles import DEFAULT_PROPELLERS, PROPELLERS, get_profile

from harness.batch.compiled import lpf2p_clear_lanes, lpf2p_lanes, pid_lanes, pid_reset_lanes
from harness.batch.lanes import Lanes, column
from harness.batch.vlibm import vlibm

RAD2DEG = 180.0 / math.pi
INT16_MAX = 32767
UINT16_MAX = 65535
INT32_MIN = -(2**31)
ATTITUDE_DIVIDER = 2  # 1000 Hz / 500 Hz
POSITION_DIVIDER = 10  # 1000 Hz / 100 Hz
CAP_ANGLE_RANGE = 1.0e7
# attitude_pid_controller.py: integration limits and (unused, D-filters off) cutoffs
ATTITUDE_I_LIMITS = {"roll": 20.0, "pitch": 20.0, "yaw": 360.0}
RATE_I_LIMITS = {"roll": 33.3, "pitch": 33.3, "yaw": 166.7}
DEFAULT_PID_INTEGRATION_LIMIT = 5000.0
GYRO_LPF = (1000.0, 80.0)
POSITION_LPF = (100.0, 20.0)
SEED_GYRO_A = math.exp(-2.0 * math.pi * 116.0 / 1000.0)
VBAT_LPF_START = 4.2
VBAT_LPF_GAIN = 0.01


def constrain(value, low, high):  # noqa: ANN001, ANN201 - arrays or scalars
    """fminf(high, fmaxf(low, value)) on arrays, as pid.constrain: a NaN value gives low."""
    value = np.where(value > low, value, low)
    return np.where(value < high, value, high)


def new_pids(n: int, prof, dt, i_limit, gains: dict[str, np.ndarray], filt: tuple | None) -> np.ndarray:  # noqa: ANN001
    """(n, PID_FIELDS): one pid.PidObject per lane as pid_init leaves it, with per-lane gains; filt is
    (sampling rate, cutoff) of the D-filter, or None."""
    template = new_pid(prof.num, prof.d_on_measurement, prof.integral_limit_on_state)
    rate, cutoff = filt if filt is not None else (0.0, 0.0)
    pid_init(template, 0.0, 0.0, 0.0, 0.0, 0.0, dt, rate, cutoff, filt is not None)
    template[P.I_LIMIT] = i_limit
    pids = np.tile(template, (n, 1))
    for gain, values in gains.items():
        pids[:, P.GAINS[gain]] = values
    return pids


def trunc_int32(x: np.ndarray) -> np.ndarray:
    """C's float -> int32 conversion on x86: toward zero; NaN and out-of-range give INT32_MIN."""
    with np.errstate(invalid="ignore"):
        t = np.trunc(x.astype(np.float64))
        ok = (t >= -(2.0**31)) & (t < 2.0**31)
        return np.where(ok, np.where(ok, t, 0.0).astype(np.int64), INT32_MIN)


def c_int(x: np.ndarray) -> np.ndarray:
    """(4, N) floats -> ints as the twin converts the four motors of a lane: Python's int() (truncation)
    when all four are finite, else trunc_int32 on all four (the scalar code's fallback after int() raised)."""
    finite = np.isfinite(x)
    if finite.all():
        return x.astype(np.int64)
    lane_bad = ~finite.all(axis=0)
    with np.errstate(invalid="ignore"):
        plain = np.where(finite, x, 0).astype(np.int64)
    return np.where(lane_bad, trunc_int32(x), plain)


def saturate_int16(v: np.ndarray) -> np.ndarray:
    """saturate_signed_int16: clamp to +-32767, NaN -> 0, else truncation toward zero."""
    clean = np.where(v != v, 0, v)
    return np.trunc(np.clip(clean, -INT16_MAX, INT16_MAX)).astype(np.int64)


def saturate_int16_floor(v: np.ndarray) -> np.ndarray:
    """seed-simulink: floor, saturating to [-32768, 32767], NaN -> 0."""
    clean = np.where(v != v, 0, v)
    return np.floor(np.clip(clean, -32768, INT16_MAX)).astype(np.int64)


# Internal values the scalar Stabilizer exposes as attributes, by the same names (for recording and tests).
DIAGNOSTICS = {
    "att_sp_roll": lambda tw: tw.ad_roll,
    "att_sp_pitch": lambda tw: tw.ad_pitch,
    "att_sp_yaw": lambda tw: tw.ad_yaw,
    "rate_sp_roll": lambda tw: tw.rd_roll,
    "rate_sp_pitch": lambda tw: tw.rd_pitch,
    "rate_sp_yaw": lambda tw: tw.rd_yaw,
    "gyro_x": lambda tw: tw.gyro[0],
    "gyro_y": lambda tw: tw.gyro[1],
    "gyro_z": lambda tw: tw.gyro[2],
    "actuator_thrust": lambda tw: tw.actuator_thrust,
    "log_cmd_thrust": lambda tw: tw.cmd_thrust_log,
    "cmd_roll": lambda tw: tw.control_roll,
    "cmd_pitch": lambda tw: tw.control_pitch,
    "cmd_yaw": lambda tw: tw.control_yaw,
    **{f"u{i + 1}": (lambda tw, i=i: tw.u[:, i]) for i in range(4)},
}


class BatchStabilizer(Lanes):
    """N twins of one release with per-lane parameters. Set the input arrays, call tick(), read outputs."""

    def __init__(
        self, release: str, params: list[dict[str, float]], propellers: str = DEFAULT_PROPELLERS
    ) -> None:
        prof = self.profile = get_profile(release)
        if propellers not in PROPELLERS:
            raise ValueError(f"unknown propeller set {propellers!r}")
        self.release = release
        n = len(params)
        lanes = []
        for overrides in params:
            values = parameter_defaults(release)
            if overrides:
                check_parameters(overrides)
                values.update({k: float(v) for k, v in overrides.items()})
            lanes.append(values)
        num = self.num = prof.num
        dt = self.dtype = np.float32 if num is np.float32 else np.float64

        def par(name: str) -> np.ndarray:
            return column([v[name] for v in lanes], dt)

        self.zero = num(0.0)
        self.k180, self.k360 = num(180.0), num(360.0)
        self.dt_att = num(1.0) / num(500.0)
        dt_pos = num(1.0) / num(100.0)

        def gains(group: str, axis: str, snake: bool) -> dict[str, np.ndarray]:
            if snake:
                names = {g: f"{group}.{axis}_{g}" for g in ("kp", "ki", "kd", "kff")}
            else:
                ff = "KFF" if group == "velCtlPid" else "Kff"
                names = {"kp": f"{group}.{axis}Kp", "ki": f"{group}.{axis}Ki", "kd": f"{group}.{axis}Kd"}
                names["kff"] = f"{group}.{axis}{ff}"
            return {g: par(name) for g, name in names.items()}

        self.all_lanes = np.ones(n, dtype=bool)
        self.att = {
            a: new_pids(n, prof, self.dt_att, ATTITUDE_I_LIMITS[a], gains("pid_attitude", a, True), None)
            for a in ("roll", "pitch", "yaw")
        }
        self.rate = {
            a: new_pids(n, prof, self.dt_att, RATE_I_LIMITS[a], gains("pid_rate", a, True), None)
            for a in ("roll", "pitch", "yaw")
        }
        self._pos_filters = prof.position_d_filters
        filt = POSITION_LPF if prof.position_d_filters else None
        self.pos = {}
        for group, axes in (("posCtlPid", ("x", "y", "z")), ("velCtlPid", ("vx", "vy", "vz"))):
            for a in axes:
                limit = DEFAULT_PID_INTEGRATION_LIMIT
                self.pos[a] = new_pids(n, prof, dt_pos, limit, gains(group, a, False), filt)
        self.thrust_base = column([num(int(v["posCtlPid.thrustBase"])) for v in lanes], dt)
        self.thrust_min = column([num(int(v["posCtlPid.thrustMin"])) for v in lanes], dt)
        self.r_limit, self.p_limit = par("posCtlPid.rLimit"), par("posCtlPid.pLimit")
        self.x_vel_max, self.y_vel_max = par("posCtlPid.xVelMax"), par("posCtlPid.yVelMax")
        self.z_vel_max = par("posCtlPid.zVelMax")
        self._k_pos(prof)
        # sensors
        if prof.gyro_filter == "lpf2p":
            self.gyro_lpf = [np.tile(new_lpf2p(num, *GYRO_LPF), (n, 1)) for _ in range(3)]
        else:
            self.seed_gyro = [np.zeros(n) for _ in range(3)]
        self._compensation_constants(propellers)
        z = np.zeros(n, dtype=dt)
        self.ad_roll, self.ad_pitch, self.ad_yaw = z.copy(), z.copy(), z.copy()
        self.rd_roll, self.rd_pitch, self.rd_yaw = z.copy(), z.copy(), z.copy()
        self.actuator_thrust = z.copy()
        self.control_thrust = z.copy()
        self.cmd_thrust_log = z.copy()
        zi = np.zeros(n, dtype=np.int64)
        self.control_roll, self.control_pitch, self.control_yaw = zi.copy(), zi.copy(), zi.copy()
        self.prev_active = np.zeros(n, dtype=bool)
        self.vbat_filtered = np.full(n, num(VBAT_LPF_START), dtype=dt)
        self.u = np.zeros((n, 4), dtype=np.float64 if prof.seed_motor_path else np.int64)
        self.m = np.zeros((n, 4), dtype=np.int64)
        self.pwm = np.zeros((n, 4))
        self.gyro = (z.copy(), z.copy(), z.copy())
        self.error = np.zeros(n, dtype=bool)  # a lane whose scalar twin would have raised
        self.step_count = 1

    def _k_pos(self, prof) -> None:
        num = self.num
        if num is np.float32:
            self.k_pi = from_bits(0x40490FDB)
            self.k_lim_vz = num(UINT16_MAX // 2) / num(1000.0)
        else:
            self.k_pi = math.pi
            self.k_lim_vz = prof.vz_output_limit
        self.k_rp_overhead = num(1.10)
        self.k_vel_overhead = num(1.10)
        self.k_half = num(0.5)
        self.k_thrust_scale = num(1000.0)
        self.k_uint16_max = num(UINT16_MAX)

    def _compensation_constants(self, propellers: str) -> None:
        law = self.profile.battery_law
        f32 = np.float32
        if law == "cubic":
            c0, c1, c2, c3, thrust_min, thrust_max = (f32(v) for v in PROPELLERS[propellers])
            self.c_c0, self.c_tmin, self.c_tmax = c0, thrust_min, thrust_max
            self.c_3c3 = f32(3.0) * c3
            self.c_p = (-c2) / self.c_3c3
            r = c1 / self.c_3c3
            self.c_ppp = (self.c_p * self.c_p) * self.c_p
            self.c_c2c1 = c2 * c1
            self.c_6c3c3 = (f32(6.0) * c3) * c3
            rp = r - (self.c_p * self.c_p)
            self.c_rp3 = (rp * rp) * rp
        elif law not in ("quadratic", "seed"):
            raise ValueError(f"unknown battery law {law!r}")

    # ------------------------------------------------------------------ tick
    def tick(self, inputs: dict[str, np.ndarray]) -> None:
        """One 1 kHz pass. inputs: the plant's 13 outputs (float64), sp_active (bool), x_sp..yaw_sp."""
        prof = self.profile
        dt = self.dtype
        step = self.step_count
        gx, gy, gz = ((inputs[k] * RAD2DEG).astype(dt) for k in ("p", "q", "r"))
        roll = (inputs["roll"] * RAD2DEG).astype(dt)
        pitch = (-(inputs["pitch"] * RAD2DEG)).astype(dt)
        yaw = (inputs["yaw"] * RAD2DEG).astype(dt)
        x, y, z, vx, vy, vz, vbat = (inputs[k].astype(dt) for k in ("x", "y", "z", "vx", "vy", "vz", "vbat"))
        active = inputs["sp_active"]
        xs, ys, zs = (inputs[k].astype(dt) for k in ("x_sp", "y_sp", "z_sp"))
        yaws = (inputs["yaw_sp"] * RAD2DEG).astype(dt)

        if prof.gyro_filter == "lpf2p":
            self.gyro = tuple(self._lpf(f, g) for f, g in zip(self.gyro_lpf, (gx, gy, gz), strict=True))
        else:
            a = SEED_GYRO_A
            b = 1.0 - a
            s = self.seed_gyro
            self.gyro = (b * s[0], b * s[1], b * s[2])
            self.seed_gyro = [-a * s[0] + gx, -a * s[1] + gy, -a * s[2] + gz]

        zero = self.zero
        all_active = bool(active.all())
        if all_active:
            sp_x, sp_y, sp_z, sp_yaw = xs, ys, zs, yaws
        else:
            sp_x, sp_y, sp_z, sp_yaw = (np.where(active, v, zero) for v in (xs, ys, zs, yaws))
        state = {"roll": roll, "pitch": pitch, "yaw": yaw, "x": x, "y": y, "z": z}
        self._controller(step, active, all_active, sp_x, sp_y, sp_z, sp_yaw, state, vx, vy, vz)
        if prof.seed_motor_path:
            self._control_motors_seed(step, inputs["vbat"])
        else:
            self._control_motors(vbat)
        self.step_count = step + 1

    def _reinitialize(self, mask: np.ndarray, state: dict) -> None:
        """controllerPidReinitialize (2026.08) on the lanes of mask."""
        pos = self.pos
        zero = self.zero
        for a in ("x", "y", "z"):
            self._reset(pos[a], state[a], mask)
        for a in ("vx", "vy", "vz"):
            self._reset(pos[a], zero, mask)
        if self._pos_filters:
            for pids in pos.values():
                lpf2p_clear_lanes(pids, P.PID_LPF, mask)
        for a in ("roll", "pitch", "yaw"):
            self._reset(self.att[a], state[a], mask)
            self._reset(self.rate[a], zero, mask)
        self.ad_roll = np.where(mask, state["roll"], self.ad_roll)
        self.ad_pitch = np.where(mask, state["pitch"], self.ad_pitch)

    def _reset_2023(self, mask: np.ndarray) -> None:
        zero = self.zero
        for pids in (*self.att.values(), *self.rate.values(), *self.pos.values()):
            self._reset(pids, zero, mask)

    def _lanes(self, value) -> np.ndarray:  # noqa: ANN001 - an array or a scalar of the number type
        return np.ascontiguousarray(
            np.broadcast_to(np.asarray(value, dtype=self.dtype), self.all_lanes.shape)
        )

    def _reset(self, pids: np.ndarray, actual, mask: np.ndarray) -> None:  # noqa: ANN001
        pid_reset_lanes(pids, self._lanes(actual), mask)

    def _update(self, pids: np.ndarray, desired, measured, is_yaw: bool, update_error: bool, mask=None):  # noqa: ANN001, ANN202
        """pid_update on the lanes of mask (all when None); is_yaw and update_error as pid.pid_update."""
        out = np.zeros(pids.shape[0], dtype=self.dtype)
        lanes = self.all_lanes if mask is None else mask
        pid_lanes(pids, self._lanes(desired), self._lanes(measured), is_yaw, update_error, lanes, out)
        return out

    def _lpf(self, filters: np.ndarray, samples: np.ndarray) -> np.ndarray:
        out = np.empty(filters.shape[0], dtype=self.dtype)
        lpf2p_lanes(filters, 0, self._lanes(samples), out)
        return out

    def _cap_angle(self, angle: np.ndarray) -> np.ndarray:
        bad = (angle > CAP_ANGLE_RANGE) | (angle < -CAP_ANGLE_RANGE)
        if bad.any():  # the scalar twin raises here; the engine stops these lanes as model errors
            self.error |= bad
            angle = np.where(bad, self.zero, angle)
        k180, k360 = self.k180, self.k360
        while (angle > k180).any():
            angle = np.where(angle > k180, angle - k360, angle)
        while (angle < -k180).any():
            angle = np.where(angle < -k180, angle + k360, angle)
        return angle

    def _controller(self, step, active, all_active, sp_x, sp_y, sp_z, sp_yaw, state, vx, vy, vz) -> None:
        prof = self.profile
        zero = self.zero
        if prof.mode_change_reset:
            changed = active != self.prev_active
            if changed.any():
                self._reinitialize(changed, state)
            self.prev_active = active
        phase_step = step - prof.phase_offset
        attitude_tick = phase_step % ATTITUDE_DIVIDER == 0
        if attitude_tick:
            ad_yaw = sp_yaw if all_active else np.where(active, sp_yaw, self.ad_yaw)
            self.ad_yaw = self._cap_angle(ad_yaw)
        if phase_step % POSITION_DIVIDER == 0:
            self.actuator_thrust = self._position(active, all_active, sp_x, sp_y, sp_z, state, vx, vy, vz)
        if attitude_tick:
            if not all_active:
                self.actuator_thrust = np.where(active, self.actuator_thrust, zero)
                self.ad_roll = np.where(active, self.ad_roll, zero)
                self.ad_pitch = np.where(active, self.ad_pitch, zero)
            self._attitude(state)
            self.control_roll, self.control_pitch, yaw_out = self._rates_out()
            self.control_yaw = -yaw_out
            self.cmd_thrust_log = self.control_thrust
        self.control_thrust = self.actuator_thrust
        if prof.resets != "none":
            off = self.control_thrust == zero
            if off.any():
                self.control_roll = np.where(off, 0, self.control_roll)
                self.control_pitch = np.where(off, 0, self.control_pitch)
                self.control_yaw = np.where(off, 0, self.control_yaw)
                self.cmd_thrust_log = np.where(off, zero, self.cmd_thrust_log)
                if prof.resets == "2026.08":
                    self._reinitialize(off, state)
                else:
                    self._reset_2023(off)
                self.ad_yaw = np.where(off, state["yaw"], self.ad_yaw)

    def _sin_cos(self, yaw_deg: np.ndarray):
        psi = (yaw_deg * self.k_pi) / self.k180
        lm = vlibm()
        if self.profile.glibc:
            return lm.sinf(psi), lm.cosf(psi)
        return lm.sin(psi), lm.cos(psi)

    def _position(self, active, all_active, sp_x, sp_y, sp_z, state, vx, vy, vz):
        """positionController + velocityController; writes ad_roll/ad_pitch, returns the thrust."""
        pos = self.pos
        limit = P.OUTPUT_LIMIT
        pos["x"][:, limit] = self.x_vel_max * self.k_vel_overhead
        pos["y"][:, limit] = self.y_vel_max * self.k_vel_overhead
        z_max = np.where(self.z_vel_max > self.k_half, self.z_vel_max, self.k_half)
        pos["z"][:, limit] = z_max * self.k_vel_overhead
        s, c = self._sin_cos(state["yaw"])
        x, y = state["x"], state["y"]
        setp_body_x = (sp_x * c) + (sp_y * s)
        setp_body_y = (sp_y * c) - (sp_x * s)
        state_body_x = (x * c) + (y * s)
        state_body_y = (y * c) - (x * s)
        mask = None if all_active else active
        vsx = self._update(pos["x"], setp_body_x, state_body_x, False, True, mask)
        vsy = self._update(pos["y"], setp_body_y, state_body_y, False, True, mask)
        vsz = self._update(pos["z"], sp_z, state["z"], False, True, mask)
        if not all_active:
            # modes off: the (zero) velocity setpoint, rotated into the body frame as the firmware does
            zero = self.zero
            vsx = np.where(active, vsx, (zero * c) + (zero * s))
            vsy = np.where(active, vsy, (zero * c) - (zero * s))
            vsz = np.where(active, vsz, zero)
        pos["vx"][:, limit] = self.p_limit * self.k_rp_overhead
        pos["vy"][:, limit] = self.r_limit * self.k_rp_overhead
        pos["vz"][:, limit] = self.k_lim_vz
        state_body_vx = (vx * c) + (vy * s)
        state_body_vy = (vy * c) - (vx * s)
        pitch = -self._update(pos["vx"], vsx, state_body_vx, False, True)
        roll = -self._update(pos["vy"], vsy, state_body_vy, False, True)
        self.ad_roll = constrain(roll, -self.r_limit, self.r_limit)
        self.ad_pitch = constrain(pitch, -self.p_limit, self.p_limit)
        thrust_raw = self._update(pos["vz"], vsz, vz, False, True)
        thrust = (thrust_raw * self.k_thrust_scale) + self.thrust_base
        thrust = np.where(thrust < self.thrust_min, self.thrust_min, thrust)
        return constrain(thrust, self.zero, self.k_uint16_max)

    def _attitude(self, state) -> None:
        att = self.att
        self.rd_roll = self._update(att["roll"], self.ad_roll, state["roll"], False, True)
        self.rd_pitch = self._update(att["pitch"], self.ad_pitch, state["pitch"], False, True)
        if self.profile.d_on_measurement:
            self.rd_yaw = self._update(att["yaw"], self.ad_yaw, state["yaw"], True, True)
        else:
            # 2023.11: the wrapped error is set from outside (pidSetError); desired stays 0
            pids = att["yaw"]
            e = self.ad_yaw - state["yaw"]
            pids[:, P.ERROR] = np.where(
                e > self.k180, e - self.k360, np.where(e < -self.k180, e + self.k360, e)
            )
            self.rd_yaw = self._update(pids, pids[:, P.DESIRED], state["yaw"], False, False)

    def _rates_out(self):
        rate = self.rate
        gyro_x, gyro_y, gyro_z = self.gyro
        r = self._update(rate["roll"], self.rd_roll, gyro_x, False, True)
        p = self._update(rate["pitch"], self.rd_pitch, -gyro_y, False, True)
        y = self._update(rate["yaw"], self.rd_yaw, gyro_z, False, True)
        if self.profile.cast_floor:
            return saturate_int16_floor(r), saturate_int16_floor(p), -saturate_int16_floor(-y)
        return saturate_int16(r), saturate_int16(p), saturate_int16(y)

    # ------------------------------------------------------------------ motors
    def _control_motors(self, vbat: np.ndarray) -> None:
        f32 = np.float32
        half = f32(2.0)
        r = np.trunc(self.control_roll.astype(f32) / half)
        p = np.trunc(self.control_pitch.astype(f32) / half)
        y = self.control_yaw.astype(f32)
        t = self.control_thrust
        # motors as rows (4, N): one operation per step of the formula for all four
        u = np.stack((((t - r) + p) + y, ((t - r) - p) - y, ((t + r) - p) + y, ((t + r) + p) - y))
        if self.profile.vbat_lpf:
            sv = self.vbat_filtered
            sv = sv + (f32(VBAT_LPF_GAIN) * (vbat - sv))
            self.vbat_filtered = sv
            v = sv
        else:
            v = vbat
        ui = c_int(u)
        self.u = ui.T
        with np.errstate(all="ignore"):
            comp = self._cubic if self.profile.battery_law == "cubic" else self._quadratic
            bc = c_int(comp(ui.astype(f32), v))
        highest = np.maximum(bc.max(axis=0), 0)
        reduction = np.where(highest > UINT16_MAX, highest - UINT16_MAX, 0)
        t = bc - reduction
        self.m = np.where(t < 0, 0, t).T
        self.capped = highest > UINT16_MAX

    @staticmethod
    def _quadratic(cmd: np.ndarray, v: np.ndarray) -> np.ndarray:
        f32 = np.float32
        thrust_g = (cmd / f32(65536.0)) * f32(60.0)
        v_req = ((f32(-0.0006239) * thrust_g) * thrust_g) + (f32(0.088) * thrust_g)
        return np.where(v < f32(2.0), cmd, f32(65535.0) * (v_req / v))

    def _cubic(self, cmd: np.ndarray, v: np.ndarray) -> np.ndarray:
        f32 = np.float32
        lm = vlibm()
        thrust = (cmd / f32(65535.0)) * self.c_tmax
        q = self.c_ppp + ((self.c_c2c1 - (self.c_3c3 * (self.c_c0 - thrust))) / self.c_6c3c3)
        radicand = (q * q) + self.c_rp3
        s = np.sqrt(radicand)  # NaN for a negative radicand, as the scalar twin's
        u = (lm.cbrtf(q + s) + lm.cbrtf(q - s)) + self.c_p
        out = f32(65535.0) * (u / v)
        return np.where((v < f32(2.0)) | (thrust < self.c_tmin), f32(0.0), out)

    def _control_motors_seed(self, step: int, vbat: np.ndarray) -> None:
        if (step - self.profile.phase_offset) % ATTITUDE_DIVIDER == 0:
            r = np.floor(self.control_roll * 0.5)
            p = np.floor(self.control_pitch * 0.5)
            y = self.control_yaw
            t = self.control_thrust.astype(np.float64)
            self.u = np.stack([t - r + p + y, t - r - p - y, t + r - p + y, t + r + p - y], axis=1)
        v = vbat[:, None]
        with np.errstate(all="ignore"):
            thrust_g = 60.0 * self.u / 65536.0
            volts = -0.0006239 * thrust_g * thrust_g + 0.088 * thrust_g
            out = 65535.0 * volts / v
        out = np.where(out < 0.0, 0.0, np.where(out > 65535.0, 65535.0, out))
        self.pwm = np.where(v <= 0.0, 0.0, out)
        self.m = np.rint(self.pwm).astype(np.int64)
        self.capped = np.zeros(self.m.shape[0], dtype=bool)
