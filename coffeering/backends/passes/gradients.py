"""The gradient pass: the per-particle stresses the rates pass needs (the Korteweg gradient tensor, the
grad-h term of the adaptive cohesion)."""

from __future__ import annotations

import math

from ...physics.compile import inline
from ...physics.kernels import kernel_hyperbolic_dwdr
from ...physics.pairs import (
    cohesion_grad_h,
    cohesion_variational_phi,
    density_gradient_pair,
    laplacian_pair,
    long_range_pair,
    smoothing_omega,
    stress_long,
    stress_pressure,
    stress_pressure_own,
)
from ...physics.params import (
    IMG_NONE,
    LR_VARIATIONAL,
)
from .neighbours import flip, pair_reach, separation, walk_cell, walk_image


def gradient_particle(a, fields, out, grid, par, dim, hmax_all, lb, flags, axt, axg):
    """Per particle: the short-range pressure stress S = -p_r/rho^2 I (with the grad-h term chi of
    the adaptive cohesion); with Korteweg, grad rho and lap rho over the long range (wall images
    included) -> long stress C = M_H/rho^2 (lb: the long-range bound, zero without Korteweg;
    flags: (korteweg, grad_h)).  The viscous stress is not a per-particle tensor: the rates pass
    applies it pairwise (physics.pairs.viscous_pair).

    Rigid children carry their own pressure, p_r of their summation density and temperature, as
    they carry their own cohesion: in every conservative term a child is a fluid particle.  The
    fluid's pressure extrapolated into them (Adami, Hu & Adams 2012; coffeering before the
    shared pass bodies) is inconsistent at the liquid's surface, where a child facing the vapour kept the
    liquid's large repulsive pressure without the cohesion that balances it: bodies at the surface
    were thrown out of the drop (|V| to 270 against a liquid rms velocity of 1-20; with their own
    pressure they move with the liquid, |V| ~ 1-2).  The drag costs little: 2D disc at Re = 1,
    D/dx = 10, t = 40: -10.0 % against -9.5 % (a child's pressure from the Shepard average of the
    fluid's density, tried too, gave -9.6 % and also kept the bodies in the drop)."""
    pos, h, m, rho = fields[0], fields[2], fields[3], fields[4]
    lo, length, periodic, csize, ncell, cell_start, hmax = grid
    korteweg, grad_h = flags
    gradient_own(a, fields, out, par, dim, grad_h)
    if not korteweg:
        out[5][a] = 0  # pairs
        return
    lfac = par.lr_factor
    ha = h[a]
    rhoa = rho[a]
    eps = par.cond_eps
    mode = par.lr_mode
    llen = par.lr_length
    nax = par.normal_axis
    bound = lb
    reach = pair_reach(ha, hmax_all, lb)
    src = (pos, h, m, rho)
    sums = (0.0, 0.0, 0.0, 0.0, 0)
    for img in range(2):
        st = walk_image(img, pos[0, a], pos[1, a], pos[2, a], reach, par, grid, axt, axg)
        xq, yq, zq = st.xq, st.yq, st.zq
        for j in range(st.ncx * st.ncy * st.ncz):
            cell = walk_cell(j, st, ha, bound, grid, axt, axg)
            if cell >= 0:
                for b in range(cell_start[cell], cell_start[cell + 1]):
                    sums = gradient_pair(
                        a, b, b, src, xq, yq, zq, img, ha, rhoa, nax, length, periodic, mode, lfac, llen, eps, dim, sums
                    )
    gradient_finish(a, sums, rhoa, out, par)


def put_tensor(arr, a, v):
    """The six components (xx, yy, zz, xy, xz, yz) of a symmetric tensor into column a."""
    arr[0, a] = v[0]
    arr[1, a] = v[1]
    arr[2, a] = v[2]
    arr[3, a] = v[3]
    arr[4, a] = v[4]
    arr[5, a] = v[5]


@inline
def gradient_own(a, fields, out, par, dim, grad_h):
    """a's pressure stress S (with chi, the grad-h term of the adaptive cohesion).  In the
    variational mode S = -p_r / (Omega rho^2) of the gather density and chi holds phi_a, the
    variational cohesion's own term (physics.pairs.cohesion_variational_phi)."""
    pos, kind, h, m, rho, T, drho_dh, zeta = fields
    chi_out, S = out[0], out[1]
    if par.lr_mode == LR_VARIATIONAL:
        chi_out[a] = cohesion_variational_phi(par.lr_factor, zeta[a], h[a], rho[a], drho_dh[a], dim)
        s = stress_pressure_own(rho[a], T[a], par.beta, par.kbar, smoothing_omega(h[a], rho[a], drho_dh[a], dim))
        put_tensor(S, a, (s, s, s, 0.0, 0.0, 0.0))
    else:
        chi = 0.0
        if grad_h:
            chi = cohesion_grad_h(par.alpha, par.lr_factor, zeta[a], h[a], rho[a], drho_dh[a], dim)
        chi_out[a] = chi
        put_tensor(S, a, stress_pressure(rho[a], T[a], par.beta, par.kbar, chi))


@inline
def gradient_pair(a, b, bs, src, xq, yq, zq, img, ha, rhoa, nax, length, periodic, mode, lfac, llen, eps, dim, sums):
    """Neighbour b of a added to the Korteweg sums (grad rho, lap rho, cnt) of gradient_particle;
    b's data at slot bs of src = (pos, h, m, rho) (as density_pair)."""
    pos, h, m, rho = src
    gr0, gr1, gr2, lap, cnt = sums
    if img == IMG_NONE and b == a:
        return sums
    dx, dy, dz, r2 = separation(xq, yq, zq, pos, bs, length, periodic)
    dx, dy, dz = flip(img, nax, dx, dy, dz)
    Hab = long_range_pair(ha, h[bs], mode, lfac, llen)
    if r2 < 4.0 * Hab * Hab and r2 > 0.0:
        r = math.sqrt(r2)
        fr = kernel_hyperbolic_dwdr(r, Hab, dim) / r
        vol_b = m[bs] / rho[bs]
        g = density_gradient_pair(vol_b, rho[bs] - rhoa, fr * dx, fr * dy, fr * dz)
        gr0 += g[0]
        gr1 += g[1]
        gr2 += g[2]
        lap += laplacian_pair(vol_b, rhoa, rho[bs], fr * r2, r2, Hab * Hab, eps)
        cnt += 1
    return gr0, gr1, gr2, lap, cnt


@inline
def gradient_finish(a, sums, rhoa, out, par):
    """grad rho, lap rho and the long stress C = M_H / rho^2 of a written."""
    chi_out, S, C, grad_rho, lap_rho, pairs = out
    gr0, gr1, gr2, lap, cnt = sums
    pairs[a] = cnt
    grad_rho[0, a] = gr0
    grad_rho[1, a] = gr1
    grad_rho[2, a] = gr2
    lap_rho[a] = lap
    put_tensor(C, a, stress_long(rhoa, gr0, gr1, gr2, lap, par.korteweg, par.alpha))
