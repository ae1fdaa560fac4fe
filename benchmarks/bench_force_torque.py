"""Cost of the kernels the stabilizer adds around Mellinger and Brescianini: powerDistributionForceTorque
(crazyflie_twin.power_distribution_force_torque) and the state quaternion from the state's angles
(controller_full_state.state_quaternion). Plain Python (as the FMU runs them) in microseconds per call, and
the same kernels compiled with numba (harness.batch.controllers) in nanoseconds per call, inside a compiled
loop over --calls calls, measured in the same run; medians over --reps. Speed is measured here, never
asserted by a test.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "fmu_src"))
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402
from crazyflie_twin import controller_arrays as ca  # noqa: E402
from crazyflie_twin import controller_full_state as fs  # noqa: E402
from crazyflie_twin import power_distribution_force_torque as ft  # noqa: E402

from harness.batch.compiled import compile_kernel  # noqa: E402
from harness.batch.controllers import compile_controller_kernels  # noqa: E402

_force_torque = ft.power_distribution_force_torque
_state_quaternion = fs.state_quaternion


def mixer_loop(k, control, out, calls):  # noqa: ANN001, ANN201 - compiled below
    for _ in range(calls):
        _force_torque(k, control, out)


def quaternion_loop(st, calls):  # noqa: ANN001, ANN201 - compiled below
    for _ in range(calls):
        _state_quaternion(st)


def _median_us(func, reps: int, calls: int) -> float:  # noqa: ANN001
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for _ in range(calls):
            func()
        times.append((time.perf_counter() - t0) / calls * 1e6)
    return statistics.median(times)


def _median_ns(func, reps: int, calls: int) -> float:  # noqa: ANN001
    func(1)  # compile
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        func(calls)
        times.append((time.perf_counter() - t0) / calls * 1e9)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=7)
    parser.add_argument("--calls", type=int, default=200_000)
    args = parser.parse_args()
    k = ft.force_torque_constants("2026.08", "2.1+")
    control = ca.make_control()
    control[ca.CTRL_THRUST_SI], control[ca.CTRL_TORQUE_X], control[ca.CTRL_TORQUE_Z] = 0.32, 2e-4, 1e-4
    out = np.zeros(4, dtype=np.int64)
    st = ca.make_state()
    st[ca.ST_ROLL], st[ca.ST_PITCH], st[ca.ST_YAW] = 3.0, -2.0, 45.0
    kernels = compile_controller_kernels()
    mixer = compile_kernel(mixer_loop, {"_force_torque": kernels["power_distribution_force_torque"]})
    quat = compile_kernel(quaternion_loop, {"_state_quaternion": kernels["state_quaternion"]})
    py_calls = max(1, args.calls // 50)
    rows = (
        ("force/torque mixer", _median_us(lambda: _force_torque(k, control, out), args.reps, py_calls),
         _median_ns(lambda n: mixer(k, control, out, n), args.reps, args.calls)),
        ("state quaternion", _median_us(lambda: _state_quaternion(st), args.reps, py_calls),
         _median_ns(lambda n: quat(st, n), args.reps, args.calls)),
    )  # fmt: skip
    print(f"median of {args.reps}; plain Python {py_calls} calls, compiled {args.calls} calls in a loop")
    for name, py_us, nb_ns in rows:
        print(f"{name:20s} {py_us:8.2f} us plain Python {nb_ns:8.1f} ns compiled")


if __name__ == "__main__":
    main()
