"""The controller numbering of controller.h per release and the twin's refusal of what it does not run."""

from __future__ import annotations

import numpy as np
import pytest
from crazyflie_twin.controller_types import (
    ControllerChoiceError,
    available,
    controller_table,
    name_of,
    number_of,
    resolve,
)


def test_numbering_of_each_release() -> None:
    """ControllerType in 2023.11: AutoSelect, PID, Mellinger, INDI, Brescianini; 2026.08 adds Lee (5)."""
    assert [(e.number, e.name) for e in controller_table("2023.11")] == [
        (0, "None"), (1, "PID"), (2, "Mellinger"), (3, "INDI"), (4, "Brescianini"),
    ]  # fmt: skip
    assert [(e.number, e.name) for e in controller_table("2026.08")][-1] == (5, "Lee")
    assert [e.enum for e in controller_table("2026.08")][3] == "ControllerTypeINDI"
    assert available("2026.08") == "0 (auto: PID), 1 PID, 2 Mellinger, 4 Brescianini"


@pytest.mark.parametrize("release", ["2023.11", "2026.08"])
def test_auto_select_runs_the_pid(release: str) -> None:
    assert resolve(release, 0) == 1
    assert name_of(release, 0) == "PID"
    assert [resolve(release, n) for n in (1, 2, 4)] == [1, 2, 4]


@pytest.mark.parametrize(
    ("release", "number", "words"),
    [
        ("2023.11", 3, "INDI"),
        ("2026.08", 3, "INDI"),
        ("2026.08", 5, "Lee"),
        ("2023.11", 5, "not a controller of firmware 2023.11"),
        ("2026.08", 6, "numbers 0 to 5"),
        ("2026.08", -1, "not a controller"),
    ],
)
def test_refusals_name_what_is_available(release: str, number: int, words: str) -> None:
    with pytest.raises(ControllerChoiceError) as err:
        resolve(release, number)
    assert words in str(err.value)
    assert "1 PID, 2 Mellinger, 4 Brescianini" in str(err.value)


def test_names_and_bad_input() -> None:
    assert number_of("2026.08", "mellinger") == 2
    assert number_of("2023.11", "Brescianini") == 4
    assert number_of("2026.08", "auto") == 1
    assert number_of("2026.08", " 2 ") == 2
    with pytest.raises(ControllerChoiceError, match="does not implement"):
        number_of("2026.08", "lee")
    with pytest.raises(ControllerChoiceError, match="unknown controller 'geometric'"):
        number_of("2026.08", "geometric")
    assert resolve("2026.08", np.int64(2)) == 2 and number_of("2023.11", np.uint8(4)) == 4
    for bad in (True, 2.0, None):
        with pytest.raises(ControllerChoiceError, match="must be an integer"):
            resolve("2026.08", bad)
    with pytest.raises(ControllerChoiceError, match="known releases"):
        controller_table("2024.2")
    assert issubclass(ControllerChoiceError, ValueError)
