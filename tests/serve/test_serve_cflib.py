"""The served twin flown by the real Crazyflie library (cflib) over its UDP link, in real time.

cflib's calls block on the wall clock, so these tests run the server paced in a thread and keep flights to a
few seconds. Expected values: the firmware's TOC names and types, its limits (docs/FIRMWARE.md §4: the
position PID's velocity output is limited to xVelMax x 1.10), and the setpoints the test itself sends.
"""

from __future__ import annotations

import time

import pytest
from conftest import TEST_PORT

pytest.importorskip("cflib")

import cflib.crtp  # noqa: E402
from cflib.crazyflie import Crazyflie  # noqa: E402
from cflib.crazyflie.log import LogConfig  # noqa: E402
from cflib.crazyflie.swarm import CachedCfFactory, Swarm  # noqa: E402
from cflib.crazyflie.syncCrazyflie import SyncCrazyflie  # noqa: E402
from cflib.crazyflie.syncLogger import SyncLogger  # noqa: E402

cflib.crtp.init_drivers()
URI = f"udp://127.0.0.1:{TEST_PORT}"


def _connect(uri: str = URI) -> SyncCrazyflie:
    return SyncCrazyflie(uri, cf=Crazyflie(rw_cache=None))


def _pose_log(period_ms: int = 10) -> LogConfig:
    lg = LogConfig("pose", period_ms)
    for name in ("stateEstimate.x", "stateEstimate.y", "stateEstimate.z", "stabilizer.roll",
                 "stabilizer.pitch", "stabilizer.yaw"):  # fmt: skip
        lg.add_variable(name, "float")
    return lg


def _hold(cf: Crazyflie, seconds: float, x: float, y: float, z: float, yaw: float = 0.0) -> None:
    """Stream a position setpoint at 20 Hz (the rate cflib's examples use)."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        cf.commander.send_position_setpoint(x, y, z, yaw)
        time.sleep(0.05)


@pytest.mark.parametrize("release", ["2023.11", "2026.08"])
def test_sync_crazyflie_connects_and_downloads_both_tocs(realtime, release):
    server = realtime(release=release)
    with _connect() as scf:
        cf = scf.cf
        assert cf.platform.get_protocol_version() == {"2023.11": 7, "2026.08": 12}[release]
        params = {f"{g}.{n}" for g, names in cf.param.toc.toc.items() for n in names}
        logs = {f"{g}.{n}": e.ctype for g, names in cf.log.toc.toc.items() for n, e in names.items()}
        wanted = {"pid_rate.roll_kp", "posCtlPid.thrustBase", "velCtlPid.vzKFF", "stabilizer.controller"}
        assert wanted <= params
        assert cf.param.toc.get_element_by_complete_name("posCtlPid.thrustBase").ctype == "uint16_t"
        assert cf.param.toc.get_element_by_complete_name("posCtlPid.zKp").is_persistent()
        assert logs["stateEstimate.z"] == "float" and logs["pm.state"] == "int8_t"
        # motor.m1..m4: uint32 in 2023.11, uint16 from 2024.10 on (motors.c)
        assert logs["motor.m1"] == ("uint32_t" if release == "2023.11" else "uint16_t")
        assert cf.param.get_value("posCtlPid.thrustBase") == "36000"
    assert server.endpoints[0].received > 0


def test_cflib_scan_finds_the_served_ports(realtime):
    import socket

    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        probe.bind(("127.0.0.1", 19850))
    except OSError:
        pytest.skip("a server already listens on 19850 (the scan's first port)")
    probe.close()
    realtime(count=2, port=19850)
    found = [uri for uri, _ in cflib.crtp.scan_interfaces() if uri.startswith("udp://")]
    assert "udp://127.0.0.1:19850" in found and "udp://127.0.0.1:19851" in found


def test_log_config_streams_at_100_hz_and_follows_a_position_setpoint(realtime):
    realtime()
    with _connect() as scf:
        cf = scf.cf
        _hold(cf, 2.0, 0.0, 0.0, 0.5)
        stamps, rows = [], []
        with SyncLogger(scf, _pose_log(10)) as logger:
            for ts, data, _ in logger:
                cf.commander.send_position_setpoint(0.0, 0.0, 0.5, 0.0)
                stamps.append(ts)
                rows.append(data)
                if len(rows) >= 100:
                    break
    steps = {b - a for a, b in zip(stamps, stamps[1:], strict=False)}
    assert steps == {10}  # every block at its 10 ms period, on the vehicle's clock
    last = rows[-1]
    # the z PI's integral, wound up while the vehicle sat on the floor, decays slowly (z 0.55 m 2 s after
    # the take-off, 0.52 m at 7 s): the height is near, not at, the setpoint after 3 s
    assert abs(last["stateEstimate.z"] - 0.5) < 0.08
    assert abs(last["stateEstimate.x"]) < 0.02 and abs(last["stabilizer.yaw"]) < 1.0


def _peak_vx(scf: SyncCrazyflie, x_target: float) -> float:
    cf = scf.cf
    lg = LogConfig("vel", 10)
    lg.add_variable("stateEstimate.vx", "float")
    peak = 0.0
    with SyncLogger(scf, lg) as logger:
        end = time.monotonic() + 1.5
        for _, data, _ in logger:
            cf.commander.send_position_setpoint(x_target, 0.0, 0.5, 0.0)
            peak = max(peak, data["stateEstimate.vx"])
            if time.monotonic() > end:
                break
    return peak


def test_a_param_set_is_read_back_and_changes_the_flight(realtime):
    realtime()
    with _connect() as scf:
        cf = scf.cf
        _hold(cf, 2.0, 0.0, 0.0, 0.5)
        fast = _peak_vx(scf, 1.0)  # default xVelMax 1 m/s: the PID asks up to 1.1 m/s
        _hold(cf, 2.0, 0.0, 0.0, 0.5)
        cf.param.set_value("posCtlPid.xVelMax", 0.2)
        time.sleep(0.3)
        assert float(cf.param.get_value("posCtlPid.xVelMax")) == pytest.approx(0.2, rel=1e-6)
        slow = _peak_vx(scf, 1.0)
    assert fast > 0.5
    assert slow < 0.2 * 1.10 + 0.05  # xVelMax x 1.10 (position_controller_pid.c), a little overshoot


def test_a_swarm_of_three_takes_off_together(realtime):
    realtime(count=3)
    uris = [f"udp://127.0.0.1:{TEST_PORT + i}" for i in range(3)]
    heights: dict[str, float] = {}

    def fly(scf: SyncCrazyflie, y: float) -> None:
        _hold(scf.cf, 3.0, 0.0, y, 0.4)
        lg = LogConfig("z", 10)
        lg.add_variable("stateEstimate.z", "float")
        lg.add_variable("stateEstimate.y", "float")
        with SyncLogger(scf, lg) as logger:
            for _, data, _ in logger:
                heights[scf.cf.link_uri] = (data["stateEstimate.z"], data["stateEstimate.y"])
                break

    with Swarm(uris, factory=CachedCfFactory(rw_cache=None)) as swarm:
        swarm.parallel_safe(fly, args_dict={uri: [0.5 * i] for i, uri in enumerate(uris)})
    assert set(heights) == set(uris)
    for i, uri in enumerate(uris):
        z, y = heights[uri]
        assert abs(z - 0.4) < 0.08
        assert abs(y - 0.5 * i) < 0.02  # each vehicle started 0.5 m along y from the previous one
