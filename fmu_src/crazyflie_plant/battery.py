"""Battery voltage models of the plant.

Sources: the paper's eq. (12), a 5th-order polynomial fit of V(t) from a full-discharge hover,
V = -2.555e-12 t^5 + 2.028e-9 t^4 - 6.315e-7 t^3 + 9.654e-5 t^2 - 0.008303 t + 3.706 (t in s), and the
double exponential V = 0.1299 e^(-0.08559 t) + 3.631 e^(-0.0004562 t) that the paper's Simulink run used
(docs/SEED_MODEL.md §5, §7.7). Both are functions of time only.

Every model has the same interface, `voltage(t, load_power)` plus `advance`/state hooks, so a load-dependent
model (open-circuit voltage of the state of charge minus current times internal resistance) can be added as
one more class: the plant already passes the rotors' shaft power and calls `advance` once per step.
"""

from __future__ import annotations

import math

# eq. (12), highest power first (Horner order)
POLY_COEFFS = (-2.555e-12, 2.028e-9, -6.315e-7, 9.654e-5, -0.008303, 3.706)
# the double exponential: a1 e^(-b1 t) + a2 e^(-b2 t)
DOUBLE_EXP = (0.1299, 0.08559, 3.631, 0.0004562)


class Battery:
    """Interface. `load_power` is the rotors' total shaft power in W (ignored by time-only models)."""

    uses_load = False  # a load-dependent model sets True, and the plant then computes the shaft power

    def voltage(self, t: float, load_power: float = 0.0) -> float:
        raise NotImplementedError

    def advance(self, t: float, h: float, load_power: float) -> None:
        """Integrate any internal state (charge drawn, polarisation) over [t, t+h). None here."""

    def get_state(self) -> object:
        return None

    def set_state(self, state: object) -> None:
        """Restore what get_state returned."""


class PolynomialBattery(Battery):
    """eq. (12). Fitted on the paper's discharge; it is used as given at every t."""

    def voltage(self, t: float, load_power: float = 0.0) -> float:
        c5, c4, c3, c2, c1, c0 = POLY_COEFFS
        return ((((c5 * t + c4) * t + c3) * t + c2) * t + c1) * t + c0


class DoubleExponentialBattery(Battery):
    """The double exponential of the paper's Simulink run."""

    def voltage(self, t: float, load_power: float = 0.0) -> float:
        a1, b1, a2, b2 = DOUBLE_EXP
        return a1 * math.exp(-b1 * t) + a2 * math.exp(-b2 * t)


class ConstantBattery(Battery):
    """No drain: a fixed voltage (tests, and users who want a stationary plant)."""

    def __init__(self, volts: float) -> None:
        self.volts = float(volts)

    def voltage(self, t: float, load_power: float = 0.0) -> float:
        return self.volts


def make_battery(model: str, v_constant: float) -> Battery:
    """The battery named by PlantParams.battery."""
    if model == "polynomial":
        return PolynomialBattery()
    if model == "double-exponential":
        return DoubleExponentialBattery()
    if model == "constant":
        return ConstantBattery(v_constant)
    raise ValueError(f"unknown battery model {model!r}")


class OcvIrBattery(PolynomialBattery):
    """Load-dependent pack: V = OCV(t) − I·R with I = P_elec / V and P_elec = P_shaft / η.

    V is the larger root of V² − OCV·V + R·P_elec = 0. eq. (12) is a discharge fit under a hover load, so the
    open-circuit voltage is eq. (12) plus the hover draw's drop, OCV(t) = V_eq12(t) + R·P_hover/V_nominal:
    a hover draw reproduces eq. (12) to first order. η = shaft power / electrical power in hover.
    """

    uses_load = True

    def __init__(self, r_internal: float, p_elec_hover: float, v_nominal: float, efficiency: float) -> None:
        self.r = float(r_internal)
        self.inv_eta = 1.0 / float(efficiency)
        self.hover_drop = self.r * float(p_elec_hover) / float(v_nominal)

    def voltage(self, t: float, load_power: float = 0.0) -> float:
        return ocv_ir_voltage(super().voltage(t), self.hover_drop, self.r, self.inv_eta, load_power)


def ocv_ir_voltage(v_eq12, hover_drop, r, inv_eta, load_power):  # noqa: ANN001, ANN201 - a kernel
    """OcvIrBattery's terminal voltage: OCV = eq. (12) + the hover drop, the larger root of
    V² − OCV·V + R·P/η = 0."""
    ocv = v_eq12 + hover_drop
    disc = ocv * ocv - 4.0 * r * load_power * inv_eta
    # beyond the pack's maximum power (disc < 0) the voltage collapses to OCV/2, the maximum-power point
    return 0.5 * (ocv + math.sqrt(disc)) if disc > 0.0 else 0.5 * ocv
