"""CRTP, the Crazyflie's packet protocol, as the UDP link carries it: one packet per datagram.

Facts (the firmware's CRTP documentation, src/modules/interface/crtp.h, and cflib's crtp/crtpstack.py and
crtp/udpdriver.py): a packet is one header byte, `port << 4 | link bits << 2 | channel`, then 0 to 30 payload
bytes. cflib sets the two link bits (0x0C) on every packet it sends; the firmware ignores them, and so does
this server. The null packet is header 0xFF (port 15, channel 3); cflib's UDP scan sends one and lists a port
that answers with any packet.
"""

from __future__ import annotations

from typing import NamedTuple

MAX_DATA = 30  # CRTP_MAX_DATA_SIZE

# Ports (crtp.h, CRTPPort in cflib)
CONSOLE = 0x0
PARAM = 0x2
COMMANDER = 0x3
MEM = 0x4
LOG = 0x5
LOCALIZATION = 0x6
COMMANDER_GENERIC = 0x7
SETPOINT_HL = 0x8
SUPERVISOR = 0x9
PLATFORM = 0xD
LINK = 0xF

PORT_NAMES = {
    CONSOLE: "console", PARAM: "param", COMMANDER: "commander", MEM: "mem", LOG: "log",
    LOCALIZATION: "localization", COMMANDER_GENERIC: "generic commander", SETPOINT_HL: "high-level commander",
    SUPERVISOR: "supervisor", PLATFORM: "platform", LINK: "link",
}  # fmt: skip

NULL_HEADER = 0xFF


class Packet(NamedTuple):
    port: int
    channel: int
    data: bytes


def header(port: int, channel: int) -> int:
    """The header byte the firmware sends (CRTP_HEADER: port, channel, and the link bits cflib expects)."""
    return ((port & 0x0F) << 4) | 0x0C | (channel & 0x03)


def parse(datagram: bytes) -> Packet | None:
    """A datagram as a packet; None when it cannot be one (empty, or more than 30 payload bytes)."""
    if not datagram or len(datagram) > MAX_DATA + 1:
        return None
    h = datagram[0]
    return Packet((h >> 4) & 0x0F, h & 0x03, bytes(datagram[1:]))


def encode(port: int, channel: int, data: bytes) -> bytes:
    if len(data) > MAX_DATA:
        raise ValueError(f"CRTP payload of {len(data)} bytes exceeds {MAX_DATA}")
    return bytes((header(port, channel),)) + data
