"""`cfsim check` end to end on fixture FMUs: exit 0 if every check passes, 1 on a failure, 2 on bad input."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from harness.compliance import gate as compliance
from harness.compliance.fixtures import build_c_plant, build_py_fixture


@pytest.fixture(scope="module")
def fixtures(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("gate")
    return {
        "plant": build_c_plant(d),
        "controller": build_py_fixture("CfFixtureController.py", d),
        "leaky": build_py_fixture("CfLeakyState.py", d),
    }


def _args(tmp_path: Path, *argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    compliance.add_arguments(parser)
    return parser.parse_args([*argv, "--dist", str(tmp_path), "--report", str(tmp_path / "report.md")])


def test_gate_passes_a_compliant_pair_and_writes_the_report(fixtures, tmp_path, capsys):
    args = _args(
        tmp_path, "--plant", str(fixtures["plant"]), "--controller", str(fixtures["controller"]),
        "--only", "static", "--only", "sequence", "--only", "misuse",
    )  # fmt: skip
    assert compliance.main(args) == 0
    out = capsys.readouterr().out
    assert "[FAIL]" not in out
    report = (tmp_path / "report.md").read_text()
    assert "| PASS | CFixturePlant.fmu: misuse: negative mass |" in report
    assert "fmi2ExitInitializationMode -> fmi2Error" in report


def test_gate_fails_when_an_fmu_loses_hidden_state(fixtures, tmp_path, capsys):
    args = _args(
        tmp_path,
        "--plant",
        str(fixtures["plant"]),
        "--controller",
        str(fixtures["leaky"]),
        "--only",
        "sequence",
    )
    assert compliance.main(args) == 1
    assert "[FAIL] CfLeakyState.fmu: get/set and serialize/deserialize" in capsys.readouterr().out


def test_gate_names_a_missing_fmu_and_exits_2(tmp_path, capsys):
    missing = tmp_path / "nope.fmu"
    args = _args(tmp_path, "--plant", str(missing), "--controller", str(missing), "--only", "static")
    assert compliance.main(args) == 2
    assert f"FMU not found: {missing}" in capsys.readouterr().err


def test_sigint_stops_the_gate_promptly_as_interrupted_not_as_failures(built_fmus, tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    report = tmp_path / "report.md"
    cmd = [sys.executable, "-m", "harness.cli", "check", "--plant", str(built_fmus["CrazyfliePlant"])]
    cmd += [
        "--controller",
        str(built_fmus["CrazyflieController"]),
        "--only",
        "misuse",
        "--report",
        str(report),
    ]
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {**os.environ, "TMPDIR": str(tmp)}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 60
    # inside the misuse group: the first child's unzip folder exists
    while not any(tmp.glob("cfsim_misuse_*")) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, (out, err)
    assert "cfsim: interrupted" in err and "[FAIL]" not in out and "checks passed" not in out
    assert not report.exists()  # an interrupted gate writes no report that looks like a result
