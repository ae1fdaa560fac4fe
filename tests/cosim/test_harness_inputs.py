"""Flight logs, setpoint CSVs and CLI input errors: every bad input is a clear message, never a traceback.

Expected facts about the shipped log come from harness/data/README.md (23008 rows at 100 Hz,
t = 0.00 ... 230.07 s, setpoint steps at 10 s, 30 s, ..., one intermediate sample at 40.01 s with y = 0.261).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from harness.cli import main
from harness.cosim.csvtable import FlightLogError
from harness.cosim.setpoints import NULL_SETPOINT, default_scenario, load_setpoints, schedule_from_table
from harness.resources import data_file
from harness.validation.logs import load_flight_log

LOG = data_file("flight230_validation.csv")


def _write(tmp_path, text: str, name: str = "sp.csv") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_shipped_flight_log_loads_with_the_documented_shape():
    log = load_flight_log(LOG)
    assert len(log) == 23008
    assert log["t_s"][0] == 0.0 and log["t_s"][-1] == pytest.approx(230.07)
    assert (log["pitch_deg"] == -log["pitch_cf_deg"]).all()


def test_log_setpoints_are_held_between_samples_including_intermediate_ones():
    sched = schedule_from_table(load_flight_log(LOG))
    assert sched.at(0) == type(NULL_SETPOINT)(True, 0.0, 0.0, 0.5, 0.0)
    assert sched.at(10_005).x > 0.99  # the x step at 10 s
    assert sched.at(9_999).x == 0.0
    assert sched.at(40_010).y == pytest.approx(0.261)  # the one intermediate sample at 40.01 s
    assert sched.at(40_019).y == pytest.approx(0.261)  # held until the next 10 ms sample
    assert sched.at(150_100).yaw == pytest.approx(math.radians(90.0), abs=1e-3)


def test_setpoint_csv_with_active_column_gives_null_setpoint_and_no_setpoint_before_first_row(tmp_path):
    path = _write(tmp_path, "t_s,x_sp_m,y_sp_m,z_sp_m,active\n0.5,0,0,0.5,1\n2.0,,,,0\n")
    sched, end_ms = load_setpoints(path)
    assert end_ms == 2000
    assert sched.at(0) == NULL_SETPOINT and not sched.at(499).active
    assert sched.at(500).active and sched.at(500).z == 0.5 and sched.at(500).yaw == 0.0
    assert sched.at(2500) == NULL_SETPOINT


def test_default_scenario_starts_motors_off_flies_steps_and_lands():
    sched, end_ms = default_scenario()
    assert not sched.at(0).active
    heights = [v.z for v in sched.values if v.active]
    assert heights[0] == 0.5 and heights[-1] == 0.0  # take off to hover, land on the floor
    assert any(v.x == 1.0 for v in sched.values) and any(v.yaw > 1.5 for v in sched.values)
    assert not sched.at(end_ms).active and end_ms > sched.end_ms


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("t_s,x_sp_m,y_sp_m\n0,0,0\n", "missing column(s) z_sp_m"),
        (
            "t_s,x_sp_m,y_sp_m,z_sp_m\n0,0,0,0.5\n0.02,0,0,0.5\n0.01,0,0,0.5\n",
            "not strictly increasing at row 4",
        ),
        ("t_s,x_sp_m,y_sp_m,z_sp_m\n0,0,0,0.5\n0.01,0,nan,0.5\n", "column y_sp_m has 1 empty, NaN"),
        ("t_s,x_sp_m,y_sp_m,z_sp_m\n0,0,0,0.5\n0.01,0,,0.5\n", "first in row 3"),
        ("t_s,x_sp_m,y_sp_m,z_sp_m\n0,0,zero,0.5\n", "row 2, column y_sp_m: 'zero' is not a number"),
        ("t_s,x_sp_m,y_sp_m,z_sp_m\n", "no data rows"),
        ("", "the file is empty"),
    ],
)
def test_bad_setpoint_files_are_refused_with_the_problem_named(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(FlightLogError) as err:
        load_setpoints(path)
    assert message in str(err.value) and str(path) in str(err.value)


def test_unreadable_files_are_refused(tmp_path):
    with pytest.raises(FlightLogError, match="cannot read the file"):
        load_setpoints(tmp_path / "absent.csv")
    binary = tmp_path / "binary.csv"
    binary.write_bytes(b"\xff\xfe\x00\x81garbage")
    with pytest.raises(FlightLogError, match="not a readable CSV"):
        load_setpoints(binary)


def test_cli_reports_bad_input_without_a_traceback(tmp_path, capsys):
    bad = _write(tmp_path, "t_s,x_sp_m,y_sp_m,z_sp_m\n0,0,0,0.5\n0,0,0,0.5\n")
    not_fmu = _write(tmp_path, "this is not a zip", "plant.fmu")
    code = main(["run", "--plant", str(not_fmu), "--controller", str(not_fmu), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert "cfsim: error: plant FMU plant.fmu: cannot read its modelDescription.xml" in err
    code = main(["run", str(bad), "--plant", str(not_fmu), "--controller", str(not_fmu), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "not strictly increasing" in err and "Traceback" not in err
    code = main(["validate", "--log", str(bad), "--path", "direct", "--out", str(tmp_path / "v")])
    err = capsys.readouterr().err
    assert code == 2 and "missing column(s)" in err and "Traceback" not in err
