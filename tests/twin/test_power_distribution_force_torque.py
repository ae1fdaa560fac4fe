"""powerDistributionForceTorque against physics: the four rotor forces the commands stand for add up to
thrustSi and give back the torques through the quad-X geometry (crazyflie_plant.rotors.ROTORS, moment arm
ARM_LENGTH / sqrt(2)) and the thrust-to-torque ratio; a negative force is clipped to 0.

The force a command stands for is each release's own thrust model, from its firmware source: 2026.08
F = cmd / 65535 * THRUST_MAX (the cubic battery compensation then produces that thrust); 2023.11 the fit
F = A p^2 + B p with p = cmd / 65535 (power_distribution_quadrotor.c's pwmToThrustA/B)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from crazyflie_plant.rotors import ROTORS
from crazyflie_twin.controller_arrays import (
    CTRL_THRUST_SI,
    CTRL_TORQUE_X,
    CTRL_TORQUE_Y,
    CTRL_TORQUE_Z,
    make_control,
)
from crazyflie_twin.power_distribution_force_torque import (
    INT32_MIN,
    f32_to_int32,
    force_torque_constants,
    power_distribution_force_torque,
)

ARM = 0.046 / math.sqrt(2.0)  # m: each rotor's distance from the x and y axes
# (release, propellers, THRUST2TORQUE of that build, command -> force)
BUILDS = [
    ("2026.08", "2.1+", 0.0069928948992470565, lambda c: c / 65535 * 0.12),
    ("2026.08", "legacy", 0.007350862856566459, lambda c: c / 65535 * 0.12),
    ("2026.08", "thrust-upgrade", 0.0051648627905205285, lambda c: c / 65535 * 0.18),
    ("2023.11", "2.1+", 0.005964552, lambda c: 0.091492681 * (c / 65535) ** 2 + 0.067673604 * (c / 65535)),
]


def mix(release: str, propellers: str, thrust: float, tx: float, ty: float, tz: float) -> np.ndarray:
    control = make_control()
    control[CTRL_THRUST_SI], control[CTRL_TORQUE_X] = thrust, tx
    control[CTRL_TORQUE_Y], control[CTRL_TORQUE_Z] = ty, tz
    out = np.zeros(4, dtype=np.int64)
    power_distribution_force_torque(force_torque_constants(release, propellers), control, out)
    return out


def wrench(forces: list[float], thrust_to_torque: float) -> tuple[float, float, float, float]:
    """Total thrust and body torques of four rotor forces: tau = r x F, drag torque against the spin."""
    total = sum(forces)
    tx = sum(r.y * ARM * f for r, f in zip(ROTORS, forces, strict=True))
    ty = sum(-r.x * ARM * f for r, f in zip(ROTORS, forces, strict=True))
    tz = sum(-r.spin * thrust_to_torque * f for r, f in zip(ROTORS, forces, strict=True))
    return total, tx, ty, tz


@pytest.mark.parametrize(("release", "propellers", "k_torque", "force_of"), BUILDS)
@pytest.mark.parametrize(
    "request_",
    [(0.32, 0.0, 0.0, 0.0), (0.30, 2e-4, 0.0, 0.0), (0.30, 0.0, -3e-4, 0.0), (0.28, 0.0, 0.0, 1e-4),
     (0.35, -1.5e-4, 2.5e-4, -0.8e-4)],
)  # fmt: skip
def test_the_forces_add_up_to_the_thrust_and_give_back_the_torques(
    release: str,
    propellers: str,
    k_torque: float,
    force_of,
    request_: tuple,  # noqa: ANN001
) -> None:
    cmds = mix(release, propellers, *request_)
    forces = [force_of(int(c)) for c in cmds]
    assert min(forces) > 0.0
    total, tx, ty, tz = wrench(forces, k_torque)
    # the int32 store truncates each command by < 1 count: < 3e-6 N per motor for these thrust models
    df = 3e-6
    assert total == pytest.approx(request_[0], abs=4 * df)
    assert tx == pytest.approx(request_[1], abs=4 * ARM * df)
    assert ty == pytest.approx(request_[2], abs=4 * ARM * df)
    assert tz == pytest.approx(request_[3], abs=4 * k_torque * df)


@pytest.mark.parametrize(("release", "propellers", "k_torque", "force_of"), BUILDS)
def test_a_negative_force_is_clipped_to_zero(release: str, propellers: str, k_torque, force_of) -> None:  # noqa: ANN001
    # a roll torque larger than the thrust can carry: the two right motors (y < 0) would need negative forces
    cmds = mix(release, propellers, 0.1, 5e-3, 0.0, 0.0)
    right = [i for i, r in enumerate(ROTORS) if r.y < 0]
    left = [i for i, r in enumerate(ROTORS) if r.y > 0]
    assert all(cmds[i] == 0 for i in right)
    # the left motors keep their own share: thrust/4 + tx / (4 arm)
    for i in left:
        assert force_of(int(cmds[i])) == pytest.approx(0.1 / 4 + 5e-3 / (4 * ARM), abs=3e-6)


def test_nan_torque_gives_the_x86_int32_conversion_of_nan() -> None:
    cmds = mix("2026.08", "2.1+", 0.3, float("nan"), 0.0, 0.0)
    assert list(cmds) == [INT32_MIN] * 4


@pytest.mark.parametrize(
    ("value", "expected"),
    [(float("nan"), INT32_MIN), (float("inf"), INT32_MIN), (float("-inf"), INT32_MIN), (32000.5, 32000),
     (-32000.5, -32000), (-0.0, 0), (2147483520.0, 2147483520), (2147483648.0, INT32_MIN),
     (-2147483648.0, INT32_MIN)],
)  # fmt: skip
def test_float_to_int32_truncates_toward_zero_and_maps_the_rest_to_int32_min(
    value: float, expected: int
) -> None:
    assert f32_to_int32(np.float32(value)) == expected


def test_unknown_release_is_refused() -> None:
    with pytest.raises(ValueError, match="seed-simulink"):
        force_torque_constants("seed-simulink", "2.1+")


@pytest.mark.parametrize(("release", "propellers", "k_torque", "force_of"), BUILDS)
def test_a_barely_negative_force_is_clipped_too(release: str, propellers: str, k_torque, force_of) -> None:  # noqa: ANN001
    # the right motors' force is thrust/4 - tx / (4 arm) = -1e-5 N
    tx = (0.1 / 4 + 1e-5) * 4 * ARM
    cmds = mix(release, propellers, 0.1, tx, 0.0, 0.0)
    assert [int(cmds[i]) for i, r in enumerate(ROTORS) if r.y < 0] == [0, 0]


@pytest.mark.parametrize(("propellers", "thrust_max"), [("2.1+", 0.12), ("thrust-upgrade", 0.18)])
def test_2026_full_thrust_is_the_full_command(propellers: str, thrust_max: float) -> None:
    # four motors at THRUST_MAX each: every command is UINT16_MAX
    assert list(mix("2026.08", propellers, 4 * thrust_max, 0.0, 0.0, 0.0)) == [65535] * 4
