"""Closed-loop flights through both real FMUs, checked against what physics and the firmware's limits fix.

Limits from docs/FIRMWARE.md §4: the position PIDs' output (the velocity setpoint) is capped at 1.1 m/s, the
velocity PIDs' output (the attitude setpoint) at 20 deg per axis. A 1 m step asks for 2 m/s (kp = 2), so the
velocity cap is reached and the step takes at least 1 m / 1.1 m/s minus what overshoot buys. The flight
log shows the real vehicle peaking at 1.22 m/s during its x step (finite differences of
harness/data/flight230_validation.csv between 10 and 15 s), so a peak speed above 1.1 m/s by up to 20 % is
physical: the attitude loop lags the velocity setpoint.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from harness.cosim.fmi import Master
from harness.cosim.inprocess import make_models, run_direct
from harness.cosim.setpoints import default_scenario, schedule_from_table
from harness.resources import data_file
from harness.validation.configurations import INITIAL_POSE
from harness.validation.logs import load_flight_log

V_CAP = 1.1  # m/s, docs/FIRMWARE.md §4
TILT_CAP = 20.0  # deg per axis, docs/FIRMWARE.md §4


def _window(res, a: float, b: float) -> np.ndarray:
    t = res["t_s"]
    return (t >= a - 1e-9) & (t < b - 1e-9)


@pytest.fixture(scope="module")
def log_flight(plant_fmu, controller_fmu):
    """The first 25 s of the paper's flight (hover, 1 m x step, hover) from (0, 0, 0.5) m at rest."""
    schedule = schedule_from_table(load_flight_log(data_file("flight230_validation.csv")))
    master = Master(
        plant_fmu, controller_fmu, plant_params=dict(INITIAL_POSE), controller_params={"release": "2023.11"}
    )
    return schedule, master.run(schedule, 25_000, progress=False)


def test_hover_height_settles_on_the_setpoint(log_flight):
    _, res = log_flight
    assert res.ok, res.message
    # The z position PI (kp 2, ki 0.5, docs/FIRMWARE.md §4) leaves one slow first-order mode with rate
    # ki/kp = 0.25 /s: after the start transient the error decays like exp(-t/4 s), without oscillating.
    err = res["z"][_window(res, 5.0, 10.0)] - 0.5
    assert abs(err[-1]) < 0.01
    assert abs(err[-1]) < 0.5 * abs(err[0])  # exp(-5/4) = 0.29
    assert (np.sign(err) == np.sign(err[0])).all()
    hover = _window(res, 5.0, 10.0)
    assert np.abs(res["x"][hover]).max() < 0.005 and np.abs(res["y"][hover]).max() < 0.005


def test_x_step_reaches_the_setpoint_within_the_firmware_limits(log_flight):
    _, res = log_flight
    step = _window(res, 10.0, 20.0)
    t, x = res["t_s"][step], res["x"][step]
    speed = np.hypot(res["vx"][step], res["vy"][step])
    assert 0.9 * V_CAP < speed.max() < 1.2 * V_CAP  # the cap is reached, and bounds the speed
    assert np.degrees(np.abs(res["pitch"][step])).max() < TILT_CAP + 0.5
    t_reach = t[np.argmax(x > 0.95)] - 10.0
    assert 0.95 / (1.2 * V_CAP) < t_reach < 3.0
    assert np.abs(x[t >= 15.0] - 1.0).max() < 0.01  # settled on the step's setpoint (logged 1.0 m)


def test_direct_path_is_bit_identical_to_the_fmi_path(log_flight):
    schedule, res = log_flight
    plant, ctrl = make_models("best", "2023.11", dict(INITIAL_POSE))
    direct = run_direct(plant, ctrl, schedule, 25_000, progress=False)
    assert direct.columns == res.columns
    np.testing.assert_array_equal(direct.data, res.data)


def test_default_scenario_takes_off_flies_steps_and_lands(plant_fmu, controller_fmu):
    schedule, end_ms = default_scenario()
    res = Master(plant_fmu, controller_fmu).run(schedule, end_ms, progress=False)
    assert res.ok, res.message
    before = _window(res, 0.0, 1.0)
    assert (res["z"][before] == 0.0).all() and (res["m1"][before] == 0).all()  # on the floor, motors off
    assert res["z"][_window(res, 6.0, 10.0)].min() > 0.45  # took off to the 0.5 m hover
    assert np.abs(res["z"][_window(res, 24.0, 25.0)] - 1.0).max() < 0.03  # z step to 1 m
    yaw = np.degrees(res["yaw"][_window(res, 29.0, 30.0)])
    assert np.abs(yaw - 90.0).max() < 3.0
    assert math.isclose(res["z"][-1], 0.0, abs_tol=1e-9)  # landed on the floor
    off = _window(res, 39.01, 41.1)  # the tick at 39.000 s is odd: no attitude pass yet (§1)
    assert (res["m1"][off] == 0).all() and (res["m4"][off] == 0).all()  # null setpoint: motors stop
