"""setpoint_t, state_t, sensorData_t and control_t as flat arrays: the inputs and output of the kernel-form
controllers (controller_mellinger.py, controller_brescianini.py), with their field indices.

Only the fields those controllers read or write are kept. Units are the firmware's (docs/FIRMWARE.md §2):
positions m, velocities m/s, accelerations m/s², attitude deg (state: legacy pitch sign), rates deg/s, gyro
deg/s, acc g. The modes are `stab_mode_t` (stabilizer_types.MODE_*). control_t is a union in C (the legacy
int16 roll/pitch/yaw and float thrust share bytes with thrustSi and the torques); here each member has its
own slot, which differs from the firmware only when one tick's controller reads another's leftovers.
"""

from __future__ import annotations

import numpy as np

from .stabilizer_types import MODE_ABS, MODE_DISABLE, MODE_VELOCITY

__all__ = ["MODE_ABS", "MODE_DISABLE", "MODE_VELOCITY"]

f32 = np.float32

# setpoint_t: position, velocity, acceleration, attitude (deg), attitudeRate (deg/s), quaternion, thrust
SP_X, SP_Y, SP_Z, SP_VX, SP_VY, SP_VZ, SP_AX, SP_AY, SP_AZ = range(9)
SP_ROLL, SP_PITCH, SP_YAW = 9, 10, 11
SP_RATE_ROLL, SP_RATE_PITCH, SP_RATE_YAW = 12, 13, 14
SP_QX, SP_QY, SP_QZ, SP_QW = 15, 16, 17, 18
SP_THRUST = 19
SETPOINT_FIELDS = 20

# setpoint.mode, in the struct's order
MODE_X, MODE_Y, MODE_Z, MODE_ROLL, MODE_PITCH, MODE_YAW, MODE_QUAT = range(7)
MODE_FIELDS = 7

# state_t: position, velocity, attitudeQuaternion (x, y, z, w), attitude (deg, legacy pitch sign)
ST_X, ST_Y, ST_Z, ST_VX, ST_VY, ST_VZ = range(6)
ST_QX, ST_QY, ST_QZ, ST_QW = 6, 7, 8, 9
ST_ROLL, ST_PITCH, ST_YAW = 10, 11, 12
STATE_FIELDS = 13

# sensorData_t: gyro (deg/s), acc (g)
SE_GYRO_X, SE_GYRO_Y, SE_GYRO_Z, SE_ACC_X, SE_ACC_Y, SE_ACC_Z = range(6)
SENSOR_FIELDS = 6

# control_t: controlMode, the legacy members (int16 values held exactly), the force/torque members
CTRL_MODE, CTRL_ROLL, CTRL_PITCH, CTRL_YAW, CTRL_THRUST = range(5)
CTRL_THRUST_SI, CTRL_TORQUE_X, CTRL_TORQUE_Y, CTRL_TORQUE_Z = 5, 6, 7, 8
CONTROL_FIELDS = 9
CONTROL_MODE_LEGACY = f32(0)  # control_mode_t controlModeLegacy
CONTROL_MODE_FORCE_TORQUE = f32(1)  # controlModeForceTorque


def make_setpoint() -> np.ndarray:
    """A zero setpoint_t (float32). Its quaternion is (0, 0, 0, 0), as a zeroed C struct."""
    return np.zeros(SETPOINT_FIELDS, dtype=np.float32)


def make_modes(
    x: int = MODE_DISABLE,
    y: int = MODE_DISABLE,
    z: int = MODE_DISABLE,
    roll: int = MODE_DISABLE,
    pitch: int = MODE_DISABLE,
    yaw: int = MODE_DISABLE,
    quat: int = MODE_DISABLE,
) -> np.ndarray:
    """setpoint.mode as an int32 array in the struct's order."""
    return np.array([x, y, z, roll, pitch, yaw, quat], dtype=np.int32)


def make_state() -> np.ndarray:
    return np.zeros(STATE_FIELDS, dtype=np.float32)


def make_sensors() -> np.ndarray:
    return np.zeros(SENSOR_FIELDS, dtype=np.float32)


def make_control() -> np.ndarray:
    """control_t, zero as the static in stabilizer.c starts."""
    return np.zeros(CONTROL_FIELDS, dtype=np.float32)
