"""The gate's FMI 3.0 group: it passes on the built editions, and its interface comparison sees a mismatch."""

from __future__ import annotations

from harness.compliance.edition3 import fmi3_checks, interface_differences


def test_the_fmi3_group_passes_on_the_built_editions(built_fmus, built_fmus3):
    plant, ctrl = built_fmus["CrazyfliePlant"], built_fmus["CrazyflieController"]
    results = fmi3_checks(plant, ctrl, built_fmus3["CrazyfliePlant"].parent)
    assert len(results) == 7 and all(r.passed and r.applicable for r in results), [
        (r.name, r.details) for r in results if not r.passed
    ]


def test_a_30_edition_of_the_other_fmu_is_not_the_same_interface(built_fmus, built_fmus3):
    problems = interface_differences(built_fmus["CrazyfliePlant"], built_fmus3["CrazyflieController"])
    assert "'omega1' is missing" in problems  # a plant output the controller does not have


def test_without_fmi3_editions_the_group_is_not_applicable(built_fmus, tmp_path):
    plant, ctrl = built_fmus["CrazyfliePlant"], built_fmus["CrazyflieController"]
    (result,) = fmi3_checks(plant, ctrl, tmp_path)
    assert not result.applicable and "cfsim build --fmi 3" in result.details[0]
