"""Synthetic flight logs made by the plant itself: known parameters, noise at the real log's floor."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from harness.cosim.inprocess import make_models, run_direct
from harness.cosim.setpoints import Setpoint, SetpointSchedule
from harness.identify.noise import noise_floor
from harness.resources import data_file
from harness.validation.configurations import INITIAL_POSE
from harness.validation.logformats import read_flight_log

COLUMNS = ("x_m", "y_m", "z_m", "roll_deg", "pitch_deg", "yaw_deg", "m1_pwm", "m2_pwm", "m3_pwm", "m4_pwm")
SIM = ("x", "y", "z", "roll", "pitch", "yaw", "m1", "m2", "m3", "m4")


def steps(duration_s: float) -> SetpointSchedule:
    """Hover at (0, 0, 0.5), then an x step, a y step and a z step, evenly spread."""
    third = duration_s / 4.0
    points = [
        (0.0, 0.0, 0.0, 0.5),
        (third, 0.5, 0.0, 0.5),
        (2 * third, 0.5, 0.5, 0.5),
        (3 * third, 0.5, 0.5, 0.8),
    ]
    return SetpointSchedule(
        tuple(round(t * 1000) for t, *_ in points),
        tuple(Setpoint(True, x, y, z, 0.0) for _, x, y, z in points),
        "synthetic",
    )


def write_synthetic_log(path: Path, duration_s: float, truth: dict[str, float], seed: int = 11) -> dict:
    """Fly literature + truth, add white Gaussian noise at the shipped log's floor, write a project CSV."""
    from crazyflie_plant.params import params_for_preset, rotor_inertia_from_lag

    values = dict(truth)
    values["j_rotor"] = rotor_inertia_from_lag(params_for_preset("literature", **truth))
    schedule = steps(duration_s)
    plant, ctrl = make_models("literature", "2023.11", {**INITIAL_POSE, **values})
    ms = round(duration_s * 1000)
    result = run_direct(plant, ctrl, schedule, ms, record=list(SIM), record_interval_ms=10, progress=False)
    assert result.ok, result.message
    floors = noise_floor(read_flight_log(data_file("flight230_validation.csv")))
    rng = np.random.default_rng(seed)
    t = result["t_s"]
    cols = {}
    for col, name in zip(COLUMNS, SIM, strict=True):
        factor = 180.0 / np.pi if col.endswith("_deg") else 1.0
        cols[col] = result[name] * factor + rng.normal(0.0, floors[col], t.size)
        if col.endswith("_pwm"):
            cols[col] = np.clip(np.rint(cols[col]), 0, 65535)
    sp_index = np.searchsorted(np.array(schedule.times_ms), np.rint(t * 1000), side="right") - 1
    sps = [schedule.values[i] for i in sp_index]
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", "x_sp_m", "y_sp_m", "z_sp_m", "yaw_sp_deg", *COLUMNS])
        for i in range(t.size):
            sp = sps[i]
            w.writerow([f"{t[i]:.2f}", sp.x, sp.y, sp.z, 0.0, *(repr(float(cols[c][i])) for c in COLUMNS)])
    return floors
