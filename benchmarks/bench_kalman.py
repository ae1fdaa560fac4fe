"""Cost of the twin's Kalman filter kernels (crazyflie_twin.kalman_core, estimator_kalman): plain Python and
compiled (harness.batch.compiled.compile_kernel), measured in the same run.

Per call of predict, add_process_noise, update_with_position (three scalar updates), finalize (after an
update, so that it does its work) and per 1 ms driver tick (kalman_tick) averaged over a firmware-vector
scenario's inputs (tests/data/kalman). The compiled figures run the calls inside a compiled loop, so they
exclude numba's Python-call overhead. Medians of --reps runs. Speed is measured here, never asserted by a
test.
"""

from __future__ import annotations

import argparse
import csv
import gzip
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "fmu_src"))
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402
from crazyflie_twin import estimator_kalman, kalman_core  # noqa: E402

f32 = np.float32
ZERO = f32(0.0)
ONE = f32(1.0)
HOVER_ACC = f32(9.81)
SMALL_RATE = f32(0.01)
POS = (f32(0.001), f32(-0.002), f32(1.0), f32(0.01))
ATT_ERROR = f32(2e-3)
DATA = REPO / "tests" / "data" / "kalman"
_INPUT_FLOATS = (
    "gyro_x_dps", "gyro_y_dps", "gyro_z_dps", "acc_x_g", "acc_y_g", "acc_z_g",
    "pos_x", "pos_y", "pos_z", "pos_std",
)  # fmt: skip


def read_inputs(release: str, scenario: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(now_ms, flying, has_pos, floats) of a scenario's inputs file; floats: gyro, acc, position, std."""
    with gzip.open(DATA / release / f"ekf_{scenario}_inputs.csv.gz", "rt", newline="") as fh:
        rows = list(csv.DictReader(fh))
    now = np.array([int(r["now_ms"]) for r in rows], dtype=np.int64)
    flying = np.array([r["flying"] == "1" for r in rows])
    has_pos = np.array([r["has_pos"] == "1" for r in rows])
    floats = np.array([[f32(r[c] or 0.0) for c in _INPUT_FLOATS] for r in rows], dtype=np.float32)
    return now, flying, has_pos, floats


def run_ticks(x, P, meta, est, drv, params, now, flying, has_pos, floats):  # noqa: ANN001, ANN201, PLR0913
    """kalman_tick over a whole inputs file (gyro and acc every tick, position when has_pos)."""
    z = ZERO
    one = ONE
    for t in range(now.shape[0]):
        v = floats[t]
        kalman_tick(  # noqa: F821 - bound to the kernel by compile_kernel or by the caller's globals
            x, P, meta, est, drv, params, now[t], flying[t], True, v[0], v[1], v[2], True, v[3], v[4], v[5],
            has_pos[t], v[6], v[7], v[8], v[9], False, z, z, z, z, z, z, one, z, z,
        )  # fmt: skip


def loop_predict(x, P, meta, params, n):  # noqa: ANN001, ANN201
    z = ZERO
    for i in range(n):
        predict(x, P, meta, params, z, z, HOVER_ACC, SMALL_RATE, z, z, 10 * (i + 1), True)  # noqa: F821


def loop_process_noise(P, meta, params, n):  # noqa: ANN001, ANN201
    for i in range(n):
        add_process_noise(P, meta, params, i + 1)  # noqa: F821


def loop_position(x, P, meta, n):  # noqa: ANN001, ANN201
    for _ in range(n):
        update_with_position(x, P, meta, POS[0], POS[1], POS[2], POS[3])  # noqa: F821


def loop_finalize(x, P, meta, n):  # noqa: ANN001, ANN201
    for _ in range(n):
        meta[0] = 1  # isUpdated, as a prediction or a measurement leaves it
        x[6] = ATT_ERROR  # an attitude error to move into the quaternion
        finalize(x, P, meta)  # noqa: F821


_LOOPS = {
    "run_ticks": (run_ticks, "kalman_tick"),
    "loop_predict": (loop_predict, "predict"),
    "loop_process_noise": (loop_process_noise, "add_process_noise"),
    "loop_position": (loop_position, "update_with_position"),
    "loop_finalize": (loop_finalize, "finalize"),
}


def _bound(kernels: dict, compiled: bool) -> dict:
    """The loops with their kernel bound: plain Python (globals patched) or compiled."""
    import types

    out = {}
    for name, (func, kernel) in _LOOPS.items():
        globals_ = dict(func.__globals__)
        globals_[kernel] = kernels[kernel]
        clone = types.FunctionType(func.__code__, globals_, func.__name__)
        if compiled:
            from harness.batch.compiled import compile_kernel

            clone = compile_kernel(clone, {kernel: kernels[kernel]})
        out[name] = clone
    return out


def _plain_kernels() -> dict:
    return {
        "kalman_tick": estimator_kalman.kalman_tick,
        "predict": kalman_core.predict,
        "add_process_noise": kalman_core.add_process_noise,
        "update_with_position": kalman_core.update_with_position,
        "finalize": kalman_core.finalize,
    }


def _compiled_kernels() -> dict:
    sys.path.insert(0, str(REPO / "tests"))
    import kalman_vectors

    k = kalman_vectors.compiled_kernels()
    return {name: getattr(k, name) for name in _plain_kernels()}


def measure(loops: dict, inputs: tuple, n: int, reps: int) -> dict[str, float]:
    """Median seconds per call of each measured operation."""
    names = ("predict", "process_noise", "position", "finalize", "tick")
    out: dict[str, list[float]] = {k: [] for k in names}
    now, flying, has_pos, floats = inputs
    for _ in range(reps):
        state = estimator_kalman.make_kalman("2026.08", 0)
        x, P, meta, est, drv, params = state
        kalman_core.add_process_noise(P, meta, params, 1)
        t0 = time.perf_counter()
        loops["loop_predict"](x, P, meta, params, n)
        out["predict"].append((time.perf_counter() - t0) / n)

        x, P, meta, est, drv, params = estimator_kalman.make_kalman("2026.08", 0)
        t0 = time.perf_counter()
        loops["loop_process_noise"](P, meta, params, n)
        out["process_noise"].append((time.perf_counter() - t0) / n)

        x, P, meta, est, drv, params = estimator_kalman.make_kalman("2026.08", 0)
        kalman_core.add_process_noise(P, meta, params, 1)
        t0 = time.perf_counter()
        loops["loop_position"](x, P, meta, n)
        out["position"].append((time.perf_counter() - t0) / n)

        x, P, meta, est, drv, params = estimator_kalman.make_kalman("2026.08", 0)
        kalman_core.add_process_noise(P, meta, params, 1)
        t0 = time.perf_counter()
        loops["loop_finalize"](x, P, meta, n)
        out["finalize"].append((time.perf_counter() - t0) / n)

        x, P, meta, est, drv, params = estimator_kalman.make_kalman("2026.08", 0)
        t0 = time.perf_counter()
        loops["run_ticks"](x, P, meta, est, drv, params, now, flying, has_pos, floats)
        out["tick"].append((time.perf_counter() - t0) / len(now))
    return {k: statistics.median(v) for k, v in out.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="E02_step_x", help="vector scenario for the tick figure")
    parser.add_argument("--calls", type=int, default=300, help="calls per measured operation (plain Python)")
    parser.add_argument("--reps", type=int, default=5)
    args = parser.parse_args()
    known = sorted(p.name[4:-14] for p in (DATA / "2026.08").glob("ekf_*_inputs.csv.gz"))
    if args.scenario not in known:
        parser.error(f"no vector scenario {args.scenario!r}; known: {', '.join(known)}")
    if args.reps < 1 or args.calls < 1:
        parser.error("--reps and --calls must be at least 1")
    inputs = read_inputs("2026.08", args.scenario)
    plain = measure(_bound(_plain_kernels(), False), inputs, args.calls, args.reps)
    compiled_loops = _bound(_compiled_kernels(), True)
    short = tuple(a[:20] for a in inputs)
    measure(compiled_loops, short, 2, 1)  # compile every loop before timing
    compiled = measure(compiled_loops, inputs, 100 * args.calls, args.reps)
    labels = {
        "predict": "predict",
        "process_noise": "add_process_noise",
        "position": "update_with_position (x, y, z)",
        "finalize": "finalize (attitude moved)",
        "tick": f"kalman_tick, mean over {args.scenario}",
    }
    print(f"{'call':40s} {'plain Python':>14s} {'compiled':>12s}")
    for key, label in labels.items():
        print(f"{label:40s} {plain[key] * 1e6:11.1f} us {compiled[key] * 1e9:9.0f} ns")


if __name__ == "__main__":
    main()
