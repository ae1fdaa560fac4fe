"""The commander, the high-level commander's acceptance rules and the CRTP setpoint decoders, against the
firmware's logic (crtp_commander_high_level.c handleCommand and its command functions, planner.c acceptance,
commander.c priorities, crtp_commander_generic.c and crtp_commander_rpyt.c decoders; docs/FIRMWARE.md §17).
Expected values are the C source's rules worked by hand, not the twin's output.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from crazyflie_twin import crtp_commander_generic as generic
from crazyflie_twin.commander import PRIORITY_CRTP, PRIORITY_HIGHLEVEL, Commander
from crazyflie_twin.commander_types import FullSetpoint, Mode
from crazyflie_twin.crtp_commander_high_level import EBUSY, ENOEXEC, HighLevelCommander
from crazyflie_twin.planner import (
    TRAJECTORY_STATE_DISABLED,
    TRAJECTORY_STATE_FLYING,
    TRAJECTORY_STATE_IDLE,
    TRAJECTORY_STATE_LANDING,
)
from crazyflie_twin.stabilizer_types import State

f32 = np.float32
RELEASES = ("2023.11", "2026.08")


def _state(x=0.0, y=0.0, z=0.0, yaw_deg=0.0) -> State:
    s = State(f32(0.0))
    s.position.x, s.position.y, s.position.z = f32(x), f32(y), f32(z)
    s.attitude.yaw = f32(yaw_deg)
    return s


def _tick(hl: HighLevelCommander, state: State, k: int) -> tuple[bool, FullSetpoint]:
    sp = FullSetpoint()
    return hl.get_setpoint(sp, state, 10 * k, now_us=k * 10_000), sp


@pytest.mark.parametrize("release", RELEASES)
def test_acceptance_rules_and_return_codes(release: str) -> None:
    hl = HighLevelCommander(release)
    st = _state(0.3, -0.2, 0.0)
    _tick(hl, st, 0)  # idle: copies the state into the last-known setpoint
    assert hl.pos == (f32(0.3), f32(-0.2), f32(0.0))
    assert hl.takeoff(1.0, 0.0, False, 2.0, now_us=10_000) == 0
    assert hl.state == TRAJECTORY_STATE_FLYING
    assert hl.takeoff(1.0, 0.0, False, 2.0, now_us=20_000) == 1  # plan_takeoff: only from IDLE
    assert hl.land(0.0, 0.0, True, 2.0, now_us=30_000) == 0  # plan_land: from FLYING
    assert hl.state == TRAJECTORY_STATE_LANDING
    assert hl.land(0.0, 0.0, True, 2.0, now_us=40_000) == 1  # ... but not while LANDING
    assert hl.go_to(False, 1.0, 0.0, 1.0, 0.0, 1.0, now_us=50_000) == 0  # go_to: always, out of LANDING
    assert hl.state == TRAJECTORY_STATE_FLYING
    assert hl.stop() == 0 and hl.state == TRAJECTORY_STATE_IDLE
    assert hl.land(0.0, 0.0, True, 1.0, now_us=60_000) == 0  # land from IDLE is accepted too
    assert hl.state == TRAJECTORY_STATE_LANDING
    assert hl.disable() == 0 and hl.state == TRAJECTORY_STATE_DISABLED
    assert hl.takeoff(1.0, 0.0, False, 2.0, now_us=70_000) == 1  # DISABLED is not IDLE


@pytest.mark.parametrize("release", RELEASES)
def test_blocked_commands_and_group_mask(release: str) -> None:
    hl = HighLevelCommander(release)
    hl.block(True)
    assert hl.takeoff(1.0, 0.0, False, 2.0) == EBUSY == 16
    assert hl.go_to(False, 1.0, 0.0, 1.0, 0.0, 1.0) == EBUSY
    assert hl.land(0.0, 0.0, True, 1.0) == EBUSY
    assert hl.stop() == 0  # stop() has no isBlocked check
    hl.block(False)
    hl.set_group_mask(0b0010)
    assert hl.takeoff(1.0, 0.0, False, 2.0, group_mask=0b0001) == 0  # not our group: ignored, code 0
    assert hl.state == TRAJECTORY_STATE_IDLE
    assert hl.takeoff(1.0, 0.0, False, 2.0, group_mask=0b0110) == 0
    assert hl.state == TRAJECTORY_STATE_FLYING
    hl.block(True)  # blocking a flying planner stops it
    assert hl.state == TRAJECTORY_STATE_IDLE


def test_release_specific_commands() -> None:
    assert HighLevelCommander("2023.11").go_to2(False, True, 1.0, 0.0, 1.0, 0.0, 1.0) == ENOEXEC == 8
    assert HighLevelCommander("2023.11").spiral(False, False, 1.0, 0.5, 0.5, 0.0, 2.0) == ENOEXEC
    assert HighLevelCommander("2026.08").go_to2(False, True, 1.0, 0.0, 1.0, 0.0, 1.0) == 0
    assert HighLevelCommander("2023.11").handle_packet(bytes([13, 0, 0, 0, 0, 0]) + b"\0" * 4) == ENOEXEC
    assert HighLevelCommander("2026.08").handle_packet(bytes([99])) == ENOEXEC


@pytest.mark.parametrize("release", RELEASES)
def test_takeoff_with_velocity_duration(release: str) -> None:
    """duration = fabsf(height - pos.z) / velocity with velocity <= 0 meaning 0.5 m/s; relative takeoff
    heights add to z, relative landing heights subtract."""
    hl = HighLevelCommander(release)
    _tick(hl, _state(z=0.2), 0)
    assert hl.takeoff_with_velocity(0.8, True, 0.0, True, 0.0) == 0
    piece = hl.planner.planned_trajectory.pieces[0]
    target = f32(0.8) + f32(0.2)
    assert piece.duration == abs(target - f32(0.2)) / f32(0.5)
    hl.stop()
    _tick(hl, _state(z=1.0), 1)
    assert hl.land_with_velocity(0.25, True, 0.0, True, 0.25) == 0
    piece = hl.planner.planned_trajectory.pieces[0]
    assert piece.duration == abs((f32(1.0) - f32(0.25)) - f32(1.0)) / f32(0.25)
    assert piece.p[2][0] == f32(1.0)


@pytest.mark.parametrize("release", RELEASES)
def test_landing_ends_idle_with_null_setpoints(release: str) -> None:
    hl = HighLevelCommander(release)
    st = _state()
    _tick(hl, st, 0)
    hl.takeoff(0.5, 0.0, True, 1.0, now_us=0)
    hl.land(0.0, 0.0, True, 0.5, now_us=1_000_000)
    ok, sp = _tick(hl, st, 149)  # t = 1.49 s: still landing
    assert ok and sp.mode == Mode(1, 1, 1, 0, 0, 1, 0)
    ok, sp = _tick(hl, st, 150)  # t - t_begin >= 0.5: IDLE in this very tick, null setpoint
    assert ok and hl.state == TRAJECTORY_STATE_IDLE
    assert sp.mode == Mode() and sp.position.z == 0 and sp.thrust == 0


def test_handle_packet_is_the_struct_path() -> None:
    a, b = HighLevelCommander("2026.08"), HighLevelCommander("2026.08")
    assert a.handle_packet(struct.pack("<BBff?f", 7, 0, 1.25, 0.5, False, 2.0), now_us=5000) == 0
    assert b.takeoff(1.25, 0.5, False, 2.0, now_us=5000) == 0
    pa, pb = a.planner.planned_trajectory, b.planner.planned_trajectory
    assert pa.t_begin == pb.t_begin and pa.pieces[0].p == pb.pieces[0].p
    with pytest.raises(ValueError, match="needs 14 payload bytes"):
        a.handle_packet(bytes([7, 0, 0]))


def _position_sp(x: float) -> FullSetpoint:
    return generic.position(x, 0.0, 1.0, 0.0)


def test_priorities_stop_the_planner_and_relax() -> None:
    cmd = Commander("2026.08")
    st = _state(0.0, 0.0, 0.5)
    assert cmd.get_setpoint(st, 0).mode == Mode()  # the queue starts with the null setpoint
    cmd.high_level.takeoff(1.0, 0.0, True, 1.0, now_us=0)
    cmd.set_setpoint(_position_sp(0.1), PRIORITY_CRTP, now_ms=10)
    assert cmd.high_level.state == TRAJECTORY_STATE_IDLE  # priority > HIGHLEVEL stops the planner
    hl_sp = _position_sp(0.9)
    cmd.set_setpoint(hl_sp, PRIORITY_HIGHLEVEL, now_ms=20)  # lower priority: ignored
    got = cmd.get_setpoint(st, 20)
    assert got.position.x == f32(0.1) and got.timestamp == 10
    cmd.notify_setpoint_stop(0, now_ms=30)  # relax: the high-level commander learns the last state
    assert cmd.high_level.pos == (f32(0.0), f32(0.0), f32(0.5))
    cmd.set_setpoint(hl_sp, PRIORITY_HIGHLEVEL, now_ms=40)
    got = cmd.get_setpoint(st, 40)
    assert got.position.x == f32(0.9) and got.timestamp == 40 and cmd.inactivity_ms(140) == 100


@pytest.mark.parametrize(
    ("release", "kind", "legacy_sign"),
    [("2023.11", 1, -1), ("2026.08", 1, -1), ("2026.08", 8, 1)],
)
def test_generic_velocity_world_types(release: str, kind: int, legacy_sign: int) -> None:
    sp = generic.decode(release, struct.pack("<Bffff", kind, 0.5, -0.25, 0.125, 30.0))
    assert sp.mode == Mode(x=2, y=2, z=2, yaw=2)
    assert (sp.velocity.x, sp.velocity.y, sp.velocity.z) == (f32(0.5), f32(-0.25), f32(0.125))
    assert sp.attitude_rate.yaw == f32(30.0 * legacy_sign) and not sp.velocity_body


def test_generic_hover_z_distance_position_stop() -> None:
    hov = generic.decode("2023.11", struct.pack("<Bffff", 5, 0.2, 0.1, 10.0, 0.4))
    assert hov.mode == Mode(x=2, y=2, z=1, yaw=2) and hov.velocity_body
    assert (hov.velocity.x, hov.velocity.y, hov.position.z, hov.attitude_rate.yaw) == (
        f32(0.2), f32(0.1), f32(0.4), f32(-10.0),
    )  # fmt: skip
    zd = generic.decode("2026.08", struct.pack("<Bffff", 9, 5.0, -3.0, 10.0, 0.7))
    assert zd.mode == Mode(z=1, roll=1, pitch=1, yaw=2)
    assert (zd.attitude.roll, zd.attitude.pitch, zd.position.z, zd.attitude_rate.yaw) == (
        f32(5.0), f32(-3.0), f32(0.7), f32(10.0),
    )  # fmt: skip
    pos = generic.decode("2026.08", struct.pack("<Bffff", 7, 1.0, 2.0, 0.5, 45.0))
    assert pos.mode == Mode(1, 1, 1, 0, 0, 1, 0) and pos.attitude.yaw == f32(45.0)
    assert generic.decode("2026.08", bytes([0])).mode == Mode()
    assert generic.decode("2023.11", struct.pack("<Bffff", 8, 1, 1, 1, 1)).mode == Mode()  # unknown type
    with pytest.raises(ValueError, match="expected 16"):
        generic.decode("2026.08", struct.pack("<Bfff", 1, 0.5, 0.5, 0.5))


def test_rpyt_thrust_lock_limits_and_stale_fields() -> None:
    cmd = Commander("2023.11")
    sp = cmd.rpyt(5.0, -4.0, 20.0, 30000)  # priority still DISABLE: thrust locked
    assert sp.thrust == 0 and sp.mode == Mode(x=0, y=0, z=0, roll=1, pitch=1, yaw=2)
    assert (sp.attitude.roll, sp.attitude.pitch, sp.attitude_rate.yaw) == (f32(5.0), f32(-4.0), f32(-20.0))
    cmd.set_setpoint(sp, PRIORITY_CRTP, 0)
    assert cmd.rpyt(0.0, 0.0, 0.0, 0).thrust == 0  # a zero-thrust packet unlocks
    assert cmd.rpyt(0.0, 0.0, 0.0, 999).thrust == 0  # below MIN_THRUST
    assert cmd.rpyt(0.0, 0.0, 0.0, 1000).thrust == f32(1000)
    assert cmd.rpyt(0.0, 0.0, 0.0, 65000).thrust == f32(60000)  # MAX_THRUST
    cmd.hover(0.1, 0.0, 0.0, 0.5)  # the generic decoder zeroes the shared setpoint ...
    sp = cmd.rpyt(0.0, 0.0, 0.0, 20000)
    assert sp.velocity_body and sp.position.z == f32(0.5)  # ... RPYT leaves the fields it does not write


@pytest.mark.parametrize(
    ("sideways", "clockwise"), [(False, False), (False, True), (True, False), (True, True)]
)
def test_spiral_geometry(sideways: bool, clockwise: bool) -> None:
    """2026.08 SPIRAL from rest at (0.2, -0.1, 1.0), yaw 30 deg: a quarter turn from radius 0.5 to 0.3 m,
    rising 0.2 m in 4 s. Geometry, not the C: start and end lie r0 and rf from one centre (to the left of the
    heading for a counter-clockwise forward spiral, on the heading's line for a sideways one), 90 deg apart;
    the yaw turns by the arc angle (counter-clockwise positive); the start velocity is the arc's tangential
    speed r0 phi / T plus the radial rate (rf - r0) / T. Float32 Horner sums at T = 4 s: 1e-4 tolerance."""
    hl = HighLevelCommander("2026.08")
    _tick(hl, _state(0.2, -0.1, 1.0, 30.0), 0)
    phi, r0, rf, dz, T = math.pi / 2, 0.5, 0.3, 0.2, 4.0
    assert hl.spiral(sideways, clockwise, phi, r0, rf, dz, T, now_us=10_000) == 0
    piece = hl.planner.planned_trajectory.pieces[0]
    start = np.array([float(piece.p[d][0]) for d in range(3)])
    end = np.array([sum(float(c) * T**i for i, c in enumerate(piece.p[d])) for d in range(3)])
    yaw0 = float(piece.p[3][0])
    yaw_end = sum(float(c) * T**i for i, c in enumerate(piece.p[3]))
    turn = -phi if clockwise else phi
    assert yaw_end - yaw0 == pytest.approx(turn, abs=1e-4)
    assert end[2] - start[2] == pytest.approx(dz, abs=1e-6)
    # the centre: r0 from the start, perpendicular to the heading (forward) or along it (sideways)
    h = np.array([math.cos(yaw0), math.sin(yaw0)])
    left = np.array([-h[1], h[0]])
    sense = 1 if clockwise else -1
    centre = start[:2] + (sense * r0 * h if sideways else -sense * r0 * left)
    assert np.linalg.norm(start[:2] - centre) == pytest.approx(r0, abs=1e-6)
    assert np.linalg.norm(end[:2] - centre) == pytest.approx(rf, abs=1e-4)
    a0, a1 = start[:2] - centre, end[:2] - centre
    swept = math.atan2(a0[0] * a1[1] - a0[1] * a1[0], a0 @ a1)
    assert swept == pytest.approx(turn, abs=1e-4)
    v0 = np.array([float(piece.p[0][1]), float(piece.p[1][1])])
    tangential = v0 @ np.array([-a0[1], a0[0]]) / r0
    radial = v0 @ a0 / r0
    assert tangential == pytest.approx(r0 * turn / T, abs=1e-6) and radial == pytest.approx(
        (rf - r0) / T, abs=1e-6
    )
