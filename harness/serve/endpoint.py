"""One served Crazyflie as a client sees it: the vehicle behind its CRTP services.

The small services are here; parameters, logging and setpoints have their own modules. Facts, per service:
- link (port 15; crtp_link.md, crtpservice.c): channel 0 echo (the packet back unaltered), 1 source (30
  bytes, "Bitcraze Crazyflie" then zeros: what cflib checks before asking the protocol version), 2 sink
  (dropped), 3 null packets. The firmware drops null packets; over the radio the acknowledgement answers
  them. The UDP link has no acknowledgement, so a null packet is answered with a null packet: that is what
  cflib's UDP scan waits for;
- platform (port 13; crtp_platform.md, platformservice.c): channel 0 commands echoed after they act
  (continuous wave 0; arm 1 answered [1, success, is armed], from the twin's supervisor; from protocol 12
  recover 2 answered [2, success, not crashed] and user notification 3 answered empty); channel 1
  version: protocol version 0 -> [0, int32], firmware version 1 -> [1, release string],
  device type 2 -> [2, "Crazyflie 2.1"]; channel 2 is the app channel (no app here);
- memory (port 4; crtp_mem.md, crtp_mem.c): no memories: GET_NBR_OF_MEMS 1 -> [1, 0]; GET_MEM_INFO 2 ->
  [2, id] (the invalid-id answer); reads and writes -> [id, address, EIO];
- localization (port 6; crtp_localization_service.c): external position (channel 0) and the generic
  channel's pose packets are accepted with a note (the twin flies on the true state, there is no
  estimator); the generic channel's emergency stop (type 3) and its watchdog (type 4) go to the supervisor;
- supervisor (port 9, from protocol 12; crtp_supervisor.c): info requests answered with the twin
  supervisor's info bitfield (GET_STATE_BITFIELD 0x0C -> [0x8C, uint16]; 0x01..0x0B one bit each),
  commands arm 1 and recover 2 answered [0x80 | cmd, success, state], emergency stop 3 and its watchdog 4
  passed to the supervisor.
A client is the address of the last non-null packet; the firmware's radio link counts as connected while a
packet arrived in the last RADIO_ACTIVITY_TIMEOUT_MS (1000 ms, the default configuration): after that, as
logRunBlock does, the log blocks are reset.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any

from . import crtp
from .commanding import TwinCommander
from .console import Console
from .log_service import LogService
from .param_service import ParamService
from .setpoint_service import SetpointService
from .vehicle import Vehicle

PROTOCOL_VERSION = {"2023.11": 7, "2026.08": 12}  # CRTP_PROTOCOL_VERSION (crtp.h) of each release
DEVICE_TYPE_NAME = "Crazyflie 2.1"  # platform_cf2.c, deviceTypeName of CF21
LINK_TIMEOUT_MS = 1000
SOURCE_TEXT = b"Bitcraze Crazyflie"
EIO = 5


class Endpoint:
    def __init__(
        self,
        index: int,
        vehicle: Vehicle,
        send_datagram: Callable[[bytes, Any], None],
        *,
        command_log: Callable[[int, crtp.Packet], None] | None = None,
    ) -> None:
        self.index, self.vehicle = index, vehicle
        self._send_datagram = send_datagram
        self.client: Any = None
        self.last_rx_ms: int | None = None
        self.protocol = PROTOCOL_VERSION.get(vehicle.release, 12)
        self.console = Console(f"cf{index}", self.send)
        self.params = ParamService(vehicle, self.send, self.console, self.protocol)
        self.log = LogService(vehicle, self.send, self.console)
        self.commander = TwinCommander(vehicle, self.console)
        self.setpoints = SetpointService(vehicle.release, self.commander, self.console)
        self.command_log = command_log
        self.received = 0
        self._stop_reported = False
        self._handlers = {
            crtp.LINK: self._link,
            crtp.PLATFORM: self._platform,
            crtp.PARAM: self.params.handle,
            crtp.LOG: self.log.handle,
            crtp.MEM: self._mem,
            crtp.COMMANDER: self.setpoints.handle,
            crtp.COMMANDER_GENERIC: self.setpoints.handle,
            crtp.SETPOINT_HL: self.setpoints.handle,
            crtp.LOCALIZATION: self._localization,
        }
        if self.protocol >= 12:
            self._handlers[crtp.SUPERVISOR] = self._supervisor

    # -- sending -------------------------------------------------------------------------------------------

    def send(self, port: int, channel: int, data: bytes) -> None:
        if self.client is not None:
            self._send_datagram(crtp.encode(port, channel, data), self.client)

    def greeting(self) -> list[str]:
        v = self.vehicle
        return [
            f"cfsim serve: simulated Crazyflie 2.1 number {self.index}",
            f"firmware twin of release {v.release}, plant preset {v.preset}",
        ]

    # -- receiving -----------------------------------------------------------------------------------------

    def receive(self, datagram: bytes, address: Any, now_ms: int) -> None:
        """Handle one datagram; never raises for what a client sends."""
        if datagram[:1] == b"\xff" and len(datagram) <= 1 + crtp.MAX_DATA:
            self._send_datagram(b"\xff", address)  # a null packet: answered, the client is not changed
            return
        pk = crtp.parse(datagram)
        if pk is None:
            self.console.drop(f"datagram of {len(datagram)} bytes (1 to 31 make a packet)", now_ms)
            return
        if address != self.client:
            self.client = address
            for line in self.greeting():
                self.console.say(line)
        self.last_rx_ms = now_ms
        self.received += 1
        if self.command_log is not None:
            self.command_log(now_ms, pk)
        handler = self._handlers.get(pk.port)
        if handler is None:
            name = crtp.PORT_NAMES.get(pk.port, "unknown")
            self.console.drop(f"port {pk.port} ({name}) not served", now_ms)
            return
        try:
            handler(pk, now_ms)
        except Exception as exc:  # a decoding slip must not stop the server: say what was dropped
            self.console.drop(f"port {pk.port} channel {pk.channel}: {type(exc).__name__}: {exc}", now_ms)

    def tick(self, now_ms: int) -> None:
        """One simulated millisecond: the vehicle's tick, then the log timers and the link watch."""
        self.vehicle.tick()
        if self.vehicle.stopped and not self._stop_reported:
            self._stop_reported = True
            self.console.say(f"{self.vehicle.stopped}; this vehicle is stopped (restart the server)")
        if self.log.blocks:
            if self.last_rx_ms is not None and now_ms - self.last_rx_ms >= LINK_TIMEOUT_MS:
                self.console.say("link lost: no packet for 1 s, log blocks reset")
                self.log.reset()
            else:
                self.log.tick(now_ms)

    # -- small services ------------------------------------------------------------------------------------

    def _link(self, pk: crtp.Packet, now_ms: int) -> None:
        if pk.channel == 0:
            self.send(crtp.LINK, 0, pk.data)
        elif pk.channel == 1:
            self.send(crtp.LINK, 1, SOURCE_TEXT.ljust(crtp.MAX_DATA, b"\0"))
        # channel 2 sink: dropped, as the firmware drops it; channel 3 null packets were answered above

    def _platform(self, pk: crtp.Packet, now_ms: int) -> None:
        data = pk.data
        if not data:
            self.console.drop(f"empty platform packet on channel {pk.channel}", now_ms)
        elif pk.channel == 0:
            cmd = data[0]
            if cmd == 1:  # arm (deprecated on this port from protocol 12); no argument: a query
                ok, armed = self.commander.arm(bool(data[1])) if len(data) >= 2 else (False, None)
                armed = self.commander.supervisor.is_armed() if armed is None else armed
                self.send(crtp.PLATFORM, 0, bytes((1, int(ok), int(armed))))
            elif cmd == 2 and self.protocol >= 12:  # recover, 2026.08 only
                ok, recovered = self.commander.recover()
                self.send(crtp.PLATFORM, 0, bytes((2, int(ok), int(recovered))))
            elif cmd == 3 and self.protocol >= 12:
                self.send(crtp.PLATFORM, 0, b"")
            else:
                self.send(crtp.PLATFORM, 0, data)
        elif pk.channel == 1:
            if data[0] == 0:
                self.send(crtp.PLATFORM, 1, struct.pack("<Bi", 0, self.protocol))
            elif data[0] == 1:
                self.send(crtp.PLATFORM, 1, b"\x01" + self.vehicle.release.encode())
            elif data[0] == 2:
                self.send(crtp.PLATFORM, 1, b"\x02" + DEVICE_TYPE_NAME.encode())
        elif pk.channel == 2:
            self.console.note_once("appchannel", "app channel packet: no app runs here, dropped", now_ms)

    def _mem(self, pk: crtp.Packet, now_ms: int) -> None:
        data = pk.data
        if pk.channel == 0 and data[:1] == b"\x01":
            self.send(crtp.MEM, 0, b"\x01\x00")
        elif pk.channel == 0 and len(data) >= 2 and data[0] == 2:
            self.send(crtp.MEM, 0, data[:2])
        elif pk.channel in (1, 2) and len(data) >= 5:
            self.send(crtp.MEM, pk.channel, data[:5] + bytes((EIO,)))
        else:
            self.console.drop(f"memory packet on channel {pk.channel} of {len(data)} bytes", now_ms)

    def _localization(self, pk: crtp.Packet, now_ms: int) -> None:
        if pk.channel == 1 and pk.data[:1] == b"\x03":
            self.commander.emergency_stop("localization", now_ms)
            return
        if pk.channel == 1 and pk.data[:1] == b"\x04":
            self.commander.emergency_stop_watchdog(now_ms)
            return
        self.console.note_once(
            "localization",
            "localization packets accepted: no estimator here, the twin flies on the true state",
            now_ms,
        )

    def _supervisor(self, pk: crtp.Packet, now_ms: int) -> None:
        data = pk.data
        if not data:
            self.console.drop("empty supervisor packet", now_ms)
            return
        cmd = data[0]
        bits = self.vehicle.supervisor_bits()
        if pk.channel == 0:
            if cmd == 0x0C:
                self.send(crtp.SUPERVISOR, 0, struct.pack("<BH", 0x80 | cmd, bits))
            elif 1 <= cmd <= 0x0B:
                self.send(crtp.SUPERVISOR, 0, bytes((0x80 | cmd, (bits >> (cmd - 1)) & 1)))
        elif pk.channel == 1:
            if cmd == 1 and len(data) >= 2:
                ok, armed = self.commander.arm(bool(data[1]))
                self.send(crtp.SUPERVISOR, 1, bytes((0x81, int(ok), int(armed))))
            elif cmd == 2:
                ok, recovered = self.commander.recover()
                self.send(crtp.SUPERVISOR, 1, bytes((0x82, int(ok), int(recovered))))
            elif cmd == 3:
                self.commander.emergency_stop("supervisor", now_ms)
            elif cmd == 4:
                self.commander.emergency_stop_watchdog(now_ms)
