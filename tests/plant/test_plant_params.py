"""Plant parameters, presets, battery models and the model's step/state contract."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from plant_support import INERTIA, K_Q, K_T, battery_poly, speed_from_pwm

# plant_support puts fmu_src on sys.path in a plain checkout, so it comes first
# isort: split
from crazyflie_plant import OUTPUT_NAMES, PRESETS, Plant, params_for_preset
from crazyflie_plant.params import FIELD_NAMES


def test_table_1_values_with_the_corrected_iyy():
    p = params_for_preset("paper-lag")
    assert (p.mass, p.d, p.k_t, p.k_q, p.g) == (0.032, 0.065, K_T, K_Q, 9.81)
    assert np.allclose(np.array(p.inertia()), INERTIA, rtol=1e-15, atol=0.0)
    assert p.iyy == 16.655602e-6


def test_presets_follow_the_design_table():
    sim, text, best = PRESETS["paper-simulink"], PRESETS["paper-text"], PRESETS["best"]
    assert (sim.battery, sim.motor_stops_at_zero, sim.tau_motor, sim.attitude) == (
        "double-exponential", False, 0.0, "seed-per-ms",
    )  # fmt: skip
    assert (text.battery, text.motor_stops_at_zero, text.tau_motor, text.attitude) == (
        "polynomial", False, 0.0, "quaternion-rk4",
    )  # fmt: skip
    assert best.battery == "polynomial" and best.motor_stops_at_zero and best.tau_motor > 0.0
    literature = PRESETS["literature"]
    assert (literature.thrust_map, literature.k_aero_xy, literature.thrust_to_torque) == (
        "cubic-legacy", 9.1785e-7, 0.007350862856566459,
    )  # fmt: skip
    # best = literature + the fitted values only
    fitted = {n for n in FIELD_NAMES if getattr(best, n) != getattr(literature, n)}
    assert fitted == {"drag_scale", "tau_motor", "j_rotor"}
    for p in PRESETS.values():
        assert (p.v_nominal, p.g, p.ground, p.x0, p.y0, p.z0, p.yaw0) == (3.7, 9.81, True, 0, 0, 0, 0)


def test_explicit_parameters_override_the_preset():
    p = params_for_preset("paper-text", mass=0.04, tau_motor=0.02)
    assert (p.mass, p.tau_motor, p.battery) == (0.04, 0.02, "polynomial")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"mass": 0.0}, "mass"),
        ({"mass": -1.0}, "mass"),
        ({"k_t": math.nan}, "k_t"),
        ({"ixy": 20e-6}, "positive definite"),
        ({"izz": 40e-6}, "triangle"),
        ({"battery": "lipo"}, "battery"),
        ({"attitude": "euler"}, "attitude"),
        ({"tau_motor": -0.1}, "tau_motor"),
        ({"z0": -0.1}, "below the ground"),
        ({"dt_max": 0.0}, "dt_max"),
        ({"nonsense": 1.0}, "nonsense"),
    ],
)
def test_bad_parameters_are_refused_with_a_message_naming_them(kwargs, message):
    with pytest.raises(ValueError, match=message):
        params_for_preset("paper-lag", **kwargs)


def test_unknown_preset_is_refused():
    with pytest.raises(ValueError, match="unknown plant preset 'paper'"):
        params_for_preset("paper")


@pytest.mark.parametrize(
    ("battery", "t", "expected"),
    [
        ("polynomial", 0.0, 3.706),
        ("polynomial", 120.0, battery_poly(120.0)),
        ("double-exponential", 0.0, 0.1299 + 3.631),
        ("double-exponential", 100.0, 0.1299 * math.exp(-8.559) + 3.631 * math.exp(-0.04562)),
        ("constant", 300.0, 3.9),
    ],
)
def test_battery_models_give_the_papers_voltages(battery, t, expected):
    plant = Plant(params_for_preset("paper-lag", battery=battery, v_constant=3.9))
    if t > 0:
        plant.do_step(0.0, t)
    assert plant.vbat == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(("stops", "expected_rpm"), [(True, 0.0), (False, 4070.3)])
def test_pwm_zero_stops_the_motor_or_gives_the_affine_speed(stops, expected_rpm):
    plant = Plant(
        params_for_preset("paper-lag", motor_stops_at_zero=stops, tau_motor=0.0, battery="constant")
    )
    plant.set_pwm(0, 0, 0, 0)
    plant.do_step(0.0, 1e-3)
    assert plant.omega1 * 60 / (2 * math.pi) == pytest.approx(expected_rpm, rel=1e-12, abs=1e-12)


def test_rotor_speed_scales_with_battery_voltage():
    plant = Plant(params_for_preset("paper-lag", tau_motor=0.0, battery="constant", v_constant=3.2))
    plant.set_pwm(30000, 40000, 50000, 60000)
    plant.do_step(0.0, 1e-3)
    speeds = [plant.omega1, plant.omega2, plant.omega3, plant.omega4]
    assert speeds == pytest.approx([speed_from_pwm(v, 3.2) for v in (30000, 40000, 50000, 60000)], rel=1e-14)


def test_motor_lag_approaches_the_static_speed_with_its_time_constant():
    tau = 0.05
    plant = Plant(params_for_preset("paper-lag", tau_motor=tau, battery="constant", v_constant=3.7))
    plant.set_pwm(40000, 40000, 40000, 40000)
    for k in range(50):
        plant.do_step(k * 1e-3, 1e-3)
    expected = speed_from_pwm(40000) * (1 - math.exp(-0.05 / tau))
    assert plant.omega1 == pytest.approx(expected, rel=1e-9)


def test_zero_length_step_changes_nothing_and_bad_steps_are_refused():
    plant = Plant(params_for_preset("paper-lag", z0=1.0))
    plant.set_pwm(50000, 50000, 50000, 50000)
    plant.do_step(0.0, 0.01)
    before = plant.get_state()
    plant.do_step(0.01, 0.0)
    assert plant.get_state() == before
    with pytest.raises(ValueError, match="negative"):
        plant.do_step(0.01, -1e-3)
    with pytest.raises(ValueError, match="finite"):
        plant.do_step(math.nan, 1e-3)
    with pytest.raises(ValueError, match="m3"):
        plant.set_pwm(0, 0, 70000, 0)
    with pytest.raises(ValueError, match="m1"):
        plant.set_pwm(math.nan, 0, 0, 0)


def test_a_long_step_equals_its_substeps():
    one = Plant(params_for_preset("paper-text", z0=1.0))
    many = Plant(params_for_preset("paper-text", z0=1.0))
    for plant in (one, many):
        plant.set_pwm(50000, 48000, 47000, 49000)
    one.do_step(0.0, 0.01)
    for k in range(10):
        many.do_step(k * 1e-3, 1e-3)
    assert abs(one.z - many.z) < 1e-12 and abs(one.roll - many.roll) < 1e-12


@pytest.mark.parametrize("preset", list(PRESETS))
def test_restored_state_continues_bit_for_bit(preset):
    plant = Plant(params_for_preset(preset))
    plant.set_pwm(60000, 58000, 61000, 59000)
    for k in range(300):
        plant.do_step(k * 1e-3, 1e-3)
    saved = pickle.dumps(plant.get_state())

    def continue_run() -> list[tuple[float, ...]]:
        rows = []
        for k in range(300, 600):
            plant.set_pwm(40000 + 10 * k, 41000, 42000, 43000)
            plant.do_step(k * 1e-3, 1e-3)
            rows.append(tuple(getattr(plant, n) for n in OUTPUT_NAMES))
        return rows

    first = continue_run()
    plant.set_state(pickle.loads(saved))
    assert continue_run() == first


def test_outputs_are_valid_after_reset():
    plant = Plant(params_for_preset("paper-lag", x0=1.0, y0=-2.0, z0=0.5, yaw0=0.3))
    assert (plant.x, plant.y, plant.z) == (1.0, -2.0, 0.5)
    assert plant.yaw == pytest.approx(0.3, abs=1e-15) and plant.roll == 0.0 and plant.pitch == 0.0
    assert plant.vbat == 3.706
    assert all(isinstance(getattr(plant, n), float) for n in OUTPUT_NAMES)


def test_seed_attitude_update_is_eq_2_with_the_end_of_millisecond_rate():
    """paper-simulink: q_k = q_(k-1) ⊗ [cos(|ω|Δt/2), sin(|ω|Δt/2) ω/|ω|] with ω at the end of the ms."""
    plant = Plant(params_for_preset("paper-simulink", g=0.0, ground=False, z0=1.0, p0=1.0, q0=-2.0, r0=4.0))
    q = (1.0, 0.0, 0.0, 0.0)
    dt = 1e-3
    for k in range(200):
        plant.do_step(k * dt, dt)
        p, qq, r = plant.p, plant.q, plant.r
        rate = math.sqrt(p * p + qq * qq + r * r)
        s = math.sin(0.5 * rate * dt) / rate
        e = (math.cos(0.5 * rate * dt), s * p, s * qq, s * r)
        a = q
        q = (
            a[0] * e[0] - a[1] * e[1] - a[2] * e[2] - a[3] * e[3],
            a[0] * e[1] + a[1] * e[0] + a[2] * e[3] - a[3] * e[2],
            a[0] * e[2] - a[1] * e[3] + a[2] * e[0] + a[3] * e[1],
            a[0] * e[3] + a[1] * e[2] - a[2] * e[1] + a[3] * e[0],
        )
        assert (plant.qw, plant.qx, plant.qy, plant.qz) == pytest.approx(q, abs=1e-14)
