"""Position and velocity PIDs (src/modules/src/controller/position_controller_pid.c).

Gains and limits from docs/FIRMWARE.md §4 and the posCtlPid/velCtlPid parameters; arithmetic from §16.6.
Position and the xy velocities are rotated into the body-yaw frame with the *measured* yaw (one glibc sincosf,
here sinf and cosf, which give the same bits). The position PIDs run only in modeAbs; the velocity PIDs on
every position tick whatever the modes. No anti-windup beyond iLimit 5000 on the integral. The lpf2p(100, 20)
D-filters carry state but reach no output while kd = 0.
"""

from __future__ import annotations

import math

import numpy as np

from .filter import lpf2p_clear
from .libm import cosf, from_bits, sinf
from .pid import OUTPUT_LIMIT, PID_LPF, constrain, new_pid, pid_init, pid_reset, pid_update
from .stabilizer_types import MODE_ABS

POSITION_RATE = 100
PID_FILT_CUTOFF = 20.0
RP_LIMIT_OVERHEAD = 1.10
VEL_MAX_OVERHEAD = 1.10
THRUST_SCALE = 1000.0
UINT16_MAX = 65535


class PositionController:
    __slots__ = (
        "pid_x",
        "pid_y",
        "pid_z",
        "pid_vx",
        "pid_vy",
        "pid_vz",
        "thrust_base",
        "thrust_min",
        "r_limit",
        "p_limit",
        "x_vel_max",
        "y_vel_max",
        "z_vel_max",
        "glibc",
        "k",
    )

    def __init__(self, profile) -> None:
        num = profile.num

        def new():
            return new_pid(num, profile.d_on_measurement, profile.integral_limit_on_state)

        self.pid_x, self.pid_y, self.pid_z = new(), new(), new()
        self.pid_vx, self.pid_vy, self.pid_vz = new(), new(), new()
        self.glibc = profile.glibc
        f32 = num is np.float32
        self.k = {
            "pi": from_bits(0x40490FDB) if f32 else math.pi,
            "180": num(180.0),
            "rp_overhead": num(RP_LIMIT_OVERHEAD),
            "vel_overhead": num(VEL_MAX_OVERHEAD),
            "half": num(0.5),
            "thrust_scale": num(THRUST_SCALE),
            "lim_vz": num(UINT16_MAX // 2) / num(THRUST_SCALE) if f32 else profile.vz_output_limit,
            "zero": num(0.0),
            "uint16_max": num(UINT16_MAX),
            "filters": profile.position_d_filters,
        }
        self.thrust_base = self.thrust_min = num(0.0)
        self.r_limit = self.p_limit = self.x_vel_max = self.y_vel_max = self.z_vel_max = num(0.0)

    def position_controller_init(self, params: dict[str, float]) -> None:
        num = type(self.k["zero"])
        dt = num(1.0) / num(float(POSITION_RATE))
        filt = self.k["filters"]
        for pid, group, axis in (
            (self.pid_x, "posCtlPid", "x"),
            (self.pid_y, "posCtlPid", "y"),
            (self.pid_z, "posCtlPid", "z"),
            (self.pid_vx, "velCtlPid", "vx"),
            (self.pid_vy, "velCtlPid", "vy"),
            (self.pid_vz, "velCtlPid", "vz"),
        ):
            p = f"{group}.{axis}"
            kff = params[p + ("KFF" if group == "velCtlPid" else "Kff")]
            pid_init(
                pid, 0.0, params[p + "Kp"], params[p + "Ki"], params[p + "Kd"], kff, dt,
                float(POSITION_RATE), PID_FILT_CUTOFF, filt,
            )  # fmt: skip
        self.set_limits(params)

    def set_limits(self, params: dict[str, float]) -> None:
        num = type(self.k["zero"])
        self.thrust_base = num(int(params["posCtlPid.thrustBase"]))
        self.thrust_min = num(int(params["posCtlPid.thrustMin"]))
        self.r_limit = num(params["posCtlPid.rLimit"])
        self.p_limit = num(params["posCtlPid.pLimit"])
        self.x_vel_max = num(params["posCtlPid.xVelMax"])
        self.y_vel_max = num(params["posCtlPid.yVelMax"])
        self.z_vel_max = num(params["posCtlPid.zVelMax"])

    def _sin_cos(self, yaw_deg):
        k = self.k
        psi = (yaw_deg * k["pi"]) / k["180"]
        if self.glibc:
            return np.float32(sinf(psi)), np.float32(cosf(psi))
        return math.sin(psi), math.cos(psi)

    def position_controller(self, attitude, setpoint, state):
        """Writes attitude.roll/pitch (deg) and returns the thrust (counts)."""
        k = self.k
        self.pid_x[OUTPUT_LIMIT] = self.x_vel_max * k["vel_overhead"]
        self.pid_y[OUTPUT_LIMIT] = self.y_vel_max * k["vel_overhead"]
        z_max = self.z_vel_max if self.z_vel_max > k["half"] else k["half"]  # fmaxf(zVelMax, 0.5f)
        self.pid_z[OUTPUT_LIMIT] = z_max * k["vel_overhead"]

        s, c = self._sin_cos(state.attitude.yaw)
        sp_pos = setpoint.position
        pos = state.position
        setp_body_x = (sp_pos.x * c) + (sp_pos.y * s)
        setp_body_y = (sp_pos.y * c) - (sp_pos.x * s)
        state_body_x = (pos.x * c) + (pos.y * s)
        state_body_y = (pos.y * c) - (pos.x * s)

        sp_vel = setpoint.velocity
        vsx, vsy, vsz = sp_vel.x, sp_vel.y, sp_vel.z
        mode = setpoint.mode
        if mode[0] == MODE_ABS:
            vsx = pid_update(self.pid_x, setp_body_x, state_body_x, False, True)
        elif not setpoint.velocity_body:
            vsx = (sp_vel.x * c) + (sp_vel.y * s)
        if mode[1] == MODE_ABS:
            vsy = pid_update(self.pid_y, setp_body_y, state_body_y, False, True)
        elif not setpoint.velocity_body:
            vsy = (sp_vel.y * c) - (sp_vel.x * s)
        if mode[2] == MODE_ABS:
            vsz = pid_update(self.pid_z, sp_pos.z, pos.z, False, True)
        return self.velocity_controller(attitude, vsx, vsy, vsz, state)

    def velocity_controller(self, attitude, vsx, vsy, vsz, state):
        k = self.k
        self.pid_vx[OUTPUT_LIMIT] = self.p_limit * k["rp_overhead"]
        self.pid_vy[OUTPUT_LIMIT] = self.r_limit * k["rp_overhead"]
        self.pid_vz[OUTPUT_LIMIT] = k["lim_vz"]

        s, c = self._sin_cos(state.attitude.yaw)
        vel = state.velocity
        state_body_vx = (vel.x * c) + (vel.y * s)
        state_body_vy = (vel.y * c) - (vel.x * s)

        attitude.pitch = -pid_update(self.pid_vx, vsx, state_body_vx, False, True)
        attitude.roll = -pid_update(self.pid_vy, vsy, state_body_vy, False, True)
        attitude.roll = constrain(attitude.roll, -self.r_limit, self.r_limit)
        attitude.pitch = constrain(attitude.pitch, -self.p_limit, self.p_limit)

        thrust_raw = pid_update(self.pid_vz, vsz, vel.z, False, True)
        thrust = (thrust_raw * k["thrust_scale"]) + self.thrust_base
        if thrust < self.thrust_min:
            thrust = self.thrust_min
        return constrain(thrust, k["zero"], k["uint16_max"])

    def position_controller_reset_all_pid(self, x_actual, y_actual, z_actual) -> None:
        """2026.08 passes the state position (velocity PIDs get 0); 2023.11 callers pass zeros."""
        zero = self.k["zero"]
        pid_reset(self.pid_x, x_actual)
        pid_reset(self.pid_y, y_actual)
        pid_reset(self.pid_z, z_actual)
        pid_reset(self.pid_vx, zero)
        pid_reset(self.pid_vy, zero)
        pid_reset(self.pid_vz, zero)

    def position_controller_reset_all_filters(self) -> None:
        if self.k["filters"]:
            for pid in (self.pid_x, self.pid_y, self.pid_z, self.pid_vx, self.pid_vy, self.pid_vz):
                lpf2p_clear(pid, PID_LPF)
