"""The log port (port 5): TOC, blocks and the periodic data packets, as log.c does them.

Facts (crtp_log.md, log.c of the release): channel 0 TOC (GET_ITEM_V2 2 -> [2, id16, type, group\\0,
name\\0], out of range -> [2]; GET_INFO_V2 3 -> [3, count16, crc32, LOG_MAX_BLOCKS 16, LOG_MAX_OPS 128]);
channel 1 control, every answer [cmd, block id, result]: DELETE 2, START 3 (period in 10 ms units), STOP 4,
RESET 5, CREATE_V2 6 and APPEND_V2 7 (entries of fetch type byte + variable id16), START_V2 8 (period in ms,
2026.08 only), an unknown command ENOEXEC. Errors: EEXIST (block id in use), ENOMEM (16 blocks, 128
variables), ENOENT (no such block or variable), E2BIG (more than 26 bytes of values in a block; the
variables appended before the one that does not fit stay). A period of 0 sends the block once. Channel 2
data: [block id, timestamp ms as uint24 little-endian, values]. A value is read as its stored type and sent
as the fetch type the client asked for (a float as an integer truncates, an integer as float converts,
FP16 is IEEE half). Raw memory addresses (id 0xFFFF) cannot be read here: ENOENT.

Timers: a started block first sends one period after the start command, then every period, on the simulated
clock; the timestamp is the simulated time since the server started.
"""

from __future__ import annotations

import errno
import math
import struct
from collections.abc import Callable
from dataclasses import dataclass, field

from . import crtp
from .console import Console
from .tables import LOG_STRUCT, LOG_TYPES, LogEntry, log_table, toc_crc
from .vehicle import Vehicle

TOC, CONTROL, DATA = 0, 1, 2
GET_ITEM_V2, GET_INFO_V2 = 2, 3
DELETE, START, STOP, RESET, CREATE_V2, APPEND_V2, START_V2 = 2, 3, 4, 5, 6, 7, 8
MAX_BLOCKS, MAX_OPS, MAX_LEN = 16, 128, 26
TYPE_SIZE = {code: struct.calcsize(fmt) for code, fmt in LOG_STRUCT.items()}
FLOAT, FP16 = LOG_TYPES["float"], LOG_TYPES["FP16"]


@dataclass
class Block:
    ident: int
    ops: list[tuple[LogEntry, int]] = field(default_factory=list)  # (variable, fetch type)
    period_ms: int = 0
    next_ms: int | None = None  # next send time when running

    @property
    def length(self) -> int:
        return sum(TYPE_SIZE[t] for _, t in self.ops)


class LogService:
    def __init__(self, vehicle: Vehicle, send: Callable[[int, int, bytes], None], console: Console) -> None:
        self.vehicle, self.send, self.console = vehicle, send, console
        self.entries = log_table(vehicle.release)
        self.crc = toc_crc([(e.type_code, e.group, e.name) for e in self.entries])
        self.blocks: dict[int, Block] = {}
        self.start_v2 = vehicle.release != "2023.11"

    @property
    def ops_used(self) -> int:
        return sum(len(b.ops) for b in self.blocks.values())

    def reset(self) -> None:
        self.blocks.clear()

    # -- packets -------------------------------------------------------------------------------------------

    def handle(self, pk: crtp.Packet, now_ms: int) -> None:
        if not pk.data:
            self.console.drop(f"empty log packet on channel {pk.channel}", now_ms)
        elif pk.channel == TOC:
            self._toc(pk.data, now_ms)
        elif pk.channel == CONTROL:
            self._control(pk.data, now_ms)
        else:
            self.console.drop(f"log packet on channel {pk.channel}", now_ms)

    def _toc(self, data: bytes, now_ms: int) -> None:
        if data[0] == GET_INFO_V2:
            info = struct.pack("<BHIBB", GET_INFO_V2, len(self.entries), self.crc, MAX_BLOCKS, MAX_OPS)
            self.send(crtp.LOG, TOC, info)
        elif data[0] == GET_ITEM_V2 and len(data) >= 3:
            (ident,) = struct.unpack_from("<H", data, 1)
            if ident >= len(self.entries):
                self.send(crtp.LOG, TOC, bytes((GET_ITEM_V2,)))
                return
            e = self.entries[ident]
            names = e.group.encode() + b"\0" + e.name.encode() + b"\0"
            self.send(crtp.LOG, TOC, struct.pack("<BHB", GET_ITEM_V2, ident, e.type_code) + names)
        elif data[0] == GET_ITEM_V2:
            self.console.drop("log TOC item request without its id", now_ms)
        else:
            self.console.drop(f"log TOC command {data[0]} (this firmware answers 2 and 3)", now_ms)

    def _control(self, data: bytes, now_ms: int) -> None:
        cmd = data[0]
        block_id = data[1] if len(data) > 1 else 0
        if cmd == RESET:
            self.reset()
            result = 0
        elif len(data) < 2:
            self.console.drop(f"log control command {cmd} without a block id", now_ms)
            return
        elif cmd == CREATE_V2:
            result = self._create(block_id, data[2:])
        elif cmd == APPEND_V2:
            result = self._append(block_id, data[2:])
        elif cmd == DELETE:
            result = errno.ENOENT if self.blocks.pop(block_id, None) is None else 0
        elif cmd == START and len(data) >= 3:
            result = self._start(block_id, data[2] * 10, now_ms)
        elif cmd == START_V2 and self.start_v2 and len(data) >= 4:
            result = self._start(block_id, struct.unpack_from("<H", data, 2)[0], now_ms)
        elif cmd == STOP:
            block = self.blocks.get(block_id)
            result = errno.ENOENT if block is None else 0
            if block is not None:
                block.next_ms = None
        elif cmd in (START, START_V2) and (cmd == START or self.start_v2):
            self.console.drop(f"log start command {cmd} without its period", now_ms)
            return
        else:
            result = errno.ENOEXEC
        self.send(crtp.LOG, CONTROL, bytes((cmd, block_id, result)))

    def _create(self, block_id: int, settings: bytes) -> int:
        if block_id in self.blocks:
            return errno.EEXIST
        if len(self.blocks) >= MAX_BLOCKS:
            return errno.ENOMEM
        self.blocks[block_id] = Block(block_id)
        return self._append(block_id, settings)

    def _append(self, block_id: int, settings: bytes) -> int:
        block = self.blocks.get(block_id)
        if block is None:
            return errno.ENOENT
        for i in range(len(settings) // 3):
            type_byte, ident = struct.unpack_from("<BH", settings, 3 * i)
            fetch = type_byte & 0x0F
            if fetch not in TYPE_SIZE:
                return errno.EINVAL  # the firmware would index its type table out of bounds
            if block.length + TYPE_SIZE[fetch] > MAX_LEN:
                return errno.E2BIG
            if self.ops_used >= MAX_OPS:
                return errno.ENOMEM
            if ident >= len(self.entries):
                return errno.ENOENT  # also raw memory (0xFFFF): no memory to read here
            block.ops.append((self.entries[ident], fetch))
        return 0

    def _start(self, block_id: int, period_ms: int, now_ms: int) -> int:
        block = self.blocks.get(block_id)
        if block is None:
            return errno.ENOENT
        if period_ms > 0:
            block.period_ms = period_ms
            block.next_ms = now_ms + period_ms
        else:
            self._send_block(block, now_ms)
        return 0

    # -- data ----------------------------------------------------------------------------------------------

    def tick(self, now_ms: int) -> None:
        """Send every running block whose time has come (called once per simulated millisecond)."""
        for block in self.blocks.values():
            if block.next_ms is not None and block.next_ms <= now_ms:
                block.next_ms += block.period_ms
                self._send_block(block, now_ms)

    def _send_block(self, block: Block, now_ms: int) -> None:
        ts = now_ms & 0xFFFFFF
        out = bytearray((block.ident, ts & 0xFF, (ts >> 8) & 0xFF, ts >> 16))
        vehicle = self.vehicle
        for entry, fetch in block.ops:
            out += encode_value(entry.get(vehicle), entry.type_code, fetch)
        self.send(crtp.LOG, DATA, bytes(out))


def encode_value(value: float, stored: int, fetch: int) -> bytes:
    """A variable's bytes as logRunBlock makes them: read as the stored type, sent as the fetch type."""
    if stored == FLOAT:
        value = struct.unpack("<f", struct.pack("<f", value))[0]  # the stored float32
        as_int = int(value) if math.isfinite(value) else 0  # C's float -> int (truncation)
    else:
        as_int = int(value)
        value = float(as_int)
    if fetch == FLOAT:
        return struct.pack("<f", value)
    if fetch == FP16:
        try:
            return struct.pack("<e", value)
        except OverflowError:
            return struct.pack("<e", math.copysign(math.inf, value))
    size = TYPE_SIZE[fetch]
    return (as_int & ((1 << (8 * size)) - 1)).to_bytes(size, "little")
