"""Physics of the plant model: hover, free fall, floor, torque-free rotation, signs of the motor moments."""

from __future__ import annotations

import math

import numpy as np
import pytest
from plant_support import INERTIA, K_T, MASS, RPM_OFFSET, RPM_PER_PWM, G, speed_from_pwm, wrench_from_geometry

# plant_support puts fmu_src on sys.path in a plain checkout, so it comes first
# isort: split
from crazyflie_plant import Plant, params_for_preset

DT = 1e-3


def _fly(
    plant: Plant, seconds: float, record: tuple[str, ...] = (), t0: float = 0.0
) -> dict[str, np.ndarray]:
    """Step the plant in 1 ms steps from t0 and record the named outputs after each step."""
    n = round(seconds / DT)
    out = {name: np.empty(n) for name in record}
    for k in range(n):
        plant.do_step(t0 + k * DT, DT)
        for name in record:
            out[name][k] = getattr(plant, name)
    return out


def test_hover_at_the_pwm_for_mg_stays_within_the_rounding_bound():
    plant = Plant(params_for_preset("paper-lag", battery="constant", v_constant=3.7, tau_motor=0.0, z0=0.5))
    # PWM whose eq. (13) speed gives 4 k_t ω² = m g at V = V_nominal, rounded to an integer count
    w_hover = math.sqrt(MASS * G / (4.0 * K_T))
    pwm = round((w_hover * 60.0 / (2.0 * math.pi) - RPM_OFFSET) / RPM_PER_PWM)
    residual_accel = 4.0 * K_T * speed_from_pwm(pwm) ** 2 / MASS - G
    seconds = 5.0
    bound = 0.5 * abs(residual_accel) * seconds**2
    plant.set_pwm(pwm, pwm, pwm, pwm)
    out = _fly(plant, seconds, ("x", "y", "z", "roll", "pitch", "yaw"))
    dz = np.abs(out["z"] - 0.5)
    assert bound < 1e-3
    assert dz.max() <= bound * (1 + 1e-6) + 1e-12
    assert dz.max() == pytest.approx(bound, rel=1e-6)  # the drift is the rounding residual, nothing else
    assert np.abs(out["x"]).max() < 1e-12 and np.abs(out["y"]).max() < 1e-12
    for angle in ("roll", "pitch", "yaw"):
        assert np.degrees(np.abs(out[angle])).max() < 0.01


def test_free_fall_follows_the_parabola_then_rests_on_the_floor():
    z0 = 2.0
    plant = Plant(params_for_preset("paper-lag", z0=z0))  # motors stop at PWM 0
    t_floor = math.sqrt(2.0 * z0 / G)
    out = _fly(plant, t_floor + 1.0, ("z", "vz", "x", "roll"))
    t = DT * np.arange(1, len(out["z"]) + 1)
    falling = t < t_floor
    assert np.abs(out["z"][falling] - (z0 - 0.5 * G * t[falling] ** 2)).max() < 1e-9
    assert np.abs(out["vz"][falling] + G * t[falling]).max() < 1e-9
    assert np.all(out["z"] >= 0.0)
    landed = t > t_floor + DT
    assert np.all(out["z"][landed] == 0.0) and np.all(out["vz"][landed] == 0.0)


def test_at_rest_on_the_floor_with_motors_off_nothing_moves():
    for preset in (
        "best",
        "literature",
        "paper-lag",
        "paper-text",
        "paper-simulink",
    ):  # paper presets: 4070 rpm at PWM 0
        plant = Plant(params_for_preset(preset))
        out = _fly(plant, 2.0, ("x", "y", "z", "vz", "roll", "pitch", "yaw", "p", "q", "r"))
        for name, values in out.items():
            assert np.all(values == 0.0), f"{preset}: {name} moved on the floor"


def test_takes_off_climbs_and_lands_without_going_through_the_floor():
    plant = Plant(params_for_preset("paper-lag"))
    plant.set_pwm(60000, 60000, 60000, 60000)
    up = _fly(plant, 0.5, ("z",))
    assert up["z"][-1] > 0.1
    plant.set_pwm(0, 0, 0, 0)
    down = _fly(plant, 2.0, ("z", "vz", "x", "y", "roll", "pitch"), t0=0.5)
    assert np.all(down["z"] >= 0.0)
    assert down["z"][-1] == 0.0
    last = slice(-500, None)  # the last 0.5 s: landed, still
    for name in ("z", "vz", "x", "y", "roll", "pitch"):
        assert np.ptp(down[name][last]) == 0.0, f"{name} jitters after landing"


def test_torque_free_spin_conserves_world_momentum_and_energy():
    w0 = np.array([2.0, -3.0, 5.0])  # rad/s, not along a principal axis of the full inertia matrix
    params = params_for_preset("paper-lag", g=0.0, ground=False, z0=1.0, p0=w0[0], q0=w0[1], r0=w0[2])
    plant = Plant(params)
    eigvecs = np.linalg.eigh(INERTIA)[1]
    assert np.abs(eigvecs.T @ w0 / np.linalg.norm(w0)).max() < 0.99

    def invariants() -> tuple[np.ndarray, float, float]:
        q = np.array([plant.qw, plant.qx, plant.qy, plant.qz])
        w = np.array([plant.p, plant.q, plant.r])
        w_, x, y, z = q
        rot = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w_ * z), 2 * (x * z + w_ * y)],
                [2 * (x * y + w_ * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w_ * x)],
                [2 * (x * z - w_ * y), 2 * (y * z + w_ * x), 1 - 2 * (x * x + y * y)],
            ]
        )
        return rot @ (INERTIA @ w), 0.5 * w @ INERTIA @ w, float(np.linalg.norm(q))

    l0, e0, _ = invariants()
    worst_l = worst_e = worst_norm = 0.0
    for k in range(10_000):
        plant.do_step(k * DT, DT)
        if k % 10 == 9:
            l1, e1, norm = invariants()
            worst_l = max(worst_l, np.linalg.norm(l1 - l0) / np.linalg.norm(l0))
            worst_e = max(worst_e, abs(e1 - e0) / e0)
            worst_norm = max(worst_norm, abs(norm - 1.0))
    # measured: momentum 5.0e-12, energy 2.1e-13 (RK4 at 1 ms over 10 s, renormalised quaternion)
    assert worst_l < 5e-11
    assert worst_e < 5e-12
    assert worst_norm < 1e-12
    # the spin really tumbles the body (rates change), so the test is not trivially satisfied
    assert np.linalg.norm(np.array([plant.p, plant.q, plant.r]) - w0) > 0.1


@pytest.mark.parametrize(
    ("motors", "axis"),
    [((3, 4), "roll"), ((2, 3), "pitch"), ((2, 4), "yaw")],
    ids=["M3+M4_roll", "M2+M3_pitch_nose_down", "M2+M4_yaw"],
)
def test_more_thrust_on_a_motor_pair_turns_the_way_the_geometry_says(motors, axis):
    base = 43000
    pwm = {i: base + (3000 if i in motors else 0) for i in range(1, 5)}
    _, torque = wrench_from_geometry({i: speed_from_pwm(v) for i, v in pwm.items()})
    expected_sign = {"roll": np.sign(torque[0]), "pitch": np.sign(torque[1]), "yaw": np.sign(torque[2])}
    assert expected_sign[axis] > 0  # the statement, checked against the geometry
    plant = Plant(params_for_preset("paper-lag", battery="constant", tau_motor=0.0, ground=False, z0=1.0))
    plant.set_pwm(*(pwm[i] for i in range(1, 5)))
    _fly(plant, 0.1)
    angles = {"roll": plant.roll, "pitch": plant.pitch, "yaw": plant.yaw}
    assert angles[axis] > 0.0
    others = [abs(v) for k, v in angles.items() if k != axis]
    assert max(others) < 0.5 * abs(angles[axis])
