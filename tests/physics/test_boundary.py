"""The wall's image rules and repulsion against their formulas (physics/boundary.py)."""

import math

import numpy as np
import pytest

from coffeering.physics import boundary as B
from coffeering.physics.params import IMG_NONE, IMG_WALL


def reflect(axis):
    R = np.eye(3)
    R[axis, axis] = -1.0
    return R


def as_matrix(S):
    xx, yy, zz, xy, xz, yz = S
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_mirror_tensor_is_R_S_R(axis):
    rng = np.random.default_rng(axis)
    S = tuple(rng.normal(size=6))
    R = reflect(axis)
    np.testing.assert_allclose(as_matrix(B.mirror_tensor(S, axis)), R @ as_matrix(S) @ R, rtol=0, atol=1e-15)
    assert B.image_stress(S, 0.3, axis, IMG_NONE) == B.mirror_tensor(S, axis)


@pytest.mark.parametrize("axis", [1, 2])
def test_wall_image_stress_keeps_pressure_and_reverses_viscous_part(axis):
    rng = np.random.default_rng(7)
    visc = rng.normal(size=6)
    s_iso = -2.5  # -p/rho^2
    S = tuple(visc + np.array([s_iso, s_iso, s_iso, 0, 0, 0]))
    img = as_matrix(B.image_stress(S, s_iso, axis, IMG_WALL))
    R = reflect(axis)
    np.testing.assert_allclose(img, s_iso * np.eye(3) - R @ as_matrix(tuple(visc)) @ R, atol=1e-14)
    # a pure wall shear (d v_t / d n only) is carried with its sign: the no-slip wall's drag
    shear = np.zeros(6)
    shear[3 if axis == 1 else 4] = 1.7  # xy (2D wall normal y) or xz (3D, normal z)
    out = B.image_stress(tuple(shear), 0.0, axis, IMG_WALL)
    assert out[3 if axis == 1 else 4] == pytest.approx(1.7)


def test_wall_temperature_and_mirror_coordinate():
    assert B.wall_image_temperature(0.7, 0.6) == pytest.approx(0.8)
    assert 0.5 * (0.6 + B.wall_image_temperature(0.7, 0.6)) == pytest.approx(0.7)  # the plane at T_w
    assert B.mirror_coordinate(0.3, 0.0) == pytest.approx(-0.3)
    assert B.mirror_coordinate(9.0, 10.0) == pytest.approx(11.0)


def test_wall_repulsion_formula():
    r0, D = 0.25, 2500.0
    assert B.wall_repulsion(r0, r0, D) == 0.0
    assert B.wall_repulsion(0.3, r0, D) == 0.0
    y = 0.2
    q = r0 / y
    assert B.wall_repulsion(y, r0, D) == pytest.approx(D / y * (q**12 - q**4), rel=1e-14)
    ys = np.linspace(0.05, r0, 50)
    a = [B.wall_repulsion(v, r0, D) for v in ys]
    assert all(x > y_ for x, y_ in zip(a, a[1:], strict=False))  # monotone: stronger the deeper


def test_removal_energy_formula():
    m, e, v2, rl, sl, alpha = 0.2, 2.0e4, 9.0, 0.05, 0.04, 7.4e4
    assert B.removal_energy(m, e, v2, rl, sl, alpha) == pytest.approx(m * (e + 4.5) - alpha * m * (2 * rl - sl))
    assert math.isfinite(B.removal_energy(m, e, v2, rl, sl, alpha))
