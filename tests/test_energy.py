"""Signs and factors of the pair terms, fixed by conservation (MODEL.md §3).

The semi-discrete rates must satisfy, for any state of an isolated periodic box,
    sum_a m_a a_a = 0                      (momentum, to round-off)
    sum_a m_a (v_a . a_a + du_a/dt) = 0    (total energy E = sum m (u + v^2/2))
"""

import numpy as np
import pytest

from coffeering.backends.cpu import CPUBackend
from coffeering.physics import pairs

from .helpers import params_for, random_state


def rates_of(dim, korteweg=0.0, mode="adaptive", seed=1, isothermal=False, grad_h=False):
    st, dom = random_state(dim=dim, n_side=12 if dim == 2 else 6, seed=seed)
    case, par = params_for(dim, fluid__korteweg=korteweg, thermal__isothermal=isothermal)
    from coffeering.physics import params as P

    par[P.P_LR_MODE] = {"adaptive": P.LR_ADAPTIVE, "fixed": P.LR_FIXED, "hybrid": P.LR_HYBRID}[mode]
    par[P.P_GRAD_H] = 1.0 if grad_h else 0.0
    par[P.P_LR_LENGTH] = 1.8
    be = CPUBackend(dom, par, dim, 1.8)
    be.reach_check = False  # tiny box: the identities hold for any box, minimum image or not
    be.sort(st)
    be.density(st, update_h=False)
    st.u[: st.n] = case.cv() * st.T[: st.n] - case.fluid.alpha * st.rho_lr[: st.n]
    be.rates(st, st.vel)
    return st


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("korteweg", [0.0, 50.0])
@pytest.mark.parametrize("mode,grad_h", [("adaptive", False), ("adaptive", True), ("fixed", False),
                                         ("hybrid", False)])
def test_rates_conserve_momentum_and_energy(dim, korteweg, mode, grad_h):
    st = rates_of(dim, korteweg, mode, grad_h=grad_h)
    n = st.n
    m = st.m[:n]
    f = st.acc[:, :n] * m
    scale_p = np.abs(f).sum()
    assert np.abs(f.sum(axis=1)).max() < 1e-12 * scale_p
    work = (st.vel[:, :n] * st.acc[:, :n]).sum(0) * m
    heat = st.dudt[:n] * m
    scale_e = np.abs(work).sum() + np.abs(heat).sum()
    assert abs(work.sum() + heat.sum()) < 1e-11 * scale_e


def test_conduction_moves_heat_from_hot_to_cold_and_conserves_it():
    # two particles: the hotter one loses energy at the rate the colder gains it
    r, h = 0.7, 0.9
    from coffeering.physics.kernels import kernel_hyperbolic_dwdr

    g = kernel_hyperbolic_dwdr(r, h, 2)  # (x_a - x_b) . grad_a W = r dW/dr
    ka, kb, m, ra, rb, Ta, Tb = 3.0, 1.0, 0.5, 1.2, 0.9, 0.8, 0.6
    qa = pairs.heat_flux_cleary(ka, kb, m, ra, rb, Ta, Tb, r * g, r * r, h, 0.01)
    qb = pairs.heat_flux_cleary(kb, ka, m, rb, ra, Tb, Ta, r * g, r * r, h, 0.01)
    assert qa < 0 < qb
    assert qa * m + qb * m == pytest.approx(0.0, abs=1e-15)
    expected = 2 * (2 * ka * kb / (ka + kb)) * m * r * g * (Ta - Tb) / (ra * rb * (r * r + 0.01 * h * h))
    assert qa == pytest.approx(expected, rel=1e-14)


def test_pressure_pair_is_repulsive_and_cohesion_attractive():
    # b at +x from a: grad_a W points towards b (negative x-component along x_ab < 0 direction)
    gx = 0.3  # grad_a W_ab for x_ab = x_a - x_b = -|r| e_x points along +x (towards b)
    S = (-1.0, -1.0, -1.0, 0.0, 0.0, 0.0)  # pure pressure: S = -p/rho^2 I
    fx, _, _, _ = pairs.pair_stress_rate(S, S, 1.0, 0.0, 0.0, 0.0, gx, 0.0, 0.0)
    assert fx < 0  # pushed away from b
    cx, _, _, _ = pairs.pair_cohesion_rate(2.0, 1.0, 0.0, 0.0, 0.0, gx, 0.0, 0.0)
    assert cx > 0  # pulled towards b
    # cohesion with C = alpha I through the general tensor form is the same term
    C = (2.0, 2.0, 2.0, 0.0, 0.0, 0.0)
    assert pairs.pair_stress_rate(C, C, 1.0, 0.1, 0.2, 0.0, gx, 0.1, 0.0) == pytest.approx(
        pairs.pair_cohesion_rate(2.0, 1.0, 0.1, 0.2, 0.0, gx, 0.1, 0.0), rel=1e-14)


def test_velocity_gradient_of_a_linear_field():
    """On a lattice, the SPH strain rate of v = A x reproduces A + A^T in the bulk."""
    from coffeering.physics.kernels import kernel_hyperbolic_dwdr
    from coffeering.cases.lattice import lattice_kernel_sum

    dx, h = 1.0, 1.8
    A = np.array([[0.3, -1.1], [0.7, 0.2]])
    vol = dx * dx
    rho_scale = lattice_kernel_sum(2, 1.8)  # the lattice density in units of m/dx^2
    acc = np.zeros(6)
    for i in range(-5, 6):
        for j in range(-5, 6):
            if i == 0 and j == 0:
                continue
            xb = np.array([i, j]) * dx
            r = np.linalg.norm(xb)
            g = kernel_hyperbolic_dwdr(r, h, 2) * (-xb) / r  # grad_a W with x_ab = -xb
            dv = A @ xb
            acc += np.array(pairs.velocity_gradient_pair(vol / rho_scale, dv[0], dv[1], 0.0, g[0], g[1], 0.0))
    acc *= rho_scale  # the lattice sum of m_b/rho_b uses the lattice density, vol = dx^2 / rho_scale per unit m
    S = A + A.T
    np.testing.assert_allclose([acc[0], acc[1], acc[3]], [S[0, 0], S[1, 1], S[0, 1]], rtol=2e-2, atol=2e-2)


def test_stress_short_formula():
    rho, T, eta, beta, kbar = 1.2, 0.7, 3.0, 0.58, 32846.0
    strain = (0.1, -0.2, 0.0, 0.3, 0.0, 0.0)
    S = pairs.stress_short(rho, T, strain, eta, beta, kbar, 0.0)
    p_r = rho * kbar * T / (1 - beta * rho)
    assert S[0] == pytest.approx((eta * 0.1 - p_r) / rho**2)
    assert S[3] == pytest.approx(eta * 0.3 / rho**2)
