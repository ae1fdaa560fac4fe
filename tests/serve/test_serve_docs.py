"""The six-line cflib script of docs/SERVE.md (and the README) flies as it says: take off, go to
(0.5, 0.5, 0.5) m, land."""

from __future__ import annotations

import math
import re
import threading
import time
from pathlib import Path

import pytest
from conftest import TEST_PORT

pytest.importorskip("cflib")

DOC = Path(__file__).resolve().parents[2] / "docs" / "SERVE.md"


def _script() -> str:
    text = DOC.read_text()
    start = text.index("a six-line script")
    return re.search(r"```python\n(.*?)```", text[start:], re.S).group(1)


def test_the_six_line_script_is_six_lines_and_flies(realtime):
    script = _script()
    assert len([line for line in script.splitlines() if line.strip()]) == 6
    server = realtime(speed=2.0)
    path: list[tuple[float, float, float]] = []
    done = threading.Event()

    def sample() -> None:
        while not done.is_set():
            p = server.vehicles[0].plant
            path.append((p.x, p.y, p.z))
            time.sleep(0.005)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    try:
        exec(compile(script.replace("19850", str(TEST_PORT)), str(DOC), "exec"), {})
    finally:
        done.set()
        sampler.join()
    assert min(math.dist(q, (0.5, 0.5, 0.5)) for q in path) < 0.03
    assert max(q[2] for q in path) < 0.6 and path[-1][2] < 0.05  # took off to 0.5 m and landed
