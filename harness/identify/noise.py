"""The noise floor of a flight log: how far the logged channels scatter while the vehicle hovers.

Hover samples are those at least HOVER_SETTLE_S after the last setpoint change, so the step responses are
over. The floor of x, y, z and yaw is the spread about the setpoint there; of roll and pitch the spread about
zero (a hover is level; the log holds no attitude setpoint); of the PWM and vbat channels the spread about
their 1 s moving mean, because their hover level drifts with the battery and is not known a priori. The
spread is the robust RMS, 1.4826·median|deviation| (equal to the RMS for Gaussian noise): in the paper's
flight some z steps take longer than 3 s to settle, and their tails would otherwise count as noise (plain
RMS of z: 3.5 cm; robust: 0.71 cm). These are the weights of the identification residual: a channel counts
in units of its own floor.
"""

from __future__ import annotations

import numpy as np

HOVER_SETTLE_S = 3.0
MOVING_MEAN_S = 1.0
ROBUST_RMS = 1.4826  # RMS / median|x| of a zero-mean Gaussian
SETPOINT_OF = {"x_m": "x_sp_m", "y_m": "y_sp_m", "z_m": "z_sp_m", "yaw_deg": "yaw_sp_deg"}
ABOUT_MEAN = ("m1_pwm", "m2_pwm", "m3_pwm", "m4_pwm", "vbat_v")


def hover_mask(log) -> np.ndarray:  # noqa: ANN001 - a harness.cosim.csvtable.Table
    """True at the samples HOVER_SETTLE_S or more after the last setpoint change."""
    t = np.asarray(log["t_s"], dtype=float)
    changed = np.zeros(t.size, dtype=bool)
    for name in ("x_sp_m", "y_sp_m", "z_sp_m", "yaw_sp_deg"):
        if name in log:
            sp = np.asarray(log[name], dtype=float)
            changed[1:] |= sp[1:] != sp[:-1]
    last_change = np.maximum.accumulate(np.where(changed, t, t[0]))
    return t - last_change >= HOVER_SETTLE_S


def _moving_mean(values: np.ndarray, t: np.ndarray) -> np.ndarray:
    period = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    width = max(1, int(round(MOVING_MEAN_S / period)))
    kernel = np.ones(width) / width
    return np.convolve(values, kernel, mode="same")


def noise_floor(log) -> dict[str, float]:  # noqa: ANN001
    """Log column -> its hover noise floor, in the column's unit (m, deg, counts, V)."""
    hover = hover_mask(log)
    if hover.sum() < 10:
        raise ValueError(
            f"{log.path}: fewer than 10 hover samples ({HOVER_SETTLE_S} s after a setpoint change): "
            "cannot estimate the noise floor"
        )
    t = np.asarray(log["t_s"], dtype=float)
    out: dict[str, float] = {}
    for name in ("x_m", "y_m", "z_m", "roll_deg", "pitch_deg", "yaw_deg", *ABOUT_MEAN):
        if name not in log:
            continue
        values = np.asarray(log[name], dtype=float)
        if name in SETPOINT_OF:
            dev = values - np.asarray(log[SETPOINT_OF[name]], dtype=float)
            if name == "yaw_deg":
                dev = (dev + 180.0) % 360.0 - 180.0
        elif name in ABOUT_MEAN:
            dev = values - _moving_mean(values, t)
        else:
            dev = values
        floor = ROBUST_RMS * float(np.median(np.abs(dev[hover])))
        if floor > 0.0 and np.isfinite(floor):
            out[name] = floor
    return out
