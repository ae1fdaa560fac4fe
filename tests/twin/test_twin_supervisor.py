"""The supervisor's arming and tumble rules per release, from supervisor.c / supervisor_state_machine.c
(docs/FIRMWARE.md §17.7): the state sequences follow from the transition tables and the 25 Hz update steps
(multiples of 40), the tumble times from the 100 ms / 1000 ms thresholds."""

from __future__ import annotations

import pytest
from crazyflie_twin import Stabilizer
from crazyflie_twin import crtp_commander_generic as generic
from crazyflie_twin.commander import PRIORITY_CRTP
from crazyflie_twin.supervisor import Supervisor

RELEASES = ("2023.11", "2026.08")


def _stab(release: str, auto_arming: bool = True) -> Stabilizer:
    stab = Stabilizer(release)
    stab.use_commander = True
    stab.supervisor = Supervisor(release, auto_arming=auto_arming)
    return stab


def _run(stab: Stabilizer, n: int) -> list[tuple[int, str]]:
    changes = []
    for _ in range(n):
        stab.tick()
        name = stab.supervisor.state_name
        if not changes or changes[-1][1] != name:
            changes.append((stab.step, name))
    return changes


@pytest.mark.parametrize("release", RELEASES)
def test_arming_required_waits_for_the_request(release: str) -> None:
    stab = _stab(release, auto_arming=False)
    assert _run(stab, 400)[-1] == (80, "PreFlChecksPassed")  # no auto-arm: it waits there
    assert stab.supervisor.request_arming(True)
    after = _run(stab, 80)
    expected = [(401, "PreFlChecksPassed"), (440, "ReadyToFly")]
    if release == "2026.08":
        expected = [(401, "PreFlChecksPassed"), (440, "Arming"), (480, "ReadyToFly")]
    assert after == expected
    assert not Supervisor(release, auto_arming=False).request_arming(True)  # refused before the checks


@pytest.mark.parametrize("release", RELEASES)
def test_tilted_on_the_ground_blocks_the_preflight_checks(release: str) -> None:
    stab = _stab(release)
    stab.acc_x, stab.acc_z = 0.87, 0.45  # about 63 deg of tilt: acc.z < 0.5 g
    assert _run(stab, 2000)[-1][1] == "PreFlChecksNotPassed"


@pytest.mark.parametrize("release", RELEASES)
def test_upside_down_in_flight(release: str) -> None:
    stab = _stab(release)
    _run(stab, 200)
    stab.commander.set_setpoint(generic.z_distance(0.0, 0.0, 0.0, 0.5), PRIORITY_CRTP, now_ms=stab.step)
    _run(stab, 80)
    assert stab.supervisor.state_name == "Flying"
    stab.acc_z = -0.9
    changes = _run(stab, 400)
    # the tumble clock starts at the first update with acc.z < 0.5 (step 320); more than 100 ms upside down
    # is first seen at step 440
    if release == "2023.11":
        assert changes[1:] == [(440, "ExceptFreeFall"), (480, "Locked")]
    else:
        assert changes[1:] == [(440, "Crashed")]
        assert stab.supervisor.is_crashed
    assert (stab.m1, stab.m2, stab.m3, stab.m4) == (0, 0, 0, 0)


def test_crash_recovery_2026() -> None:
    stab = _stab("2026.08")
    _run(stab, 200)
    stab.commander.set_setpoint(generic.z_distance(0.0, 0.0, 0.0, 0.5), PRIORITY_CRTP, now_ms=stab.step)
    _run(stab, 80)
    stab.acc_z = -0.9
    _run(stab, 200)
    assert stab.supervisor.state_name == "Crashed"
    stab.acc_z = 1.0
    _run(stab, 80)  # two updates: no longer tumbled, still Crashed until the recovery request
    assert stab.supervisor.state_name == "Crashed"
    assert stab.supervisor.request_crash_recovery(True) and not stab.supervisor.is_crashed
    changes = _run(stab, 40)
    assert changes[-1][1] == "PreFlChecksNotPassed"
