"""Speed of a validation flight: through the FMI master, through the FMI floor, and in-process.

Three cases, all flying the validation flight's logged setpoints (harness/data/flight230_validation.csv,
100 Hz, held) at 1 ms communication steps in the `firmware-2023.11` configuration:

- fmi:    harness.cosim.fmi with dist/CrazyfliePlant.fmu and dist/CrazyflieController.fmu;
- floor:  the same master with two trivial FMUs of the same interfaces that do no work (floor_fmus/), built
          here into a temporary directory: the cost of the FMI plumbing alone;
- direct: harness.cosim.inprocess, the same plant and twin objects stepped in-process with no FMI between
          them.

Each case runs in its own subprocess (so one case's memory and imports do not pollute another's), repeats the
flight --reps times and reports the median wall time; peak memory is the child's ru_maxrss. The table goes to
stdout and everything to a JSON file. No figure here is asserted by a test: speed is measured, not tested.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

CASES = ("fmi", "floor", "direct")
DEFAULT_JSON = Path("results") / "bench" / "bench_cosim.json"  # under the working directory
FLIGHT_S = 230.0
TARGET_RTF = {"fmi": 25.0, "direct": 50.0}


def _positive(kind: type, what: str):
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} must be a number, got {text!r}") from None
        if not value > 0:
            raise argparse.ArgumentTypeError(f"{what} must be positive, got {text!r}")
        return value

    return parse


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="cfsim bench", description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=_positive(int, "--reps"), default=5, help="repetitions per case (median)")
    ap.add_argument(
        "--duration", type=_positive(float, "--duration"), default=FLIGHT_S, help="flight length in s"
    )
    ap.add_argument("--cases", default=",".join(CASES), help=f"comma-separated subset of {','.join(CASES)}")
    ap.add_argument("--json", type=Path, default=DEFAULT_JSON, help="where to write the JSON result")
    ap.add_argument("--child", choices=CASES, help=argparse.SUPPRESS)
    ap.add_argument("--plant", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--controller", type=Path, help=argparse.SUPPRESS)
    return ap


# ---------------------------------------------------------------------------------------------- child side
def _child(args: argparse.Namespace) -> int:
    """Run one case --reps times in this process; print one JSON line with the walls and ru_maxrss."""
    import resource

    from benchmarks import cases

    walls: list[float] = []
    cpus: list[float] = []
    ticks = 0
    fmus = None if args.child == "direct" else {"plant": args.plant, "controller": args.controller}
    for _ in range(args.reps):
        wall, cpu, ticks = cases.fly("direct" if args.child == "direct" else "fmu", args.duration, fmus)
        walls.append(wall)
        cpus.append(cpu)
    peak_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # Linux: kB
    print(json.dumps({"walls_s": walls, "cpus_s": cpus, "ticks": ticks, "peak_rss_kb": peak_kb}))
    return 0


def _run_child(case: str, args: argparse.Namespace, fmus: dict[str, Path]) -> dict:
    from harness.cosim import interrupt

    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", case]
    cmd += ["--reps", str(args.reps), "--duration", repr(args.duration)]
    if case != "direct":
        cmd += ["--plant", str(fmus["plant"]), "--controller", str(fmus["controller"])]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO)
    while True:
        try:
            stdout, stderr = proc.communicate(timeout=0.2)
            break
        except subprocess.TimeoutExpired:
            if interrupt.requested():  # SIGINT/SIGTERM under cfsim bench: stop the case, write no JSON
                proc.terminate()
                stdout, stderr = proc.communicate()
                break
    # timings of a case that was interrupted would be wrong: an interrupted bench writes no result
    interrupt.raise_if_requested(f"during benchmark case '{case}'")
    proc = subprocess.CompletedProcess(cmd, proc.returncode, stdout, stderr)
    if proc.returncode != 0:
        raise RuntimeError(f"benchmark case '{case}' failed (exit {proc.returncode}):\n{proc.stderr.strip()}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


# --------------------------------------------------------------------------------------------- parent side
def _summarise(case: str, raw: dict, duration: float) -> dict:
    wall = statistics.median(raw["walls_s"])
    return {
        "wall_s": wall,
        "walls_s": raw["walls_s"],
        "cpu_s": statistics.median(raw["cpus_s"]),
        "cpus_s": raw["cpus_s"],
        "real_time_factor": duration / wall,
        "us_per_tick": wall / raw["ticks"] * 1e6 if raw["ticks"] else None,
        "ticks": raw["ticks"],
        "peak_rss_mb": raw["peak_rss_kb"] / 1024.0,
    }


def format_table(result: dict) -> str:
    """The README table: one row per case, then the two ratios."""
    flight = result["settings"]["duration_s"]
    reps = result["settings"]["reps"]
    lines = [
        f"| case ({flight:g} s flight, median of {reps}) | wall s | real-time factor | us per tick | CPU s "
        "| peak RSS MB |",
        "|---|---|---|---|---|---|",
    ]
    labels = {
        "fmi": "FMI path (fmpy master, both FMUs)",
        "floor": "FMI floor (same master, no-op FMUs)",
        "direct": "direct path (in-process)",
    }
    for case in CASES:
        c = result["cases"].get(case)
        if c is None:
            continue
        lines.append(
            f"| {labels[case]} | {c['wall_s']:.2f} | {c['real_time_factor']:.1f}x | {c['us_per_tick']:.1f} "
            f"| {c['cpu_s']:.2f} | {c['peak_rss_mb']:.0f} |"
        )
    ratios = result["ratios"]
    if "fmi_over_floor" in ratios:
        lines.append(
            f"\nFMI path / floor = {ratios['fmi_over_floor']:.2f} (the floor is "
            f"{100.0 * ratios['floor_share_of_fmi']:.0f}% of the FMI path's time)"
        )
    if "fmi_over_direct" in ratios:
        lines.append(f"FMI path / direct path = {ratios['fmi_over_direct']:.2f}")
    load = result["machine"]
    lines.append(
        f"load average (1 min) {load['loadavg_1_5_15_at_start'][0]:.2f} at start, "
        f"{load['loadavg_1_5_15_at_end'][0]:.2f} at end, on {load['cpus']} CPUs"
    )
    return "\n".join(lines)


def _machine() -> dict:
    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "loadavg_1_5_15_at_start": list(os.getloadavg()),
    }


def run(args: argparse.Namespace) -> dict:
    selected = [c.strip() for c in args.cases.split(",") if c.strip()]
    unknown = [c for c in selected if c not in CASES]
    if unknown or not selected:
        what = ", ".join(unknown) or "(none given)"
        raise ValueError(f"--cases: unknown case(s) {what}; choose from {', '.join(CASES)}")
    from benchmarks.floor import build_floor
    from harness.build import ensure_built
    from harness.resources import fmu_cache_dir

    result: dict = {
        "settings": {
            "duration_s": args.duration,
            "reps": args.reps,
            "comm_step_s": 0.001,
            "configuration": "firmware-2023.11",
            "setpoints": "harness/data/flight230_validation.csv",
        },
        "machine": _machine(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "cases": {},
        "ratios": {},
        "targets": {"fmi_min_rtf": TARGET_RTF["fmi"], "direct_min_rtf": TARGET_RTF["direct"]},
    }
    with tempfile.TemporaryDirectory(prefix="cfsim_bench_") as tmp:
        fmus: dict[str, dict[str, Path]] = {}
        if "fmi" in selected:
            built = ensure_built(fmu_cache_dir())
            fmus["fmi"] = {"plant": built["CrazyfliePlant"], "controller": built["CrazyflieController"]}
        if "floor" in selected:
            fmus["floor"] = build_floor(Path(tmp))
        for case in CASES:
            if case in selected:
                print(f"bench: {case} ({args.reps} x {args.duration:g} s) ...", file=sys.stderr, flush=True)
                raw = _run_child(case, args, fmus.get(case, {}))
                result["cases"][case] = _summarise(case, raw, args.duration)
    result["machine"]["loadavg_1_5_15_at_end"] = list(os.getloadavg())
    c = result["cases"]
    if "fmi" in c and "floor" in c:
        result["ratios"]["fmi_over_floor"] = c["fmi"]["wall_s"] / c["floor"]["wall_s"]
        result["ratios"]["floor_share_of_fmi"] = c["floor"]["wall_s"] / c["fmi"]["wall_s"]
    if "fmi" in c and "direct" in c:
        result["ratios"]["fmi_over_direct"] = c["fmi"]["wall_s"] / c["direct"]["wall_s"]
    result["targets"]["met"] = {
        case: c[case]["real_time_factor"] >= TARGET_RTF[case] for case in TARGET_RTF if case in c
    }
    return result


def main(argv: list[str] | None = None) -> int:
    """`python benchmarks/bench_cosim.py` and `cfsim bench`: run, print the table, write the JSON."""
    args = _parser().parse_args(argv)
    if args.child:
        return _child(args)
    try:
        result = run(args)
    except (ValueError, RuntimeError) as exc:
        print(f"cfsim bench: error: {exc}", file=sys.stderr)
        return 2
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2) + "\n")
    print(format_table(result))
    print(f"\nJSON: {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
