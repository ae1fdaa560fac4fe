"""`cfsim check --stabilizer-controller`: the choice is checked as the FMU checks it, and the build option it
uses makes a controller FMU whose `controller` parameter starts at that controller."""

from __future__ import annotations

import argparse
import sys
import types
from pathlib import Path

import pytest

from harness.build import write_controller_default
from harness.compliance.gate import _resolve, _selected_controller

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(("choice", "number"), [("mellinger", 2), ("Brescianini", 4), ("1", 1), ("auto", 1)])
def test_choices_resolve_to_the_firmware_numbers(choice: str, number: int) -> None:
    assert _selected_controller(choice) == number
    assert _selected_controller(None) is None


@pytest.mark.parametrize(("choice", "word"), [("indi", "INDI"), ("lee", "Lee"), ("7", "not a controller")])
def test_controllers_the_twin_does_not_run_are_refused(choice: str, word: str) -> None:
    with pytest.raises(ValueError, match=f"--stabilizer-controller: .*{word}"):
        _selected_controller(choice)


def test_it_cannot_be_combined_with_a_given_controller_fmu(tmp_path: Path) -> None:
    args = argparse.Namespace(
        plant=None, controller=tmp_path / "c.fmu", dist=None, only=None, stabilizer_controller="mellinger"
    )
    with pytest.raises(ValueError, match="do not give --controller"):
        _resolve(args)


def test_the_adapter_starts_at_the_controller_the_build_wrote(tmp_path: Path, monkeypatch) -> None:  # noqa: ANN001
    path = write_controller_default(tmp_path, "crazyflie_twin", 4)
    assert path.name == "crazyflie_twin_controller_default.py"  # a top-level module of the FMU's own name
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "crazyflie_twin_controller_default", raising=False)
    glue = types.ModuleType("crazyflie_twin_fmi_glue")  # only the helper is loaded, not the FMU class
    monkeypatch.setitem(sys.modules, "crazyflie_twin_fmi_glue", glue)
    source = (REPO / "fmu_src" / "CrazyflieController.py").read_text(encoding="utf-8")
    start = source.index("def _default_controller")
    end = source.index("\n\n\n", start)
    namespace: dict = {}
    exec("import importlib\n" + source[start:end], namespace)  # noqa: S102 - the adapter's own helper
    try:
        assert namespace["_default_controller"]("crazyflie_twin") == 4
        sys.modules["crazyflie_twin_controller_default"] = None  # not built: the PID
        assert namespace["_default_controller"]("crazyflie_twin") == 1
    finally:
        # the module must not outlive the test: every controller FMU loaded later in this process would
        # import it and start at Brescianini
        sys.modules.pop("crazyflie_twin_controller_default", None)
