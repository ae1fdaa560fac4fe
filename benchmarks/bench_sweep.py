"""Throughput of `cfsim sweep` on 1 and 2 local workers, and its per-flight overhead over a bare run_flight.

The flight: examples/step_y.csv (a 0.5 m y step from a hover at 0.5 m, the paper start protocol), --duration
seconds (default 10), firmware 2023.11 and the best plant. A sweep of n flights spreads pid_rate.roll_kp over
245 ... 255, so every flight does the work of the firmware's 250.

Measured, each --reps times (default 3) and reported as medians, interleaved so that a change in the
machine's load hits every case alike:
- bare: harness.run.run_flight of the kp = 250 flight in this process (FMUs loaded, flown, recorded);
- sweep-J x n: harness.sweep.run_sweep of n flights on J local processes into a fresh directory, for J = 1, 2
  and n = --flights and a quarter of it: the whole call's wall time (spec check, worker start, flights,
  Parquet parts, compaction).
The two sizes split a sweep's wall time into a fixed start-up cost and a cost per flight (the slope), so the
figures hold for sweeps of any size. Throughput is flights per minute; the speed-up is 2 workers over 1
(target >= 1.8); the per-flight overhead is the 1-worker sweep's time per flight over bare (target <= 5 %).
Both are given for the whole --flights sweep and for the slope. CPU seconds (this process and its finished
worker processes, getrusage) are measured alongside: on a machine shared with other jobs the wall times say
how much of the machine the sweep got, the CPU overhead per flight does not depend on that.
Speed is measured, never asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

DEFAULT_JSON = REPO / "results" / "bench" / "bench_sweep.json"
SETPOINTS = REPO / "examples" / "step_y.csv"


def spec_text(duration_s: float, flights: int) -> str:
    return f"""
[flight]
setpoints = "{SETPOINTS.as_posix()}"
duration_s = {duration_s!r}
start = "paper"

[config]
release = "2023.11"
preset = "best"

[grid]
"pid_rate.roll_kp" = {{ start = 245.0, stop = 255.0, num = {flights} }}
"""


def _cpu_s() -> float:
    """CPU seconds of this process and of its finished children (the sweep's worker processes)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def bare_flight(duration_s: float) -> tuple[float, float]:
    from harness.run import run_flight
    from harness.sweep.spec import START_PROTOCOLS

    plant = {"preset": "best", **START_PROTOCOLS["paper"]}
    ctrl = {"release": "2023.11", "pid_rate.roll_kp": 250.0}
    t0, c0 = time.perf_counter(), _cpu_s()
    result = run_flight(
        setpoints=SETPOINTS, duration_s=duration_s, plant_params=plant, controller_params=ctrl, progress=False
    )
    wall, cpu = time.perf_counter() - t0, _cpu_s() - c0
    if not result.ok:
        raise RuntimeError(f"the benchmark flight did not complete: {result.message}")
    return wall, cpu


def sweep_once(spec: Path, jobs: int, flights: int) -> tuple[float, float]:
    from harness.sweep import run_sweep

    with tempfile.TemporaryDirectory(prefix="bench_sweep_") as tmp:
        t0, c0 = time.perf_counter(), _cpu_s()
        table = run_sweep(spec, out=Path(tmp) / "out", jobs=jobs, progress=False)
        wall, cpu = time.perf_counter() - t0, _cpu_s() - c0
    if len(table) != flights or set(table["status"]) != {"completed"}:
        raise RuntimeError(
            f"the benchmark sweep did not complete: {table['status'].value_counts().to_dict()}"
        )
    return wall, cpu


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="bench_sweep", description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds per flight (10)")
    ap.add_argument("--flights", type=int, default=8, help="flights per sweep (8)")
    ap.add_argument("--reps", type=int, default=3, help="repetitions of every case (medians)")
    ap.add_argument("--json", type=Path, default=DEFAULT_JSON, help="where to write the JSON result")
    args = ap.parse_args(argv)
    if args.duration <= 0 or args.flights < 2 or args.reps < 1:
        print("bench_sweep: need --duration > 0, --flights >= 2, --reps >= 1", file=sys.stderr)
        return 2
    from harness.build import ensure_built

    ensure_built()
    load_start = os.getloadavg()
    sizes = (max(1, args.flights // 4), args.flights)
    cases = [(j, n) for n in sizes for j in (1, 2)]
    walls: dict[str, list[float]] = {"bare": [], **{f"sweep-{j}x{n}": [] for j, n in cases}}
    cpus: dict[str, list[float]] = {k: [] for k in walls}
    loads = []
    with tempfile.TemporaryDirectory(prefix="bench_sweep_spec_") as tmp:
        specs = {}
        for n in sizes:
            specs[n] = Path(tmp) / f"bench{n}.toml"
            specs[n].write_text(spec_text(args.duration, n))
        bare_flight(args.duration)  # warm-up: imports and the OS file cache, not measured
        for _ in range(args.reps):
            for key, (wall, cpu) in [
                ("bare", bare_flight(args.duration)),
                *[(f"sweep-{j}x{n}", sweep_once(specs[n], j, n)) for j, n in cases],
            ]:
                walls[key].append(wall)
                cpus[key].append(cpu)
            loads.append(os.getloadavg()[0])
    med = {k: statistics.median(v) for k, v in walls.items()}
    small, big = sizes
    per_flight = {j: (med[f"sweep-{j}x{big}"] - med[f"sweep-{j}x{small}"]) / (big - small) for j in (1, 2)}
    fixed = {j: med[f"sweep-{j}x{small}"] - small * per_flight[j] for j in (1, 2)}
    whole = {j: 60.0 * big / med[f"sweep-{j}x{big}"] for j in (1, 2)}
    slope = {j: 60.0 / per_flight[j] for j in (1, 2)}
    cpu = {k: statistics.median(v) for k, v in cpus.items()}
    cpu_per_flight = (cpu[f"sweep-1x{big}"] - cpu[f"sweep-1x{small}"]) / (big - small)
    result = {
        "settings": {"duration_s": args.duration, "flights": list(sizes), "reps": args.reps},
        "walls_s": walls,
        "median_s": med,
        "bare_flights_per_min": 60.0 / med["bare"],
        "flights_per_min_whole_sweep": whole,
        "flights_per_min_per_flight_slope": slope,
        "startup_s": fixed,
        "speedup_whole_sweep": whole[2] / whole[1],
        "speedup_slope": slope[2] / slope[1],
        "overhead_whole_sweep": med[f"sweep-1x{big}"] / big / med["bare"] - 1.0,
        "overhead_slope": per_flight[1] / med["bare"] - 1.0,
        "cpu_s": cpus,
        "cpu_median_s": cpu,
        "cpu_overhead_slope": cpu_per_flight / cpu["bare"] - 1.0,
        "machine": {
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
        },
        "load_average": {"start": load_start, "after_each_rep": loads, "end": os.getloadavg()},
    }
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2) + "\n")
    print(
        f"flights of {args.duration:g} s, medians of {args.reps}; load average {load_start[0]:.2f} at start"
    )
    print(f"bare run_flight: {med['bare']:.2f} s = {60.0 / med['bare']:.1f} flights/min")
    print(f"{'workers':<9}{'start-up s':>11}{'s/flight':>10}{'flights/min':>13}{f'whole {big}':>10}")
    for j in (1, 2):
        print(f"{j:<9}{fixed[j]:>11.2f}{per_flight[j]:>10.3f}{slope[j]:>13.1f}{whole[j]:>10.1f}")
    print(
        f"speed-up 2/1: {result['speedup_slope']:.2f} per flight, "
        f"{result['speedup_whole_sweep']:.2f} whole sweep"
    )
    print(
        f"overhead of a 1-worker sweep over bare: {100 * result['overhead_slope']:+.1f} % per flight, "
        f"{100 * result['overhead_whole_sweep']:+.1f} % whole {big}-flight sweep"
    )
    print(
        f"CPU per flight: bare {cpu['bare']:.3f} s, 1-worker sweep {cpu_per_flight:.3f} s "
        f"({100 * result['cpu_overhead_slope']:+.1f} %)"
    )
    print(f"load average at the end: {os.getloadavg()[0]:.2f}; JSON in {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
