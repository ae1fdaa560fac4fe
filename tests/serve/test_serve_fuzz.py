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


def _hover(server: Server) -> None:
    for v in server.vehicles:
        v.fly_to(v.start[0], v.start[1], 0.5, 0.0)


def _fuzz_packets(rng: random.Random, n: int) -> list[bytes]:
    out = []
    for _ in range(n):
        kind = rng.randrange(4)
        if kind == 0:  # random bytes, any length (0 and > 31 are not packets at all)
            out.append(bytes(rng.randrange(256) for _ in range(rng.randrange(40))))
        elif kind == 1:  # a valid packet cut short
            port, ch, data = rng.choice(VALID)
            out.append(bytes(((port << 4) | 0x0C | ch,)) + data[: rng.randrange(len(data) + 1)])
        elif kind == 2:  # a valid packet on an unknown port or channel
            _, _, data = rng.choice(VALID)
            out.append(bytes(((rng.choice((1, 10, 11, 12, 14)) << 4) | rng.randrange(4),)) + data)
        else:  # a valid header with random payload (out-of-range ids, types, values)
            port, ch, data = rng.choice(VALID)
            noise = bytes(rng.randrange(256) for _ in range(len(data)))
            out.append(bytes(((port << 4) | 0x0C | ch,)) + noise)
    return out


def test_fuzz_leaves_the_server_flying_and_the_other_vehicle_untouched():
    rng = random.Random(20261222)
    server = Server(2, port=TEST_PORT).start()
    alone = Server(1, port=TEST_PORT + 5, starts=[server.vehicles[1].start]).start()
    client = RawClient(server, 0)
    try:
        _hover(server)
        _hover(alone)
        server.step(2000)
        alone.step(2000)
        packets = _fuzz_packets(rng, 5000)
        for k in range(0, len(packets), 50):  # 50 datagrams a millisecond
            for datagram in packets[k : k + 50]:
                client.send_raw(datagram)
            server.step(1)
            alone.step(1)
            client.packets()
        client.send(7, 0, struct.pack("<Bffff", 7, 0.0, 0.0, 0.5, 0.0))  # back to a hover
        server.step(3000)
        alone.step(3000)
        fuzzed, other = server.vehicles
        assert not fuzzed.stopped and not other.stopped
        assert fuzzed.plant.z > 0.2  # still in the air
        # the untouched vehicle flies bit for bit as the same vehicle served alone
        assert (other.plant.x, other.plant.y, other.plant.z, other.plant.yaw) == (
            alone.vehicles[0].plant.x, alone.vehicles[0].plant.y, alone.vehicles[0].plant.z,
            alone.vehicles[0].plant.yaw,
        )  # fmt: skip
        # the server still answers
        client.packets()
        assert client.ask(15, 0, b"ping") == [(15, 0, b"ping")]
        console = server.endpoints[0].console
        assert sum(console.dropped.values()) > 100
        # reasons that differ in their numbers only share a report, said at most once per simulated second
        seconds = server.now_ms / REPORT_EVERY_MS
        drop_lines = [line for line in console.lines if line.startswith("dropped ")]
        kinds = Counter(re.sub(r"\d+", "#", line.partition("the last: ")[2]) for line in drop_lines)
        assert kinds and max(kinds.values()) <= seconds + 1
        assert len(drop_lines) < len(packets) / 20  # the console is not flooded
        assert not server.endpoints[1].console.dropped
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
        server.step(10)  # ten ticks, however many datagrams wait
        assert server.now_ms == 10
        server.step(2000)
        assert server.endpoints[0].received >= 640  # at least 64 a tick were handled
        assert server.vehicles[0].plant.z > 0.3
    finally:
        client.close()
        server.close()


def test_values_that_cannot_be_flown_are_refused_with_a_note():
    server = Server(1, port=TEST_PORT).start()
    client = RawClient(server)
    try:
        _hover(server)
        server.step(2000)
        client.send(7, 0, struct.pack("<Bffff", 7, float("nan"), 0.0, 0.5, 0.0))
        client.send(7, 0, struct.pack("<Bffff", 7, float("inf"), 0.0, 0.5, 0.0))
        client.send(2, 2, b"\x00\x00" + struct.pack("<f", float("nan")))  # pid_attitude.roll_kp = NaN
        server.step(1000)
        vehicle = server.vehicles[0]
        assert not vehicle.stopped and abs(vehicle.plant.z - 0.5) < 0.1
        assert vehicle.controller.params["pid_attitude.roll_kp"] == 6.0  # the default stays in force
        text = "\n".join(server.endpoints[0].console.lines)
        assert "not finite" in text and "refused" in text
    finally:
        client.close()
        server.close()
