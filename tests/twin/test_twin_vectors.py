"""The twin against the firmware's own outputs: every scenario of both releases, tick by tick, all 34 columns
compared bitwise (docs/FIRMWARE.md §15, §16.11). Integers must be identical, floats identical in their
binary32 bits (including the sign of zero).
"""

from __future__ import annotations

import pytest
import twin_vectors as tv
from crazyflie_twin import Stabilizer


@pytest.mark.parametrize("scenario", tv.SCENARIOS)
@pytest.mark.parametrize("release", tv.RELEASES)
def test_every_column_of_every_tick_matches_the_firmware(release: str, scenario: str) -> None:
    inputs, head, rows = tv.load_scenario(release, scenario)
    columns = [c for c in head if c != "t"]
    assert len(columns) == 34
    got = tv.run_twin(Stabilizer(release), inputs, columns)
    per_col, rows_equal, first_bad = tv.compare_run(got, head, rows)
    mismatched = {c: len(rows) - n for c, n in per_col.items() if n != len(rows)}
    assert first_bad is None, (
        f"first mismatch (row, column, firmware, twin): {first_bad}; per column: {mismatched}"
    )
    assert rows_equal == len(rows)


def test_closed_loop_vector_replays_its_own_pwm() -> None:
    """closed_loop_10s carries the PWM the 2026.08 firmware computed in the loop that made its state
    (m*_cl)."""
    head, rows = tv.read_csv(tv.VECTOR_DIR / "2026.08" / "closed_loop_10s_in.csv.gz")
    inputs, _, _ = tv.load_scenario("2026.08", "closed_loop_10s")
    idx = [head.index(f"m{i}_cl") for i in range(1, 5)]
    got = tv.run_twin(Stabilizer("2026.08"), inputs, ["m1", "m2", "m3", "m4"])
    for k, (g, row) in enumerate(zip(got, rows, strict=True)):
        assert [g[f"m{i}"] for i in range(1, 5)] == [int(float(row[j])) for j in idx], f"row {k}"


def test_releases_differ_where_the_spec_says() -> None:
    """yaw_wrap: the 2023.11 D term on the wrapped error spikes past 60 000 deg/s, 2026.08 stays near 1
    165."""
    inputs, _, _ = tv.load_scenario("2026.08", "yaw_wrap")
    peaks = {}
    for release in tv.RELEASES:
        got = tv.run_twin(Stabilizer(release), inputs, ["rate_sp_yaw"])
        peaks[release] = max(abs(g["rate_sp_yaw"]) for g in got)
    assert peaks["2023.11"] > 60000
    assert 1000 < peaks["2026.08"] < 1300
