"""Cost of one Mellinger or Brescianini controller call: the plain-Python kernels (as the FMU runs them) in
microseconds, and the same kernels compiled with numba (harness.batch.controllers) in nanoseconds, measured
in the same run on the firmware vectors' inputs (C02 go-to, 2026.08).

Per controller and engine: a full call (Mellinger on an attitude step, Brescianini on an outer-loop step)
and the mean per 1 kHz tick over the scenario (Mellinger computes on every second tick, Brescianini's outer
loop on every tenth). Plain Python: median over --reps runs of all the scenario's ticks. Compiled: the
lane loop over --lanes lanes (lane i at the scenario's row i), one call per lane, median over --reps, so
the Python-to-numba call overhead is spread over the lanes; the overhead of one call of a compiled kernel
from Python is reported separately. Speed is measured here, never asserted by a test.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "fmu_src"))
sys.path.insert(0, str(REPO / "tests"))
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402
from controller_vectors import read_inputs  # noqa: E402
from crazyflie_twin import controller_arrays as ca  # noqa: E402
from crazyflie_twin import controller_brescianini as cb  # noqa: E402
from crazyflie_twin import controller_mellinger as cm  # noqa: E402

from harness.batch import controllers as bc  # noqa: E402

RELEASE = "2026.08"
MODULES = {"mellinger": (cm, cm.controller_mellinger), "brescianini": (cb, cb.controller_brescianini)}


def plain_python(name: str, inputs, reps: int, full: bool) -> float:
    """µs per call: every tick of the scenario, with step = tick (full=False) or a computing step."""
    module, kernel = MODULES[name]
    variant, n = module.variant(RELEASE), inputs.setpoint.shape[0]
    period = 2 if module is cm else 10
    times = []
    for _ in range(reps):
        s, g, control = module.make_state(), module.default_gains(RELEASE), ca.make_control()
        sp, modes, st, se = inputs
        with np.errstate(all="ignore"):
            start = time.perf_counter()
            for k in range(n):
                kernel(variant, s, g, control, sp[k], modes[k], st[k], se[k], k * period if full else k)
            times.append((time.perf_counter() - start) / n * 1e6)
    return statistics.median(times)


def compiled_lanes(name: str, inputs, lanes: int, reps: int, full: bool) -> float:
    """ns per call inside the compiled lane loop."""
    module, _ = MODULES[name]
    loop = bc.lane_loops()[name]
    variant, n = module.variant(RELEASE), inputs.setpoint.shape[0]
    idx = np.arange(lanes) % n
    sp, modes, st, se = (np.ascontiguousarray(a[idx]) for a in inputs)
    s = np.tile(module.make_state(), (lanes, 1))
    g = np.tile(module.default_gains(RELEASE), (lanes, 1))
    control = np.tile(ca.make_control(), (lanes, 1))
    period = 2 if module is cm else 10
    loop(variant, s, g, control, sp, modes, st, se, 0)  # compile outside the timing
    times = []
    for r in range(reps):
        steps = [period * k for k in range(10)] if full else list(range(10))
        start = time.perf_counter()
        for step in steps:
            loop(variant, s, g, control, sp, modes, st, se, step + 10 * period * r)
        times.append((time.perf_counter() - start) / (len(steps) * lanes) * 1e9)
    return statistics.median(times)


def dispatch_overhead(name: str, inputs, reps: int) -> float:
    """ns per call of a compiled kernel called from Python one tick at a time (numba's dispatch included)."""
    module, _ = MODULES[name]
    kernel = bc.compile_controller_kernels()[f"controller_{name}"]
    variant, n = module.variant(RELEASE), min(2000, inputs.setpoint.shape[0])
    s, g, control = module.make_state(), module.default_gains(RELEASE), ca.make_control()
    sp, modes, st, se = inputs
    period = 2 if module is cm else 10
    kernel(variant, s, g, control, sp[0], modes[0], st[0], se[0], 0)
    times = []
    for _ in range(reps):
        start = time.perf_counter()
        for k in range(n):
            kernel(variant, s, g, control, sp[k], modes[k], st[k], se[k], k * period)
        times.append((time.perf_counter() - start) / n * 1e9)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=7)
    parser.add_argument("--lanes", type=int, default=6000)
    args = parser.parse_args()
    inputs = read_inputs(RELEASE, "C02_goto_tracking")
    print(
        f"firmware {RELEASE}, C02 inputs, median of {args.reps}; compiled: {args.lanes} lanes per loop call"
    )
    heads = ("python full", "python tick", "numba full", "numba tick", "from Python")
    print(f"{'controller':12s} " + " ".join(f"{h:>12s}" for h in heads))
    for name in MODULES:
        py_full = plain_python(name, inputs, args.reps, True)
        py_tick = plain_python(name, inputs, args.reps, False)
        nb_full = compiled_lanes(name, inputs, args.lanes, args.reps, True)
        nb_tick = compiled_lanes(name, inputs, args.lanes, args.reps, False)
        overhead = dispatch_overhead(name, inputs, args.reps)
        print(
            f"{name:12s} {py_full:9.1f} us {py_tick:9.1f} us"
            f" {nb_full:9.0f} ns {nb_tick:9.0f} ns {overhead:9.0f} ns"
        )


if __name__ == "__main__":
    main()
