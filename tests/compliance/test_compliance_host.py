"""The C host check: a C FMU runs in it as is; a pythonfmu FMU needs libpython preloaded (PythonFMU #202)."""

from __future__ import annotations

import pytest

from harness.compliance.fixtures import build_c_plant, build_py_fixture
from harness.compliance.host import host_checks, libpython

pytestmark = pytest.mark.skipif(libpython() is None, reason="this Python has no shared libpython")


def test_c_plant_and_a_pythonfmu_fmu_run_in_the_c_host_with_the_documented_environment(tmp_path):
    fmus = [build_c_plant(tmp_path), build_py_fixture("CfFixtureController.py", tmp_path)]
    c_result, py_result = host_checks(fmus)
    assert c_result.passed and py_result.passed, (c_result.details, py_result.details)
    # Without the environment the C FMU still runs, the pythonfmu FMU cannot even be loaded.
    assert c_result.details[2].startswith("without it: exit 0")
    assert "undefined symbol" in py_result.details[2]
    # The hover command spins the motors: m1 is reported and positive.
    assert "integer vr" in py_result.details[1]
