"""The vehicle's pose as drawn: the attitude quaternion follows the interface's conventions
(docs/ARCHITECTURE.md, "Conventions": NWU, ZYX Euler angles, right-handed, pitch > 0 nose down) and the rotors
sit where the firmware numbers them (M1 front-right, M2 rear-right, M3 rear-left, M4 front-left)."""

from __future__ import annotations

import numpy as np

from harness.view import geometry


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_positive_pitch_puts_the_nose_down_and_positive_roll_the_right_side_down():
    nose = geometry.rotate(geometry.quaternions_xyzw(0.0, 0.3, 0.0), np.array([1.0, 0.0, 0.0]))
    assert np.allclose(nose, [np.cos(0.3), 0.0, -np.sin(0.3)])
    left = geometry.rotate(geometry.quaternions_xyzw(0.3, 0.0, 0.0), np.array([0.0, 1.0, 0.0]))
    assert np.allclose(left, [0.0, np.cos(0.3), np.sin(0.3)])  # the left side up: the right side down
    west = geometry.rotate(geometry.quaternions_xyzw(0.0, 0.0, np.pi / 2), np.array([1.0, 0.0, 0.0]))
    assert np.allclose(west, [0.0, 1.0, 0.0])  # yaw +90 deg turns the nose from north to west (left)


def test_the_quaternion_is_yaw_then_pitch_then_roll():
    rng = np.random.default_rng(7)
    angles = rng.uniform(-1.2, 1.2, size=(20, 3))
    q = geometry.quaternions_xyzw(*angles.T)
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0)
    for (roll, pitch, yaw), qk in zip(angles, q, strict=True):
        matrix = _rz(yaw) @ _ry(pitch) @ _rx(roll)
        for axis in np.eye(3):
            assert np.allclose(geometry.rotate(qk, axis), matrix @ axis)


def test_rotors_are_numbered_as_the_firmware_numbers_them():
    hubs = geometry.rotor_hubs_m()
    signs = np.sign(hubs[:, :2])
    assert signs.tolist() == [
        [1, -1],
        [-1, -1],
        [-1, 1],
        [1, 1],
    ]  # front-right, rear-right, rear-left, front-left
    # the paper's Table 1: 65 mm between adjacent motors
    assert np.allclose(np.linalg.norm(hubs[0] - hubs[1]), 0.065)
    assert geometry.rotor_spins() == (1, -1, 1, -1)  # M1 and M3 counter-clockwise seen from above
