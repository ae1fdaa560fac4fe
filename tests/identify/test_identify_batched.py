"""identify's batched engine against its in-process engine (the oracle): the base point and the Jacobian's
perturbed points flown as lanes of one run_batch call give the same residual matrices and the same fit, bit
for bit, on a short segment of the validation flight with the paper-lag plant."""

from __future__ import annotations

import numpy as np
import pytest

from harness.cosim.csvtable import Table
from harness.identify.fit import DIFF_STEP, Evaluator, fit
from harness.identify.problem import DIVERGED_RESIDUAL, Flight, Problem
from harness.resources import data_file
from harness.validation.logs import load_flight_log

FLOORS = {"x_m": 0.006, "y_m": 0.008, "z_m": 0.007, "roll_deg": 0.24, "pitch_deg": 0.23, "yaw_deg": 1.5,
          "m1_pwm": 900.0, "m2_pwm": 900.0, "m3_pwm": 900.0, "m4_pwm": 900.0}  # fmt: skip


def _segment(t_to_s: float) -> Table:
    log = load_flight_log(data_file("flight230_validation.csv"))
    keep = log["t_s"] <= t_to_s
    return Table(log.path, {k: np.asarray(v)[keep].copy() for k, v in log.columns.items()})


def _problem(start: str = "paper", flights: int = 2) -> Problem:
    logs = [Flight.from_log(_segment(1.5 + 0.5 * i), FLOORS) for i in range(flights)]
    return Problem(logs, ("tau_motor", "mass"), "paper-lag", "2023.11", start)


def _points(problem: Problem) -> list[np.ndarray]:
    """The base point and its forward-difference points, as fit's Jacobian asks for them, and a mass a
    tenth of the vehicle's, which climbs away from the log (residuals far from zero)."""
    theta = problem.theta0()
    steps = DIFF_STEP * np.maximum(np.abs(theta), 1.0)
    return [theta, *(theta + steps[j] * np.eye(theta.size)[j] for j in range(theta.size)), theta * [1, 0.1]]


@pytest.mark.parametrize("start", ["paper", "log"])
def test_batched_residuals_equal_the_inprocess_residuals_bit_for_bit(start):
    problem = _problem(start)
    scalar = Evaluator(problem, jobs=1).many(_points(problem))
    batched_ev = Evaluator(problem, jobs=1, engine="batched")
    batched = batched_ev.many(_points(problem))
    assert batched_ev.runs == len(_points(problem)) * len(problem.flights)
    for a, b in zip(scalar, batched, strict=True):
        for ma, mb in zip(a, b, strict=True):
            np.testing.assert_array_equal(mb, ma)
    assert not np.array_equal(scalar[0][0], scalar[1][0])  # the perturbation moves the residuals
    assert np.max(np.abs(scalar[-1][0])) > 10.0  # the light vehicle is far from the log


def test_batched_fit_and_jacobian_equal_the_inprocess_ones():
    problem = _problem(flights=1)
    select = [np.ones(f.t_ms.size, dtype=bool) for f in problem.flights]
    a = fit(problem, Evaluator(problem, jobs=1), select, max_nfev=2)
    b = fit(problem, Evaluator(problem, jobs=1, engine="batched"), select, max_nfev=2)
    np.testing.assert_array_equal(b.theta, a.theta)
    assert (b.cost0, b.cost, b.nfev, b.se, b.corr.tolist()) == (
        a.cost0,
        a.cost,
        a.nfev,
        a.se,
        a.corr.tolist(),
    )


def test_a_lane_that_diverges_scores_as_the_inprocess_flight_does():
    problem = _problem(flights=1)
    theta = problem.theta0() * [1.0, 0.1]  # 3.2 g on 32 g of thrust: past 20 m/s within a second
    a = Evaluator(problem, jobs=1).many([theta])[0][0]
    b = Evaluator(problem, jobs=1, engine="batched").many([theta])[0][0]
    np.testing.assert_array_equal(b, a)
    assert np.any(a == DIVERGED_RESIDUAL)


def test_the_trimmed_start_is_refused_by_the_batched_engine():
    problem = _problem("trimmed", flights=1)
    with pytest.raises(ValueError, match="pre-roll, which the batched engine does not"):
        Evaluator(problem, jobs=1, engine="batched").many([problem.theta0()])
