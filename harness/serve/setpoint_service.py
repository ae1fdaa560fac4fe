"""Setpoint packets from bytes: the legacy RPYT commander (port 3), the generic commander (port 7) and the
high-level commander (port 8), decoded as the release's firmware decodes them, then handed to the vehicle's
commander (harness.serve.commanding).

Facts (crtp_commander.c, crtp_commander_rpyt.c, crtp_commander_generic.c, crtp_commander_high_level.c of the
release; cflib's commander.py and high_level_commander.py for what a script sends):
- port 3 channel 0: roll, pitch, yaw rate (float32) and thrust (uint16), 14 bytes;
- port 7 channel 0: a type byte, then the type's packed struct. 2026.08: 0 stop, 1 legacy velocity world,
  2 legacy z-distance, 3 CPPM emulation, 4 altitude hold, 5 legacy hover, 6 full state, 7 position,
  8 velocity world, 9 z-distance, 10 hover, 11 manual. 2023.11 has 0..7, and its 1, 2 and 5 are the
  "legacy" decoders of 2026.08. The legacy decoders negate the yaw rate (cflib negates it before sending to a
  protocol <= 8 firmware, so the two cancel). The firmware asserts on a wrong size (a reboot); here the
  packet is dropped with a note. An unknown type zeroes the setpoint and sets it, as the firmware does: that
  is the stop setpoint. A setpoint with a NaN or infinite field is dropped with a note (the firmware would
  fly it, into a crash);
- port 7 channel 1: meta commands, 0 notify-setpoint-stop (uint32 remain-valid ms);
- port 8 channel 0: a command byte then its struct (takeoff_2 / land_2: group mask u8, height, yaw (rad),
  use-current-yaw bool, duration; stop: group mask; go_to: group mask, relative u8, x, y, z, yaw, duration;
  go_to_2 adds linear u8 after relative; set group mask; takeoff/land with velocity). Unknown commands get
  ENOEXEC from handleCommand (no packet is answered on this port).

Every packet received is also passed to the recorder's command log with its arrival time.
"""

from __future__ import annotations

import math
import struct
from typing import Any

from . import crtp
from .console import Console

# (kind, struct after the type byte, yaw-rate field to negate or None) by generic type, per release
_F4 = "<ffff"
_GENERIC_2026 = {
    0: ("stop", "", None),
    1: ("velocity_world", _F4, 3),
    2: ("z_distance", _F4, 2),
    3: ("cppm", None, None),
    4: ("alt_hold", _F4, None),
    5: ("hover", _F4, 2),
    6: ("full_state", "<hhhhhhhhhIhhh", None),
    7: ("position", _F4, None),
    8: ("velocity_world", _F4, None),
    9: ("z_distance", _F4, None),
    10: ("hover", _F4, None),
    11: ("manual", "<fffHB", None),
}
_GENERIC_2023 = {t: _GENERIC_2026[t] for t in range(8)}

# high-level commands: (name, struct after the command byte)
_HIGH_LEVEL = {
    0: ("set_group_mask", "<B"),
    1: ("takeoff_v1", "<Bff"),
    2: ("land_v1", "<Bff"),
    3: ("stop", "<B"),
    4: ("go_to", "<BBfffff"),
    5: ("start_trajectory", None),
    6: ("define_trajectory", None),
    7: ("takeoff", "<Bff?f"),
    8: ("land", "<Bff?f"),
    9: ("takeoff_with_velocity", "<Bf?f?f"),
    10: ("land_with_velocity", "<Bf?f?f"),
    11: ("spiral", None),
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
                values = struct.unpack("<fffH", pk.data)
                if all(math.isfinite(v) for v in values):
                    self.commander.setpoint("rpyt", values, now_ms)
                else:
                    self.console.drop("RPYT setpoint with a value that is not finite", now_ms)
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
            self.commander.setpoint("stop", (), now_ms)
            return
        kind, fmt, negate = spec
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
        values = list(struct.unpack_from(fmt, body)) if fmt else []
        if not all(math.isfinite(v) for v in values):
            self.console.drop(f"generic setpoint '{kind}' with a value that is not finite", now_ms)
            return
        if negate is not None:
            values[negate] = -values[negate]
        self.commander.setpoint(kind, tuple(values), now_ms)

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
        values = struct.unpack_from(fmt, data, 1)
        if not all(math.isfinite(v) for v in values):
            self.console.drop(f"high-level '{name}' with a value that is not finite", now_ms)
            return
        self.commander.high_level(name, values, now_ms)
