"""The validation configurations named for Mellinger and Brescianini: the firmware's default gains (nothing
tuned to the flight), the controller selected through the controller FMU's `controller` parameter, and the
same flight on the FMI path as on the in-process path, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from harness.validation.configurations import CONFIGURATIONS
from harness.validation.logformats import read_flight_log
from harness.validation.runs import DEFAULT_LOG, fly_configuration

NAMED = {"mellinger": (2, "2023.11"), "brescianini": (4, "2023.11"), "mellinger-2026.08": (2, "2026.08"),
         "brescianini-2026.08": (4, "2026.08")}  # fmt: skip


@pytest.mark.parametrize("name", NAMED)
def test_the_configuration_selects_the_controller_with_default_gains_only(name: str) -> None:
    config = CONFIGURATIONS[name]
    number, release = NAMED[name]
    assert config.controller_params() == {"release": release, "controller": number}  # no gain set
    assert config.preset == "best" and not config.plant_overrides
    assert CONFIGURATIONS["best"].controller_params() == {"release": "2023.11"}


@pytest.mark.parametrize("name", ["mellinger-2026.08", "brescianini-2026.08"])
def test_the_fmu_path_flies_the_in_process_flight(name: str, built_fmus) -> None:
    log = read_flight_log(DEFAULT_LOG)
    config = CONFIGURATIONS[name]
    fmu = fly_configuration(config, log, fmus=built_fmus, duration_ms=1500, progress=False)
    direct = fly_configuration(config, log, path="direct", duration_ms=1500, progress=False)
    pid = fly_configuration(CONFIGURATIONS["best"], log, path="direct", duration_ms=1500, progress=False)
    assert fmu.ok and direct.ok
    for column in ("x", "z", "roll", "m1"):
        assert np.array_equal(fmu[column], direct[column]), column
    assert not np.array_equal(direct["m1"], pid["m1"])  # not the PID
