"""cfsim identify on logs the plant itself made, with known drag and motor lag and the real log's noise."""

from __future__ import annotations

import json

import numpy as np
import pytest
from synthetic import write_synthetic_log

from harness.cli import main
from harness.identify.fit import Evaluator, diverged, fit
from harness.identify.problem import Flight, Problem
from harness.validation.logformats import read_flight_log

TRUTH = {"drag_scale": 1.6, "tau_motor": 0.040}
BOUNDS = {"drag_scale": (0.0, 6.0), "tau_motor": (0.005, 0.2)}


@pytest.fixture(scope="module")
def log16(tmp_path_factory):
    path = tmp_path_factory.mktemp("synthetic") / "synthetic16.csv"
    write_synthetic_log(path, 16.0, TRUTH)
    return path


def _problem(path, names, bounds=None) -> Problem:
    return Problem([Flight.from_log(read_flight_log(path))], names, bounds=bounds or {})


def test_identify_recovers_drag_within_5_percent_and_tau_within_5_ms(log16):
    problem = _problem(log16, ("drag_scale", "tau_motor"), BOUNDS)
    ev = Evaluator(problem, jobs=2, log=lambda _msg: None)
    try:
        everything = [np.ones(f.t_ms.size, dtype=bool) for f in problem.flights]
        result = fit(problem, ev, everything)
    finally:
        ev.close()
    # the start (literature: drag_scale 1, 51 ms) is 60 % and 11 ms away from the truth
    assert result.values["drag_scale"] == pytest.approx(TRUTH["drag_scale"], rel=0.05)
    assert abs(result.values["tau_motor"] - TRUTH["tau_motor"]) < 0.005
    assert abs(result.corr[0, 1]) < 0.5 and not result.warnings
    # the rotor inertia follows the fitted lag
    assert result.values["j_rotor"] == pytest.approx(3.56e-8 * 0.040 / 0.051, rel=0.1)


def test_identify_warns_about_parameters_the_log_cannot_tell_apart_or_does_not_see(log16):
    # drag_scale and k_aero_xy only act as their product; r_internal does nothing with a time-only battery
    problem = _problem(log16, ("drag_scale", "k_aero_xy", "r_internal"))
    ev = Evaluator(problem, jobs=2, log=lambda _msg: None)
    try:
        everything = [np.ones(f.t_ms.size, dtype=bool) for f in problem.flights]
        result = fit(problem, ev, everything, max_nfev=2)
    finally:
        ev.close()
    text = " ".join(result.warnings)
    assert "drag_scale and k_aero_xy trade off" in text
    assert "r_internal: not identifiable" in text


def test_bad_identify_arguments_are_clear_errors(log16, tmp_path, capsys):
    out = tmp_path / "p.json"
    assert main(["identify", str(log16), "--fit", "colour", "--out", str(out)]) == 2
    assert "cannot fit 'colour'" in capsys.readouterr().err
    assert main(["identify", str(log16), "--fit", "cda", "--bounds", "cda=1", "--out", str(out)]) == 2
    assert "NAME=LO:HI" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.slow
def test_cfsim_identify_end_to_end_with_time_split_cross_validation(tmp_path):
    log = tmp_path / "synthetic32.csv"
    injected = write_synthetic_log(log, 32.0, TRUTH, seed=3)  # the noise added: the real log's floor
    out = tmp_path / "params.json"
    argv = ["identify", str(log), "--fit", "drag_scale,tau_motor", "--out", str(out)]
    argv += ["--bounds", "drag_scale=0:6", "--bounds", "tau_motor=0.005:0.2"]
    assert main(argv) == 0
    doc = json.loads(out.read_text())
    assert doc["format"] == "cfsim-params/1" and doc["preset"] == "literature"
    assert doc["values"]["drag_scale"] == pytest.approx(1.6, rel=0.05)
    assert abs(doc["values"]["tau_motor"] - 0.040) < 0.005
    cv = doc["provenance"]["cross_validation"]
    assert cv["method"] == "time-split" and len(cv["folds"]) == 2
    # a correct model leaves only the noise: RMSE at the injected noise, in and out of sample
    for col in ("x_m", "y_m", "z_m", "roll_deg", "pitch_deg"):
        assert doc["provenance"]["rmse_in_sample"][col] == pytest.approx(injected[col], rel=0.05)
        assert cv["rmse_cv"][col] == pytest.approx(injected[col], rel=0.05)


def test_values_whose_flight_diverges_are_reported(log16):
    problem = _problem(log16, ("tau_motor",))
    # a 0.4 s rotor lag: the controller cannot hold the vehicle, the flight stops early
    mats = [problem.simulate(np.array([0.4 / problem.scales[0]]), 0)]
    (warning,) = diverged(problem, mats)
    assert "diverges at t =" in warning
    assert diverged(problem, [problem.simulate(problem.theta0(), 0)]) == []
