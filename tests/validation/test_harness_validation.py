"""Scoring and outputs of the validation run.

The RMSE cases are worked by hand; Table 3's values come from the paper (harness/data/README.md,
docs/SEED_MODEL.md §7).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from harness.cosim.csvtable import Table
from harness.cosim.recorder import FlightResult
from harness.validation.configurations import CONFIGURATIONS
from harness.validation.metrics import RMSE_KEYS, TABLE3_SCRIPT, rmse_against_log, wrap_deg
from harness.validation.runs import run_validation


def _pair(sim_yaw_deg, log_yaw_deg, dx=0.0):
    n = len(sim_yaw_deg)
    t = np.arange(n) * 0.01
    zeros = np.zeros(n)
    sim_cols = ["t_s", "x", "y", "z", "roll", "pitch", "yaw", "m1", "m2", "m3", "m4"]
    sim = np.column_stack([t, zeros + dx, zeros, zeros, zeros, zeros, np.radians(sim_yaw_deg), *[zeros] * 4])
    res = FlightResult(sim_cols, {}, sim, "ok")
    log = {"t_s": t, "x_m": zeros, "y_m": zeros, "z_m": zeros, "roll_deg": zeros, "pitch_deg": zeros}
    log.update(
        {"yaw_deg": np.asarray(log_yaw_deg, float), **{f"m{k}_pwm": zeros + 10.0 * k for k in range(1, 5)}}
    )
    return res, Table(Path("log.csv"), log)


def test_yaw_error_wraps_once_across_180_deg():
    res, log = _pair([179.0, -179.0, 90.0], [-179.0, 179.0, 90.0])
    # errors 358 and -358 deg are 2 deg the short way: rms of (-2, 2, 0)
    assert rmse_against_log(res, log).yaw_deg == pytest.approx(np.sqrt(8.0 / 3.0))
    assert wrap_deg(np.array([181.0, -181.0, 540.0])) == pytest.approx([-179.0, 179.0, -180.0])


def test_rmse_units_are_cm_and_pwm_counts():
    res, log = _pair([0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], dx=0.01)
    rmse = rmse_against_log(res, log)
    assert rmse.x_cm == pytest.approx(1.0)
    assert [getattr(rmse, f"m{k}_pwm") for k in range(1, 5)] == pytest.approx([10.0, 20.0, 30.0, 40.0])


def test_validation_writes_metrics_trajectories_figures_and_report(tmp_path):
    metrics = run_validation(
        ["best"], out_dir=tmp_path, path="direct", duration_ms=1500, jobs=1, progress=False
    )
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert saved["table3"]["x_cm"] == 2.32 and saved["table3"]["yaw_deg"] == 3.55
    entry = saved["configurations"]["best"]
    assert set(entry["rmse"]) == set(RMSE_KEYS)
    assert entry["controller"] == {"release": "2023.11"} and entry["plant"]["z0"] == 0.5
    assert entry["wall_s"] >= 0 and metrics.configurations["best"].status == "ok"
    for name in (
        "trajectory_best.csv",
        "report.md",
        "step_x.png",
        "step_yaw.png",
        "m1_pwm.png",
        "path_3d.png",
    ):
        assert (tmp_path / name).stat().st_size > 0
    assert "![" in (tmp_path / "report.md").read_text()


@pytest.mark.slow
def test_paper_configuration_reproduces_table3_through_the_fmus(tmp_path):
    metrics = run_validation(["paper"], out_dir=tmp_path, path="fmu", jobs=1, progress=False, figures=False)
    rmse = metrics.configurations["paper"].rmse
    for key, printed in TABLE3_SCRIPT.pose().items():
        assert getattr(rmse, key) == pytest.approx(printed, abs=0.02), key
    assert CONFIGURATIONS["paper"].release == "seed-simulink"
    rows = (tmp_path / "trajectory_paper.csv").read_text().splitlines()
    assert len(rows) == 1 + 23001  # t = 0.00 ... 230.00 s, the paper's N
