"""The same gain sweep of the 230 s validation flight through both sweep engines: wall time and flights/min.

The sweep: harness/data/flight230_validation.csv flown with its logged setpoints from the paper start
(RMSE against the log in every row), firmware 2023.11 on the paper-text plant (--preset), N flights whose
pid_rate.roll_kp x pid_rate.roll_kd cover ±20 % of the defaults (250, 2.5) on a grid of ceil(sqrt(N))
values of each, taken in design order. The batched engine flies all N; the FMI engine flies the first
--fmi-flights of them (default N; the FMI path costs about 14 s per flight and core), so a large batched
sweep can be put beside a subset through the FMUs. The rows of the flights both engines flew are compared
(they must be equal bit for bit; the benchmark says so, it does not assert). Each engine runs once, on
--jobs local processes, into a fresh directory; the wall time is run_sweep's whole call (spec check,
workers, flights, Parquet). CPU seconds (this process and its finished workers, getrusage) are measured
alongside. Speed is measured, never asserted.

    python benchmarks/bench_sweep_engines.py --flights 1000 --fmi-flights 20
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

DEFAULT_JSON = REPO / "results" / "bench" / "bench_sweep_engines.json"
KP, KD = 250.0, 2.5  # the firmware's pid_rate.roll_kp and roll_kd (docs/FIRMWARE.md §5)


def points(n: int) -> list[dict[str, float]]:
    """n gain pairs: the first n of a ceil(sqrt(n))-square grid over ±20 %, kp outer."""
    side = max(2, math.ceil(math.sqrt(n)))
    axis = [0.8 + 0.4 * i / (side - 1) for i in range(side)]
    grid = [{"pid_rate.roll_kp": KP * a, "pid_rate.roll_kd": KD * b} for a in axis for b in axis]
    return grid[:n]


def spec(n: int, duration_s: float | None, preset: str = "paper-text", first: int | None = None) -> dict:
    """The sweep of n points, or of its first `first` points (the same gains: a subset of the same grid)."""
    from harness.resources import data_file

    flight = {"log": str(data_file("flight230_validation.csv")), "start": "paper"}
    if duration_s is not None:
        flight["duration_s"] = duration_s
    return {"flight": flight, "config": {"release": "2023.11", "preset": preset}, "points": points(n)[:first]}


def _cpu_s() -> float:
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def run_engine(engine: str, n: int, args: argparse.Namespace) -> tuple[dict, object]:
    """Fly the first n flights of the --flights sweep with `engine`."""
    from harness.sweep import run_sweep

    with tempfile.TemporaryDirectory(prefix=f"cfsim-bench-{engine}-") as tmp:
        cpu0, wall0 = _cpu_s(), time.perf_counter()
        flights = spec(args.flights, args.duration, args.preset, n)
        table = run_sweep(
            flights, out=Path(tmp) / "out", engine=engine, jobs=args.jobs,
            batch_size=args.batch_size if engine == "batched" else None, progress=not args.quiet,
        )  # fmt: skip
        wall, cpu = time.perf_counter() - wall0, _cpu_s() - cpu0
    counts = table["status"].value_counts().to_dict()
    figures = {
        "flights": n, "wall_s": wall, "cpu_s": cpu, "flights_per_min": 60.0 * n / wall,
        "wall_s_per_flight": wall / n, "status": {str(k): int(v) for k, v in counts.items()},
    }  # fmt: skip
    if engine == "batched":  # run first: the largest resident set of its workers (getrusage keeps the max
        # over every finished child, so a later engine's figure would include this one's)
        figures["peak_worker_rss_mb"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    return figures, table


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--flights", type=int, default=8, help="flights of the batched sweep (8)")
    p.add_argument("--fmi-flights", type=int, help="flights through the FMUs: the first of them (all)")
    p.add_argument("--duration", type=float, help="seconds of the log to fly (default: all 230 s)")
    p.add_argument("--preset", default="paper-text", help="plant preset (paper-text)")
    p.add_argument("--jobs", type=int, default=2, help="local worker processes (2)")
    p.add_argument("--batch-size", type=int, help="batched: flights per batch (the sweep's default)")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--json", type=Path, default=DEFAULT_JSON, help="where to write the figures")
    args = p.parse_args(argv)
    n_fmi = args.flights if args.fmi_flights is None else args.fmi_flights
    if args.flights < 1 or not 0 <= n_fmi <= args.flights:
        print(
            "bench_sweep_engines: needs --flights >= 1 and 0 <= --fmi-flights <= --flights", file=sys.stderr
        )
        return 2
    result: dict = {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "load_before": os.getloadavg()},
        "sweep": {"flights": args.flights, "fmi_flights": n_fmi, "duration_s": args.duration or 230.0,
                  "preset": args.preset, "jobs": args.jobs},
    }  # fmt: skip
    result["batched"], batched = run_engine("batched", args.flights, args)
    if n_fmi:
        result["fmi"], fmi = run_engine("fmi", n_fmi, args)
        theirs = fmi.drop(columns=["wall_s"]).sort_values("flight_id").reset_index(drop=True)
        mine = batched.drop(columns=["wall_s"]).set_index("flight_id", drop=False).loc[theirs["flight_id"]]
        mine = mine.reset_index(drop=True)
        result["rows_equal"] = bool(mine.equals(theirs))
        result["speedup_per_flight"] = (
            result["fmi"]["wall_s_per_flight"] / result["batched"]["wall_s_per_flight"]
        )
    result["machine"]["load_after"] = os.getloadavg()
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=1) + "\n")
    for engine in ("batched", "fmi"):
        if engine in result:
            r = result[engine]
            print(f"{engine:8s} {r['flights']:5d} flights  {r['wall_s']:8.1f} s wall {r['cpu_s']:8.1f} s CPU "
                  f"{r['flights_per_min']:8.2f} flights/min  {r['status']}")  # fmt: skip
    if "rows_equal" in result:
        print(f"rows of the {n_fmi} common flights equal: {result['rows_equal']}; "
              f"batched is {result['speedup_per_flight']:.1f}x faster per flight")  # fmt: skip
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
