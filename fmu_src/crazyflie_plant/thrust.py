"""The PWM-to-rotor-speed maps of the plant: the paper's eq. (13) and Bitcraze's measured cubic thrust map.

eq. (13): rpm = 0.2685·PWM + 4070.3 at V_nominal, ω scaling with V/V_nominal (rotors.py, params.py).
cubic (platform_defaults_cf2.h, firmware release 2025.09 on): the thrust of one motor in N is
T = c0 + c1·u + c2·u² + c3·u³ with the motor voltage u = PWM/65535·V_bat. From 2025.09 the firmware's battery
compensation solves that cubic for u and outputs PWM = 65535·u/V_bat, so the forward map above is the model
the firmware itself assumes. The plant keeps the rotor speed as its state: ω_ss = sqrt(T/k_t), so the motor
lag, the yaw torque and the rotor drag act on ω as with eq. (13). Negative thrust (u below the cubic's root,
about 0.33 V) is clamped to a stopped rotor.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from .params import PlantParams
from .rotors import RPM_TO_RAD_S

# c0..c3 in N, N/V, N/V², N/V³; the same numbers as crazyflie_twin's propeller profiles (the controller's
# battery compensation), kept here too because the plant FMU ships without the controller's package.
CUBIC_THRUST: dict[str, tuple[float, float, float, float]] = {
    "cubic-legacy": (-0.014830744918356092, 0.04724465241828281, -0.01847364358025878, 0.005960923942142),
    "cubic-2.1+": (-0.02476537915958403, 0.06523793527519485, -0.026792504967750107, 0.006776789303971145),
}
PWM_FULL_SCALE = 65535.0


def cubic_thrust(map_name: str, u: float) -> float:
    """Thrust of one motor in N at motor voltage u (V), clamped at 0."""
    c0, c1, c2, c3 = CUBIC_THRUST[map_name]
    f = c0 + u * (c1 + u * (c2 + u * c3))
    return f if f > 0.0 else 0.0


def eq13_speed(pwm, v, slope, offset, gain, stops):  # noqa: ANN001, ANN201 - a kernel
    """eq. (13)'s ω_ss at voltage v; gain = RPM_TO_RAD_S / V_nominal; a stopped motor at PWM 0 if stops."""
    return 0.0 if stops and pwm <= 0 else (slope * pwm + offset) * gain * v


def cubic_speed(pwm, v, c0, c1, c2, c3, inv_kt, inv_full):  # noqa: ANN001, ANN201 - a kernel
    """The cubic map's ω_ss = sqrt(T/k_t) at voltage v, 0 where T <= 0."""
    u = pwm * inv_full * v
    f = c0 + u * (c1 + u * (c2 + u * c3))
    return math.sqrt(f * inv_kt) if f > 0.0 else 0.0


def steady_speed(params: PlantParams) -> Callable[[float, float], float]:
    """ω_ss(pwm, V) in rad/s for one motor, for the params' thrust_map (the kernels above, bound)."""
    if params.thrust_map == "eq13":
        slope, offset, stops = params.rpm_per_pwm, params.rpm_offset, params.motor_stops_at_zero
        gain = RPM_TO_RAD_S / params.v_nominal

        def eq13(pwm: float, v: float) -> float:
            return eq13_speed(pwm, v, slope, offset, gain, stops)

        return eq13
    c0, c1, c2, c3 = CUBIC_THRUST[params.thrust_map]
    inv_kt, inv_full = 1.0 / params.k_t, 1.0 / PWM_FULL_SCALE

    def cubic(pwm: float, v: float) -> float:
        return cubic_speed(pwm, v, c0, c1, c2, c3, inv_kt, inv_full)

    return cubic
