"""The live view a server calls each tick (harness.view.live.LiveView): the vehicles' poses on one time line,
thinned to the view's rate, to a recording on disk or to a web viewer on loopback."""

from __future__ import annotations

import math
import socket
import urllib.request

import numpy as np
import pytest
from test_recording import _read

rr = pytest.importorskip("rerun")

from harness.view.live import LiveView  # noqa: E402


def _state(t: float, phase: float) -> dict[str, float]:
    """A vehicle on a 1 m circle at 1 rad/s, pitched 0.2 rad nose down, with its setpoint and motors."""
    return {
        "x": math.cos(t + phase), "y": math.sin(t + phase), "z": 0.5, "roll": 0.0, "pitch": 0.2, "yaw": 0.0,
        "m1": 40000.0, "m2": 41000.0, "m3": 42000.0, "m4": 43000.0, "vbat": 3.9,
        "x_sp": 0.0, "y_sp": 0.0, "z_sp": 0.5, "yaw_sp": 0.0,
    }  # fmt: skip


def test_two_served_vehicles_are_recorded_at_the_view_rate_on_one_time_line(tmp_path):
    out = tmp_path / "live.rrd"
    with LiveView(record=out, rate_hz=50.0) as view:
        for tick in range(2001):  # a 1 kHz server for 2 s
            t = tick / 1000.0
            view.log_vehicle("cf1", t, _state(t, 0.0))
            view.log_vehicle("cf2", t, _state(t, math.pi))
    entities = _read(out)
    for name, phase in (("cf1", 0.0), ("cf2", math.pi)):
        body = entities[f"/world/serve/{name}/body"]
        t = np.array(body["time"])
        assert np.allclose(t, np.arange(101) * 0.02)  # every 20 ms of simulated time, 0 ... 2 s
        xyz = np.array([row[0] for row in body["Transform3D:translation"]])
        assert np.allclose(xyz[:, 0], np.cos(t + phase), atol=1e-6)
        assert np.allclose(xyz[:, 1], np.sin(t + phase), atol=1e-6)
        # pitch 0.2 rad about body y: the quaternion (0, sin 0.1, 0, cos 0.1)
        assert np.allclose(body["Transform3D:quaternion"][0], [[0.0, math.sin(0.1), 0.0, math.cos(0.1)]])
        for entity in ("body/rotors", "trail", "setpoint"):
            assert f"/world/serve/{name}/{entity}" in entities
        for series in ("position/z", "attitude/pitch", "pwm/m4", "vbat", "position/x"):
            assert len(entities[f"/plots/{series}/{name}"]["time"]) == 101
    pitch = entities["/plots/attitude/pitch/cf1"]["Scalars:scalars"]
    assert pitch[0] == [pytest.approx(math.degrees(0.2))]
    assert {t for e in entities.values() for t in e["timelines"]} == {"time"}


def test_a_state_without_the_pose_is_refused_by_name(tmp_path):
    with LiveView(record=tmp_path / "x.rrd") as view, pytest.raises(ValueError, match="no roll, pitch, yaw"):
        view.log_vehicle("cf1", 0.0, {"x": 0.0, "y": 0.0, "z": 0.0})
    with pytest.raises(ValueError, match="needs somewhere to go"):
        LiveView()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_the_web_view_serves_its_viewer_on_loopback_only():
    web, grpc = _free_port(), _free_port()
    view = LiveView(web=True, web_port=web, grpc_port=grpc)
    try:
        assert view.url.startswith(f"http://127.0.0.1:{web}/?url=") and str(grpc) in view.url
        view.log_vehicle("cf1", 0.0, _state(0.0, 0.0))
        with urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=10) as page:
            assert page.status == 200 and b"<html" in page.read().lower()
    finally:
        view.close()
