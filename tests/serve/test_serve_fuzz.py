"""Bad input: random bytes, truncated packets, unknown ports and channels, out-of-range values and floods.

What must hold (the issue's bad-input rules): the server never raises, keeps ticking and answering, a vehicle
that received nothing flies exactly as it would alone (bit for bit), the fuzzed vehicle keeps flying, every
drop is counted by reason, and the console reports each reason at most once per simulated second.
"""

from __future__ import annotations

import random
import re
import struct
from collections import Counter

from conftest import TEST_PORT, RawClient

from harness.serve import Server
from harness.serve.console import REPORT_EVERY_MS

VALID = [
    (15, 0, struct.pack("<Bd", 0, 1.0)),
    (13, 1, b"\x00"),
    (2, 0, b"\x03"),
    (2, 0, b"\x02\x01\x00"),
    (2, 1, b"\x00\x00"),
    (2, 2, b"\x00\x00" + struct.pack("<f", 6.0)),
    (2, 3, b"\x00pid_rate\x00roll_kp\x00\x06" + struct.pack("<f", 250.0)),
    (5, 0, b"\x03"),
    (5, 1, b"\x06\x01\x07\x00\x00"),
    (5, 1, b"\x03\x01\x0a"),
    (4, 0, b"\x01"),
    (7, 0, struct.pack("<Bffff", 7, 0.0, 0.0, 0.5, 0.0)),
    (7, 1, struct.pack("<BI", 0, 0)),
    (3, 0, struct.pack("<fffH", 0.0, 0.0, 0.0, 0)),
    (8, 0, struct.pack("<BBff?f", 7, 0, 0.5, 0.0, False, 2.0)),
    (6, 0, struct.pack("<fff", 0.0, 0.0, 0.5)),
    (9, 0, b"\x0c"),
]


SETPOINT_PORTS = (3, 7, 8)


def _hold(server: Server, ms: int, z: float = 0.5) -> None:
    """Stream a hover setpoint every 20 ms for ms simulated milliseconds, as a script does (the supervisor
    levels a vehicle out 500 ms after its last setpoint and locks it after 2000 ms)."""
    for _ in range(ms // 20):
        for v in server.vehicles:
            v.fly_to(v.start[0], v.start[1], z, 0.0)
        server.step(20)


def _stops(datagram: bytes) -> bool:
    """An emergency stop or its watchdog (localization generic type 3/4, supervisor command 3/4)."""
    port, ch = datagram[0] >> 4, datagram[0] & 3
    return port in (6, 9) and ch == 1 and datagram[1:2] in (b"\x03", b"\x04")


def _garbage(rng: random.Random, n: int) -> list[bytes]:
    """Datagrams no firmware could act on as a command: random bytes, valid packets cut short or sent to
    an unknown port or channel, valid headers with random payloads, but never an acceptable setpoint or an
    emergency stop (those are commands, tested below)."""
    out: list[bytes] = []
    while len(out) < n:
        kind = rng.randrange(4)
        if kind == 0:  # random bytes, any length (0 and > 31 are not packets at all)
            d = bytes(rng.randrange(256) for _ in range(rng.randrange(40)))
        elif kind == 1:  # a valid packet cut short
            port, ch, data = rng.choice(VALID)
            d = bytes(((port << 4) | 0x0C | ch,)) + data[: rng.randrange(len(data))]
        elif kind == 2:  # a valid payload on an unknown port
            _, _, data = rng.choice(VALID)
            d = bytes(((rng.choice((1, 10, 11, 12, 14)) << 4) | rng.randrange(4),)) + data
        else:  # a valid header with random payload (out-of-range ids, types, values)
            port, ch, data = rng.choice(VALID)
            d = bytes(((port << 4) | 0x0C | ch,)) + bytes(rng.randrange(256) for _ in range(len(data)))
        if d and kind != 1 and (d[0] >> 4 in SETPOINT_PORTS or _stops(d)):
            continue
        out.append(d)
    return out


def _random_setpoints(rng: random.Random, n: int) -> list[bytes]:
    """Setpoint packets of the right sizes with random bytes: random modes, values and commands."""
    out = []
    for _ in range(n):
        port, size = rng.choice(((3, 14), (7, 17), (7, 1), (7, 19), (8, 18), (8, 19), (8, 2), (8, 27)))
        body = bytes(rng.randrange(256) for _ in range(size))
        if port == 7:
            body = bytes((rng.randrange(13),)) + body[1:]
        elif port == 8:
            body = bytes((rng.randrange(15),)) + body[1:]
        out.append(bytes(((port << 4) | 0x0C,)) + body)
    return out


def _pose(v) -> tuple[float, ...]:
    p = v.plant
    return (p.x, p.y, p.z, p.vx, p.vy, p.vz, p.roll, p.pitch, p.yaw)


def test_garbage_changes_nothing_and_the_console_is_not_flooded():
    rng = random.Random(20261222)
    server = Server(2, port=TEST_PORT).start()
    alone = Server(1, port=TEST_PORT + 5).start()
    client = RawClient(server, 0)
    try:
        for s in (server, alone):
            _hold(s, 2000)
        packets = _garbage(rng, 5000)
        for k in range(0, len(packets), 100):  # 100 datagrams per 20 ms
            for datagram in packets[k : k + 100]:
                client.send_raw(datagram)
            _hold(server, 20)
            _hold(alone, 20)
            client.packets()
        for s in (server, alone):
            _hold(s, 1000)
        fuzzed, other = server.vehicles
        assert not fuzzed.stopped and not other.stopped
        # nothing in the garbage was a command: the fuzzed vehicle flies bit for bit as one served alone
        assert _pose(fuzzed) == _pose(alone.vehicles[0])
        assert fuzzed.controller.supervisor.state_name == "Flying"
        client.packets()
        assert client.ask(15, 0, b"ping") == [(15, 0, b"ping")]  # the server still answers
        console = server.endpoints[0].console
        assert sum(console.dropped.values()) > 1000
        # reasons that differ in their numbers only share a report, said at most once per simulated second
        seconds = server.now_ms / REPORT_EVERY_MS
        drop_lines = [line for line in console.lines if line.startswith("dropped ")]
        kinds = Counter(re.sub(r"\d+", "#", line.partition("the last: ")[2]) for line in drop_lines)
        assert kinds and max(kinds.values()) <= seconds + 1
        assert len(drop_lines) < len(packets) / 20
        assert not server.endpoints[1].console.dropped
    finally:
        client.close()
        server.close()
        alone.close()


def test_random_setpoints_never_stop_the_server_or_the_other_vehicle():
    rng = random.Random(7)
    server = Server(2, port=TEST_PORT).start()
    alone = Server(1, port=TEST_PORT + 5, starts=[server.vehicles[1].start]).start()
    client = RawClient(server, 0)
    try:
        for s in (server, alone):
            _hold(s, 1000)
        for datagram in _random_setpoints(rng, 3000):
            client.send_raw(datagram)
            server.step(1)
            alone.step(1)
            client.packets()
        fuzzed = server.vehicles[0]
        # whatever it was told, the fuzzed vehicle ran without a model error (it may have been told to land,
        # or flipped and been locked by its supervisor, as a Crazyflie would)
        assert "model raised" not in fuzzed.stopped
        assert _pose(server.vehicles[1]) == _pose(alone.vehicles[0])  # untouched, bit for bit
        assert client.ask(15, 0, b"ping") == [(15, 0, b"ping")]
    finally:
        client.close()
        server.close()
        alone.close()


def test_a_setpoint_flood_does_not_stall_the_clock():
    server = Server(1, port=TEST_PORT).start()
    client = RawClient(server)
    try:
        for _ in range(3000):
            client.send(7, 0, struct.pack("<Bffff", 7, 0.0, 0.0, 0.5, 0.0))
        before = server.now_ms
        server.step(10)  # ten ticks, however many datagrams wait
        assert server.now_ms == before + 10
        for _ in range(100):
            client.send(7, 0, struct.pack("<Bffff", 7, 0.0, 0.0, 0.5, 0.0))
            server.step(20)
        assert server.endpoints[0].received >= 640  # 64 a tick were handled in the first ten ticks
        assert server.vehicles[0].plant.z > 0.3
    finally:
        client.close()
        server.close()


def test_values_that_cannot_be_flown_are_refused_with_a_note():
    server = Server(1, port=TEST_PORT).start()
    client = RawClient(server)
    try:
        _hold(server, 2000)
        client.send(7, 0, struct.pack("<Bffff", 7, float("nan"), 0.0, 0.5, 0.0))
        client.send(7, 0, struct.pack("<Bffff", 7, float("inf"), 0.0, 0.5, 0.0))
        client.send(2, 2, b"\x00\x00" + struct.pack("<f", float("nan")))  # pid_attitude.roll_kp = NaN
        _hold(server, 1000)
        vehicle = server.vehicles[0]
        assert not vehicle.stopped and abs(vehicle.plant.z - 0.5) < 0.1
        assert vehicle.controller.params["pid_attitude.roll_kp"] == 6.0  # the default stays in force
        text = "\n".join(server.endpoints[0].console.lines)
        assert "out of range" in text and "refused" in text
    finally:
        client.close()
        server.close()
