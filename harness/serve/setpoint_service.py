"""Setpoint packets checked and handed on: the legacy RPYT commander (port 3), the generic commander (port 7)
and the high-level commander (port 8), for the release's firmware.

The twin decodes (crazyflie_twin: crtp_commander_generic.decode, the RPYT decoder, the high-level
commander's handleCommand); this module checks the bytes first, so that nothing a client sends can raise or
fly a NaN. Facts (crtp_commander.c, crtp_commander_rpyt.c, crtp_commander_generic.c,
crtp_commander_high_level.c; cflib's commander.py and high_level_commander.py for what a script sends):
- port 3 channel 0: roll, pitch, yaw rate (float32) and thrust (uint16), 14 bytes;
- port 7 channel 0: a type byte, then the type's packed struct. 2026.08: 0 stop, 1 legacy velocity world,
  2 legacy z-distance, 3 CPPM emulation, 4 altitude hold, 5 legacy hover, 6 full state, 7 position,
  8 velocity world, 9 z-distance, 10 hover, 11 manual; 2023.11 has 0..7, its 1, 2 and 5 being the legacy
  decoders. The firmware asserts on a wrong size (a reboot); here the packet is dropped with a note. An
  unknown type zeroes the setpoint and sets it, as the firmware does (a stop). CPPM and full state are not
  modelled by the twin: ignored with a note. A setpoint with a NaN, infinite or huge field (beyond 1e5:
  m, m/s, deg or rad; a yaw of 1e7 deg hangs the firmware's capAngle loop) is dropped with a note (the
  firmware would fly it, into a crash or a hang);
- port 7 channel 1: meta commands, 0 notify-setpoint-stop (uint32 remain-valid ms);
- port 8 channel 0: a command byte then its struct (set group mask; takeoff/land v1; stop; go_to; takeoff_2
  / land_2: group mask u8, height, yaw (rad), use-current-yaw bool, duration; takeoff/land with velocity;
  2026.08: spiral, go_to_2). Trajectory upload and start are not modelled (ENOEXEC, with a note).

Every packet received is also passed to the recorder's command log with its arrival time.
"""

from __future__ import annotations

import struct
from typing import Any

from . import crtp
from .console import Console

_F4 = "<ffff"
VALUE_LIMIT = 1.0e5  # no Crazyflie flies 100 km or for 28 h; far below the yaw that hangs capAngle
OUT_OF_RANGE = "with a value out of range (NaN, infinite or beyond 1e5)"


def _flyable(values: tuple) -> bool:
    return all(-VALUE_LIMIT <= v <= VALUE_LIMIT for v in values)  # NaN fails both comparisons


# generic type -> (name, struct after the type byte or None when the twin does not model it)
_GENERIC_2026 = {
    0: ("stop", ""),
    1: ("velocity world (legacy)", _F4),
    2: ("z-distance (legacy)", _F4),
    3: ("cppm", None),
    4: ("altitude hold", _F4),
    5: ("hover (legacy)", _F4),
    6: ("full state", None),
    7: ("position", _F4),
    8: ("velocity world", _F4),
    9: ("z-distance", _F4),
    10: ("hover", _F4),
    11: ("manual", "<fffHB"),
}
_GENERIC_2023 = {t: _GENERIC_2026[t] for t in range(8)}

# high-level command -> (name, struct after the command byte or None when not modelled)
_HIGH_LEVEL = {
    0: ("set_group_mask", "<B"),
    1: ("takeoff", "<Bff"),
    2: ("land", "<Bff"),
    3: ("stop", "<B"),
    4: ("go_to", "<BBfffff"),
    5: ("start_trajectory", None),
    6: ("define_trajectory", None),
    7: ("takeoff_2", "<Bff?f"),
    8: ("land_2", "<Bff?f"),
    9: ("takeoff_with_velocity", "<Bf?f?f"),
    10: ("land_with_velocity", "<Bf?f?f"),
    11: ("spiral", "<B??fffff"),
    12: ("go_to_2", "<BBBfffff"),
    13: ("start_trajectory_2", None),
}
_HIGH_LEVEL_2023 = {c: v for c, v in _HIGH_LEVEL.items() if c <= 10}


class SetpointService:
    def __init__(self, release: str, commander: Any, console: Console) -> None:
        self.generic = _GENERIC_2023 if release == "2023.11" else _GENERIC_2026
        self.high_level_table = _HIGH_LEVEL_2023 if release == "2023.11" else _HIGH_LEVEL
        self.commander, self.console = commander, console

    def handle(self, pk: crtp.Packet, now_ms: int) -> None:
        if pk.port == crtp.COMMANDER:
            if pk.channel != 0:
                self.console.drop(f"commander packet on channel {pk.channel}", now_ms)
            elif len(pk.data) != 14:
                self.console.drop(f"RPYT setpoint of {len(pk.data)} bytes (14 expected)", now_ms)
            else:
                roll, pitch, yaw, thrust = struct.unpack("<fffH", pk.data)
                if _flyable((roll, pitch, yaw)):
                    self.commander.rpyt(roll, pitch, yaw, thrust, now_ms)
                else:
                    self.console.drop(f"RPYT setpoint {OUT_OF_RANGE}", now_ms)
        elif pk.port == crtp.COMMANDER_GENERIC:
            if pk.channel == 0:
                self._generic(pk.data, now_ms)
            elif pk.channel == 1:
                self._meta(pk.data, now_ms)
            else:
                self.console.drop(f"generic commander packet on channel {pk.channel}", now_ms)
        elif pk.channel != 0:
            self.console.drop(f"high-level commander packet on channel {pk.channel}", now_ms)
        else:
            self._high_level(pk.data, now_ms)

    def _generic(self, data: bytes, now_ms: int) -> None:
        if not data:
            self.console.drop("generic setpoint without a type", now_ms)
            return
        spec = self.generic.get(data[0])
        if spec is None:
            self.console.drop(f"generic setpoint type {data[0]} unknown: a stop, as in the firmware", now_ms)
            self.commander.stop(now_ms)
            return
        kind, fmt = spec
        if fmt is None:
            text = f"generic setpoint '{kind}' is not modelled: ignored"
            self.console.note_once(f"generic:{kind}", text, now_ms)
            return
        body = data[1:]
        size = struct.calcsize(fmt) if fmt else 0
        # the position decoder is the one that does not check its size; a short one is dropped all the same
        if len(body) != size and not (kind == "position" and len(body) > size):
            self.console.drop(f"generic setpoint '{kind}' of {len(body)} bytes ({size} expected)", now_ms)
            return
        if fmt and not _flyable(struct.unpack_from(fmt, body)):
            self.console.drop(f"generic setpoint '{kind}' {OUT_OF_RANGE}", now_ms)
            return
        self.commander.generic(data[: 1 + size], now_ms)

    def _meta(self, data: bytes, now_ms: int) -> None:
        if len(data) == 5 and data[0] == 0:
            self.commander.notify_setpoint_stop(struct.unpack_from("<I", data, 1)[0], now_ms)
        else:
            self.console.drop(f"generic meta command of {len(data)} bytes", now_ms)

    def _high_level(self, data: bytes, now_ms: int) -> None:
        if not data:
            self.console.drop("high-level command without a command byte", now_ms)
            return
        spec = self.high_level_table.get(data[0])
        if spec is None:
            self.console.drop(f"high-level command {data[0]} unknown (ENOEXEC)", now_ms)
            return
        name, fmt = spec
        if fmt is None:
            self.console.note_once(f"hl:{name}", f"high-level '{name}' is not modelled: ignored", now_ms)
            return
        size = struct.calcsize(fmt)
        if len(data) - 1 < size:
            self.console.drop(f"high-level '{name}' of {len(data) - 1} bytes ({size} expected)", now_ms)
            return
        if not _flyable(struct.unpack_from(fmt, data, 1)):
            self.console.drop(f"high-level '{name}' {OUT_OF_RANGE}", now_ms)
            return
        self.commander.high_level(name, data[: 1 + size], now_ms)
