"""The batched engine against the FMI engine, which is its oracle: the same spec gives the same rows bit
for bit (the batch's lanes are bit-identical to the FMUs, and the rows use the FMI engine's metric functions
on the same samples), including a flight that diverges, the RMSE against a log and the kept trajectories."""

from __future__ import annotations

import shutil

import pandas as pd
import pytest
from conftest import REPO, comparable, write_spec

from harness.sweep import run_sweep

# 6 flights of 2 s on the paper-lag plant; roll_kp = 10 without kd rolls over (test_sweep_engines)
GRID = """
[flight]
setpoints = "step_y.csv"
duration_s = 2.0

[config]
release = "2023.11"
preset = "paper-lag"

[grid]
"pid_rate.roll_kp" = [10.0, 250.0, 300.0]
"pid_rate.roll_kd" = [0.0, 2.5]
"""

# The validation log's first 2.005 s (RMSE columns), three plants and two controllers; a length that is not a
# whole number of record intervals
LOGGED = """
[flight]
log = "flight.csv"
duration_s = 2.005

[config]
release = "2026.08"
preset = "paper-text"

[grid]
mass = [0.030, 0.034]

[[scenario]]
name = "paper"
params = { release = "seed-simulink", preset = "paper-simulink" }

[[scenario]]
name = "lag"
params = { release = "2023.11", preset = "paper-lag" }
"""


@pytest.fixture(scope="module")
def grid_runs(built_fmus, tmp_path_factory):
    """(spec, fmi table, batched table, fmi dir) of the 6-flight grid; the FMI run keeps its trajectories,
    the batched run does not (its rows come from the lanes' traces, not from recorded lanes)."""
    folder = tmp_path_factory.mktemp("batched_grid")
    spec = write_spec(folder, GRID)
    fmi = run_sweep(spec, out=folder / "fmi", jobs=2, keep_trajectories=True, progress=False)
    batched = run_sweep(spec, out=folder / "batched", engine="batched", jobs=2, progress=False)
    return spec, fmi, batched, folder / "fmi"


def test_batched_rows_equal_the_fmi_rows_bit_for_bit(grid_runs):
    _, fmi, batched, _ = grid_runs
    assert list(fmi["status"]) == ["diverged", *["completed"] * 5]
    pd.testing.assert_frame_equal(comparable(batched), comparable(fmi), check_exact=True)


def test_a_diverged_lane_is_a_row_with_its_time_and_cause(grid_runs):
    _, _, batched, _ = grid_runs
    row = batched.iloc[0]
    assert row["status"] == "diverged" and 1.0 < row["diverged_at_s"] == row["t_end_s"] < 2.0
    assert "attitude past 90 deg" in row["message"]
    # the firmware's gain and above fly the step under the 20 deg attitude clamp (docs/FIRMWARE.md §4)
    assert batched["max_tilt_deg"].iloc[2:].between(5.0, 25.0).all()


def test_kept_trajectories_are_the_fmi_trajectories(grid_runs, tmp_path):
    spec, fmi, _, fmi_dir = grid_runs
    batched_dir = tmp_path / "batched"
    table = run_sweep(spec, out=batched_dir, engine="batched", keep_trajectories=True, progress=False)
    pd.testing.assert_frame_equal(comparable(table), comparable(fmi), check_exact=True)
    for fid in fmi["flight_id"]:
        a = pd.read_csv(fmi_dir / "trajectories" / f"{fid}.csv")
        b = pd.read_csv(batched_dir / "trajectories" / f"{fid}.csv")
        pd.testing.assert_frame_equal(b, a, check_exact=True)


def test_rmse_against_a_log_is_the_fmi_engines(built_fmus, tmp_path):
    spec = write_spec(tmp_path, LOGGED)
    shutil.copy(REPO / "harness" / "data" / "flight230_validation.csv", tmp_path / "flight.csv")
    fmi = run_sweep(spec, out=tmp_path / "fmi", jobs=2, progress=False)
    batched = run_sweep(spec, out=tmp_path / "batched", engine="batched", progress=False, batch_size=1)
    assert fmi["rmse_z_cm"].notna().all() and (fmi["status"] == "completed").all()
    pd.testing.assert_frame_equal(comparable(batched), comparable(fmi), check_exact=True)


def test_a_batched_sweep_resumes_an_fmi_sweep_with_the_same_table(grid_runs, tmp_path):
    spec, fmi, _, fmi_dir = grid_runs
    out = tmp_path / "resumed"
    shutil.copytree(fmi_dir, out)
    for fid in fmi["flight_id"][::2]:  # three flights "not yet flown"
        (out / "parts" / f"{fid}.parquet").unlink()
    kept = {p.name: p.stat().st_mtime_ns for p in (out / "parts").glob("*.parquet")}
    table = run_sweep(spec, out=out, engine="batched", jobs=1, progress=False)
    assert {n: t for n, t in ((p.name, p.stat().st_mtime_ns) for p in (out / "parts").glob("*.parquet"))
            if n in kept} == kept  # fmt: skip
    pd.testing.assert_frame_equal(comparable(table), comparable(fmi), check_exact=True)


def test_the_default_plant_with_its_effects_gives_the_fmi_rows(local_run, small_spec, tmp_path):
    # preset best: rotor drag, the cubic thrust map, the fitted lag, rotor inertia (harness/batch/effects.py)
    _, fmi = local_run
    table = run_sweep(small_spec, out=tmp_path / "out", engine="batched", jobs=1, progress=False)
    assert set(table["status"]) == set(fmi["status"])
    pd.testing.assert_frame_equal(comparable(table), comparable(fmi), check_exact=True)


def test_batches_hold_one_release_and_preset_and_feed_every_worker():
    from harness.sweep.batched import batches, lanes_per_batch

    tasks = [
        {"flight_id": str(i), "plant_params": {"preset": p}, "controller_params": {"release": "2023.11"}}
        for i, p in enumerate(["paper-text"] * 5 + ["paper-lag"] * 2)
    ]
    out = batches(tasks, 1024, 2)
    assert [[t["flight_id"] for t in b["batch"]] for b in out] == [["0", "1", "2"], ["3", "4"], ["5"], ["6"]]
    assert [len(b["batch"]) for b in batches(tasks[:5], 2, 1)] == [2, 2, 1]
    # 230 s at 10 ms: 23 001 samples of 17 float64 columns, 3.1 MB a lane; 686 lanes fit in 2 GiB, 687 do not
    assert lanes_per_batch(230.0, 1024) == 686
    assert 686 * 23001 * 17 * 8 <= 2 * 2**30 < 687 * 23001 * 17 * 8
    assert lanes_per_batch(2.0, 1024) == 1024


def test_a_batch_reports_the_share_flown_into_its_workers_slot(built_fmus, tmp_path, monkeypatch):
    from harness.sweep import engines, prepare

    spec, flights, catalog, ctx = prepare(write_spec(tmp_path, GRID))
    tasks = []
    for f in flights[:3]:
        plant, ctrl = catalog.split(f.params)
        tasks.append({"flight_id": f.flight_id, "plant_params": plant, "controller_params": ctrl})
    shares: list[float] = []
    results = engines.fly_task(ctx, {"batch": tasks}, shares.append)
    assert len(results) == 3
    # every 100 ms of the 2 s flights and at the end; one lane flips early and counts whole from then on
    assert len(shares) >= 21 and shares == sorted(shares) and shares[0] == 0.0 and shares[-1] == 1.0
    slots = [0.0, 0.0, 0.0]
    monkeypatch.setattr(engines, "_CONTEXT", ctx)
    monkeypatch.setattr(engines, "_PROGRESS", slots)
    engines._fly_local({"batch": tasks}, 1)
    assert slots == [0.0, 1.0, 0.0]


def test_the_progress_line_counts_flights_flown_in_running_batches():
    import io

    from harness.sweep.progress import SweepProgress

    out = io.StringIO()
    meter = SweepProgress(10, 0, enabled=True, stream=out)
    meter.in_flight(2.5)
    assert "sweep: 0/10 flights (+2 flown in running batches)" in out.getvalue()  # whole flights
    assert "ETA" in out.getvalue()  # a rate from the running batches before any flight is stored
    meter.in_flight(0.0)
    meter.update(True)
    assert meter.line().startswith("sweep: 1/10 flights, ")


def test_a_sweep_too_small_to_pay_off_batched_says_so(grid_runs, tmp_path, capsys):
    spec, fmi, _, _ = grid_runs  # 6 flights: 3 lanes a worker
    table = run_sweep(spec, out=tmp_path / "out", engine="batched", jobs=2, progress=False)
    err = capsys.readouterr().err
    assert "sweep: 6 flights in 2 batches" in err and "--engine fmi is faster" in err
    pd.testing.assert_frame_equal(comparable(table), comparable(fmi), check_exact=True)


def test_a_sweep_of_large_batches_gives_no_such_hint(monkeypatch, grid_runs, tmp_path, capsys):
    import harness.sweep

    spec, _, _, _ = grid_runs
    monkeypatch.setattr(harness.sweep, "SMALL_BATCH", 3)  # 3 lanes a worker is then large enough
    run_sweep(spec, out=tmp_path / "out", engine="batched", jobs=2, progress=False)
    assert "--engine fmi is faster" not in capsys.readouterr().err


PROPELLER_SETS = """
[flight]
setpoints = "step_y.csv"
duration_s = 2.0

[config]
release = "2026.08"
preset = "paper-lag"

[grid]
mass = [0.030, 0.034]

[[scenario]]
name = "plus"
params = { propellers = "2.1+" }

[[scenario]]
name = "legacy"
params = { propellers = "legacy" }
"""


def test_each_propeller_set_gives_the_fmi_rows(built_fmus, tmp_path):
    spec = write_spec(tmp_path, PROPELLER_SETS)
    fmi = run_sweep(spec, out=tmp_path / "fmi", jobs=2, progress=False)
    batched = run_sweep(spec, out=tmp_path / "batched", engine="batched", jobs=2, progress=False)
    pd.testing.assert_frame_equal(comparable(batched), comparable(fmi), check_exact=True)
    # the two sets fly differently (2026.08's compensation inverts their thrust curves)
    energy = fmi.set_index(["propellers", "mass"])["energy_j"]
    assert energy.loc["legacy"].tolist() != energy.loc["2.1+"].tolist()
