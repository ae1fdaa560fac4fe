"""The stabilizer flies Mellinger and Brescianini: the Stabilizer and the default Plant in a closed loop
(1 ms steps, as harness.cosim.inprocess runs them), for both releases, and stabilizer.controller switched at
run time.

The setpoint climbs from the ground to 0.5 m over 2 s and then holds (a raw 0.5 m step asks Mellinger for
more than full thrust, and 2023.11's quadratic battery compensation folds such commands back below hover),
a little off the vertical through the origin (an exactly vertical desired thrust makes Brescianini's
firmware code normalise a zero vector; see test_brescianini_exactly_vertical_thrust_gives_nan).

Expected values from physics: a steady hover (no vertical drift) means the plant's thrust equals m g; the
position PD loops bring x, y to the setpoint; Mellinger integrates the z error and holds 0.5 m within what
its clamped integrator (ki_z * i_range_z = 0.02 N) leaves over the mass mismatch; Brescianini has no
integrator, so it hovers below the setpoint by the offset its proportional law needs to carry the plant's
weight with the firmware's CF_MASS: z_sp - z = tau_z^2 (a - g) with a = m_plant g / CF_MASS if the thrust
chain delivered what it commands (the chain's own thrust model moves it: allowed up to twice that)."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from crazyflie_plant.model import Plant
from crazyflie_plant.params import params_for_preset
from crazyflie_twin.controller_types import ControllerChoiceError
from crazyflie_twin.stabilizer import Stabilizer

from harness.cosim.interface import STATE_SIGNALS

X_SP, Y_SP, Z_SP = 0.05, -0.05, 0.5
G = 9.81
TAU_Z = 0.3  # Brescianini's tau_z default
CF_MASS = {"2023.11": 0.027, "2026.08": 0.029}


def fly(stab: Stabilizer, plant: Plant, t0_ms: int, t1_ms: int, switches: dict[int, int] | None = None):
    """Closed loop from t0 to t1 (ms): returns rows (z, x, y, vz, roll, pitch) per ms."""
    rows = []
    stab.x_sp, stab.y_sp = X_SP, Y_SP
    for t in range(t0_ms, t1_ms):
        if switches and t in switches:
            stab.set_param("stabilizer.controller", switches[t])
        stab.z_sp = min(Z_SP, Z_SP * t / 2000)
        for name in STATE_SIGNALS:
            setattr(stab, name, getattr(plant, name))
        stab.do_step(t / 1000, 0.001)
        plant.set_pwm(stab.m1, stab.m2, stab.m3, stab.m4)
        plant.do_step(t / 1000, 0.001)
        rows.append((plant.z, plant.x, plant.y, plant.vz, plant.roll, plant.pitch))
    return np.array(rows)


def models(release: str, controller: int | str | None = None) -> tuple[Stabilizer, Plant]:
    return Stabilizer(release, controller=controller), Plant(params_for_preset("best"))


@functools.cache
def flight(release: str, controller: int) -> tuple[np.ndarray, float]:
    stab, plant = models(release, controller)
    return fly(stab, plant, 0, 6000), plant.params.mass


@pytest.mark.parametrize("release", ["2023.11", "2026.08"])
@pytest.mark.parametrize("controller", [2, 4])
def test_takes_off_and_holds_a_steady_hover_at_the_setpoint(release: str, controller: int) -> None:
    rows, _ = flight(release, controller)
    hold = rows[4000:]
    assert rows[2000, 0] > 0.1  # off the ground while the setpoint climbs
    assert np.ptp(hold[:, 0]) < 0.005  # steady: thrust = m g
    assert np.abs(hold[:, 3]).max() < 0.01
    assert abs(hold[-1, 1] - X_SP) < 0.005 and abs(hold[-1, 2] - Y_SP) < 0.005
    assert np.abs(rows[:, 4:]).max() < 0.1  # never more than ~6 degrees of roll or pitch


@pytest.mark.parametrize("release", ["2023.11", "2026.08"])
def test_mellinger_holds_half_a_metre(release: str) -> None:
    rows, _ = flight(release, 2)
    assert abs(rows[4000:, 0].mean() - Z_SP) < 0.035


@pytest.mark.parametrize("release", ["2023.11", "2026.08"])
def test_brescianini_hovers_below_by_its_proportional_offset(release: str) -> None:
    rows, mass = flight(release, 4)
    offset = Z_SP - rows[4000:, 0].mean()
    ideal = TAU_Z**2 * (mass * G / CF_MASS[release] - G)
    # below the setpoint (the plant is heavier than CF_MASS), at most twice the ideal offset; measured:
    # 2023.11 0.197 m (ideal 0.164), 2026.08 0.044 m (ideal 0.091: that chain delivers more than it commands)
    assert 0.01 < offset < 2 * ideal


def test_switching_at_run_time_keeps_flying_and_reads_back() -> None:
    stab, plant = models("2026.08")
    assert stab.controller == 1
    rows = fly(stab, plant, 0, 9000, switches={3000: 2, 5000: 4, 7000: 0})
    assert stab.controller == 1  # 0 (auto) runs the PID and reads back 1
    for start in (2500, 4500, 6500, 8500):  # the last half second of each controller's stretch
        seg = rows[start : start + 500]
        assert 0.4 < seg[:, 0].mean() < 0.6
        assert np.abs(seg[:, 3]).max() < 0.2
    for start in (4500, 6500):  # Mellinger and Brescianini have settled: a steady hover
        assert np.abs(rows[start : start + 500, 3]).max() < 0.01
    assert np.abs(rows[:, 4:]).max() < 0.1


def test_switching_to_mellinger_resets_its_integrators_only_and_brescianini_keeps_its_statics() -> None:
    stab, plant = models("2026.08", "mellinger")
    fly(stab, plant, 0, 1000)
    mel = stab._full.mel_s.copy()
    assert mel[:3].any()  # the position integrators have moved
    stab.set_param("stabilizer.controller", 4)
    fly(stab, plant, 1000, 1100)
    bres = stab._full.bre_s.copy()
    stab.set_param("stabilizer.controller", 2)
    stab.tick()  # the switch happens at the start of the tick (odd step: Mellinger does not compute)
    s = stab._full.mel_s
    assert not s[[0, 1, 2, 7, 8, 9]].any()
    assert s[3] == mel[3]  # prev_omega_roll stays
    stab.set_param("stabilizer.controller", 4)
    stab.tick()
    assert np.array_equal(stab._full.bre_s[:4], bres[:4]) or stab.step % 10 == 0


@pytest.mark.parametrize(
    ("choice", "word"), [(3, "INDI"), (5, "Lee"), (9, "not a controller"), ("lqr", "lqr")]
)
def test_controllers_the_twin_does_not_run_are_refused_by_name(choice, word: str) -> None:  # noqa: ANN001
    stab = Stabilizer("2026.08")
    with pytest.raises(ControllerChoiceError, match=word):
        stab.set_param("stabilizer.controller", choice)
    with pytest.raises(ControllerChoiceError, match="Mellinger"):  # the message names what it runs
        Stabilizer("2026.08", controller=choice)
    assert stab.controller == 1


def test_2023_has_no_lee_and_seed_runs_the_pid_only() -> None:
    with pytest.raises(ControllerChoiceError, match="not a controller of firmware 2023.11"):
        Stabilizer("2023.11", controller=5)
    with pytest.raises(ValueError, match="PID controller only"):
        Stabilizer("seed-simulink", controller="mellinger")
    assert Stabilizer("seed-simulink", controller=0).controller == 1


def test_gains_are_tunable_under_their_firmware_names() -> None:
    stab, plant = models("2026.08", "mellinger")
    stab.set_param("ctrlMel.kp_z", 0.0)  # no proportional z action: the setpoint climb cannot be followed
    stab.set_param("ctrlMel.ki_z", 0.0)
    rows = fly(stab, plant, 0, 3000)
    assert rows[:, 0].max() < 0.1  # hover thrust from mass * g alone: the plant is heavier than ctrlMel.mass
    assert stab.params["ctrlMel.kp_z"] == 0.0
    stab = Stabilizer("2026.08", controller=4, params={"ctrlAtt.tau_z": 0.6})
    assert stab._full.bre_g[2] == np.float32(0.6)


def test_brescianini_exactly_vertical_thrust_gives_nan() -> None:
    """A firmware hazard the twin keeps: level attitude, setpoint straight above, so the desired thrust is
    exactly vertical; vnormalize rounds its z to 0.99999994 for some thrusts, acosf of that is 3.5e-4 rad >
    1 arcminute, and the rotation axis is the normalised cross product of parallel vectors: 0/0. The torques
    are NaN and the x86 int32 conversion turns the motor commands into INT32_MIN (motors off)."""
    stab = Stabilizer("2026.08", controller=4)
    stab.z, stab.z_sp = 0.0, 0.5
    nan_ticks = 0
    for _ in range(200):
        stab.z_sp += 0.001  # sweep the desired thrust
        stab.tick()
        nan_ticks += math.isnan(stab._full.control[6])
    assert 0 < nan_ticks < 200


def test_back_to_the_pid_its_first_odd_tick_keeps_the_legacy_members_in_control_t() -> None:
    """control_t is one struct: controllerPid writes roll/pitch/yaw on attitude (even) ticks only, so on an
    odd tick right after the switch the mixer still gets Mellinger's last int16 values (with the PID's
    thrust, actuatorThrust from before the switch)."""
    stab, plant = models("2026.08")
    fly(stab, plant, 0, 1000)  # the PID flies (its actuatorThrust is not 0)
    stab.set_param("stabilizer.controller", 2)
    fly(stab, plant, 1000, 1500)
    assert stab.step % 2 == 0  # the next tick is odd
    mellinger = (stab.cmd_roll, stab.cmd_pitch, stab.cmd_yaw)
    assert any(mellinger)
    stab.set_param("stabilizer.controller", 1)
    stab.tick()
    assert (stab.cmd_roll, stab.cmd_pitch, stab.cmd_yaw) == mellinger
