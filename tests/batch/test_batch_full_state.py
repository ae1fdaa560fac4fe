"""The batched engine flies Mellinger and Brescianini bit-identical to the scalar twin (Stabilizer with
`controller`, through harness.cosim.inprocess.run_direct, which the FMU runs as it is): lanes of both
releases mixing PID, Mellinger and Brescianini with different gains, masses and setpoints, on two plant
presets, including a lane that starts on the floor with the motors off. The sweep's `controller` × gains
grid through both engines is tests/sweep/test_sweep_controllers.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from lanes_support import DIAGNOSTICS, bit_differences

from harness.batch import RECORD_COLUMNS, LaneConfig, run_batch
from harness.cosim.setpoints import NULL_SETPOINT, Setpoint, SetpointSchedule


def _lanes(release: str, preset: str, seed: int) -> list[LaneConfig]:
    rng = np.random.default_rng(seed)
    lanes = []
    for i, controller in enumerate((2, 4, 1, 2, 4, 0)):
        gains: dict = {"controller": controller}
        if controller == 2:
            gains |= {
                "ctrlMel.kp_z": 1.25 * float(rng.uniform(0.7, 1.3)),
                "ctrlMel.kR_xy": 70000.0 * float(rng.uniform(0.8, 1.2)),
            }  # noqa: E501
        elif controller == 4:
            gains |= {
                "ctrlAtt.tau_z": 0.3 * float(rng.uniform(0.8, 1.2)),
                "ctrlAtt.tau_rp": 0.25 * float(rng.uniform(0.8, 1.2)),
            }  # noqa: E501
        z0 = 0.0 if i % 3 == 0 else float(rng.uniform(0.3, 0.6))
        values = [
            Setpoint(True, 0.03, -0.02, 0.5, 0.0),
            Setpoint(
                True,
                float(rng.uniform(-0.3, 0.3)),
                float(rng.uniform(-0.3, 0.3)),
                float(rng.uniform(0.4, 0.8)),
                float(rng.uniform(-1.0, 1.0)),
            ),
        ]  # noqa: E501
        if z0 == 0.0:  # on the floor, motors off for 100 ms
            schedule = SetpointSchedule([0, 100, 700], [NULL_SETPOINT, *values], "test")
        else:
            schedule = SetpointSchedule([0, 700], values, "test")
        plant = {
            "mass": 0.032 * float(rng.uniform(0.95, 1.05)),
            "z0": z0,
            "yaw0": float(rng.uniform(-math.pi, math.pi)),
        }  # noqa: E501
        lanes.append(LaneConfig(schedule, 1500, preset, release, plant, gains, record=True, label=f"lane{i}"))
    return lanes


def _scalar(config: LaneConfig):
    from crazyflie_plant.model import Plant
    from crazyflie_plant.params import params_for_preset
    from crazyflie_twin.stabilizer import Stabilizer

    from harness.cosim.inprocess import run_direct

    params = dict(config.controller)
    controller = params.pop("controller")
    plant = Plant(params_for_preset(config.preset, **config.plant))
    ctrl = Stabilizer(
        release=config.release, propellers=config.propellers, params=params, controller=controller
    )
    record = [*RECORD_COLUMNS[1:], *DIAGNOSTICS]
    return run_direct(plant, ctrl, config.setpoints, config.duration_ms, record=record, progress=False)


@pytest.mark.parametrize("release", ["2023.11", "2026.08"])
@pytest.mark.parametrize("preset", ["best", "literature"])
def test_full_state_lanes_bit_identical(release: str, preset: str) -> None:
    lanes = _lanes(release, preset, seed=23)
    results = run_batch(lanes, diagnostics=DIAGNOSTICS)
    problems = []
    for config, got in zip(lanes, results, strict=True):
        problems += bit_differences(config, got, _scalar(config))
    assert not problems, "\n".join(problems)
    # 2026.08's airborne lanes kept flying (2023.11's battery compensation folds Mellinger's large step
    # commands back below hover, docs/FIRMWARE.md §19.7, so its lanes may sink: still compared bit for bit)
    if release == "2026.08":
        assert all(r["z"][-1] > 0.2 for r, c in zip(results, lanes, strict=True) if c.plant["z0"] > 0)
