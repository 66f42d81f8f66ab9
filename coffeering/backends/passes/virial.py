"""Each particle's share of the pair virial (the pressure tensor of validate surface_tension), from the
same pair terms as the rates pass."""

from __future__ import annotations

from .density import image_pattern, image_weight
from .neighbours import image_query, pair_bound, stencil_lists, visit_cell
from .rates import rates_constants, rates_own, rates_pair, rates_range


def virial_particle(a, fields, out, grid, bodies, par, dim, hmax_all, l1, l2, e0, korteweg, grad_h, axt, axg):
    """Particle a's share of the pair virial, W_a = (1/2) m_a sum_b x_ab (x) a_ab, with a_ab the
    acceleration b puts on a in the rates pass (rates_pair: the short-range stress and friction
    and the long-range cohesion; x_ab = x_a - x_b, from a's wall image for image pairs): each pair
    is met from both its ends, and its force and separation are both antisymmetric, so the halves
    add up to the pair's virial.  out[:, a] = (xx, yy, zz, xy, xz, yz).  With the kinetic part,
    sum_a W_a + m_a v_a (x) v_a is the box's pressure tensor times its volume (Irving &
    Kirkwood): the mechanical definition of the surface tension (validation surface_tension)."""
    pos, vel, h, m, kind, rho, T, chi, S, C = fields
    body, bX, bR, ref = bodies
    lo, length, periodic, csize, ncell, cell_start, hmax = grid
    cst = rates_constants(par)
    ad = rates_own(a, fields, par, korteweg, grad_h)
    nax = cst[13]
    reach = pair_bound(ad[3], hmax_all, 1.0, 1.0, 0.0, l1, l2, e0)
    wxx = wyy = wzz = wxy = wxz = wyz = 0.0
    for img in range(2):
        ok, xq, yq, zq = image_query(img, pos[0, a], pos[1, a], pos[2, a], nax, par, reach)
        if not ok:
            continue
        q = (xq, yq, zq, img, image_weight(img, par), image_pattern(img, par))
        ncx, ncy, ncz = stencil_lists(xq, yq, zq, reach, lo, csize, ncell, periodic, axt, axg)
        for j in range(ncx * ncy * ncz):
            cell = visit_cell(j, ncx, ncy, ncell, axt, axg, cell_start, hmax, ad[3], 1.0, 1.0, 0.0, l1, l2, e0)
            if cell < 0:
                continue
            for b in range(cell_start[cell], cell_start[cell + 1]):
                geo = rates_range(a, b, b, pos, h, q, ad[3], cst, length, periodic)
                if geo[0]:
                    t = rates_pair(
                        a,
                        b,
                        b,
                        geo,
                        vel,
                        m,
                        kind,
                        rho,
                        T,
                        chi,
                        S,
                        C,
                        pos,
                        body,
                        bX,
                        bR,
                        ref,
                        q,
                        ad,
                        cst,
                        length,
                        periodic,
                        dim,
                        korteweg,
                        False,
                        grad_h,
                    )
                    fx = (t[0] if geo[7] else 0.0) + (t[11] if geo[8] else 0.0)
                    fy = (t[1] if geo[7] else 0.0) + (t[12] if geo[8] else 0.0)
                    fz = (t[2] if geo[7] else 0.0) + (t[13] if geo[8] else 0.0)
                    dx = geo[1]
                    dy = geo[2]
                    dz = geo[3]
                    wxx += dx * fx
                    wyy += dy * fy
                    wzz += dz * fz
                    wxy += 0.5 * (dx * fy + dy * fx)
                    wxz += 0.5 * (dx * fz + dz * fx)
                    wyz += 0.5 * (dy * fz + dz * fy)
    s = 0.5 * m[a]
    out[0, a] = s * wxx
    out[1, a] = s * wyy
    out[2, a] = s * wzz
    out[3, a] = s * wxy
    out[4, a] = s * wxz
    out[5, a] = s * wyz
