"""`cfsim serve` in real time: per-vehicle tick jitter and the latency from a setpoint packet to the tick that
uses it, for 1 and 10 vehicles (in one process, and shared over worker processes as `--workers` does).

    python benchmarks/bench_serve.py [--seconds 10] [--preset best] [--port 19870]

Each configuration runs the servers paced to the wall clock while this process streams 100 Hz position
setpoints to every vehicle over UDP. A setpoint carries its sequence number in x (1e-5 m steps), so the
server side can tell which tick first used it:
- tick lateness: how long after its due time (start + n ms / speed) tick n ran, every tick of every worker;
- setpoint latency: from the client's send (time.perf_counter, CLOCK_MONOTONIC across processes) to the
  start of the tick that flew it: the UDP hop, the wait for the next tick and any lateness;
- real time: simulated seconds over wall seconds, and the pacer's resyncs (more than 0.5 s behind).
Numbers depend on the machine and its load; benchmarks/README.md quotes a run.
"""

from __future__ import annotations

import argparse
import multiprocessing
import socket
import struct
import sys
import time

import numpy as np

from harness.serve.server import Server

TAG_STEP = 1e-5  # m per sequence number


class _TimedServer(Server):
    """A Server that remembers when each tick started and which tick first flew each tagged setpoint."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.tick_wall: dict[int, float] = {}
        self.first_use: list[tuple[int, int, int]] = []  # (vehicle, seq, tick ms)
        self.keep_lateness = True
        for endpoint in self.endpoints:
            generic = endpoint.commander.generic

            def tagged(data: bytes, now_ms: int, generic=generic, index=endpoint.index) -> None:
                seq = round(struct.unpack_from("<f", data, 1)[0] / TAG_STEP)
                self.first_use.append((index, seq, now_ms))
                generic(data, now_ms)

            endpoint.commander.generic = tagged

    def _advance(self, ms: int) -> None:
        self.tick_wall[self.now_ms] = time.perf_counter()  # run() advances one tick at a time
        super()._advance(ms)


def _worker(count: int, port: int, first: int, preset: str, seconds: float, out) -> None:
    server = _TimedServer(count, port=port, preset=preset, first_index=first)
    server.start()
    out.put(("ready", first))
    wall0, sim0 = time.perf_counter(), server.now_ms
    server.run(1.0, seconds)
    wall = time.perf_counter() - wall0
    uses = [(v, seq, server.tick_wall.get(ms)) for v, seq, ms in server.first_use]
    out.put(("done", first, server.lateness_s, uses, (server.now_ms - sim0) / 1000.0, wall, server.resyncs))
    server.close()


def run_config(count: int, workers: int, seconds: float, preset: str, port: int) -> dict:
    ctx = multiprocessing.get_context("spawn")
    out = ctx.Queue()
    shares = [count // workers + (1 if w < count % workers else 0) for w in range(workers)]
    procs, first = [], 0
    for share in shares:
        procs.append(ctx.Process(target=_worker, args=(share, port + first, first, preset, seconds, out)))
        first += share
    for p in procs:
        p.start()
    for _ in procs:
        assert out.get()[0] == "ready"
    socks = []
    for i in range(count):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.connect(("127.0.0.1", port + i))
        socks.append(s)
    sent: dict[tuple[int, int], float] = {}
    seq = 0
    end = time.perf_counter() + seconds - 0.2
    next_t = time.perf_counter()
    while time.perf_counter() < end:
        seq += 1
        for i, s in enumerate(socks):
            sent[(i, seq)] = time.perf_counter()
            s.send(bytes((0x7C,)) + struct.pack("<Bffff", 7, seq * TAG_STEP, 0.5 * i, 0.5, 0.0))
        next_t += 0.01
        time.sleep(max(0.0, next_t - time.perf_counter()))
    late, lat, ratio, resyncs = [], [], [], 0
    for _ in procs:
        _, _, lateness, uses, sim_s, wall_s, rs = out.get()
        late.extend(lateness)
        lat.extend(t - sent[(v, q)] for v, q, t in uses if t is not None and (v, q) in sent)
        ratio.append(sim_s / wall_s)
        resyncs += rs
    for p in procs:
        p.join()
    late_ms = np.array(late) * 1e3
    lat_ms = np.array(lat) * 1e3
    return {
        "vehicles": count, "workers": workers, "ticks": len(late_ms), "setpoints": len(lat_ms),
        "late_p50": np.percentile(late_ms, 50), "late_p99": np.percentile(late_ms, 99),
        "late_max": late_ms.max(), "lat_p50": np.percentile(lat_ms, 50), "lat_p99": np.percentile(lat_ms, 99),
        "lat_max": lat_ms.max(),
        "realtime": min(ratio), "resyncs": resyncs,
    }  # fmt: skip


def cpu_per_vehicle_tick(count: int, preset: str, port: int, ticks: int = 2000) -> float:
    """CPU microseconds per vehicle and tick, the clock stepped (no pacing), 50 Hz position setpoints."""
    server = Server(count, port=port, preset=preset).start()
    try:
        c0 = time.process_time()
        for k in range(ticks):
            if k % 20 == 0:
                for v in server.vehicles:
                    v.fly_to(v.start[0], v.start[1], 0.5, 0.0)
            server.step(1)
        return (time.process_time() - c0) / ticks / count * 1e6
    finally:
        server.close()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--preset", default="best")
    ap.add_argument("--port", type=int, default=19870)
    args = ap.parse_args(argv)
    import os

    print(f"load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    for preset in dict.fromkeys((args.preset, "paper-text")):
        cost = [cpu_per_vehicle_tick(n, preset, args.port) for n in (1, 10)]
        print(f"CPU per vehicle-tick, preset {preset}: {cost[0]:.1f} us (1 vehicle), {cost[1]:.1f} us (10)")
    print(f"preset {args.preset}, {args.seconds:g} s each, 100 Hz position setpoints to every vehicle")
    print("vehicles workers | tick lateness ms p50 / p99 / max | setpoint->tick ms p50 / p99 / max | "
          "sim/wall resyncs")  # fmt: skip
    for count, workers in ((1, 1), (10, 1), (10, 2)):
        r = run_config(count, workers, args.seconds, args.preset, args.port)
        print(f"{r['vehicles']:8d} {r['workers']:7d} | {r['late_p50']:8.3f} / {r['late_p99']:6.3f} / "
              f"{r['late_max']:7.2f} | {r['lat_p50']:9.3f} / {r['lat_p99']:6.3f} / {r['lat_max']:7.2f} | "
              f"{r['realtime']:8.3f} {r['resyncs']:7d}")  # fmt: skip
        sys.stdout.flush()
    print(f"load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
