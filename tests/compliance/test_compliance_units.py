"""The gate checks what units mean: a BaseUnit against its unit's name, a signal's unit against its quantity.

Both mutations below pass fmpy's validator and the "every Real has a unit" check; the gate must fail them.
The expected dimensions are SI definitions (N = kg m s^-2, 1 rpm = 2 pi rad / 60 s, 1 deg = pi/180 rad).
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import sys

import pytest
from harness_support import rewrite_model_description

from harness.compliance.units import UnitNameError, check_unit_meaning, parse_unit


def test_unit_names_are_read_as_the_si_defines_them():
    assert parse_unit("rad/s") == ((("rad", 1), ("s", -1)), 1.0)
    assert parse_unit("N.m.s2/rad2") == ((("kg", 1), ("m", 2), ("rad", -2)), 1.0)
    assert parse_unit("V") == ((("A", -1), ("kg", 1), ("m", 2), ("s", -3)), 1.0)
    dims, factor = parse_unit("rpm")
    assert dims == (("rad", 1), ("s", -1)) and factor == pytest.approx(2 * math.pi / 60, rel=1e-15)
    assert parse_unit("deg/s")[1] == pytest.approx(math.pi / 180, rel=1e-15)
    assert parse_unit("1") == ((), 1.0) and parse_unit("1/s") == ((("s", -1),), 1.0)
    with pytest.raises(UnitNameError, match="unknown symbol 'furlong'"):
        parse_unit("furlong/s")


def test_the_built_fmus_pass(built_fmus):
    for fmu in built_fmus.values():
        result = check_unit_meaning(fmu)
        assert result.passed, result.details


def _mutated(fmu, tmp_path, edit):
    copy = tmp_path / fmu.name
    shutil.copyfile(fmu, copy)
    rewrite_model_description(copy, lambda xml: edit(xml.decode()).encode())
    return copy


def _rad_per_s_as_rad_times_s(xml: str) -> str:
    unit = re.search(r'<Unit name="rad/s">\s*<BaseUnit [^>]*/>', xml).group(0)
    assert 's="-1"' in unit
    return xml.replace(unit, unit.replace('s="-1"', 's="1"'))


def _omega1_in_rpm(xml: str) -> str:
    # omega1 still holds rad/s (the plant is unchanged); only its declared unit says rpm
    xml, n = re.subn(r'(<ScalarVariable name="omega1"[^>]*>\s*<Real [^>]*unit=)"rad/s"', r'\1"rpm"', xml)
    assert n == 1
    if '<Unit name="rpm">' not in xml:
        rpm = '<Unit name="rpm"><BaseUnit rad="1" s="-1" factor="0.10471975511965977" /></Unit>'
        xml = xml.replace("<UnitDefinitions>", "<UnitDefinitions>" + rpm, 1)
    return xml


def test_a_rad_per_s_base_unit_written_as_rad_times_s_fails(plant_fmu, tmp_path):
    result = check_unit_meaning(_mutated(plant_fmu, tmp_path, _rad_per_s_as_rad_times_s))
    assert not result.passed
    expected = "unit 'rad/s': BaseUnit says rad^1 s^1, the name means rad^1 s^-1"
    assert any(expected in p for p in result.details), result.details


def test_omega1_declared_in_rpm_while_it_holds_rad_per_s_fails(plant_fmu, tmp_path):
    result = check_unit_meaning(_mutated(plant_fmu, tmp_path, _omega1_in_rpm))
    assert not result.passed
    (problem,) = result.details  # the rpm unit itself is right; its use for omega1 is not
    assert problem.startswith("'omega1' is declared in 'rpm'") and "'rad/s'" in problem, problem
    assert "9.5493 times off" in problem  # 60 / (2 pi)


@pytest.mark.parametrize("edit", [_rad_per_s_as_rad_times_s, _omega1_in_rpm])
def test_each_mutation_fails_cfsim_check(edit, built_fmus, tmp_path):
    plant = _mutated(built_fmus["CrazyfliePlant"], tmp_path, edit)
    controller = shutil.copy(built_fmus["CrazyflieController"], tmp_path)
    report = tmp_path / "report.md"
    cmd = [sys.executable, "-m", "harness.cli", "check", "--plant", str(plant), "--controller", controller]
    run = subprocess.run([*cmd, "--only", "static", "--report", str(report)], capture_output=True, text=True)
    assert run.returncode == 1, run.stdout + run.stderr
    assert "units mean what they say" in report.read_text()
