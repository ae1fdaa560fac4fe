"""Validation of any flight log (issue 10): the log's own duration, steps and signals, the start protocols,
the report about that flight, and the self-contained HTML page.

Expected values come from physics (a flight shifted in x is the same flight; a cold controller lets the
vehicle sag; a trimmed one hovers), from the paper's log (harness/data/flight230_validation.csv) and from the
project-format reading of that log, which the cfclient fixture must score identically.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from test_logformats import write_cfclient_session

from harness import cli
from harness.cosim.csvtable import Table
from harness.validation.configurations import CONFIGURATIONS
from harness.validation.logformats import read_flight_log
from harness.validation.metrics import rmse_against_log
from harness.validation.runs import DEFAULT_LOG, fly_configuration, run_validation
from harness.validation.start import make_start

CONFIG = CONFIGURATIONS["firmware-2023.11"]


def _cut(path: Path, rows: int, shift_x: float = 0.0, drop: tuple[str, ...] = ()) -> Path:
    """The first `rows` samples of the paper's log, optionally moved by shift_x in x, without `drop`."""
    lines = DEFAULT_LOG.read_text().splitlines()
    header = lines[0].split(",")
    keep = [i for i, h in enumerate(header) if h not in drop]
    out = [",".join(header[i] for i in keep)]
    for line in lines[1 : rows + 1]:
        cells = line.split(",")
        for name in ("x_sp_m", "x_m"):
            k = header.index(name)
            cells[k] = repr(float(cells[k]) + shift_x)
        out.append(",".join(cells[i] for i in keep))
    path.write_text("\n".join(out) + "\n")
    return path


def _fly(log: Table, protocol: str, duration_ms: int, config=CONFIG):
    start = make_start(protocol, log)
    return fly_configuration(config, log, path="direct", duration_ms=duration_ms, progress=False, start=start)


# float32 resolution of a position near 1 m (the firmware twin's arithmetic): 2**-23 m = 1.19e-5 cm
F32_ULP_AT_1M_CM = 100.0 * 2.0**-23


@pytest.mark.parametrize("name, tol_cm", [("paper", 1e-6), ("firmware-2023.11", 2 * F32_ULP_AT_1M_CM)])
def test_a_log_shifted_by_1_m_scores_the_same_under_the_log_start(tmp_path, name, tol_cm):
    """x steps at 10 and 20 s inside the 25 s window: the controller flies errors, not positions. The seed
    controller computes in double: the scores agree to 1e-6 cm; the firmware releases compute in float32, as
    the firmware does, and positions near 1 m carry 1.2e-5 cm less resolution than near 0."""
    config = CONFIGURATIONS[name]
    logs = [read_flight_log(_cut(tmp_path / f"{k}.csv", 2501, shift_x=k)) for k in (0.0, 1.0)]
    same = [rmse_against_log(_fly(log, "log", 25_000, config), log) for log in logs]
    for key, value in same[0].as_dict().items():
        # angles to 1e-4 deg; PWM in whole counts, of which one tick may round the other way
        tol = tol_cm if key.endswith("cm") else 1e-4 if key.endswith("deg") else 0.1
        assert abs(getattr(same[1], key) - value) < tol, key
    # the paper's fixed start (0, 0, 0.5) m is 1 m off the shifted log's first pose: its score is wrecked
    paper = rmse_against_log(_fly(logs[1], "paper", 25_000, config), logs[1])
    assert paper.x_cm > same[1].x_cm + 3.0


def test_the_trimmed_start_hovers_where_the_cold_start_sags(tmp_path):
    log = read_flight_log(_cut(tmp_path / "hover.csv", 301))  # 3 s of the opening hover at 0.5 m
    z_first = float(log["z_m"][0])
    cold = _fly(log, "log", 3000)
    trimmed = _fly(log, "trimmed", 3000)
    # a booting controller's integrators start empty: the vehicle sinks several cm before it recovers
    assert z_first - cold["z"].min() > 0.03
    # trimmed: at t = 0 it hovers at the first pose, still (within a millimetre and a mm/s); then it
    # follows the logged setpoint (0.5 m, 2 cm below the first pose) without sagging below it
    assert abs(trimmed["z"][0] - z_first) < 1e-3 and abs(trimmed["vz"][0]) < 1e-3
    assert trimmed["z"].min() > float(log["z_sp_m"][0]) - 0.005
    # the battery's clock was held through the pre-roll: at t = 0 it reads its t = 0 law value
    from crazyflie_plant.battery import make_battery

    assert trimmed["vbat"][0] == pytest.approx(make_battery("polynomial", 3.7).voltage(0.0), abs=1e-12)


def test_a_log_starting_on_the_floor_starts_on_the_floor_and_trimmed_refuses_it(tmp_path):
    log = read_flight_log(_cut(tmp_path / "air.csv", 50))
    floor = Table(log.path, {**log.columns, "z_m": np.zeros(len(log["t_s"]))})
    start = make_start("log", floor)
    assert start.on_floor and start.plant["z0"] == 0.0 and "vz0" not in start.plant
    with pytest.raises(ValueError, match="starts on the floor"):
        make_start("trimmed", floor)
    flying = make_start("log", log)
    assert "finite difference" in flying.velocity_source
    expected = (log["z_m"][1] - log["z_m"][0]) / 0.01
    assert flying.plant["vz0"] == pytest.approx(expected)


@pytest.fixture(scope="module")
def sixty(tmp_path_factory):
    """A 60 s user log without PWM, validated with one configuration, through the command line."""
    tmp = tmp_path_factory.mktemp("sixty")
    log = _cut(tmp / "my_flight_60s.csv", 6001, drop=("m1_pwm", "m2_pwm", "m3_pwm", "m4_pwm"))
    out = tmp / "out"
    code = cli.main(
        ["validate", "--log", str(log), "--path", "direct", "--config", "firmware-2023.11", "--out", str(out),
         "--quiet"]
    )  # fmt: skip
    assert code == 0
    return out


def test_a_60_s_log_simulates_60_s_and_its_report_is_about_that_log(sixty):
    rows = (sixty / "trajectory_firmware-2023.11.csv").read_text().splitlines()
    assert len(rows) == 1 + 6001 and rows[-1].startswith("60.0")
    report = (sixty / "report.md").read_text()
    assert report.startswith("# Validation: flight `my_flight_60s.csv`")
    assert "Table 3" not in report and "CrazyflieSimulation" not in report
    assert "start protocol `log`" in report and "The log has no motor PWM" in report
    metrics = json.loads((sixty / "metrics.json").read_text())
    assert "table3" not in metrics and metrics["protocol"]["start"]["protocol"] == "log"
    entry = metrics["configurations"]["firmware-2023.11"]
    assert entry["rmse"]["m1_pwm"] is None and entry["rmse"]["x_cm"] > 0
    assert entry["rmse_from_10s"]["x_cm"] > 0
    # the steps of this log: x at 10 and 20 s, y at 30 and 40 s, z at 50 s; figures around them
    assert [(s["channel"], round(s["t0_s"])) for s in metrics["log_steps"]] == [
        ("x", 10), ("x", 20), ("y", 30), ("y", 40), ("z", 50),
    ]  # fmt: skip
    for name in ("step_x.png", "step_y.png", "step_z.png", "roll_during_y_step.png", "residual_x.png"):
        assert (sixty / name).stat().st_size > 0
    assert not (sixty / "step_yaw.png").exists()  # no yaw step in the first 60 s
    assert "roll during the y step" in report and "roll right-handed" in report


def test_the_paper_flight_keeps_table3_and_the_paper_start(tmp_path):
    metrics = run_validation(["paper"], out_dir=tmp_path, path="direct", duration_ms=500, progress=False)
    assert metrics.paper_flight and metrics.start["protocol"] == "paper"
    report = (tmp_path / "report.md").read_text()
    assert "Table 3 (paper, printed)" in report and "the paper's" in report.splitlines()[0]


def test_the_cfclient_session_validates_in_one_command_like_the_project_log(tmp_path):
    ref = read_flight_log(DEFAULT_LOG)
    session = write_cfclient_session(tmp_path / "session", ref, rows=slice(0, 1301))
    project = _cut(tmp_path / "flight.csv", 1301)
    scores = []
    for src, out in ((session, tmp_path / "a"), (project, tmp_path / "b")):
        args = ["validate", "--log", str(src), "--path", "direct", "--config", "firmware-2023.11"]
        assert cli.main([*args, "--out", str(out), "--quiet"]) == 0
        scores.append(json.loads((out / "metrics.json").read_text()))
    a, b = (s["configurations"]["firmware-2023.11"]["rmse"] for s in scores)
    assert a == pytest.approx(b, rel=1e-12, abs=1e-12)
    assert scores[0]["flight"]["format"] == "cfclient"


def test_several_logs_give_one_report_across_them(tmp_path):
    logs = [_cut(tmp_path / f"f{k}.csv", 301, shift_x=float(k)) for k in (0, 1)]
    out = tmp_path / "out"
    args = ["validate", "--log", *map(str, logs), "--path", "direct", "--config", "best", "--out", str(out)]
    assert cli.main([*args, "--quiet"]) == 0
    summary = (out / "report.md").read_text()
    assert "across 2 flights" in summary and "f0.csv" in summary and "f1.csv" in summary
    assert (out / "f0" / "report.md").exists() and (out / "f1" / "metrics.json").exists()


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHECK = """<script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var bad = imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); });
  var out = document.createElement('pre');
  out.id = 'imgcheck';
  out.textContent = 'images=' + imgs.length + ' broken=' + bad.length;
  document.body.appendChild(out);
});
</script>"""


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (CI: apt-get install -y chromium)")
def test_the_html_report_shows_every_figure_in_headless_chromium(sixty, tmp_path):
    page = (sixty / "report.html").read_text()
    assert 'src="data:image/png;base64,' in page and 'src="http' not in page
    figures = len(list(sixty.glob("*.png")))
    probe = tmp_path / "probe.html"
    probe.write_text(page.replace("</body>", CHECK + "</body>"))
    profile = tmp_path / "profile"
    cmd = [
        CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        f"--user-data-dir={profile}", "--virtual-time-budget=5000", "--dump-dom", probe.as_uri(),
    ]  # fmt: skip
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120).stdout
    assert f"images={figures} broken=0" in dom, dom[-500:]


def test_metrics_json_has_no_nan(sixty):
    text = (sixty / "metrics.json").read_text()
    assert "NaN" not in text
    assert not math.isnan(json.loads(text)["configurations"]["firmware-2023.11"]["rmse"]["yaw_deg"])


def test_a_runs_own_output_replays_as_its_setpoints_and_the_sidecar_holds_the_applied_values(tmp_path):
    """Same setpoints, same FMUs, same parameters: the replay is the run, sample for sample."""
    first, second = tmp_path / "first.csv", tmp_path / "second.csv"
    base = ["run", "--duration", "3", "--preset", "paper-text", "--release", "2023.11", "--quiet"]
    assert cli.main([*base, "--param", "z0=0.0", "--out", str(first)]) == 0
    assert cli.main(["run", str(first), "--preset", "paper-text", "--release", "2023.11", "--quiet",
                     "--out", str(second)]) == 0  # fmt: skip
    a, b = (np.loadtxt(p, delimiter=",", skiprows=1) for p in (first, second))
    assert a.shape == b.shape and np.array_equal(a, b)
    side = json.loads(second.with_suffix(".json").read_text())
    plant, ctrl = side["plant_effective"], side["controller_effective"]
    assert plant["preset"] == "paper-text" and ctrl["release"] == "2023.11"
    # values the preset chose, read back from the FMU, not only those given on the command line
    assert plant["tau_motor"] == 0.0 and plant["mass"] == 0.032 and plant["z0"] == 0.0
    assert side["mapping"] == {} and side["start_ms"] == 0 and "cfsim run's output" in side["setpoints"]


def _interrupt_validate(tmp_path: Path, jobs: int, wait_for: str, duration: int) -> tuple[int, dict, Path]:
    """Start `cfsim validate` in its own process group, Ctrl-C the group once `wait_for` is being written."""
    import os
    import signal
    import sys
    import time

    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "harness.cli", "validate", "--path", "direct", "--config", "paper",
           "--config", "best", "--jobs", str(jobs), "--duration", str(duration), "--out", str(out),
           "--quiet"]  # fmt: skip
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120

    # the run writes into a new directory beside `out` (renamed to `out` at the end), and the recorder
    # streams a flight to a hidden temporary name in it, renamed when the flight ends
    def started() -> bool:
        return any(
            (d / wait_for).exists() or any(d.glob(f".{wait_for}.*.tmp")) for d in tmp_path.glob(".out.*.new")
        )

    while not started() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.1)
    time.sleep(0.5)  # inside that flight (the in-process path flies about 8 s of flight per second)
    os.killpg(proc.pid, signal.SIGINT)
    proc.communicate(timeout=120)
    return proc.returncode, json.loads((out / "metrics.json").read_text()), out


def test_ctrl_c_scores_the_configurations_that_finished_and_exits_130(tmp_path):
    code, metrics, out = _interrupt_validate(tmp_path, 1, "trajectory_best.csv", 20)
    assert code == 130 and metrics["status"] == "interrupted"
    paper, best = metrics["configurations"]["paper"], metrics["configurations"]["best"]
    assert paper["status"] == "ok" and paper["rmse"]["x_cm"] > 0
    assert best["status"] == "interrupted" and best["rmse"] is None and "interrupted" in best["message"]
    assert "interrupted" in (out / "report.md").read_text()


def test_ctrl_c_stops_the_worker_processes_too(tmp_path):
    code, metrics, _ = _interrupt_validate(tmp_path, 2, "trajectory_best.csv", 200)
    assert code == 130 and metrics["status"] == "interrupted"
    assert {e["status"] for e in metrics["configurations"].values()} == {"interrupted"}


def test_the_trimmed_pre_roll_runs_through_the_fmus_bit_for_bit_like_in_process(tmp_path):
    """The experiment starts at t = -30 s in both FMUs; the in-process path flies the same ticks."""
    log = read_flight_log(_cut(tmp_path / "hover.csv", 101))
    start = make_start("trimmed", log)
    config = CONFIGURATIONS["best"]
    flights = [
        fly_configuration(config, log, path=p, duration_ms=1000, progress=False, start=start)
        for p in ("direct", "fmu")
    ]
    assert flights[1].ok and flights[1]["t_s"][0] == 0.0 and len(flights[1]["t_s"]) == 101
    assert np.array_equal(flights[0].data, flights[1].data)


def test_a_flight_scored_against_its_own_output_scores_zero_on_every_logged_signal(tmp_path):
    """The twin's own flight written as a log with vbat, gyro rates and velocities: validating the same
    configuration on it from that log's start must find no error on any channel it scores."""
    first = fly_configuration(CONFIGURATIONS["best"], read_flight_log(DEFAULT_LOG), path="direct",
                              duration_ms=12_000, progress=False)  # fmt: skip
    deg = np.degrees
    columns = {
        "t_s": first["t_s"], "x_sp_m": first["x_sp"], "y_sp_m": first["y_sp"], "z_sp_m": first["z_sp"],
        "yaw_sp_deg": deg(first["yaw_sp"]), "x_m": first["x"], "y_m": first["y"], "z_m": first["z"],
        "roll_deg": deg(first["roll"]), "pitch_deg": deg(first["pitch"]), "yaw_deg": deg(first["yaw"]),
        **{f"m{k}_pwm": first[f"m{k}"] for k in range(1, 5)}, "vbat_v": first["vbat"],
        "gyro_x_dps": deg(first["p"]), "gyro_y_dps": deg(first["q"]), "gyro_z_dps": deg(first["r"]),
        "vx_mps": first["vx"], "vy_mps": first["vy"], "vz_mps": first["vz"],
    }  # fmt: skip
    log = tmp_path / "own.csv"
    np.savetxt(log, np.column_stack(list(columns.values())), delimiter=",", header=",".join(columns),
               comments="", fmt="%.17g")  # fmt: skip
    metrics = run_validation(["best"], log_path=log, out_dir=tmp_path / "out", path="direct", progress=False)
    entry = metrics.configurations["best"]
    assert metrics.start["velocity_source"] == "the log's vx/vy/vz"
    assert set(entry.extra) == {"vbat_v", *(f"gyro_{a}_dps" for a in "xyz"), *(f"v{a}_mps" for a in "xyz")}
    for key, value in {**entry.rmse.as_dict(), **entry.extra}.items():
        assert value < 1e-9, key
    assert "Other logged signals" in (tmp_path / "out" / "report.md").read_text()
