"""Where decoded setpoints go: the vehicle's commander.

PositionModeCommander flies what the twin's stabilizer takes as inputs today: an absolute position and yaw
(the generic position setpoint) or the null setpoint (stop, and an RPYT packet with zero thrust, which the
firmware turns into zero thrust). Every other setpoint kind and the high-level commands are acknowledged on
the console and ignored: they need the firmware's commander (priorities, watchdog, high-level planner) in the
twin.
"""

from __future__ import annotations

from .console import Console
from .vehicle import Vehicle


class PositionModeCommander:
    def __init__(self, vehicle: Vehicle, console: Console) -> None:
        self.vehicle, self.console = vehicle, console

    def setpoint(self, kind: str, values: tuple, now_ms: int) -> None:
        if kind == "position":
            x, y, z, yaw = values[:4]
            self.vehicle.fly_to(x, y, z, yaw)
        elif kind == "stop" or (kind == "rpyt" and values[3] == 0):
            self.vehicle.motors_off()
        else:
            text = f"setpoint '{kind}' needs the firmware commander: ignored (position only)"
            self.console.note_once(f"mode:{kind}", text, now_ms)

    def notify_setpoint_stop(self, remain_valid_ms: int, now_ms: int) -> None:
        """Relaxes the priority of the CRTP setpoint; with position setpoints only there is nothing to hand
        over to."""

    def high_level(self, name: str, values: tuple, now_ms: int) -> int:
        text = f"high-level '{name}' needs the firmware planner: ignored"
        self.console.note_once(f"hl:{name}", text, now_ms)
        return 0
