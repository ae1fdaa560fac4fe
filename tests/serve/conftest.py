"""Fixtures for the served twin: a raw CRTP client for the fast tests (the server's clock stepped by hand) and
a real-time server in a thread for the tests that fly cflib itself."""

from __future__ import annotations

import socket
import sys

import pytest

from harness.serve import Server

# Ports away from 19850..19859, so that a `cfsim serve` running on this machine does not answer the tests.
TEST_PORT = 19910


class RawClient:
    """A UDP client that speaks CRTP bytes to one served vehicle."""

    def __init__(self, server: Server, index: int = 0) -> None:
        self.server = server
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.connect((server.host, server.port + index))
        self.sock.settimeout(0.0)

    def send_raw(self, datagram: bytes) -> None:
        self.sock.send(datagram)

    def send(self, port: int, channel: int, data: bytes = b"") -> None:
        self.sock.send(bytes(((port << 4) | 0x0C | channel,)) + data)

    def packets(self) -> list[tuple[int, int, bytes]]:
        """Every datagram waiting, as (port, channel, payload)."""
        out = []
        while True:
            try:
                d = self.sock.recv(64)
            except (BlockingIOError, InterruptedError):
                return out
            out.append((d[0] >> 4, d[0] & 3, d[1:]))

    def ask(self, port: int, channel: int, data: bytes = b"", ms: int = 1) -> list[tuple[int, int, bytes]]:
        """Send, let the server tick, return the answers (console text left out)."""
        self.send(port, channel, data)
        self.server.step(ms)
        return [p for p in self.packets() if p[0] != 0]

    def close(self) -> None:
        self.sock.close()


@pytest.fixture
def stepped():
    """A one-vehicle 2026.08 server whose clock the test steps, and a raw client (already greeted)."""
    server = Server(1, port=TEST_PORT, release="2026.08").start()
    client = RawClient(server)
    client.ask(15, 3)  # nothing: a first packet makes the client known
    client.send(15, 1, b"\0")
    server.step(1)
    client.packets()
    yield server, client
    client.close()
    server.close()


@pytest.fixture
def realtime():
    """A factory of real-time servers in a thread (cflib's calls block on the wall clock)."""
    servers = []
    previous = sys.getswitchinterval()
    sys.setswitchinterval(0.0005)  # the server thread ticks every ms; the default 5 ms GIL slice starves it

    def make(count: int = 1, port: int = TEST_PORT, speed: float = 1.0, **options) -> Server:
        server = Server(count, port=port, **options)
        server.start_thread(speed)
        servers.append(server)
        return server

    yield make
    for server in servers:
        server.close()
    sys.setswitchinterval(previous)
