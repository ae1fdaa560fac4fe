"""A sweep that flies a flight log's setpoints scores each completed flight against the log (RMSE)."""

from __future__ import annotations

import math

from harness.cosim.recorder import read_result
from harness.resources import data_file
from harness.sweep import run_sweep
from harness.validation.logs import load_flight_log
from harness.validation.metrics import RMSE_KEYS, rmse_against_log

SPEC = """
[flight]
log = "log_2s.csv"

[config]
release = "2023.11"
preset = "paper-text"

# a negative rate gain is positive feedback: kicked by a roll rate at the start, the vehicle rolls over
[[points]]
"pid_rate.roll_kp" = -250.0
p0 = 3.0

[[points]]
"pid_rate.roll_kp" = 250.0
p0 = 0.0
"""


def test_rmse_columns_score_completed_flights_against_the_log(tmp_path, built_fmus):
    lines = data_file("flight230_validation.csv").read_text().splitlines()
    (tmp_path / "log_2s.csv").write_text("\n".join(lines[:202]) + "\n")  # header + t = 0.00 ... 2.00 s
    (tmp_path / "spec.toml").write_text(SPEC)
    out = tmp_path / "out"
    table = run_sweep(tmp_path / "spec.toml", out=out, jobs=2, keep_trajectories=True, progress=False)
    assert table["t_end_s"].iloc[1] == 2.0  # the duration defaults to the log's last row
    log = load_flight_log(tmp_path / "log_2s.csv")
    row = table.iloc[1]
    assert row["status"] == "completed"
    expected = rmse_against_log(read_result(out / "trajectories" / f"{row['flight_id']}.csv"), log)
    for key in RMSE_KEYS:
        assert row[f"rmse_{key}"] == getattr(expected, key)
        assert math.isfinite(row[f"rmse_{key}"]) and row[f"rmse_{key}"] > 0.0
    unstable = table.iloc[0]
    assert unstable["status"] == "diverged"  # a flight that did not complete is not scored
    assert all(math.isnan(unstable[f"rmse_{key}"]) for key in RMSE_KEYS)
