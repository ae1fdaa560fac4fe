"""The CF2 platform constants the full-state controllers and the force/torque mixer read, per release and
propeller set (2023.11: power_distribution_quadrotor.c's parameters and physicalConstants.h; 2026.08:
platform_defaults_cf2.h with CONFIG_ENABLE_THRUST_BAT_COMPENSATED, which the default build sets).

2026.08 picks THRUST_MAX, THRUST2TORQUE and, for the thrust upgrade kit, CF_MASS by the propeller set
(the Kconfig choice CRAZYFLIE_21_PLUS / LEGACY_PROPELLERS / THRUST_UPGRADE_KIT); 2023.11 has one set.
The values are the C float literals (rounded to float32 where they are used).
"""

from __future__ import annotations

from .profiles import PROPELLERS

ARM_LENGTH = 0.046  # m, both releases (2023.11: the powerDist.armLength parameter's default)
# 2023.11's powerDistributionForceTorque: the quadratic pwm -> thrust fit and its own thrust-to-torque ratio
THRUST_TO_TORQUE_2023 = 0.005964552
PWM_TO_THRUST_A = 0.091492681
PWM_TO_THRUST_B = 0.067673604
# 2026.08: THRUST2TORQUE per propeller set (m)
THRUST2TORQUE = {
    "2.1+": 0.0069928948992470565,
    "legacy": 0.007350862856566459,
    "thrust-upgrade": 0.0051648627905205285,
}
CF_MASS_2023 = 0.027  # physicalConstants.h
CF_MASS_2026 = 0.029  # platform_defaults_cf2.h
CF_MASS_2026_THRUST_UPGRADE = 0.0325


def cf_mass(release: str, propellers: str) -> float:
    """CF_MASS (kg) as the release's build defines it for the propeller set."""
    if release == "2023.11":
        return CF_MASS_2023
    if propellers == "thrust-upgrade":
        return CF_MASS_2026_THRUST_UPGRADE
    return CF_MASS_2026


def thrust_max(propellers: str) -> float:
    """2026.08's THRUST_MAX (N per motor) of the propeller set."""
    return PROPELLERS[propellers][5]
