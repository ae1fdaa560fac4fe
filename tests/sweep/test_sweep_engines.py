"""A small sweep (4 flights of 2 s, one of which diverges) on the local engine and on a Dask LocalCluster:
the same rows; resuming flies nothing; every row is a flight with its values and an honest status."""

from __future__ import annotations

import math

import pandas as pd
import pytest
from conftest import comparable

from harness.sweep import run_sweep
from harness.sweep.store import SweepStore


def test_local_run_has_one_row_per_flight_in_design_order(local_run):
    _, table = local_run
    assert list(table["index"]) == [0, 1, 2, 3]
    assert list(zip(table["pid_rate.roll_kp"], table["pid_rate.roll_kd"], strict=True)) == [
        (10.0, 0.0), (10.0, 2.5), (250.0, 0.0), (250.0, 2.5),
    ]  # fmt: skip
    assert table["flight_id"].is_unique


def test_a_roll_rate_loop_without_gain_diverges_and_the_row_says_when_and_why(local_run):
    """roll_kp = 10 with kd = 0 is a 25th of the firmware's rate gain (docs/FIRMWARE.md §5): the y step's roll
    demand is not met and the vehicle rolls over; the stock gains fly the step."""
    _, table = local_run
    row = table.iloc[0]
    assert row["status"] == "diverged"
    assert 1.0 < row["diverged_at_s"] < 2.0 and row["diverged_at_s"] == row["t_end_s"]
    assert "attitude past 90 deg" in row["message"]
    stock = table.iloc[3]
    assert stock["status"] == "completed" and stock["t_end_s"] == 2.0 and stock["message"] == ""
    assert 5.0 < stock["max_tilt_deg"] < 25.0  # a 0.5 m step under the 20 deg attitude clamp (§4)
    assert stock["y_rise_s"] > 0 and stock["n_steps"] == 1.0
    # hover shaft power: 4·k_q·ω_h³ with ω_h = sqrt(m·g / (4·k_t)), Table 1 values, times 2 s
    omega_h = math.sqrt(0.032 * 9.81 / (4 * 2.87993e-8))
    assert stock["energy_j"] == pytest.approx(4 * 7.23850e-10 * omega_h**3 * 2.0, rel=0.05)


def test_dask_local_cluster_gives_the_same_table_as_local_processes(local_run, small_spec, tmp_path):
    _, local = local_run
    dask = run_sweep(small_spec, out=tmp_path / "dask", dask_local=2, progress=False)
    pd.testing.assert_frame_equal(comparable(dask), comparable(local))


def test_rerun_resumes_and_flies_nothing(local_run, small_spec, tmp_path):
    out, table = local_run
    copy = tmp_path / "copy"
    import shutil

    shutil.copytree(out, copy)
    parts = {p.name: p.stat().st_mtime_ns for p in (copy / "parts").glob("*.parquet")}
    again = run_sweep(small_spec, out=copy, jobs=2, progress=False)
    assert {p.name: p.stat().st_mtime_ns for p in (copy / "parts").glob("*.parquet")} == parts
    pd.testing.assert_frame_equal(again, table)


def test_results_of_other_fmus_are_not_mixed_in(local_run, small_spec, tmp_path):
    out, _ = local_run
    store = SweepStore(out)
    manifest = store.manifest()
    with pytest.raises(ValueError, match="flown with other FMUs"):
        from harness.sweep.spec import load_spec

        SweepStore(out).open(load_spec(small_spec), [], {**manifest["fmus"], "plant": "0" * 64})
