"""The stabilizer's commander path (Stabilizer.use_commander, docs/FIRMWARE.md §17.9): every setpoint mode a
CRTP packet can select, the high-level commander at 100 Hz, the supervisor's arming sequence and watchdog.

Expected values are hand calculations from the firmware's source logic (position_controller_pid.c: body-yaw
rotation unless velocity_body, PID P + I terms with the default gains posCtlPid.zKp 2, zKi 0.5, velCtlPid
vxKp/vyKp/vzKp 25, vxKi/vyKi 1, vzKi 15, thrustBase 36000, dt 0.01; controller_pid.c: roll/pitch from the
setpoint when x or y is disabled, manual thrust when z is disabled, yaw rate integrated at 500 Hz;
supervisor.c: 25 Hz updates, the 500 ms / 2000 ms watchdog), not the twin's output.
"""

from __future__ import annotations

import math

import pytest
from crazyflie_twin import Stabilizer
from crazyflie_twin import crtp_commander_generic as generic
from crazyflie_twin.commander import PRIORITY_CRTP
from crazyflie_twin.pid import INTEG

RELEASES = ("2023.11", "2026.08")
DT = 0.01  # position loop
WARM = 200  # ticks until the supervisor lets the vehicle fly (2023.11: 120, 2026.08: 160, see below)


def _ready(release: str, yaw_deg: float = 0.0) -> Stabilizer:
    stab = Stabilizer(release)
    stab.use_commander = True
    stab.yaw = math.radians(yaw_deg)
    for _ in range(WARM):
        stab.tick()
    assert stab.supervisor.state_name == "ReadyToFly"
    return stab


def _send(stab: Stabilizer, sp) -> None:
    stab.commander.set_setpoint(sp, PRIORITY_CRTP, now_ms=stab.step)


def _run_to_position_tick(stab: Stabilizer) -> None:
    """Ticks through the next position tick (a multiple of 10) and the attitude tick on it."""
    while True:
        stab.tick()
        if stab.step % 10 == 0:
            return


def _pi(kp: float, ki: float, e: float) -> float:
    return kp * e + ki * (e * DT)


@pytest.mark.parametrize("release", RELEASES)
def test_arming_sequence_of_the_default_configuration(release: str) -> None:
    """Auto-arming (CONFIG_MOTORS_REQUIRE_ARMING off): NotInitialized -> PreFlChecksNotPassed (step 40) ->
    PreFlChecksPassed (80, arms itself) -> 2023.11 ReadyToFly (120); 2026.08 Arming (120) -> ReadyToFly
    (160)."""
    stab = Stabilizer(release)
    stab.use_commander = True
    seen = {}
    for _ in range(WARM):
        stab.tick()
        seen.setdefault(stab.supervisor.state_name, stab.step)
    if release == "2023.11":
        assert seen == {
            "NotInitialized": 1,
            "PreFlChecksNotPassed": 40,
            "PreFlChecksPassed": 80,
            "ReadyToFly": 120,
        }
    else:
        assert seen == {
            "NotInitialized": 1, "PreFlChecksNotPassed": 40, "PreFlChecksPassed": 80, "Arming": 120,
            "ReadyToFly": 160,
        }  # fmt: skip


@pytest.mark.parametrize("release", RELEASES)
def test_velocity_world_rotates_into_the_body_yaw_frame(release: str) -> None:
    stab = _ready(release, yaw_deg=90.0)
    _send(stab, generic.velocity_world(0.2, 0.0, 0.125, 0.0))
    _run_to_position_tick(stab)
    # at yaw 90 deg the world +x velocity is the body -y velocity: roll = -PID(vy_body) = -PID(-0.2) > 0
    assert stab.att_sp_roll == pytest.approx(_pi(25, 1, 0.2), rel=1e-5)
    assert stab.att_sp_pitch == pytest.approx(0.0, abs=1e-4)
    assert stab.cmd_thrust == pytest.approx(_pi(25, 15, 0.125) * 1000 + 36000, rel=1e-6)


@pytest.mark.parametrize("release", RELEASES)
def test_hover_body_frame_velocity_and_height(release: str) -> None:
    stab = _ready(release, yaw_deg=90.0)
    _send(stab, generic.hover(0.2, 0.0, 0.0, 0.5))
    _run_to_position_tick(stab)
    # velocity_body: no rotation, body vx 0.2 gives pitch = -PID(0.2)
    assert stab.att_sp_pitch == pytest.approx(-_pi(25, 1, 0.2), rel=1e-5)
    assert stab.att_sp_roll == pytest.approx(0.0, abs=1e-6)
    vz = _pi(2, 0.5, 0.5)  # the z position PID's velocity, under its 1.1 m/s limit
    assert stab.cmd_thrust == pytest.approx(_pi(25, 15, vz) * 1000 + 36000, rel=1e-6)


@pytest.mark.parametrize("release", RELEASES)
def test_z_distance_attitude_abs_and_yaw_rate(release: str) -> None:
    stab = _ready(release)
    _send(stab, generic.z_distance(5.0, -3.0, 10.0, 0.5, legacy=True))  # type 2: stored rate -10 deg/s
    _run_to_position_tick(stab)  # step 210: the yaw integration starts here (thrust was 0 before)
    for _ in range(10):
        stab.tick()  # step 220: six attitude ticks from 210
    assert stab.att_sp_roll == 5.0 and stab.att_sp_pitch == -3.0  # x, y disabled: angles from the setpoint
    assert stab.att_sp_yaw == pytest.approx(-10.0 * 0.002 * 6, rel=1e-5)


@pytest.mark.parametrize("release", RELEASES)
def test_rpyt_manual_thrust_and_angles(release: str) -> None:
    stab = _ready(release)
    cmd = stab.commander
    _send(stab, cmd.rpyt(0.0, 0.0, 0.0, 0))  # a zero-thrust packet unlocks the thrust
    _send(stab, cmd.rpyt(4.0, -2.0, 0.0, 30000))
    for _ in range(2):
        stab.tick()
    assert stab.att_sp_roll == 4.0 and stab.att_sp_pitch == -2.0
    assert stab.cmd_thrust == 30000.0  # z disabled: the setpoint's thrust, no tilt compensation


@pytest.mark.parametrize("release", RELEASES)
def test_position_mode_matches_the_default_path(release: str) -> None:
    """The generic position packet drives the same controller as the FMU's position inputs: after the
    supervisor's warm-up both paths give the same motor commands, tick for tick."""
    a = _ready(release)
    b = Stabilizer(release)
    b.sp_active, b.x_sp, b.y_sp, b.z_sp, b.yaw_sp = True, 0.1, -0.1, 0.5, 0.0
    b.set_state(_restore_controller(a, b))
    _send(a, generic.position(0.1, -0.1, 0.5, 0.0))
    for _ in range(300):
        a.tick()
        b.tick()
        assert (a.m1, a.m2, a.m3, a.m4, a.cmd_thrust) == (b.m1, b.m2, b.m3, b.m4, b.cmd_thrust)


def _restore_controller(a: Stabilizer, b: Stabilizer) -> dict:
    state = a.get_state()
    state["inputs"] = {k: getattr(b, k) for k in state["inputs"]}
    state["use_commander"] = False
    return state


@pytest.mark.parametrize("release", RELEASES)
def test_watchdog_levels_out_then_stops_the_motors(release: str) -> None:
    stab = _ready(release)
    sp = generic.velocity_world(0.0, 0.0, 0.1, 0.0)
    _send(stab, generic.z_distance(8.0, 0.0, 0.0, 0.5))
    sent = stab.step
    for _ in range(100):
        stab.tick()
    assert stab.supervisor.state_name == "Flying" and stab.m1 > 0
    states = {}
    while stab.step < sent + 2200:
        stab.tick()
        states.setdefault(stab.supervisor.state_name, stab.step)
    # 25 Hz updates run on steps 40k at tick 40k - 1; the setpoint's age first exceeds 500 ms and 2000 ms
    level_out = next(s for s in range(sent, sent + 3000) if s % 40 == 0 and (s - 1) - sent > 500)
    free_fall = next(s for s in range(sent, sent + 3000) if s % 40 == 0 and (s - 1) - sent > 2000)
    assert states["WarningLevelOut"] == level_out
    assert states["ExceptFreeFall"] == free_fall and states["Locked"] == free_fall + 40
    assert stab.m1 == stab.m2 == stab.m3 == stab.m4 == 0
    del sp


@pytest.mark.parametrize("release", RELEASES)
def test_level_out_attitude(release: str) -> None:
    stab = _ready(release)
    _send(stab, generic.z_distance(8.0, 4.0, 0.0, 0.5))
    while stab.supervisor.state_name != "WarningLevelOut":
        stab.tick()
    stab.tick()
    stab.tick()
    assert stab.att_sp_roll == 0.0 and stab.att_sp_pitch == 0.0  # z kept: still thrusting
    assert stab.cmd_thrust > 0


@pytest.mark.parametrize("release", RELEASES)
def test_high_level_takeoff_through_the_stabilizer(release: str) -> None:
    """The planner runs on the 100 Hz steps only; the setpoint it hands out is held in between, and the
    trajectory starts at the command's time."""
    stab = _ready(release)
    hl = stab.commander.high_level
    hl.now_us = stab.step * 1000
    assert hl.takeoff(1.0, 0.0, True, 2.0) == 0
    seen = []
    for _ in range(30):
        stab.tick()
        seen.append((stab.step, float(stab._setpoint.position.z)))
    changes = [step for (step, z), (_, z0) in zip(seen[1:], seen[:-1], strict=True) if z != z0]
    assert changes and all(step % 10 == 0 for step in changes)
    assert stab._setpoint.mode == (1, 1, 1, 0, 0, 1, 0)


@pytest.mark.parametrize("release", RELEASES)
def test_alt_hold_vertical_velocity(release: str) -> None:
    stab = _ready(release)
    _send(stab, generic.alt_hold(3.0, -1.0, 0.0, 0.2))  # roll, pitch deg, yaw rate, vz m/s
    _run_to_position_tick(stab)
    assert stab.cmd_thrust == pytest.approx(_pi(25, 15, 0.2) * 1000 + 36000, rel=1e-6)  # vz PID directly
    assert stab.att_sp_roll == 3.0 and stab.att_sp_pitch == -1.0


def test_manual_rate_mode_2026() -> None:
    """2026.08 manual packet (type 11) with the rate flag: roll/pitch rates go straight to the rate PIDs,
    thrust is the packet's uint16."""
    import struct

    stab = _ready("2026.08")
    sp = stab.commander.decode_generic(struct.pack("<BfffHb", 11, 30.0, -20.0, 0.0, 25000, 1))
    _send(stab, sp)
    stab.tick()
    stab.tick()
    assert stab.rate_sp_roll == 30.0 and stab.rate_sp_pitch == -20.0
    assert stab.cmd_thrust == 25000.0


@pytest.mark.parametrize("release", RELEASES)
def test_rpyt_alt_hold_resets_the_position_pids_once(release: str) -> None:
    """flightmode.althold: the first RPYT packet resets the position PIDs (crtp_commander_rpyt.c); thrust
    32767 + 3277 counts asks vz = 3277 / 32767 m/s, so the vz integral restarts from that error alone."""
    stab = _ready(release)
    cmd = stab.commander
    _send(stab, cmd.rpyt(0.0, 0.0, 0.0, 0))
    _send(stab, generic.velocity_world(0.0, 0.0, 0.3, 0.0))  # wind the vz integrator up first
    for _ in range(50):
        stab.tick()
    assert stab._controller.pid("pid_vz")[INTEG] != 0
    cmd.rpyt_decoder.alt_hold = True
    _send(stab, cmd.rpyt(0.0, 0.0, 0.0, 32767 + 3277))
    _run_to_position_tick(stab)
    vz = (32767 + 3277 - 32767) / 32767
    assert stab._controller.pid("pid_vz")[INTEG] == pytest.approx(vz * DT, rel=1e-5)
    assert not cmd.rpyt_decoder.position_reset_requested
