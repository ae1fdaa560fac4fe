"""The commander (src/modules/src/commander.c with crtp_commander.c): one setpoint slot with a priority, the
high-level commander, and the CRTP setpoint decoders feeding it.

A setpoint replaces the stored one when its priority is at least the stored priority; it is stamped with the
tick time (ms). A setpoint above the high-level priority stops the high-level planner (IDLE).
notify_setpoint_stop relaxes the priority to the lowest non-disabled one and tells the high-level commander
the last state. In both releases the commander itself has no timeout: the supervisor watches the setpoint's
age (level out after 500 ms, motors off and locked after 2000 ms; supervisor.py). docs/FIRMWARE.md §17.6.
"""

from __future__ import annotations

from . import crtp_commander_generic as generic
from .commander_types import FullSetpoint
from .crtp_commander_high_level import HighLevelCommander
from .crtp_commander_rpyt import RpytDecoder
from .profiles import get_profile
from .stabilizer_types import Attitude, Vector3

# commander.h
COMMANDER_PRIORITY_DISABLE = 0
COMMANDER_PRIORITY_LOWEST = 1
COMMANDER_PRIORITY_HIGHLEVEL = 1
COMMANDER_PRIORITY_CRTP = 2
COMMANDER_PRIORITY_EXTRX = 3
# short names; the values are the firmware's (the CRTP packets' priority is 2, not 1)
PRIORITY_DISABLE = PRIORITY_LOW = COMMANDER_PRIORITY_DISABLE
PRIORITY_HIGHLEVEL = COMMANDER_PRIORITY_HIGHLEVEL
PRIORITY_CRTP = COMMANDER_PRIORITY_CRTP
PRIORITY_EXTRX = COMMANDER_PRIORITY_EXTRX


class Commander:
    """One vehicle's commander for a firmware release ("2023.11" or "2026.08")."""

    def __init__(self, release: str) -> None:
        profile = get_profile(release)
        if profile.name not in ("2023.11", "2026.08"):
            raise ValueError(f"the commander exists for the firmware releases only, not {release!r}")
        self.release = release
        self.num = profile.num
        self.high_level = HighLevelCommander(release)
        self._setpoint = FullSetpoint(self.num)  # commanderInit queues the null setpoint ...
        self._priority = COMMANDER_PRIORITY_DISABLE  # ... at priority DISABLE
        self._last_state = None
        self._crtp_setpoint = FullSetpoint(self.num)  # commanderCrtpCB's static setpoint
        self.rpyt_decoder = RpytDecoder()

    # -- commander.c ----------------------------------------------------------------------------------------

    @property
    def active_priority(self) -> int:
        return self._priority

    def set_setpoint(self, sp: FullSetpoint, priority: int, now_ms: int) -> None:
        """commanderSetSetpoint: stored (a copy, stamped now_ms) if priority >= the stored priority."""
        if priority >= self._priority:
            sp.timestamp = int(now_ms)
            self._setpoint = sp.copy()
            self._priority = int(priority)
            if priority > COMMANDER_PRIORITY_HIGHLEVEL:
                self.high_level.stop()  # crtpCommanderHighLevelStop: the planner forgets its state

    def relax_priority(self) -> None:
        """commanderRelaxPriority: tell the high-level commander the last state, priority to LOWEST."""
        if self._last_state is not None:
            self.high_level.tell_state(_state_from_values(self._last_state))
        self._priority = COMMANDER_PRIORITY_LOWEST

    def notify_setpoint_stop(self, remain_valid_ms: int, now_ms: int) -> None:
        """The generic commander's meta command: the firmware ignores remain_valid_ms and relaxes the
        priority, so that the high-level commander's setpoints take over again."""
        self.relax_priority()

    def get_setpoint(self, state, now_ms: int) -> FullSetpoint:
        """commanderGetSetpoint: a copy of the stored setpoint; remembers the state for relax_priority."""
        return self.peek_setpoint(state).copy()

    def peek_setpoint(self, state) -> FullSetpoint:
        """get_setpoint without the copy, for the stabilizer's tick: the stored object, which set_setpoint
        replaces but never changes, so the caller must copy it before changing it."""
        p, v, a = state.position, state.velocity, state.attitude
        self._last_state = (p.x, p.y, p.z, v.x, v.y, v.z, a.roll, a.pitch, a.yaw)
        return self._setpoint

    def inactivity_ms(self, now_ms: int) -> int:
        """The stored setpoint's age (what the supervisor's watchdog compares)."""
        return int(now_ms) - self._setpoint.timestamp

    # -- the CRTP decoders, into the shared static setpoint ----------------------------------------------

    def _crtp(self, sp: FullSetpoint) -> FullSetpoint:
        self._crtp_setpoint = sp
        return sp.copy()

    def stop(self) -> FullSetpoint:
        return self._crtp(generic.stop())

    def velocity_world(self, vx, vy, vz, yawrate, legacy: bool = True) -> FullSetpoint:
        return self._crtp(generic.velocity_world(vx, vy, vz, yawrate, legacy))

    def z_distance(self, roll, pitch, yawrate, z, legacy: bool = True) -> FullSetpoint:
        return self._crtp(generic.z_distance(roll, pitch, yawrate, z, legacy))

    def hover(self, vx, vy, yawrate, z, legacy: bool = True) -> FullSetpoint:
        return self._crtp(generic.hover(vx, vy, yawrate, z, legacy))

    def position(self, x, y, z, yaw) -> FullSetpoint:
        return self._crtp(generic.position(x, y, z, yaw))

    def decode_generic(self, data: bytes) -> FullSetpoint:
        """A generic-commander channel-0 payload (type byte first) of this release."""
        return self._crtp(generic.decode(self.release, data))

    def rpyt(self, roll, pitch, yaw, thrust: int) -> FullSetpoint:
        """The legacy RPYT packet (deg, deg, deg/s, uint16 counts) into the shared setpoint."""
        sp = self._crtp_setpoint
        self.rpyt_decoder.decode(sp, roll, pitch, yaw, thrust, self._priority == COMMANDER_PRIORITY_DISABLE)
        return sp.copy()


class _StateCopy:
    __slots__ = ("position", "velocity", "attitude")


def _state_from_values(values: tuple) -> _StateCopy:
    px, py, pz, vx, vy, vz, roll, pitch, yaw = values
    out = _StateCopy()
    out.position = Vector3(px)
    out.position.y, out.position.z = py, pz
    out.velocity = Vector3(vx)
    out.velocity.y, out.velocity.z = vy, vz
    out.attitude = Attitude(roll)
    out.attitude.pitch, out.attitude.yaw = pitch, yaw
    return out


__all__ = [
    "Commander",
    "PRIORITY_LOW",
    "PRIORITY_DISABLE",
    "PRIORITY_HIGHLEVEL",
    "PRIORITY_CRTP",
    "PRIORITY_EXTRX",
]
