"""The gate's calling-sequence, state and misuse checks, on FMUs whose behaviour is known by construction.

The C fixture enforces the FMI state machine and copies its whole state struct, so every check must pass on
it. CfSharedState keeps its integrator in a module global, shared by all instances. CfLeakyState keeps an
integrator outside pythonfmu's registered variables and accepts NaN and negative steps, so the state check
and those misuse cases must fail on it.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from harness.compliance.fixtures import build_c_plant, build_py_fixture
from harness.compliance.misuse import misuse_outcomes
from harness.compliance.sequence import sequence_checks


@pytest.fixture(scope="module")
def c_plant(tmp_path_factory) -> Path:
    return build_c_plant(tmp_path_factory.mktemp("c_plant"))


@pytest.fixture(scope="module")
def leaky(tmp_path_factory) -> Path:
    return build_py_fixture("CfLeakyState.py", tmp_path_factory.mktemp("leaky"))


def test_c_fixture_passes_the_calling_sequence_reset_instances_and_state_checks(c_plant):
    results = sequence_checks(c_plant)
    assert len(results) == 4
    assert all(r.passed for r in results), [(r.name, r.details) for r in results if not r.passed]


def test_hidden_state_lost_by_default_pythonfmu_handlers_is_caught(leaky):
    by_name = {r.name.split(": ", 1)[1]: r for r in sequence_checks(leaky)}
    state = by_name["get/set and serialize/deserialize FMU state resume bit-identically"]
    assert not state.passed
    assert "first difference at step 1" in state.details[0]
    # The rest of the sequence is fine for this FMU: the failure is specific to the hidden integrator.
    assert all(r.passed for name, r in by_name.items() if r is not state)


def test_instances_that_share_module_state_are_caught(tmp_path):
    shared = build_py_fixture("CfSharedState.py", tmp_path)
    by_name = {r.name.split(": ", 1)[1]: r for r in sequence_checks(shared)}
    two = by_name["two instances in one process stay independent"]
    assert not two.passed
    assert "instance A (300 steps) vs alone: first difference at step 1" in two.details


def test_c_fixture_refuses_every_misuse_case_with_fmi2error_and_a_message(c_plant):
    outcomes, skipped = misuse_outcomes(c_plant)
    cases = {o.case for o in outcomes}
    assert {"doStep before exitInitializationMode", "doStep with step size -1 ms", "negative mass"} <= cases
    assert "inertia not positive definite (ixx < 0)" in cases
    assert "set fixed parameter 'mass' after initialisation" in cases
    for o in outcomes:
        assert o.fate == "returned" and o.status_name == "fmi2Error", (o.case, o.status_name, o.fate)
        assert o.messages and "%" not in o.messages[0], (o.case, o.messages)
    assert "unknown release string" in skipped


def test_fmu_that_accepts_nan_and_negative_steps_fails_those_cases(leaky):
    outcomes, _ = misuse_outcomes(leaky)
    by_case = {o.case: o for o in outcomes}
    for case in ("NaN on Real input 'u'", "+inf on Real input 'u'", "doStep with step size -1 ms",
                 "doStep before exitInitializationMode"):  # fmt: skip
        assert by_case[case].status_name == "fmi2OK"
        assert not by_case[case].refused()
    # pythonfmu turns the KeyError of an unknown value reference into fmi2Fatal with a message: refused.
    unknown = by_case["getReal of unknown value reference 987654"]
    assert unknown.status_name == "fmi2Fatal" and unknown.refused()
