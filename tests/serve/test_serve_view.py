"""cfsim serve --view: the served vehicles reach the live view (harness.view.live) at its 50 Hz, posed as the
plant is, on the simulated clock."""

from __future__ import annotations

import numpy as np
import pytest

rr = pytest.importorskip("rerun")

from harness.serve.server import Server  # noqa: E402
from harness.view.live import LiveView  # noqa: E402


def test_served_vehicles_stream_their_pose_to_the_live_view(tmp_path):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "view"))
    from test_recording import _read

    out = tmp_path / "live.rrd"
    view = LiveView(record=out, rate_hz=50.0)
    server = Server(2, port=0 + 29850, starts=[(0.0, 0.0, 0.5, 0.0), (1.0, 0.0, 0.5, 0.0)], view=view)
    server.step(400)  # not started: no socket is bound, the clock moves by hand
    poses = [(v.plant.x, v.plant.y, v.plant.z) for v in server.vehicles]
    server.close()
    entities = _read(out)
    for name, (x, y, z) in zip(("cf0", "cf1"), poses, strict=True):
        body = entities[f"/world/serve/{name}/body"]
        t = np.array(body["time"])
        assert np.allclose(t, np.arange(20) * 0.02)  # 0 ... 0.38 s, every 20 ms
        last = np.array(body["Transform3D:translation"][-1][0])
        assert abs(last[0] - x) < 0.05 and abs(last[1] - y) < 0.05 and abs(last[2] - z) < 0.05
    first = entities["/world/serve/cf1/body"]["Transform3D:translation"][0][0]
    assert first[0] == pytest.approx(1.0)  # the second vehicle's start


def test_view_needs_one_process():
    from harness import cli

    assert cli.main(["serve", "--view", "--workers", "2", "--count", "2", "--duration", "0.1"]) == 2
