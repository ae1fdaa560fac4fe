"""Position and velocity PIDs (src/modules/src/controller/position_controller_pid.c).

Gains and limits from docs/FIRMWARE.md §4 and the posCtlPid/velCtlPid parameters; arithmetic from §16.6.
Position and the xy velocities are rotated into the body-yaw frame with the *measured* yaw (one glibc sincosf,
here sinf and cosf, which give the same bits). The position PIDs run only in modeAbs; the velocity PIDs on
every position tick whatever the modes. No anti-windup beyond iLimit 5000 on the integral. The lpf2p(100, 20)
D-filters carry state but reach no output while kd = 0.

Kernel form (docs/ARCHITECTURE.md): the six PIDs are rows X .. VZ of the controller's PID array; the limits
and constants are one array of PC_FIELDS entries in the number type (new_constants, set_limits); the
functions without annotations are kernels.
"""

from __future__ import annotations

import math

import numpy as np

from .filter import lpf2p_clear
from .libm import cosf, from_bits, sinf
from .pid import OUTPUT_LIMIT, PID_LPF, constrain, pid_init, pid_reset, pid_update
from .stabilizer_types import (
    MODE_ABS,
    SP_MODE,
    SP_VELOCITY_BODY,
    SP_VX,
    SP_VY,
    SP_VZ,
    SP_X,
    SP_Y,
    SP_Z,
    ST_VX,
    ST_VY,
    ST_VZ,
    ST_X,
    ST_Y,
    ST_YAW,
    ST_Z,
)  # fmt: skip

POSITION_RATE = 100
PID_FILT_CUTOFF = 20.0
RP_LIMIT_OVERHEAD = 1.10
VEL_MAX_OVERHEAD = 1.10
THRUST_SCALE = 1000.0
UINT16_MAX = 65535

# rows of the controller's PID array (attitude_pid_controller.py has 0..5)
X, Y, Z, VX, VY, VZ = range(6, 12)
POSITION_PIDS = {"pid_x": X, "pid_y": Y, "pid_z": Z, "pid_vx": VX, "pid_vy": VY, "pid_vz": VZ}
(
    THRUST_BASE, THRUST_MIN, R_LIMIT, P_LIMIT, X_VEL_MAX, Y_VEL_MAX, Z_VEL_MAX,
    K_PI, K_180, K_RP_OVERHEAD, K_VEL_OVERHEAD, K_HALF, K_THRUST_SCALE, K_LIM_VZ, K_ZERO, K_UINT16_MAX,
) = range(16)  # fmt: skip
PC_FIELDS = 16


def new_constants(profile) -> np.ndarray:  # noqa: ANN001 - a Profile
    """The position controller's constants in the profile's number type (limits zero until set_limits)."""
    f32 = profile.num is np.float32
    num = profile.num
    pc = np.zeros(PC_FIELDS, dtype=np.float32 if f32 else np.float64)
    pc[K_PI] = from_bits(0x40490FDB) if f32 else math.pi
    pc[K_180] = 180.0
    pc[K_RP_OVERHEAD] = RP_LIMIT_OVERHEAD
    pc[K_VEL_OVERHEAD] = VEL_MAX_OVERHEAD
    pc[K_HALF] = 0.5
    pc[K_THRUST_SCALE] = THRUST_SCALE
    pc[K_LIM_VZ] = num(UINT16_MAX // 2) / num(THRUST_SCALE) if f32 else profile.vz_output_limit
    pc[K_UINT16_MAX] = UINT16_MAX
    return pc


def position_controller_init(
    pids: np.ndarray, pc: np.ndarray, params: dict[str, float], filters: bool
) -> None:
    num = np.float32 if pids.dtype == np.float32 else float
    dt = num(1.0) / num(float(POSITION_RATE))
    for row, group, axis in (
        (X, "posCtlPid", "x"), (Y, "posCtlPid", "y"), (Z, "posCtlPid", "z"),
        (VX, "velCtlPid", "vx"), (VY, "velCtlPid", "vy"), (VZ, "velCtlPid", "vz"),
    ):  # fmt: skip
        p = f"{group}.{axis}"
        kff = params[p + ("KFF" if group == "velCtlPid" else "Kff")]
        pid_init(
            pids[row], 0.0, params[p + "Kp"], params[p + "Ki"], params[p + "Kd"], kff, dt,
            float(POSITION_RATE), PID_FILT_CUTOFF, filters,
        )  # fmt: skip
    set_limits(pc, params)


def set_limits(pc: np.ndarray, params: dict[str, float]) -> None:
    pc[THRUST_BASE] = int(params["posCtlPid.thrustBase"])
    pc[THRUST_MIN] = int(params["posCtlPid.thrustMin"])
    pc[R_LIMIT] = params["posCtlPid.rLimit"]
    pc[P_LIMIT] = params["posCtlPid.pLimit"]
    pc[X_VEL_MAX] = params["posCtlPid.xVelMax"]
    pc[Y_VEL_MAX] = params["posCtlPid.yVelMax"]
    pc[Z_VEL_MAX] = params["posCtlPid.zVelMax"]


def yaw_sin_cos(pc, yaw_deg, glibc):  # noqa: ANN001, ANN201 - a kernel
    psi = (yaw_deg * pc[K_PI]) / pc[K_180]
    if glibc:
        return np.float32(sinf(psi)), np.float32(cosf(psi))
    return math.sin(psi), math.cos(psi)


def position_controller(pids, pc, sp, spm, st, glibc):  # noqa: ANN001, ANN201 - a kernel
    """positionController then velocityController: (desired roll, desired pitch (deg), thrust (counts)).

    sp, spm: the setpoint's values and modes; st: the state (stabilizer_types.py layouts)."""
    vel_overhead = pc[K_VEL_OVERHEAD]
    pids[X][OUTPUT_LIMIT] = pc[X_VEL_MAX] * vel_overhead
    pids[Y][OUTPUT_LIMIT] = pc[Y_VEL_MAX] * vel_overhead
    z_vel_max = pc[Z_VEL_MAX]
    z_max = z_vel_max if z_vel_max > pc[K_HALF] else pc[K_HALF]  # fmaxf(zVelMax, 0.5f)
    pids[Z][OUTPUT_LIMIT] = z_max * vel_overhead

    s, c = yaw_sin_cos(pc, st[ST_YAW], glibc)
    sp_x, sp_y = sp[SP_X], sp[SP_Y]
    x, y = st[ST_X], st[ST_Y]
    setp_body_x = (sp_x * c) + (sp_y * s)
    setp_body_y = (sp_y * c) - (sp_x * s)
    state_body_x = (x * c) + (y * s)
    state_body_y = (y * c) - (x * s)

    sp_vx, sp_vy = sp[SP_VX], sp[SP_VY]
    vsx, vsy, vsz = sp_vx, sp_vy, sp[SP_VZ]
    velocity_body = spm[SP_VELOCITY_BODY] != 0
    if spm[SP_MODE + 0] == MODE_ABS:
        vsx = pid_update(pids[X], setp_body_x, state_body_x, False, True)
    elif not velocity_body:
        vsx = (sp_vx * c) + (sp_vy * s)
    if spm[SP_MODE + 1] == MODE_ABS:
        vsy = pid_update(pids[Y], setp_body_y, state_body_y, False, True)
    elif not velocity_body:
        vsy = (sp_vy * c) - (sp_vx * s)
    if spm[SP_MODE + 2] == MODE_ABS:
        vsz = pid_update(pids[Z], sp[SP_Z], st[ST_Z], False, True)
    return velocity_controller(pids, pc, vsx, vsy, vsz, st, glibc)


def velocity_controller(pids, pc, vsx, vsy, vsz, st, glibc):  # noqa: ANN001, ANN201 - a kernel
    rp_overhead = pc[K_RP_OVERHEAD]
    r_limit, p_limit = pc[R_LIMIT], pc[P_LIMIT]
    pids[VX][OUTPUT_LIMIT] = p_limit * rp_overhead
    pids[VY][OUTPUT_LIMIT] = r_limit * rp_overhead
    pids[VZ][OUTPUT_LIMIT] = pc[K_LIM_VZ]

    s, c = yaw_sin_cos(pc, st[ST_YAW], glibc)
    vx, vy = st[ST_VX], st[ST_VY]
    state_body_vx = (vx * c) + (vy * s)
    state_body_vy = (vy * c) - (vx * s)

    pitch = -pid_update(pids[VX], vsx, state_body_vx, False, True)
    roll = -pid_update(pids[VY], vsy, state_body_vy, False, True)
    roll = constrain(roll, -r_limit, r_limit)
    pitch = constrain(pitch, -p_limit, p_limit)

    thrust_raw = pid_update(pids[VZ], vsz, st[ST_VZ], False, True)
    thrust = (thrust_raw * pc[K_THRUST_SCALE]) + pc[THRUST_BASE]
    if thrust < pc[THRUST_MIN]:
        thrust = pc[THRUST_MIN]
    return roll, pitch, constrain(thrust, pc[K_ZERO], pc[K_UINT16_MAX])


def position_controller_reset_all_pid(pids, x, y, z, zero):  # noqa: ANN001, ANN201 - a kernel
    """2026.08 passes the state position (velocity PIDs get 0); 2023.11 callers pass zeros."""
    pid_reset(pids[X], x)
    pid_reset(pids[Y], y)
    pid_reset(pids[Z], z)
    pid_reset(pids[VX], zero)
    pid_reset(pids[VY], zero)
    pid_reset(pids[VZ], zero)


def position_controller_reset_all_filters(pids, filters):  # noqa: ANN001, ANN201 - a kernel
    if filters:
        for row in range(X, VZ + 1):
            lpf2p_clear(pids[row], PID_LPF)
