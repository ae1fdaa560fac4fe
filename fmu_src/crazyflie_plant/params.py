"""Plant parameters of the Crazyflie 2.1 twin, their units and sources, and the named presets.

Sources:
- "Table 1": Table 1 of the paper "Development of a high-fidelity simulation environment for a Crazyflie2.1
  quadcopter", as used by its Simulink model (docs/SEED_MODEL.md §3), with Iyy = 16.655602e-6 (the table
  misprints 16.55602e-6; the model files hold 16.655602e-6).
- "eq. (13)": the paper's PWM-to-rotor-speed map rpm = 0.2685·PWM + 4070.3, scaled by V/3.7.
- "eq. (12)" and the double exponential: the paper's battery models (battery.py).
- "identified": the motor time constant fitted to the paper's motor logs (tools/identify_motor_lag.py).
- "Förster 2015": J. Förster, "System Identification of the Crazyflie 2.0 Nano Quadrocopter", ETH Zürich
  (2015), the rotor-drag matrix K_aero (the values gym-pybullet-drones and RotorPy carry).
- "platform_defaults_cf2.h": the Crazyflie firmware's thrust model from release 2025.09 on, thrust per motor
  a cubic in the motor voltage u = PWM/65535·V_bat, and the thrust-to-torque ratio, for the legacy (original
  2.1) and the 2.1+ propellers (thrust.py).
- "Bitcraze 2015": Bitcraze's PWM-to-thrust bench table (current, voltage, thrust, rpm), which bounds the
  hover electrical power and the pack's internal resistance.
- "cfsim identify": fitted to the paper's validation flight by `cfsim identify` (harness/identify; the fit,
  its standard errors and cross-validation are in crazyflie_plant/README.md, "Identified parameters").
- Presets: docs/ARCHITECTURE.md, "Plant presets".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

BATTERY_MODELS = ("polynomial", "double-exponential", "constant", "ocv-ir")
THRUST_MAPS = ("eq13", "cubic-legacy", "cubic-2.1+")
ATTITUDE_MODES = ("quaternion-rk4", "seed-per-ms")

# First-order motor time constant: joint fit to data/motor_pitch_oscillation_20s.csv (37 ms alone) and
# data/motor_step_test_0p5s.csv (95 ms alone); tools/identify_motor_lag.py, README.md "Motor time constant".
TAU_MOTOR_IDENTIFIED = 0.051

# Förster 2015: rotor drag F_body = -(Σ|ω_i|)·diag(K_xy, K_xy, K_z)·v_body, N·s/m per rad/s of rotor speed.
K_AERO_XY_FORSTER = 9.1785e-7
K_AERO_Z_FORSTER = 10.311e-7
# Parasitic drag area C_d·A of the body: a first-principles estimate.
CDA_ESTIMATE = 1.4e-3
# platform_defaults_cf2.h THRUST2TORQUE, legacy propellers (the paper's flight, 2024-06, predates 2.1+).
THRUST_TO_TORQUE_LEGACY = 0.007350862856566459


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
    g: float = _field(
        9.81, "m/s2", "docs/ARCHITECTURE.md (9.81 in all presets)", "gravitational acceleration"
    )
    d: float = _field(0.065, "m", "Table 1, docs/SEED_MODEL.md §3", "adjacent-motor distance, moment arm d/2")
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
        True, None, "docs/ARCHITECTURE.md", "true: PWM 0 stops the rotor; false: the affine map's 4070.3 rpm"
    )
    tau_motor: float = _field(
        TAU_MOTOR_IDENTIFIED,
        "s",
        "identified from the motor logs (best: cfsim identify on the validation flight)",
        "first-order rotor-speed time constant, 0 = static map",
    )
    j_rotor: float = _field(
        0.0,
        "kg.m2",
        "paper-lag, literature, best: 2·κ·ω_hover·tau_motor, the inertia the lag implies",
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
        "attitude update: quaternion-rk4 (accurate) or seed-per-ms (docs/SEED_MODEL.md §7.6)",
    )
    ground: bool = _field(
        True, None, "docs/ARCHITECTURE.md", "floor at z = 0; false only for free-flight tests"
    )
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
    # --- plant effects (effects.py). Each off value below leaves the plant bit-identical to the paper's.
    k_aero_xy: float = _field(
        0.0, "kg/rad", "Förster 2015: 9.1785e-7", "rotor drag per rad/s of Σ|ω_i| along body x and y, 0 = off"
    )
    k_aero_z: float = _field(
        0.0, "kg/rad", "Förster 2015: 10.311e-7", "rotor drag per rad/s of Σ|ω_i| along body z, 0 = off"
    )
    drag_scale: float = _field(
        1.0, "1", "", "multiplier of k_aero_xy and k_aero_z (the quantity cfsim identify fits)"
    )
    cda: float = _field(
        0.0,
        "m2",
        "first-principles estimate: 1.4e-3",
        "parasitic body drag area C_d·A, F = -½ρ·C_dA·|v|·v, 0 = off",
    )
    rho_air: float = _field(1.225, "kg/m3", "ISA sea level", "air density of the parasitic drag")
    thrust_map: str = _field(
        "eq13",
        None,
        "eq. (13); platform_defaults_cf2.h",
        "PWM-to-thrust map: eq13 (paper), cubic-legacy or cubic-2.1+ (Bitcraze, thrust cubic in PWM/65535·V)",
    )
    thrust_to_torque: float = _field(
        0.0,
        "m",
        "platform_defaults_cf2.h: 0.00735 (legacy)",
        "yaw torque per thrust, Q_i = r·T_i; 0 = the paper's Q_i = k_q·ω_i²",
    )
    thrust_scale_1: float = _field(1.0, "1", "", "thrust multiplier of M1 (imbalance)")
    thrust_scale_2: float = _field(1.0, "1", "", "thrust multiplier of M2 (imbalance)")
    thrust_scale_3: float = _field(1.0, "1", "", "thrust multiplier of M3 (imbalance)")
    thrust_scale_4: float = _field(1.0, "1", "", "thrust multiplier of M4 (imbalance)")
    torque_scale_1: float = _field(1.0, "1", "", "drag-torque multiplier of M1 (imbalance)")
    torque_scale_2: float = _field(1.0, "1", "", "drag-torque multiplier of M2 (imbalance)")
    torque_scale_3: float = _field(1.0, "1", "", "drag-torque multiplier of M3 (imbalance)")
    torque_scale_4: float = _field(1.0, "1", "", "drag-torque multiplier of M4 (imbalance)")
    torque_offset_x: float = _field(0.0, "N.m", "", "constant body roll torque (CoG offset, imbalance)")
    torque_offset_y: float = _field(0.0, "N.m", "", "constant body pitch torque (CoG offset, imbalance)")
    torque_offset_z: float = _field(0.0, "N.m", "", "constant body yaw torque (rotor imbalance)")
    motor_delay: float = _field(
        0.0, "s", "", "transport delay of the PWM commands, whole communication steps (1 ms), 0 = off"
    )
    r_internal: float = _field(
        0.16, "Ohm", "Bitcraze 2015", "internal resistance of the ocv-ir battery, V = OCV - I·R"
    )
    p_elec_hover: float = _field(
        8.7,
        "W",
        "Bitcraze 2015",
        "electrical power in hover: sets the motor efficiency and the ocv-ir battery's OCV",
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


def torque_coefficient(params: PlantParams) -> float:
    """κ of the yaw drag torque Q_i = κ·ω_i², N.m.s2/rad2: r·k_t with a thrust-to-torque ratio, else k_q."""
    return params.thrust_to_torque * params.k_t if params.thrust_to_torque > 0.0 else params.k_q


def rotor_inertia_from_lag(params: PlantParams) -> float:
    """The rotor inertia a purely mechanical lag implies: J·ω̇ = Q_motor − κ·ω², linearised about hover
    (ω_h = sqrt(m·g / (4·k_t))), has the time constant τ = J / (2·κ·ω_h), so J = 2·κ·ω_h·τ, with the active
    yaw-torque coefficient κ (torque_coefficient)."""
    omega_hover = math.sqrt(params.mass * params.g / (4.0 * params.k_t))
    return 2.0 * torque_coefficient(params) * omega_hover * params.tau_motor


def _with_consistent_inertia(params: PlantParams) -> PlantParams:
    return replace(params, j_rotor=rotor_inertia_from_lag(params))


PAPER_TEXT = PlantParams(
    battery="polynomial", motor_stops_at_zero=False, tau_motor=0.0, attitude="quaternion-rk4"
)
# literature: every plant effect at its published value, nothing fitted to a flight.
LITERATURE = _with_consistent_inertia(
    PlantParams(
        k_aero_xy=K_AERO_XY_FORSTER,
        k_aero_z=K_AERO_Z_FORSTER,
        cda=CDA_ESTIMATE,
        thrust_map="cubic-legacy",
        thrust_to_torque=THRUST_TO_TORQUE_LEGACY,
    )
)
# best: literature plus what `cfsim identify` fitted on the paper's validation flight (all 230 s, the paper's
# cold start, controller 2023.11): drag_scale 2.570 ± 0.125 and tau_motor 71.2 ± 3.0 ms (standard errors
# inflated for the residual's autocorrelation), time-split folds 2.677 / 2.474 and 70.3 / 71.6 ms. J follows
# from the fitted lag. thrust_to_torque stays Bitcraze's: it trades off with a yaw-torque offset (corr 0.99).
# crazyflie_plant/README.md, "Identified parameters" (the command, the RMSEs, the cross-validation).
BEST_FITTED = {"drag_scale": 2.5701, "tau_motor": 0.071196}

PRESETS: dict[str, PlantParams] = {
    "paper-simulink": PlantParams(
        battery="double-exponential",
        motor_stops_at_zero=False,
        tau_motor=0.0,
        attitude="seed-per-ms",
    ),
    "paper-text": PAPER_TEXT,
    "literature": LITERATURE,
    "best": _with_consistent_inertia(replace(LITERATURE, **BEST_FITTED)),
    # the project's previous best: the paper's plant with the identified 51 ms rotor lag and
    # the rotor inertia it implies (1.22e-7 kg.m2); without that inertia's reaction torque the lagged plant
    # flips under the 2023.11 controller at the validation flight's 130 s step
    # (docs/investigations/best_motor_lag.md). Derived from tau_motor and Table 1, not fitted to any flight.
    "paper-lag": _with_consistent_inertia(PlantParams()),
}

# The preset an FMU built by `cfsim build --params` starts from (fitted.py, written by the build), else best.
try:
    from .fitted import FITTED_BASE, FITTED_VALUES  # type: ignore[import-not-found]
except ImportError:  # the source tree and plain builds ship no fitted values
    DEFAULT_PRESET = "best"
else:
    PRESETS["fitted"] = replace(PRESETS[FITTED_BASE], **FITTED_VALUES)
    DEFAULT_PRESET = "fitted"

FIELD_NAMES = tuple(f.name for f in fields(PlantParams))
FIELD_TYPES = {f.name: type(getattr(PRESETS["best"], f.name)) for f in fields(PlantParams)}
# The effects that need the generic stage derivative (effects.py) when not at these values.
EFFECTS_OFF = {
    name: getattr(PlantParams(), name)
    for name in FIELD_NAMES[FIELD_NAMES.index("k_aero_xy") : FIELD_NAMES.index("motor_delay") + 1]
}


def effects_on(params: PlantParams) -> bool:
    """True if any plant effect is on (then the plant runs the generic path, effects.py)."""
    return params.battery == "ocv-ir" or any(getattr(params, n) != v for n, v in EFFECTS_OFF.items())


# The physical ranges validate() enforces (cfsim identify keeps its fits inside them as well).
POSITIVE_FIELDS = ("mass", "d", "k_t", "v_nominal", "dt_max", "rpm_per_pwm")
NONNEGATIVE_FIELDS = (
    "k_q", "g", "tau_motor", "rpm_offset", "j_rotor", "k_aero_xy", "k_aero_z", "drag_scale", "cda", "rho_air",
    "thrust_to_torque", "motor_delay", "r_internal",
    *(f"{kind}_scale_{i}" for kind in ("thrust", "torque") for i in range(1, 5)),
)  # fmt: skip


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
    for name in POSITIVE_FIELDS:
        if getattr(params, name) <= 0.0:
            raise ValueError(f"plant parameter {name} must be > 0, got {getattr(params, name)!r}")
    for name in NONNEGATIVE_FIELDS:
        if getattr(params, name) < 0.0:
            raise ValueError(f"plant parameter {name} must be >= 0, got {getattr(params, name)!r}")
    if params.battery not in BATTERY_MODELS:
        choices = ", ".join(BATTERY_MODELS)
        raise ValueError(f"unknown battery model {params.battery!r}; choose one of {choices}")
    if params.battery == "constant" and params.v_constant <= 0.0:
        raise ValueError(f"plant parameter v_constant must be > 0, got {params.v_constant!r}")
    if params.thrust_map not in THRUST_MAPS:
        raise ValueError(f"unknown thrust map {params.thrust_map!r}; choose one of {', '.join(THRUST_MAPS)}")
    if params.p_elec_hover <= 0.0:
        raise ValueError(f"plant parameter p_elec_hover must be > 0, got {params.p_elec_hover!r}")
    if abs(params.motor_delay * 1000.0 - round(params.motor_delay * 1000.0)) > 1e-9:
        raise ValueError(
            f"plant parameter motor_delay = {params.motor_delay!r} s is not a whole number of ms"
        )
    if effects_on(params) and params.attitude != "quaternion-rk4":
        raise ValueError("the plant effects (drag, thrust map, imbalance, delay, ocv-ir) need quaternion-rk4")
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
