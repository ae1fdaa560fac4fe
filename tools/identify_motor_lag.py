"""Identification of the first-order motor time constant from the paper's motor logs (an offline tool, not
shipped in the FMU).

Usage, from the repository root with the package installed (`pip install -e .`):
    python -m tools.identify_motor_lag
It prints the fit of each log and the joint fit that params.py's TAU_MOTOR_IDENTIFIED holds.

Data: harness/data/motor_pitch_oscillation_20s.csv (20 s aggressive pitch manoeuvre) and
harness/data/motor_step_test_0p5s.csv (0.5 s around an x-setpoint step), both at 100 Hz, from the paper's
repository (harness/data/README.md). Their pitch rate is in rad/s with positive nose up: its integral is the
logged pitch (slope 57.3 deg/rad), and it falls when the rear motors M2 + M3 speed up; the body rate of this
model (pitch > 0 nose down) is its negative.

Method (equation error on the pitch axis):
1. PWM is interpolated linearly to 1 kHz and mapped to rotor speed by eq. (13); each speed goes through the
   lag ω̇ = (ω_ss − ω)/τ.
2. The pitch moment (d/2)·k_t·(−ω1² + ω2² + ω3² − ω4²) over Iyy gives the predicted pitch acceleration. The
   firmware's gyro filter (2nd-order Butterworth, 80 Hz at 1 kHz) is applied to it, because the logged rate
   is filtered; a linear filter commutes with the derivative.
3. The measured acceleration is the central difference of the logged rate, (q[k+1] − q[k−1])/2T, which is
   exactly the mean of the true acceleration over [t_k − T, t_k + T]; the prediction is averaged the same way.
4. For each τ on a 1 ms grid a gain and an offset are fitted by linear least squares (the gain absorbs the
   unknown battery voltage and any error in k_t or Iyy; the offset the hover trim moment of the CoG
   offset), and τ is the one with the least residual.
5. The two logs disagree (about 37 ms for the 20 s manoeuvre, about 95 ms for the 0.5 s step), so the default
   is the joint fit: the τ that minimises the sum of both logs' unexplained variance fractions, each log
   weighted equally (the step log is short but is the kind of manoeuvre the validation flight is made of).
   The static map (τ = 0) explains under 10 % of the measured pitch acceleration in either log.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from crazyflie_plant.params import PRESETS

FS = 1000.0  # Hz, grid of the prediction
GYRO_LPF_HZ = 80.0  # firmware gyro filter cutoff (docs/FIRMWARE.md: lpf2p 1 kHz / 80 Hz)


@dataclass(frozen=True)
class LagFit:
    tau: float  # s
    rms: float  # rad/s2, residual of the equation error at tau
    rms_static: float  # rad/s2, residual with tau = 0 (the paper's static map)
    gain: float  # measured / predicted moment
    offset: float  # rad/s2
    r2: float  # share of the measured acceleration variance explained at tau


def load_log(path: Path | str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, pwm[4, n], body pitch rate q in rad/s, positive nose down) from a motor log CSV."""
    data = np.genfromtxt(path, delimiter=",", names=True)
    rate_column = "pitch_rate" if "pitch_rate" in data.dtype.names else "true_pitch_rate"
    pwm = np.vstack([data[f"m{i}_pwm"] for i in range(1, 5)])
    return data["t_s"], pwm, -data[rate_column]


def _butterworth_80hz(x: np.ndarray) -> np.ndarray:
    ratio = FS / GYRO_LPF_HZ
    ohm = math.tan(math.pi / ratio)
    c = 1.0 + 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm
    b0 = ohm * ohm / c
    a1 = 2.0 * (ohm * ohm - 1.0) / c
    a2 = (1.0 - 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm) / c
    y = np.empty_like(x)
    d1 = d2 = 0.0
    for k, value in enumerate(x):
        d0 = value - a1 * d1 - a2 * d2
        y[k] = b0 * (d0 + 2.0 * d1 + d2)
        d2, d1 = d1, d0
    return y


def predicted_acceleration(
    t: np.ndarray, pwm: np.ndarray, tau: float, gyro_filter: bool = True
) -> np.ndarray:
    """Pitch acceleration (rad/s2, nose down positive) on the 1 kHz grid t[0]..t[-1], before any gain."""
    p = PRESETS["best"]
    grid = np.arange(t[0], t[-1] + 0.5 / FS, 1.0 / FS)
    speeds = []
    for row in pwm:
        target = (p.rpm_per_pwm * np.interp(grid, t, row) + p.rpm_offset) * 2.0 * math.pi / 60.0
        if tau > 0.0:
            # exact discretisation of the lag for the target held at its mid-millisecond value
            a = math.exp(-1.0 / (FS * tau))
            held = 0.5 * (target[1:] + target[:-1])
            w = np.empty_like(target)
            w[0] = target[0]
            for k in range(1, len(target)):
                w[k] = a * w[k - 1] + (1.0 - a) * held[k - 1]
            target = w
        speeds.append(target)
    w1, w2, w3, w4 = speeds
    acc = 0.5 * p.d * p.k_t * (-(w1**2) + w2**2 + w3**2 - w4**2) / p.iyy
    return _butterworth_80hz(acc) if gyro_filter else acc


TAU_GRID = np.arange(0.0, 0.1505, 0.001)


def lag_curve(
    t: np.ndarray, pwm: np.ndarray, q: np.ndarray, taus: np.ndarray = TAU_GRID, gyro_filter: bool = True
) -> list[tuple[float, float, float, float]]:
    """(rms, tau, gain, offset) of the equation error for each τ (see the module docstring)."""
    period = float(np.median(np.diff(t)))
    inner = np.arange(1, len(t) - 1)
    measured = (q[inner + 1] - q[inner - 1]) / (2.0 * period)
    k0 = np.round((t[inner - 1] - t[0]) * FS).astype(int)
    k1 = np.round((t[inner + 1] - t[0]) * FS).astype(int)
    results = []
    for tau in taus:
        acc = predicted_acceleration(t, pwm, float(tau), gyro_filter)
        cumulative = np.concatenate([[0.0], np.cumsum(acc)]) / FS
        predicted = (cumulative[k1] - cumulative[k0]) / (2.0 * period)
        design = np.vstack([predicted, np.ones_like(predicted)]).T
        coef = np.linalg.lstsq(design, measured, rcond=None)[0]
        rms = float(np.sqrt(np.mean((measured - design @ coef) ** 2)))
        results.append((rms, float(tau), float(coef[0]), float(coef[1])))
    return results


def _measured_variance(t: np.ndarray, q: np.ndarray) -> float:
    period = float(np.median(np.diff(t)))
    return float(np.var((q[2:] - q[:-2]) / (2.0 * period)))


def fit_lag(
    t: np.ndarray, pwm: np.ndarray, q: np.ndarray, taus: np.ndarray = TAU_GRID, gyro_filter: bool = True
) -> LagFit:
    """The τ of the least equation error in one log, with its gain, offset and residuals."""
    results = lag_curve(t, pwm, q, taus, gyro_filter)
    best = min(results)
    r2 = 1.0 - best[0] ** 2 / _measured_variance(t, q)
    return LagFit(tau=best[1], rms=best[0], rms_static=results[0][0], gain=best[2], offset=best[3], r2=r2)


def fit_joint(logs: list[tuple[np.ndarray, np.ndarray, np.ndarray]], taus: np.ndarray = TAU_GRID) -> float:
    """The τ minimising the sum of the logs' unexplained variance fractions (each log weighted equally)."""
    total = np.zeros(len(taus))
    for t, pwm, q in logs:
        rms = np.array([r[0] for r in lag_curve(t, pwm, q, taus)])
        total += rms**2 / _measured_variance(t, q)
    return float(taus[int(np.argmin(total))])


def main() -> None:
    from harness.resources import data_file

    names = ("motor_pitch_oscillation_20s.csv", "motor_step_test_0p5s.csv")
    logs = [load_log(data_file(name)) for name in names]
    for name, (t, pwm, q) in zip(names, logs, strict=True):
        for gyro_filter in (True, False):
            fit = fit_lag(t, pwm, q, gyro_filter=gyro_filter)
            print(
                f"{name:34s} gyro filter {'on ' if gyro_filter else 'off'}: tau {fit.tau * 1e3:5.1f} ms, "
                f"rms {fit.rms:6.2f} rad/s2 (static map {fit.rms_static:6.2f}), gain {fit.gain:.3f}, "
                f"offset {fit.offset:6.2f} rad/s2, R2 {fit.r2:.3f}"
            )
    tau = fit_joint(logs)
    print(f"joint fit (both logs, equal weight, gyro filter on): tau {tau * 1e3:.1f} ms")
    for name, (t, pwm, q) in zip(names, logs, strict=True):
        rms = lag_curve(t, pwm, q, np.array([tau]))[0][0]
        print(f"  {name:34s} R2 at the joint tau {1.0 - rms**2 / _measured_variance(t, q):.3f}")


if __name__ == "__main__":
    main()
