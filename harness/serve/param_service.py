"""The parameter port (port 2): TOC, read, write and the miscellaneous commands, as param_logic.c answers
them.

Facts (crtp_parameters.md, param_logic.c, param_task.c of the release): channel 0 TOC (GET_ITEM_V2 2 -> [2,
id16, type, group\\0, name\\0], an id out of range -> [2]; GET_INFO_V2 3 -> [3, count16, crc32]); channel 1
read ([id16] -> [id16, 0, value], unknown id -> [id16, ENOENT]); channel 2 write ([id16, value] -> the same
packet echoed after the write; unknown id -> [id16, ENOENT]; a read-only one (the deck.* flags) gets no
answer); channel 3 misc:
SET_BY_NAME 0 (answer [0, group\\0, name\\0, result]: ENOENT unknown name, EINVAL type mismatch, EACCES
read-only), GET_EXTENDED_TYPE 2 (v1, answer [2, id16, ext] or [2, id16, PARAM_NOT_FOUND 2]),
GET_EXTENDED_TYPE_V2 7 ([7, id16, 0, ext] or [7, id16, ENOENT]), PERSISTENT_STORE 3, GET_STATE 4, CLEAR 5,
GET_DEFAULT_VALUE 6 / V2 8. Protocol 7 (2023.11) has no V2 misc commands: they get no answer there.

A write goes to the twin (crazyflie_twin.firmware_names.write_param: Stabilizer.set_param, or the high-level
commander's, the RPYT decoder's or the supervisor's attribute), as a client's write goes to the firmware's
variable; the twin refuses values it cannot fly (NaN), and then the answer carries the value still in force.
Parameters the twin does not model are stored here and noted on the console. Persistent storage lasts as
long as the server: there is no EEPROM.
"""

from __future__ import annotations

import errno
import struct
from collections.abc import Callable

from crazyflie_twin import firmware_names as names

from . import crtp
from .console import Console
from .tables import PARAM_TYPES, STRUCT, ParamEntry, clamp_to_type, param_table, toc_crc
from .vehicle import Vehicle

TOC, READ, WRITE, MISC = 0, 1, 2, 3
GET_ITEM_V2, GET_INFO_V2 = 2, 3
SET_BY_NAME, GET_EXT, STORE, GET_STATE, CLEAR = 0, 2, 3, 4, 5
GET_DEFAULT, GET_EXT_V2, GET_DEFAULT_V2 = 6, 7, 8
PARAM_NOT_FOUND = 2
EXT_PERSISTENT = 1
V2_MISC_FROM_PROTOCOL = 11  # GET_EXTENDED_TYPE_V2 and GET_DEFAULT_VALUE_V2 (cflib uses them from 11 on)


class ParamService:
    def __init__(
        self, vehicle: Vehicle, send: Callable[[int, int, bytes], None], console: Console, protocol: int
    ) -> None:
        self.vehicle, self.send, self.console, self.protocol = vehicle, send, console, protocol
        self.entries: tuple[ParamEntry, ...] = param_table(vehicle.release, vehicle.controller)
        self.by_name = {e.full_name: i for i, e in enumerate(self.entries)}
        self.stored: dict[str, float] = {e.full_name: e.default for e in self.entries if e.stored}
        self.persisted: dict[str, float] = {}
        self.crc = toc_crc([(e.type_byte, e.group, e.name) for e in self.entries])

    # -- values --------------------------------------------------------------------------------------------

    def value(self, entry: ParamEntry) -> float:
        if entry.stored:
            return self.stored[entry.full_name]
        return names.read_param(self.vehicle.controller, entry.key)

    def pack(self, entry: ParamEntry, value: float) -> bytes:
        return struct.pack(STRUCT[entry.ctype], clamp_to_type(entry.ctype, value))

    def write(self, entry: ParamEntry, raw: bytes, now_ms: int) -> None:
        """Store the bytes as the firmware's memcpy would, then act on the new value."""
        fmt = STRUCT[entry.ctype]
        size = struct.calcsize(fmt)
        (value,) = struct.unpack(fmt, raw[:size].ljust(size, b"\0"))
        name = entry.full_name
        if entry.stored:
            self.stored[name] = value
            if entry.note:
                self.console.note_once(f"param:{name}", f"param {name} = {value:g}: {entry.note}", now_ms)
            return
        try:
            names.write_param(self.vehicle.controller, entry.key, value)
        except (ValueError, OverflowError) as exc:
            self.console.say(f"param {name}: refused {value!r}: {exc}")

    # -- packets -------------------------------------------------------------------------------------------

    def handle(self, pk: crtp.Packet, now_ms: int) -> None:
        data = pk.data
        if pk.channel == TOC:
            self._toc(data, now_ms)
        elif pk.channel in (READ, WRITE):
            if len(data) < 2:
                self.console.drop(f"param {('read', 'write')[pk.channel - 1]} shorter than its id", now_ms)
                return
            (ident,) = struct.unpack_from("<H", data)
            if ident >= len(self.entries):
                self.send(crtp.PARAM, pk.channel, data[:2] + bytes((errno.ENOENT,)))
                return
            entry = self.entries[ident]
            if pk.channel == WRITE:
                if entry.readonly:  # the firmware does not answer a write to a read-only parameter
                    self.console.note_once(
                        f"ro:{entry.full_name}", f"param {entry.full_name} is read-only", now_ms
                    )
                    return
                self.write(entry, data[2:], now_ms)
                self.send(crtp.PARAM, WRITE, data[:2] + self.pack(entry, self.value(entry)))
            else:
                self.send(crtp.PARAM, READ, data[:2] + b"\0" + self.pack(entry, self.value(entry)))
        else:
            self._misc(data, now_ms)

    def _toc(self, data: bytes, now_ms: int) -> None:
        if not data:
            self.console.drop("empty param TOC request", now_ms)
            return
        if data[0] == GET_INFO_V2:
            self.send(crtp.PARAM, TOC, struct.pack("<BHI", GET_INFO_V2, len(self.entries), self.crc))
        elif data[0] == GET_ITEM_V2 and len(data) >= 3:
            (ident,) = struct.unpack_from("<H", data, 1)
            if ident >= len(self.entries):
                self.send(crtp.PARAM, TOC, bytes((GET_ITEM_V2,)))
                return
            e = self.entries[ident]
            names = e.group.encode() + b"\0" + e.name.encode() + b"\0"
            self.send(crtp.PARAM, TOC, struct.pack("<BHB", GET_ITEM_V2, ident, e.type_byte) + names)
        elif data[0] == GET_ITEM_V2:
            self.console.drop("param TOC item request without its id", now_ms)
        else:
            self.console.drop(f"param TOC command {data[0]} (this firmware answers 2 and 3)", now_ms)

    def _misc(self, data: bytes, now_ms: int) -> None:
        if not data:
            self.console.drop("empty param misc command", now_ms)
            return
        cmd = data[0]
        if cmd == SET_BY_NAME:
            self._set_by_name(data, now_ms)
            return
        v2_only = cmd in (GET_EXT_V2, GET_DEFAULT_V2)
        if cmd not in (GET_EXT, STORE, GET_STATE, CLEAR, GET_DEFAULT, GET_EXT_V2, GET_DEFAULT_V2) or (
            v2_only and self.protocol < V2_MISC_FROM_PROTOCOL
        ):
            self.console.drop(f"param misc command {cmd}", now_ms)
            return
        if len(data) < 3:
            self.console.drop(f"param misc command {cmd} shorter than its id", now_ms)
            return
        (ident,) = struct.unpack_from("<H", data, 1)
        head = data[:3]
        entry = self.entries[ident] if ident < len(self.entries) else None
        persistent = entry is not None and entry.persistent
        if cmd == GET_EXT:
            tail = bytes((EXT_PERSISTENT,)) if persistent else bytes((PARAM_NOT_FOUND,))
        elif cmd == GET_EXT_V2:
            tail = bytes((0, EXT_PERSISTENT)) if persistent else bytes((errno.ENOENT,))
        elif entry is None:
            tail = bytes((errno.ENOENT,))
        elif cmd in (GET_DEFAULT, GET_DEFAULT_V2):
            tail = (b"\0" if cmd == GET_DEFAULT_V2 else b"") + self.pack(entry, entry.default)
        elif not persistent:
            tail = bytes((errno.ENOENT,))
        elif cmd == STORE:
            self.persisted[entry.full_name] = self.value(entry)
            tail = b"\0"
        elif cmd == CLEAR:
            self.persisted.pop(entry.full_name, None)
            tail = b"\0"
        else:  # GET_STATE: stored?, default[, stored value]
            stored = self.persisted.get(entry.full_name)
            tail = bytes((0 if stored is None else 1,)) + self.pack(entry, entry.default)
            if stored is not None:
                tail += self.pack(entry, stored)
        self.send(crtp.PARAM, MISC, head + tail)

    def _set_by_name(self, data: bytes, now_ms: int) -> None:
        parts = data[1:].split(b"\0", 2)
        if len(parts) < 3 or not parts[2]:
            self.console.drop("param set-by-name without group, name and type", now_ms)  # nzero < 2
            return
        group, name, rest = parts
        full = f"{group.decode('latin-1')}.{name.decode('latin-1')}"
        index = self.by_name.get(full)
        if index is None:
            result = errno.ENOENT
            self.console.note_once(f"unknown:{full}", f"param {full}: no such parameter (refused)", now_ms)
        else:
            entry = self.entries[index]
            result = errno.EINVAL if rest[0] != PARAM_TYPES[entry.ctype] else 0
            result = errno.EACCES if result == 0 and entry.readonly else result
            if result == 0:
                self.write(entry, rest[1:], now_ms)
        self.send(crtp.PARAM, MISC, bytes((SET_BY_NAME,)) + group + b"\0" + name + b"\0" + bytes((result,)))
