"""The grad-h term of the adaptive cohesion against finite differences of the cohesive energy.

U(x) = -alpha sum_ab m_a m_b W(r_ab, H_ab), H_ab = f (h_a + h_b)/2, with every h solved to
self-consistency h_a = eps (m/rho_a)^(1/d) at each configuration.  Its exact gradient is the
pair cohesion plus the grad-h term; the term's Omega factor treats only each particle's own h
(the standard approximation, Springel & Hernquist 2002), so agreement is not to round-off,
but the term must remove most of the error of the bare pair force where h varies strongly.
"""

import numpy as np

from coffeering.physics import pairs

from ..helpers import central_difference_forces, solve_smoothing_lengths, two_density_cluster, vectorized_kernels

ALPHA, F, EPS, DIM = 1.0, 2.0, 1.8, 2
W, DW, DWH = vectorized_kernels()


def energy(x, m, h0):
    h, _, _, r = solve_smoothing_lengths(x, m, h0, EPS, DIM, gather=False)
    H = F * 0.5 * (h[:, None] + h[None])
    return -ALPHA * m * m * W(r, H, DIM).sum()


def forces(x, m, h0, with_grad_h):
    h, rho, drho, r = solve_smoothing_lengths(x, m, h0, EPS, DIM, gather=False)
    hab = 0.5 * (h[:, None] + h[None])
    H = F * hab
    zeta = (m * DWH(r, H, DIM)).sum(1)
    chi = np.array([pairs.cohesion_grad_h(ALPHA, F, zeta[i], h[i], rho[i], drho[i], DIM) for i in range(len(h))])
    d = x[:, None] - x[None]
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(r[..., None] > 0, d / r[..., None], 0.0)
    gH = DW(r, H, DIM)[..., None] * unit
    gh = DW(r, hab, DIM)[..., None] * unit
    f = (2 * ALPHA * m * m * gH).sum(1)
    if with_grad_h:
        f -= (m * m * (chi[:, None] + chi[None])[..., None] * gh).sum(1)
    return f


def test_grad_h_term_makes_cohesion_a_gradient():
    # a dense cluster beside a sparse one: h varies by ~3x across the pair
    x = two_density_cluster()
    m = 1.0
    h0 = np.full(len(x), 1.8)
    fd = central_difference_forces(lambda y: energy(y, m, h0), x)
    bare = forces(x, m, h0, with_grad_h=False)
    full = forces(x, m, h0, with_grad_h=True)
    scale = np.abs(fd).max()
    err_bare = np.abs(bare - fd).max() / scale
    err_full = np.abs(full - fd).max() / scale
    assert err_bare > 0.05  # the bare pair force is not the gradient here ...
    assert err_full < 0.3 * err_bare  # ... and the grad-h term removes most of the difference
    assert np.abs(full.sum(0)).max() < 1e-12 * np.abs(full).sum()  # still momentum conserving
