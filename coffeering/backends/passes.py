"""What one particle does in a pass: the bodies of the loop shells, written once for every
backend (docs/design.md: only the loop shells differ).

The CPU backend runs ``for a in prange(n): X_particle(a, ...)``; the CUDA backend runs one thread
per particle, ``a = cuda.grid(1); X_particle(a, ...)``.  Both compile these plain functions with
the physics (:func:`coffeering.physics.compile.compile_physics` puts them in the same namespace),
so the neighbour search, the images and the sums are the same code, and the same order of
summation, on both.

Rules, as for the physics modules: ``math`` and module-level constants only, no numpy, no
allocation (a device function cannot allocate), arrays only as arguments; a function may call
a physics function or another function here by its bare name.

Neighbour search.  The cells a particle must visit are found per axis (the cells whose slab
lies within the reach; on a periodic axis whose stencil would wrap, every cell once, at its
nearest image: axis_list) and visited in the order z, y, x, each cell kept only if the gap
between the particle and the cell's box is below the bound of the pair with the largest h the
cell holds (see the CPU module's doc).  The per-axis lists live in small scratch arrays the
loop shell passes in (NumPy per chunk on the CPU, cuda.local.array per thread on the GPU).
Recomputing the entries inside the loops instead (no scratch at all) was measured 8 % slower
per step on the CPU (2D drop of 23,324 and 3D drop of 49,744 particles).
"""

from __future__ import annotations

import math

from ..physics.boundary import (
    image_stress,
    mirror_coordinate,
    mirror_tensor,
    noslip_factor,
    wall_factor_patch,
    wall_image_temperature,
    wall_repulsion,
)
from ..physics.eos import vdw_internal_energy, vdw_pressure_repulsive, vdw_sound_speed_bound, vdw_vapour_density
from ..physics.kernels import (
    kernel_hyperbolic_dwdh,
    kernel_hyperbolic_dwdr,
    kernel_hyperbolic_w,
    kernel_hyperbolic_w_dwdr,
)
from ..physics.pairs import (
    cohesion_grad_h,
    density_gradient_pair,
    heat_flux_cleary,
    laplacian_pair,
    long_range_pair,
    pair_cohesion_rate,
    pair_stress_rate,
    smoothing_length_from_density,
    smoothing_length_newton,
    step_limit,
    stress_long,
    stress_pressure,
    viscous_pair,
)
from ..physics.particles import (
    counter_normal_pair,
    drag_response_time,
    ou_noise,
    relax_exact,
    surface_return,
    thermal_velocity_variance,
)
from ..physics.params import (
    IMG_NONE,
    IMG_WALL,
    KIND_BUFFER,
    KIND_FLUID,
    KIND_RIGID,
    P_ALPHA,
    P_BETA,
    P_COND_EPS,
    P_CV,
    P_ETA_L,
    P_ETA_V,
    P_GX,
    P_GY,
    P_GZ,
    P_ISOTHERMAL,
    P_KAPPA_L,
    P_KAPPA_V,
    P_KBAR,
    P_KORTEWEG,
    P_LAP_NORM,
    P_LR_FACTOR,
    P_LR_LENGTH,
    P_LR_MODE,
    P_NORMAL_AXIS,
    P_NOSLIP_BETA,
    P_PAT_C0,
    P_PAT_C1,
    P_PAT_C2,
    P_PAT_IN,
    P_PAT_OUT,
    P_PAT_RADIUS,
    P_PAT_WIDTH,
    P_PATTERN,
    P_RHO_L_REF,
    P_RHO_V_REF,
    P_T_HOLD,
    P_TOP_POS,
    P_TOP_PRESSURE,
    P_WALL,
    P_WALL_D,
    P_WALL_POS,
    P_WALL_R0,
    P_WALL_T,
    P_WALL_W,
)
from ..physics.compile import inline
from ..physics.transport import blend_phase


@inline
def axis_gap(o, f, c):
    """Gap along one axis between a point at offset f inside its cell and the cell o cells away."""
    if o > 0:
        return o * c - f
    if o < 0:
        return f - (o + 1) * c
    return 0.0


@inline
def pair_bound(ha, hb, k1, k2, c0, l1, l2, e0):
    """The largest separation at which a pass needs (a, b): the larger of two linear bounds
    k1 h_a + k2 h_b + c0 (short range) and l1 h_a + l2 h_b + e0 (long range, or zero)."""
    b1 = k1 * ha + k2 * hb + c0
    b2 = l1 * ha + l2 * hb + e0
    return b1 if b1 > b2 else b2


def axis_list(d, x, lo, c, n, reach, periodic, axt, axg):
    """Fill row d of axt / axg with the cells of axis d within ``reach`` of coordinate x and
    their gaps, in increasing order; return their count.  A periodic axis whose stencil would
    wrap onto itself is scanned once, cell by cell, at each cell's nearest image, so no pair is
    counted twice.  axt, axg: scratch (3, K) arrays of the loop shell (NumPy on the CPU,
    cuda.local.array on the GPU; the shell checks that K holds every list of the pair passes:
    a list longer than K, possible only for a point particle whose sampling length has doubled
    past the grid, is cut at K rather than written past the scratch)."""
    k = int(math.floor((x - lo) / c))
    if k < 0:
        k = 0
    elif k >= n:
        k = n - 1
    f = x - lo - k * c
    L = int(reach / c) + 1
    cnt = 0
    if periodic and 2 * L + 1 >= n:
        for t in range(n):
            o = t - k
            g = axis_gap(o, f, c)
            g2 = axis_gap(o - n, f, c)
            g3 = axis_gap(o + n, f, c)
            if g2 < g:
                g = g2
            if g3 < g:
                g = g3
            if g < reach and cnt < axt.shape[1]:
                axt[d, cnt] = t
                axg[d, cnt] = g
                cnt += 1
    else:
        for o in range(-L, L + 1):
            t = k + o
            if periodic:
                t = t % n
            elif t < 0 or t >= n:
                continue
            g = axis_gap(o, f, c)
            if g < reach and cnt < axt.shape[1]:
                axt[d, cnt] = t
                axg[d, cnt] = g
                cnt += 1
    return cnt


@inline
def cell_in_reach(cell, cell_start, hmax, ha, k1, k2, c0, l1, l2, e0, gap2):
    """A cell to visit: it holds particles, and its box (squared gap gap2 from the particle) lies
    within the pair bound of the largest h it holds."""
    if cell_start[cell + 1] == cell_start[cell]:
        return False
    b = pair_bound(ha, hmax[cell], k1, k2, c0, l1, l2, e0)
    return gap2 < b * b


@inline
def min_image(d, length, periodic):
    if periodic:
        half = 0.5 * length
        if d > half:
            return d - length
        if d < -half:
            return d + length
    return d


@inline
def separation(xa, ya, za, pos, b, length, periodic):
    """x_a - x_b (minimum image on periodic axes) and its squared length."""
    dx = min_image(xa - pos[0, b], length[0], periodic[0])
    dy = min_image(ya - pos[1, b], length[1], periodic[1])
    dz = min_image(za - pos[2, b], length[2], periodic[2])
    return dx, dy, dz, dx * dx + dy * dy + dz * dz


@inline
def flip(img, nax, dx, dy, dz):
    """Separation from a query point to b -> separation x_a - R x_b (normal component reversed)."""
    if img == IMG_NONE:
        return dx, dy, dz
    if nax == 0:
        return -dx, dy, dz
    if nax == 1:
        return dx, -dy, dz
    return dx, dy, -dz


@inline
def image_query(img, xa, ya, za, nax, par, reach):
    """The point whose ordinary neighbours are a's wall images (physics.boundary): a reflected
    through the wall plane; ok = False when there is no wall or it is out of reach."""
    if img == IMG_NONE:
        return True, xa, ya, za
    yp = par[P_WALL_POS]
    if nax == 0:
        dist = abs(xa - yp)
    elif nax == 1:
        dist = abs(ya - yp)
    else:
        dist = abs(za - yp)
    if par[P_WALL] < 0.5 or dist >= reach:
        return False, xa, ya, za
    if nax == 0:
        return True, mirror_coordinate(xa, yp), ya, za
    if nax == 1:
        return True, xa, mirror_coordinate(ya, yp), za
    return True, xa, ya, mirror_coordinate(za, yp)


def density_particle(
    a,
    pos,
    h,
    m,
    kind,
    par,
    dim,
    lo,
    length,
    periodic,
    csize,
    ncell,
    cell_start,
    hmax,
    hmax_all,
    lb0,
    lb1,
    lb2,
    axt,
    axg,
):
    """rho_a = sum_b m_b W(r_ab, h_ab) (self included), the long-range density
    rho~_a = sum_b m_b W(r_ab, H_ab) of the cohesion, d rho_a / d h_a (h_ab = (h_a + h_b)/2)
    and zeta_a = sum_b m_b dW/dH (r_ab, H_ab); the number of pairs met (self excluded).
    The wall's images count like any neighbour (their cohesive share scaled by the
    wall-attraction factor w).  rho~ counts the box only: buffer particles above the open top
    are outside, and their cohesion on the fluid is booked as work (the rates pass)."""
    mode = int(par[P_LR_MODE])
    lfac = par[P_LR_FACTOR]
    llen = par[P_LR_LENGTH]
    nax = int(par[P_NORMAL_AXIS])
    ha = h[a]
    reach = pair_bound(ha, hmax_all, 1.0, 1.0, 0.0, lb0, lb1, lb2)
    src = (pos, h, m, kind)
    sums = (0.0, 0.0, 0.0, 0.0, 0)
    for img in range(2):
        ok, xq, yq, zq = image_query(img, pos[0, a], pos[1, a], pos[2, a], nax, par, reach)
        if not ok:
            continue
        cf = image_weight(img, par)
        pat = image_pattern(img, par)
        ncx, ncy, ncz = stencil_lists(xq, yq, zq, reach, lo, csize, ncell, periodic, axt, axg)
        for j in range(ncx * ncy * ncz):
            cell = visit_cell(j, ncx, ncy, ncell, axt, axg, cell_start, hmax, ha, 1.0, 1.0, 0.0, lb0, lb1, lb2)
            if cell < 0:
                continue
            for b in range(cell_start[cell], cell_start[cell + 1]):
                t = density_pair(a, b, b, src, xq, yq, zq, ha, cf, pat, length, periodic, mode, lfac, llen, dim)
                if t[4] or t[5]:
                    sums = density_add(sums, t)
    return density_result(sums)


@inline
def density_add(sums, t):
    """A pair's terms (density_pair) added to the density sums (rho, rho~, d rho/dh, zeta, pairs),
    each range's only when the pair is in it (most pairs are in the long range only: adding their
    zeros cost 10 % of the 3D density pass)."""
    s, sl, sh, sz, cnt = sums
    if t[4]:
        s += t[0]
        sh += t[2]
    if t[5]:
        sl += t[1]
        sz += t[3]
    return s, sl, sh, sz, cnt + 1


@inline
def density_result(sums):
    """density_particle's sums -> (rho, rho~, d rho/dh, zeta, pairs): the self term is not a pair."""
    s, sl, sh, sz, cnt = sums
    return s, sl, sh, sz, cnt - 1


@inline
def image_weight(img, par):
    """The share of a wall image's cohesion (the wall-attraction factor w; 1 for a real pair)."""
    return par[P_WALL_W] if img == IMG_WALL else 1.0


def image_pattern(img, par):
    """The wettability patch as the pair functions take it: (on, radius, w_in, w_out, width, c0,
    c1, c2, normal axis); on only for the wall's images of a patterned wall (wall.pattern)."""
    return (
        img == IMG_WALL and par[P_PATTERN] > 0.5,
        par[P_PAT_RADIUS],
        par[P_PAT_IN],
        par[P_PAT_OUT],
        par[P_PAT_WIDTH],
        par[P_PAT_C0],
        par[P_PAT_C1],
        par[P_PAT_C2],
        int(par[P_NORMAL_AXIS]),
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
            s = mb * kernel_hyperbolic_w(r, 0.5 * sup, dim)
            sh = 0.5 * mb * kernel_hyperbolic_dwdh(r, 0.5 * sup, dim)
        if in_long:
            w = cf
            if pat[0]:
                w, gwx, gwy, gwz = image_pair_factor(pat, xq, yq, zq, dx, dy, dz, length, periodic)
            if kind[bs] != KIND_BUFFER or b == a:
                sl = w * mb * kernel_hyperbolic_w(r, Hab, dim)
            sz = w * mb * kernel_hyperbolic_dwdh(r, Hab, dim)
    return s, sl, sh, sz, in_short, in_long


def rates_particle(
    a, fields, out, grid, bodies, par, dim, hmax_all, l1, l2, e0, korteweg, conduction, grad_h, axt, axg
):
    """Accelerations and energy rates: short-range stress and conduction (h_ab), long-range
    cohesion (H_ab), body force; the wall's images as in physics.boundary.

    Per particle it also reports what crosses the boundaries (energy per unit time): q_wall, the
    conduction from the wall images (the heat through the wall); p_wall, the work of the wall
    images and of the wall's repulsion (zero but for viscous friction and the repulsion);
    p_top, the work (short and long range) and conduction of the buffer particles above the open
    top on this particle (the outside's flow work on the box); p_solid, the work of the rigid
    children's pressure on this fluid particle, which no energy equation carries
    (a child is not compressed): the scheme's energy error at body surfaces, booked to be seen."""
    # the arrays come as tuples: CPython passes a call of more than 30 arguments as *args, which
    # numba's CUDA inliner cannot take
    pos, vel, h, m, kind, rho, T, chi, S, C = fields
    body, bX, bR, ref = bodies
    lo, length, periodic, csize, ncell, cell_start, hmax = grid
    cst = rates_constants(par)
    ad = rates_own(a, fields, par, korteweg, grad_h)
    nax = cst[13]
    reach = pair_bound(ad[3], hmax_all, 1.0, 1.0, 0.0, l1, l2, e0)
    sums = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0)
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
                    sums = rates_add(
                        sums,
                        rates_pair(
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
                            conduction,
                            grad_h,
                        ),
                        geo,
                    )
    rates_finish(a, sums, fields, out, par)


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


@inline
def rates_constants(par):
    """The parameters the rates pairs read, once per particle; the viscosities and conductivities
    times the pair sums' normalisation P_LAP_NORM (cases.lattice.laplacian_norm)."""
    ln = par[P_LAP_NORM]
    return (
        par[P_ALPHA],
        par[P_BETA],
        par[P_KBAR],
        par[P_COND_EPS],
        int(par[P_LR_MODE]),
        par[P_LR_FACTOR],
        par[P_LR_LENGTH],
        ln * par[P_KAPPA_V],
        ln * par[P_KAPPA_L],
        par[P_RHO_V_REF],
        par[P_RHO_L_REF],
        ln * par[P_ETA_V],
        ln * par[P_ETA_L],
        int(par[P_NORMAL_AXIS]),
        par[P_WALL_T],
        par[P_NOSLIP_BETA],
    )


@inline
def rates_own(a, fields, par, korteweg, grad_h):
    """Particle a's own data in its rates pairs: (v, h, rho, T, kappa, S, chi, C, kind)."""
    pos, vel, h, m, kind, rho, T, chi, S, C = fields
    kappa_a = par[P_LAP_NORM] * blend_phase(rho[a], par[P_KAPPA_V], par[P_KAPPA_L], par[P_RHO_V_REF], par[P_RHO_L_REF])
    return (
        vel[0, a],
        vel[1, a],
        vel[2, a],
        h[a],
        rho[a],
        T[a],
        kappa_a,
        (S[0, a], S[1, a], S[2, a], S[3, a], S[4, a], S[5, a]),
        chi[a] if grad_h else 0.0,
        (C[0, a], C[1, a], C[2, a], C[3, a], C[4, a], C[5, a]) if korteweg else (0.0,) * 6,
        kind[a],
    )


@inline
def rates_range(a, b, bs, pos, h, q, ha, cst, length, periodic):
    """Whether neighbour b takes part in a's rates (rates_particle) and the pair's geometry:
    (ok, dx, dy, dz, r2, h_a + h_b, H_ab, in the short range, in the long range), the separation
    from a's query point (q: rates_pair) with the wall image's normal reversed.  b's data at slot
    bs of pos and h (the particle arrays, bs = b, or a tile staged in the GPU's shared memory)."""
    xq, yq, zq, img, cf, pat = q
    mode, lfac, llen, nax = cst[4], cst[5], cst[6], cst[13]
    if img == IMG_NONE and b == a:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, False
    dx, dy, dz, r2 = separation(xq, yq, zq, pos, bs, length, periodic)
    if r2 == 0.0:  # coincident particles exert no central force (direction undefined)
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, False
    dx, dy, dz = flip(img, nax, dx, dy, dz)
    hb = h[bs]
    sup = ha + hb
    Hab = long_range_pair(ha, hb, mode, lfac, llen)
    in_short = r2 < sup * sup
    in_long = r2 < 4.0 * Hab * Hab
    return in_short or in_long, dx, dy, dz, r2, sup, Hab, in_short, in_long


@inline
def rates_pair(
    a,
    b,
    bs,
    geo,
    vel,
    m,
    kind,
    rho,
    T,
    chi,
    S,
    C,
    gpos,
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
    conduction,
    grad_h,
):
    """Neighbour b of a in range (geo: rates_range): its terms of the rates sums of
    rates_particle, one entry per addition (RATES_TERMS; rates_add adds them in the order they
    arise, so a sum is the same to the last bit as if the terms were added where they are made).
    q = (xq, yq, zq, img, cf, pat): a or its wall image, the image's cohesive weight and, on a
    patterned wall, the patch (image_pattern: each image pair then has its own weight, and the
    weight's gradient adds the force alpha m_b W(r, H) grad w of the patch's edge); ad:
    rates_own(a); cst: rates_constants.  b's data are read at slot bs of vel ... C (the particle
    arrays, bs = b, or a tile staged in the GPU's shared memory); the rare reads of a fluid-child
    pair go to the particle positions gpos at a and b and to the bodies (body, bX, bR, ref).
    Written with one exit and the arrays one by one, not in tuples: on the CPU, an array taken
    from a tuple, or one held across many exits of an inlined function, is counted in and out of
    use at every pair (rates pass 4x, then 2.7x slower)."""
    axs = ays = azs = dew = dcs = pw = ptw = ps = deq = qw = ptq = axl = ayl = azl = dcl = ptl = 0.0
    xq, yq, zq, img, cf, pat = q
    vxa, vya, vza, ha, rhoa, Ta, kappa_a, Sa, chia, Ca, kinda = ad
    alpha, beta, kbar, eps, mode, lfac, llen, kv, kl, rv, rl, etav, etal, nax, T_wall, nbeta = cst
    ok, dx, dy, dz, r2, sup, Hab, in_short, in_long = geo
    r = math.sqrt(r2)
    mb = m[bs]
    kindb = kind[bs]
    # relative velocity in the work terms: the rate at which x_a - x_b' changes
    # (the geometric image velocity R v_b for a wall image, physics.boundary)
    vbx, vby, vbz = flip(img, nax, vel[0, bs], vel[1, bs], vel[2, bs])
    vx = vxa - vbx
    vy = vya - vby
    vz = vza - vbz
    outside = kindb == KIND_BUFFER and kinda != KIND_BUFFER
    if in_short:
        hab = 0.5 * sup
        fr = kernel_hyperbolic_dwdr(r, hab, dim) / r
        gx = fr * dx
        gy = fr * dy
        gz = fr * dz
        Sb = (S[0, bs], S[1, bs], S[2, bs], S[3, bs], S[4, bs], S[5, bs])
        if img == IMG_WALL:
            rb = rho[bs]
            s_iso = -vdw_pressure_repulsive(rb, T[bs], beta, kbar) / (rb * rb)
            if grad_h:
                s_iso -= chi[bs]
            Sb = image_stress(Sb, s_iso, nax, img)
        f = pair_stress_rate(Sa, Sb, mb, vx, vy, vz, gx, gy, gz)
        if img == IMG_NONE and kindb == KIND_RIGID and kinda != KIND_RIGID:
            ps = mb * (
                vx * (Sb[0] * gx + Sb[3] * gy + Sb[4] * gz)
                + vy * (Sb[3] * gx + Sb[1] * gy + Sb[5] * gz)
                + vz * (Sb[4] * gx + Sb[5] * gy + Sb[2] * gz)
            )
        if kinda != KIND_RIGID or kindb != KIND_RIGID:
            # viscous friction, pairwise (none inside or between rigid bodies)
            if img == IMG_WALL:  # no-slip image velocity -v_b
                wx = vxa + vel[0, bs]
                wy = vya + vel[1, bs]
                wz = vza + vel[2, bs]
            else:
                wx = vx
                wy = vy
                wz = vz
            rhob = rho[bs]
            fv = viscous_pair(
                mb,
                blend_phase(rhoa, etav, etal, rv, rl),
                blend_phase(rhob, etav, etal, rv, rl),
                rhoa,
                rhob,
                fr * r2,
                r2,
                hab,
                eps,
                dx,
                dy,
                dz,
                wx,
                wy,
                wz,
                dim,
            )
            bf = 1.0
            share = 0.5  # each particle of a pair takes half its dissipation
            if img == IMG_NONE and (kinda == KIND_RIGID or kindb == KIND_RIGID):
                # fluid-child: no-slip extrapolation into the body; the fluid
                # particle takes all the heat (a child's e changes by conduction only)
                fi = a if kindb == KIND_RIGID else b
                ci = b if fi == a else a
                B = body[ci]
                cx = min_image(gpos[0, fi] - bX[0, B], length[0], periodic[0])
                cy = min_image(gpos[1, fi] - bX[1, B], length[1], periodic[1])
                cz = min_image(gpos[2, fi] - bX[2, B], length[2], periodic[2])
                # the child's depth below its body's surface, R_B - |r0_c|
                depth = bR[B] - math.sqrt(ref[0, ci] ** 2 + ref[1, ci] ** 2 + ref[2, ci] ** 2)
                bf = noslip_factor(math.sqrt(cx * cx + cy * cy + cz * cz) - bR[B], depth, nbeta)
                share = 1.0
            f = (f[0] + bf * fv[0], f[1] + bf * fv[1], f[2] + bf * fv[2], f[3] + share * bf * fv[3])
        axs = f[0]
        ays = f[1]
        azs = f[2]
        # the grad-h part (chi) of S_a is cohesive work: it changes -alpha rho~
        # through dH/dt, not the thermal energy
        gv = mb * chia * (vx * gx + vy * gy + vz * gz)
        if kinda != KIND_RIGID:
            # a rigid child is not compressed: the work on it goes to its body's
            # motion, its thermal energy changes by conduction alone
            dew = f[3] - gv
            dcs = gv
        if img == IMG_WALL:
            pw = vxa * f[0] + vya * f[1] + vza * f[2] + f[3] - gv
        elif outside:
            ptw = vxa * f[0] + vya * f[1] + vza * f[2] + f[3] - gv
        if conduction:
            rhob = rho[bs]
            kappa_b = blend_phase(rhob, kv, kl, rv, rl)
            Tb = T[bs]
            if img == IMG_WALL:
                Tb = wall_image_temperature(T_wall, Tb)
            qh = heat_flux_cleary(kappa_a, kappa_b, mb, rhoa, rhob, Ta, Tb, fr * r2, r2, hab, eps)
            deq = qh
            if img == IMG_WALL:
                qw = qh
            elif outside:
                ptq = qh
    if in_long:
        fr = kernel_hyperbolic_dwdr(r, Hab, dim) / r
        gx = fr * dx
        gy = fr * dy
        gz = fr * dz
        if korteweg:
            Cb = (C[0, bs], C[1, bs], C[2, bs], C[3, bs], C[4, bs], C[5, bs])
            if img == IMG_WALL:
                Cb = mirror_tensor(Cb, nax)
            f = pair_stress_rate(Ca, Cb, mb, vx, vy, vz, gx, gy, gz)
        else:
            f = pair_cohesion_rate(alpha, mb, vx, vy, vz, gx, gy, gz)
        w = cf
        if pat[0]:
            # U = -alpha m_a m_b w_ab W(|x_a - R x_b|, H) for (a, b') and again for (b, a'): the
            # force on a has, beside w_ab 2 alpha m_b grad W, the part 2 alpha m_b W d w_ab / d x_a
            # = alpha m_b W grad w; the cohesive energy rate -alpha d rho~_a/dt gets its share
            # through the midpoint's motion, (v_a + v_b) / 2 along the wall
            w, gwx, gwy, gwz = image_pair_factor(pat, xq, yq, zq, dx, dy, dz, length, periodic)
            sw = alpha * mb * kernel_hyperbolic_w(r, Hab, dim)
            axl = sw * gwx
            ayl = sw * gwy
            azl = sw * gwz
            dcl = -0.5 * (axl * (vxa + vbx) + ayl * (vya + vby) + azl * (vza + vbz))
        axl += w * f[0]
        ayl += w * f[1]
        azl += w * f[2]
        dcl += w * f[3]
        if outside:
            # rho~ of the box leaves the buffer out: this force is external
            ptl = w * (vxa * f[0] + vya * f[1] + vza * f[2])
    return axs, ays, azs, dew, dcs, pw, ptw, ps, deq, qw, ptq, axl, ayl, azl, dcl, ptl


#: rates_pair's entries: the short-range force, work (thermal, cohesive grad-h, wall, top) and the
#: children's pressure work; the conduction (thermal, wall, top); the long-range force, work and
#: top work
RATES_TERMS = (
    "ax_s",
    "ay_s",
    "az_s",
    "de_work",
    "dc_gradh",
    "p_wall",
    "p_top_work",
    "p_solid",
    "de_heat",
    "q_wall",
    "p_top_heat",
    "ax_l",
    "ay_l",
    "az_l",
    "dc_long",
    "p_top_long",
)


@inline
def rates_add(sums, t, geo):
    """A pair's terms (rates_pair) added to the sums (ax, ay, az, de, dc, qw, pw, pt, ps, cnt):
    the short range's when the pair is in it (geo[7]), then the long range's (geo[8])."""
    ax, ay, az, de, dc, qw, pw, pt, ps, cnt = sums
    if geo[7]:
        ax += t[0]
        ay += t[1]
        az += t[2]
        de += t[3]
        dc += t[4]
        pw += t[5]
        pt += t[6]
        ps += t[7]
        de += t[8]
        qw += t[9]
        pt += t[10]
    if geo[8]:
        ax += t[11]
        ay += t[12]
        az += t[13]
        dc += t[14]
        pt += t[15]
    return ax, ay, az, de, dc, qw, pw, pt, ps, cnt + 1


def rates_finish(a, sums, fields, out, par):
    """The wall's repulsion and the body force added to a's rates sums, and the rates written."""
    pos, vel = fields[0], fields[1]
    m = fields[3]
    acc, dedt, dudt, q_wall, p_wall, p_top, p_solid, pairs = out
    ax, ay, az, de, dc, qw, pw, pt, ps, cnt = sums
    nax = int(par[P_NORMAL_AXIS])
    vxa = vel[0, a]
    vya = vel[1, a]
    vza = vel[2, a]
    if par[P_WALL] > 0.5:
        aw = wall_repulsion(pos[nax, a] - par[P_WALL_POS], par[P_WALL_R0], par[P_WALL_D])
        if aw != 0.0:
            if nax == 0:
                ax += aw
                pw += vxa * aw
            elif nax == 1:
                ay += aw
                pw += vya * aw
            else:
                az += aw
                pw += vza * aw
    acc[0, a] = ax + par[P_GX]
    acc[1, a] = ay + par[P_GY]
    acc[2, a] = az + par[P_GZ]
    dedt[a] = de
    dudt[a] = de + dc
    ma = m[a]
    q_wall[a] = ma * qw
    p_wall[a] = ma * pw
    p_top[a] = ma * pt
    p_solid[a] = ma * ps
    pairs[a] = cnt


# ---- per-particle stages without neighbours ------------------------------------------------
@inline
def state_update_particle(a, rho, rho_lr, drho_dh, e, u, T, h, m, par, dim, eps_k, update_h):
    """T from the thermal energy e = c_v T (or held, isothermal), u = e - alpha rho~ (the cohesive
    energy is -alpha rho~, with rho~ what the long-range kernel sees), and h from rho (a Newton
    step, smoothing_length_newton).  The integrated variable is the thermal part e, changed only
    by the short-range work and conduction: T never moves with the bookkeeping of rho~."""
    cv = par[P_CV]
    if par[P_ISOTHERMAL] > 0.5:
        T[a] = par[P_T_HOLD]
        e[a] = cv * T[a]
    else:
        T[a] = e[a] / cv
    u[a] = vdw_internal_energy(T[a], rho_lr[a], par[P_ALPHA], cv)
    if update_h:
        h[a] = smoothing_length_newton(h[a], m[a], rho[a], drho_dh[a], eps_k, dim)


@inline
def kick_particle(a, vel, acc, e, dedt, dt, dim, with_e):
    """v += dt a (and e += dt de/dt): half a kick of the velocity Verlet step."""
    for d in range(dim):
        vel[d, a] += dt * acc[d, a]
    if with_e:
        e[a] += dt * dedt[a]


@inline
def predict_particle(a, vel, acc, e, dedt, dt, dim, vel_out, e_out):
    """The predicted v*, e* at the end of the step, for the velocity-dependent rates."""
    for d in range(3):
        vel_out[d, a] = vel[d, a] + dt * acc[d, a] if d < dim else 0.0
    e_out[a] = e[a] + dt * dedt[a]


@inline
def drift_particle(a, pos, vel, dt, dim, lo, length, periodic):
    """x += dt v, wrapped on periodic axes."""
    for d in range(dim):
        x = pos[d, a] + dt * vel[d, a]
        if periodic[d]:
            y = x - lo[d]
            y -= length[d] * math.floor(y / length[d])
            if y >= length[d]:  # round-off at the upper edge
                y -= length[d]
            x = lo[d] + y
        pos[d, a] = x


def step_limit_particle(a, h, rho, T, vel, acc, pos, e, dedt, par, cfl, visc, therm, force, cool):
    """The largest step particle a allows (physics.pairs.step_limit), with the wall's two
    guards: inside the wall's short repulsion the length that matters is its range r0, not h (a
    vapour particle's h is many times r0); and a particle approaching the wall never covers more
    than a quarter of its gap in one step, so the repulsion is always felt before the plane is
    reached (fast hot vapour)."""
    c = vdw_sound_speed_bound(rho[a], T[a], par[P_BETA], par[P_KBAR], par[P_CV])
    vmag = math.sqrt(vel[0, a] ** 2 + vel[1, a] ** 2 + vel[2, a] ** 2)
    # the coefficients the rates pass acts with (its normalisation included)
    eta = par[P_LAP_NORM] * blend_phase(rho[a], par[P_ETA_V], par[P_ETA_L], par[P_RHO_V_REF], par[P_RHO_L_REF])
    kap = par[P_LAP_NORM] * blend_phase(rho[a], par[P_KAPPA_V], par[P_KAPPA_L], par[P_RHO_V_REF], par[P_RHO_L_REF])
    amag = math.sqrt(acc[0, a] ** 2 + acc[1, a] ** 2 + acc[2, a] ** 2)
    dt = step_limit(h[a], rho[a], c + vmag, eta, kap, par[P_CV], amag, cfl, visc, therm, force, e[a], dedt[a], cool)
    if par[P_WALL] > 0.5:
        nax = int(par[P_NORMAL_AXIS])
        r0 = par[P_WALL_R0]
        y = pos[nax, a] - par[P_WALL_POS]
        if y < r0 and amag > 0.0:
            df = force * math.sqrt(r0 / amag)
            if df < dt:
                dt = df
        vn = vel[nax, a]
        if y < 2.0 * r0 and vn < 0.0 and y > 0.0:
            dg = 0.25 * y / (-vn)
            if dg < dt:
                dt = dg
    return dt


# ---- the stencil as one flat loop (the passes below) ----------------------------------------
@inline
def stencil_lists(xq, yq, zq, reach, lo, csize, ncell, periodic, axt, axg):
    """The three per-axis cell lists of a query point (axis_list); their counts."""
    ncx = axis_list(0, xq, lo[0], csize[0], ncell[0], reach, periodic[0], axt, axg)
    ncy = axis_list(1, yq, lo[1], csize[1], ncell[1], reach, periodic[1], axt, axg)
    ncz = axis_list(2, zq, lo[2], csize[2], ncell[2], reach, periodic[2], axt, axg)
    return ncx, ncy, ncz


@inline
def visit_cell(j, ncx, ncy, ncell, axt, axg, cell_start, hmax, ha, k1, k2, c0, l1, l2, e0):
    """Cell j of a stencil, j = jx + ncx (jy + ncy jz) (x fastest, then y, then z), or -1 when it
    is empty or out of the pair bound (cell_in_reach).  Every pass loops
    ``for j in range(ncx * ncy * ncz)`` over its query point's stencil_lists."""
    jx = j % ncx
    jyz = j // ncx
    jy = jyz % ncy
    jz = jyz // ncy
    gx = axg[0, jx]
    gy = axg[1, jy]
    gz = axg[2, jz]
    cell = axt[0, jx] + ncell[0] * (axt[1, jy] + ncell[1] * axt[2, jz])
    if cell_in_reach(cell, cell_start, hmax, ha, k1, k2, c0, l1, l2, e0, gx * gx + (gy * gy + gz * gz)):
        return cell
    return -1


@inline
def tile_stencil(img, c, hc, hmax_all, l1, l2, e0, par, lo, csize, ncell, periodic, axt, axg):
    """The stencil of a whole cell (the GPU's tiles strategy: a block of threads takes cell c's
    particles and stages each neighbour cell once for all of them): the cells within the reach of
    any point of cell c's box, or of the box's wall image (img), hc the largest h in cell c.
    Returns (ok, ncx, ncy, ncz) with the per-axis lists in axt / axg as stencil_lists, each gap
    lowered to the smallest over the box, so visit_cell(..., hc, ...) keeps every cell that any
    particle of c would visit; each pair is then tested at its own separation, so the pairs met
    are exactly the gather's (only their order may differ)."""
    kx = c % ncell[0]
    ky = (c // ncell[0]) % ncell[1]
    kz = c // (ncell[0] * ncell[1])
    hw = 0.5 * max(csize[0], max(csize[1], csize[2]))
    reach = pair_bound(hc, hmax_all, 1.0, 1.0, 0.0, l1, l2, e0) + hw
    xc = lo[0] + (kx + 0.5) * csize[0]
    yc = lo[1] + (ky + 0.5) * csize[1]
    zc = lo[2] + (kz + 0.5) * csize[2]
    ok, xq, yq, zq = image_query(img, xc, yc, zc, int(par[P_NORMAL_AXIS]), par, reach)
    if not ok:
        return False, 0, 0, 0
    ncx, ncy, ncz = stencil_lists(xq, yq, zq, reach, lo, csize, ncell, periodic, axt, axg)
    nc = (ncx, ncy, ncz)
    for d in range(3):
        for j in range(nc[d]):
            g = axg[d, j] - 0.5 * csize[d]
            axg[d, j] = g if g > 0.0 else 0.0
    return True, ncx, ncy, ncz


@inline
def row_run(row, jx, ncx, ncy, ncell, axt, axg, cell_start, hmax, ha, k1, k2, c0, l1, l2, e0):
    """From position jx of stencil row ``row`` (the cells jx = 0..ncx-1 at fixed y and z,
    j = jx + ncx row as visit_cell), the next run of cells adjacent in memory: the first cell
    visit_cell keeps, and the cells after it while their x index goes up by one, to the last kept.
    Returns (b0, b1, jx_next): the particles [b0, b1) of the run (cells between two kept ones come
    along: a pair out of range is refused by its own test) and where the next run starts; b0 = b1
    when the row has no kept cell left.  The tiles stage a whole run at a time (fewer, fuller
    tiles and barriers than cell by cell)."""
    j0 = ncx * row
    while jx < ncx and visit_cell(j0 + jx, ncx, ncy, ncell, axt, axg, cell_start, hmax, ha, k1, k2, c0, l1, l2, e0) < 0:
        jx += 1
    if jx >= ncx:
        return 0, 0, ncx
    first = visit_cell(j0 + jx, ncx, ncy, ncell, axt, axg, cell_start, hmax, ha, k1, k2, c0, l1, l2, e0)
    last = first
    jx += 1
    while jx < ncx and axt[0, jx] == axt[0, jx - 1] + 1:
        cell = visit_cell(j0 + jx, ncx, ncy, ncell, axt, axg, cell_start, hmax, ha, k1, k2, c0, l1, l2, e0)
        if cell >= 0:
            last = cell
        jx += 1
    return cell_start[first], cell_start[last + 1], jx


def tile_next(cur, c, hc, hmax_all, l1, l2, e0, par, lo, csize, ncell, periodic, cell_start, hmax, axt, axg):
    """The tiles' walk over cell c's stencil, one run of particles at a time: cur = (img, row, jx,
    ncx, ncy, ncz) says where the walk stands (start from (-1, 0, 0, 0, 0, 0)); returns
    (b0, b1, cur) with [b0, b1) the next run (row_run), the real cells' runs first and then the
    wall image's (tile_stencil), and b0 = -1 when the walk is over.  Every thread of a block takes
    the same walk (it depends on the cell only), so they meet at the same barriers."""
    img, row, jx, ncx, ncy, ncz = cur
    while True:
        if img < 0 or row >= ncy * ncz:
            img += 1
            if img >= 2:
                return -1, -1, (img, row, jx, ncx, ncy, ncz)
            ok, ncx, ncy, ncz = tile_stencil(
                img, c, hc, hmax_all, l1, l2, e0, par, lo, csize, ncell, periodic, axt, axg
            )
            row = 0
            jx = 0
            if not ok:
                ncy = 0
            continue
        if jx >= ncx:
            row += 1
            jx = 0
            continue
        b0, b1, jx = row_run(row, jx, ncx, ncy, ncell, axt, axg, cell_start, hmax, hc, 1.0, 1.0, 0.0, l1, l2, e0)
        if b1 > b0:
            return b0, b1, (img, row, jx, ncx, ncy, ncz)


@inline
def cell_of(x, y, z, lo, csize, ncell):
    """The cell holding a point (clamped into the grid: the run's domain check stops a particle
    that has left a non-periodic box before the cells are built)."""
    c = 0
    stride = 1
    xs = (x, y, z)
    for d in range(3):
        k = int(math.floor((xs[d] - lo[d]) / csize[d]))
        if k < 0:
            k = 0
        elif k >= ncell[d]:
            k = ncell[d] - 1
        c += k * stride
        stride *= ncell[d]
    return c


def cell_hmax(c, cell_start, h):
    """The largest h in cell c (0 for an empty cell)."""
    mx = 0.0
    for j in range(cell_start[c], cell_start[c + 1]):
        if h[j] > mx:
            mx = h[j]
    return mx


# ---- gradients (per-particle stresses) -----------------------------------------------------
def gradient_particle(a, fields, out, grid, par, dim, hmax_all, l1, l2, e0, korteweg, grad_h, axt, axg):
    """Per particle: the short-range pressure stress S = -p_r/rho^2 I (with the grad-h term chi of
    the adaptive cohesion); with Korteweg, grad rho and lap rho over the long range (wall images
    included) -> long stress C = M_H/rho^2 (l1, l2, e0: the long-range bound, zero without
    Korteweg).  The viscous stress is not a per-particle tensor: the rates pass applies it
    pairwise (physics.pairs.viscous_pair).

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
    gradient_own(a, fields, out, par, dim, grad_h)
    if not korteweg:
        out[5][a] = 0  # pairs
        return
    lfac = par[P_LR_FACTOR]
    ha = h[a]
    rhoa = rho[a]
    eps = par[P_COND_EPS]
    mode = int(par[P_LR_MODE])
    llen = par[P_LR_LENGTH]
    nax = int(par[P_NORMAL_AXIS])
    reach = pair_bound(ha, hmax_all, 1.0, 1.0, 0.0, l1, l2, e0)
    src = (pos, h, m, rho)
    sums = (0.0, 0.0, 0.0, 0.0, 0)
    for img in range(2):
        ok, xq, yq, zq = image_query(img, pos[0, a], pos[1, a], pos[2, a], nax, par, reach)
        if not ok:
            continue
        ncx, ncy, ncz = stencil_lists(xq, yq, zq, reach, lo, csize, ncell, periodic, axt, axg)
        for j in range(ncx * ncy * ncz):
            cell = visit_cell(j, ncx, ncy, ncell, axt, axg, cell_start, hmax, ha, 1.0, 1.0, 0.0, l1, l2, e0)
            if cell < 0:
                continue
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
    """a's pressure stress S (with chi, the grad-h term of the adaptive cohesion)."""
    pos, kind, h, m, rho, T, drho_dh, zeta = fields
    chi_out, S = out[0], out[1]
    chi = 0.0
    if grad_h:
        chi = cohesion_grad_h(par[P_ALPHA], par[P_LR_FACTOR], zeta[a], h[a], rho[a], drho_dh[a], dim)
    chi_out[a] = chi
    put_tensor(S, a, stress_pressure(rho[a], T[a], par[P_BETA], par[P_KBAR], chi))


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
    put_tensor(C, a, stress_long(rhoa, gr0, gr1, gr2, lap, par[P_KORTEWEG], par[P_ALPHA]))


# ---- the open top's buffer -------------------------------------------------------------------
def buffer_particle(a, fields, grid, par, dim, hmax_all, eps_k, axt, axg):
    """Open top (physics.boundary): a buffer particle takes the fluid's density, temperature and
    velocity at the plane below it (zero normal gradient): a Shepard average over the fluid
    particles around the point of the plane under it, each with its pair's kernel
    W(r, (h_q + h_b)/2); then its h from that density, and no rates of its own.  With a pressure
    outlet (P_TOP_PRESSURE > 0) the density is instead the vapour density of that pressure at the
    interpolated temperature.  Only fluid particles are read and only buffer particles written,
    so the particles of a pass can run in any order."""
    pos, vel, h, m, kind, rho, T, e, acc, dedt = fields
    lo, length, periodic, csize, ncell, cell_start, hmax = grid
    if kind[a] != KIND_BUFFER:
        return
    nax = int(par[P_NORMAL_AXIS])
    top = par[P_TOP_POS]
    xq = top if nax == 0 else pos[0, a]
    yq = top if nax == 1 else pos[1, a]
    zq = top if nax == 2 else pos[2, a]
    hq = h[a]
    reach = pair_bound(hq, hmax_all, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0)
    ncx, ncy, ncz = stencil_lists(xq, yq, zq, reach, lo, csize, ncell, periodic, axt, axg)
    sw = 0.0
    s_rho = 0.0
    s_T = 0.0
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    for j in range(ncx * ncy * ncz):
        cell = visit_cell(j, ncx, ncy, ncell, axt, axg, cell_start, hmax, hq, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0)
        if cell < 0:
            continue
        for b in range(cell_start[cell], cell_start[cell + 1]):
            if kind[b] != KIND_FLUID:
                continue
            dx, dy, dz, r2 = separation(xq, yq, zq, pos, b, length, periodic)
            sup = hq + h[b]
            if r2 < sup * sup:
                w = m[b] / rho[b] * kernel_hyperbolic_w(math.sqrt(r2), 0.5 * sup, dim)
                sw += w
                s_rho += w * rho[b]
                s_T += w * T[b]
                s0 += w * vel[0, b]
                s1 += w * vel[1, b]
                s2 += w * vel[2, b]
    if sw > 0.0:
        rho[a] = s_rho / sw
        T[a] = s_T / sw
        if par[P_TOP_PRESSURE] > 0.0:  # pressure outlet: the density that gives p_out at this temperature
            rho[a] = vdw_vapour_density(par[P_TOP_PRESSURE], T[a], par[P_ALPHA], par[P_BETA], par[P_KBAR])
        e[a] = par[P_CV] * T[a]
        vel[0, a] = s0 / sw
        vel[1, a] = s1 / sw
        vel[2, a] = s2 / sw
        h[a] = smoothing_length_from_density(m[a], rho[a], eps_k, dim)
    acc[0, a] = 0.0
    acc[1, a] = 0.0
    acc[2, a] = 0.0
    dedt[a] = 0.0


#: the open top's selections (top_select; boundaries.open_top_exchange)
TOP_CROSSING, TOP_BUFFERED, TOP_KEPT = 0, 1, 2


def top_select(kind, y, top, edge, which):
    """Whether a particle of ``kind`` at height y belongs to the open top's selection ``which``:
    TOP_CROSSING, crossing the plane at ``top`` (a non-buffer particle at or above it leaves the
    box, a buffer particle below it enters); TOP_BUFFERED, a buffer particle; TOP_KEPT, not a
    buffer particle at or beyond the buffer layer's outer edge (those are deleted)."""
    buf = kind == KIND_BUFFER
    if which == TOP_CROSSING:
        return (buf and y < top) or ((not buf) and y >= top)
    if which == TOP_BUFFERED:
        return buf
    return not (buf and y >= edge)


@inline
def freeze_buffer_particle(a, kind, acc, dedt, q_wall, p_wall, p_top):
    """A buffer particle above the open top has no rates of its own (its state is the plane's)."""
    if kind[a] == KIND_BUFFER:
        acc[0, a] = 0.0
        acc[1, a] = 0.0
        acc[2, a] = 0.0
        dedt[a] = 0.0
        q_wall[a] = 0.0
        p_wall[a] = 0.0
        p_top[a] = 0.0


# ---- the contact line ------------------------------------------------------------------------
def pin_particle(a, pos, vel, acc, rho, kind, m, out_ke, pin, dim):
    """A pinned contact line (wall.contact_line: hysteresis): a fluid particle of the wall layer
    (height below ``layer``) that is liquid (rho > rho_mid) and lies at least ``r_in`` from the pin
    axis along the wall (the ring of the line's liquid and anything beyond it) is held at rest by
    the wall's static friction: its velocity and acceleration are set to zero.  A held particle
    then does no work and none is done on it; out_ke[a] is the kinetic energy the hold took from
    it now (nonzero when it was caught moving), which the run books as wall work.
    pin = (cx, cy, cz, r_in, layer, rho_mid, wall_pos, normal axis)."""
    cx, cy, cz, r_in, layer, rho_mid, wall_pos, nax = pin
    out_ke[a] = 0.0
    if kind[a] != KIND_FLUID or rho[a] <= rho_mid:
        return
    if nax == 1:
        hgt = pos[1, a] - wall_pos
        lat2 = (pos[0, a] - cx) ** 2
    elif nax == 2:
        hgt = pos[2, a] - wall_pos
        lat2 = (pos[0, a] - cx) ** 2 + (pos[1, a] - cy) ** 2
    else:
        hgt = pos[0, a] - wall_pos
        lat2 = (pos[1, a] - cy) ** 2 + (pos[2, a] - cz) ** 2
    if hgt >= layer or lat2 < r_in * r_in:
        return
    ke = 0.0
    for d in range(dim):
        ke += vel[d, a] * vel[d, a]
        vel[d, a] = 0.0
        acc[d, a] = 0.0
    out_ke[a] = 0.5 * m[a] * ke


# ---- point particles -------------------------------------------------------------------------
def points_sample_particle(p, pts, fluid, grid, par, dim, hmax_all, eps_k, axt, axg):
    """Fluid velocity, density, temperature and viscosity at a suspended point particle: Shepard interpolation
    sum_b (m_b/rho_b) W(r, h_p) f_b / sum_b (m_b/rho_b) W(r, h_p) over the fluid, a gather with the
    particle's own sampling length h_p = eps_k (m/rho)^(1/d) of the density it saw last (so a
    particle in the liquid searches a liquid neighbourhood, not the vapour's reach); h_p doubles
    until the kernel holds a fluid particle.  Normalised, so no images are needed at the wall."""
    ppos, pstate, ph, out_u, out_rho, out_mu, out_T = pts
    pos, vel, h, m, kind, rho, T = fluid
    lo, length, periodic, csize, ncell, cell_start, hmax = grid
    if pstate[p] != 0:
        return
    xq = ppos[0, p]
    yq = ppos[1, p]
    zq = ppos[2, p]
    hp = ph[p]
    sw = 0.0
    sr = 0.0
    st = 0.0
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    mm = 0.0
    for _attempt in range(8):
        reach = 2.0 * hp
        ncx, ncy, ncz = stencil_lists(xq, yq, zq, reach, lo, csize, ncell, periodic, axt, axg)
        sw = 0.0
        sr = 0.0
        st = 0.0
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        mm = 0.0
        for j in range(ncx * ncy * ncz):
            cell = visit_cell(j, ncx, ncy, ncell, axt, axg, cell_start, hmax, hp, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0)
            if cell < 0:
                continue
            for b in range(cell_start[cell], cell_start[cell + 1]):
                if kind[b] == KIND_BUFFER:
                    continue
                dx, dy, dz, r2 = separation(xq, yq, zq, pos, b, length, periodic)
                if r2 < 4.0 * hp * hp:
                    w = m[b] / rho[b] * kernel_hyperbolic_w(math.sqrt(r2), hp, dim)
                    sw += w
                    sr += w * rho[b]
                    st += w * T[b]
                    s0 += w * vel[0, b]
                    s1 += w * vel[1, b]
                    s2 += w * vel[2, b]
                    mm = m[b]
        if sw > 0.0:
            break
        hp *= 2.0
    if sw > 0.0:
        out_rho[p] = sr / sw
        out_T[p] = st / sw
        out_u[0, p] = s0 / sw
        out_u[1, p] = s1 / sw
        out_u[2, p] = s2 / sw
        ph[p] = smoothing_length_from_density(mm, out_rho[p], eps_k, dim)
    else:  # no fluid within reach (cannot happen inside the box): no drag
        out_rho[p] = 0.0
        out_T[p] = 0.0
        out_u[0, p] = 0.0
        out_u[1, p] = 0.0
        out_u[2, p] = 0.0
    out_mu[p] = blend_phase(out_rho[p], par[P_ETA_V], par[P_ETA_L], par[P_RHO_V_REF], par[P_RHO_L_REF])


def points_surface_particle(p, pts, fluid, grid, par, dim, hs, hmax_all, wedge, axt, axg):
    """The fluid's summation density rho_s(x) = sum_b m_b W(|x - x_b|, h_s) at a suspended point
    particle, wall images included, and its gradient: the field whose level set rho_s = rho_mid is
    the liquid's surface for confinement (physics.particles.surface_return).  One fixed length h_s
    (the liquid's smoothing length) resolves the surface at the liquid's spacing; a Shepard average
    of the particles' densities, as the drag samples, is no use there: outside the liquid its few,
    sparse vapour neighbours leave it near the liquid's value up to a kernel's reach away.

    With ``wedge`` also rho_s at the wedge probe, the point one particle diameter above the wall
    beneath the particle: where it is below rho_mid the liquid there is thinner than the particle
    (the wedge at the contact line), and a held particle is jammed against the wall."""
    ppos, pstate, d_p, out_rs, out_grad, out_rw = pts
    if pstate[p] != 0:
        return
    rs, g0, g1, g2 = surface_sum(ppos[0, p], ppos[1, p], ppos[2, p], fluid, grid, par, dim, hs, axt, axg)
    out_rs[p] = rs
    out_grad[0, p] = g0
    out_grad[1, p] = g1
    out_grad[2, p] = g2
    if wedge:
        nax = int(par[P_NORMAL_AXIS])
        q0 = ppos[0, p]
        q1 = ppos[1, p]
        q2 = ppos[2, p]
        hw = par[P_WALL_POS] + d_p[p]
        if nax == 0:
            q0 = hw
        elif nax == 1:
            q1 = hw
        else:
            q2 = hw
        rw, g0, g1, g2 = surface_sum(q0, q1, q2, fluid, grid, par, dim, hs, axt, axg)
        out_rw[p] = rw


def surface_sum(x, y, z, fluid, grid, par, dim, hs, axt, axg):
    """sum_b m_b W(|x - x_b|, hs) over the fluid and its wall images at the point (x, y, z), and its
    gradient: (rho_s, g0, g1, g2)."""
    pos, m, kind = fluid
    lo, length, periodic, csize, ncell, cell_start, hmax = grid
    nax = int(par[P_NORMAL_AXIS])
    rs = 0.0
    g0 = 0.0
    g1 = 0.0
    g2 = 0.0
    for img in range(2):
        ok, xq, yq, zq = image_query(img, x, y, z, nax, par, 2.0 * hs)
        if not ok:
            continue
        ncx, ncy, ncz = stencil_lists(xq, yq, zq, 2.0 * hs, lo, csize, ncell, periodic, axt, axg)
        for j in range(ncx * ncy * ncz):
            cell = visit_cell(j, ncx, ncy, ncell, axt, axg, cell_start, hmax, hs, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0)
            if cell < 0:
                continue
            for b in range(cell_start[cell], cell_start[cell + 1]):
                if kind[b] == KIND_BUFFER:
                    continue
                dx, dy, dz, r2 = separation(xq, yq, zq, pos, b, length, periodic)
                if r2 < 4.0 * hs * hs:
                    dx, dy, dz = flip(img, nax, dx, dy, dz)
                    r = math.sqrt(r2)
                    w, dw = kernel_hyperbolic_w_dwdr(r, hs, dim)
                    rs += m[b] * w
                    if r > 0.0:
                        fg = m[b] * dw / r
                        g0 += fg * dx
                        g1 += fg * dy
                        g2 += fg * dz
    return rs, g0, g1, g2


def _deposit(p, ppos, pvel, pstate, pevent_t, nax, wall_pos, r_p, t):
    """Point particle p deposits: on the wall (height r_p), at rest, at time t."""
    ppos[nax, p] = wall_pos + r_p
    pvel[0, p] = 0.0
    pvel[1, p] = 0.0
    pvel[2, p] = 0.0
    pstate[p] = 1
    pevent_t[p] = t


def points_update_particle(p, pts, g, dt, t0, dim, geom, capture, noise):
    """Advance a suspended point particle over dt by the exact relaxation (physics.particles),
    with Brownian motion its exact Ornstein–Uhlenbeck update; a particle that comes within the
    adhesion distance of the wall (height <= radius + adhesion) deposits there, frozen, at the
    time it arrived; one that crosses the open top escapes.  States: 0 suspended, 1 deposited,
    2 escaped.

    With confinement, a particle held by the liquid (its summation density rho_s >= rho_mid) that
    now finds rho_s < rho_mid is first put back on the liquid's surface (surface_return) and
    moves with the fluid there; if no surface is within its kernel's reach the liquid has gone:
    within ``release`` of the wall it is left there, deposited (at this step's start), elsewhere
    it is free and drifts with the vapour.  With ``wedge``, a held particle whose wedge probe
    (points_surface_particle) finds the liquid beneath it thinner than its diameter deposits on
    the wall beneath it (at this step's start).

    With ``reflect`` the wall repels instead of holding: a particle's path that would bring it
    into contact (height below its radius) is mirrored at the contact height, its normal velocity
    reversed (a specular bounce), and it stays suspended; only the wedge or the liquid's leaving
    deposits it.

    geom: (normal axis, wall?, wall position, top?, top position, lo, length, periodic);
    capture: (confine, h_s, rho_mid, release, adhesion, wedge, reflect); noise: (brownian?, seed, step):
    the random numbers are counter-based (physics.particles.counter_normal_pair) on the
    particle's id and the step, so a run and its resumption draw the same ones."""
    ppos, pvel, pstate, pevent_t, u, rho_f, mu_f, T_f, d_p, rho_p, pid, liquid, rho_s, grad, rho_w = pts
    nax, wall, wall_pos, top, top_pos, lo, length, periodic = geom
    confine, h_s, rho_mid, release, adhesion, wedge, reflect = capture
    brownian, seed, step = noise
    if pstate[p] != 0:
        return
    r_p = 0.5 * d_p[p]
    # the height below which the wall holds a particle; a repelling wall holds none on contact
    stick = -1e300 if reflect else r_p + adhesion
    if confine:
        if rho_s[p] >= rho_mid:
            liquid[p] = True
        elif liquid[p]:
            ok, sx, sy, sz = surface_return(rho_s[p], rho_mid, grad[0, p], grad[1, p], grad[2, p], h_s)
            if ok:
                ppos[0, p] += sx
                ppos[1, p] += sy
                ppos[2, p] += sz
                pvel[0, p] = u[0, p]
                pvel[1, p] = u[1, p]
                pvel[2, p] = u[2, p]
            else:
                liquid[p] = False
                if wall and ppos[nax, p] - wall_pos <= release:
                    _deposit(p, ppos, pvel, pstate, pevent_t, nax, wall_pos, r_p, t0)
                    return
        if wall and liquid[p] and (ppos[nax, p] - wall_pos <= stick or (wedge and rho_w[p] < rho_mid)):
            _deposit(p, ppos, pvel, pstate, pevent_t, nax, wall_pos, r_p, t0)
            return
    if rho_f[p] > 0.0:
        sx = u[0, p] - pvel[0, p]
        sy = u[1, p] - pvel[1, p]
        sz = u[2, p] - pvel[2, p]
        slip = math.sqrt(sx * sx + sy * sy + sz * sz)
        tau = drag_response_time(rho_p[p], d_p[p], rho_f[p], mu_f[p], slip)
    else:
        tau = 1e300
    s_vv = 0.0
    s_xv = 0.0
    s_xx = 0.0
    if brownian and tau < 1e299 and T_f[p] > 0.0:
        s_vv, s_xv, s_xx = ou_noise(thermal_velocity_variance(T_f[p], rho_p[p], d_p[p]), tau, dt)
    y_old = ppos[nax, p]
    d0 = 0.0
    d1 = 0.0
    d2 = 0.0
    for d in range(dim):
        if tau < 1e299:
            vn, dd = relax_exact(pvel[d, p], u[d, p], g[d], tau, dt)
        else:
            vn = pvel[d, p] + g[d] * dt
            dd = pvel[d, p] * dt + 0.5 * g[d] * dt * dt
        if s_vv > 0.0:
            n1, n2 = counter_normal_pair(seed, pid[p], step, d)
            vn += s_vv * n1
            dd += s_xv * n1 + s_xx * n2
        pvel[d, p] = vn
        if d == 0:
            d0 = dd
        elif d == 1:
            d1 = dd
        else:
            d2 = dd
    dn = d0 if nax == 0 else (d1 if nax == 1 else d2)
    y_new = y_old + dn
    if wall and reflect and y_new - wall_pos < r_p:
        # a specular bounce at the contact height wall_pos + r_p (from below it: put there)
        y_ref = 2.0 * (wall_pos + r_p) - y_new if y_old - wall_pos >= r_p else wall_pos + r_p
        dn = y_ref - y_old
        y_new = y_ref
        pvel[nax, p] = -pvel[nax, p]
        if nax == 0:
            d0 = dn
        elif nax == 1:
            d1 = dn
        else:
            d2 = dn
    frac = 1.0
    event = 0
    if wall and y_new - wall_pos <= stick:
        # reached the wall's adhesion distance during the step: stop where the path reaches it
        if dn < 0.0 and y_old - wall_pos > stick:
            frac = (y_old - wall_pos - stick) / (-dn)
        else:
            frac = 0.0
        event = 1
    elif top and y_new >= top_pos:
        frac = (top_pos - y_old) / dn if dn > 0.0 else 0.0
        event = 2
    for d in range(dim):
        x = ppos[d, p] + frac * (d0 if d == 0 else (d1 if d == 1 else d2))
        if periodic[d]:
            y = x - lo[d]
            y -= length[d] * math.floor(y / length[d])
            if y >= length[d]:
                y -= length[d]
            x = lo[d] + y
        ppos[d, p] = x
    if event == 1:
        ppos[nax, p] = wall_pos + r_p
        pvel[0, p] = 0.0
        pvel[1, p] = 0.0
        pvel[2, p] = 0.0
    if event != 0:
        pstate[p] = event
        pevent_t[p] = t0 + frac * dt


# ---- rigid bodies' children ------------------------------------------------------------------
@inline
def child_offset(c, body, ref, Q):
    """A child's offset from its body's centre in the lab frame, Q_B r0_c."""
    B = body[c]
    r0 = ref[0, c]
    r1 = ref[1, c]
    r2 = ref[2, c]
    return (
        Q[B, 0, 0] * r0 + Q[B, 0, 1] * r1 + Q[B, 0, 2] * r2,
        Q[B, 1, 0] * r0 + Q[B, 1, 1] * r1 + Q[B, 1, 2] * r2,
        Q[B, 2, 0] * r0 + Q[B, 2, 1] * r1 + Q[B, 2, 2] * r2,
    )


def child_velocity_particle(c, out, body, ref, Q, V, omega):
    """out_c = V_B + omega_B x r_c: a child moves with its body (nothing for a fluid particle)."""
    if body[c] < 0:
        return
    B = body[c]
    rx, ry, rz = child_offset(c, body, ref, Q)
    out[0, c] = V[0, B] + (omega[1, B] * rz - omega[2, B] * ry)
    out[1, c] = V[1, B] + (omega[2, B] * rx - omega[0, B] * rz)
    out[2, c] = V[2, B] + (omega[0, B] * ry - omega[1, B] * rx)


def child_place_particle(c, pos, vel, body, ref, Q, X, V, omega, dim, lo, length, periodic):
    """A child's position X_B + r_c (wrapped on periodic axes) and velocity from its body's."""
    if body[c] < 0:
        return
    B = body[c]
    r = child_offset(c, body, ref, Q)
    for d in range(3):
        x = X[d, B] + r[d]
        if d < dim and periodic[d]:
            y = x - lo[d]
            y -= length[d] * math.floor(y / length[d])
            if y >= length[d]:
                y -= length[d]
            x = lo[d] + y
        pos[d, c] = x
    child_velocity_particle(c, vel, body, ref, Q, V, omega)


def child_load(c, body, ref, Q, m, acc, gx, gy, gz):
    """The force m_c (a_c - g) the fluid puts on a child and its torque r_c x f about the body's
    centre (the body force is the body's own, not the fluid's)."""
    rx, ry, rz = child_offset(c, body, ref, Q)
    fx = m[c] * (acc[0, c] - gx)
    fy = m[c] * (acc[1, c] - gy)
    fz = m[c] * (acc[2, c] - gz)
    return fx, fy, fz, ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx
