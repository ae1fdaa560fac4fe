"""run_batch's API and its on-the-fly metrics, checked against the scalar path's own samples.

Expected values are computed from a scalar run_direct flight sampled every 1 ms (tilt from roll and pitch,
speed from the velocity, saturation from the PWM) and from harness.validation.metrics.rmse_against_log, the
validation's definition, not from the batch code.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from harness.batch import LaneConfig, run_batch, schedule_of
from harness.cosim.inprocess import make_models, run_direct
from harness.cosim.setpoints import load_setpoints, schedule_from_table
from harness.validation.configurations import INITIAL_POSE
from harness.validation.logs import load_flight_log
from harness.validation.metrics import rmse_against_log
from harness.validation.runs import DEFAULT_LOG

DURATION_MS = 2500


@pytest.fixture(scope="module")
def log():
    return load_flight_log(DEFAULT_LOG)


def _lane(log, plant: dict | None = None, preset: str = "paper-text", **controller) -> LaneConfig:
    schedule = schedule_from_table(log, "validation log")
    pose = {**INITIAL_POSE, **(plant or {})}
    return LaneConfig(schedule, DURATION_MS, preset, "2023.11", pose, controller)


@pytest.mark.parametrize("preset", ["paper-text", "best"])  # best: the default plant, with its effects
def test_rmse_equals_the_validations(log, preset) -> None:
    got = run_batch([_lane(log, preset=preset)], log=log)[0]
    plant, ctrl = make_models(preset, "2023.11", INITIAL_POSE)
    scalar = run_direct(plant, ctrl, schedule_from_table(log, "log"), DURATION_MS, progress=False)
    want = rmse_against_log(scalar, log)
    assert got.metrics["rmse_samples"] == DURATION_MS // 10 + 1
    for key, value in want.as_dict().items():
        assert got.metrics["rmse"][key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


def test_tilt_speed_and_saturation_over_every_tick(log) -> None:
    # a 2.6 V battery and thrustBase 60000 drive the compensated motors into the cap for part of the flight
    weak = {"battery": "constant", "v_constant": 2.6}
    got = run_batch([_lane(log, weak, **{"posCtlPid.thrustBase": 60000})])[0]
    plant, ctrl = make_models("paper-text", "2023.11", {**INITIAL_POSE, **weak})
    ctrl.set_param("posCtlPid.thrustBase", 60000)
    s = run_direct(
        plant, ctrl, schedule_from_table(log, "log"), DURATION_MS, record_interval_ms=1, progress=False
    )
    tilt = np.degrees(np.arccos(np.cos(s["roll"]) * np.cos(s["pitch"])))
    speed = np.sqrt(s["vx"] ** 2 + s["vy"] ** 2 + s["vz"] ** 2)
    pwm = np.stack([s[f"m{k}"] for k in range(1, 5)], axis=1)
    saturated = np.count_nonzero(pwm.max(axis=1) >= 65535) / 1000.0
    assert saturated > 0.05, "the flight does not saturate: the test lost its point"
    assert got.metrics["max_tilt_deg"] == pytest.approx(tilt.max(), abs=1e-6)
    assert got.metrics["max_speed_m_s"] == pytest.approx(speed.max(), rel=1e-12)
    assert got.metrics["saturation_s"] == pytest.approx(saturated, abs=1e-9)


def test_a_diverging_lane_stops_alone() -> None:
    hover = ([0], [True], [0.0], [0.0], [0.5], [0.0])  # and a roll rate at start: the flip needs a push
    schedule = schedule_of(hover)
    lanes = [
        LaneConfig(
            schedule,
            1500,
            "paper-lag",
            "2026.08",
            {**INITIAL_POSE, "p0": 0.3},
            {"pid_rate.roll_kp": kp},
            label=str(kp),
        )
        for kp in (250.0, -2500.0, 200.0)
    ]
    results = run_batch(lanes)
    assert [r.status for r in results] == ["ok", "diverged", "ok"]
    assert [r.t_stop_s for r in results][::2] == [1.5, 1.5]
    assert 0.0 < results[1].t_stop_s < 1.5
    assert "diverged" in results[1].cause and "attitude past 90 deg" in results[1].cause
    assert results[1].metrics["max_tilt_deg"] > 45.0
    with pytest.raises(KeyError, match="not recorded"):
        results[0]["x"]


def test_lanes_of_different_kinds_come_back_in_order() -> None:
    schedule, _ = load_setpoints(DEFAULT_LOG)
    kinds = [
        ("paper-text", "2023.11"), ("paper-simulink", "seed-simulink"), ("paper-lag", "2026.08"),
        ("best", "2023.11"), ("literature", "seed-simulink"),
    ]  # fmt: skip
    lanes = [
        LaneConfig(schedule, 300 + 100 * i, p, r, dict(INITIAL_POSE), label=f"{p}/{r}")
        for i, (p, r) in enumerate(kinds * 2)
    ]
    results = run_batch(lanes)
    assert [r.label for r in results] == [c.label for c in lanes]
    assert [r.t_stop_s for r in results] == [c.duration_ms / 1000 for c in lanes]


def test_setpoints_as_arrays_equal_the_schedule() -> None:
    times, active = [0, 200, 900], [False, True, True]
    x, y, z, yaw = [0.0, 0.0, 0.2], [0.0, 0.0, 0.0], [0.0, 0.5, 0.6], [0.0, 0.0, math.pi / 2]
    a = LaneConfig((times, active, x, y, z, yaw), 1200, "paper-text", "2023.11", record=True)
    b = LaneConfig(schedule_of((times, active, x, y, z, yaw)), 1200, "paper-text", "2023.11", record=True)
    ra, rb = run_batch([a, b])
    assert np.array_equal(ra.data, rb.data)
    assert ra["z"][-1] > 0.3  # it took off


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"duration_ms": -1}, "duration_ms"),
        ({"pwm_source": "x"}, "pwm_source"),
        ({"preset": "nope"}, "unknown plant preset"),
        ({"release": "1999.01"}, "unknown release"),
        ({"plant": {"mass": -1.0}}, "mass must be > 0"),
        ({"controller": {"pid_rate.nope": 1.0}}, "unknown controller parameter"),
        ({"setpoints": "file.csv"}, "setpoints must be"),
    ],
)
def test_bad_configs_are_named(change: dict, message: str) -> None:
    schedule, _ = load_setpoints(DEFAULT_LOG)
    fields = {"setpoints": schedule, "duration_ms": 100, **change}
    with pytest.raises(ValueError, match=message):
        run_batch([LaneConfig(**fields)])


def test_unknown_diagnostic_is_named() -> None:
    schedule, _ = load_setpoints(DEFAULT_LOG)
    with pytest.raises(ValueError, match="unknown diagnostics"):
        run_batch([LaneConfig(schedule, 10)], diagnostics=("nope",))


def test_rmse_wraps_the_yaw_error() -> None:
    """179 deg against a logged -179 deg is a 2 deg error, as the validation scores it."""
    from types import SimpleNamespace

    from harness.batch.metrics import LogTarget, Metrics

    log = {"t_s": np.array([0.0])}
    log.update({c: np.array([0.0]) for c in ("x_m", "y_m", "z_m", "roll_deg", "pitch_deg")})
    log.update({"yaw_deg": np.array([-179.0]), **{f"m{k}_pwm": np.array([0.0]) for k in range(1, 5)}})
    zero = np.zeros(1)
    plant = SimpleNamespace(x=zero, y=zero, z=zero, roll=zero, pitch=zero, yaw=np.radians([179.0]))
    metrics = Metrics(1, LogTarget(log))
    metrics.sample(0, plant, np.zeros((1, 4), dtype=np.int64))
    assert metrics.lane(0)["rmse"]["yaw_deg"] == pytest.approx(2.0, abs=1e-9)


def test_progress_counts_lane_milliseconds_flown() -> None:
    # group 1: three 1.5 s lanes of 2026.08, the middle one flips; group 2: one 0.3 s lane of 2023.11
    hover = schedule_of(([0], [True], [0.0], [0.0], [0.5], [0.0]))
    pose = {**INITIAL_POSE, "p0": 0.3}
    lanes = [
        LaneConfig(hover, 1500, "paper-lag", "2026.08", pose, {"pid_rate.roll_kp": kp})
        for kp in (250.0, -2500.0, 200.0)
    ]
    lanes.append(LaneConfig(hover, 300, "paper-lag", "2023.11", pose))
    calls: list[tuple[int, int]] = []
    results = run_batch(lanes, progress=lambda done, total: calls.append((done, total)))
    t_flip_ms = round(results[1].t_stop_s * 1000)
    assert {total for _, total in calls} == {3 * 1500 + 300}
    assert calls[-1] == (4800, 4800)
    done = [d for d, _ in calls]
    assert done == sorted(done)
    # group 1 reports at t = 0, 100, ..., 1500 ms: three lanes flying, then the flipped one counted whole
    group1 = done[:16]
    for k, got in enumerate(group1):
        t = 100 * k
        assert got == (3 * t if t <= t_flip_ms else 1500 + 2 * t), (t, got)
    # then group 1's end (4500), and group 2 on top of it: t = 0, 100, 200, 300 ms, one lane
    assert done[16:] == [4500, 4500, 4600, 4700, 4800, 4800]


def test_lanes_of_each_propeller_set_equal_their_scalar_runs() -> None:
    # 2026.08's battery compensation inverts the propellers' thrust curve (docs/FIRMWARE.md §9): each set
    # gives other PWM for the same command, and the lanes of all three fly in one call
    from crazyflie_twin.profiles import PROPELLERS
    from lanes_support import DIAGNOSTICS, bit_differences, scalar_run, varied_lanes

    lanes = [
        replace(lane, propellers=name, label=f"{name}/{k}")
        for name in PROPELLERS
        for k, lane in enumerate(varied_lanes("2026.08", "best", 2, 600, 3))
    ]
    results = run_batch(lanes, diagnostics=DIAGNOSTICS)
    problems = [p for c, r in zip(lanes, results, strict=True) for p in bit_differences(c, r, scalar_run(c))]
    assert not problems, "\n".join(problems)
    m1 = {c.propellers: r["m1"] for c, r in zip(lanes, results, strict=True) if c.label.endswith("/0")}
    assert not np.array_equal(m1["2.1+"], m1["legacy"])  # the set reached the twin
