"""The high-level commander and planner against the firmware's own outputs: every tick of every planner
vector of both releases (tests/data/planner, docs/FIRMWARE.md §17.8), every column compared by its binary32
bits (including the sign of zero and NaN): the planned coefficients, the raw evaluation, the setpoint, the
planner state, plan_is_finished and the module's last-known pos/vel/yaw.
"""

from __future__ import annotations

import planner_vectors as pv
import pytest
from crazyflie_twin import pptraj

CASES = [(release, scenario) for release in pv.RELEASES for scenario in pv.scenarios(release)]


def test_the_vectors_are_all_there() -> None:
    assert len(CASES) == 11  # five scenarios of 2023.11, six of 2026.08 (GO_TO_2 exists only there)


@pytest.mark.parametrize(("release", "scenario"), CASES)
def test_every_column_of_every_tick_matches_the_firmware(release: str, scenario: str) -> None:
    head, rows = pv.read_csv(pv.PLANNER_DIR / release / f"planner_{scenario}.csv.gz")
    _, got = pv.run(release, scenario)
    rows_equal, per_col, first_bad = pv.compare(head, got, rows)
    mismatched = {c: len(rows) - n for c, n in per_col.items() if n != len(rows)}
    assert first_bad is None, f"first mismatch (row, column, firmware, twin): {first_bad}; {mismatched}"
    assert rows_equal == len(rows)


def _mutated_poly7(poly, T, x0, dx0, ddx0, xf, dxf, ddxf):
    """poly7_nojerk with the 5th coefficient's position terms factored, 84 (x0 - xf) instead of
    84 x0 - 84 xf: the same polynomial in exact arithmetic, other float32 roundings."""
    original(poly, T, x0, dx0, ddx0, xf, dxf, ddxf)
    if T > 0:
        c = pptraj._C
        T2 = T * T
        T5 = T2 * T * T * T
        s5 = c[84] * (x0 - xf) + c[45] * T * dx0 + c[39] * T * dxf + c[10] * T2 * ddx0 - c[7] * T2 * ddxf
        poly[5] = s5 / T5


def _swapped_order(poly, T, x0, dx0, ddx0, xf, dxf, ddxf):
    """poly7_nojerk with the 5th and 6th coefficients stored in each other's place."""
    original(poly, T, x0, dx0, ddx0, xf, dxf, ddxf)
    poly[5], poly[6] = poly[6], poly[5]


original = pptraj.poly7_nojerk


@pytest.mark.parametrize("mutant", [_mutated_poly7, _swapped_order])
def test_the_comparison_catches_a_changed_coefficient(monkeypatch: pytest.MonkeyPatch, mutant) -> None:
    """A rounding-only change and a changed coefficient order both fail the P07 comparison."""
    monkeypatch.setattr(pptraj, "poly7_nojerk", mutant)
    head, rows = pv.read_csv(pv.PLANNER_DIR / "2023.11" / "planner_P07_short_long.csv.gz")
    _, got = pv.run("2023.11", "P07_short_long")
    rows_equal, per_col, first_bad = pv.compare(head, got, rows)
    assert first_bad is not None
    assert per_col["sp_pos_x"] < len(rows) and per_col["traj_p0_5"] < len(rows)
