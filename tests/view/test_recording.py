"""Rerun recordings of flights: written by `cfsim validate --rrd`, `cfsim run --rrd` and `cfsim view`, read
back with rerun's own reader (rerun.chunk.RrdReader): the entities docs/VIEW.md lists, one time line, the
flight's time range, and values that match the trajectory and the log they were made from."""

from __future__ import annotations

import builtins
import sys
from pathlib import Path

import numpy as np
import pytest

from harness import cli
from harness.cosim.recorder import read_result
from harness.resources import data_file

rr = pytest.importorskip("rerun")

DURATION_S = 5.0
SAMPLE_S = 0.01  # the validation protocol samples every 10 ms


def _read(path: Path) -> dict[str, dict]:
    """entity -> {"timelines": set, "time_s": array, component: list} from the recording's chunks."""
    out: dict[str, dict] = {}
    for chunk in rr.chunk.RrdReader(path).stream():
        entry = out.setdefault(chunk.entity_path, {"timelines": set(), "static": False})
        if chunk.is_static:
            entry["static"] = True
            continue
        entry["timelines"] |= set(chunk.timeline_names)
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            if name.startswith("rerun.controls"):
                continue
            values = batch.column(name).to_pylist()
            if name == "time":
                values = [v.total_seconds() for v in values]
            entry.setdefault(name, []).extend(values)
    for entry in out.values():
        if "time" in entry:
            order = np.argsort(entry["time"], kind="stable")
            for key in [k for k in entry if k not in ("timelines", "static")]:
                entry[key] = [entry[key][i] for i in order]
    return out


@pytest.fixture(scope="module")
def validated(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("view") / "validation"
    argv = ["validate", "--duration", str(DURATION_S), "--path", "direct", "--config", "best", "--quiet"]
    assert cli.main([*argv, "--rrd", "--out", str(out)]) == 0
    return out


def test_a_validation_recording_holds_the_vehicles_the_trails_and_every_time_series(validated):
    entities = _read(validated / "flight.rrd")
    expected = [
        "/world",
        "/world/sim/best/body",
        "/world/sim/best/body/rotors",
        "/world/sim/best/body/frame",
        "/world/sim/best/trail",
        "/world/log/body",
        "/world/log/body/rotors",
        "/world/log/trail",
        "/world/setpoint",
        *(f"/plots/position/{a}/{who}" for a in "xyz" for who in ("best", "log", "setpoint")),
        *(f"/plots/attitude/{a}/{who}" for a in ("roll", "pitch", "yaw") for who in ("best", "log")),
        "/plots/attitude/yaw/setpoint",
        *(f"/plots/residual/{a}/best" for a in ("x", "y", "z", "roll", "pitch", "yaw")),
        *(f"/plots/pwm/m{k}/{who}" for k in range(1, 5) for who in ("best", "log")),
        "/plots/vbat/best",
    ]
    missing = [e for e in expected if e not in entities]
    assert not missing, f"missing {missing}; has {sorted(entities)}"
    # one time line for everything that changes over time, so that scrubbing moves it all together
    assert {t for e in entities.values() for t in e["timelines"]} == {"time"}


def test_the_recording_spans_the_flown_seconds_sample_by_sample(validated):
    entities = _read(validated / "flight.rrd")
    n = round(DURATION_S / SAMPLE_S) + 1
    for entity in ("/world/sim/best/body", "/plots/position/z/best", "/world/log/body", "/plots/pwm/m1/log"):
        t = np.array(entities[entity]["time"])
        assert len(t) == n, entity
        assert t[0] == 0.0 and t[-1] == pytest.approx(DURATION_S, abs=1e-9), entity
    # the paper's start protocol: the vehicle at (0, 0, 0.5) m, level, at t = 0
    body = entities["/world/sim/best/body"]
    assert body["Transform3D:translation"][0] == [[0.0, 0.0, 0.5]]
    assert np.allclose(body["Transform3D:quaternion"][0], [[0.0, 0.0, 0.0, 1.0]])


def test_poses_and_residuals_are_the_trajectory_and_the_log(validated):
    entities = _read(validated / "flight.rrd")
    sim = read_result(validated / "trajectory_best.csv")
    body = entities["/world/sim/best/body"]
    xyz = np.array([row[0] for row in body["Transform3D:translation"]])
    assert np.allclose(xyz, np.c_[sim["x"], sim["y"], sim["z"]], atol=1e-6)  # float32 in the recording
    log = np.genfromtxt(data_file("flight230_validation.csv"), delimiter=",", names=True)[: len(sim["t_s"])]
    logged = np.array([row[0] for row in entities["/world/log/body"]["Transform3D:translation"]])
    assert np.allclose(logged, np.c_[log["x_m"], log["y_m"], log["z_m"]], atol=1e-6)
    # residual = simulation − log, x in cm and pitch in deg (the log's pitch_deg is right-handed)
    res_x = np.array([v[0] for v in entities["/plots/residual/x/best"]["Scalars:scalars"]])
    assert np.allclose(res_x, 100.0 * (sim["x"] - log["x_m"]), atol=1e-4)
    res_pitch = np.array([v[0] for v in entities["/plots/residual/pitch/best"]["Scalars:scalars"]])
    assert np.allclose(res_pitch, np.degrees(sim["pitch"]) - log["pitch_deg"], atol=1e-3)
    pwm = np.array([v[0] for v in entities["/plots/pwm/m3/log"]["Scalars:scalars"]])
    assert np.array_equal(pwm, log["m3_pwm"])


def test_cfsim_view_makes_the_same_recording_from_the_validation_directory(validated, tmp_path):
    out = tmp_path / "again.rrd"
    assert cli.main(["view", str(validated), "--out", str(out)]) == 0
    a, b = _read(validated / "flight.rrd"), _read(out)
    assert sorted(a) == sorted(b)
    assert (
        a["/world/sim/best/body"]["Transform3D:translation"]
        == b["/world/sim/best/body"]["Transform3D:translation"]
    )


def test_cfsim_view_of_one_trajectory_csv_with_and_without_the_log(validated, tmp_path):
    csv = validated / "trajectory_best.csv"
    alone, beside = tmp_path / "alone.rrd", tmp_path / "beside.rrd"
    assert cli.main(["view", str(csv), "--out", str(alone)]) == 0
    assert (
        cli.main(
            ["view", str(csv), "--log", str(data_file("flight230_validation.csv")), "--out", str(beside)]
        )
        == 0
    )
    a, b = _read(alone), _read(beside)
    assert "/world/sim/trajectory_best/body" in a and not any(e.startswith("/world/log") for e in a)
    assert not any(e.startswith("/plots/residual") for e in a)
    assert "/world/log/body" in b and "/plots/residual/z/trajectory_best" in b
    # the CSV's own setpoint columns give the setpoint when there is no log
    assert "/world/setpoint" in a and "/plots/position/x/setpoint" in a


def test_cfsim_run_rrd_writes_the_recording_beside_its_csv(tmp_path):
    out = tmp_path / "run.csv"
    assert cli.main(["run", "--duration", "1", "--quiet", "--rrd", "--out", str(out)]) == 0
    entities = _read(tmp_path / "run.rrd")
    t = np.array(entities["/world/sim/run/body"]["time"])
    assert len(t) == 101 and t[-1] == pytest.approx(1.0)


def test_a_flight_that_did_not_finish_is_marked_where_it_stopped(tmp_path):
    from harness.view.recording import Track, write_recording

    t = np.arange(0.0, 1.0, 0.01)
    track = Track("bad", "sweep/diverged/bad", t, np.c_[t, t, t], np.zeros((len(t), 3)), status="diverged")
    write_recording(tmp_path / "d.rrd", [track])
    entities = _read(tmp_path / "d.rrd")
    assert entities["/world/sweep/diverged/bad/end"]["static"]


def test_a_missing_rerun_is_a_clear_error_with_how_to_install_it(tmp_path, monkeypatch, capsys):
    real_import = builtins.__import__

    def no_rerun(name, *args, **kwargs):
        if name == "rerun" or name.startswith("rerun."):
            raise ImportError("No module named 'rerun'")
        return real_import(name, *args, **kwargs)

    monkeypatch.delitem(sys.modules, "rerun", raising=False)
    monkeypatch.setattr(builtins, "__import__", no_rerun)
    csv = tmp_path / "t.csv"
    csv.write_text("t_s,x,y,z,roll,pitch,yaw\n0,0,0,0.5,0,0,0\n")
    for argv in (["view", str(csv)], ["run", "--rrd", "--out", str(tmp_path / "r.csv")]):
        assert cli.main(argv) == 2
        err = capsys.readouterr().err
        assert "pip install" in err and "[view]" in err and "Traceback" not in err
    assert not (tmp_path / "r.csv").exists() and not (tmp_path / "t.rrd").exists()


def test_bad_inputs_to_cfsim_view_are_named(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    odd = tmp_path / "odd.csv"
    odd.write_text("a,b\n1,2\n")
    for argv, words in (
        (["view", str(tmp_path / "nothing.csv")], "no such file"),
        (["view", str(tmp_path / "empty")], "neither a validation directory"),
        (["view", str(odd)], "not a trajectory CSV that cfsim writes"),
    ):
        assert cli.main(argv) == 2
        assert words in capsys.readouterr().err
    assert not list(tmp_path.rglob("*.rrd"))


def test_a_trajectory_whose_name_has_a_space_is_one_entity(validated, tmp_path):
    csv = tmp_path / "my flight.csv"
    csv.write_text((validated / "trajectory_best.csv").read_text())
    assert cli.main(["view", str(csv)]) == 0
    entities = _read(tmp_path / "my flight.rrd")
    assert "/world/sim/my\\ flight/body" in entities and "/plots/position/z/my\\ flight" in entities


def test_a_validation_with_no_sample_recorded_writes_no_recording_and_keeps_its_output(tmp_path):
    """A run interrupted before its first sample: the recording is left out, the rest of the run stands."""
    from harness.validation.recording import write_validation_recording

    empty = tmp_path / "trajectory_best.csv"
    empty.write_text("t_s,x,y,z,roll,pitch,yaw\n")
    assert write_validation_recording({"best": empty}, None, tmp_path / "flight.rrd", "t") is None
    assert not (tmp_path / "flight.rrd").exists()
