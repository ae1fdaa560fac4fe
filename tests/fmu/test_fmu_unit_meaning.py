"""Units checked for meaning: each Real's declared unit, through its BaseUnit exponents and factor, against
the physical quantity the variable carries (issue 13, item 7).

The expected quantities are physics, written here from the variables' meaning (docs/ARCHITECTURE.md: position
in m,
attitude in rad, body rates and rotor speeds as angular velocities, thrust k_t·ω² in N, torque k_q·ω² in
N·m), not read from the io tables that declare the units. A unit whose dimension is right but whose factor
is not (rpm for a value held in rad/s) is caught by a value: in hover the four rotors carry the weight,
4·k_t·ω² = m·g (thrust eq. (13) of the paper's model), so ω in rad/s is known.
"""

from __future__ import annotations

import math

import pytest
from fmpy import read_model_description

from harness.run import run_flight

DIMS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
ONE: dict[str, int] = {}
LENGTH = {"m": 1}
VELOCITY = {"m": 1, "s": -1}
ACCELERATION = {"m": 1, "s": -2}
ANGLE = {"rad": 1}
ANGULAR_VELOCITY = {"rad": 1, "s": -1}
VOLTAGE = {"kg": 1, "m": 2, "s": -3, "A": -1}
MASS = {"kg": 1}
INERTIA = {"kg": 1, "m": 2}
TIME = {"s": 1}
QUANTITY = {
    **dict.fromkeys(("x", "y", "z", "x_sp", "y_sp", "z_sp", "x0", "y0", "z0", "d"), LENGTH),
    **dict.fromkeys(
        (
            "vx",
            "vy",
            "vz",
            "vx0",
            "vy0",
            "vz0",
            "posCtlPid.xVelMax",
            "posCtlPid.yVelMax",
            "posCtlPid.zVelMax",
        ),
        VELOCITY,
    ),
    "g": ACCELERATION,
    **dict.fromkeys(("qw", "qx", "qy", "qz", "cmd_thrust"), ONE),
    **dict.fromkeys(
        ("roll", "pitch", "yaw", "yaw_sp", "yaw0", "posCtlPid.rLimit", "posCtlPid.pLimit"), ANGLE
    ),
    **dict.fromkeys(("att_sp_roll", "att_sp_pitch", "att_sp_yaw"), ANGLE),
    **dict.fromkeys(
        ("p", "q", "r", "p0", "q0", "r0", "rate_sp_roll", "rate_sp_pitch", "rate_sp_yaw"), ANGULAR_VELOCITY
    ),  # fmt: skip
    # rotor speed, and the affine PWM -> rotor speed map's slope (per PWM count) and offset
    **dict.fromkeys(("omega1", "omega2", "omega3", "omega4", "rpm_per_pwm", "rpm_offset"), ANGULAR_VELOCITY),
    **dict.fromkeys(("vbat", "v_nominal", "v_constant"), VOLTAGE),
    "mass": MASS,
    "ctrlMel.mass": MASS,
    **dict.fromkeys(("ctrlAtt.tau_xy", "ctrlAtt.tau_z", "ctrlAtt.tau_rp"), TIME),
    # the plant effects (crazyflie_plant/effects.py): rotor drag per rad/s of rotor speed per m/s of airspeed,
    # drag area, air density, yaw torque per thrust, imbalance torques, delay, battery resistance and power
    **dict.fromkeys(("k_aero_xy", "k_aero_z"), {"kg": 1, "rad": -1}),
    "cda": {"m": 2},
    "rho_air": {"kg": 1, "m": -3},
    "thrust_to_torque": LENGTH,
    **dict.fromkeys(("torque_offset_x", "torque_offset_y", "torque_offset_z"), {"kg": 1, "m": 2, "s": -2}),
    "motor_delay": TIME,
    "r_internal": {"kg": 1, "m": 2, "s": -3, "A": -2},
    "p_elec_hover": {"kg": 1, "m": 2, "s": -3},
    **dict.fromkeys(
        ("drag_scale", *(f"{k}_scale_{i}" for k in ("thrust", "torque") for i in range(1, 5))), ONE
    ),
    **dict.fromkeys(("ixx", "iyy", "izz", "ixy", "ixz", "iyz", "j_rotor"), INERTIA),
    **dict.fromkeys(("tau_motor", "dt_max"), TIME),
    "k_t": {"kg": 1, "m": 1, "rad": -2},  # N per (rad/s)^2
    "k_q": {"kg": 1, "m": 2, "rad": -2},  # N·m per (rad/s)^2
}


def _firmware_gain(name: str) -> bool:
    # the firmware's PID gains and filter settings are plain numbers in its own parameter system
    return (
        name.startswith(("pid_attitude.", "pid_rate.", "posCtlPid.", "velCtlPid.", "ctrlMel.", "ctrlAtt."))
        and name not in QUANTITY
    )


def _dimension(unit) -> dict[str, int]:
    base = unit.baseUnit
    dims = {d: int(getattr(base, d)) for d in DIMS if base is not None and getattr(base, d)}
    return dims


@pytest.mark.parametrize("fmu", ["plant_fmu", "controller_fmu"])
def test_every_real_unit_has_the_dimension_of_its_quantity(request, fmu):
    md = read_model_description(str(request.getfixturevalue(fmu)))
    units = {u.name: u for u in md.unitDefinitions}
    wrong = []
    for v in md.modelVariables:
        if v.type != "Real":
            continue
        expected = ONE if _firmware_gain(v.name) else QUANTITY.get(v.name)
        assert expected is not None, f"no expected quantity for {v.name}: add it to QUANTITY from its meaning"
        got = _dimension(units[v.unit])
        if got != expected:
            wrong.append(f"{v.name} [{v.unit}]: {got} != {expected}")
    assert not wrong, wrong


def test_hover_rotor_speed_in_si_is_what_carries_the_weight(plant_fmu, controller_fmu):
    result = run_flight(plant_fmu, controller_fmu, duration_s=4.0, progress=False)
    assert result.ok, result.message
    md = read_model_description(str(plant_fmu))
    units = {u.name: u for u in md.unitDefinitions}
    var = {v.name: v for v in md.modelVariables}
    p = result.meta["plant_effective"]
    omega_hover = math.sqrt(p["mass"] * p["g"] / (4.0 * p["k_t"]))  # rad/s
    for name in ("omega1", "omega2", "omega3", "omega4"):
        unit = units[var[name].unit]
        factor = unit.baseUnit.factor if unit.baseUnit is not None else 1.0
        si = float(result[name][-50:].mean()) * factor  # the last 0.5 s of a settled hover at 0.5 m
        # the rotors differ by the yaw trim only: within 2 % of the weight-carrying speed
        assert si == pytest.approx(omega_hover, rel=0.02), (name, si, omega_hover)
