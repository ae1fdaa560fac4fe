"""The high-level commander's packet path against the client that sends the packets: cflib's
HighLevelCommander (if installed) packs takeoff, land, go_to (GO_TO or GO_TO_2 by protocol version), spiral,
stop and the group mask; HighLevelCommander.handle_packet must plan exactly what the direct calls plan."""

from __future__ import annotations

import math

import pytest
from crazyflie_twin.crtp_commander_high_level import HighLevelCommander

hlc = pytest.importorskip("cflib.crazyflie.high_level_commander")


class _Platform:
    def __init__(self, version: int) -> None:
        self.version = version

    def get_protocol_version(self) -> int:
        return self.version


class _FakeCf:
    """What cflib's HighLevelCommander needs of a Crazyflie: the protocol version and send_packet."""

    def __init__(self, version: int) -> None:
        self.platform = _Platform(version)
        self.sent: list[bytes] = []

    def send_packet(self, pk) -> None:
        assert pk.port == 8  # CRTP_PORT_SETPOINT_HL
        self.sent.append(bytes(pk.data))


def _planned(hl: HighLevelCommander):
    traj = hl.planner.planned_trajectory
    return hl.planner.state, traj.t_begin, [(p.duration, [list(r) for r in p.p]) for p in traj.pieces]


@pytest.mark.parametrize(("release", "version"), [("2023.11", 7), ("2026.08", 9)])
def test_cflib_packets_plan_what_the_direct_calls_plan(release: str, version: int) -> None:
    cf = _FakeCf(version)
    client = hlc.HighLevelCommander(cf)
    go_to2 = version >= 8  # cflib sends GO_TO_2 from protocol 8 on

    def go_to(hl, relative, x, y, z, yaw, duration):
        if go_to2:
            return hl.go_to2(relative, False, x, y, z, yaw, duration)
        return hl.go_to(relative, x, y, z, yaw, duration)

    yaw45 = math.radians(45)
    steps = [
        (lambda: client.takeoff(0.8, 2.0), lambda hl: hl.takeoff(0.8, 0.0, True, 2.0)),
        (
            lambda: client.go_to(0.5, -0.5, 1.0, yaw45, 3.0),
            lambda hl: go_to(hl, False, 0.5, -0.5, 1.0, yaw45, 3.0),
        ),
        (
            lambda: client.go_to(0.1, 0, 0, 0, 1.0, relative=True),
            lambda hl: go_to(hl, True, 0.1, 0, 0, 0, 1.0),
        ),
        (lambda: client.land(0.0, 2.5, yaw=0.3), lambda hl: hl.land(0.0, 0.3, False, 2.5)),
        (lambda: client.stop(), lambda hl: hl.stop()),
        (lambda: client.set_group_mask(0b101), lambda hl: hl.set_group_mask(0b101)),
        (
            lambda: client.takeoff(0.5, 1.0, group_mask=0b010),
            lambda hl: hl.takeoff(0.5, 0.0, True, 1.0, 0b010),
        ),
        (
            lambda: client.takeoff(0.5, 1.0, group_mask=0b100),
            lambda hl: hl.takeoff(0.5, 0.0, True, 1.0, 0b100),
        ),
    ]
    if go_to2:
        steps.append(
            (lambda: client.spiral(math.pi / 2, 0.5, 0.4, 0.1, 4.0, clockwise=True),
             lambda hl: hl.spiral(False, True, math.pi / 2, 0.5, 0.4, 0.1, 4.0)),
        )  # fmt: skip
    by_packet, direct = HighLevelCommander(release), HighLevelCommander(release)
    for k, (send, call) in enumerate(steps):
        now_us = (k + 1) * 500_000
        send()
        code_packet = by_packet.handle_packet(cf.sent[-1], now_us=now_us)
        direct.now_us = now_us
        assert code_packet == call(direct), f"step {k}"
        assert _planned(by_packet) == _planned(direct), f"step {k}"
    # the takeoff in group 0b010 was ignored (IDLE after the stop), the one in group 0b100 planned
    assert by_packet.group_mask == 0b101 and by_packet.state == 1
