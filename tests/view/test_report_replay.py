"""The HTML report's 3-D replay: inside report.html, self-contained (no external script, style or image, no
network), made without rerun, with the flight's own poses, and it plays and scrubs in headless Chromium."""

from __future__ import annotations

import builtins
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from harness import cli
from harness.cosim.recorder import read_result
from harness.resources import data_file

DURATION_S = 5.0
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    """A short validation's output, written while rerun cannot be imported: the report needs none of it."""
    out = tmp_path_factory.mktemp("replay") / "validation"
    real_import = builtins.__import__

    def no_rerun(name, *args, **kwargs):
        if name == "rerun" or name.startswith("rerun."):
            raise ImportError("No module named 'rerun'")
        return real_import(name, *args, **kwargs)

    saved = sys.modules.pop("rerun", None)
    builtins.__import__ = no_rerun
    try:
        argv = ["validate", "--duration", str(DURATION_S), "--path", "direct", "--config", "best", "--quiet"]
        assert cli.main([*argv, "--out", str(out)]) == 0
    finally:
        builtins.__import__ = real_import
        if saved is not None:
            sys.modules["rerun"] = saved
    return out


def _data(page: str) -> dict:
    match = re.search(r'<script type="application/json" id="replay-data">(.*?)</script>', page, re.S)
    assert match, "no replay data in the page"
    return json.loads(match.group(1))


def test_the_replay_is_in_the_page_with_no_external_resource(report):
    page = (report / "report.html").read_text()
    assert '<canvas id="replay-canvas"' in page
    assert 'id="replay-play"' in page and 'id="replay-time" type="range"' in page  # play and scrub
    assert not re.search(r"<script[^>]*\bsrc=", page), "a script loaded from elsewhere"
    assert not re.search(r"<link\b", page) and "@import" not in page
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", page), "a resource from the network"
    assert not re.search(r"\b(fetch|XMLHttpRequest|WebSocket|importScripts)\b", page)
    assert "open report.html for the replay" in (report / "report.md").read_text()


def test_the_replay_frames_are_the_flight_and_the_log(report):
    data = _data((report / "report.html").read_text())
    assert data["dt"] == 0.01 and data["n"] == round(DURATION_S / 0.01) + 1  # a 5 s flight: every sample
    tracks = {t["name"]: t for t in data["tracks"]}
    assert set(tracks) == {"flight log", "sim: best"}
    sim = read_result(report / "trajectory_best.csv")
    assert np.allclose(tracks["sim: best"]["z"], sim["z"], atol=6e-5)  # 4 decimals: 0.1 mm
    log = np.genfromtxt(data_file("flight230_validation.csv"), delimiter=",", names=True)[: data["n"]]
    assert np.allclose(tracks["flight log"]["x"], log["x_m"], atol=6e-5)
    # the body's forward axis tilts down by the pitch (right-handed, + nose down) and turns by the yaw
    ex = np.array(tracks["flight log"]["ex"])
    pitch, yaw = np.radians(log["pitch_deg"]), np.radians(log["yaw_deg"])
    assert np.allclose(ex[:, 2], -np.sin(pitch), atol=2e-4)
    assert np.allclose(np.arctan2(ex[:, 1], ex[:, 0]), yaw, atol=2e-3)
    # the setpoint is held, never interpolated
    assert data["setpoint"]["z"] == pytest.approx(list(log["z_sp_m"]))


PROBE = """<script>
window.onerror = function (m) { document.title = "ERROR " + m; };
window.addEventListener("load", function () {
  var cv = document.getElementById("replay-canvas"), clock = document.getElementById("replay-clock");
  var px = cv.getContext("2d").getImageData(0, 0, cv.width, cv.height).data, inked = 0;
  for (var i = 3; i < px.length; i += 4) if (px[i] > 0) inked++;
  var slider = document.getElementById("replay-time");
  slider.value = 250; slider.dispatchEvent(new Event("input"));
  var scrubbed = clock.textContent;
  slider.value = 0; slider.dispatchEvent(new Event("input"));
  document.getElementById("replay-play").click();
  setTimeout(function () {
    var out = document.createElement("pre"); out.id = "probe";
    out.textContent = "inked=" + inked + " scrubbed=" + scrubbed + " | played=" + clock.textContent;
    document.body.appendChild(out);
  }, 1500);
});
</script>"""


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (CI: apt-get install -y chromium)")
def test_the_replay_draws_scrubs_and_plays_in_headless_chromium(report, tmp_path):
    page = (report / "report.html").read_text()
    probe = tmp_path / "probe.html"
    probe.write_text(page.replace("</body>", PROBE + "</body>"))
    cmd = [
        CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=5000", "--dump-dom", probe.as_uri(),
    ]  # fmt: skip
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120).stdout
    assert "<title>ERROR" not in dom
    found = re.search(r"inked=(\d+) scrubbed=t = ([\d.]+) s of ([\d.]+) s \| played=t = ([\d.]+) s", dom)
    assert found, dom[-800:]
    inked, scrubbed, span, played = int(found[1]), float(found[2]), float(found[3]), float(found[4])
    assert inked > 2000  # the grid, the trails and two vehicles drawn
    assert scrubbed == 2.5 and span == DURATION_S  # frame 250 of a frame every 10 ms
    assert 0.0 < played <= DURATION_S  # playing moved the time on from 0


def test_replay_frames_hold_the_setpoint_and_turn_the_yaw_the_short_way(monkeypatch):
    """A log sampled every 0.3 s on a 0.1 s frame grid: the setpoint between two samples is the one last
    set, not a blend; yaw from +170 to -170 deg passes through 180, not through 0."""
    from harness.cosim.csvtable import Table
    from harness.cosim.recorder import FlightResult
    from harness.validation import replay

    t = np.array([0.0, 0.3, 0.6, 0.9])
    zeros = np.zeros(4)
    log = Table(Path("log.csv"), {
        "t_s": t, "x_m": zeros, "y_m": zeros, "z_m": zeros + 0.5, "roll_deg": zeros, "pitch_deg": zeros,
        "yaw_deg": np.array([170.0, -170.0, -170.0, -170.0]),
        "x_sp_m": np.array([0.0, 0.0, 1.0, 1.0]), "y_sp_m": zeros, "z_sp_m": zeros + 0.5,
    })  # fmt: skip
    columns = ["t_s", "x", "y", "z", "roll", "pitch", "yaw"]
    sim = FlightResult(
        columns, {}, np.column_stack([t, zeros, zeros, zeros + 0.5, zeros, zeros, zeros]), "ok"
    )
    monkeypatch.setattr(replay, "MAX_FRAMES", 10)  # 0.9 s in at most 10 frames: one every 0.1 s
    data = replay.replay_data({"best": sim}, log, {})
    assert data["dt"] == 0.1 and data["n"] == 10
    assert data["setpoint"]["x"] == [0.0] * 6 + [1.0] * 4  # the step at 0.6 s, held from there
    logged = next(tr for tr in data["tracks"] if tr["name"] == "flight log")
    heading = np.degrees(np.arctan2([e[1] for e in logged["ex"]], [e[0] for e in logged["ex"]]))
    assert abs(heading[1]) > 170.0 and abs(heading[2]) > 170.0  # at 0.1 and 0.2 s: near ±180, not near 0
