"""Shepard averages of the fluid around a point: what the open top's buffer particles and the
point particles read of the fluid."""

from __future__ import annotations

import math

from ...physics.kernels import kernel_hyperbolic_w
from ...physics.params import KIND_BUFFER, KIND_FLUID
from .neighbours import pair_bound, separation, walk_cell, walk_image


def shepard_gather(xq, yq, zq, hq, pair_h, fluid_only, fluid, grid, par, hmax_all, dim, axt, axg):
    """The Shepard sums about (xq, yq, zq): sum_b w_b (1, rho_b, T_b, v_b), w_b = (m_b / rho_b) W,
    with W(r, h_q) over the support 2 h_q (``pair_h`` False: the point's own length) or
    W(r, (h_q + h_b) / 2) over h_q + h_b (``pair_h`` True: the pair's).  Buffer particles never
    count; with ``fluid_only`` rigid children do not either.  Returns (sw, s_rho, s_T, s_vx, s_vy,
    s_vz, m of the last particle counted); the averages are the sums over sw (the point itself only,
    no wall image).  (The point's own
    support, 2 h_q, is the pair form's bound with k1 = 2, k2 = 0: the same numbers to the bit.)"""
    pos, vel, h, m, kind, rho, T = fluid
    lo, length, periodic, csize, ncell, cell_start, hmax = grid
    k1 = 1.0 if pair_h else 2.0
    k2 = 1.0 if pair_h else 0.0
    bound = (k1, k2, 0.0, 0.0, 0.0, 0.0)
    reach = pair_bound(hq, hmax_all, k1, k2, 0.0, 0.0, 0.0, 0.0)
    sw = 0.0
    s_rho = 0.0
    s_T = 0.0
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    mm = 0.0
    st = walk_image(0, xq, yq, zq, reach, par, grid, axt, axg)
    for j in range(st.ncx * st.ncy * st.ncz):
        cell = walk_cell(j, st, hq, bound, grid, axt, axg)
        if cell >= 0:
            for b in range(cell_start[cell], cell_start[cell + 1]):
                if kind[b] == KIND_BUFFER or (fluid_only and kind[b] != KIND_FLUID):
                    continue
                dx, dy, dz, r2 = separation(xq, yq, zq, pos, b, length, periodic)
                sup = k1 * hq + k2 * h[b]
                if r2 < sup * sup:
                    w = m[b] / rho[b] * kernel_hyperbolic_w(math.sqrt(r2), 0.5 * sup, dim)
                    sw += w
                    s_rho += w * rho[b]
                    s_T += w * T[b]
                    s0 += w * vel[0, b]
                    s1 += w * vel[1, b]
                    s2 += w * vel[2, b]
                    mm = m[b]
    return sw, s_rho, s_T, s0, s1, s2, mm
