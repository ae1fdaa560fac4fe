"""The benchmark runs end to end on a 1 s flight and writes a complete JSON (no timing is asserted)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from benchmarks.bench_cosim import CASES, main


def test_bench_writes_every_case_and_ratio(tmp_path: Path, built_fmus):
    out = tmp_path / "bench.json"
    assert main(["--reps", "1", "--duration", "1", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["settings"]["duration_s"] == 1.0
    for case in CASES:
        c = result["cases"][case]
        # 1 s at 1 ms steps is 1000 ticks through the master / the direct loop.
        assert c["ticks"] == 1000
        assert len(c["walls_s"]) == 1
        assert c["wall_s"] > 0.0 and math.isfinite(c["wall_s"])
        assert c["real_time_factor"] == 1.0 / c["wall_s"]
        # A Python process that imported numpy and fmpy holds tens of MB; more than 2 GB would be a leak.
        assert 10.0 < c["peak_rss_mb"] < 2048.0
    ratios = result["ratios"]
    assert ratios["fmi_over_floor"] == result["cases"]["fmi"]["wall_s"] / result["cases"]["floor"]["wall_s"]
    assert ratios["fmi_over_direct"] == result["cases"]["fmi"]["wall_s"] / result["cases"]["direct"]["wall_s"]


def test_bench_refuses_an_unknown_case(tmp_path: Path, capsys):
    assert main(["--cases", "fmi,warp", "--json", str(tmp_path / "b.json")]) == 2
    assert "unknown case(s) warp" in capsys.readouterr().err


def test_bench_refuses_a_negative_duration(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--duration", "-1"])
    assert exc.value.code == 2
    assert "--duration must be positive" in capsys.readouterr().err
