"""The PID controller's top level (src/modules/src/controller/controller_pid.c): controllerPid and its resets.

Order per call, docs/FIRMWARE.md §3 and §16.7: (2026.08) reinitialise on a setpoint-mode change; on attitude
ticks the yaw setpoint; on position ticks the position/velocity controller; on attitude ticks the manual
overrides, the attitude PIDs, the rate PIDs and the int16 outputs (yaw negated); every tick control.thrust =
actuatorThrust and, if that is exactly 0, the zero-thrust reset.

Gates: RATE_DO_EXECUTE(rate, step) is step % (1000 / rate) == 0 with step starting at 1, so attitude runs on
even steps and position on multiples of 10. The seed-simulink profile has zero-offset sample phases instead
(step - 1, docs/SEED_MODEL.md §7.2) and no resets at all.

Kernel form (docs/ARCHITECTURE.md): `controller_pid` is a kernel over the controller's arrays (its twelve
PIDs, its floats `c`, the position constants `pc`, its ints `ci`, the profile's switches `pf`, the setpoint
`sp`/`spm` and the state `st`); the batched engine compiles the same function. ControllerPid holds the arrays
for one controller and keeps the object API (setpoint_t, state_t, control_t structs) around it.
"""

from __future__ import annotations

import numpy as np

from .attitude_pid_controller import (
    ATTITUDE_PIDS,
    ATTITUDE_RATE,
    PITCH,
    ROLL,
    attitude_controller_correct_attitude_pid,
    attitude_controller_correct_rate_pid,
    attitude_controller_init,
    attitude_controller_reset_all_pid,
)  # fmt: skip
from .pid import PID_FIELDS, new_pid, pid_reset
from .position_controller_pid import (
    POSITION_PIDS,
    POSITION_RATE,
    new_constants,
    position_controller,
    position_controller_init,
    position_controller_reset_all_filters,
    position_controller_reset_all_pid,
    set_limits,
)  # fmt: skip
from .stabilizer_types import (
    MODE_ABS,
    MODE_DISABLE,
    MODE_VELOCITY,
    MODES_NULL,
    SP_FIELDS,
    SP_MODE,
    SP_PITCH,
    SP_RATE_PITCH,
    SP_RATE_ROLL,
    SP_RATE_YAW,
    SP_ROLL,
    SP_THRUST,
    SP_YAW,
    SPM_FIELDS,
    ST_FIELDS,
    ST_PITCH,
    ST_ROLL,
    ST_X,
    ST_Y,
    ST_YAW,
    ST_Z,
    Attitude,
    pack_setpoint,
    pack_state,
)  # fmt: skip

RATE_MAIN_LOOP = 1000
ATTITUDE_DIVIDER = RATE_MAIN_LOOP // ATTITUDE_RATE
POSITION_DIVIDER = RATE_MAIN_LOOP // POSITION_RATE
CONTROLLER_PIDS = 12


def rate_do_execute(rate_hz: int, step: int) -> bool:
    return step % (RATE_MAIN_LOOP // rate_hz) == 0


CAP_ANGLE_RANGE = 1.0e7  # deg; far beyond it float32 steps exceed 360 and the firmware's loop never ends

# c: the controller's floats
(
    AD_ROLL, AD_PITCH, AD_YAW, RD_ROLL, RD_PITCH, RD_YAW, ACTUATOR_THRUST, CMD_THRUST_LOG, CONTROL_THRUST,
    DT_ATTITUDE, ZERO, K180, K360,
) = range(13)  # fmt: skip
C_FIELDS = 13
# ci: the controller's ints; PREV_MODE .. PREV_MODE + 6 is the previous setpoint's modes (2026.08)
CONTROL_ROLL, CONTROL_PITCH, CONTROL_YAW, BAD_YAW, PREV_MODE = range(5)
CI_FIELDS = PREV_MODE + 7
# pf: the profile's switches; RESETS is 0 (none), 1 (2023.11) or 2 (2026.08, controllerPidReinitialize)
(
    RESETS, MODE_CHANGE_RESET, PHASE_OFFSET, VELOCITY_MODE_RESETS_ATTITUDE_PID, GLIBC, CAST_FLOOR,
    POSITION_FILTERS, D_ON_MEASUREMENT,
) = range(8)  # fmt: skip
PF_FIELDS = 8
_RESETS = {"none": 0, "2023.11": 1, "2026.08": 2}


def profile_switches(profile) -> np.ndarray:  # noqa: ANN001 - a Profile
    pf = np.zeros(PF_FIELDS, dtype=np.int64)
    pf[RESETS] = _RESETS[profile.resets]
    pf[MODE_CHANGE_RESET] = profile.mode_change_reset
    pf[PHASE_OFFSET] = profile.phase_offset
    pf[VELOCITY_MODE_RESETS_ATTITUDE_PID] = profile.velocity_mode_resets_attitude_pid
    pf[GLIBC] = profile.glibc
    pf[CAST_FLOOR] = profile.cast_floor
    pf[POSITION_FILTERS] = profile.position_d_filters
    pf[D_ON_MEASUREMENT] = profile.d_on_measurement
    return pf


def cap_angle(angle, k180, k360):  # noqa: ANN001, ANN201 - a kernel
    """Wrap into [-180, 180] by whole turns: (angle, True), or (0, False) when |angle| > CAP_ANGLE_RANGE
    (the firmware's loop would not end; the caller reports it)."""
    if angle > CAP_ANGLE_RANGE or angle < -CAP_ANGLE_RANGE:
        return k180 - k180, False
    while angle > k180:
        angle = angle - k360
    while angle < -k180:
        angle = angle + k360
    return angle, True


def controller_pid_reinitialize(pids, c, pf, st):  # noqa: ANN001, ANN201 - a kernel
    """controllerPidReinitialize (2026.08): prevMeasured-aware resets, filters, desired roll/pitch."""
    zero = c[ZERO]
    position_controller_reset_all_pid(pids, st[ST_X], st[ST_Y], st[ST_Z], zero)
    position_controller_reset_all_filters(pids, pf[POSITION_FILTERS] != 0)
    attitude_controller_reset_all_pid(pids, st[ST_ROLL], st[ST_PITCH], st[ST_YAW], zero)
    c[AD_ROLL] = st[ST_ROLL]
    c[AD_PITCH] = st[ST_PITCH]


def controller_pid_reset_2023(pids, c):  # noqa: ANN001, ANN201 - a kernel
    """attitudeControllerResetAllPID + positionControllerResetAllPID of 2023.11: everything to zero."""
    z = c[ZERO]
    attitude_controller_reset_all_pid(pids, z, z, z, z)
    position_controller_reset_all_pid(pids, z, z, z, z)


def controller_pid(pids, c, pc, ci, pf, sp, spm, st, gx, gy, gz, step):  # noqa: ANN001, ANN201, PLR0912
    """One controllerPid call: control_t lands in ci[CONTROL_ROLL..CONTROL_YAW] and c[CONTROL_THRUST].

    gx, gy, gz: sensorData.gyro (deg/s); step: the stabilizer's tick counter. A yaw setpoint too large to
    wrap sets ci[BAD_YAW] (and uses 0)."""
    zero = c[ZERO]
    if pf[MODE_CHANGE_RESET] != 0:
        changed = False
        for k in range(7):
            if spm[SP_MODE + k] != ci[PREV_MODE + k]:
                changed = True
        if changed:
            controller_pid_reinitialize(pids, c, pf, st)
        for k in range(7):
            ci[PREV_MODE + k] = spm[SP_MODE + k]

    phase_step = step - pf[PHASE_OFFSET]
    attitude_tick = phase_step % ATTITUDE_DIVIDER == 0  # RATE_DO_EXECUTE(ATTITUDE_RATE, step)

    if attitude_tick:
        ad_yaw = c[AD_YAW]
        if spm[SP_MODE + 5] == MODE_VELOCITY:
            # yawMaxDelta is 0 (off) by default and not modelled
            ad_yaw, ok = cap_angle(ad_yaw + (sp[SP_RATE_YAW] * c[DT_ATTITUDE]), c[K180], c[K360])
            if not ok:
                ci[BAD_YAW] = 1
        elif spm[SP_MODE + 5] == MODE_ABS:
            ad_yaw = sp[SP_YAW]
        ad_yaw, ok = cap_angle(ad_yaw, c[K180], c[K360])
        if not ok:
            ci[BAD_YAW] = 1
        c[AD_YAW] = ad_yaw

    if phase_step % POSITION_DIVIDER == 0:  # RATE_DO_EXECUTE(POSITION_RATE, step)
        roll, pitch, thrust = position_controller(pids, pc, sp, spm, st, pf[GLIBC] != 0)
        c[AD_ROLL] = roll
        c[AD_PITCH] = pitch
        c[ACTUATOR_THRUST] = thrust

    if attitude_tick:
        if spm[SP_MODE + 2] == MODE_DISABLE:
            c[ACTUATOR_THRUST] = sp[SP_THRUST]
        if spm[SP_MODE + 0] == MODE_DISABLE or spm[SP_MODE + 1] == MODE_DISABLE:
            c[AD_ROLL] = sp[SP_ROLL]
            c[AD_PITCH] = sp[SP_PITCH]

        rate_roll, rate_pitch, rate_yaw = attitude_controller_correct_attitude_pid(
            pids, st[ST_ROLL], st[ST_PITCH], st[ST_YAW], c[AD_ROLL], c[AD_PITCH], c[AD_YAW],
            pf[D_ON_MEASUREMENT] != 0,
        )  # fmt: skip
        c[RD_ROLL] = rate_roll
        c[RD_PITCH] = rate_pitch
        c[RD_YAW] = rate_yaw
        resets_pid = pf[VELOCITY_MODE_RESETS_ATTITUDE_PID] != 0
        if spm[SP_MODE + 3] == MODE_VELOCITY:
            c[RD_ROLL] = sp[SP_RATE_ROLL]
            if resets_pid:
                pid_reset(pids[ROLL], zero)  # integ, error, prev and deriv to 0
        if spm[SP_MODE + 4] == MODE_VELOCITY:
            c[RD_PITCH] = sp[SP_RATE_PITCH]
            if resets_pid:
                pid_reset(pids[PITCH], zero)

        roll_out, pitch_out, yaw_out = attitude_controller_correct_rate_pid(
            pids, gx, -gy, gz, c[RD_ROLL], c[RD_PITCH], c[RD_YAW], pf[CAST_FLOOR] != 0
        )
        ci[CONTROL_ROLL] = roll_out
        ci[CONTROL_PITCH] = pitch_out
        ci[CONTROL_YAW] = -yaw_out
        c[CMD_THRUST_LOG] = c[CONTROL_THRUST]  # the log lags: thrust before this pass updates it

    c[CONTROL_THRUST] = c[ACTUATOR_THRUST]

    if pf[RESETS] != 0 and c[CONTROL_THRUST] == zero:
        ci[CONTROL_ROLL] = 0
        ci[CONTROL_PITCH] = 0
        ci[CONTROL_YAW] = 0
        c[CMD_THRUST_LOG] = zero
        if pf[RESETS] == 2:
            controller_pid_reinitialize(pids, c, pf, st)
        else:
            controller_pid_reset_2023(pids, c)
        c[AD_YAW] = st[ST_YAW]


def _desired(c: np.ndarray, first: int) -> Attitude:
    out = Attitude(c[ZERO])
    out.roll, out.pitch, out.yaw = c[first], c[first + 1], c[first + 2]
    return out


class ControllerPid:
    """One PID controller's arrays, with the firmware structs' API around controller_pid."""

    __slots__ = ("pids", "c", "pc", "ci", "pf", "sp", "spm", "st")

    def __init__(self, profile) -> None:  # noqa: ANN001 - a Profile
        num = profile.num
        dtype = np.float32 if num is np.float32 else np.float64
        template = new_pid(num, profile.d_on_measurement, profile.integral_limit_on_state)
        self.pids = np.tile(template, (CONTROLLER_PIDS, 1))
        assert self.pids.shape[1] == PID_FIELDS
        self.c = np.zeros(C_FIELDS, dtype=dtype)
        self.c[DT_ATTITUDE] = num(1.0) / num(float(ATTITUDE_RATE))
        self.c[K180], self.c[K360] = 180.0, 360.0
        self.pc = new_constants(profile)
        self.ci = np.zeros(CI_FIELDS, dtype=np.int64)
        self.ci[PREV_MODE : PREV_MODE + 7] = MODES_NULL
        self.pf = profile_switches(profile)
        self.sp = np.zeros(SP_FIELDS, dtype=dtype)
        self.spm = np.zeros(SPM_FIELDS, dtype=np.int64)
        self.st = np.zeros(ST_FIELDS, dtype=dtype)

    def controller_pid_init(self, params: dict[str, float]) -> None:
        attitude_controller_init(self.pids, self.c[DT_ATTITUDE], params)
        position_controller_init(self.pids, self.pc, params, bool(self.pf[POSITION_FILTERS]))

    def set_limits(self, params: dict[str, float]) -> None:
        set_limits(self.pc, params)

    def pid(self, name: str) -> np.ndarray:
        """The PidObject of one PID by its C name ("pid_roll", "pid_vz", ...): a row of the array."""
        return self.pids[{**ATTITUDE_PIDS, **POSITION_PIDS}[name]]

    def reset_position_pids(self) -> None:
        """positionControllerResetAllPID(0, 0, 0) and positionControllerResetAllfilters (alt-hold's first
        packet, crtp_commander_rpyt.c)."""
        zero = self.c[ZERO]
        position_controller_reset_all_pid(self.pids, zero, zero, zero, zero)
        position_controller_reset_all_filters(self.pids, bool(self.pf[POSITION_FILTERS]))

    def controller_pid(self, control, setpoint, sensors, state, step: int) -> None:  # noqa: ANN001
        """controllerPid on the structs: the setpoint, sensors and state in, control_t out."""
        pack_setpoint(setpoint, self.sp, self.spm)
        pack_state(state, self.st)
        gyro = sensors.gyro
        self.run(gyro.x, gyro.y, gyro.z, step)
        self.unpack_control(control)

    def run(self, gx, gy, gz, step: int) -> None:  # noqa: ANN001 - numbers of the profile's type
        """controller_pid on the arrays as they are (sp, spm and st filled by the caller)."""
        ci = self.ci
        controller_pid(self.pids, self.c, self.pc, ci, self.pf, self.sp, self.spm, self.st, gx, gy, gz, step)
        if ci[BAD_YAW]:
            ci[BAD_YAW] = 0
            raise ValueError("yaw angle too large to wrap (the firmware would hang)")

    def unpack_control(self, control) -> None:  # noqa: ANN001 - a Control
        ci = self.ci
        control.roll, control.pitch = int(ci[CONTROL_ROLL]), int(ci[CONTROL_PITCH])
        control.yaw = int(ci[CONTROL_YAW])
        control.thrust = self.c[CONTROL_THRUST]

    attitude_desired = property(lambda self: _desired(self.c, AD_ROLL))
    rate_desired = property(lambda self: _desired(self.c, RD_ROLL))
    actuator_thrust = property(lambda self: self.c[ACTUATOR_THRUST])
    cmd_thrust_log = property(lambda self: self.c[CMD_THRUST_LOG])
    zero = property(lambda self: self.c[ZERO])
