"""The misuse cases on the project's own FMUs, in pytest as in `cfsim check` (issue 13, item 7).

Every case must be refused (an error status, or for a pythonfmu call that cannot return one, a logged error
and a refused next doStep) with a log message that gives the reason, not just any message. The reasons come
from the models' parameter checks (docs/ARCHITECTURE.md: mass > 0, a positive-definite inertia, the known
presets and
releases) and the FMI 2.0 state machine.
"""

from __future__ import annotations

import tempfile

import pytest

from harness.compliance.misuse import Outcome, misuse_checks, misuse_outcomes

PLANT_CASES = {
    "doStep before exitInitializationMode",
    "doStep with step size -1 ms",
    "set fixed parameter 'mass' after initialisation",
    "negative mass",
    "inertia not positive definite (ixy = 2 max(ixx, iyy))",
    "unknown preset string 'no-such-preset'",
    "NaN on Real parameter 'mass' (no Real inputs)",
}
CONTROLLER_CASES = {
    "doStep before exitInitializationMode",
    "doStep with step size -1 ms",
    "set fixed parameter 'release' after initialisation",
    "NaN on Real input 'z'",
    "unknown release string 'no-such-release'",
}


@pytest.fixture
def private_tmp(tmp_path, monkeypatch):
    """A TMPDIR of this test's own, so that what the cases leave behind can be counted."""
    root = tmp_path / "tmp"
    root.mkdir()
    monkeypatch.setenv("TMPDIR", str(root))
    monkeypatch.setattr(tempfile, "tempdir", str(root))
    return root


@pytest.mark.parametrize(("fmu", "cases"), [("plant_fmu", PLANT_CASES), ("controller_fmu", CONTROLLER_CASES)])
def test_every_misuse_case_is_refused_with_its_reason_and_leaves_no_temp_dir(
    request, private_tmp, fmu, cases
):
    outcomes, skipped = misuse_outcomes(request.getfixturevalue(fmu))
    by_case = {o.case: o for o in outcomes}
    assert cases <= set(by_case)
    for o in outcomes:
        assert o.refused(), (o.case, o.status_name, o.fate, o.messages, o.expect)
    if fmu == "controller_fmu":
        assert set(skipped) == {"negative mass", "inertia not positive definite"}
    assert list(private_tmp.iterdir()) == []


def test_a_refusal_whose_message_gives_another_reason_does_not_count():
    unrelated = Outcome("negative mass", "fmi2DoStep", 3, ["[fmi2Error] something went wrong"], "returned",
                        expect=r"mass .*(> 0|positive)")  # fmt: skip
    assert not unrelated.refused()
    related = Outcome("negative mass", "fmi2DoStep", 3, ["[fmi2Error] plant parameter mass must be > 0"],
                      "returned", expect=r"mass .*(> 0|positive)")  # fmt: skip
    assert related.refused()


def test_cases_that_do_not_apply_are_reported_as_not_applicable_not_as_pass(controller_fmu):
    results = {r.name: r for r in misuse_checks(controller_fmu)}
    na = results["CrazyflieController.fmu: misuse: negative mass"]
    assert na.verdict == "N/A" and na.line().startswith("[N/A]")
    assert "not applicable: no parameter named 'mass'" in na.details[0]
