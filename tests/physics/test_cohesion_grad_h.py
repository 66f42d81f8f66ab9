"""The grad-h term of the adaptive cohesion against finite differences of the cohesive energy.

U(x) = -alpha sum_ab m_a m_b W(r_ab, H_ab), H_ab = f (h_a + h_b)/2, with every h solved to
self-consistency h_a = eps (m/rho_a)^(1/d) at each configuration.  Its exact gradient is the
pair cohesion plus the grad-h term; the term's Omega factor treats only each particle's own h
(the standard approximation, Springel & Hernquist 2002), so agreement is not to round-off,
but the term must remove most of the error of the bare pair force where h varies strongly.
"""

import numpy as np

from coffeering.physics import kernels, pairs

ALPHA, F, EPS, DIM = 1.0, 2.0, 1.8, 2
W = np.vectorize(kernels.kernel_hyperbolic_w)
DW = np.vectorize(kernels.kernel_hyperbolic_dwdr)
DWH = np.vectorize(kernels.kernel_hyperbolic_dwdh)


def solve_h(x, m, h0):
    h = h0.copy()
    r = np.linalg.norm(x[:, None] - x[None], axis=-1)
    for _ in range(200):
        hab = 0.5 * (h[:, None] + h[None])
        rho = (m * W(r, hab, DIM)).sum(1)
        drho = (0.5 * m * DWH(r, hab, DIM)).sum(1)
        new = np.array([pairs.smoothing_length_newton(h[i], m, rho[i], drho[i], EPS, DIM) for i in range(len(h))])
        if np.max(np.abs(new - h)) < 1e-13:
            break
        h = new
    return h, rho, drho, r


def energy(x, m, h0):
    h, _, _, r = solve_h(x, m, h0)
    H = F * 0.5 * (h[:, None] + h[None])
    return -ALPHA * m * m * W(r, H, DIM).sum()


def forces(x, m, h0, with_grad_h):
    h, rho, drho, r = solve_h(x, m, h0)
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
    rng = np.random.default_rng(7)
    # a dense cluster beside a sparse one: h varies by ~3x across the pair
    dense = np.stack(np.meshgrid(np.arange(5), np.arange(5)), -1).reshape(-1, 2) * 1.0
    sparse = rng.uniform(0, 1, (10, 2)) * np.array([8.0, 8.0]) + np.array([6.0, -2.0])
    x = np.concatenate([dense + rng.uniform(-0.1, 0.1, dense.shape), sparse])
    m = 1.0
    h0 = np.full(len(x), 1.8)
    fd = np.zeros_like(x)
    step = 1e-5
    for i in range(len(x)):
        for k in range(2):
            xp = x.copy()
            xm = x.copy()
            xp[i, k] += step
            xm[i, k] -= step
            fd[i, k] = -(energy(xp, m, h0) - energy(xm, m, h0)) / (2 * step)
    bare = forces(x, m, h0, with_grad_h=False)
    full = forces(x, m, h0, with_grad_h=True)
    scale = np.abs(fd).max()
    err_bare = np.abs(bare - fd).max() / scale
    err_full = np.abs(full - fd).max() / scale
    assert err_bare > 0.05  # the bare pair force is not the gradient here ...
    assert err_full < 0.3 * err_bare  # ... and the grad-h term removes most of the difference
    assert np.abs(full.sum(0)).max() < 1e-12 * np.abs(full).sum()  # still momentum conserving
