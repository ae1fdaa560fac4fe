"""Behaviour of crazyflie_twin.Stabilizer as a whole: configuration errors, parameters, boot state, the
docs/ARCHITECTURE.md tick rule of do_step, and exact state save/restore."""

from __future__ import annotations

import functools
import pickle

import numpy as np
import pytest
import twin_vectors as tv
from crazyflie_twin import PARAMETER_NAMES, Stabilizer, parameter_defaults

F = np.float32
OUTPUTS = (
    "m1", "m2", "m3", "m4", "cmd_roll", "cmd_pitch", "cmd_yaw", "cmd_thrust", "rate_sp_roll",
    "rate_sp_pitch", "rate_sp_yaw", "att_sp_roll", "att_sp_pitch", "att_sp_yaw", "gyro_x", "vbat_used",
)  # fmt: skip


def hover(twin: Stabilizer, z: float = 0.5) -> None:
    """At rest exactly on the default setpoint (0, 0, 0.5), yaw 0, 3.7 V."""
    for name in ("x", "y", "vx", "vy", "vz", "roll", "pitch", "yaw", "p", "q", "r"):
        setattr(twin, name, 0.0)
    twin.z = z
    twin.vbat = 3.7


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [({"release": "2024.10"}, "release"), ({"propellers": "carbon"}, "propeller"),
     ({"params": {"pid_rate.roll_kq": 1.0}}, "pid_rate.roll_kq"),
     ({"params": {"posCtlPid.thrustBase": 36000.5}}, "uint16"),
     ({"params": {"pid_rate.roll_kp": float("nan")}}, "finite")],
)  # fmt: skip
def test_bad_configuration_raises_a_value_error_naming_it(kwargs: dict, word: str) -> None:
    with pytest.raises(ValueError, match=word.replace(".", r"\.")):
        Stabilizer(**kwargs)


def test_parameters_are_named_as_the_firmware_and_default_to_the_release() -> None:
    for name in (
        "pid_rate.roll_kp",
        "pid_attitude.yaw_ki",
        "posCtlPid.xKp",
        "velCtlPid.vzKi",
        "posCtlPid.thrustBase",
        "posCtlPid.rLimit",
        "velCtlPid.vxKFF",
        "posCtlPid.zKff",
    ):
        assert name in PARAMETER_NAMES
    for release in ("2023.11", "2026.08"):
        d = parameter_defaults(release)
        assert (d["pid_rate.roll_kp"], d["pid_rate.roll_ki"], d["pid_rate.roll_kd"]) == (250.0, 500.0, 2.5)
        assert (d["pid_rate.yaw_kp"], d["pid_rate.yaw_ki"]) == (120.0, 16.7)
        assert (d["velCtlPid.vzKp"], d["velCtlPid.vzKi"], d["posCtlPid.zKi"]) == (25.0, 15.0, 0.5)
        assert d["posCtlPid.thrustBase"] == 36000 and d["posCtlPid.thrustMin"] == 20000
    assert parameter_defaults("seed-simulink")["pid_rate.yaw_ki"] == 16.67


def test_boot_state_outputs_zero_and_the_voltage_filter_starts_at_4_2_volts() -> None:
    twin = Stabilizer("2026.08")
    assert (twin.sp_active, twin.x_sp, twin.y_sp, twin.z_sp, twin.yaw_sp) == (True, 0.0, 0.0, 0.5, 0.0)
    assert [twin.m1, twin.m2, twin.m3, twin.m4, twin.cmd_thrust, twin.step] == [0, 0, 0, 0, 0.0, 0]
    hover(twin)
    twin.tick()
    assert twin.step == 1
    assert twin.vbat_used == float(F(4.2) + (F(0.01) * (F(3.7) - F(4.2))))
    # Before the first position tick (step 10) the thrust is 0, so every output is 0.
    for _ in range(8):
        twin.tick()
    assert (twin.cmd_thrust, twin.m1) == (0.0, 0)
    twin.tick()
    assert twin.step == 10 and twin.cmd_thrust == 36000.0  # no error: thrust = thrustBase


def test_changing_a_parameter_changes_the_behaviour() -> None:
    twin = Stabilizer("2026.08", params={"posCtlPid.thrustBase": 40000})
    hover(twin)
    twin.do_step(0.0, 0.010)
    assert twin.cmd_thrust == 40000.0
    twin.set_param("posCtlPid.thrustBase", 30000)
    twin.do_step(0.010, 0.010)
    assert twin.cmd_thrust == 30000.0


def test_zero_rate_gains_silence_only_their_axis() -> None:
    inputs, _, _ = tv.load_scenario("2026.08", "hover_xstep")
    inputs = inputs[:2000]
    default = tv.run_twin(Stabilizer("2026.08"), inputs, ["cmd_roll", "cmd_pitch"])
    muted = Stabilizer(
        "2026.08", params={"pid_rate.roll_kp": 0, "pid_rate.roll_ki": 0, "pid_rate.roll_kd": 0}
    )
    got = tv.run_twin(muted, inputs, ["cmd_roll", "cmd_pitch"])
    assert any(r["cmd_roll"] != 0 for r in default)
    assert all(r["cmd_roll"] == 0 for r in got)
    assert [r["cmd_pitch"] for r in got] == [r["cmd_pitch"] for r in default]


def test_null_setpoint_keeps_the_motors_off() -> None:
    for release in ("2023.11", "2026.08"):
        twin = Stabilizer(release)
        hover(twin, z=0.0)
        twin.sp_active = False
        twin.do_step(0.0, 0.1)
        assert (twin.m1, twin.m2, twin.m3, twin.m4, twin.cmd_thrust) == (0, 0, 0, 0, 0.0)


def test_do_step_runs_the_ticks_of_its_interval() -> None:
    twin = Stabilizer()
    hover(twin)
    assert twin.do_step(0.0, 0.0) == 0
    assert twin.do_step(0.0, 0.0104) == 10 and twin.step == 10
    # communication points round to whole ms: [10.4, 10.6) ms -> [10, 11) holds tick 11 (t = 10 ms)
    assert twin.do_step(0.0104, 0.0002) == 1 and twin.step == 11
    assert twin.do_step(0.0106, 0.0004) == 0  # [11, 11): no tick, which is fine
    # half-millisecond steps: each tick runs exactly once
    twin = Stabilizer()
    hover(twin)
    ran = sum(twin.do_step(k * 0.0005, 0.0005) for k in range(40))
    assert ran == 20 and twin.step == 20


def test_one_big_step_equals_the_same_ticks_one_by_one() -> None:
    inputs, _, _ = tv.load_scenario("2026.08", "closed_loop_10s")
    a, b = Stabilizer(), Stabilizer()
    tv.apply_inputs(a, inputs[500])
    tv.apply_inputs(b, inputs[500])
    a.do_step(0.0, 0.050)
    for k in range(50):
        b.do_step(k * 0.001, 0.001)
    assert [getattr(a, o) for o in OUTPUTS] == [getattr(b, o) for o in OUTPUTS]


@pytest.mark.parametrize("release", ["2023.11", "2026.08", "seed-simulink"])
def test_a_restored_state_continues_bit_for_bit(release: str) -> None:
    inputs, _, _ = tv.load_scenario("2026.08", "zero_start")
    twin = Stabilizer(release)
    tv.run_twin(twin, inputs[:1500], [])
    saved = pickle.loads(pickle.dumps(twin.get_state()))
    first = tv.run_twin(twin, inputs[1500:3500], OUTPUTS)
    other = Stabilizer(release)
    other.set_state(saved)
    again = tv.run_twin(other, inputs[1500:3500], OUTPUTS)
    twin.set_state(saved)
    third = tv.run_twin(twin, inputs[1500:3500], OUTPUTS)
    assert again == first and third == first


def test_state_of_another_release_is_refused() -> None:
    with pytest.raises(ValueError, match="2023.11"):
        Stabilizer("2026.08").set_state(Stabilizer("2023.11").get_state())


def _param_probe_inputs() -> list[dict]:
    """1.2 s of hover_xstep with a non-zero setpoint on every axis, so every gain has something to act on."""
    inputs, _, _ = tv.load_scenario("2026.08", "hover_xstep")
    return [dict(r, x_sp=r["x_sp"] + 0.2, y_sp=r["y_sp"] + 0.1, yaw_sp=0.3) for r in inputs[:1200]]


@functools.cache
def _default_run(controller: int | None = None) -> list[dict]:
    return tv.run_twin(Stabilizer(controller=controller), _param_probe_inputs(), OUTPUTS)


def _controller_of(name: str) -> int | None:
    """The controller a parameter acts in: Mellinger's ctrlMel, Brescianini's ctrlAtt, else the PID."""
    return {"ctrlMel": 2, "ctrlAtt": 4}.get(name.split(".")[0])


@pytest.mark.parametrize("name", PARAMETER_NAMES)
def test_every_parameter_changes_the_behaviour_at_construction_or_at_run_time(name: str) -> None:
    inputs = _param_probe_inputs()
    default = parameter_defaults("2026.08")[name]
    value = 12345 if name.endswith(("thrustBase", "thrustMin")) else default * 0.5 + 0.3
    if "i_range" in name:  # a range the integrator reaches within the probe
        value = 1e-3
    controller = _controller_of(name)
    # the xy attitude integrator's range acts only with its gain, 0 by default
    base = {"ctrlMel.ki_m_xy": 1000.0} if name == "ctrlMel.i_range_m_xy" else {}
    built = tv.run_twin(Stabilizer(params={**base, name: value}, controller=controller), inputs, OUTPUTS)
    later = Stabilizer(params=base, controller=controller)
    later.set_param(name, value)
    assert tv.run_twin(later, inputs, OUTPUTS) == built
    assert later.params[name] == value
    reference = tv.run_twin(Stabilizer(params=base, controller=controller), inputs, OUTPUTS)
    assert built != (reference if base else _default_run(controller))
