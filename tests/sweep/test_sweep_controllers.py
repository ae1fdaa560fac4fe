"""A sweep over `controller` × two gains: the batched engine gives the FMI engine's rows bit for bit (the
FMI engine flies CrazyflieController.fmu with its `controller` parameter; the batched lanes run the same
kernels compiled), and the three controllers give three different flights."""

from __future__ import annotations

import pandas as pd
from conftest import comparable, write_spec

from harness.sweep import run_sweep

# 3 controllers x 2 x 2 gains (each gain acts in one controller only, so the others repeat a flight),
# 1.5 s of the step_y flight on the best plant
GRID = """
[flight]
setpoints = "step_y.csv"
duration_s = 1.5

[config]
release = "2026.08"
preset = "best"

[grid]
controller = [1, 2, 4]
"ctrlMel.kp_xy" = [0.4, 0.6]
"ctrlAtt.tau_xy" = [0.3, 0.4]
"""


def test_controller_by_gains_sweep_batched_equals_fmi(built_fmus, tmp_path):
    spec = write_spec(tmp_path, GRID)
    fmi = run_sweep(spec, out=tmp_path / "fmi", jobs=2, progress=False)
    batched = run_sweep(spec, out=tmp_path / "batched", engine="batched", jobs=2, progress=False)
    assert len(fmi) == 12 and set(fmi["status"]) == {"completed"}
    pd.testing.assert_frame_equal(comparable(batched), comparable(fmi), check_exact=True)
    # each gain moves only its own controller's flights: 1 distinct flight for the PID, 2 for each other
    by_controller = fmi.groupby("controller")["max_tilt_deg"].nunique()
    assert (by_controller[1], by_controller[2], by_controller[4]) == (1, 2, 2)
    assert fmi.groupby("controller")["max_tilt_deg"].first().nunique() == 3  # three different controllers
