"""The PID controller's top level (src/modules/src/controller/controller_pid.c): controllerPid and its resets.

Order per call, docs/FIRMWARE.md §3 and §16.7: (2026.08) reinitialise on a setpoint-mode change; on attitude
ticks the yaw setpoint; on position ticks the position/velocity controller; on attitude ticks the manual
overrides, the attitude PIDs, the rate PIDs and the int16 outputs (yaw negated); every tick control.thrust =
actuatorThrust and, if that is exactly 0, the zero-thrust reset.

Gates: RATE_DO_EXECUTE(rate, step) is step % (1000 / rate) == 0 with step starting at 1, so attitude runs on
even steps and position on multiples of 10. The seed-simulink profile has zero-offset sample phases instead
(step - 1, docs/SEED_MODEL.md §7.2) and no resets at all.
"""

from __future__ import annotations

from .attitude_pid_controller import ATTITUDE_RATE, AttitudePidController
from .pid import pid_reset
from .position_controller_pid import POSITION_RATE, PositionController
from .stabilizer_types import MODE_ABS, MODE_DISABLE, MODE_VELOCITY, MODES_NULL, Attitude

RATE_MAIN_LOOP = 1000
ATTITUDE_DIVIDER = RATE_MAIN_LOOP // ATTITUDE_RATE
POSITION_DIVIDER = RATE_MAIN_LOOP // POSITION_RATE


def rate_do_execute(rate_hz: int, step: int) -> bool:
    return step % (RATE_MAIN_LOOP // rate_hz) == 0


CAP_ANGLE_RANGE = 1.0e7  # deg; far beyond it float32 steps exceed 360 and the firmware's loop never ends


def cap_angle(angle, k180, k360):
    """Wrap into [-180, 180] by whole turns."""
    if angle > CAP_ANGLE_RANGE or angle < -CAP_ANGLE_RANGE:
        raise ValueError(f"yaw angle {float(angle)!r} deg is too large to wrap (the firmware would hang)")
    while angle > k180:
        angle = angle - k360
    while angle < -k180:
        angle = angle + k360
    return angle


class ControllerPid:
    __slots__ = (
        "attitude_desired",
        "rate_desired",
        "actuator_thrust",
        "previous_mode",
        "cmd_thrust_log",
        "attitude",
        "position",
        "resets",
        "mode_change_reset",
        "phase_offset",
        "velocity_mode_resets_attitude_pid",
        "zero",
        "dt_attitude",
        "k180",
        "k360",
    )

    def __init__(self, profile) -> None:
        num = profile.num
        self.zero = num(0.0)
        self.k180 = num(180.0)
        self.k360 = num(360.0)
        self.dt_attitude = num(1.0) / num(float(ATTITUDE_RATE))
        self.resets = profile.resets
        self.mode_change_reset = profile.mode_change_reset
        self.phase_offset = profile.phase_offset
        self.velocity_mode_resets_attitude_pid = profile.velocity_mode_resets_attitude_pid
        self.attitude_desired = Attitude(self.zero)
        self.rate_desired = Attitude(self.zero)
        self.actuator_thrust = self.zero
        self.previous_mode = MODES_NULL
        self.cmd_thrust_log = self.zero
        self.attitude = AttitudePidController(profile)
        self.position = PositionController(profile)

    def controller_pid_init(self, params: dict[str, float]) -> None:
        self.attitude.attitude_controller_init(self.dt_attitude, params)
        self.position.position_controller_init(params)

    def controller_pid_reinitialize(self, state) -> None:
        """controllerPidReinitialize (2026.08): prevMeasured-aware resets, filters, desired roll/pitch."""
        att = state.attitude
        pos = state.position
        self.position.position_controller_reset_all_pid(pos.x, pos.y, pos.z)
        self.position.position_controller_reset_all_filters()
        self.attitude.attitude_controller_reset_all_pid(att.roll, att.pitch, att.yaw)
        self.attitude_desired.roll = att.roll
        self.attitude_desired.pitch = att.pitch

    def _reset_2023(self) -> None:
        """attitudeControllerResetAllPID + positionControllerResetAllPID of 2023.11: everything to zero."""
        z = self.zero
        self.attitude.attitude_controller_reset_all_pid(z, z, z)
        self.position.position_controller_reset_all_pid(z, z, z)

    def controller_pid(self, control, setpoint, sensors, state, step: int) -> None:
        mode = setpoint.mode
        if self.mode_change_reset:
            if mode != self.previous_mode:
                self.controller_pid_reinitialize(state)
            self.previous_mode = mode

        phase_step = step - self.phase_offset
        attitude_tick = phase_step % ATTITUDE_DIVIDER == 0  # RATE_DO_EXECUTE(ATTITUDE_RATE, step)
        ad = self.attitude_desired

        if attitude_tick:
            if mode[5] == MODE_VELOCITY:
                ad.yaw = cap_angle(
                    ad.yaw + (setpoint.attitude_rate.yaw * self.dt_attitude), self.k180, self.k360
                )  # yawMaxDelta is 0 (off) by default and not modelled
            elif mode[5] == MODE_ABS:
                ad.yaw = setpoint.attitude.yaw
            ad.yaw = cap_angle(ad.yaw, self.k180, self.k360)

        if phase_step % POSITION_DIVIDER == 0:  # RATE_DO_EXECUTE(POSITION_RATE, step)
            self.actuator_thrust = self.position.position_controller(ad, setpoint, state)

        if attitude_tick:
            if mode[2] == MODE_DISABLE:
                self.actuator_thrust = setpoint.thrust
            if mode[0] == MODE_DISABLE or mode[1] == MODE_DISABLE:
                ad.roll = setpoint.attitude.roll
                ad.pitch = setpoint.attitude.pitch

            att = state.attitude
            rd = self.rate_desired
            ctl = self.attitude
            ctl.attitude_controller_correct_attitude_pid(att.roll, att.pitch, att.yaw, ad, rd)

            if mode[3] == MODE_VELOCITY:
                rd.roll = setpoint.attitude_rate.roll
                if self.velocity_mode_resets_attitude_pid:
                    pid_reset(ctl.pid_roll, self.zero)  # integ, error, prev and deriv to 0
            if mode[4] == MODE_VELOCITY:
                rd.pitch = setpoint.attitude_rate.pitch
                if self.velocity_mode_resets_attitude_pid:
                    pid_reset(ctl.pid_pitch, self.zero)

            gyro = sensors.gyro
            ctl.attitude_controller_correct_rate_pid(gyro.x, -gyro.y, gyro.z, rd)
            control.roll, control.pitch, yaw = ctl.attitude_controller_get_actuator_output()
            control.yaw = -yaw
            self.cmd_thrust_log = control.thrust  # the log lags: thrust before this pass updates it

        control.thrust = self.actuator_thrust

        if self.resets != "none" and control.thrust == self.zero:
            control.roll = control.pitch = control.yaw = 0
            self.cmd_thrust_log = self.zero
            if self.resets == "2026.08":
                self.controller_pid_reinitialize(state)
            else:
                self._reset_2023()
            ad.yaw = state.attitude.yaw
