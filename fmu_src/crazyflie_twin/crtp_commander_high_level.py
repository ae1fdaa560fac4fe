"""The high-level commander (src/modules/src/crtp_commander_high_level.c): the CRTP high-level-setpoint
commands, the module's last-known setpoint and the setpoint it hands to the commander.

Commands take SI values exactly as the CRTP payload carries them (m, rad, s, m/s; float32 fields) and return
handleCommand's code: 0 accepted, 1 rejected by the planner, EBUSY while the supervisor blocks, ENOEXEC for a
command the release does not have. Time is the firmware's `float t = usecTimestamp() / 1e6`: set `now_us`
(the owner's clock, in microseconds) before a command or pass `now_us=`. docs/FIRMWARE.md §17.5.
"""

from __future__ import annotations

import functools
import struct

import numpy as np

from .commander_types import FullSetpoint, Mode
from .math3d import DEG_PER_RAD, RAD_PER_DEG, VZERO, ZERO
from .planner import (
    TRAJECTORY_STATE_DISABLED,
    TRAJECTORY_STATE_FLYING,
    TRAJECTORY_STATE_IDLE,
    TRAJECTORY_STATE_LANDING,
    Planner,
)
from .pptraj import TrajEval, is_traj_eval_valid
from .stabilizer_types import MODE_ABS, MODE_DISABLE

f32 = np.float32

RATE_MAIN_LOOP = 1000
RATE_HL_COMMANDER = 100
ALL_GROUPS = 0
EBUSY = 16  # newlib errno values
ENOEXEC = 8
DEFAULT_TAKEOFF_VELOCITY = f32(0.5)
DEFAULT_LANDING_VELOCITY = f32(0.5)

# enum TrajectoryCommand_e
COMMAND_SET_GROUP_MASK = 0
COMMAND_TAKEOFF = 1
COMMAND_LAND = 2
COMMAND_STOP = 3
COMMAND_GO_TO = 4
COMMAND_START_TRAJECTORY = 5
COMMAND_DEFINE_TRAJECTORY = 6
COMMAND_TAKEOFF_2 = 7
COMMAND_LAND_2 = 8
COMMAND_TAKEOFF_WITH_VELOCITY = 9
COMMAND_LAND_WITH_VELOCITY = 10
COMMAND_SPIRAL = 11  # 2026.08
COMMAND_GO_TO_2 = 12  # 2026.08
COMMAND_START_TRAJECTORY_2 = 13  # 2026.08

MODES_HL = Mode(MODE_ABS, MODE_ABS, MODE_ABS, MODE_DISABLE, MODE_DISABLE, MODE_ABS, MODE_DISABLE)

# Packed payload layouts after the command byte (little-endian, no padding)
_LAYOUTS = {
    COMMAND_SET_GROUP_MASK: "<B",
    COMMAND_TAKEOFF: "<Bff",
    COMMAND_LAND: "<Bff",
    COMMAND_STOP: "<B",
    COMMAND_GO_TO: "<BBfffff",
    COMMAND_TAKEOFF_2: "<Bff?f",
    COMMAND_LAND_2: "<Bff?f",
    COMMAND_TAKEOFF_WITH_VELOCITY: "<Bf?f?f",
    COMMAND_LAND_WITH_VELOCITY: "<Bf?f?f",
    COMMAND_SPIRAL: "<BBBfffff",
    COMMAND_GO_TO_2: "<BBBfffff",
}


def _f(x) -> np.float32:
    return f32(x)


def _ieee(method):
    """Run a command with IEEE semantics and no numpy warnings: a zero duration or a zero thrust vector
    divides by zero to inf/NaN as the C does (docs/FIRMWARE.md §17.3), without a console warning."""

    @functools.wraps(method)
    def quiet(*args, **kwargs):
        with np.errstate(all="ignore"):
            return method(*args, **kwargs)

    return quiet


class HighLevelCommander:
    """One vehicle's high-level commander. `release` is "2023.11" or "2026.08" (the profile's name)."""

    def __init__(self, release: str) -> None:
        self.fw2026 = release != "2023.11"
        self.release = release
        self.planner = Planner(self.fw2026)
        self.group_mask = 0
        self.is_blocked = False
        self.pos = VZERO  # last known setpoint (m), (m/s), (rad)
        self.vel = VZERO
        self.yaw = ZERO
        self.now_us = 0
        self.default_takeoff_velocity = DEFAULT_TAKEOFF_VELOCITY  # params hlCommander.vtoff, .vland
        self.default_landing_velocity = DEFAULT_LANDING_VELOCITY
        # go_to's (and go_to2's, spiral's) function-static traj_eval: acc and omega stay 0
        self._static_ev = TrajEval()

    # -- time and state -----------------------------------------------------------------------------------

    def _t(self, now_us: int | None) -> np.float32:
        if now_us is not None:
            self.now_us = int(now_us)
        return f32(self.now_us / 1e6)  # uint64 / double, then rounded to float

    def _in_group(self, g: int) -> bool:
        return g == ALL_GROUPS or (int(g) & self.group_mask) != 0

    @property
    def state(self) -> int:
        """planner.state: 0 IDLE, 1 FLYING, 3 LANDING, 4 DISABLED."""
        return self.planner.state

    def is_stopped(self) -> bool:
        return self.planner.plan_is_stopped()

    def tell_state(self, state) -> None:
        """crtpCommanderHighLevelTellState: the last-known setpoint from a state estimate."""
        self._take_state(state)

    def _take_state(self, state) -> None:
        p, v = state.position, state.velocity
        self.pos = (f32(p.x), f32(p.y), f32(p.z))
        self.vel = (f32(v.x), f32(v.y), f32(v.z))
        self.yaw = RAD_PER_DEG * f32(state.attitude.yaw)

    def block(self, do_block: bool) -> None:
        """crtpCommanderBlock: the supervisor blocks commands while motors may not run (and stops a plan)."""
        if do_block and not self.is_blocked:
            if not self.planner.plan_is_disabled() and not self.planner.plan_is_stopped():
                self.planner.plan_stop()
        self.is_blocked = bool(do_block)

    def disable(self) -> int:
        """crtpCommanderHighLevelDisable (what a low-level setpoint does)."""
        self.planner.plan_disable()
        return 0

    # -- the setpoint ---------------------------------------------------------------------------------------

    def get_setpoint(self, setpoint: FullSetpoint, state, step: int, now_us: int | None = None) -> bool:
        """crtpCommanderHighLevelGetSetpoint: runs on RATE_HL_COMMANDER steps; True when it wrote `setpoint`
        (a trajectory setpoint, or the null setpoint while IDLE)."""
        if step % (RATE_MAIN_LOOP // RATE_HL_COMMANDER) != 0:
            return False
        return self._evaluate(setpoint, state, now_us)

    @_ieee
    def _evaluate(self, setpoint: FullSetpoint, state, now_us: int | None) -> bool:
        t = self._t(now_us)
        ev = self.planner.plan_current_goal(t)
        planner = self.planner
        if planner.plan_is_disabled() or planner.plan_is_stopped():
            self._take_state(state)
            if planner.plan_is_stopped():
                _write_null(setpoint)
                return True
            return False
        if is_traj_eval_valid(ev):
            sp = setpoint
            sp.position.x, sp.position.y, sp.position.z = ev.pos
            sp.velocity.x, sp.velocity.y, sp.velocity.z = ev.vel
            sp.attitude.yaw = DEG_PER_RAD * ev.yaw
            sp.attitude_rate.roll = DEG_PER_RAD * ev.omega[0]
            sp.attitude_rate.pitch = DEG_PER_RAD * ev.omega[1]
            sp.attitude_rate.yaw = DEG_PER_RAD * ev.omega[2]
            sp.mode = MODES_HL
            sp.acceleration.x, sp.acceleration.y, sp.acceleration.z = ev.acc
            if self.fw2026:
                sp.jerk.x, sp.jerk.y, sp.jerk.z = ev.jerk
            self.pos = ev.pos
            self.vel = ev.vel
            self.yaw = ev.yaw
            return True
        planner.plan_disable()  # not idle/disabled yet invalid: the firmware's "programming error" branch
        return False

    # -- commands -------------------------------------------------------------------------------------------

    def set_group_mask(self, group_mask: int) -> int:
        self.group_mask = int(group_mask) & 0xFF
        return 0

    @_ieee
    def takeoff(self, height, yaw, use_current_yaw: bool, duration, group_mask: int = 0, now_us=None) -> int:
        """COMMAND_TAKEOFF_2: to the absolute height in `duration` s; yaw (rad) or the current yaw."""
        if self.is_blocked:
            return EBUSY
        if not self._in_group(group_mask):
            return 0
        t = self._t(now_us)
        hover_yaw = self.yaw if use_current_yaw else _f(yaw)
        return self.planner.plan_takeoff(self.pos, self.yaw, _f(height), hover_yaw, _f(duration), t)

    @_ieee
    def land(self, height, yaw, use_current_yaw: bool, duration, group_mask: int = 0, now_us=None) -> int:
        """COMMAND_LAND_2: down to the absolute height in `duration` s, then IDLE (motors off)."""
        if self.is_blocked:
            return EBUSY
        if not self._in_group(group_mask):
            return 0
        t = self._t(now_us)
        hover_yaw = self.yaw if use_current_yaw else _f(yaw)
        return self.planner.plan_land(self.pos, self.yaw, _f(height), hover_yaw, _f(duration), t)

    @_ieee
    def takeoff_v1(self, height, duration, group_mask: int = 0, now_us=None) -> int:
        """The deprecated COMMAND_TAKEOFF (still handled by both releases): hover yaw 0."""
        if self.is_blocked:
            return EBUSY
        if not self._in_group(group_mask):
            return 0
        t = self._t(now_us)
        return self.planner.plan_takeoff(self.pos, self.yaw, _f(height), ZERO, _f(duration), t)

    @_ieee
    def land_v1(self, height, duration, group_mask: int = 0, now_us=None) -> int:
        if self.is_blocked:
            return EBUSY
        if not self._in_group(group_mask):
            return 0
        t = self._t(now_us)
        return self.planner.plan_land(self.pos, self.yaw, _f(height), ZERO, _f(duration), t)

    @_ieee
    def takeoff_with_velocity(
        self, height, height_is_relative: bool, yaw, use_current_yaw: bool, velocity, group_mask: int = 0,
        now_us=None,
    ) -> int:  # fmt: skip
        """COMMAND_TAKEOFF_WITH_VELOCITY: duration |height - z| / velocity (0 or less: 0.5 m/s)."""
        if self.is_blocked:
            return EBUSY
        if not self._in_group(group_mask):
            return 0
        t = self._t(now_us)
        hover_yaw = self.yaw if use_current_yaw else _f(yaw)
        h = _f(height)
        if height_is_relative:
            h = h + self.pos[2]
        v = _f(velocity)
        v = v if v > ZERO else f32(self.default_takeoff_velocity)
        duration = abs(h - self.pos[2]) / v
        return self.planner.plan_takeoff(self.pos, self.yaw, h, hover_yaw, duration, t)

    @_ieee
    def land_with_velocity(
        self, height, height_is_relative: bool, yaw, use_current_yaw: bool, velocity, group_mask: int = 0,
        now_us=None,
    ) -> int:  # fmt: skip
        """COMMAND_LAND_WITH_VELOCITY: a relative height counts down from the current z."""
        if self.is_blocked:
            return EBUSY
        if not self._in_group(group_mask):
            return 0
        t = self._t(now_us)
        hover_yaw = self.yaw if use_current_yaw else _f(yaw)
        h = _f(height)
        if height_is_relative:
            h = self.pos[2] - h
        v = _f(velocity)
        v = v if v > ZERO else f32(self.default_landing_velocity)
        duration = abs(h - self.pos[2]) / v
        return self.planner.plan_land(self.pos, self.yaw, h, hover_yaw, duration, t)

    def stop(self, group_mask: int = 0) -> int:
        """COMMAND_STOP: IDLE, i.e. null setpoints (motors off). Not refused while blocked."""
        if self._in_group(group_mask):
            self.planner.plan_stop()
        return 0

    @_ieee
    def _go_to(self, relative: bool, linear: bool, x, y, z, yaw, duration, group_mask, now_us) -> int:
        if self.is_blocked:
            return EBUSY
        if not self._in_group(group_mask):
            return 0
        hover_pos = (_f(x), _f(y), _f(z))
        t = self._t(now_us)
        planner = self.planner
        if planner.plan_is_disabled() or planner.plan_is_stopped():
            ev = self._static_ev
            ev.pos, ev.vel, ev.yaw = self.pos, self.vel, self.yaw
            return planner.plan_go_to_from(ev, bool(relative), linear, hover_pos, _f(yaw), _f(duration), t)
        return planner.plan_go_to(bool(relative), linear, hover_pos, _f(yaw), _f(duration), t)

    def go_to(self, relative: bool, x, y, z, yaw, duration, group_mask: int = 0, now_us=None) -> int:
        """COMMAND_GO_TO: always accepted (also while landing); relative to the last setpoint if asked."""
        return self._go_to(relative, False, x, y, z, yaw, duration, group_mask, now_us)

    def go_to2(
        self, relative: bool, linear: bool, x, y, z, yaw, duration, group_mask: int = 0, now_us=None
    ) -> int:
        """COMMAND_GO_TO_2 (2026.08 only; ENOEXEC on 2023.11): `linear` plans constant-velocity ends."""
        if not self.fw2026:
            return ENOEXEC
        return self._go_to(relative, bool(linear), x, y, z, yaw, duration, group_mask, now_us)

    @_ieee
    def spiral(
        self, sideways: bool, clockwise: bool, phi, r0, rf, dz, duration, group_mask: int = 0, now_us=None
    ) -> int:
        """COMMAND_SPIRAL (2026.08 only): from the last-known setpoint."""
        if not self.fw2026:
            return ENOEXEC
        if self.is_blocked:
            return EBUSY
        if not self._in_group(group_mask):
            return 0
        t = self._t(now_us)
        ev = self._static_ev
        ev.pos, ev.vel, ev.yaw = self.pos, self.vel, self.yaw
        return self.planner.plan_spiral_from(
            ev, bool(sideways), bool(clockwise), _f(phi), _f(r0), _f(rf), _f(dz), _f(duration), t
        )

    # -- raw packets ----------------------------------------------------------------------------------------

    def handle_packet(self, data: bytes, now_us: int | None = None) -> int:
        """handleCommand on a CRTP high-level payload (command byte, packed struct). Uploaded trajectories
        (START_TRAJECTORY*, DEFINE_TRAJECTORY) are not modelled and give ENOEXEC; a payload too short for
        its struct raises ValueError (the firmware would read stale bytes)."""
        if not data:
            raise ValueError("empty high-level commander packet")
        cmd = data[0]
        layout = _LAYOUTS.get(cmd)
        if layout is None or (not self.fw2026 and cmd in (COMMAND_SPIRAL, COMMAND_GO_TO_2)):
            return ENOEXEC
        size = struct.calcsize(layout)
        if len(data) - 1 < size:
            raise ValueError(f"high-level command {cmd} needs {size} payload bytes, got {len(data) - 1}")
        a = struct.unpack_from(layout, data, 1)
        if cmd == COMMAND_SET_GROUP_MASK:
            return self.set_group_mask(a[0])
        if cmd == COMMAND_STOP:
            return self.stop(a[0])
        if cmd == COMMAND_TAKEOFF:
            return self.takeoff_v1(a[1], a[2], a[0], now_us=now_us)
        if cmd == COMMAND_LAND:
            return self.land_v1(a[1], a[2], a[0], now_us=now_us)
        if cmd == COMMAND_TAKEOFF_2:
            return self.takeoff(a[1], a[2], a[3], a[4], a[0], now_us=now_us)
        if cmd == COMMAND_LAND_2:
            return self.land(a[1], a[2], a[3], a[4], a[0], now_us=now_us)
        if cmd == COMMAND_TAKEOFF_WITH_VELOCITY:
            return self.takeoff_with_velocity(a[1], a[2], a[3], a[4], a[5], a[0], now_us=now_us)
        if cmd == COMMAND_LAND_WITH_VELOCITY:
            return self.land_with_velocity(a[1], a[2], a[3], a[4], a[5], a[0], now_us=now_us)
        if cmd == COMMAND_GO_TO:
            return self.go_to(a[1], a[2], a[3], a[4], a[5], a[6], a[0], now_us=now_us)
        if cmd == COMMAND_GO_TO_2:
            return self.go_to2(a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[0], now_us=now_us)
        return self.spiral(a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[0], now_us=now_us)


def _write_null(sp: FullSetpoint) -> None:
    """*setpoint = nullSetpoint: every field zero, every mode disabled."""
    null = FullSetpoint(type(sp.thrust))
    for name in FullSetpoint.__slots__:
        setattr(sp, name, getattr(null, name))


__all__ = [
    "HighLevelCommander",
    "EBUSY",
    "ENOEXEC",
    "TRAJECTORY_STATE_IDLE",
    "TRAJECTORY_STATE_FLYING",
    "TRAJECTORY_STATE_LANDING",
    "TRAJECTORY_STATE_DISABLED",
]
