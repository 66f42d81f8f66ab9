"""The variational adaptive cohesion against finite differences of its energy.

U(x) = -alpha sum_a m_a rho~_a, rho~_a = sum_b m_b W(r_ab, H_a), H_a = f g_a, each g_a solved to
round-off from g_a = eps (m/sigma_a)^(1/d), sigma_a = sum_b m_b W(r_ab, g_a) (the gather
density).  Unlike the grad-h term of the symmetric adaptive range (test_cohesion_grad_h, which
only removes most of the error), this force is the exact gradient: it must agree with the finite
differences to their own truncation error, where h varies by a factor of three.
"""

import numpy as np

from coffeering.physics import kernels, pairs

from ..helpers import central_difference_forces, solve_smoothing_lengths, two_density_cluster, vectorized_kernels

ALPHA, F, EPS, DIM = 1.0, 2.0, 1.8, 2
W, DW, DWH = vectorized_kernels()


def energy(x, m, g0):
    g, _, _, r = solve_smoothing_lengths(x, m, g0, EPS, DIM, gather=True)
    return -ALPHA * m * m * W(r, F * g[:, None], DIM).sum()


def forces(x, m, g0, with_phi=True):
    g, sigma, dsig, r = solve_smoothing_lengths(x, m, g0, EPS, DIM, gather=True)
    H = F * g
    zeta = (m * DWH(r, H[:, None], DIM)).sum(1)
    phi = np.array([pairs.cohesion_variational_phi(F, zeta[i], g[i], sigma[i], dsig[i], DIM) for i in range(len(g))])
    if not with_phi:
        phi[:] = 0.0
    n = len(x)
    f = np.zeros_like(x)
    for a in range(n):
        for b in range(n):
            if a == b:
                continue
            d = x[a] - x[b]
            rr = np.linalg.norm(d)
            e = d / rr
            s_a = DW(rr, H[a], DIM) - phi[a] * DW(rr, g[a], DIM)
            s_b = DW(rr, H[b], DIM) - phi[b] * DW(rr, g[b], DIM)
            ax, ay, _, _ = pairs.cohesion_variational_pair(ALPHA, m, s_a, s_b, 0.0, 0.0, 0.0, e[0], e[1], 0.0)
            f[a] += m * np.array([ax, ay])
    return f


def test_variational_cohesion_is_the_exact_gradient():
    x = two_density_cluster()
    m = 1.0
    g0 = np.full(len(x), 1.8)
    fd = central_difference_forces(lambda y: energy(y, m, g0), x)
    g, *_ = solve_smoothing_lengths(x, m, g0, EPS, DIM, gather=True)
    assert g.max() / g.min() > 2.5  # the test is where g varies strongly
    f = forces(x, m, g0)
    scale = np.abs(fd).max()
    # central differences at step 1e-5 on an energy of O(1): truncation and round-off ~1e-9
    assert np.abs(f - fd).max() / scale < 1e-6
    assert np.abs(f.sum(0)).max() < 1e-12 * scale  # momentum: the pair force is antisymmetric
    # without the phi terms (the bare own-range pair force) it is not the gradient here
    assert np.abs(forces(x, m, g0, with_phi=False) - fd).max() / scale > 0.05


def test_variational_pair_conserves_energy_pair_by_pair():
    """sum over the pair of m v . a + m du is zero for any s_a, s_b, velocities."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        ma, mb = rng.uniform(0.5, 2.0, 2)
        sa, sb = rng.normal(size=2)
        va, vb = rng.normal(size=3), rng.normal(size=3)
        e = rng.normal(size=3)
        e /= np.linalg.norm(e)
        v = va - vb
        a_ab = pairs.cohesion_variational_pair(ALPHA, mb, sa, sb, *v, *e)
        a_ba = pairs.cohesion_variational_pair(ALPHA, ma, sb, sa, *(-v), *(-e))
        work = ma * (va @ np.array(a_ab[:3]) + a_ab[3]) + mb * (vb @ np.array(a_ba[:3]) + a_ba[3])
        assert abs(work) < 1e-12 * (1 + abs(ma * sa) + abs(mb * sb))


def test_reduces_to_the_fixed_pair_cohesion():
    """Equal ranges and phi = 0: the fixed range's pair cohesion (pair_cohesion_rate)."""
    r, H, m_b = 1.3, 1.8, 0.7
    e = np.array([0.6, 0.8, 0.0])
    v = np.array([0.3, -1.1, 0.0])
    s = kernels.kernel_hyperbolic_dwdr(r, H, DIM)
    got = pairs.cohesion_variational_pair(ALPHA, m_b, s, s, *v, *e)
    want = pairs.pair_cohesion_rate(ALPHA, m_b, *v, *(s * e))
    assert np.allclose(got, want, rtol=1e-14, atol=0)
