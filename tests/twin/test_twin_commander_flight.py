"""Closed loop: the commander path of the twin flies the plant ("best" preset) through a high-level takeoff,
a go_to with a yaw turn and a landing. Physical expectations, not firmware bits: the vehicle ends near each
planned end point (a few cm: the PID's height offset settles slowly) and rests on the floor with the motors
off after the landing (planner IDLE, null setpoints). The supervisor leaves Flying 2 s after the motors stop
(supervisor.c's is-flying hysteresis); 2023.11 then resets and re-arms at once, 2026.08 waits in Landed."""

from __future__ import annotations

import math

import pytest
from crazyflie_plant import Plant, params_for_preset
from crazyflie_twin import Stabilizer

INPUTS = ("x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw", "p", "q", "r", "vbat")


@pytest.mark.parametrize("release", ["2023.11", "2026.08"])
def test_takeoff_go_to_with_yaw_and_land(release: str) -> None:
    stab = Stabilizer(release)
    stab.use_commander = True
    plant = Plant(params_for_preset("best"))
    hl = stab.commander.high_level
    commands = {
        300: lambda: hl.takeoff(0.5, 0.0, True, 2.0),
        3500: lambda: hl.go_to(False, 0.5, -0.25, 0.5, math.radians(90.0), 3.0),
        8000: lambda: hl.land(0.0, 0.0, True, 2.0),
    }
    seen = {}
    states = []
    for k in range(12500):  # landed at 10 s; the supervisor sees "not flying" 2 s later
        for name in INPUTS:
            setattr(stab, name, getattr(plant, name))
        if k in commands:
            hl.now_us = k * 1000
            assert commands[k]() == 0
        stab.tick()
        plant.set_pwm(stab.m1, stab.m2, stab.m3, stab.m4)
        plant.do_step(k * 1e-3, 1e-3)
        if not states or states[-1] != stab.supervisor.state_name:
            states.append(stab.supervisor.state_name)
        if k in (3400, 7900):
            seen[k] = (plant.x, plant.y, plant.z, math.degrees(plant.yaw))
    x, y, z, yaw = seen[3400]
    assert abs(x) < 0.01 and abs(y) < 0.01 and abs(z - 0.5) < 0.05 and abs(yaw) < 1.0
    x, y, z, yaw = seen[7900]
    assert abs(x - 0.5) < 0.03 and abs(y + 0.25) < 0.03 and abs(z - 0.5) < 0.05 and abs(yaw - 90.0) < 3.0
    assert plant.z == 0.0 and hl.state == 0 and (stab.m1, stab.m2, stab.m3, stab.m4) == (0, 0, 0, 0)
    after = states[states.index("Flying") + 1 :]
    if release == "2023.11":
        assert after == ["Landed", "Reset", "PreFlChecksNotPassed", "PreFlChecksPassed", "ReadyToFly"]
    else:
        assert after == ["Landed"]
