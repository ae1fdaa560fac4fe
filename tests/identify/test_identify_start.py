"""identify flies a log from the start protocol asked for, as cfsim validate does
(harness.validation.start)."""

from __future__ import annotations

import numpy as np
import pytest

from harness.cosim.csvtable import Table
from harness.identify.problem import Flight, Problem
from harness.resources import data_file
from harness.validation.logs import load_flight_log

FLOORS = {"x_m": 0.006, "y_m": 0.008, "z_m": 0.007, "roll_deg": 0.24, "pitch_deg": 0.23, "yaw_deg": 1.5}


def _excerpt(shift_x_m: float = 0.0) -> Table:
    log = load_flight_log(data_file("flight230_validation.csv"))
    keep = log["t_s"] <= 3.0
    cols = {k: np.asarray(v)[keep].copy() for k, v in log.columns.items()}
    cols["x_m"] = cols["x_m"] + shift_x_m
    cols["x_sp_m"] = cols["x_sp_m"] + shift_x_m
    return Table(log.path, cols)


def _residual(log: Table, start: str) -> np.ndarray:
    problem = Problem([Flight.from_log(log, FLOORS)], ("drag_scale",), "literature", "2023.11", start)
    return problem.simulate(problem.theta0(), 0)


def test_a_log_start_scores_a_shifted_flight_as_the_flight_itself():
    plain, shifted = _residual(_excerpt(), "log"), _residual(_excerpt(1.0), "log")
    # The twin's float32 position error rounds differently near x = 1 m (1.2e-7 m steps), which moves the
    # attitude commands by ulps: every residual stays within 1 % of its channel's noise floor, while the
    # paper start (next test) is 170 floors off
    assert np.max(np.abs(plain - shifted)) < 0.01


def test_the_paper_start_does_not_follow_the_log():
    plain, shifted = _residual(_excerpt(), "paper"), _residual(_excerpt(1.0), "paper")
    x = list(Flight.from_log(_excerpt(), FLOORS).columns).index("x_m")
    # started at x = 0 while the shifted log hovers at x = 1 m, the residual starts 1 m (≈ 170 floors) off
    assert abs(shifted[0, x] - plain[0, x]) == pytest.approx(1.0 / FLOORS["x_m"], rel=1e-3)
