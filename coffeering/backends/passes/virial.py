"""Each particle's share of the pair virial (the pressure tensor of validate surface_tension), from the
same pair terms as the rates pass."""

from __future__ import annotations

from .density import image_pattern, image_weight
from .neighbours import pair_reach, walk_cell, walk_image
from .rates import rates_constants, rates_own, rates_pair, rates_range
from .records import ImageQuery


def virial_particle(a, fields, out, grid, bodies, par, dim, hmax_all, lb, flags, axt, axg):
    """Particle a's share of the pair virial, W_a = (1/2) m_a sum_b x_ab (x) a_ab, with a_ab the
    acceleration b puts on a in the rates pass (rates_pair: the short-range stress and friction
    and the long-range cohesion; x_ab = x_a - x_b, from a's wall image for image pairs): each pair
    is met from both its ends, and its force and separation are both antisymmetric, so the halves
    add up to the pair's virial.  out[:, a] = (xx, yy, zz, xy, xz, yz).  With the kinetic part,
    sum_a W_a + m_a v_a (x) v_a is the box's pressure tensor times its volume (Irving &
    Kirkwood): the mechanical definition of the surface tension (validation surface_tension).
    ``flags``: (korteweg, grad_h); the pairs' conduction is not needed."""
    pos, vel, h, m, kind, rho, T, chi, S, C = fields
    lo, length, periodic, csize, ncell, cell_start, hmax = grid
    korteweg, grad_h = flags
    cst = rates_constants(par)
    ad = rates_own(a, fields, par, korteweg, grad_h)
    src = (vel, m, kind, rho, T, chi, S, C)
    body, bX, bR, ref = bodies
    links = (pos, body, bX, bR, ref)
    pair_flags = (korteweg, False, grad_h)
    bound = lb
    reach = pair_reach(ad.h, hmax_all, lb)
    wxx = wyy = wzz = wxy = wxz = wyz = 0.0
    for img in range(2):
        st, q = virial_query(img, pos[0, a], pos[1, a], pos[2, a], reach, par, grid, axt, axg)
        for j in range(st.ncx * st.ncy * st.ncz):
            cell = walk_cell(j, st, ad.h, bound, grid, axt, axg)
            if cell >= 0:
                for b in range(cell_start[cell], cell_start[cell + 1]):
                    geo = rates_range(a, b, b, pos, h, q, ad.h, cst, length, periodic)
                    if not geo.ok:
                        continue
                    t = rates_pair(a, b, b, geo, src, links, q, ad, cst, length, periodic, dim, pair_flags)
                    fx = (t.ax_s if geo.short else 0.0) + (t.ax_l if geo.long else 0.0)
                    fy = (t.ay_s if geo.short else 0.0) + (t.ay_l if geo.long else 0.0)
                    fz = (t.az_s if geo.short else 0.0) + (t.az_l if geo.long else 0.0)
                    wxx += geo.dx * fx
                    wyy += geo.dy * fy
                    wzz += geo.dz * fz
                    wxy += 0.5 * (geo.dx * fy + geo.dy * fx)
                    wxz += 0.5 * (geo.dx * fz + geo.dz * fx)
                    wyz += 0.5 * (geo.dy * fz + geo.dz * fy)
    s = 0.5 * m[a]
    out[0, a] = s * wxx
    out[1, a] = s * wyy
    out[2, a] = s * wzz
    out[3, a] = s * wxy
    out[4, a] = s * wxz
    out[5, a] = s * wyz


def virial_query(img, xa, ya, za, reach, par, grid, axt, axg):
    """Image img of particle a's walk (walk_image) and its query as the rates pairs take it."""
    st = walk_image(img, xa, ya, za, reach, par, grid, axt, axg)
    return st, ImageQuery(st.xq, st.yq, st.zq, img, image_weight(img, par), image_pattern(img, par))
