"""The motor-lag identification recovers a known time constant from a synthetic log of the plant model."""

from __future__ import annotations

import numpy as np
import pytest
from plant_support import REPO  # noqa: F401  (import path for crazyflie_plant)

from harness.resources import data_file

# plant_support puts fmu_src on sys.path in a plain checkout, so it comes first
# isort: split
from crazyflie_plant import Plant, params_for_preset

from tools.identify_motor_lag import fit_lag, load_log


def _synthetic_log(tau: float, seconds: float = 4.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pitch-only multisine PWM excitation at 100 Hz, flown at 1 kHz with linearly interpolated PWM."""
    t = np.arange(0.0, seconds + 1e-9, 0.01)
    pitch = sum(600.0 * np.sin(2.0 * np.pi * f * t) for f in (0.7, 1.9, 3.7, 6.1, 9.3))
    base = 45000.0
    pwm = np.vstack([base - pitch, base + pitch, base + pitch, base - pitch])
    plant = Plant(
        params_for_preset("paper-lag", tau_motor=tau, g=0.0, ground=False, z0=1.0, battery="constant")
    )
    plant.set_pwm(base, base, base, base)
    plant.do_step(0.0, 1.0)  # rotors settle at the base speed, no moment yet
    q = [plant.q]
    for k in range(1, t.size):
        for j in range(10):
            s = (j + 0.5) / 10.0
            plant.set_pwm(*((1.0 - s) * pwm[:, k - 1] + s * pwm[:, k]))
            plant.do_step(1.0 + t[k - 1] + j * 1e-3, 1e-3)
        q.append(plant.q)
    return t, pwm, np.array(q)


@pytest.mark.parametrize("tau", [0.02, 0.05, 0.09])
def test_identification_recovers_the_lag_of_a_synthetic_log(tau):
    t, pwm, q = _synthetic_log(tau)
    fit = fit_lag(t, pwm, q, taus=np.arange(0.010, 0.1005, 0.001), gyro_filter=False)
    assert abs(fit.tau - tau) <= 0.0025  # two 1 ms grid points
    assert fit.r2 > 0.97
    assert fit.rms < 0.5 * fit.rms_static  # the lag matters for the fit, so the test can fail


def test_motor_logs_read_with_the_body_pitch_sign():
    # rear motors M2 + M3 up at the x step (t = 0.26 s) pitch the nose down: q must become positive
    t, pwm, q = load_log(data_file("motor_step_test_0p5s.csv"))
    k = int(np.searchsorted(t, 0.26))
    assert (pwm[1, k] + pwm[2, k]) - (pwm[0, k] + pwm[3, k]) > 40000
    assert q[k + 6] > 5.0


@pytest.mark.slow
def test_shipped_motor_time_constant_is_the_joint_fit_of_the_motor_logs():
    from crazyflie_plant.params import TAU_MOTOR_IDENTIFIED

    from tools.identify_motor_lag import fit_joint

    names = ("motor_pitch_oscillation_20s.csv", "motor_step_test_0p5s.csv")
    logs = [load_log(data_file(n)) for n in names]
    assert fit_joint(logs) == pytest.approx(TAU_MOTOR_IDENTIFIED, abs=5e-4)
