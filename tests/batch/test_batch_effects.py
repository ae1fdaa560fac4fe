"""The batched plant with plant effects (harness/batch/effects.py): one batch mixes lanes with different
effects and effect structures, and each lane equals its scalar run (crazyflie_plant.effects.EffectsPlant
through harness.cosim.inprocess.run_direct) bit for bit.

Each effect set below is flown twice: once from the floor (the floor hold with the rotors spinning up, then
the lift-off) and once dropped from the air with the motors off until its setpoints start (a touchdown, then
a take-off). The sets cover rotor drag and its scale, parasitic drag, per-motor thrust and torque scales,
torque offsets, the transport delay, the ocv-ir battery, both cubic thrust maps and eq. (13) with and without
its motor stop, no motor lag, no rotor drag, no parasitic drag, κ = k_q, a constant battery, no floor, three
substeps per step, and a single effect on the paper-text plant.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from crazyflie_plant.params import params_for_preset
from lanes_support import DIAGNOSTICS, bit_differences, scalar_run, varied_lanes

from harness.batch import run_batch
from harness.batch.effects import BatchEffectsPlant, make_batch_plant
from harness.batch.plant import BatchPlant, PlantKind

NO_LAG = {"tau_motor": 0.0, "j_rotor": 0.0}
EFFECT_SETS = (
    {},
    {"drag_scale": 1.3, "cda": 2.0e-3},
    {"thrust_scale_1": 1.03, "thrust_scale_3": 0.97, "torque_scale_2": 1.1, "torque_scale_4": 0.9},
    {"torque_offset_x": 2e-6, "torque_offset_y": -1.5e-6, "torque_offset_z": 3e-7},
    {"motor_delay": 0.003},
    {"motor_delay": 0.005, "battery": "ocv-ir"},
    {"battery": "ocv-ir", "r_internal": 0.25, "p_elec_hover": 9.5},
    {"thrust_map": "cubic-2.1+"},
    {"thrust_map": "eq13"},
    {"thrust_map": "eq13", "motor_stops_at_zero": False, "battery": "ocv-ir"},
    NO_LAG,
    {"k_aero_xy": 0.0, "k_aero_z": 0.0},
    {"cda": 0.0},
    {"thrust_to_torque": 0.0, "battery": "constant", "v_constant": 3.9},
    {**NO_LAG, "motor_delay": 0.002, "thrust_map": "cubic-2.1+", "battery": "ocv-ir"},
    {"ground": False, "drag_scale": 0.5},
    {"dt_max": 0.0004, "motor_delay": 0.001},  # three RK4 substeps per 1 ms step
)


def _lanes(release: str, duration_ms: int) -> list:
    n = len(EFFECT_SETS)
    base = varied_lanes(release, "best", 2 * n, duration_ms, seed=11)
    lanes = []
    for i, config in enumerate(base):
        effects = EFFECT_SETS[i % n]
        z0 = 0.0 if i < n and effects.get("ground", True) else 0.5  # first pass from the floor, then dropped
        plant = {**config.plant, **effects, "z0": z0}
        lanes.append(replace(config, plant=plant, label=f"{config.label} {effects} z0={z0}"))
    # one effect on the paper's plant (no lag, eq. 13): the effects path without any of best's settings
    lanes.append(
        replace(base[3], preset="paper-text", plant={"torque_offset_z": 2e-7}, label="paper-text+offset")
    )
    return lanes


@pytest.mark.parametrize("release", ["2023.11", "seed-simulink"])
def test_varied_effects_per_lane_are_bit_identical(release: str) -> None:
    lanes = _lanes(release, 1500)
    results = run_batch(lanes, diagnostics=DIAGNOSTICS)
    problems = []
    for config, got in zip(lanes, results, strict=True):
        problems += bit_differences(config, got, scalar_run(config))
    assert not problems, "\n".join(problems)
    kinds = {PlantKind.of(params_for_preset(c.preset, **c.plant)) for c in lanes}
    assert len(kinds) >= 10, "the lanes lost their variety of effect structures"


def test_lanes_on_the_floor_and_in_the_air_share_a_batch() -> None:
    """Held and flying lanes in one group: the hold is a per-lane mask, not a per-batch branch."""
    lanes = [
        replace(c, plant={**c.plant, "z0": z0})
        for c, z0 in zip(varied_lanes("2026.08", "best", 2, 400, 3), (0.0, 0.4), strict=True)
    ]
    assert PlantKind.of(params_for_preset("best", **lanes[0].plant)) == PlantKind.of(
        params_for_preset("best", **lanes[1].plant)
    )
    results = run_batch(lanes, diagnostics=DIAGNOSTICS)
    problems = []
    for config, got in zip(lanes, results, strict=True):
        problems += bit_differences(config, got, scalar_run(config))
    assert not problems, "\n".join(problems)
    assert results[0]["z"][0] == 0.0 and results[1]["z"][0] == 0.4


def test_the_paper_batch_plant_refuses_effects() -> None:
    """BatchPlant has no drag, cubic map, delay or ocv-ir: it must not fly such lanes without them."""
    best = params_for_preset("best")
    with pytest.raises(ValueError, match="effects"):
        BatchPlant([best])
    assert type(make_batch_plant([best])) is BatchEffectsPlant
    assert type(make_batch_plant([params_for_preset("paper-lag")])) is BatchPlant


def test_a_structural_setting_splits_the_group() -> None:
    best = params_for_preset("best")
    kind = PlantKind.of(best)
    for change in ({"k_aero_xy": 0.0, "k_aero_z": 0.0}, {"cda": 0.0}, {"motor_delay": 0.001}, NO_LAG,
                   {"thrust_map": "cubic-2.1+"}, {"battery": "ocv-ir"}):  # fmt: skip
        assert PlantKind.of(params_for_preset("best", **change)) != kind, change
    lanes = [params_for_preset("best"), params_for_preset("best", cda=0.0)]
    with pytest.raises(ValueError, match="differs"):
        BatchEffectsPlant(lanes)
    assert np.isfinite(BatchEffectsPlant(lanes[:1]).vbat).all()
