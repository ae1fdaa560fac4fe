"""The firmware twin over N lanes: crazyflie_twin.stabilizer.Stabilizer's tick, one release.

The blocks are the scalar twin's own kernels, compiled (harness/batch/compiled.py) and run lane by lane: the
gyro low-pass (filter.py), the PID controller (controller_pid.py with the attitude and position controllers
and their PIDs), and the motor stage (power_distribution_quadrotor.py's mixer, int32 conversion and cap,
motors.py's battery laws). Each lane holds its controller's arrays as rows (N, fields), built by the scalar
ControllerPid itself. What stays here over arrays: the firmware-unit inputs (rounded to the profile's number
type as Stabilizer.firmware_inputs does), the position-mode or null setpoint, the 2026.08 supply-voltage
low-pass, and the seed-simulink profile's paths (its 116 Hz gyro block and its double-precision motor path),
locked to the scalar twin by tests/batch/test_batch_bit_identity.py.
"""

from __future__ import annotations

import math

import numpy as np
from crazyflie_twin.controller_arrays import CTRL_PITCH as FS_PITCH
from crazyflie_twin.controller_arrays import CTRL_ROLL as FS_ROLL
from crazyflie_twin.controller_arrays import CTRL_THRUST as FS_THRUST
from crazyflie_twin.controller_arrays import CTRL_YAW as FS_YAW
from crazyflie_twin.controller_arrays import (
    SE_ACC_Z,
    SE_GYRO_X,
    SE_GYRO_Y,
    SE_GYRO_Z,
    make_control,
    make_sensors,
    make_setpoint,
    make_state,
)
from crazyflie_twin.controller_arrays import SP_X as FS_SP_X
from crazyflie_twin.controller_arrays import SP_Y as FS_SP_Y
from crazyflie_twin.controller_arrays import SP_YAW as FS_SP_YAW
from crazyflie_twin.controller_arrays import SP_Z as FS_SP_Z
from crazyflie_twin.controller_arrays import ST_PITCH as FS_ST_PITCH
from crazyflie_twin.controller_arrays import ST_ROLL as FS_ST_ROLL
from crazyflie_twin.controller_arrays import ST_VX as FS_ST_VX
from crazyflie_twin.controller_arrays import ST_VY as FS_ST_VY
from crazyflie_twin.controller_arrays import ST_VZ as FS_ST_VZ
from crazyflie_twin.controller_arrays import ST_X as FS_ST_X
from crazyflie_twin.controller_arrays import ST_Y as FS_ST_Y
from crazyflie_twin.controller_arrays import ST_YAW as FS_ST_YAW
from crazyflie_twin.controller_arrays import ST_Z as FS_ST_Z
from crazyflie_twin.controller_full_state import (
    BRESCIANINI,
    MELLINGER,
    PID,
    FullStateControllers,
    resolve_controller,
)
from crazyflie_twin.controller_pid import (
    ACTUATOR_THRUST,
    AD_PITCH,
    AD_ROLL,
    AD_YAW,
    BAD_YAW,
    CMD_THRUST_LOG,
    CONTROL_PITCH,
    CONTROL_ROLL,
    CONTROL_THRUST,
    CONTROL_YAW,
    RD_PITCH,
    RD_ROLL,
    RD_YAW,
    ControllerPid,
    profile_switches,
)  # fmt: skip
from crazyflie_twin.filter import new_lpf2p
from crazyflie_twin.motors import K_FIELDS, cubic_constants
from crazyflie_twin.params import check_parameters, parameter_defaults
from crazyflie_twin.platform_defaults import cf_mass
from crazyflie_twin.profiles import DEFAULT_PROPELLERS, PROPELLERS, get_profile
from crazyflie_twin.stabilizer_types import (
    MODES_NULL,
    MODES_POSITION,
    SP_FIELDS,
    SP_X,
    SP_Y,
    SP_YAW,
    SP_Z,
    SPM_FIELDS,
    ST_FIELDS,
    ST_PITCH,
    ST_ROLL,
    ST_VX,
    ST_VY,
    ST_VZ,
    ST_X,
    ST_Y,
    ST_YAW,
    ST_Z,
)  # fmt: skip

from harness.batch.compiled import controller_lanes, lpf2p_lanes, motors_lanes
from harness.batch.controllers import lane_loops
from harness.batch.lanes import Lanes

RAD2DEG = 180.0 / math.pi
INT16_MAX = 32767
UINT16_MAX = 65535
INT32_MIN = -(2**31)
ATTITUDE_DIVIDER = 2  # 1000 Hz / 500 Hz (the seed mixer's hold)
GYRO_LPF = (1000.0, 80.0)
SEED_GYRO_A = math.exp(-2.0 * math.pi * 116.0 / 1000.0)
VBAT_LPF_START = 4.2
VBAT_LPF_GAIN = 0.01
_MODES_POSITION = np.array(MODES_POSITION, dtype=np.int64)
_MODES_NULL = np.array(MODES_NULL, dtype=np.int64)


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
        kinds = []
        for overrides in params:
            overrides = dict(overrides or {})
            # the controller FMU's `controller` parameter: stabilizer.controller of this lane
            kinds.append(resolve_controller(release, overrides.pop("controller", None)))
            values = parameter_defaults(release)
            if release == "2026.08":  # as Stabilizer: CF_MASS follows the propeller set
                values["ctrlMel.mass"] = cf_mass(release, propellers)
            if overrides:
                check_parameters(overrides)
                values.update({k: float(v) for k, v in overrides.items()})
            lanes.append(values)
        self._full_state_arrays(release, propellers, lanes, kinds)
        num = self.num = prof.num
        dt = self.dtype = np.float32 if num is np.float32 else np.float64

        self.zero = num(0.0)
        # one scalar ControllerPid per lane, initialised as the FMU initialises its own, stacked into lanes
        controllers = []
        for values in lanes:
            ctl = ControllerPid(prof)
            ctl.controller_pid_init(values)
            controllers.append(ctl)
        self.pids = np.stack([ctl.pids for ctl in controllers])
        self.c = np.stack([ctl.c for ctl in controllers])
        self.pc = np.stack([ctl.pc for ctl in controllers])
        self.ci = np.stack([ctl.ci for ctl in controllers])
        # shared by every lane: a tuple, so that Lanes.keep leaves it whole
        self.pf = tuple(int(v) for v in profile_switches(prof))
        self.sp = np.zeros((n, SP_FIELDS), dtype=dt)
        self.spm = np.zeros((n, SPM_FIELDS), dtype=np.int64)
        self.st = np.zeros((n, ST_FIELDS), dtype=dt)
        self.gyro_lanes = np.zeros((n, 3), dtype=dt)
        # sensors
        if prof.gyro_filter == "lpf2p":
            self.gyro_lpf = [np.tile(new_lpf2p(num, *GYRO_LPF), (n, 1)) for _ in range(3)]
        else:
            self.seed_gyro = [np.zeros(n) for _ in range(3)]
        self._compensation_constants(propellers)
        z = np.zeros(n, dtype=dt)
        self.vbat_filtered = np.full(n, num(VBAT_LPF_START), dtype=dt)
        self.u = np.zeros((n, 4), dtype=np.float64 if prof.seed_motor_path else np.int64)
        self.m = np.zeros((n, 4), dtype=np.int64)
        self.pwm = np.zeros((n, 4))
        self.gyro = (z.copy(), z.copy(), z.copy())
        self.error = np.zeros(n, dtype=bool)  # a lane whose scalar twin would have raised
        self.step_count = 1

    def _full_state_arrays(self, release: str, propellers: str, lanes: list[dict], kinds: list[int]) -> None:
        """Mellinger's and Brescianini's arrays, one row per lane, made as each lane's Stabilizer makes them
        (crazyflie_twin.controller_full_state); kind: the lane's controller number."""
        self.kind = np.array(kinds, dtype=np.int64)
        self.mel_lane = self.kind == MELLINGER
        self.bres_lane = self.kind == BRESCIANINI
        self.pid_lane = self.kind == PID
        self.any_full = bool((~self.pid_lane).any())
        if not self.any_full:
            return
        holders = [FullStateControllers(release, propellers, values) for values in lanes]
        self.ft_k = np.stack([h.ft_k for h in holders])  # per lane, so that Lanes.keep can drop lanes
        self.variant = holders[0].variant
        for name in ("mel_s", "mel_g", "bre_s", "bre_g"):
            setattr(self, name, np.stack([getattr(h, name) for h in holders]))
        n = len(lanes)
        self.fcontrol = np.tile(make_control(), (n, 1))
        self.fsp = np.tile(make_setpoint(), (n, 1))
        self.fmodes = np.zeros((n, 7), dtype=np.int64)
        self.fst = np.tile(make_state(), (n, 1))
        self.fsens = np.tile(make_sensors(), (n, 1))
        self.fsens[:, SE_ACC_Z] = np.float32(1.0)  # the Stabilizer's accelerometer attributes: (0, 0, 1) g
        self.ft_out = np.zeros((n, 4), dtype=np.int64)

    def _run_pid_lanes(self, step: int) -> None:
        """controller_lanes on the PID's lanes only: the others' PID stays at its boot state, as in a
        Stabilizer that never runs it (its att_sp_*, rate_sp_* and thrust logs read that)."""
        idx = np.flatnonzero(self.pid_lane)
        if idx.size == 0:
            return
        arrays = [self.pids[idx], self.c[idx], self.pc[idx], self.ci[idx]]
        controller_lanes(
            *arrays, self.pf, self.sp[idx], self.spm[idx], self.st[idx], self.gyro_lanes[idx], step
        )
        self.pids[idx], self.c[idx], self.pc[idx], self.ci[idx] = arrays

    def _run_full_state(self, step: int, active: np.ndarray, cols: tuple) -> None:
        st = self.fst
        for col, v in zip(
            (FS_ST_ROLL, FS_ST_PITCH, FS_ST_YAW, FS_ST_X, FS_ST_Y, FS_ST_Z, FS_ST_VX, FS_ST_VY, FS_ST_VZ),
            cols,
            strict=True,
        ):
            st[:, col] = v
        se = self.fsens
        se[:, SE_GYRO_X], se[:, SE_GYRO_Y], se[:, SE_GYRO_Z] = self.gyro
        sp = self.fsp
        sp[:, FS_SP_X], sp[:, FS_SP_Y] = self.sp[:, SP_X], self.sp[:, SP_Y]
        sp[:, FS_SP_Z], sp[:, FS_SP_YAW] = self.sp[:, SP_Z], self.sp[:, SP_YAW]
        self.fmodes[:] = self.spm[:, :7]
        lane_loops()["full_state"](
            self.kind, self.variant, self.mel_s, self.mel_g, self.bre_s, self.bre_g, self.fcontrol, sp,
            self.fmodes, st, se, self.ft_k, self.ft_out, step,
        )  # fmt: skip

    def _compensation_constants(self, propellers: str) -> None:
        law = self.profile.battery_law
        if law not in ("cubic", "quadratic", "seed"):
            raise ValueError(f"unknown battery law {law!r}")
        self._cubic = law == "cubic"
        # the cubic law's folded constants, shared by every lane: a tuple, which Lanes.keep leaves whole
        k = cubic_constants(propellers) if self._cubic else np.zeros(K_FIELDS, dtype=np.float32)
        self._k = tuple(k)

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

        st = self.st
        for col, v in ((ST_ROLL, roll), (ST_PITCH, pitch), (ST_YAW, yaw), (ST_X, x), (ST_Y, y), (ST_Z, z)):
            st[:, col] = v
        st[:, ST_VX], st[:, ST_VY], st[:, ST_VZ] = vx, vy, vz
        # commanderGetSetpoint: absolute position and yaw, or the null setpoint (every mode off, every field
        # 0)
        sp = self.sp
        sp[:, SP_X] = np.where(active, xs, self.zero)
        sp[:, SP_Y] = np.where(active, ys, self.zero)
        sp[:, SP_Z] = np.where(active, zs, self.zero)
        sp[:, SP_YAW] = np.where(active, yaws, self.zero)
        self.spm[:, :7] = np.where(active[:, None], _MODES_POSITION, _MODES_NULL)
        g = self.gyro_lanes
        g[:, 0], g[:, 1], g[:, 2] = self.gyro
        if not self.any_full:
            controller_lanes(self.pids, self.c, self.pc, self.ci, self.pf, sp, self.spm, st, g, step)
        else:
            self._run_pid_lanes(step)
            self._run_full_state(step, active, (roll, pitch, yaw, x, y, z, vx, vy, vz))
        bad = (self.ci[:, BAD_YAW] != 0) & self.pid_lane
        if bad.any():  # the scalar twin raises here; the engine stops these lanes as model errors
            self.error |= bad
            self.ci[:, BAD_YAW] = 0
        if prof.seed_motor_path:
            self._control_motors_seed(step, inputs["vbat"])
        else:
            self._control_motors(vbat)
        self.step_count = step + 1

    def _lpf(self, filters: np.ndarray, samples: np.ndarray) -> np.ndarray:
        out = np.empty(filters.shape[0], dtype=self.dtype)
        lpf2p_lanes(filters, 0, np.ascontiguousarray(samples, dtype=self.dtype), out)
        return out

    # the controller's values as the scalar Stabilizer names them
    ad_roll = property(lambda self: self.c[:, AD_ROLL])
    ad_pitch = property(lambda self: self.c[:, AD_PITCH])
    ad_yaw = property(lambda self: self.c[:, AD_YAW])
    rd_roll = property(lambda self: self.c[:, RD_ROLL])
    rd_pitch = property(lambda self: self.c[:, RD_PITCH])
    rd_yaw = property(lambda self: self.c[:, RD_YAW])
    actuator_thrust = property(lambda self: self.c[:, ACTUATOR_THRUST])
    cmd_thrust_log = property(lambda self: self.c[:, CMD_THRUST_LOG])
    # control_t's legacy members: the PID's, or on Mellinger lanes Mellinger's
    control_thrust = property(lambda self: self._legacy(self.c[:, CONTROL_THRUST], FS_THRUST, np.float32))
    control_roll = property(lambda self: self._legacy(self.ci[:, CONTROL_ROLL], FS_ROLL, np.int64))
    control_pitch = property(lambda self: self._legacy(self.ci[:, CONTROL_PITCH], FS_PITCH, np.int64))
    control_yaw = property(lambda self: self._legacy(self.ci[:, CONTROL_YAW], FS_YAW, np.int64))

    def _legacy(self, pid: np.ndarray, field: int, dtype: type) -> np.ndarray:
        if not self.any_full:
            return pid
        return np.where(self.mel_lane, self.fcontrol[:, field].astype(dtype), pid)

    # ------------------------------------------------------------------ motors
    def _control_motors(self, vbat: np.ndarray) -> None:
        """controlMotors: the supply-voltage low-pass (2026.08, as Stabilizer._battery_voltage), then the
        compiled mixer, battery law and cap of the scalar twin (motors_lanes)."""
        if self.profile.vbat_lpf:
            sv = self.vbat_filtered
            sv = sv + (np.float32(VBAT_LPF_GAIN) * (vbat - sv))
            self.vbat_filtered = sv
            v = sv
        else:
            v = vbat
        n = self.ci.shape[0]
        self.u = np.empty((n, 4), dtype=np.int64)
        self.m = np.empty((n, 4), dtype=np.int64)
        self.capped = np.empty(n, dtype=bool)
        # Brescianini's lanes: powerDistributionForceTorque's commands instead of the legacy mixer's
        forced = self.bres_lane if self.any_full else np.zeros(n, dtype=bool)
        forced_u = self.ft_out if self.any_full else self.u
        motors_lanes(
            np.ascontiguousarray(self.control_roll), np.ascontiguousarray(self.control_pitch),
            np.ascontiguousarray(self.control_yaw), np.ascontiguousarray(self.control_thrust),
            np.ascontiguousarray(v, dtype=np.float32), self._cubic, self._k, forced, forced_u,
            self.u, self.m, self.capped,
        )  # fmt: skip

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
