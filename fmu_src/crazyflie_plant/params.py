"""Plant parameters of the Crazyflie 2.1 twin, their units and sources, and the named presets.

Sources:
- "Table 1": Table 1 of the paper "Development of a high-fidelity simulation environment for a Crazyflie2.1
  quadcopter", as used by its Simulink model (SEED_SIMULINK.md §3), with Iyy = 16.655602e-6 (the table
  misprints 16.55602e-6; the model files hold 16.655602e-6).
- "eq. (13)": the paper's PWM-to-rotor-speed map rpm = 0.2685·PWM + 4070.3, scaled by V/3.7.
- "eq. (12)" and the double exponential: the paper's battery models (battery.py).
- "identified": the motor time constant fitted to the paper's motor logs (tools/identify_motor_lag.py).
- Presets: DESIGN.md, "Plant presets".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

BATTERY_MODELS = ("polynomial", "double-exponential", "constant")
ATTITUDE_MODES = ("quaternion-rk4", "seed-per-ms")

# First-order motor time constant: joint fit to data/motor_pitch_oscillation_20s.csv (37 ms alone) and
# data/motor_step_test_0p5s.csv (95 ms alone); tools/identify_motor_lag.py, README.md "Motor time constant".
TAU_MOTOR_IDENTIFIED = 0.051


def _field(default: object, unit: str | None, source: str, doc: str) -> Any:
    """A PlantParams field with its FMI unit (None: not a Real), its source and a one-line description."""
    return field(default=default, metadata={"unit": unit, "source": source, "doc": doc})


@dataclass(frozen=True)
class PlantParams:
    """Every physical and numerical setting of the plant, SI units; each field holds its unit, source and
    description (PARAM_UNITS, PARAM_DOCS). The inertia entries are about the centre of mass in the body
    frame, the full 6-decimal matrix of the model files; the off-diagonal ones are the matrix entries as
    printed, not the products of inertia -∫xy dm."""

    mass: float = _field(0.032, "kg", "Table 1", "vehicle mass")
    g: float = _field(9.81, "m/s2", "DESIGN.md (9.81 in all presets)", "gravitational acceleration")
    d: float = _field(0.065, "m", "Table 1, SEED_SIMULINK.md §3", "adjacent-motor distance, moment arm d/2")
    k_t: float = _field(
        2.87993e-8, "N.s2/rad2", "Table 1 (3.1582e-10 N/rpm²)", "thrust coefficient F = k_t·ω²"
    )
    k_q: float = _field(
        7.23850e-10, "N.m.s2/rad2", "Table 1 (7.9379e-12 N·m/rpm²)", "drag-torque coefficient Q = k_q·ω²"
    )
    ixx: float = _field(
        16.57171e-6, "kg.m2", "Table 1", "inertia matrix entry I[0][0] about the centre of mass"
    )
    iyy: float = _field(
        16.655602e-6, "kg.m2", "model files (Table 1 misprints 16.55602e-6)", "inertia matrix entry I[1][1]"
    )
    izz: float = _field(29.261652e-6, "kg.m2", "Table 1", "inertia matrix entry I[2][2]")
    ixy: float = _field(0.830806e-6, "kg.m2", "Table 1", "inertia matrix entry I[0][1] = I[1][0]")
    ixz: float = _field(0.718277e-6, "kg.m2", "Table 1", "inertia matrix entry I[0][2] = I[2][0]")
    iyz: float = _field(1.800197e-6, "kg.m2", "Table 1", "inertia matrix entry I[1][2] = I[2][1]")
    rpm_per_pwm: float = _field(0.2685, "rpm", "eq. (13)", "slope of the PWM-to-speed map, rpm per PWM count")
    rpm_offset: float = _field(
        4070.3, "rpm", "eq. (13)", "offset of the PWM-to-speed map (its speed at PWM 0)"
    )
    v_nominal: float = _field(
        3.7, "V", "eq. (13), paper's run", "voltage divisor of the speed map, ω scales with V/v_nominal"
    )
    motor_stops_at_zero: bool = _field(
        True, None, "DESIGN.md", "true: PWM 0 stops the rotor; false: the affine map's 4070.3 rpm"
    )
    tau_motor: float = _field(
        TAU_MOTOR_IDENTIFIED,
        "s",
        "identified from the motor logs",
        "first-order rotor-speed time constant, 0 = static map",
    )
    j_rotor: float = _field(
        0.0,
        "kg.m2",
        "best: 2·k_q·ω_hover·tau_motor, the inertia the identified lag implies",
        "rotor+propeller inertia: reaction yaw torque of accelerating rotors (with tau_motor > 0)",
    )
    battery: str = _field(
        "polynomial",
        None,
        "",
        "battery model: polynomial (eq. 12), double-exponential (paper's run), constant",
    )
    v_constant: float = _field(3.7, "V", "", "voltage of the constant battery model")
    attitude: str = _field(
        "quaternion-rk4",
        None,
        "",
        "attitude update: quaternion-rk4 (accurate) or seed-per-ms (SEED_SIMULINK.md §7.6)",
    )
    ground: bool = _field(True, None, "DESIGN.md", "floor at z = 0; false only for free-flight tests")
    x0: float = _field(0.0, "m", "", "initial position x, world NWU")
    y0: float = _field(0.0, "m", "", "initial position y, world NWU")
    z0: float = _field(0.0, "m", "", "initial height z, world NWU (0 = on the floor)")
    yaw0: float = _field(0.0, "rad", "", "initial yaw (the vehicle starts level)")
    p0: float = _field(0.0, "rad/s", "", "initial body roll rate")
    q0: float = _field(0.0, "rad/s", "", "initial body pitch rate")
    r0: float = _field(0.0, "rad/s", "", "initial body yaw rate")
    dt_max: float = _field(
        1e-3, "s", "", "largest internal RK4 substep; a step of h uses ceil(h/dt_max) equal substeps"
    )
    # Start protocols of validation (harness/validation/start.py): the log's first velocity, and a pre-roll
    # flown before t = 0 during which the battery law is held at its t = 0 value (its clock starts at 0).
    vx0: float = _field(0.0, "m/s", "", "initial velocity x, world NWU (ignored on the floor)")
    vy0: float = _field(0.0, "m/s", "", "initial velocity y, world NWU (ignored on the floor)")
    vz0: float = _field(0.0, "m/s", "", "initial velocity z, world NWU (ignored on the floor)")
    battery_hold_before_zero: bool = _field(
        False, None, "", "true: at t < 0 (a pre-roll) the battery gives its t = 0 voltage"
    )

    def inertia(self) -> tuple[tuple[float, float, float], ...]:
        """The symmetric 3x3 inertia matrix, kg.m2."""
        return (
            (self.ixx, self.ixy, self.ixz),
            (self.ixy, self.iyy, self.iyz),
            (self.ixz, self.iyz, self.izz),
        )


PRESETS: dict[str, PlantParams] = {
    "paper-simulink": PlantParams(
        battery="double-exponential",
        motor_stops_at_zero=False,
        tau_motor=0.0,
        attitude="seed-per-ms",
    ),
    "paper-text": PlantParams(
        battery="polynomial",
        motor_stops_at_zero=False,
        tau_motor=0.0,
        attitude="quaternion-rk4",
    ),
    "best": PlantParams(j_rotor=0.0),  # j_rotor set below, from the lag
}


def rotor_inertia_from_lag(params: PlantParams) -> float:
    """The rotor inertia a purely mechanical lag implies: J·ω̇ = Q_motor − k_q·ω², linearised about hover
    (ω_h = sqrt(m·g / (4·k_t))), has the time constant τ = J / (2·k_q·ω_h), so J = 2·k_q·ω_h·τ."""
    omega_hover = math.sqrt(params.mass * params.g / (4.0 * params.k_t))
    return 2.0 * params.k_q * omega_hover * params.tau_motor


# best: the identified lag read as rotor inertia (1.22e-7 kg.m2); without its reaction torque the lagged
# plant flips under the 2023.11 controller at the validation flight's 130 s step
# (docs/investigations/best_motor_lag.md). Derived from tau_motor and Table 1, not fitted to any flight.
PRESETS["best"] = replace(PRESETS["best"], j_rotor=rotor_inertia_from_lag(PRESETS["best"]))

FIELD_NAMES = tuple(f.name for f in fields(PlantParams))
FIELD_TYPES = {f.name: type(getattr(PRESETS["best"], f.name)) for f in fields(PlantParams)}


def validate(params: PlantParams) -> PlantParams:
    """Raise ValueError naming the first problem found; return params unchanged otherwise."""
    for name in FIELD_NAMES:
        value = getattr(params, name)
        kind = FIELD_TYPES[name]
        if kind is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"plant parameter {name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"plant parameter {name} must be finite, got {value!r}")
        elif not isinstance(value, kind):
            raise ValueError(f"plant parameter {name} must be {kind.__name__}, got {value!r}")
    positive = ("mass", "d", "k_t", "v_nominal", "dt_max", "rpm_per_pwm")
    for name in positive:
        if getattr(params, name) <= 0.0:
            raise ValueError(f"plant parameter {name} must be > 0, got {getattr(params, name)!r}")
    for name in ("k_q", "g", "tau_motor", "rpm_offset", "j_rotor"):
        if getattr(params, name) < 0.0:
            raise ValueError(f"plant parameter {name} must be >= 0, got {getattr(params, name)!r}")
    if params.battery not in BATTERY_MODELS:
        choices = ", ".join(BATTERY_MODELS)
        raise ValueError(f"unknown battery model {params.battery!r}; choose one of {choices}")
    if params.battery == "constant" and params.v_constant <= 0.0:
        raise ValueError(f"plant parameter v_constant must be > 0, got {params.v_constant!r}")
    if params.attitude not in ATTITUDE_MODES:
        choices = ", ".join(ATTITUDE_MODES)
        raise ValueError(f"unknown attitude mode {params.attitude!r}; choose one of {choices}")
    if params.ground and params.z0 < 0.0:
        raise ValueError(f"initial height z0 = {params.z0!r} m is below the ground at z = 0")
    if params.j_rotor > 0.0 and params.attitude != "quaternion-rk4":
        raise ValueError("plant parameter j_rotor > 0 needs attitude = quaternion-rk4 (the seed has no J_m)")
    _check_inertia(params)
    return params


def _check_inertia(params: PlantParams) -> None:
    # Sylvester's criterion: all leading principal minors positive <=> symmetric positive definite
    # (symmetry holds by construction: each off-diagonal entry is one parameter).
    (a, b, c), (_, e, f), (_, _, i) = params.inertia()
    m1 = a
    m2 = a * e - b * b
    m3 = a * (e * i - f * f) - b * (b * i - f * c) + c * (b * f - e * c)
    if not (m1 > 0.0 and m2 > 0.0 and m3 > 0.0):
        raise ValueError(
            "inertia matrix (ixx, iyy, izz, ixy, ixz, iyz) is not positive definite: leading minors "
            f"{m1:.6g}, {m2:.6g}, {m3:.6g}"
        )
    # A rigid body's principal moments obey the triangle inequality; a violation means a typo.
    # Checked on the diagonal, which is necessary for a physical tensor in any frame.
    if a > e + i or e > a + i or i > a + e:
        raise ValueError("inertia matrix violates the triangle inequality ixx <= iyy + izz (and cyclic)")


def params_for_preset(name: str = "best", **overrides: object) -> PlantParams:
    """The parameters of the named preset, with the given fields overridden, validated."""
    if name not in PRESETS:
        raise ValueError(f"unknown plant preset {name!r}; choose one of {', '.join(PRESETS)}")
    unknown = sorted(set(overrides) - set(FIELD_NAMES))
    if unknown:
        raise ValueError(f"unknown plant parameter(s): {', '.join(unknown)}")
    coerced = {}
    for key, value in overrides.items():
        if FIELD_TYPES[key] is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        coerced[key] = value
    return validate(replace(PRESETS[name], **coerced))


# Derived from the fields: the FMU variables' descriptions (meaning; source) and units.
PARAM_DOCS: dict[str, str] = {
    f.name: f.metadata["doc"] + (f"; {f.metadata['source']}" if f.metadata["source"] else "")
    for f in fields(PlantParams)
}
PARAM_UNITS: dict[str, str] = {f.name: f.metadata["unit"] for f in fields(PlantParams) if f.metadata["unit"]}
