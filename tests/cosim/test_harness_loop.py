"""The one tick schedule (harness.cosim.loop) on stand-in models: what it reads, when, and how a run stops.

The stand-ins are duck-typed models for the in-process backend, so every expected value follows from the
schedule of docs/ARCHITECTURE.md ("The master and the main job") and the divergence limits (attitude within
90 deg),
not from the models under test.
"""

from __future__ import annotations

import math

import pytest

from harness.cosim.inprocess import run_direct
from harness.cosim.interface import PWM_SIGNALS, STATE_SIGNALS
from harness.cosim.setpoints import NULL_SETPOINT, Setpoint, SetpointSchedule

NO_SETPOINTS = SetpointSchedule((), ())
QUIET = {"progress": False}


class TiltingPlant:
    """Rolls by `rate` rad per plant step; counts the PWM it is given."""

    def __init__(self, rate: float = 0.0, fail_at_s: float | None = None) -> None:
        for name in STATE_SIGNALS:
            setattr(self, name, 0.0)
        self.rate, self.fail_at_s, self.pwm_seen = rate, fail_at_s, []

    def set_pwm(self, *pwm: int) -> None:
        self.pwm_seen.append(pwm)

    def do_step(self, t: float, h: float) -> None:
        if self.fail_at_s is not None and t >= self.fail_at_s:
            raise ArithmeticError("boom")
        self.roll += self.rate
        self.x = t + h  # the plant's output at the end of its step


class EchoController:
    """Outputs as PWM the number of steps it took; remembers what it read and the setpoint it held."""

    def __init__(self) -> None:
        for name in (*STATE_SIGNALS, "sp_active", "x_sp", "y_sp", "z_sp", "yaw_sp"):
            setattr(self, name, 0.0)
        self.steps, self.seen_x = 0, []
        for name in PWM_SIGNALS:
            setattr(self, name, 0)

    def do_step(self, t: float, h: float) -> None:
        self.steps += 1
        self.seen_x.append((round(t * 1000), self.x, self.z_sp))
        for name in PWM_SIGNALS:
            setattr(self, name, self.steps)


def test_controller_reads_the_plant_at_t_and_holds_the_setpoint_of_t():
    schedule = SetpointSchedule((1, 4), (Setpoint(True, 0.0, 0.0, 0.5, 0.0), NULL_SETPOINT))
    plant, ctrl = TiltingPlant(), EchoController()
    res = run_direct(
        plant, ctrl, schedule, 5, record=["x", "z_sp", "m1"], record_interval_ms=1, progress=False
    )
    assert res.ok and res.t_end_s == 0.005
    # at tick t the controller sees the plant output at t (x = t after the plant's step over [t-1, t))
    assert [(t, x) for t, x, _ in ctrl.seen_x] == [(t, t / 1000.0) for t in range(6)]
    # zero-order hold: nothing before 1 ms, 0.5 m over [1, 4) ms, the null setpoint from 4 ms
    assert [z for _, _, z in ctrl.seen_x] == [0.0, 0.5, 0.5, 0.5, 0.0, 0.0]
    assert list(res["z_sp"]) == [0.0, 0.5, 0.5, 0.5, 0.0, 0.0]
    # the sample at t holds the PWM computed at t; the plant is not stepped past T = 5 ms
    assert list(res["m1"]) == [1, 2, 3, 4, 5, 6]
    assert [p[0] for p in plant.pwm_seen] == [1, 2, 3, 4, 5]


def test_a_tilt_past_90_deg_stops_the_run_with_the_one_divergence_message():
    plant = TiltingPlant(rate=0.5)  # roll = 0.5 rad per ms: first beyond pi/2 at t = 4 ms (2.0 rad)
    res = run_direct(
        plant, EchoController(), SetpointSchedule((), ()), 100, record_interval_ms=2, progress=False
    )
    assert res.status == "diverged"
    cause = f"attitude past 90 deg (roll {math.degrees(2.0):.1f} deg, pitch 0.0 deg)"
    assert res.message == f"vehicle diverged at t = 0.004 s: {cause}"
    # the sample at the diverged tick is kept (4 ms is a record tick)
    assert list(res["t_s"]) == [0.0, 0.002, 0.004]


@pytest.mark.parametrize("nan_name", ["roll", "vz"])
def test_a_nan_state_is_divergence(nan_name):
    plant = TiltingPlant()
    setattr(plant, nan_name, float("nan"))
    res = run_direct(plant, EchoController(), NO_SETPOINTS, 10, **QUIET)
    assert res.status == "diverged" and "t = 0.000 s" in res.message
    assert ("attitude is NaN" if nan_name == "roll" else "velocity is NaN") in res.message


def test_a_model_that_raises_stops_the_run_and_keeps_the_record():
    plant = TiltingPlant(fail_at_s=0.003)
    res = run_direct(
        plant, EchoController(), SetpointSchedule((), ()), 10, record_interval_ms=1, progress=False
    )
    assert res.status == "model-error"
    assert res.message == "model raised at t = 0.003 s: ArithmeticError: boom"
    assert list(res["t_s"]) == [0.0, 0.001, 0.002, 0.003]
