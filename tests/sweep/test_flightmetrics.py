"""Trajectory metrics against closed-form responses: first- and second-order steps, a constant tilt, constant
rotor speeds, known saturation windows."""

from __future__ import annotations

import math

import numpy as np
import pytest

from harness.cosim.recorder import FlightResult
from harness.validation.flightmetrics import (
    METRIC_NAMES,
    energy_j,
    find_steps,
    flight_metrics,
    max_speed,
    max_tilt_deg,
    saturation_s,
    step_responses,
)

DT = 0.001
COLUMNS = ["t_s", "sp_active", "x_sp", "y_sp", "z_sp", "yaw_sp", "x", "y", "z", "vx", "vy", "vz"]
COLUMNS += ["roll", "pitch", "yaw", "m1", "m2", "m3", "m4", "omega1", "omega2", "omega3", "omega4"]


def flight(duration: float, **signals) -> FlightResult:
    """A result with every column zero (setpoint active) except the given ones (arrays or functions of t)."""
    t = np.arange(0.0, duration + DT / 2, DT)
    data = {c: np.zeros_like(t) for c in COLUMNS}
    data["t_s"], data["sp_active"] = t, np.ones_like(t)
    data.update({k: 30000.0 + 0 * t for k in ("m1", "m2", "m3", "m4")})
    for name, value in signals.items():
        data[name] = value(t) if callable(value) else np.asarray(value, dtype=float) + 0 * t
    return FlightResult(COLUMNS, {}, np.column_stack([data[c] for c in COLUMNS]), "ok")


def step_at(t0: float, before: float, after: float):
    return lambda t: np.where(t >= t0, after, before)


def first_order(t0: float, before: float, after: float, tau: float):
    return lambda t: np.where(t >= t0, after + (before - after) * np.exp(-(t - t0) / tau), before)


def test_first_order_step_rise_and_settling_are_tau_ln9_and_tau_ln50():
    tau = 0.2
    res = flight(4.0, y_sp=step_at(1.0, 0.0, 0.5), y=first_order(1.0, 0.0, 0.5, tau))
    (step,) = step_responses(res)
    assert step.channel == "y" and step.t0_s == pytest.approx(1.0)
    assert step.rise_s == pytest.approx(tau * math.log(9.0), abs=2 * DT)
    assert step.settling_s == pytest.approx(tau * math.log(50.0), abs=2 * DT)
    assert step.overshoot_pct == 0.0


def test_second_order_step_overshoot_and_peak_time_match_the_closed_form():
    zeta, wn = 0.3, 8.0
    wd = wn * math.sqrt(1 - zeta * zeta)

    def response(t):
        s = np.clip(t - 1.0, 0.0, None)
        y = 1 - np.exp(-zeta * wn * s) * (np.cos(wd * s) + zeta / math.sqrt(1 - zeta * zeta) * np.sin(wd * s))
        return np.where(t >= 1.0, -0.4 - 1.0 * y, -0.4)  # a downward step of 1 m: sign must not matter

    res = flight(6.0, z_sp=step_at(1.0, -0.4, -1.4), z=response)
    (step,) = step_responses(res)
    assert step.overshoot_pct == pytest.approx(
        100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rel=1e-3
    )
    assert step.peak_s == pytest.approx(math.pi / wd, abs=2 * DT)
    # 2 % settling of the envelope: exp(-ζ·ωn·t)/sqrt(1-ζ²) = 0.02 bounds the true value from above
    assert 0.0 < step.settling_s <= math.log(50 * 1 / math.sqrt(1 - zeta**2)) / (zeta * wn)


def test_a_response_still_outside_the_band_at_the_window_end_has_not_settled():
    res = flight(2.0, x_sp=step_at(1.0, 0.0, 1.0), x=first_order(1.0, 0.0, 1.0, 1.0))
    metrics = flight_metrics(res)
    assert math.isnan(metrics["x_settling_s"]) and math.isnan(metrics["settling_s"])
    assert metrics["steps_unsettled"] == 1.0


def test_take_off_is_not_a_step_and_the_next_change_ends_a_window():
    active = lambda t: (t >= 0.5).astype(float)  # noqa: E731
    res = flight(
        3.0, sp_active=active, z_sp=step_at(0.5, 0.0, 0.5), x_sp=step_at(1.0, 0.0, 1.0),
        y_sp=step_at(2.0, 0.0, 1.0),
    )  # fmt: skip
    steps = find_steps(res)
    assert [(ch, before, after) for ch, _, _, before, after in steps] == [("x", 0.0, 1.0), ("y", 0.0, 1.0)]
    t = res["t_s"]
    assert t[steps[0][2]] == pytest.approx(2.0)  # the x window ends where the y step begins


def test_yaw_step_across_pi_is_scored_the_short_way():
    # setpoint from 170 deg to -170 deg (a 20 deg step past +-180); the response wraps
    before, after = math.radians(170), math.radians(-170)
    target_unwrapped = math.radians(190)
    y = first_order(1.0, before, target_unwrapped, 0.1)
    res = flight(3.0, yaw_sp=step_at(1.0, before, after), yaw=lambda t: np.angle(np.exp(1j * y(t))))
    (step,) = step_responses(res)
    assert step.rise_s == pytest.approx(0.1 * math.log(9.0), abs=2 * DT)


def test_tilt_of_equal_roll_and_pitch_is_the_body_axis_angle():
    a = math.radians(20.0)
    res = flight(1.0, roll=a, pitch=-a)
    # body z in world: (sin p·cos r..., ) ; cos(tilt) = cos(roll)·cos(pitch) = cos²(20°)
    assert max_tilt_deg(res) == pytest.approx(math.degrees(math.acos(math.cos(a) ** 2)))


def test_max_speed_is_the_norm_of_the_velocity():
    res = flight(1.0, vx=3.0, vy=-4.0, vz=lambda t: np.where(t > 0.5, 12.0, 0.0))
    assert max_speed(res) == pytest.approx(13.0)


def test_saturation_counts_idle_and_cap_only_while_the_setpoint_is_active():
    res = flight(
        2.0,
        sp_active=lambda t: (t < 1.5).astype(float),
        m2=lambda t: np.where((t >= 0.2) & (t < 0.3), 65535.0, 30000.0),  # 0.1 s at the cap
        m4=lambda t: np.where(t >= 1.0, 0.0, 30000.0),  # idle from 1.0 s, counted until 1.5 s only
    )
    assert saturation_s(res) == pytest.approx(0.1 + 0.5, abs=2 * DT)


def test_energy_of_constant_rotor_speeds_is_four_kq_omega_cubed_times_t():
    k_q, omega = 7.2385e-10, 1650.0
    res = flight(2.0, **{f"omega{k}": omega for k in range(1, 5)})
    assert energy_j(res, k_q) == pytest.approx(4 * k_q * omega**3 * 2.0, rel=1e-9)
    assert math.isnan(energy_j(res, None))


def test_every_row_has_every_metric():
    assert list(flight_metrics(flight(1.0))) == list(METRIC_NAMES)
    assert flight_metrics(flight(1.0))["n_steps"] == 0.0
