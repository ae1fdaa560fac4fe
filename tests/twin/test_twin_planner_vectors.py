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
    rows = rows[:4000]  # the hop at 1.2 s and the first 2.5 s of the long go_to from 1.5 s
    _, got = pv.run("2023.11", "P07_short_long", max_rows=4000)
    rows_equal, per_col, first_bad = pv.compare(head, got, rows)
    assert first_bad is not None and rows_equal < len(rows)
    assert min(per_col[f"sp_pos_{a}"] for a in "xyz") < len(rows)  # it reaches the setpoints


@pytest.mark.parametrize("release", pv.RELEASES)
def test_the_stabilizer_path_hands_the_controller_the_vector_setpoints(release: str) -> None:
    """P02 through Stabilizer.use_commander: the takeoff (200 ms) and landing (3 s) commands given between
    ticks, the state inputs from the vector; at each 100 Hz step s (time s - 1 ms) the controller's setpoint
    must equal the vector's setpoint of tick s - 1 bit for bit, through the landing and the null setpoints."""
    import math

    import numpy as np
    from crazyflie_twin import Stabilizer

    head, rows = pv.read_csv(pv.PLANNER_DIR / release / "planner_P02_takeoff_land.csv.gz")
    col = {name: i for i, name in enumerate(head)}
    stab = Stabilizer(release)
    stab.use_commander = True
    hl = stab.commander.high_level
    compared = 0
    for s in range(1, 6500):
        row = rows[s - 1]
        for name in ("x", "y", "z", "vx", "vy", "vz"):
            setattr(stab, name, float(np.float32(row[col[f"in_state_{name}"]])))
        stab.yaw = math.radians(float(np.float32(row[col["in_state_yaw_deg"]])))
        stab.tick()
        if s % 10 == 0 and s - 1 >= 200:
            sp = stab._setpoint
            got = (
                sp.position.x, sp.position.y, sp.position.z, sp.velocity.x, sp.velocity.y, sp.velocity.z,
                sp.attitude.yaw, sp.attitude_rate.roll, sp.attitude_rate.pitch, sp.attitude_rate.yaw,
            )  # fmt: skip
            names = ("sp_pos_x", "sp_pos_y", "sp_pos_z", "sp_vel_x", "sp_vel_y", "sp_vel_z", "sp_yaw_deg")
            names += ("sp_rate_roll_dps", "sp_rate_pitch_dps", "sp_rate_yaw_dps")
            want = tuple(np.float32(row[col[n]]) for n in names)
            assert [pv._bits(g) for g in got] == [pv._bits(w) for w in want], f"step {s}"
            assert tuple(sp.mode) == tuple(int(row[col[f"sp_mode_{m}"]]) for m in sp.mode._fields)
            compared += 1
        if s == 200:  # tick 200 ran at 199 ms; the next one runs at 200 ms
            assert hl.takeoff(0.5, 0.0, True, 1.5) == 0  # stamped 200 ms, the vector's tick
        if s == 3000:
            assert hl.land(0.0, 0.0, True, 2.0) == 0
    assert compared == 629
