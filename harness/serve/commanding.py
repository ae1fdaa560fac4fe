"""Where checked setpoint packets go: the twin's commander, high-level commander and supervisor.

crtp_commander.c sets every CRTP setpoint (legacy RPYT and generic) at COMMANDER_PRIORITY_CRTP; the generic
channel-1 meta command notifySetpointsStop relaxes the priority; high-level packets go to handleCommand.
Decoding and the firmware's behaviour are the twin's (crazyflie_twin.commander, crtp_commander_generic,
crtp_commander_rpyt, crtp_commander_high_level, supervisor); this module only routes, and says on the console
when a high-level command is refused (the firmware refuses silently: the code is not sent back).
"""

from __future__ import annotations

import errno

from crazyflie_twin.commander import PRIORITY_CRTP

from .console import Console
from .vehicle import Vehicle

_CODES = {errno.EBUSY: "EBUSY", errno.EINVAL: "EINVAL", errno.ENOEXEC: "ENOEXEC", errno.EPERM: "EPERM"}


class TwinCommander:
    def __init__(self, vehicle: Vehicle, console: Console) -> None:
        self.vehicle, self.console = vehicle, console
        self.commander = vehicle.controller.commander
        self.supervisor = vehicle.controller.supervisor

    def generic(self, data: bytes, now_ms: int) -> None:
        """A generic-commander channel-0 payload (type byte first), already checked."""
        self.commander.set_setpoint(self.commander.decode_generic(data), PRIORITY_CRTP, now_ms)

    def rpyt(self, roll: float, pitch: float, yaw: float, thrust: int, now_ms: int) -> None:
        self.commander.set_setpoint(self.commander.rpyt(roll, pitch, yaw, thrust), PRIORITY_CRTP, now_ms)

    def stop(self, now_ms: int) -> None:
        self.commander.set_setpoint(self.commander.stop(), PRIORITY_CRTP, now_ms)

    def notify_setpoint_stop(self, remain_valid_ms: int, now_ms: int) -> None:
        self.commander.notify_setpoint_stop(remain_valid_ms, now_ms)

    def high_level(self, name: str, data: bytes, now_ms: int) -> None:
        code = self.commander.high_level.handle_packet(data, now_us=now_ms * 1000)
        if code:
            text = f"high-level '{name}' refused: {_CODES.get(code, code)}"
            self.console.note_once(f"hl-refused:{name}:{code}", text, now_ms)

    def emergency_stop(self, where: str, now_ms: int) -> None:
        """The localization or supervisor port's emergency stop: the supervisor stops the motors and locks."""
        self.supervisor.emergency_stop_requested = True
        self.console.say(f"emergency stop ({where} port)")

    def emergency_stop_watchdog(self, now_ms: int) -> None:
        self.supervisor.emergency_stop_watchdog_tick = now_ms

    def arm(self, do_arm: bool) -> tuple[bool, bool]:
        """supervisorRequestArming: (success, is armed)."""
        ok = self.supervisor.request_arming(do_arm)
        return ok, self.supervisor.is_armed()

    def recover(self) -> tuple[bool, bool]:
        """supervisorRequestCrashRecovery(true): (success, not crashed)."""
        ok = self.supervisor.request_crash_recovery(True)
        return ok, not self.supervisor.is_crashed
