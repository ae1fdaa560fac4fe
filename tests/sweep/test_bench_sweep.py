"""benchmarks/bench_sweep.py runs end to end on tiny flights and writes its JSON (no timing is asserted)."""

from __future__ import annotations

import json

import pytest

from benchmarks.bench_sweep import main


def test_bench_sweep_refuses_a_sweep_of_one_flight(capsys):
    assert main(["--flights", "1"]) == 2
    assert "--flights >= 2" in capsys.readouterr().err


@pytest.mark.slow
def test_bench_sweep_writes_every_figure(tmp_path, built_fmus):
    out = tmp_path / "b.json"
    assert main(["--reps", "1", "--duration", "0.5", "--flights", "4", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert set(result["walls_s"]) == {"bare", "sweep-1x1", "sweep-2x1", "sweep-1x4", "sweep-2x4"}
    assert result["speedup_slope"] == pytest.approx(
        result["flights_per_min_per_flight_slope"]["2"] / result["flights_per_min_per_flight_slope"]["1"]
    )
