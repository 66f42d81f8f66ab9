"""The density pass: each particle's sums of rho, the long-range rho~, d rho/dh and zeta over its
neighbours and its wall image, with the wall factor of the image (uniform or a wettability patch)."""

from __future__ import annotations

import math

from ...physics.boundary import wall_factor_patch
from ...physics.compile import inline
from ...physics.kernels import kernel_hyperbolic_w_dwdh
from ...physics.pairs import long_range_pair
from ...physics.params import (
    IMG_WALL,
    KIND_BUFFER,
    LR_VARIATIONAL,
)
from .neighbours import min_image, pair_reach, walk_cell, walk_image
from .records import DensityTerms, WallPatch


def density_particle(a, fields, out, grid, par, dim, hmax_all, lb, axt, axg):
    """rho_a = sum_b m_b W(r_ab, h_ab) (self included), the long-range density
    rho~_a = sum_b m_b W(r_ab, H_ab) of the cohesion, d rho_a / d h_a (h_ab = (h_a + h_b)/2)
    and zeta_a = sum_b m_b dW/dH (r_ab, H_ab); the number of pairs met (self excluded).  In the
    variational mode the sums are a's own: h_a for rho_a (the gather density) and H_a for rho~_a.
    The wall's images count like any neighbour (their cohesive share scaled by the
    wall-attraction factor w).  rho~ counts the box only: buffer particles above the open top
    are outside, and their cohesion on the fluid is booked as work (the rates pass).
    ``fields``, ``out``: bundles.DENSITY_IN, DENSITY_OUT; ``grid``: the cell grid; ``lb``: the
    long-range bound."""
    pos, h, m, kind = fields
    lo, length, periodic, csize, ncell, cell_start, hmax = grid
    mode = par.lr_mode
    lfac = par.lr_factor
    llen = par.lr_length
    ha = h[a]
    bound = lb
    reach = pair_reach(ha, hmax_all, lb)
    src = (pos, h, m, kind)
    sums = (0.0, 0.0, 0.0, 0.0, 0)
    for img in range(2):
        st = walk_image(img, pos[0, a], pos[1, a], pos[2, a], reach, par, grid, axt, axg)
        cf = image_weight(img, par)
        pat = image_pattern(img, par)
        for j in range(st.ncx * st.ncy * st.ncz):
            cell = walk_cell(j, st, ha, bound, grid, axt, axg)
            if cell >= 0:
                for b in range(cell_start[cell], cell_start[cell + 1]):
                    t = density_pair(
                        a, b, b, src, st.xq, st.yq, st.zq, ha, cf, pat, length, periodic, mode, lfac, llen, dim
                    )
                    if t.short or t.long:
                        sums = density_add(sums, t)
    density_store(a, sums, out)


@inline
def density_add(sums, t):
    """A pair's terms (density_pair) added to the density sums (rho, rho~, d rho/dh, zeta, pairs),
    each range's only when the pair is in it (most pairs are in the long range only: adding their
    zeros cost 10 % of the 3D density pass)."""
    s, sl, sh, sz, cnt = sums
    if t.short:
        s += t.rho
        sh += t.drho_dh
    if t.long:
        sl += t.rho_lr
        sz += t.zeta
    return s, sl, sh, sz, cnt + 1


@inline
def density_store(a, sums, out):
    """density_particle's sums written as a's rho, rho~, d rho/dh, zeta and pairs (the self term
    is not a pair)."""
    rho, rho_lr, drho_dh, zeta, pairs = out
    s, sl, sh, sz, cnt = sums
    rho[a] = s
    rho_lr[a] = sl
    drho_dh[a] = sh
    zeta[a] = sz
    pairs[a] = cnt - 1


@inline
def image_weight(img, par):
    """The share of a wall image's cohesion (the wall-attraction factor w; 1 for a real pair)."""
    return par.wall_w if img == IMG_WALL else 1.0


def image_pattern(img, par):
    """The wettability patch of a query point (WallPatch): on only for the wall's images of a
    patterned wall (wall.pattern)."""
    return WallPatch(
        img == IMG_WALL and par.pattern,
        par.pat_radius,
        par.pat_in,
        par.pat_out,
        par.pat_width,
        par.pat_c0,
        par.pat_c1,
        par.pat_c2,
        par.normal_axis,
    )


def image_pair_factor(pat, xq, yq, zq, dx, dy, dz, length, periodic):
    """The wall factor of an image pair on a patterned wall and its gradient with respect to the
    real particle's position: w_ab = w(xi) at the pair's midpoint in the wall plane (the query
    point a' or a less half the separation; a particle and the mirror image of its neighbour
    share their lateral coordinates, so the midpoint, and w_ab, is the same for (a, b') and
    (b, a'): the image cohesion stays a symmetric pair potential); d w_ab / d x_a = grad w / 2,
    lateral.  Returns (w, gx, gy, gz) with g = grad w (the caller halves it where it needs)."""
    on, radius, w_in, w_out, width, c0, c1, c2, nax = pat
    ex = 0.0
    ey = 0.0
    ez = 0.0
    if nax != 0:
        ex = min_image(xq - 0.5 * dx - c0, length[0], periodic[0])
    if nax != 1:
        ey = min_image(yq - 0.5 * dy - c1, length[1], periodic[1])
    if nax != 2:
        ez = min_image(zq - 0.5 * dz - c2, length[2], periodic[2])
    xi = math.sqrt(ex * ex + ey * ey + ez * ez)
    w, dw = wall_factor_patch(xi, radius, w_in, w_out, width)
    if xi > 0.0:
        s = dw / xi
        return w, s * ex, s * ey, s * ez
    return w, 0.0, 0.0, 0.0


@inline
def density_pair(a, b, bs, src, xq, yq, zq, ha, cf, pat, length, periodic, mode, lfac, llen, dim):
    """Neighbour b of a: its terms of the density sums of density_particle, (rho, rho~, d rho/dh,
    zeta, in the short range, in the long range); (xq, yq, zq): a or its wall image, cf the image's
    cohesive weight (or, on a patterned wall, pat: image_pattern, the pair's own, image_pair_factor).
    b's data are read at slot bs of src = (pos, h, m, kind): the particle arrays themselves (bs = b),
    or a tile of them staged in the GPU's shared memory (numerics.gpu_strategy: tiles)."""
    pos, h, m, kind = src
    dx = min_image(xq - pos[0, bs], length[0], periodic[0])
    dy = min_image(yq - pos[1, bs], length[1], periodic[1])
    dz = min_image(zq - pos[2, bs], length[2], periodic[2])
    r2 = dx * dx + dy * dy + dz * dz
    hb = h[bs]
    sup = ha + hb
    dfac = 0.5  # d W(r, h_ab) / d h_a = dW/dh / 2
    if mode == LR_VARIATIONAL:  # the gather sums: a's own h (and H_a = factor h_a)
        sup = 2.0 * ha
        dfac = 1.0
    Hab = long_range_pair(ha, hb, mode, lfac, llen)
    in_short = r2 < sup * sup
    in_long = r2 < 4.0 * Hab * Hab
    s = 0.0
    sl = 0.0
    sh = 0.0
    sz = 0.0
    if in_short or in_long:
        r = math.sqrt(r2)
        mb = m[bs]
        if in_short:
            wk, dwh = kernel_hyperbolic_w_dwdh(r, 0.5 * sup, dim)
            s = mb * wk
            sh = dfac * mb * dwh
        if in_long:
            w = cf
            if pat.on:
                w, gwx, gwy, gwz = image_pair_factor(pat, xq, yq, zq, dx, dy, dz, length, periodic)
            inside = kind[bs] != KIND_BUFFER or b == a
            wk, dwh = kernel_hyperbolic_w_dwdh(r, Hab, dim)
            if inside:
                sl = w * mb * wk
            if inside or mode != LR_VARIATIONAL:  # the variational zeta is d rho~ / dH, the box's only
                sz = w * mb * dwh
    return DensityTerms(s, sl, sh, sz, in_short, in_long)
