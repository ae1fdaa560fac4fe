"""Failures that explain themselves and keep what was there; interrupts that are interrupts (issue 13).

Each refusal is tied to the reason the FMU itself gives (its log line, from the model packages' checks);
each failed or interrupted run is checked for what it left on disk.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from harness.cli import main
from harness.run import run_flight


@pytest.mark.parametrize(
    ("args", "reason"),
    [
        (["--param", "mass=-0.03"], "plant parameter mass must be > 0, got -0.03"),
        (["--release", "1999.01"], "unknown release '1999.01'; known releases: 2023.11"),
        (["--preset", "nope"], "unknown plant preset 'nope'"),
        (["--controller-param", "posCtlPid.thrustBase=99999999"], "'posCtlPid.thrustBase' is a uint16"),
    ],
)
def test_an_fmu_refusal_carries_the_fmus_own_reason(
    plant_fmu, controller_fmu, tmp_path, capsys, args, reason
):
    out = tmp_path / "run.csv"
    argv = ["run", "--plant", str(plant_fmu), "--controller", str(controller_fmu), "--duration", "0.05"]
    status = main([*argv, *args, "--out", str(out), "--quiet"])
    assert status == 1
    assert reason in capsys.readouterr().err
    side = json.loads(out.with_suffix(".json").read_text())
    assert side["status"] == "fmu-error" and reason in side["message"]


def test_a_failed_run_never_replaces_a_good_output(plant_fmu, controller_fmu, tmp_path):
    out = tmp_path / "run.csv"
    good = run_flight(plant_fmu, controller_fmu, duration_s=0.05, out=out, progress=False)
    assert good.ok
    before = out.read_bytes(), out.with_suffix(".json").read_bytes()
    bad = run_flight(
        plant_fmu, controller_fmu, duration_s=0.05, plant_params={"mass": -0.03}, out=out, progress=False
    )
    assert bad.status == "fmu-error"
    assert (out.read_bytes(), out.with_suffix(".json").read_bytes()) == before
    partial = Path(bad.meta["output"])
    assert partial == tmp_path / "run.partial.csv" and partial.is_file()
    assert json.loads(partial.with_suffix(".json").read_text())["status"] == "fmu-error"
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "run.csv",
        "run.json",
        "run.partial.csv",
        "run.partial.json",
    ]  # no temporary file left


def test_an_out_path_ending_in_json_is_refused_before_it_can_collide_with_its_sidecar(tmp_path, capsys):
    assert main(["run", "--duration", "0.01", "--out", str(tmp_path / "x.json"), "--quiet"]) == 2
    assert "must not end in .json" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def _start_run(plant_fmu, controller_fmu, out: Path) -> subprocess.Popen:
    argv = [sys.executable, "-m", "harness.cli", "run", "--plant", str(plant_fmu)]
    argv += ["--controller", str(controller_fmu), "--duration", "600", "--out", str(out), "--quiet"]
    return subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_rows(out: Path, proc: subprocess.Popen, size: int = 40_000) -> None:
    """Until the run's temporary CSV holds some rows, i.e. the loop is flying."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        tmp = [p for p in out.parent.iterdir() if p.name.startswith(f".{out.name}.")]
        if tmp and tmp[0].stat().st_size > size:
            return
        time.sleep(0.05)
    raise AssertionError(f"the run did not start flying: {proc.communicate()}")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_mid_run_ends_it_as_interrupted_with_the_partial_csv(
    plant_fmu, controller_fmu, tmp_path, signum
):
    out = tmp_path / "run.csv"
    proc = _start_run(plant_fmu, controller_fmu, out)
    _wait_for_rows(out, proc)
    os.kill(proc.pid, signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted at t = " in err and "fmi2" not in err  # not reported as an FMU failure
    side = json.loads(out.with_suffix(".json").read_text())
    assert side["status"] == "interrupted"
    lines = out.read_text().splitlines()
    assert len(lines) > 100 and lines[0].startswith("t_s,")
    # the last row is the last record tick before the stop: at most one record interval (10 ms) earlier
    assert 0.0 <= side["t_end_s"] - float(lines[-1].split(",")[0]) <= 0.01 + 1e-9
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.json"]
