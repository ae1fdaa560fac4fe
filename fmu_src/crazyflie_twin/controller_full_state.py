"""The Mellinger and Brescianini controllers as the stabilizer runs them: their arrays (controller_arrays'
setpoint_t, state_t, sensorData_t and control_t, each controller's memory and gains, the force/torque
mixer's constants) for one aircraft, filled from the stabilizer's inputs, and the controller selection
(controller.c's controllerInit).

The state's attitude quaternion: the twin's input is the attitude as roll, pitch, yaw, so the quaternion the
controllers read is the firmware's `rpy2quat(radians(roll), -radians(pitch), radians(yaw))` of the state's
float32 angles (degrees, legacy pitch sign, hence the minus), computed as `state_quaternion` does
(docs/FIRMWARE.md §19.7). The accelerometer (g) reaches only Mellinger's logged `accelz`.
"""

from __future__ import annotations

import numpy as np

from . import controller_brescianini as bres
from . import controller_mellinger as mel
from .controller_arrays import (
    CTRL_MODE,
    CTRL_PITCH,
    CTRL_ROLL,
    CTRL_THRUST,
    CTRL_YAW,
    MODE_FIELDS,
    SE_ACC_X,
    SE_ACC_Y,
    SE_ACC_Z,
    SE_GYRO_X,
    SE_GYRO_Y,
    SE_GYRO_Z,
    SP_AX,
    SP_AY,
    SP_AZ,
    SP_PITCH,
    SP_QW,
    SP_QX,
    SP_QY,
    SP_QZ,
    SP_RATE_PITCH,
    SP_RATE_ROLL,
    SP_RATE_YAW,
    SP_ROLL,
    SP_THRUST,
    SP_VX,
    SP_VY,
    SP_VZ,
    SP_X,
    SP_Y,
    SP_YAW,
    SP_Z,
    ST_PITCH,
    ST_QW,
    ST_QX,
    ST_QY,
    ST_QZ,
    ST_ROLL,
    ST_VX,
    ST_VY,
    ST_VZ,
    ST_X,
    ST_Y,
    ST_YAW,
    ST_Z,
    make_control,
    make_modes,
    make_sensors,
    make_setpoint,
    make_state,
)  # fmt: skip
from .controller_types import number_of
from .float_kernels import radians
from .math3d_kernels import rpy2quat
from .platform_defaults import cf_mass
from .power_distribution_force_torque import force_torque_constants, power_distribution_force_torque

f32 = np.float32
PID = 1
MELLINGER = 2
BRESCIANINI = 4
FULL_STATE = (MELLINGER, BRESCIANINI)


def state_quaternion(st):  # noqa: ANN001, ANN201 - a kernel
    """state.attitudeQuaternion from state.attitude (deg, legacy pitch sign): rpy2quat of the radians."""
    q = rpy2quat(radians(st[ST_ROLL]), -radians(st[ST_PITCH]), radians(st[ST_YAW]))
    st[ST_QX] = q[0]
    st[ST_QY] = q[1]
    st[ST_QZ] = q[2]
    st[ST_QW] = q[3]


def resolve_controller(release: str, choice: int | str | None) -> int:
    """The controller number the firmware runs for a number or a name (None: auto, the PID). Releases without
    a controller table (seed-simulink) run the PID only."""
    if choice is None:
        return PID
    if release not in ("2023.11", "2026.08"):
        if str(choice).strip().lower() in ("0", "1", "pid", "auto", "autoselect", "none"):
            return PID
        raise ValueError(f"release {release!r} runs the PID controller only, not {choice!r}")
    return number_of(release, choice)


class FullStateControllers:
    """Mellinger's and Brescianini's arrays for one stabilizer, with the struct fields it fills."""

    __slots__ = (
        "variant", "mel_s", "mel_g", "bre_s", "bre_g", "control", "sp", "modes", "st", "sens", "ft_k",
        "ft_out",
    )  # fmt: skip

    def __init__(self, release: str, propellers: str, params: dict[str, float]) -> None:
        self.variant = mel.variant(release)
        self.mel_s = mel.make_state()
        self.mel_g = mel.default_gains(release)
        self.bre_s = bres.make_state()
        self.bre_g = bres.default_gains(release)
        self.bre_g[bres.G_CF_MASS] = f32(cf_mass(release, propellers))
        for name, value in params.items():
            self.set_gain(name, value)
        self.control = make_control()
        self.sp = make_setpoint()
        self.modes = make_modes().astype(np.int64)  # the FMU state format holds int64 arrays
        self.st = make_state()
        self.sens = make_sensors()
        self.ft_k = force_torque_constants(release, propellers)
        self.ft_out = np.zeros(4, dtype=np.int64)

    def set_gain(self, name: str, value: float) -> bool:
        """A ctrlMel / ctrlAtt parameter into its gains array; False for other names."""
        if name in mel.PARAMETERS:
            self.mel_g[mel.PARAMETERS[name]] = f32(value)
        elif name in bres.PARAMETERS:
            self.bre_g[bres.PARAMETERS[name]] = f32(value)
        else:
            return False
        return True

    def init(self, number: int) -> None:
        """initController for a full-state controller: Mellinger's init resets its integrators; Brescianini's
        changes none of the statics the twin holds."""
        if number == MELLINGER:
            mel.mellinger_reset(self.mel_s)

    def set_state(self, roll, pitch, yaw, x, y, z, vx, vy, vz) -> None:  # noqa: ANN001, PLR0913 - float32
        st = self.st
        st[ST_ROLL], st[ST_PITCH], st[ST_YAW] = roll, pitch, yaw
        st[ST_X], st[ST_Y], st[ST_Z], st[ST_VX], st[ST_VY], st[ST_VZ] = x, y, z, vx, vy, vz
        state_quaternion(st)

    def set_sensors(self, gx, gy, gz, acc: tuple[float, float, float]) -> None:  # noqa: ANN001 - float32
        se = self.sens
        se[SE_GYRO_X], se[SE_GYRO_Y], se[SE_GYRO_Z] = gx, gy, gz
        se[SE_ACC_X], se[SE_ACC_Y], se[SE_ACC_Z] = acc

    def set_position_setpoint(self, modes: tuple[int, ...], xs, ys, zs, yaws) -> None:  # noqa: ANN001
        """The FMU's setpoint: absolute position and yaw (or the null setpoint: modes off, fields 0)."""
        sp = self.sp
        sp[:] = 0
        sp[SP_X], sp[SP_Y], sp[SP_Z], sp[SP_YAW] = xs, ys, zs, yaws
        self.modes[:] = modes

    def pack_setpoint(self, setpoint) -> None:  # noqa: ANN001 - a commander_types.FullSetpoint
        """A commander setpoint_t into the controllers' setpoint array and modes."""
        sp = self.sp
        pos, vel, att, rate = setpoint.position, setpoint.velocity, setpoint.attitude, setpoint.attitude_rate
        acc, quat = setpoint.acceleration, setpoint.attitude_quaternion
        sp[SP_X], sp[SP_Y], sp[SP_Z] = pos.x, pos.y, pos.z
        sp[SP_VX], sp[SP_VY], sp[SP_VZ] = vel.x, vel.y, vel.z
        sp[SP_AX], sp[SP_AY], sp[SP_AZ] = acc.x, acc.y, acc.z
        sp[SP_ROLL], sp[SP_PITCH], sp[SP_YAW] = att.roll, att.pitch, att.yaw
        sp[SP_RATE_ROLL], sp[SP_RATE_PITCH], sp[SP_RATE_YAW] = rate.roll, rate.pitch, rate.yaw
        sp[SP_QX], sp[SP_QY], sp[SP_QZ], sp[SP_QW] = quat.x, quat.y, quat.z, quat.w
        sp[SP_THRUST] = setpoint.thrust
        self.modes[:MODE_FIELDS] = setpoint.mode

    def run(self, number: int, step: int) -> bool:
        """One controller call; True when control_t's legacy members were written (Mellinger's attitude
        ticks)."""
        if number == MELLINGER:
            return bool(
                mel.controller_mellinger(
                    self.variant, self.mel_s, self.mel_g, self.control, self.sp, self.modes, self.st,
                    self.sens, step,
                )
            )  # fmt: skip
        bres.controller_brescianini(
            self.variant, self.bre_s, self.bre_g, self.control, self.sp, self.modes, self.st, self.sens, step
        )
        return False

    def legacy(self) -> tuple[int, int, int, np.float32]:
        """control_t's legacy roll, pitch, yaw (int16) and thrust."""
        c = self.control
        return int(c[CTRL_ROLL]), int(c[CTRL_PITCH]), int(c[CTRL_YAW]), c[CTRL_THRUST]

    def force_torque(self, motor_thrust_uncapped: list) -> None:
        """powerDistributionForceTorque into the uncapped motor list."""
        out = self.ft_out
        power_distribution_force_torque(self.ft_k, self.control, out)
        for i in range(4):
            motor_thrust_uncapped[i] = int(out[i])

    control_mode = property(lambda self: int(self.control[CTRL_MODE]))
