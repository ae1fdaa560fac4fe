"""Values the user gives are applied, or refused with a reason, never dropped (issue 13, item 6).

A single parameter equal to its declared start selects nothing (tools that write every start back keep the
preset, tests/fmu/test_fmu_start_values.py); the String parameter `overrides`, which the harness sets with
every value the user gave, applies after the preset or release whatever the value. Expected values: the
paper-text preset has no motor lag (tau_motor 0, docs/ARCHITECTURE.md, Plant presets) while 0.051 s is the
declared
start (the "best" preset's identified lag); the seed's yaw-rate Ki differs from 16.7 (docs/SEED_MODEL.md §2).
"""

from __future__ import annotations

import fmi_glue
import pytest

from harness.cosim.fmi import format_overrides
from harness.run import run_flight

KINDS = {"a": "Real", "n": "Integer", "b": "Boolean", "s": "String"}


def test_overrides_string_round_trips_every_type_exactly():
    values = {"a": 0.1 + 0.2, "n": -3, "b": True, "s": "quaternion-rk4"}
    assert fmi_glue.parse_overrides(format_overrides(values), KINDS) == values


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a", "is not name=value"),
        ("zz=1", "no parameter named 'zz'"),
        ("a=1;a=2", "'a' is given twice"),
        ("a=fast", "a='fast' is not a valid Real value"),
        ("n=1.5", "n='1.5' is not a valid Integer value"),
        ("b=yes", "b='yes' is not a valid Boolean value"),
    ],
)
def test_a_bad_overrides_item_is_refused_by_name(text, message):
    with pytest.raises(ValueError, match=message):
        fmi_glue.parse_overrides(text, KINDS)


def test_a_value_equal_to_the_start_still_applies_over_the_preset(plant_fmu, controller_fmu):
    result = run_flight(
        plant_fmu,
        controller_fmu,
        duration_s=0.01,
        plant_params={"preset": "paper-text", "tau_motor": 0.051},
        controller_params={"release": "seed-simulink", "pid_rate.yaw_ki": 16.7},
        progress=False,
    )
    assert result.ok, result.message
    # read back from the FMUs after initialisation: the values the models were built with
    assert result.meta["plant_effective"]["tau_motor"] == 0.051
    assert result.meta["plant_effective"]["preset"] == "paper-text"
    assert result.meta["controller_effective"]["pid_rate.yaw_ki"] == 16.7  # the seed profile has 16.67
    assert result.meta["controller_effective"]["release"] == "seed-simulink"


def test_without_the_override_the_preset_value_is_what_flies(plant_fmu, controller_fmu):
    result = run_flight(
        plant_fmu, controller_fmu, duration_s=0.01, plant_params={"preset": "paper-text"}, progress=False
    )
    assert result.meta["plant_effective"]["tau_motor"] == 0.0


def test_an_unknown_name_in_overrides_is_refused_with_the_fmus_reason(plant_fmu, controller_fmu):
    result = run_flight(
        plant_fmu, controller_fmu, duration_s=0.01, plant_params={"overrides": "nope=1"}, progress=False
    )
    assert result.status == "fmu-error"
    assert "overrides: no parameter named 'nope'" in result.message


def test_overrides_and_single_parameters_together_are_refused_before_loading(plant_fmu, controller_fmu):
    with pytest.raises(ValueError, match="either 'overrides' or single parameters"):
        run_flight(plant_fmu, controller_fmu, duration_s=0.01, plant_params={"overrides": "", "mass": 0.03})
