"""A newcomer's first hour on their own flight: every command of the README's own-flight steps works on a
Crazyflie-client session, says what it assumed, checks its options before flying, and keeps earlier output.

The sessions are 11 s of the paper's flight (t = 5 ... 16 s: a hover, then the 1 m x step at 10 s) written
as the client writes them: once with the shipped log configuration, once with only a pose block and a
setpoint block of ctrltarget.x/y/z (no yaw setpoint, as many users log it). The firmware flies yaw 0 when
no yaw setpoint is sent, so that is what the readers must assume, and say.
"""

from __future__ import annotations

import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from test_logformats import T0_MS, write_block, write_cfclient_session

from harness import cli
from harness.cosim.progress import Progress
from harness.identify.noise import noise_floor
from harness.resources import data_file
from harness.validation.configurations import CONFIGURATIONS, DEFAULT_CONFIGURATIONS
from harness.validation.logformats import read_flight_log
from harness.validation.logs import load_flight_log
from harness.validation.report import _step_cell, pwm_offset_text

YAW_NOTE = "yaw setpoint is taken as 0"

ROWS = slice(500, 1600)  # t = 5.00 ... 15.99 s of the paper's flight
POSE = [f"stateEstimate.{a}" for a in ("x", "y", "z", "roll", "pitch", "yaw")]


@pytest.fixture(scope="module")
def ref():
    return load_flight_log(data_file("flight230_validation.csv"))


def write_pose_and_setpoint_session(out: Path, ref, rows: slice = ROWS) -> Path:
    """Two blocks, the least a validation needs: the pose and ctrltarget.x/y/z, without yaw setpoint."""
    out.mkdir(parents=True, exist_ok=True)
    index = np.arange(len(ref))[rows]
    t_ms = T0_MS + np.rint(1000.0 * (ref["t_s"] - ref["t_s"][index[0]])).astype(np.int64)
    write_block(out / "pose-20261222T10-00-00.csv", ref, POSE, index, t_ms)
    write_block(out / "target-20261222T10-00-00.csv", ref, [f"ctrltarget.{a}" for a in "xyz"], index, t_ms)
    return out


@pytest.fixture(scope="module")
def sessions(tmp_path_factory, ref):
    base = tmp_path_factory.mktemp("sessions")
    return {
        "shipped-blocks": write_cfclient_session(base / "shipped-blocks", ref, rows=ROWS),
        "pose-and-setpoint": write_pose_and_setpoint_session(base / "pose-and-setpoint", ref),
    }


def _identify(session: Path, out: Path, *extra: str) -> int:
    return cli.main(
        ["identify", str(session), "--fit", "drag_scale", "--out", str(out), "--max-nfev", "2",
         "--cv", "none", "--jobs", "1", *extra]
    )  # fmt: skip


# 1 -------------------------------------------------------------------------------------------------------
def test_a_session_without_yaw_setpoint_reads_as_yaw_0_and_says_so(sessions):
    log = read_flight_log(sessions["pose-and-setpoint"])
    np.testing.assert_array_equal(log["yaw_sp_deg"], np.zeros(len(log)))
    assert any(YAW_NOTE in n for n in log.notes)
    assert {"x_m", "y_m", "z_m", "yaw_deg"} <= set(noise_floor(log))  # raised KeyError: 'yaw_sp_deg'
    shipped = read_flight_log(sessions["shipped-blocks"])  # controller.yaw logged: nothing assumed
    assert not any(YAW_NOTE in n for n in shipped.notes)


def test_identify_fits_a_session_that_validate_reads_and_repeats_its_notes(sessions, tmp_path, capsys):
    out = tmp_path / "my.json"
    assert _identify(sessions["pose-and-setpoint"], out, "--start", "log") == 0
    assert "yaw setpoint is taken as 0" in capsys.readouterr().err
    doc = json.loads(out.read_text())
    assert doc["values"]["drag_scale"] > 0 and doc["provenance"]["start"] == "log"


# 2 and 3 -------------------------------------------------------------------------------------------------
def _params(path: Path, drag_scale: float = 2.0) -> Path:
    doc = {"format": "cfsim-params/1", "preset": "literature", "release": "2023.11",
           "values": {"drag_scale": drag_scale},
           "provenance": {"tool": "cfsim identify", "logs": ["flights/my-session"]}}  # fmt: skip
    path.write_text(json.dumps(doc))
    return path


def test_params_run_on_worker_processes_beside_the_chosen_configuration(sessions, tmp_path):
    out = tmp_path / "v"
    args = ["validate", "--log", str(sessions["pose-and-setpoint"]), "--config", "literature", "--params",
            str(_params(tmp_path / "p.json")), "--path", "direct", "--jobs", "2", "--duration", "4",
            "--out", str(out), "--quiet"]  # fmt: skip
    assert cli.main(args) == 0  # was KeyError: 'params' on the worker processes
    configs = json.loads((out / "metrics.json").read_text())["configurations"]
    assert list(configs) == ["literature", "params"]
    assert configs["params"]["rmse"]["x_cm"] > 0 and configs["params"]["status"] == "ok"
    # different drag, different flight: the fit is really flown, not the literature plant again
    assert configs["params"]["rmse"]["x_cm"] != configs["literature"]["rmse"]["x_cm"]
    assert "fitted by cfsim identify on my-session" in configs["params"]["description"]


def test_params_alone_adds_the_fit_beside_the_five_defaults(sessions, tmp_path):
    out = tmp_path / "v"
    params = str(_params(tmp_path / "p.json"))
    args = ["validate", "--log", str(sessions["pose-and-setpoint"]), "--params", params,
            "--path", "direct", "--duration", "2", "--out", str(out), "--quiet"]  # fmt: skip
    assert cli.main(args) == 0
    configs = json.loads((out / "metrics.json").read_text())["configurations"]
    assert list(configs) == [*DEFAULT_CONFIGURATIONS, "params"]


# 4 -------------------------------------------------------------------------------------------------------
def _validate(log: Path, out: Path, *configs: str, duration: str = "2") -> int:
    args = [
        "validate",
        "--log",
        str(log),
        "--path",
        "direct",
        "--duration",
        duration,
        "--out",
        str(out),
        "--quiet",
    ]
    return cli.main(args + [a for c in configs for a in ("--config", c)])


def test_a_run_replaces_the_whole_directory_and_a_failed_run_keeps_the_earlier_one(
    sessions, tmp_path, monkeypatch
):
    out = tmp_path / "results"
    assert _validate(sessions["shipped-blocks"], out, "paper", "best") == 0
    assert (out / "trajectory_best.csv").exists()
    assert _validate(sessions["pose-and-setpoint"], out, "paper") == 0
    files = {p.name for p in out.iterdir()}
    assert "trajectory_best.csv" not in files and "trajectory_best.json" not in files  # the earlier run's
    assert "pose-and-setpoint" in (out / "report.md").read_text()
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    import harness.validation.report as report

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(report, "write_report", broken)
    assert _validate(sessions["shipped-blocks"], out, "best") == 2
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # nothing overwritten, nothing added
    assert [p.name for p in tmp_path.iterdir()] == ["results"]  # no staging directory left behind


def test_a_directory_with_files_no_run_wrote_is_refused_before_flying(sessions, tmp_path, capsys):
    mine = tmp_path / "thesis"
    mine.mkdir()
    (mine / "chapter1.tex").write_text("keep me")
    assert _validate(sessions["pose-and-setpoint"], mine, "paper") == 2
    assert "holds files that no cfsim run wrote" in capsys.readouterr().err
    assert [p.name for p in mine.iterdir()] == ["chapter1.tex"]


# 5 -------------------------------------------------------------------------------------------------------
def test_a_duration_longer_than_the_log_or_negative_is_refused_before_flying(sessions, tmp_path, capsys):
    out = tmp_path / "v"
    assert _validate(sessions["pose-and-setpoint"], out, "paper", duration="300") == 2
    err = capsys.readouterr().err
    assert "duration 300 s is longer than the log (10.99 s)" in err
    with pytest.raises(SystemExit) as exit_:
        _validate(sessions["pose-and-setpoint"], out, "paper", duration="-5")
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "--duration" in err and "positive" in err and "log spans" not in err
    assert not out.exists()


# 6 -------------------------------------------------------------------------------------------------------
def test_output_paths_are_checked_before_any_work(sessions, tmp_path, capsys):
    assert _identify(sessions["pose-and-setpoint"], tmp_path) == 2
    err = capsys.readouterr().err
    assert f"--out {tmp_path} is a directory" in err and "identify:" not in err  # before the first flight
    assert not list(tmp_path.glob("*.tmp")) and not list(tmp_path.glob(".*.tmp"))
    a_file = tmp_path / "notes.txt"
    a_file.write_text("x")
    assert _validate(sessions["pose-and-setpoint"], a_file, "paper") == 2
    assert "must be a directory, but it is a file" in capsys.readouterr().err
    spec = Path(__file__).resolve().parents[2] / "examples" / "stability_map.toml"
    assert cli.main(["sweep", str(spec), "--out", str(a_file / "sub"), "--quiet"]) == 2
    assert f"{a_file} is a file" in capsys.readouterr().err
    assert a_file.read_text() == "x"


# 7 and 8 -------------------------------------------------------------------------------------------------
def test_reports_say_what_is_true_of_the_flight_at_hand(sessions, tmp_path):
    assert "this flight" not in CONFIGURATIONS["best"].description
    assert "paper's 230 s flight" in CONFIGURATIONS["best"].description
    folder = tmp_path / "log"  # a session folder named like the `log` start protocol
    shutil.copytree(sessions["pose-and-setpoint"], folder)
    out = tmp_path / "v"
    assert _validate(folder, out, "best") == 0
    report = (out / "report.md").read_text()
    assert report.splitlines()[0] == "# Validation: flight `log`"
    assert "start protocol `log`" in report


def test_identify_and_validate_choose_the_start_by_one_rule(sessions, tmp_path, ref):
    from harness.validation.runs import default_start

    paper = data_file("flight230_validation.csv")
    assert default_start([paper]) == "paper"
    assert default_start([sessions["pose-and-setpoint"]]) == "log"
    out = tmp_path / "p.json"
    assert _identify(sessions["pose-and-setpoint"], out) == 0  # no --start: the log's own start
    assert json.loads(out.read_text())["provenance"]["start"] == "log"


def test_a_fit_stays_within_the_physical_range_of_its_parameters(sessions):
    """A rotor lag or a drag scale below zero is no plant: the model refuses it, so the fit (and its
    Jacobian's steps) must never ask for one, whatever --bounds says (a user's first fit ended with
    'tau_motor must be >= 0' after all its flights)."""
    from harness.identify.problem import Flight, Problem

    flight = Flight.from_log(read_flight_log(sessions["pose-and-setpoint"]))
    problem = Problem([flight], ("drag_scale", "tau_motor", "mass"), bounds={"tau_motor": (-1.0, 1.0)})
    lo, hi = problem.theta_bounds()
    assert lo.tolist() == [0.0, 0.0, 0.0] and hi[0] == np.inf and hi[1] * problem.scales[1] == 1.0
    with pytest.raises(ValueError, match="tau_motor cannot be negative"):
        Problem([flight], ("tau_motor",), bounds={"tau_motor": (-1.0, -0.5)})


# 9 and 11 ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "option, message",
    [(["--release", "2024.06"], "--release 2024.06: unknown release"),
     (["--preset", "bestt"], "--preset bestt: unknown plant preset; did you mean 'best'?")],
)  # fmt: skip
def test_run_refuses_unknown_names_before_writing_anything(tmp_path, capsys, option, message):
    out = tmp_path / "run.csv"
    assert cli.main(["run", *option, "--out", str(out), "--duration", "1", "--quiet"]) == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_help_and_version_agree_with_the_code(capsys):
    from crazyflie_plant.params import PRESETS

    with pytest.raises(SystemExit):
        cli.main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert all(name in text for name in PRESETS if name != "fitted")
    with pytest.raises(SystemExit):
        cli.main(["sweep", "--help"])
    assert "usage: cfsim sweep SPEC.toml --out DIR" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        cli.main(["--version"])
    assert capsys.readouterr().out.startswith("cfsim 0.")
    with pytest.raises(SystemExit):
        cli.main(["check", "--help"])
    check = " ".join(capsys.readouterr().out.split())
    assert "dist/CrazyfliePlant.fmu" not in check and "~/.cache/cfsim" in check  # where the README says
    with pytest.raises(SystemExit):
        cli.main(["bench", "--help"])
    assert "issue" not in capsys.readouterr().out


def test_a_misspelt_fit_name_gets_the_nearest_one(sessions, tmp_path, capsys):
    out = tmp_path / "p.json"
    code = cli.main(["identify", str(sessions["pose-and-setpoint"]), "--fit", "drag_scal", "--out", str(out)])
    assert code == 2 and "did you mean 'drag_scale'?" in capsys.readouterr().err


# 12 ------------------------------------------------------------------------------------------------------
class _Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_progress_off_a_terminal_writes_a_line_every_10_s_and_the_last_state(monkeypatch):
    import harness.cosim.progress as progress
    from harness.cosim.progress import NON_TTY_INTERVAL_S, ProgressLine

    clock = _Clock()
    monkeypatch.setattr(progress.time, "perf_counter", clock)
    stream = io.StringIO()  # not a terminal
    line = ProgressLine(None, stream)
    for k in range(60):  # 30 s in 0.5 s steps
        clock.now = 0.5 * k
        line.show(f"state {k}")
    line.close()
    lines = stream.getvalue().splitlines()
    assert lines == ["state 0", "state 20", "state 40", "state 59"]
    assert NON_TTY_INTERVAL_S == 10.0 and "\r" not in stream.getvalue()
    quiet = io.StringIO()
    ProgressLine(False, quiet).show("x")
    assert quiet.getvalue() == ""


def test_validate_progress_counts_configurations_not_summed_seconds(monkeypatch):
    import harness.cosim.progress as progress

    clock = _Clock()
    monkeypatch.setattr(progress.time, "perf_counter", clock)
    stream = io.StringIO()
    meter = Progress(150_000, "validate on 2 processes", None, stream, flights=5)
    clock.now = 40.0
    meter.update(2 * 150_000 + 74_000, finished=2)
    text = stream.getvalue()
    assert "2/5 flights done" in text and "49.9 %" in text and "t = 374" not in text
    assert "ETA 0:40" in text  # 49.9 % in 40 s


def test_the_batched_sweep_counts_whole_flights():
    from harness.sweep.progress import SweepProgress

    out = io.StringIO()
    meter = SweepProgress(10, 0, enabled=True, stream=out)
    meter.in_flight(2.5)
    # whole flights only; the line's rate and ETA are wall-clock figures that may hold any digits
    assert "(+2 flown in running batches)" in out.getvalue() and "+2.5" not in out.getvalue()


# 13 ------------------------------------------------------------------------------------------------------
def test_report_text_says_no_peak_no_minus_zero_and_units():
    from harness.validation.report import fixed, parameter_text

    no_overshoot = {"rise_s": 1.2, "overshoot_pct": 0.0, "peak_s": 10.0, "settling_s": 2.0}
    assert _step_cell(no_overshoot) == "1.20 s / 0.00 % / no peak / 2.00 s"
    with_overshoot = {**no_overshoot, "overshoot_pct": 5.6, "peak_s": 1.9}
    assert "1.90 s" in _step_cell(with_overshoot)
    assert fixed(-0.0004) == "0.00" and fixed(-0.006) == "-0.01"
    assert parameter_text("vx0", 0.01040959999999997) == "vx0 = 0.0104096 m/s"
    yaw = parameter_text("yaw0", np.pi / 2)
    assert yaw.startswith("yaw0 = 1.5708 rad") and "(90.00°)" in yaw


def test_the_hover_pwm_text_says_none_rather_than_at_most_0_counts():
    from types import SimpleNamespace

    entry = SimpleNamespace(hover_pwm=[40000.0, 40000.0, 40000.0, 40000.0])
    metrics = SimpleNamespace(log_hover_pwm=[41000.0, 40000.0, 41000.0, 40000.0], configurations={"a": entry})
    text = pwm_offset_text(metrics)
    assert "at most 0 counts" not in text and "need none of it" in text
    assert "each motor's figure" not in text and "motor 1 figure" in text
    assert "+1000 counts against the m2/m4 pair" in text


# Done when: the README's own-flight steps, end to end, on both sessions -----------------------------------
@pytest.mark.parametrize("kind", ["shipped-blocks", "pose-and-setpoint"])
def test_the_own_flight_steps_run_end_to_end(sessions, tmp_path, kind, capsys):
    session = sessions[kind]
    work = tmp_path
    assert cli.main(["validate", "--log", str(session), "--out", str(work / "validation"), "--quiet"]) == 0
    fit = work / "my.json"  # the README's fit: drag and lag
    args = ["identify", str(session), "--fit", "drag_scale,tau_motor", "--out", str(fit), "--max-nfev", "2"]
    assert cli.main(args) == 0
    assert cli.main(
        ["validate", "--log", str(session), "--params", str(fit), "--out", str(work / "with-fit"), "--quiet"]
    ) == 0  # fmt: skip
    configs = json.loads((work / "with-fit" / "metrics.json").read_text())["configurations"]
    assert list(configs) == [*DEFAULT_CONFIGURATIONS, "params"]
    assert all(c["status"] == "ok" and c["rmse"]["x_cm"] > 0 for c in configs.values())
    assert cli.main(["build", "--params", str(fit), "--out", str(work / "dist")]) == 0
    from fmpy import read_model_description

    plant = read_model_description(str(work / "dist" / "CrazyfliePlant.fmu"))
    start = {v.name: v.start for v in plant.modelVariables}
    fitted = json.loads(fit.read_text())["values"]["drag_scale"]
    assert float(start["drag_scale"]) == pytest.approx(fitted, rel=1e-12)  # the fit is the FMU's default
