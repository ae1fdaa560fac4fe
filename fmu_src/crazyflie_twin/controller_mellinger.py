"""controller_mellinger.c of both releases in kernel form: `controllerMellinger` as one function over arrays.

The C struct `controllerMellinger_t` holds both the gains and the controller's memory; here the memory is a
float32 state array (`make_state`, indices `S_*`) and the gains a float32 gains array (`default_gains`,
indices `G_*`, firmware parameter names in `PARAMETERS`), so a batch can hold one row of each per lane.
The kernel runs as plain Python and compiles with numba unchanged (docs/FIRMWARE.md §19 has the arithmetic
rules and the releases' differences).

What the releases' files do, in order, on an attitude tick (`stabilizerStep % 2 == 0`, 500 Hz; on other ticks
only `controlMode` is written and control_t keeps its values):
position and velocity errors; the position integrators (z, then x, then y) with their clamps; the desired
yaw (modeVelocity: state yaw + rate * dt; modeAbs: the setpoint yaw; else the setpoint quaternion's yaw);
the body z axis from the state quaternion; then
- 2023.11: the desired force (modeAbs x: mass * acceleration feed-forward + PID; else from the setpoint
  roll/pitch, z from the z PID or 1), rotated by the current yaw when x is not modeAbs; its projection on the
  body z axis; the desired axes from it and the desired yaw;
- 2026.08: three branches: modeAbs x as 2023.11; manual (roll and pitch modeAbs, z modeDisable) the axes of
  the setpoint's roll/pitch/yaw quaternion and no force; otherwise hover on the z PID with the state's yaw;
the attitude error (the file's closed-form expression of the rotation error), the rate error and its
derivative against `prev_omega_*` (which start at 0, so the first tick sees a kick), the attitude
integrators, the moments, the thrust (`setpoint.thrust` if z is modeDisable, else massThrust * force), the
logged members, and: thrust > 0 gives roll/pitch/yaw = int16(clamp(M, +-32000)) (yaw = -M.z), otherwise 0
and a reset of all six integrators.
"""

from __future__ import annotations

import numpy as np

from .controller_arrays import (
    CONTROL_MODE_LEGACY,
    CTRL_MODE,
    CTRL_PITCH,
    CTRL_ROLL,
    CTRL_THRUST,
    CTRL_YAW,
    MODE_ABS,
    MODE_DISABLE,
    MODE_PITCH,
    MODE_QUAT,
    MODE_ROLL,
    MODE_VELOCITY,
    MODE_X,
    MODE_YAW,
    MODE_Z,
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
    ST_QW,
    ST_QX,
    ST_QY,
    ST_QZ,
    ST_VX,
    ST_VY,
    ST_VZ,
    ST_X,
    ST_Y,
    ST_YAW,
    ST_Z,
)
from .float_kernels import clamp, degrees, f32_to_int16, radians
from .libm import cosf, sinf
from .math3d_kernels import quat2rotmat, quat2yaw, rpy2quat, vcross, vdot, vnormalize

f32 = np.float32
ZERO = f32(0.0)
ONE = f32(1.0)
TWO = f32(2.0)
MINUS_ONE = f32(-1.0)
DT = ONE / f32(500.0)  # (float)(1.0f / ATTITUDE_RATE)
GRAVITY_MAGNITUDE = f32(9.81)
CMD_LIMIT = f32(32000.0)  # clamp(M, -32000, 32000): the ints converted to float
ATTITUDE_DIVIDER = 2  # RATE_DO_EXECUTE(ATTITUDE_RATE = 500 Hz) in the 1 kHz loop

# release variants (the argument `release` of controller_mellinger)
V2023_11 = 0
V2026_08 = 1
VARIANTS = {"2023.11": V2023_11, "2026.08": V2026_08}
CF_MASS = {"2023.11": f32(0.027), "2026.08": f32(0.029)}  # physicalConstants.h / platform_defaults_cf2.h

# -- gains: controllerMellinger_t's parameters ---------------------------------------------------------------
G_MASS, G_MASS_THRUST = 0, 1
G_KP_XY, G_KD_XY, G_KI_XY, G_I_RANGE_XY = 2, 3, 4, 5
G_KP_Z, G_KD_Z, G_KI_Z, G_I_RANGE_Z = 6, 7, 8, 9
G_KR_XY, G_KW_XY, G_KI_M_XY, G_I_RANGE_M_XY = 10, 11, 12, 13
G_KR_Z, G_KW_Z, G_KI_M_Z, G_I_RANGE_M_Z = 14, 15, 16, 17
G_KD_OMEGA_RP = 18
GAIN_FIELDS = 19

# firmware parameter name -> gains index (PARAM_GROUP ctrlMel, the same 19 in both releases)
PARAMETERS = {
    "ctrlMel.kp_xy": G_KP_XY,
    "ctrlMel.kd_xy": G_KD_XY,
    "ctrlMel.ki_xy": G_KI_XY,
    "ctrlMel.i_range_xy": G_I_RANGE_XY,
    "ctrlMel.kp_z": G_KP_Z,
    "ctrlMel.kd_z": G_KD_Z,
    "ctrlMel.ki_z": G_KI_Z,
    "ctrlMel.i_range_z": G_I_RANGE_Z,
    "ctrlMel.mass": G_MASS,
    "ctrlMel.massThrust": G_MASS_THRUST,
    "ctrlMel.kR_xy": G_KR_XY,
    "ctrlMel.kR_z": G_KR_Z,
    "ctrlMel.kw_xy": G_KW_XY,
    "ctrlMel.kw_z": G_KW_Z,
    "ctrlMel.ki_m_xy": G_KI_M_XY,
    "ctrlMel.ki_m_z": G_KI_M_Z,
    "ctrlMel.kd_omega_rp": G_KD_OMEGA_RP,
    "ctrlMel.i_range_m_xy": G_I_RANGE_M_XY,
    "ctrlMel.i_range_m_z": G_I_RANGE_M_Z,
}

# the initialiser of g_self (double literals converted to float); mass is the release's CF_MASS
DEFAULTS = {
    G_MASS_THRUST: 132000.0,
    G_KP_XY: 0.4,
    G_KD_XY: 0.2,
    G_KI_XY: 0.05,
    G_I_RANGE_XY: 2.0,
    G_KP_Z: 1.25,
    G_KD_Z: 0.4,
    G_KI_Z: 0.05,
    G_I_RANGE_Z: 0.4,
    G_KR_XY: 70000.0,
    G_KW_XY: 20000.0,
    G_KI_M_XY: 0.0,
    G_I_RANGE_M_XY: 1.0,
    G_KR_Z: 60000.0,
    G_KW_Z: 12000.0,
    G_KI_M_Z: 500.0,
    G_I_RANGE_M_Z: 1500.0,
    G_KD_OMEGA_RP: 200.0,
}

# -- state: the rest of controllerMellinger_t ----------------------------------------------------------------
S_I_ERROR_X, S_I_ERROR_Y, S_I_ERROR_Z = 0, 1, 2
S_PREV_OMEGA_ROLL, S_PREV_OMEGA_PITCH = 3, 4
S_PREV_SETPOINT_OMEGA_ROLL, S_PREV_SETPOINT_OMEGA_PITCH = 5, 6
S_I_ERROR_M_X, S_I_ERROR_M_Y, S_I_ERROR_M_Z = 7, 8, 9
S_Z_AXIS_DESIRED_X, S_Z_AXIS_DESIRED_Y, S_Z_AXIS_DESIRED_Z = 10, 11, 12
S_CMD_THRUST, S_CMD_ROLL, S_CMD_PITCH, S_CMD_YAW = 13, 14, 15, 16
S_R_ROLL, S_R_PITCH, S_R_YAW, S_ACCELZ = 17, 18, 19, 20
STATE_FIELDS = 21

# member name (as the firmware vectors and the C struct call it) -> state index
STATE_MEMBERS = {
    "i_error_x": S_I_ERROR_X,
    "i_error_y": S_I_ERROR_Y,
    "i_error_z": S_I_ERROR_Z,
    "i_error_m_x": S_I_ERROR_M_X,
    "i_error_m_y": S_I_ERROR_M_Y,
    "i_error_m_z": S_I_ERROR_M_Z,
    "prev_omega_roll": S_PREV_OMEGA_ROLL,
    "prev_omega_pitch": S_PREV_OMEGA_PITCH,
    "prev_setpoint_omega_roll": S_PREV_SETPOINT_OMEGA_ROLL,
    "prev_setpoint_omega_pitch": S_PREV_SETPOINT_OMEGA_PITCH,
    "z_axis_desired_x": S_Z_AXIS_DESIRED_X,
    "z_axis_desired_y": S_Z_AXIS_DESIRED_Y,
    "z_axis_desired_z": S_Z_AXIS_DESIRED_Z,
    "cmd_thrust": S_CMD_THRUST,
    "cmd_roll": S_CMD_ROLL,
    "cmd_pitch": S_CMD_PITCH,
    "cmd_yaw": S_CMD_YAW,
    "r_roll": S_R_ROLL,
    "r_pitch": S_R_PITCH,
    "r_yaw": S_R_YAW,
    "accelz": S_ACCELZ,
}


def variant(release: str) -> int:
    """The kernel's `release` argument for a firmware release name."""
    if release not in VARIANTS:
        raise ValueError(f"no Mellinger controller for release {release!r}; known: {', '.join(VARIANTS)}")
    return VARIANTS[release]


def default_gains(release: str) -> np.ndarray:
    """The release's ctrlMel defaults as a float32 gains array (mass = that release's CF_MASS)."""
    variant(release)
    g = np.zeros(GAIN_FIELDS, dtype=np.float32)
    g[G_MASS] = CF_MASS[release]
    for i, value in DEFAULTS.items():
        g[i] = f32(value)
    return g


def make_state() -> np.ndarray:
    """The memory of a fresh controllerMellinger_t: all zero (the static g_self starts zeroed; init resets
    only the integrators)."""
    return np.zeros(STATE_FIELDS, dtype=np.float32)


def mellinger_reset(s):  # noqa: ANN001, ANN201 - a kernel
    """controllerMellingerReset: the six integrators to 0 (also all that controllerMellingerInit changes)."""
    s[S_I_ERROR_X] = ZERO
    s[S_I_ERROR_Y] = ZERO
    s[S_I_ERROR_Z] = ZERO
    s[S_I_ERROR_M_X] = ZERO
    s[S_I_ERROR_M_Y] = ZERO
    s[S_I_ERROR_M_Z] = ZERO


def desired_axes(zd, yaw_deg):  # noqa: ANN001, ANN201 - a kernel
    """[yB_des] = normalize(zB_des x xC_des), [xB_des] = yB_des x zB_des, xC_des = (cos yaw, sin yaw, 0)."""
    yaw = radians(yaw_deg)
    xc = (f32(cosf(yaw)), f32(sinf(yaw)), ZERO)
    yd = vnormalize(vcross(zd, xc))
    xd = vcross(yd, zd)
    return xd, yd


def attitude_error(q, xd, yd, zd):  # noqa: ANN001, ANN201 - a kernel
    """eR, the file's "fast version (generated using Mathematica)" of the rotation error, with the
    Crazyflie sign flip of eR.y applied. The expressions keep the C file's grouping term for term."""
    x, y, z, w = q
    erx = (
        (MINUS_ONE + TWO * (x * x) + TWO * (y * y)) * yd[2]
        + zd[1]
        - TWO
        * (x * yd[0] * z + y * yd[1] * z - x * y * zd[0] + (x * x) * zd[1] + (z * z) * zd[1] - y * z * zd[2])
        + TWO * w * (-(y * yd[0]) - z * zd[0] + x * (yd[1] + zd[2]))
    )
    ery = (
        xd[2]
        - zd[0]
        - TWO
        * (
            (x * x) * xd[2]
            + y * (xd[2] * y - xd[1] * z)
            - ((y * y) + (z * z)) * zd[0]
            + x * (-(xd[0] * z) + y * zd[1] + z * zd[2])
            + w * (x * xd[1] + z * zd[1] - y * (xd[0] + zd[2]))
        )
    )
    erz = (
        yd[0]
        - TWO * (y * (x * xd[0] + y * yd[0] - x * yd[1]) + w * (x * xd[2] + y * yd[2]))
        + TWO * (-(xd[2] * y) + w * (xd[0] + yd[1]) + x * yd[2]) * z
        - TWO * yd[0] * (z * z)
        + xd[1] * (MINUS_ONE + TWO * (x * x) + TWO * (z * z))
    )
    return erx, -ery, erz


def controller_mellinger(release, s, g, control, sp, modes, st, sens, step):  # noqa: ANN001, ANN201, C901, PLR0912, PLR0913, PLR0915
    """controllerMellinger(self, control, setpoint, sensors, state, stabilizerStep) of the release variant
    (V2023_11 or V2026_08). s: the state array (updated in place), g: the gains, control: control_t
    (written on attitude ticks; controlMode on every call). Returns True when the tick computed."""
    control[CTRL_MODE] = CONTROL_MODE_LEGACY
    if step % ATTITUDE_DIVIDER != 0:
        return False

    rex = sp[SP_X] - st[ST_X]
    rey = sp[SP_Y] - st[ST_Y]
    rez = sp[SP_Z] - st[ST_Z]
    vex = sp[SP_VX] - st[ST_VX]
    vey = sp[SP_VY] - st[ST_VY]
    vez = sp[SP_VZ] - st[ST_VZ]

    # integral of the position error: z first, then x, y (the file's order; each clamped to its range)
    s[S_I_ERROR_Z] = clamp(s[S_I_ERROR_Z] + rez * DT, -g[G_I_RANGE_Z], g[G_I_RANGE_Z])
    s[S_I_ERROR_X] = clamp(s[S_I_ERROR_X] + rex * DT, -g[G_I_RANGE_XY], g[G_I_RANGE_XY])
    s[S_I_ERROR_Y] = clamp(s[S_I_ERROR_Y] + rey * DT, -g[G_I_RANGE_XY], g[G_I_RANGE_XY])

    mass = g[G_MASS]
    mode_x_abs = modes[MODE_X] == MODE_ABS
    # the z PID sum shared by several branches (without the feed-forward)
    kp_z, kd_z, ki_z = g[G_KP_Z], g[G_KD_Z], g[G_KI_Z]

    # desired yaw (deg)
    desired_yaw = ZERO
    if modes[MODE_YAW] == MODE_VELOCITY:
        desired_yaw = st[ST_YAW] + sp[SP_RATE_YAW] * DT
    elif modes[MODE_YAW] == MODE_ABS:
        desired_yaw = sp[SP_YAW]
    elif modes[MODE_QUAT] == MODE_ABS:
        desired_yaw = degrees(quat2yaw((sp[SP_QX], sp[SP_QY], sp[SP_QZ], sp[SP_QW])))

    q = (st[ST_QX], st[ST_QY], st[ST_QZ], st[ST_QW])
    r = quat2rotmat(q)
    z_axis = (r[2], r[5], r[8])

    current_thrust = ZERO
    if release == V2023_11:
        if mode_x_abs:
            tx = mass * sp[SP_AX] + g[G_KP_XY] * rex + g[G_KD_XY] * vex + g[G_KI_XY] * s[S_I_ERROR_X]
            ty = mass * sp[SP_AY] + g[G_KP_XY] * rey + g[G_KD_XY] * vey + g[G_KI_XY] * s[S_I_ERROR_Y]
            tz = mass * (sp[SP_AZ] + GRAVITY_MAGNITUDE) + kp_z * rez + kd_z * vez + ki_z * s[S_I_ERROR_Z]
        else:
            tx = -f32(sinf(radians(sp[SP_PITCH])))
            ty = -f32(sinf(radians(sp[SP_ROLL])))
            if modes[MODE_Z] == MODE_ABS:
                tz = mass * GRAVITY_MAGNITUDE + kp_z * rez + kd_z * vez + ki_z * s[S_I_ERROR_Z]
            else:
                tz = ONE
            # yaw correction: rotate the force by the current yaw (x axis of R projected on the floor)
            x_yaw = vnormalize((r[0], r[3], ZERO))
            y_yaw = vcross((ZERO, ZERO, ONE), x_yaw)
            # mvmul(mcolumns(x_yaw, y_yaw, (0, 0, 1)), target)
            t = (tx, ty, tz)
            tx = x_yaw[0] * t[0] + y_yaw[0] * t[1] + ZERO * t[2]
            ty = x_yaw[1] * t[0] + y_yaw[1] * t[1] + ZERO * t[2]
            tz = x_yaw[2] * t[0] + y_yaw[2] * t[1] + ONE * t[2]
        target = (tx, ty, tz)
        current_thrust = vdot(target, z_axis)
        zd = vnormalize(target)
        xd, yd = desired_axes(zd, desired_yaw)
    elif mode_x_abs:
        tx = mass * sp[SP_AX] + g[G_KP_XY] * rex + g[G_KD_XY] * vex + g[G_KI_XY] * s[S_I_ERROR_X]
        ty = mass * sp[SP_AY] + g[G_KP_XY] * rey + g[G_KD_XY] * vey + g[G_KI_XY] * s[S_I_ERROR_Y]
        tz = mass * (sp[SP_AZ] + GRAVITY_MAGNITUDE) + kp_z * rez + kd_z * vez + ki_z * s[S_I_ERROR_Z]
        target = (tx, ty, tz)
        current_thrust = vdot(target, z_axis)
        zd = vnormalize(target)
        xd, yd = desired_axes(zd, desired_yaw)
    elif modes[MODE_PITCH] == MODE_ABS and modes[MODE_ROLL] == MODE_ABS and modes[MODE_Z] == MODE_DISABLE:
        # manual flight: the axes of the commanded roll/pitch/yaw; no force (the thrust is the setpoint's)
        qc = rpy2quat(radians(sp[SP_ROLL]), -radians(sp[SP_PITCH]), radians(desired_yaw))
        rc = quat2rotmat(qc)
        xd = (rc[0], rc[3], rc[6])
        yd = (rc[1], rc[4], rc[7])
        zd = (rc[2], rc[5], rc[8])
    else:
        # any other mode combination: hover on the z setpoint, keeping the state's yaw
        target = (ZERO, ZERO, mass * GRAVITY_MAGNITUDE + kp_z * rez + kd_z * vez + ki_z * s[S_I_ERROR_Z])
        zd = vnormalize(target)
        xd, yd = desired_axes(zd, st[ST_YAW])
        current_thrust = vdot(target, z_axis)
    s[S_Z_AXIS_DESIRED_X] = zd[0]
    s[S_Z_AXIS_DESIRED_Y] = zd[1]
    s[S_Z_AXIS_DESIRED_Z] = zd[2]

    erx, ery, erz = attitude_error(q, xd, yd, zd)

    # rate error (gyro pitch sign flipped to the file's convention) and its derivative
    rate_roll = radians(sens[SE_GYRO_X])
    rate_pitch = -radians(sens[SE_GYRO_Y])
    rate_yaw = radians(sens[SE_GYRO_Z])
    sp_roll = radians(sp[SP_RATE_ROLL])
    sp_pitch = radians(sp[SP_RATE_PITCH])
    ewx = sp_roll - rate_roll
    ewy = -sp_pitch - rate_pitch
    ewz = radians(sp[SP_RATE_YAW]) - rate_yaw
    err_d_roll = ZERO
    err_d_pitch = ZERO
    prev_roll = s[S_PREV_OMEGA_ROLL]
    if prev_roll == prev_roll:  # "d part initialized": false only for NaN
        err_d_roll = ((sp_roll - s[S_PREV_SETPOINT_OMEGA_ROLL]) - (rate_roll - prev_roll)) / DT
        err_d_pitch = (
            -(sp_pitch - s[S_PREV_SETPOINT_OMEGA_PITCH]) - (rate_pitch - s[S_PREV_OMEGA_PITCH])
        ) / DT
    s[S_PREV_OMEGA_ROLL] = rate_roll
    s[S_PREV_OMEGA_PITCH] = rate_pitch
    s[S_PREV_SETPOINT_OMEGA_ROLL] = sp_roll
    s[S_PREV_SETPOINT_OMEGA_PITCH] = sp_pitch

    # integral of the attitude error, each clamped to its range
    s[S_I_ERROR_M_X] = clamp(s[S_I_ERROR_M_X] + (-erx) * DT, -g[G_I_RANGE_M_XY], g[G_I_RANGE_M_XY])
    s[S_I_ERROR_M_Y] = clamp(s[S_I_ERROR_M_Y] + (-ery) * DT, -g[G_I_RANGE_M_XY], g[G_I_RANGE_M_XY])
    s[S_I_ERROR_M_Z] = clamp(s[S_I_ERROR_M_Z] + (-erz) * DT, -g[G_I_RANGE_M_Z], g[G_I_RANGE_M_Z])

    mx = (
        -g[G_KR_XY] * erx + g[G_KW_XY] * ewx + g[G_KI_M_XY] * s[S_I_ERROR_M_X] + g[G_KD_OMEGA_RP] * err_d_roll
    )
    my = (
        -g[G_KR_XY] * ery
        + g[G_KW_XY] * ewy
        + g[G_KI_M_XY] * s[S_I_ERROR_M_Y]
        + g[G_KD_OMEGA_RP] * err_d_pitch
    )
    mz = -g[G_KR_Z] * erz + g[G_KW_Z] * ewz + g[G_KI_M_Z] * s[S_I_ERROR_M_Z]

    if modes[MODE_Z] == MODE_DISABLE:
        thrust = sp[SP_THRUST]
    else:
        thrust = g[G_MASS_THRUST] * current_thrust
    control[CTRL_THRUST] = thrust

    s[S_CMD_THRUST] = thrust
    s[S_R_ROLL] = radians(sens[SE_GYRO_X])
    s[S_R_PITCH] = -radians(sens[SE_GYRO_Y])
    s[S_R_YAW] = radians(sens[SE_GYRO_Z])
    s[S_ACCELZ] = sens[SE_ACC_Z]

    if thrust > ZERO:
        roll = f32_to_int16(clamp(mx, -CMD_LIMIT, CMD_LIMIT))
        pitch = f32_to_int16(clamp(my, -CMD_LIMIT, CMD_LIMIT))
        yaw = f32_to_int16(clamp(-mz, -CMD_LIMIT, CMD_LIMIT))
    else:
        roll = 0
        pitch = 0
        yaw = 0
    control[CTRL_ROLL] = roll
    control[CTRL_PITCH] = pitch
    control[CTRL_YAW] = yaw
    s[S_CMD_ROLL] = roll
    s[S_CMD_PITCH] = pitch
    s[S_CMD_YAW] = yaw
    if not thrust > ZERO:
        mellinger_reset(s)
    return True
