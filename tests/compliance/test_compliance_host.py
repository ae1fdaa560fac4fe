"""The C host check: an FMU must run in a C host started with an empty environment (env -i).

A C FMU does; a pythonfmu FMU without the project's loader does not (its wrapper leaves Python's symbols
undefined, PythonFMU #202) and runs only with LD_PRELOAD, PYTHONHOME and PYTHONPATH, which the check reports;
the project's FMUs, with their loader, pass as they are.
"""

from __future__ import annotations

import pytest

from harness.compliance.fixtures import build_c_plant, build_py_fixture
from harness.compliance.host import host_checks, libpython

pytestmark = pytest.mark.skipif(libpython() is None, reason="this Python has no shared libpython")


def test_a_c_fmu_passes_and_a_pythonfmu_fmu_without_the_loader_fails_under_env_i(tmp_path):
    fmus = [build_c_plant(tmp_path), build_py_fixture("CfFixtureController.py", tmp_path)]
    c_result, py_result = host_checks(fmus)
    assert c_result.passed, c_result.details
    assert c_result.details[0].startswith("env -i: exit 0")
    assert not py_result.passed
    assert "undefined symbol" in py_result.details[0]
    # with the documented environment it runs, and the hover command spins the motors (m1 > 0)
    assert py_result.details[1].startswith("with LD_PRELOAD, PYTHONHOME, PYTHONPATH: exit 0")
    assert "integer vr" in py_result.details[1]


def test_the_projects_fmus_and_their_closed_loop_pass_under_env_i(built_fmus, tmp_path):
    from harness.cosim.ssp import write_system_ssp

    plant, ctrl = built_fmus["CrazyfliePlant"], built_fmus["CrazyflieController"]
    ssp = write_system_ssp(plant, ctrl, tmp_path / "CrazyflieSystem.ssp")
    results = host_checks([plant, ctrl], ssp)
    assert [r.passed for r in results] == [True, True, True], [r.details for r in results]
    assert "z(10 s) = 0.51" in results[2].details[0]
