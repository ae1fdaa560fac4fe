"""The gate's static checks pass on a clean FMU and fail, naming the variable, on each defect they target."""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest

from harness.compliance.fixtures import build_c_plant
from harness.compliance.static import (
    check_default_experiment,
    check_dependencies,
    check_module_names,
    check_units,
    check_validator,
    check_variability,
    static_checks,
)


@pytest.fixture(scope="module")
def c_plant(tmp_path_factory) -> Path:
    return build_c_plant(tmp_path_factory.mktemp("c_plant"))


def _mutated(fmu: Path, dest: Path, old: str, new: str, extra: dict[str, bytes] | None = None) -> Path:
    """A copy of the FMU with one text replacement in its model description (and extra files)."""
    out = dest / fmu.name
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                assert old in text, f"mutation anchor {old!r} not found"
                data = text.replace(old, new, 1).encode()
            dst.writestr(item, data)
        for name, data in (extra or {}).items():
            dst.writestr(name, data)
    return out


def test_hand_written_c_fixture_passes_every_static_check(c_plant):
    results = static_checks([c_plant])
    assert all(r.passed for r in results), [(r.name, r.details) for r in results if not r.passed]


@pytest.mark.parametrize(
    ("check", "old", "new", "finding"),
    [
        # a Real without a unit is flagged by name
        (check_units, '<Real unit="m" start="0.0"/>', '<Real start="0.0"/>', "Real 'x' has no unit"),
        # a unit missing from UnitDefinitions names the variable that uses it
        (check_units, '<Unit name="V">', '<Unit name="volt">',
         "Real 'vbat' has unit 'V' that UnitDefinitions"),
        # an output with direct feedthrough
        (check_dependencies, '<Unknown index="5" dependencies=""/>', '<Unknown index="5" dependencies="1"/>',
         "output 'x' has dependencies=\"1\" (direct feedthrough)"),
        # an output without a dependencies attribute
        (check_dependencies, '<Unknown index="6" dependencies=""/>', '<Unknown index="6"/>',
         "output 'y' has no dependencies attribute"),
    ],
)  # fmt: skip
def test_model_description_defect_is_flagged_naming_the_variable(c_plant, tmp_path, check, old, new, finding):
    result = check(_mutated(c_plant, tmp_path, old, new))
    assert not result.passed
    assert any(finding in d for d in result.details), result.details


def test_integer_without_variability_counts_as_continuous(c_plant, tmp_path):
    bad = _mutated(c_plant, tmp_path, 'causality="input" variability="discrete"', 'causality="input"')
    result = check_variability(bad)
    assert not result.passed
    assert result.details == ["Integer 'm1' has variability absent, i.e. continuous"]
    # fmpy's validator catches the same defect: the gate runs both.
    assert not check_validator(bad).passed


@pytest.mark.parametrize(
    ("attrs", "problem"),
    [
        ('startTime="0.0" stopTime="20.0" stepSize="0.0015"', "not a whole number of 1 ms"),
        ('startTime="0.0" stopTime="20.0"', "stepSize=None"),
        ('startTime="1.0" stopTime="20.0" stepSize="0.001"', "startTime=1.0"),
        ('startTime="0.0" stopTime="0.0" stepSize="0.001"', "stopTime=0.0"),
    ],
)
def test_default_experiment_that_is_not_sensible_is_flagged(c_plant, tmp_path, attrs, problem):
    bad = _mutated(c_plant, tmp_path, 'startTime="0.0" stopTime="20.0" stepSize="0.001"', attrs)
    result = check_default_experiment(bad)
    assert not result.passed
    assert any(problem in d for d in result.details), result.details


def test_module_shipped_by_two_fmus_is_flagged(c_plant, tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    anchor = 'generationTool="hand-written"'
    a = _mutated(c_plant, tmp_path / "a", anchor, anchor, {"resources/shared_model/__init__.py": b"A = 1\n"})
    b = _mutated(c_plant, tmp_path / "b", anchor, anchor, {"resources/shared_model/__init__.py": b"A = 1\n"})
    result = check_module_names([a, b])
    assert not result.passed
    assert any("module 'shared_model' is shipped by both" in d for d in result.details)


def test_pythonfmu_runtime_must_be_byte_identical(c_plant, tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    anchor = 'generationTool="hand-written"'
    same = {"resources/pythonfmu/__init__.py": b"VERSION = '0.7.0'\n"}
    a = _mutated(c_plant, tmp_path / "a", anchor, anchor, same)
    b = _mutated(c_plant, tmp_path / "b", anchor, anchor, same)
    assert check_module_names([a, b]).passed
    (tmp_path / "c").mkdir()
    other = {"resources/pythonfmu/__init__.py": b"VERSION = '0.6'\n"}
    c = _mutated(c_plant, tmp_path / "c", anchor, anchor, other)
    result = check_module_names([a, c])
    assert not result.passed
    assert "pythonfmu runtime differs" in result.details[0]
