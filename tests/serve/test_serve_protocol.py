"""The CRTP services byte by byte, with the server's clock stepped by the test (no sleeping).

Expected bytes and codes are the firmware's (crtp_link.md, crtp_platform.md, crtp_parameters.md, crtp_log.md,
crtp_mem.md, crtp_error_numbers.md, and the PARAM_ADD / LOG_ADD lines of the release's sources), written out
here, not taken from harness.serve.
"""

from __future__ import annotations

import errno
import math
import struct

import pytest
from conftest import TEST_PORT, RawClient

from harness.serve import Server

LINK, PLATFORM, PARAM, LOG, MEM, GENERIC, SUPERVISOR = 15, 13, 2, 5, 4, 7, 9


def test_null_packet_is_answered_for_the_scan(stepped):
    server, client = stepped
    client.send_raw(b"\xff")
    server.step(1)
    assert client.packets() == [(15, 3, b"")]


def test_link_source_and_echo(stepped):
    server, client = stepped
    [(port, ch, data)] = client.ask(LINK, 1, b"\0")
    assert (port, ch) == (LINK, 1) and data == b"Bitcraze Crazyflie" + bytes(12)
    ping = struct.pack("<Bd", 0, 12345.678)
    assert client.ask(LINK, 0, ping) == [(LINK, 0, ping)]
    assert client.ask(LINK, 2, b"sink") == []


@pytest.mark.parametrize("release, version", [("2023.11", 7), ("2026.08", 12)])
def test_protocol_version_device_type_and_release(release, version):
    server = Server(1, port=TEST_PORT, release=release).start()
    client = RawClient(server)
    try:
        assert client.ask(PLATFORM, 1, b"\x00") == [(PLATFORM, 1, struct.pack("<Bi", 0, version))]
        assert client.ask(PLATFORM, 1, b"\x02") == [(PLATFORM, 1, b"\x02Crazyflie 2.1")]
        assert client.ask(PLATFORM, 1, b"\x01") == [(PLATFORM, 1, b"\x01" + release.encode())]
        console = "".join(server.endpoints[0].console.lines)
        assert release in console and "best" in console  # the greeting names the release and the preset
    finally:
        client.close()
        server.close()


def _param_toc(client) -> dict[str, tuple[int, int]]:
    [(_, _, info)] = client.ask(PARAM, 0, b"\x03")
    count, _crc = struct.unpack("<HI", info[1:7])
    toc = {}
    for ident in range(count):
        [(_, _, item)] = client.ask(PARAM, 0, struct.pack("<BH", 2, ident))
        assert struct.unpack("<H", item[1:3])[0] == ident
        group, name = item[4:].split(b"\0")[:2]
        toc[f"{group.decode()}.{name.decode()}"] = (ident, item[3])
    assert client.ask(PARAM, 0, struct.pack("<BH", 2, count)) == [(PARAM, 0, b"\x02")]  # out of range
    return toc


def test_param_toc_has_the_firmware_names_and_types(stepped):
    _, client = stepped
    toc = _param_toc(client)
    # PARAM_FLOAT | PARAM_PERSISTENT = 0x06 | 0x10 (attitude_pid_controller.c, position_controller_pid.c)
    for name in ("pid_rate.roll_kp", "pid_attitude.yaw_kd", "posCtlPid.zKi", "velCtlPid.vzKFF",
                 "posCtlPid.rLimit", "posCtlPid.xVelMax"):  # fmt: skip
        assert toc[name][1] == 0x16, name
    # PARAM_UINT16 | PARAM_PERSISTENT
    assert toc["posCtlPid.thrustBase"][1] == 0x19 and toc["posCtlPid.thrustMin"][1] == 0x19
    # PARAM_ADD_CORE(PARAM_UINT8, ...): 0x08 | 0x20
    for name in ("stabilizer.estimator", "stabilizer.controller", "kalman.resetEstimation",
                 "commander.enHighLevel"):  # fmt: skip
        assert toc[name][1] == 0x28, name


def test_param_read_write_and_refusals(stepped):
    server, client = stepped
    toc = _param_toc(client)
    ident = toc["posCtlPid.thrustBase"][0]
    idb = struct.pack("<H", ident)
    # platform_defaults_cf2.h: thrustBase 36000
    assert client.ask(PARAM, 1, idb) == [(PARAM, 1, idb + b"\0" + struct.pack("<H", 36000))]
    new = idb + struct.pack("<H", 38000)
    assert client.ask(PARAM, 2, new) == [(PARAM, 2, new)]
    assert server.vehicles[0].controller.params["posCtlPid.thrustBase"] == 38000
    kp = struct.pack("<H", toc["pid_rate.roll_kp"][0])
    client.ask(PARAM, 2, kp + struct.pack("<f", 0.1))
    [(_, _, read)] = client.ask(PARAM, 1, kp)
    assert struct.unpack("<f", read[3:])[0] == pytest.approx(0.1, rel=1e-7)  # the float32 the firmware holds
    # an id past the TOC: ENOENT in the third byte
    bad = struct.pack("<H", len(toc) + 5)
    assert client.ask(PARAM, 1, bad) == [(PARAM, 1, bad + bytes((errno.ENOENT,)))]
    # set by name: unknown name ENOENT, wrong type EINVAL, right type 0 (and the value is set)
    assert client.ask(PARAM, 3, b"\x00nope\x00nothing\x00\x08\x01") == [
        (PARAM, 3, b"\x00nope\x00nothing\x00" + bytes((errno.ENOENT,)))
    ]
    assert client.ask(PARAM, 3, b"\x00posCtlPid\x00zKp\x00\x08\x01")[0][2][-1] == errno.EINVAL
    assert client.ask(PARAM, 3, b"\x00posCtlPid\x00zKp\x00\x06" + struct.pack("<f", 2.5))[0][2][-1] == 0
    assert server.vehicles[0].controller.params["posCtlPid.zKp"] == 2.5
    # deck.bcLighthouse4 is PARAM_UINT8 | PARAM_RONLY | core (0x68): 0 (no deck), EACCES by name, no answer
    # to a write
    ident, type_byte = toc["deck.bcLighthouse4"]
    assert type_byte == 0x68
    deck = struct.pack("<H", ident)
    assert client.ask(PARAM, 1, deck) == [(PARAM, 1, deck + b"\0\0")]
    assert client.ask(PARAM, 3, b"\x00deck\x00bcLighthouse4\x00\x08\x01")[0][2][-1] == errno.EACCES
    assert client.ask(PARAM, 2, deck + b"\x01") == []
    # the deck flags the Crazyflie client reads on connecting (its FlightTab, LEDRingTab, ColorLEDTab,
    # lighthouse tab): a missing one raises in its callback and stalls cflib's parameter reads
    for name in (
        "bcZRanger",
        "bcZRanger2",
        "bcFlow",
        "bcFlow2",
        "bcLedRing",
        "bcColorLedBot",
        "bcColorLedTop",
    ):
        assert toc[f"deck.{name}"][1] == 0x68


def test_param_extended_type_and_default(stepped):
    _, client = stepped
    toc = _param_toc(client)
    persistent = struct.pack("<H", toc["posCtlPid.zKp"][0])
    plain = struct.pack("<H", toc["stabilizer.estimator"][0])
    # GET_EXTENDED_TYPE_V2: [7, id, 0, PERSISTENT 1], or [7, id, ENOENT] for a parameter without one
    assert client.ask(PARAM, 3, b"\x07" + persistent) == [(PARAM, 3, b"\x07" + persistent + b"\x00\x01")]
    assert client.ask(PARAM, 3, b"\x07" + plain) == [(PARAM, 3, b"\x07" + plain + bytes((errno.ENOENT,)))]
    # GET_DEFAULT_VALUE_V2 of posCtlPid.zKp: 2.0 (platform_defaults_cf2.h)
    assert client.ask(PARAM, 3, b"\x08" + persistent) == [
        (PARAM, 3, b"\x08" + persistent + b"\x00" + struct.pack("<f", 2.0))
    ]


def test_log_toc_info_carries_the_firmware_limits(stepped):
    _, client = stepped
    [(_, _, info)] = client.ask(LOG, 0, b"\x03")
    count, _crc, max_blocks, max_ops = struct.unpack("<HIBB", info[1:])
    assert (max_blocks, max_ops) == (16, 128)  # LOG_MAX_BLOCKS, LOG_MAX_OPS (log.c)
    names = {}
    for ident in range(count):
        [(_, _, item)] = client.ask(LOG, 0, struct.pack("<BH", 2, ident))
        group, name = item[4:].split(b"\0")[:2]
        names[f"{group.decode()}.{name.decode()}"] = (ident, item[3])
    # LOG_FLOAT 7, LOG_UINT16 2 (motors.c from 2024.10 on), LOG_INT8 4 (pm.state), LOG_UINT16 supervisor.info
    for name in ("stateEstimate.x", "stateEstimate.yaw", "stabilizer.roll", "ctrltarget.z", "gyro.x", "acc.z",
                 "pm.vbat", "controller.cmd_thrust"):  # fmt: skip
        assert names[name][1] == 7, name
    assert names["motor.m1"][1] == 2 and names["pm.state"][1] == 4 and names["supervisor.info"][1] == 2


def _log_ids(client) -> dict[str, int]:
    [(_, _, info)] = client.ask(LOG, 0, b"\x03")
    out = {}
    for ident in range(struct.unpack("<H", info[1:3])[0]):
        [(_, _, item)] = client.ask(LOG, 0, struct.pack("<BH", 2, ident))
        group, name = item[4:].split(b"\0")[:2]
        out[f"{group.decode()}.{name.decode()}"] = ident
    return out


def _control(client, *data: int | bytes) -> int:
    payload = b"".join(d if isinstance(d, bytes) else bytes((d,)) for d in data)
    [(port, ch, answer)] = client.ask(LOG, 1, payload)
    assert (port, ch) == (LOG, 1) and answer[0] == payload[0] and len(answer) == 3
    return answer[2]


def test_log_block_errors_are_the_firmware_codes(stepped):
    _, client = stepped
    ids = _log_ids(client)
    z = struct.pack("<BH", 7, ids["stateEstimate.z"])
    assert _control(client, 6, 1, z) == 0
    assert _control(client, 6, 1, z) == errno.EEXIST
    assert _control(client, 8, 9, struct.pack("<H", 10)) == errno.ENOENT  # start a block that does not exist
    assert _control(client, 7, 1, struct.pack("<BH", 7, 999)) == errno.ENOENT  # no such variable
    assert _control(client, 7, 1, z * 5) == 0  # 6 floats: 24 bytes of the 26 (LOG_MAX_LEN) ...
    assert _control(client, 7, 1, z) == errno.E2BIG  # ... so a 7th is refused
    for block in range(2, 17):  # 16 blocks in all
        assert _control(client, 6, block) == 0
    assert _control(client, 6, 17) == errno.ENOMEM
    assert _control(client, 42, 1) == errno.ENOEXEC
    assert _control(client, 2, 17) == errno.ENOENT  # delete a block that does not exist
    assert _control(client, 5) == 0  # reset: every block gone
    assert _control(client, 2, 1) == errno.ENOENT


def test_log_ops_are_limited_to_128(stepped):
    _, client = stepped
    u8 = struct.pack("<BH", 1, _log_ids(client)["pm.state"])
    for block in range(14):  # 14 blocks x 9 one-byte variables (9 fill a packet) = 126 ops
        assert _control(client, 6, block, u8 * 9) == 0
    assert _control(client, 6, 14, u8 * 2) == 0  # 128
    assert _control(client, 7, 14, u8) == errno.ENOMEM


def test_log_data_layout_period_and_values(stepped):
    server, client = stepped
    ids = _log_ids(client)
    server.vehicles[0].fly_to(0.0, 0.0, 0.5, 0.0)
    server.step(1500)
    wanted = ((7, "stateEstimate.z"), (2, "motor.m1"), (8, "stateEstimate.z"), (1, "pm.vbat"))
    fields = b"".join(struct.pack("<BH", t, ids[n]) for t, n in wanted)
    assert _control(client, 6, 3, fields) == 0
    assert _control(client, 3, 3, 1) == 0  # START, period 1 x 10 ms
    start_ms = server.now_ms - 1
    server.step(100)
    data = [p for p in client.packets() if p[:2] == (LOG, 2)]
    assert len(data) == 10  # 100 ms at a 10 ms period
    stamps = [d[1] | d[2] << 8 | d[3] << 16 for _, _, d in data]
    assert stamps == [start_ms + 10 * (k + 1) for k in range(10)]
    last = data[-1][2]
    assert last[0] == 3 and len(last) == 4 + 4 + 2 + 2 + 1
    z, m1, z16, vbat8 = struct.unpack("<fHeB", last[4:])
    vehicle = server.vehicles[0]
    assert z == struct.unpack("<f", struct.pack("<f", vehicle.controller.z))[0]
    assert m1 == vehicle.controller.m1 and 0 < m1 < 65536
    assert z16 == pytest.approx(z, abs=2**-11)  # IEEE half: 11 significant bits
    vbat = struct.unpack("<f", struct.pack("<f", vehicle.plant.vbat))[0]
    assert 3.5 < vbat < 4.0 and vbat8 == math.trunc(vbat)  # a float fetched as an integer truncates (C)
    assert _control(client, 4, 3) == 0  # STOP
    server.step(50)
    assert not [p for p in client.packets() if p[:2] == (LOG, 2)]


def test_no_memories(stepped):
    _, client = stepped
    assert client.ask(MEM, 0, b"\x01") == [(MEM, 0, b"\x01\x00")]


def test_supervisor_bitfield_answers(stepped):
    _, client = stepped
    [(port, ch, data)] = client.ask(SUPERVISOR, 0, b"\x0c")
    assert (port, ch, data[0], len(data)) == (SUPERVISOR, 0, 0x8C, 3)


def _fly(server, client, payload: bytes, ms: int, port: int = GENERIC) -> None:
    for _ in range(ms // 20):  # a 50 Hz stream, as a script sends it
        client.send(port, 0, payload)
        server.step(20)


@pytest.mark.parametrize(
    "release, payload",
    [
        # 2026.08 velocity world (type 8): yaw rate as sent
        ("2026.08", struct.pack("<Bffff", 8, 0.3, 0.0, 0.0, 30.0)),
        # 2023.11's type 1 negates the yaw rate, and cflib sends -yawrate to a protocol-7 firmware
        ("2023.11", struct.pack("<Bffff", 1, 0.3, 0.0, 0.0, -30.0)),
    ],
)
def test_velocity_world_setpoints_of_both_releases_fly_the_same(release, payload):
    server = Server(1, port=TEST_PORT, release=release).start()
    client = RawClient(server)
    try:
        _fly(server, client, struct.pack("<Bffff", 7, 0.0, 0.0, 0.5, 0.0), 3000)  # hover first
        _fly(server, client, payload, 2000)
        plant = server.vehicles[0].plant
        x0, yaw0 = plant.x, plant.yaw
        _fly(server, client, payload, 1000)
        assert plant.x - x0 == pytest.approx(0.3, abs=0.06)  # 0.3 m/s along the world's x, whatever the yaw
        assert math.degrees(plant.yaw - yaw0) == pytest.approx(30.0, abs=3.0)  # +30 deg/s, counter-clockwise
    finally:
        client.close()
        server.close()


def test_hover_setpoint_holds_its_height_and_flies_in_the_body_frame():
    server = Server(1, port=TEST_PORT, release="2026.08").start()
    client = RawClient(server)
    try:
        _fly(server, client, struct.pack("<Bffff", 7, 0.0, 0.0, 0.5, 90.0), 4000)  # hover facing +y
        plant = server.vehicles[0].plant
        y0 = plant.y
        _fly(server, client, struct.pack("<Bffff", 10, 0.2, 0.0, 0.0, 0.7), 3000)  # forward 0.2 m/s, z 0.7 m
        assert plant.y - y0 > 0.3 and abs(plant.x) < 0.1  # forward is the world's +y at yaw 90 deg
        assert plant.z == pytest.approx(0.7, abs=0.05)
    finally:
        client.close()
        server.close()


def test_scripts_select_the_controller_through_the_param_service(stepped):
    server, client = stepped
    toc = _param_toc(client)
    idb = struct.pack("<H", toc["stabilizer.controller"][0])
    # stabilizerInit ran controllerInit(AutoSelect): the parameter reads 1, the PID
    assert client.ask(PARAM, 1, idb) == [(PARAM, 1, idb + b"\0" + b"\x01")]
    client.ask(PARAM, 2, idb + b"\x02")  # Mellinger (controller.h)
    twin = server.vehicles[0].controller
    assert twin.controller == 2
    twin.tick()
    assert twin._active == 2  # controllerInit ran at the start of the tick
    client.ask(PARAM, 2, idb + b"\x03")  # INDI: not in the twin, refused with the reason on the console
    console = "\n".join(server.endpoints[0].console.lines)
    assert "INDI" in console and "refused" in console
    assert twin.controller == 2
