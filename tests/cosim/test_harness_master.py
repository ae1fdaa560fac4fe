"""The master's loop order, timing, recording and clean stops, pinned with probe FMUs whose outputs reveal
what the master did (tests/fixtures/harness). Expected values follow from docs/ARCHITECTURE.md's loop order,
not from
the master's code: at tick t the controller sees the plant output at t and steps over [t, t+h); its PWM then
drives the plant over [t, t+h)."""

from __future__ import annotations

import csv
import json

import pytest
from harness_support import build_probe

from harness.cosim.fmi import Master, real_to_int
from harness.cosim.setpoints import Setpoint, SetpointSchedule


@pytest.fixture(scope="module")
def probes(tmp_path_factory):
    dest = tmp_path_factory.mktemp("probes")
    return build_probe("ProbePlant", dest), build_probe("ProbeController", dest)


def _schedule():
    # no setpoint before 5 ms; x_sp = 0.2 m from 5 ms, 0.7 m from 12 ms
    return SetpointSchedule(
        (5, 12), (Setpoint(True, 0.2, 0.0, 0.5, 0.0), Setpoint(True, 0.7, 0.0, 0.5, 0.0)), "test"
    )


def test_controller_sees_plant_at_t_and_pwm_drives_plant_over_the_same_step(probes):
    plant, ctrl = probes
    res = Master(plant, ctrl).run(_schedule(), 20, record_interval_ms=1, progress=False)
    assert res.ok
    assert len(res.data) == 21  # samples at t = 0, 1, ..., 20 ms
    for row in range(21):
        t_ms = row
        assert res["t_s"][row] == pytest.approx(t_ms / 1000, abs=1e-12)
        # plant output at t is its time after the steps up to t, taken before it steps from t
        assert res["x"][row] == pytest.approx(t_ms / 1000, abs=1e-12)
        assert res["z"][row] == t_ms
        # controller stepped at t with the plant output at t
        assert res["m1"][row] == t_ms
        assert res["m2"][row] == t_ms
        # the plant at t was driven over [t-1, t) by the controller's output from t-1
        assert res["y"][row] == max(t_ms - 1, 0)


def test_setpoint_is_zero_order_held_and_sp_active_follows_its_existence(probes):
    plant, ctrl = probes
    res = Master(plant, ctrl).run(_schedule(), 20, record_interval_ms=1, progress=False)
    for t_ms in range(21):
        expected_active = 1.0 if t_ms >= 5 else 0.0
        assert res["sp_active"][t_ms] == expected_active
        assert res["m3"][t_ms] == expected_active  # what the controller received
        expected_x = 0.0 if t_ms < 5 else (200 if t_ms < 12 else 700)
        assert res["m4"][t_ms] == expected_x


def test_controller_communication_step_is_a_setting(probes):
    plant, ctrl = probes
    res = Master(plant, ctrl, controller_step_ms=2).run(_schedule(), 10, record_interval_ms=1, progress=False)
    assert res.ok
    # the controller steps only at even ms; its outputs hold over the odd ones
    assert list(res["m2"]) == [0, 0, 2, 2, 4, 4, 6, 6, 8, 8, 10]


def test_recording_interval_and_csv_with_units_sidecar(probes, tmp_path):
    plant, ctrl = probes
    out = tmp_path / "flight.csv"
    res = Master(plant, ctrl).run(
        _schedule(), 100, record=["x", "m1", "omega1"], record_interval_ms=10, out=out, progress=False
    )
    with out.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t_s", "x", "m1", "omega1"]
    assert len(rows) == 1 + 11  # t = 0, 10, ..., 100 ms
    assert float(rows[-1][0]) == pytest.approx(0.1)
    side = json.loads(out.with_suffix(".json").read_text())
    assert side["columns"] == {"t_s": "s", "x": "m", "m1": "counts", "omega1": "rad/s"}
    assert side["status"] == "ok"
    # an extra variable (omega1 = the m2 the plant got) is read on record ticks only, yet current
    assert res["omega1"][5] == 49.0


@pytest.mark.parametrize("mode", ["false", "raise"])
def test_fmu_failure_stops_cleanly_with_time_and_keeps_the_record(probes, tmp_path, mode):
    plant, ctrl = probes
    out = tmp_path / "stopped.csv"
    master = Master(plant, ctrl, controller_params={"fail_at": 0.05, "fail_mode": mode})
    res = master.run(_schedule(), 1000, record_interval_ms=10, out=out, progress=False)
    assert res.status == "fmu-error"
    assert "controller FMU" in res.message and "t = 0.050 s" in res.message
    assert "fmi2DoStep" in res.message
    with out.open() as fh:
        rows = list(csv.reader(fh))
    assert [float(r[0]) for r in rows[1:]] == pytest.approx([0.0, 0.01, 0.02, 0.03, 0.04])
    assert json.loads(out.with_suffix(".json").read_text())["status"] == "fmu-error"


def test_diverging_vehicle_stops_the_run_with_time_and_cause(probes, tmp_path):
    plant, ctrl = probes
    out = tmp_path / "diverged.csv"
    res = Master(plant, ctrl, plant_params={"diverge_at": 0.3}).run(
        _schedule(), 1000, record_interval_ms=100, out=out, progress=False
    )
    assert res.status == "diverged"
    assert "t = 0.300 s" in res.message and "attitude past 90 deg" in res.message
    assert res.t_end_s == pytest.approx(0.3)
    assert len(res.data) == 4 and out.exists()


def test_unknown_parameter_is_refused_before_the_run(probes):
    plant, ctrl = probes
    with pytest.raises(ValueError, match="has no variable 'nonsense'"):
        Master(plant, ctrl, plant_params={"nonsense": 1.0})
    with pytest.raises(ValueError, match="'x' has causality output, it is not a parameter"):
        Master(plant, ctrl, plant_params={"x": 1.0})
    with pytest.raises(ValueError, match="'abc' is not a valid Real"):
        Master(plant, ctrl, plant_params={"diverge_at": "abc"})


def test_real_to_integer_rounds_halves_away_from_zero_and_saturates():
    assert [real_to_int(v) for v in (2.5, -2.5, 2.4999999, -0.5, 0.49, 65534.5)] == [3, -3, 2, -1, 0, 65535]
    assert real_to_int(1e12) == 2**31 - 1 and real_to_int(-1e12) == -(2**31)
    with pytest.raises(ValueError):
        real_to_int(float("nan"))


def test_integer_pwm_feeds_a_real_input_through_a_mapping_exactly(probes):
    plant, ctrl = probes
    master = Master(plant, ctrl, mapping={"plant": {"m1": "m1_real"}})
    res = master.run(_schedule(), 20, record_interval_ms=1, progress=False)
    assert res.ok, res.message
    # the controller's Integer m1 reaches the plant's Real m1_real unchanged, one tick later as always
    assert list(res["y"]) == [0.0] + [float(t) for t in range(20)]


def test_real_pwm_feeds_an_integer_input_rounded_half_away_from_zero(probes):
    plant, ctrl = probes
    master = Master(plant, ctrl, mapping={"controller": {"m1": "m1_half"}})
    res = master.run(_schedule(), 20, record_interval_ms=1, progress=False)
    assert res.ok, res.message
    # the controller shows t_ms + 0.5 (t the plant time it read, ms); rounded half away from zero that is
    # t_ms + 1 (truncation would give t_ms); it reaches the plant's m1 one tick later as always
    assert list(res["y"]) == [0.0] + [float(t + 1) for t in range(20)]


def test_fmu_without_a_binary_for_this_platform_stops_with_a_message(probes, tmp_path):
    import zipfile

    plant, ctrl = probes
    stripped = tmp_path / "NoBinary.fmu"
    with zipfile.ZipFile(plant) as src, zipfile.ZipFile(stripped, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("binaries/linux64/"):
                dst.writestr(item, src.read(item.filename))
    res = Master(stripped, ctrl).run(_schedule(), 10, progress=False)
    assert res.status == "fmu-error" and "plant FMU NoBinary.fmu: cannot be loaded" in res.message
