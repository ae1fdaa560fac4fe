"""Speed of the batched engine (harness.batch) beside the scalar direct path, on one core.

The flight is the validation flight (data/flight230_validation.csv setpoints, 100 Hz, held; start at
(0, 0, 0.5) m) in the validation configurations firmware-2023.11 (release 2023.11, the paper's plant
paper-text), paper-lag (2023.11, paper-text with the 51 ms rotor lag) and best (2023.11, the project's
default plant, with the plant effects: harness/batch/effects.py). For each N (default 1, 64, 1024, 4096)
one child process flies N lanes whose rate-loop gains differ slightly (a sweep's shape: every lane does the
full work), with the metrics on (RMSE against the log, max tilt and speed, saturation) and no trajectory
recorded. Beside them, one child flies the same flight through harness.direct (the scalar models, one flight
at a time).

Per case: wall and CPU seconds, aggregate real-time factor (lanes x flight / wall, and / CPU), microseconds
per lane-tick, and the child's peak memory (ru_maxrss). Each child is one single-threaded process (BLAS and
OpenMP pinned to one thread), so it uses one core; it is not bound to a given CPU, which on a shared machine
would only add waiting. `--sweep` also times a 1000-flight gain sweep (pid_rate.roll_kp x pid_rate.roll_kd,
40 x 25) of the same flight as 2 processes x 500 lanes, the two cores of this machine. The machine's load
average is recorded at start and end: other jobs share these cores, and the CPU seconds are the steadier
figure. The batch children compile the lanes' kernels (numba, harness/batch/compiled.py) before the clock
starts: about 5 s of CPU once per process, not part of the figures.

`--crazyflow PYTHON` adds crazyflow (JAX on the CPU) at the same lane counts and flight length, run by the
Python of a separate environment where it is installed (benchmarks/crazyflow_case.py; never a dependency
of this project). JAX uses more than one thread, so its CPU seconds include all of them.
Nothing here is asserted by a test.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

DEFAULT_JSON = REPO / "results" / "bench" / "bench_batch.json"
CONFIGS = {
    "firmware-2023.11": ("2023.11", "paper-text"),
    "paper-lag": ("2023.11", "paper-lag"),
    "best": ("2023.11", "best"),
}
LANES = (1, 64, 1024, 4096)
FLIGHT_S = 230.0
TARGET_RTF = 1000.0
ONE_CORE_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="bench_batch", description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=FLIGHT_S, help="flight length in s (default 230)")
    ap.add_argument("--lanes", default=",".join(map(str, LANES)), help="comma-separated lane counts")
    ap.add_argument("--configs", default=",".join(CONFIGS), help=f"subset of {','.join(CONFIGS)}")
    ap.add_argument("--no-direct", action="store_true", help="skip the scalar direct path")
    ap.add_argument("--sweep", action="store_true", help="also time the 1000-flight sweep on 2 processes")
    ap.add_argument("--sweep-lanes", type=int, default=1000, help="flights in the sweep (default 1000)")
    ap.add_argument(
        "--crazyflow",
        metavar="PYTHON",
        help="also fly crazyflow at the same lane counts and flight length with this Python (a separate "
        "environment with crazyflow installed; benchmarks/crazyflow_case.py)",
    )
    ap.add_argument("--json", type=Path, default=DEFAULT_JSON, help="where to write the JSON result")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    return ap


# ---------------------------------------------------------------------------------------------- child side
def _lanes(config: str, n: int, duration_ms: int, grid: bool = False, part: tuple[int, int] = (0, 1)):
    from crazyflie_twin.params import PARAMETERS

    from harness.batch import LaneConfig
    from harness.cosim.setpoints import load_setpoints
    from harness.validation.configurations import INITIAL_POSE
    from harness.validation.runs import DEFAULT_LOG

    release, preset = CONFIGS[config]
    schedule, _ = load_setpoints(DEFAULT_LOG)
    kp0 = PARAMETERS["pid_rate.roll_kp"].default
    kd0 = PARAMETERS["pid_rate.roll_kd"].default
    out = []
    for i in range(n):
        if grid:  # 40 x 25 over +-20 % of the defaults
            a, b = divmod(i, 25)
            gains = {
                "pid_rate.roll_kp": kp0 * (0.8 + 0.4 * a / 39),
                "pid_rate.roll_kd": kd0 * (0.8 + 0.4 * b / 24),
            }
        else:  # a spread of 1e-4 per lane: every lane does the full work, none is a copy
            gains = {"pid_rate.roll_kp": kp0 * (1.0 + 1e-4 * (i % 1000))}
        out.append(LaneConfig(schedule, duration_ms, preset, release, dict(INITIAL_POSE), gains))
    lo, step = part
    return out[lo::step]


def _child(spec: str) -> int:
    """spec: kind:config:n:duration_ms[:part:parts]; prints one JSON line."""
    import resource

    kind, config, n_text, dur_text, *part = spec.split(":")
    n, duration_ms = int(n_text), int(dur_text)
    from harness.validation.logs import load_flight_log
    from harness.validation.runs import DEFAULT_LOG

    log = load_flight_log(DEFAULT_LOG)
    if kind != "direct":
        from harness.batch.compiled import warm_up

        warm_up()  # numba compiles the lanes' kernels once per process (timed apart: compile_s)
    c0, t0 = time.process_time(), time.perf_counter()
    if kind == "direct":
        from harness.validation.configurations import CONFIGURATIONS
        from harness.validation.runs import fly_configuration

        result = fly_configuration(
            CONFIGURATIONS[config], log, path="direct", duration_ms=duration_ms, progress=False
        )
        statuses = {result.status: 1}
    else:
        from harness.batch import run_batch

        lanes = _lanes(
            config,
            n,
            duration_ms,
            grid=kind == "sweep",
            part=(int(part[0]), int(part[1])) if part else (0, 1),
        )
        n = len(lanes)
        results = run_batch(lanes, log=log)
        statuses: dict[str, int] = {}
        for r in results:
            statuses[r.status] = statuses.get(r.status, 0) + 1
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps({"lanes": n, "wall_s": wall, "cpu_s": cpu, "peak_rss_mb": rss_mb, "statuses": statuses}))
    return 0


# --------------------------------------------------------------------------------------------- parent side
def _spawn(spec: str) -> subprocess.Popen:
    env = {**os.environ, **ONE_CORE_ENV}
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", spec]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=REPO)


def _spawn_crazyflow(python: str, n: int, duration_s: float) -> subprocess.Popen:
    """crazyflow_case.py in the other environment, with the validation flight's setpoint at each second."""
    from harness.cosim.setpoints import load_setpoints
    from harness.validation.runs import DEFAULT_LOG

    schedule, _ = load_setpoints(DEFAULT_LOG)
    per_second = []
    for k in range(round(duration_s)):
        sp = schedule.at(k * 1000)
        per_second.append([sp.x, sp.y, sp.z, sp.yaw] if sp.active else [0.0, 0.0, 0.5, 0.0])
    cmd = [python, str(Path(__file__).with_name("crazyflow_case.py")), str(n), str(duration_s)]
    cmd.append(json.dumps(per_second))
    # cwd: a scratch folder, as MuJoCo writes its log file into the current directory
    scratch = Path(tempfile.mkdtemp(prefix="bench-crazyflow-"))
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=scratch)


def _collect(proc: subprocess.Popen, spec: str) -> dict:
    out, err = proc.communicate()
    if proc.returncode != 0:
        raise RuntimeError(f"benchmark child {spec} failed:\n{err}")
    return json.loads(out.strip().splitlines()[-1])


def _summary(raw: dict, duration_s: float) -> dict:
    lanes, wall, cpu = raw["lanes"], raw["wall_s"], raw["cpu_s"]
    ticks = round(duration_s * 1000.0)
    return {
        **raw,
        "real_time_factor": lanes * duration_s / wall,
        "real_time_factor_cpu": lanes * duration_s / cpu,
        "us_per_lane_tick": wall / (lanes * ticks) * 1e6,
        "us_per_lane_tick_cpu": cpu / (lanes * ticks) * 1e6,
    }


def _machine() -> dict:
    return {
        "python": sys.version.split()[0],
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "loadavg_1_5_15_at_start": list(os.getloadavg()),
    }


def run(args: argparse.Namespace) -> dict:
    duration_ms = round(args.duration * 1000.0)
    configs = [c for c in args.configs.split(",") if c]
    unknown = [c for c in configs if c not in CONFIGS]
    if unknown:
        raise SystemExit(f"unknown configuration(s) {unknown}; choose from {', '.join(CONFIGS)}")
    lanes = [int(v) for v in args.lanes.split(",") if v]
    result: dict = {"duration_s": args.duration, "machine": _machine(), "cases": []}
    for config in configs:
        cases = [] if args.no_direct else [("direct", 1)]
        cases += [("batch", n) for n in lanes]
        for kind, n in cases:
            spec = f"{kind}:{config}:{n}:{duration_ms}"
            raw = _collect(_spawn(spec), spec)
            entry = {"config": config, "case": kind, **_summary(raw, args.duration)}
            result["cases"].append(entry)
            print(_row(entry), flush=True)
    if args.crazyflow:
        for n in lanes:
            spec = f"crazyflow:{n}"
            raw = _collect(_spawn_crazyflow(args.crazyflow, n, args.duration), spec)
            entry = {
                "config": f"crazyflow {raw.pop('crazyflow')}",
                "case": "crazyflow",
                **_summary(raw, args.duration),
            }
            result["cases"].append(entry)
            print(_row(entry), flush=True)
    if args.sweep:
        t0 = time.perf_counter()
        specs = [f"sweep:firmware-2023.11:{args.sweep_lanes}:{duration_ms}:{k}:2" for k in range(2)]
        procs = [_spawn(s) for s in specs]
        parts = [_collect(p, s) for p, s in zip(procs, specs, strict=True)]
        wall = time.perf_counter() - t0
        result["sweep"] = {
            "flights": sum(p["lanes"] for p in parts),
            "processes": 2,
            "wall_s": wall,
            "parts": parts,
            "grid": "pid_rate.roll_kp x pid_rate.roll_kd, 40 x 25 over +-20 % of the defaults",
        }
        print(
            f"sweep: {result['sweep']['flights']} flights of {args.duration:g} s on 2 processes: {wall:.1f} s"
        )
    result["machine"]["loadavg_1_5_15_at_end"] = list(os.getloadavg())
    return result


def _row(e: dict) -> str:
    what = {"direct": "scalar direct path", "crazyflow": f"JAX, {e['lanes']} worlds"}.get(
        e["case"], f"batch, {e['lanes']} lanes"
    )
    return (
        f"| {e['config']} | {what} | {e['wall_s']:.1f} | {e['cpu_s']:.1f} | {e['real_time_factor']:.0f}x "
        f"| {e['real_time_factor_cpu']:.0f}x | {e['us_per_lane_tick']:.3f} | {e['us_per_lane_tick_cpu']:.3f} "
        f"| {e['peak_rss_mb']:.0f} |"
    )


def format_table(result: dict) -> str:
    head = (
        "| config | case | wall s | CPU s | aggregate RTF (wall) | aggregate RTF (CPU) "
        "| us per lane-tick (wall) | us per lane-tick (CPU) | peak RSS MB |\n"
        "|---|---|---|---|---|---|---|---|---|"
    )
    lines = [head, *(_row(e) for e in result["cases"])]
    m = result["machine"]
    lines.append(
        f"\nflight {result['duration_s']:g} s; load average (1 min) "
        f"{m['loadavg_1_5_15_at_start'][0]:.2f} at start, "
        f"{m['loadavg_1_5_15_at_end'][0]:.2f} at end, on {m['cpus']} CPUs; target {TARGET_RTF:g}x on one core"
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.child:
        return _child(args.child)
    result = run(args)
    print(format_table(result))
    args.json.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.json.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(result, indent=2) + "\n")
    os.replace(tmp, args.json)  # a failed run never leaves a half-written result in place of the last one
    return 0


if __name__ == "__main__":
    sys.exit(main())
