"""The twin's PID and low-pass kernels give the same bits as plain Python (the FMU) and compiled (the lanes).

The inputs are the hard cases of the firmware's arithmetic: NaN and infinities (the D term's NaN guard, the
filter's isfinite fallback, fminf/fmaxf's NaN rule in the clamps), -0.0, yaw errors either side of +-180 deg,
integrals at their limit, in float32 (the firmware) and float64 (the seed's Simulink double), with every
flag combination and both D-term kinds and integral-limit kinds.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from crazyflie_twin import pid as P
from crazyflie_twin.pid import new_pid, pid_init, pid_update

from harness.batch.compiled import TWIN

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")  # inf - inf in plain numpy scalars

_HARD = [0.0, -0.0, 1.5, -179.5, 179.5, 181.0, -181.0, 4999.0, 1e30, -1e30, np.inf, -np.inf, np.nan]


def _bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a).tobytes()


@pytest.mark.parametrize("num", [np.float32, float])
@pytest.mark.parametrize(
    ("d_on_measurement", "limit_on_state", "d_filter"), list(itertools.product([True, False], repeat=3))
)
def test_pid_update_is_the_same_plain_and_compiled(num, d_on_measurement, limit_on_state, d_filter) -> None:
    rng = np.random.default_rng(7)
    plain = new_pid(num, d_on_measurement, limit_on_state)
    pid_init(plain, 0.0, 25.0, 1.0, 0.5, 0.1, 0.002, 500.0, 20.0, d_filter)
    plain[P.I_LIMIT] = 20.0
    plain[P.OUTPUT_LIMIT] = 30.0
    fast = plain.copy()
    compiled = TWIN["pid_update"]
    dtype = plain.dtype.type
    values = _HARD + list(rng.normal(0.0, 200.0, 40))
    for step, (desired, measured) in enumerate(itertools.product(values[:20], values[:20])):
        is_yaw, update_error = step % 2 == 0, step % 3 != 0
        d, m = dtype(desired), dtype(measured)
        out_plain = pid_update(plain, d, m, is_yaw, update_error)
        out_fast = compiled(fast, d, m, is_yaw, update_error)
        assert _bits(np.array([out_plain], dtype=dtype)) == _bits(np.array([out_fast], dtype=dtype)), step
        assert _bits(plain) == _bits(fast), step
        if step % 50 == 0:
            TWIN["pid_reset"](fast, m)
            P.pid_reset(plain, m)
