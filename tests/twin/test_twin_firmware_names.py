"""The param/log name tables (firmware_names.py) against the firmware's PARAM_ADD / LOG_ADD declarations of
each release (docs/FIRMWARE.md §17.10), and their keys against a live twin."""

from __future__ import annotations

import numpy as np
import pytest
from crazyflie_twin import Stabilizer
from crazyflie_twin import firmware_names as fn

RELEASES = ("2023.11", "2026.08")


def _types(rows) -> dict[str, str]:
    return {f"{e.group}.{e.name}": e.ctype for e in rows}


@pytest.mark.parametrize("release", RELEASES)
def test_tables_have_unique_names_and_known_types(release: str) -> None:
    for rows in (fn.param_table(release), fn.log_table(release)):
        names = [f"{e.group}.{e.name}" for e in rows]
        assert len(names) == len(set(names))
        assert {e.ctype for e in rows} <= {
            "float",
            "uint8_t",
            "int8_t",
            "uint16_t",
            "int16_t",
            "uint32_t",
            "int32_t",
        }


def test_release_differences_of_the_declarations() -> None:
    p23, p26 = _types(fn.param_table("2023.11")), _types(fn.param_table("2026.08"))
    l23, l26 = _types(fn.log_table("2023.11")), _types(fn.log_table("2026.08"))
    assert l23["motor.m1"] == "uint32_t" and l26["motor.m1"] == "uint16_t"  # motors.c LOG_ADD_CORE
    assert "ctrltarget.mode_x" in l26 and "ctrltarget.mode_x" not in l23  # stabilizer.c, 2026.08 only
    assert "hlCommander.groupmask" in p26 and "hlCommander.groupmask" not in p23
    assert p23["system.arm"] == "int8_t" and "system.arm" not in p26  # removed after 2024-06
    for p in (p23, p26):
        assert p["posCtlPid.thrustBase"] == "uint16_t" and p["pid_rate.roll_kp"] == "float"
        assert p["kalman.resetEstimation"] == "uint8_t" and p["stabilizer.controller"] == "uint8_t"
    for lt in (l23, l26):
        assert (
            lt["pm.state"] == "int8_t"
            and lt["supervisor.info"] == "uint16_t"
            and lt["sys.canfly"] == "uint8_t"
        )
        assert lt["controller.ctr_yaw"] == "int16_t" and lt["stateEstimate.x"] == "float"


@pytest.mark.parametrize("release", RELEASES)
def test_every_key_reads_on_a_flying_twin(release: str) -> None:
    stab = Stabilizer(release)
    stab.use_commander = True
    for _ in range(50):
        stab.tick()
    for e in fn.log_table(release):
        assert isinstance(fn.read_log(stab, e.key), (int, float))
    defaults = fn.param_defaults(release)
    for e in fn.param_table(release):
        if e.key != "unmodelled":
            value = fn.read_param(stab, e.key)
            if e.key.startswith("twin:"):
                assert value == defaults[(e.group, e.name)]


def test_writes_take_effect() -> None:
    stab = Stabilizer("2026.08")
    fn.write_param(stab, "twin:posCtlPid.thrustBase", 40000)
    assert stab.params["posCtlPid.thrustBase"] == 40000
    fn.write_param(stab, "rpyt:stab_mode_roll", 0)  # RATE
    sp = stab.commander.rpyt(10.0, 0.0, 0.0, 0)
    assert sp.mode.roll == 2 and sp.attitude_rate.roll == np.float32(10.0)
    fn.write_param(stab, "hl:default_takeoff_velocity", 0.25)
    hl = stab.commander.high_level
    assert hl.takeoff_with_velocity(1.0, False, 0.0, True, 0.0) == 0
    assert hl.planner.planned_trajectory.pieces[0].duration == np.float32(1.0) / np.float32(0.25)


@pytest.mark.parametrize(("vbat", "level"), [(2.9, 0), (3.0, 0), (3.85, 30), (3.87, 30), (4.2, 90)])
def test_battery_level_follows_the_charge_curve(vbat: float, level: int) -> None:
    stab = Stabilizer("2026.08")
    stab.vbat = vbat
    assert fn.read_log(stab, "pm.batteryLevel") == level
