"""The Newton update of h (Springel & Hernquist 2002) against the fixed point it solves."""

import pytest

from coffeering.physics.pairs import smoothing_length_from_density, smoothing_length_newton


def model_rho(h, slope):
    """A density that depends on h linearly near h = 1 (slope > 0: a vapour particle whose
    larger h takes in more liquid)."""
    return 0.05 + slope * (h - 1.0)


@pytest.mark.parametrize("slope", [0.0, 0.02, 0.08, 0.2])
def test_newton_converges_where_the_plain_map_flips(slope):
    m, eps, dim = 0.05 * (1.0 / 1.8) ** 2, 1.8, 2  # fixed point h = 1 at rho = 0.05
    # plain fixed-point iteration
    h = 1.2
    plain = []
    for _ in range(40):
        h = smoothing_length_from_density(m, model_rho(h, slope), eps, dim)
        plain.append(h)
    # Newton with the analytic drho/dh
    h = 1.2
    for _ in range(40):
        h = smoothing_length_newton(h, m, model_rho(h, slope), slope, eps, dim)
    assert h == pytest.approx(1.0, abs=1e-10)
    if slope >= 0.2:  # multiplier below -1: the plain map does not settle
        assert abs(plain[-1] - plain[-2]) > 1e-3


def test_newton_is_exact_for_a_uniform_medium():
    # rho independent of h: one step lands on eps (m/rho)^(1/d)
    m, eps = 0.1, 1.8
    for dim in (2, 3):
        target = smoothing_length_from_density(m, 1.3, eps, dim)
        assert smoothing_length_newton(0.9 * target, m, 1.3, 0.0, eps, dim) == pytest.approx(target, rel=1e-14)


def test_newton_step_is_bounded():
    # a particle with no neighbours (rho = self term only) has no fixed point: h grows by <= 1.5x
    assert smoothing_length_newton(1.0, 1.0, 1e-6, -2e-6, 1.8, 2) <= 1.5
