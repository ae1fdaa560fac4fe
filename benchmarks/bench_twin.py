"""Per-tick cost of the controller twin (crazyflie_twin.Stabilizer.tick), per profile.

Replays the inputs of the closed_loop_10s firmware vector (tests/data/test_vectors) and reports the best of
several repetitions, in microseconds of process CPU time per tick (less sensitive than wall time to other
load on the machine), with the cost of setting the 13 inputs subtracted. The commander path
(Stabilizer.use_commander: commander, high-level commander at 100 Hz, supervisor) is measured during a 10 s
high-level takeoff, after the supervisor's arming ticks.
Run: python benchmarks/bench_twin.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "fmu_src"), str(ROOT / "tests")]

import twin_vectors  # noqa: E402
from crazyflie_twin import Stabilizer  # noqa: E402

FIELDS = ("x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw", "p", "q", "r", "vbat")


def per_tick_us(release: str, inputs: list[dict], repeats: int = 5) -> float:
    best = float("inf")
    rows = [tuple(rec[f] for f in FIELDS) for rec in inputs]
    for _ in range(repeats):
        twin = Stabilizer(release)
        t0 = time.process_time()
        for row in rows:
            for f, v in zip(FIELDS, row, strict=True):
                setattr(twin, f, v)
        t1 = time.process_time()
        for row in rows:
            for f, v in zip(FIELDS, row, strict=True):
                setattr(twin, f, v)
            twin.tick()
        t2 = time.process_time()
        best = min(best, ((t2 - t1) - (t1 - t0)) / len(rows) * 1e6)
    return best


def commander_per_tick_us(release: str, inputs: list[dict], repeats: int = 5) -> float:
    best = float("inf")
    rows = [tuple(rec[f] for f in FIELDS) for rec in inputs]
    for _ in range(repeats):
        twin = Stabilizer(release)
        twin.use_commander = True
        for row in rows[:200]:  # arming (not timed)
            for f, v in zip(FIELDS, row, strict=True):
                setattr(twin, f, v)
            twin.tick()
        assert twin.commander.high_level.takeoff(1.0, 0.0, True, 10.0) == 0
        timed = rows[200:]
        t0 = time.process_time()
        for row in timed:
            for f, v in zip(FIELDS, row, strict=True):
                setattr(twin, f, v)
        t1 = time.process_time()
        for row in timed:
            for f, v in zip(FIELDS, row, strict=True):
                setattr(twin, f, v)
            twin.tick()
        t2 = time.process_time()
        best = min(best, ((t2 - t1) - (t1 - t0)) / len(timed) * 1e6)
    return best


def main() -> None:
    inputs, _, _ = twin_vectors.load_scenario("2026.08", "closed_loop_10s")
    for release in ("2026.08", "2023.11", "seed-simulink"):
        print(f"{release:>14}: {per_tick_us(release, inputs):6.2f} us/tick (best of 5, 10 000 ticks)")
    for release in ("2026.08", "2023.11"):
        cost = commander_per_tick_us(release, inputs)
        print(f"{release:>14}: {cost:6.2f} us/tick with the commander path (best of 5, 9 800 ticks)")


if __name__ == "__main__":
    main()
