"""Where a tick's time goes: microseconds per 1 ms tick for each part of a validation flight.

The direct path (harness.cosim.inprocess.run_direct) is flown with its plant and twin methods wrapped in
timers, which splits it into plant set_pwm, plant do_step, twin do_step and the loop itself; the timer's own
cost is measured and taken off. With --fmi the FMI path and the floor are flown too (through
harness.validation.runs, as the benchmark does), and the FMI plumbing and the adapters' share follow by
difference:

    adapters = FMI path - floor - (plant + twin).

Totals are CPU seconds of the process (steadier than wall time when other jobs share the machine), per tick
beyond a 1 s flight's, so that loading and initialising the models is not spread over the ticks.

`--pyinstrument` prints a statistical profile of the FMI path as well (pyinstrument is not a project
dependency; install it yourself). Run: `python benchmarks/profile_tick.py [--duration 30] [--fmi]`.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from benchmarks.cases import CONFIGURATION, fly  # noqa: E402


def _per_tick_us(case: str, duration_s: float, fmus: dict | None = None) -> float:
    """CPU us per tick of a flight in a fresh process (as the benchmark runs it), beyond a 1 s flight's."""
    from benchmarks.bench_cosim import _run_child

    def cpu(seconds: float) -> tuple[float, int]:
        raw = _run_child(case, argparse.Namespace(reps=1, duration=seconds), fmus or {})
        return raw["cpus_s"][0], raw["ticks"]

    (short, n_short), (full, n_full) = cpu(1.0), cpu(duration_s)
    return (full - short) / (n_full - n_short) * 1e6


def _timer_cost(n: int = 200_000) -> float:
    """Seconds that one wrapped call adds (two perf_counter calls, an add, a closure call)."""
    clock = time.perf_counter
    acc = [0.0]

    def noop() -> None:
        return None

    def wrapped() -> None:
        t0 = clock()
        noop()
        acc[0] += clock() - t0

    t0 = clock()
    for _ in range(n):
        noop()
    bare = clock() - t0
    t0 = clock()
    for _ in range(n):
        wrapped()
    return max(0.0, (clock() - t0 - bare) / n)


def _timed(fn, acc: list[float]):
    clock = time.perf_counter

    def wrapper(*args):
        t0 = clock()
        out = fn(*args)
        acc[0] += clock() - t0
        return out

    return wrapper


def direct_breakdown(duration_s: float) -> dict[str, float]:
    """us per tick of plant set_pwm, plant do_step, twin do_step and the rest of the direct loop."""
    from harness.cosim.inprocess import make_models, run_direct
    from harness.cosim.setpoints import schedule_from_table
    from harness.validation.configurations import CONFIGURATIONS, INITIAL_POSE
    from harness.validation.logs import load_flight_log
    from harness.validation.runs import DEFAULT_LOG

    config = CONFIGURATIONS[CONFIGURATION]
    schedule = schedule_from_table(load_flight_log(DEFAULT_LOG))
    plant, twin = make_models(config.preset, config.release, {**INITIAL_POSE, **config.plant_overrides})
    acc = {"plant set_pwm": [0.0], "plant do_step": [0.0], "twin do_step": [0.0]}
    plant.set_pwm = _timed(plant.set_pwm, acc["plant set_pwm"])
    plant.do_step = _timed(plant.do_step, acc["plant do_step"])
    twin.do_step = _timed(twin.do_step, acc["twin do_step"])
    ticks = round(duration_s * 1000.0)
    t0 = time.perf_counter()
    result = run_direct(plant, twin, schedule, ticks, progress=False)
    wall = time.perf_counter() - t0
    if not result.ok:
        raise RuntimeError(f"direct flight: {result.status}: {result.message}")
    cost = _timer_cost()
    calls = {"plant set_pwm": ticks, "plant do_step": ticks, "twin do_step": ticks + 1}
    out = {name: (a[0] - cost * calls[name]) / ticks * 1e6 for name, a in acc.items()}
    out["direct loop (rest)"] = (wall - sum(a[0] for a in acc.values())) / ticks * 1e6
    out["direct path total (untimed run, own process)"] = _per_tick_us("direct", duration_s)
    return out


def fmi_breakdown(duration_s: float, direct: dict[str, float]) -> dict[str, float]:
    from benchmarks.floor import build_floor
    from harness.build import ensure_built

    built = ensure_built()
    real = {"plant": built["CrazyfliePlant"], "controller": built["CrazyflieController"]}
    with tempfile.TemporaryDirectory(prefix="cfsim_profile_") as tmp:
        floor = build_floor(Path(tmp))
        floor_us = _per_tick_us("floor", duration_s, floor)
    fmi_us = _per_tick_us("fmi", duration_s, real)
    models = direct["plant set_pwm"] + direct["plant do_step"] + direct["twin do_step"]
    return {
        "floor (master + fmpy + pythonfmu, no-op FMUs)": floor_us,
        "models (plant + twin, from the direct run)": models,
        "adapters (FMI path - floor - models)": fmi_us - floor_us - models,
        "FMI path total": fmi_us,
    }


def pyinstrument_fmi(duration_s: float) -> None:
    from pyinstrument import Profiler

    from harness.build import ensure_built

    built = ensure_built()
    real = {"plant": built["CrazyfliePlant"], "controller": built["CrazyflieController"]}
    profiler = Profiler(interval=0.0002)
    profiler.start()
    fly("fmu", duration_s, real)
    profiler.stop()
    print(profiler.output_text(show_all=False))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=30.0, help="flight length in s (default 30)")
    ap.add_argument("--fmi", action="store_true", help="also fly the FMI path and the floor")
    ap.add_argument(
        "--pyinstrument", action="store_true", help="print a pyinstrument profile of the FMI path"
    )
    args = ap.parse_args(argv)
    if not args.duration > 0:
        print("profile_tick: --duration must be positive", file=sys.stderr)
        return 2
    rows = direct_breakdown(args.duration)
    if args.fmi:
        rows.update(fmi_breakdown(args.duration, rows))
    print(f"| part ({args.duration:g} s of the {CONFIGURATION} validation flight) | us per tick |")
    print("|---|---|")
    for name, us in rows.items():
        print(f"| {name} | {us:.1f} |")
    if args.pyinstrument:
        pyinstrument_fmi(args.duration)
    return 0


if __name__ == "__main__":
    sys.exit(main())
