"""The server: N served Crazyflies on consecutive UDP ports of 127.0.0.1, one simulated clock.

The clock is an integer count of milliseconds since the vehicles were switched on (start() boots them for
BOOT_MS first). `step(n)` advances it by n ticks without sleeping: at each
tick, the datagrams waiting on every socket are handled first (their arrival time is the tick's time), then
every vehicle ticks and its log blocks that are due are sent. So a test can fly a minute of simulated time in
a few seconds. `run()` paces the same ticks to the wall clock (`speed` 2.0 runs twice as fast as real time)
and handles a datagram as soon as it arrives between ticks; `start_thread()` runs that in a thread, which is
what a cflib script needs (its calls block on real time).

Vehicles are independent: one that stops (divergence, model error) or a client that sends garbage affects
no other. Pacing statistics (how late each tick ran, the worst lag) are kept for the benchmark.
"""

from __future__ import annotations

import csv
import math
import selectors
import socket
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from harness.cosim.inprocess import _unit as column_unit
from harness.cosim.recorder import Recorder

from . import crtp
from .console import LOG
from .endpoint import Endpoint
from .vehicle import Vehicle

BASE_PORT = 19850  # cflib's UDP scan probes 19850..19859
MAX_VEHICLES = 10
HOST = "127.0.0.1"
# A Crazyflie has been on for a while when a client connects: the served ones boot for this long (simulated)
# before the sockets open, so that their supervisors are ready to fly (after 160 ms in 2026.08, 120 ms in
# 2023.11) and a script's first take-off is not refused as too early.
BOOT_MS = 1000
RESYNC_AFTER_S = 0.5  # a pacer this far behind stops trying to catch up and says so
# datagrams handled per socket between two ticks: a flooding client cannot stall the clock (the rest wait in
# the socket's buffer, and what overflows it is lost, as packets are lost over the radio)
MAX_PER_POLL = 64
QUIET_FLOATS = {"over": "ignore", "invalid": "ignore", "divide": "ignore"}
VIEW_EVERY_MS = 20  # the live view draws 50 Hz; a call per vehicle and tick would cost the models' spare
VIEW_PLANT = ("x", "y", "z", "roll", "pitch", "yaw", "vbat")


class Server:
    """N vehicles, their endpoints and sockets, and the clock."""

    def __init__(
        self,
        count: int = 1,
        *,
        port: int = BASE_PORT,
        release: str = "2026.08",
        preset: str = "best",
        controller_params: dict[str, float] | None = None,
        plant_params: dict[str, Any] | None = None,
        starts: list[tuple[float, float, float, float]] | None = None,
        record_dir: str | Path | None = None,
        host: str = HOST,
        first_index: int = 0,
        view: Any = None,
    ) -> None:
        if not 1 <= count <= MAX_VEHICLES:
            raise ValueError(f"--count must be 1..{MAX_VEHICLES}, got {count}")
        if not 1 <= port <= 65535 - count + 1:
            raise ValueError(f"port {port} leaves no room for {count} consecutive ports")
        if not host.startswith("127."):
            raise ValueError(f"the server listens on the loopback only, not on {host!r}")
        starts = starts or [(0.0, 0.0, 0.0, 0.0)] * count
        if len(starts) == 1 and count > 1:  # one start: the vehicles in a row along y, 0.5 m apart
            x, y, z, yaw = starts[0]
            starts = [(x, y + 0.5 * i, z, yaw) for i in range(count)]
        self.host, self.port, self.count, self.first_index = host, port, count, first_index
        self.now_ms = 0
        self.view = view  # a harness.view.live.LiveView (cfsim serve --view), or None
        self.record_dir = Path(record_dir) if record_dir is not None else None
        self._command_files: list[Any] = []
        self.vehicles: list[Vehicle] = []
        self.endpoints: list[Endpoint] = []
        self._sockets: list[socket.socket] = []
        self._selector: selectors.BaseSelector | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self.wall_start = time.perf_counter()
        self.lateness_s: list[float] = []  # per tick of run(): wall time past its due time
        self.keep_lateness = False
        self.resyncs = 0
        for i in range(count):
            vehicle = Vehicle(
                release=release, preset=preset, start=starts[i], controller_params=controller_params,
                plant_params=plant_params,
            )  # fmt: skip
            command_log = None
            number = first_index + i
            if self.record_dir is not None:
                vehicle.recorder = self._recorder(number, vehicle.record_columns)
                command_log = self._command_logger(number)
            self.vehicles.append(vehicle)
            self.endpoints.append(Endpoint(number, vehicle, self._sender(i), command_log=command_log))

    # -- recording -----------------------------------------------------------------------------------------

    def _recorder(self, i: int, columns: list[str]) -> Recorder:
        """cfsim run's CSV and sidecar: the same columns, units and 10 ms interval as an in-process run."""
        units = {"t_s": "s", **{n: column_unit(n) for n in columns}}
        return Recorder(["t_s", *columns], units, self.record_dir / f"vehicle{i}.csv")

    def _command_logger(self, i: int) -> Any:
        fh = (self.record_dir / f"vehicle{i}_commands.csv").open("w", newline="")
        self._command_files.append(fh)
        writer = csv.writer(fh)
        writer.writerow(["t_s", "port", "channel", "data_hex"])

        def log(now_ms: int, pk: crtp.Packet) -> None:
            writer.writerow([now_ms / 1000.0, pk.port, pk.channel, pk.data.hex()])

        return log

    # -- sockets -------------------------------------------------------------------------------------------

    def _sender(self, i: int) -> Any:
        def send(datagram: bytes, address: Any) -> None:
            try:
                self._sockets[i].sendto(datagram, address)
            except OSError as exc:  # a full buffer or a vanished client: the packet is lost, as over radio
                LOG.debug("cf%d: send to %s failed: %s", i, address, exc)

        return send

    def start(self) -> Server:
        """Boot the vehicles (BOOT_MS of simulated time) and bind the sockets; after that the clock moves in
        step() or run() only."""
        if self._sockets:
            return self
        if self.now_ms == 0:
            self.step(BOOT_MS)
        self._selector = selectors.DefaultSelector()
        try:
            for i in range(self.count):
                sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
                sock.bind((self.host, self.port + i))
                sock.setblocking(False)
                self._sockets.append(sock)
                self._selector.register(sock, selectors.EVENT_READ, i)
        except OSError as exc:
            self.close()
            where = f"udp://{self.host}:{self.port + len(self._sockets)}"
            raise OSError(f"cannot listen on {where}: {exc}") from None
        return self

    @property
    def uris(self) -> list[str]:
        return [f"udp://{self.host}:{self.port + i}" for i in range(self.count)]

    def poll(self) -> int:
        """Handle the datagrams waiting now (up to MAX_PER_POLL a socket); returns how many."""
        n = 0
        now = self.now_ms
        # one select for every socket: a failed recvfrom per socket and tick costs more than the models' spare
        for key, _ in self._selector.select(0):
            i = key.data
            sock, endpoint = self._sockets[i], self.endpoints[i]
            for _ in range(MAX_PER_POLL):
                try:
                    data, address = sock.recvfrom(2048)
                except (BlockingIOError, InterruptedError):
                    break
                except OSError:  # e.g. an ICMP error from an earlier send to a vanished client
                    continue
                endpoint.receive(data, address, now)
                n += 1
        return n

    # -- the clock -----------------------------------------------------------------------------------------

    def step(self, ms: int = 1) -> None:
        """Advance the simulated clock by ms ticks, handling datagrams before each tick; never sleeps."""
        # the twin's float32 may overflow to inf as the firmware's does (a planner fed extreme values):
        # numpy's warnings about it are not the user's business
        with self._lock, np.errstate(**QUIET_FLOATS):
            self._advance(ms)

    def _advance(self, ms: int) -> None:
        for _ in range(ms):
            if self._sockets:
                self.poll()
            now = self.now_ms
            for endpoint in self.endpoints:
                endpoint.tick(now)
            if self.view is not None and now % VIEW_EVERY_MS == 0:
                self._show(now)
            self.now_ms = now + 1

    def _show(self, now_ms: int) -> None:
        for i, vehicle in enumerate(self.vehicles):
            plant, twin = vehicle.plant, vehicle.controller
            state = {name: float(getattr(plant, name)) for name in VIEW_PLANT}
            state.update({f"m{k}": float(getattr(twin, f"m{k}")) for k in range(1, 5)})
            self.view.log_vehicle(f"cf{self.first_index + i}", now_ms / 1000.0, state)

    def run(self, speed: float = 1.0, duration_s: float | None = None) -> None:
        """Tick paced to the wall clock until stop() (or duration_s of simulated time)."""
        if not (speed > 0 and math.isfinite(speed)):
            raise ValueError(f"--speed must be a positive number, got {speed}")
        self.start()
        end_ms = None if duration_s is None else self.now_ms + round(duration_s * 1000)
        tick_s = 0.001 / speed
        selector = self._selector
        wall0, sim0 = time.perf_counter(), self.now_ms
        keep = self.lateness_s.append if self.keep_lateness else None
        lock = self._lock
        with np.errstate(**QUIET_FLOATS):  # once for the run: 5 us a tick otherwise
            while not self._stop.is_set() and (end_ms is None or self.now_ms < end_ms):
                due = wall0 + (self.now_ms - sim0) * tick_s
                wait = due - time.perf_counter()
                if wait > 0:
                    if selector.select(wait):
                        with lock:
                            self.poll()
                    continue
                if keep is not None:
                    keep(-wait)
                if -wait > RESYNC_AFTER_S:
                    self.resyncs += 1
                    LOG.warning("the server is %.2f s behind the wall clock: slower than real time", -wait)
                    wall0, sim0 = time.perf_counter(), self.now_ms
                with lock:
                    self._advance(1)

    def start_thread(self, speed: float = 1.0) -> Server:
        """run() in a daemon thread; stop() ends it."""
        self.start()
        self._stop.clear()
        self._thread = threading.Thread(target=self.run, args=(speed,), name="cfsim-serve", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None

    def close(self, status: str = "ok", message: str = "") -> None:
        """Stop, close the sockets and finish the recordings."""
        self.stop()
        if self._selector is not None:
            self._selector.close()
            self._selector = None
        for sock in self._sockets:
            sock.close()
        self._sockets = []
        for fh in self._command_files:
            fh.close()
        self._command_files = []
        if self.view is not None:
            self.view.close()
        wall = time.perf_counter() - self.wall_start
        for i, vehicle in enumerate(self.vehicles):
            if vehicle.recorder is not None:
                number = self.first_index + i
                meta = {"path": "serve", "release": vehicle.release, "preset": vehicle.preset,
                        "uri": self.uris[i], "start": list(vehicle.start),
                        "commands": f"vehicle{number}_commands.csv", "stopped": vehicle.stopped}  # fmt: skip
                vehicle.recorder.finish(status, message, self.now_ms / 1000.0, wall, meta)
                vehicle.recorder = None

    def __enter__(self) -> Server:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
