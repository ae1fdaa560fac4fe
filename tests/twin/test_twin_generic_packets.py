"""The generic-commander decoders against the client that sends the packets: cflib's Commander (if
installed) negates the yaw rate for the legacy types (protocol <= 8) and sends the 2026.08 types unnegated,
so through the firmware's decoders a script's +30 deg/s must arrive as attitudeRate.yaw = +30 in every case;
the RPYT packet carries -pitch and a yaw rate the firmware inverts."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from crazyflie_twin import crtp_commander_generic as generic
from crazyflie_twin.commander import PRIORITY_CRTP, Commander
from crazyflie_twin.commander_types import Mode

cmdr = pytest.importorskip("cflib.crazyflie.commander")
pytestmark = pytest.mark.filterwarnings("ignore:Using legacy")  # cflib's notice for protocol <= 8
f32 = np.float32


class _Cf:
    def __init__(self, version: int) -> None:
        self.version = version
        self.sent = []
        self.platform = self

    def get_protocol_version(self) -> int:
        return self.version

    def send_packet(self, pk) -> None:
        self.sent.append((pk.port, pk.channel, bytes(pk.data)))


CASES = [("2023.11", 6), ("2026.08", 8), ("2026.08", 10)]  # legacy types up to protocol 8, new ones after


@pytest.mark.parametrize(("release", "version"), CASES)
def test_cflib_setpoints_decode_with_their_meaning(release: str, version: int) -> None:
    cf = _Cf(version)
    client = cmdr.Commander(cf)
    client.send_velocity_world_setpoint(0.5, -0.25, 0.1, 30.0)
    client.send_hover_setpoint(0.2, 0.1, 30.0, 0.4)
    client.send_zdistance_setpoint(5.0, -3.0, 30.0, 0.7)
    client.send_position_setpoint(1.0, 2.0, 0.5, 45.0)
    client.send_stop_setpoint()
    assert {(port, channel) for port, channel, _ in cf.sent} == {(7, 0)}  # generic port, setpoint channel
    vel, hov, zd, pos, stop = (generic.decode(release, data) for _, _, data in cf.sent)
    assert vel.mode == Mode(x=2, y=2, z=2, yaw=2) and not vel.velocity_body
    assert (vel.velocity.x, vel.velocity.y, vel.velocity.z) == (f32(0.5), f32(-0.25), f32(0.1))
    assert hov.mode == Mode(x=2, y=2, z=1, yaw=2) and hov.velocity_body and hov.position.z == f32(0.4)
    assert zd.mode == Mode(z=1, roll=1, pitch=1, yaw=2) and (zd.attitude.roll, zd.attitude.pitch) == (
        5.0,
        -3.0,
    )
    for sp in (vel, hov, zd):
        assert sp.attitude_rate.yaw == f32(30.0)
    assert pos.mode == Mode(1, 1, 1, 0, 0, 1, 0) and pos.attitude.yaw == f32(45.0)
    assert stop.mode == Mode()


def test_cflib_rpyt_and_notify_stop() -> None:
    cf = _Cf(6)
    client = cmdr.Commander(cf)
    client.send_setpoint(4.0, 2.0, 30.0, 0)
    client.send_setpoint(4.0, 2.0, 30.0, 20000)
    client.send_notify_setpoint_stop(100)
    cmd = Commander("2023.11")
    (p0, c0, d0), (p1, c1, d1), (p2, c2, d2) = cf.sent
    assert (p0, c0, p1, c1, p2, c2) == (3, 0, 3, 0, 7, 1)  # RPYT on port 3; meta command on 7/1
    cmd.set_setpoint(cmd.rpyt(*struct.unpack("<fffH", d0)), PRIORITY_CRTP, 0)  # as crtp_commander.c does
    sp = cmd.rpyt(*struct.unpack("<fffH", d1))
    assert sp.attitude.roll == f32(4.0) and sp.attitude.pitch == f32(-2.0)  # cflib sends -pitch
    assert sp.attitude_rate.yaw == f32(-30.0) and sp.thrust == f32(20000)  # the legacy inversion
    assert d2[0] == 0 and struct.unpack("<I", d2[1:])[0] == 100  # notify-setpoint-stop, remain-valid ms
