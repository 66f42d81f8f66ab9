"""The rates pass: each particle's acceleration, d e/dt and d u/dt from its pairs (pressure, cohesion,
viscosity, conduction, the wall's images and repulsion, the open top's work and heat, the children's
pressure work)."""

from __future__ import annotations

import math

from ...physics.boundary import image_stress, mirror_tensor, noslip_factor, wall_image_temperature, wall_repulsion
from ...physics.compile import inline
from ...physics.eos import vdw_pressure_repulsive
from ...physics.kernels import kernel_hyperbolic_dwdr, kernel_hyperbolic_w
from ...physics.pairs import (
    cohesion_variational_pair,
    heat_flux_cleary,
    long_range_pair,
    pair_cohesion_rate,
    pair_pressure_own,
    pair_stress_rate,
    viscous_coefficient,
    viscous_pair_from,
)
from ...physics.params import (
    IMG_NONE,
    IMG_WALL,
    KIND_BUFFER,
    KIND_RIGID,
    LR_VARIATIONAL,
)
from ...physics.transport import blend_phase
from .density import image_pair_factor, image_pattern, image_weight
from .neighbours import flip, min_image, pair_reach, separation, walk_cell, walk_image
from .records import ImageQuery, PairGeometry, RatesConstants, RatesOwn, RatesTerms


def rates_particle(a, fields, out, grid, bodies, par, dim, hmax_all, lb, flags, axt, axg):
    """Accelerations and energy rates: short-range stress and conduction (h_ab), long-range
    cohesion (H_ab), body force; the wall's images as in physics.boundary.  ``lb``: the pair
    bound (k1, k2, c0, l1, l2, e0, base.long_bound); ``flags``: (korteweg, conduction, chi), chi
    when the per-particle chi is read (the adaptive mode's grad-h term, or the variational phi).

    Per particle it also reports what crosses the boundaries (energy per unit time): q_wall, the
    conduction from the wall images (the heat through the wall); p_wall, the work of the wall
    images and of the wall's repulsion (zero but for viscous friction and the repulsion);
    p_top, the work (short and long range) and conduction of the buffer particles above the open
    top on this particle (the outside's flow work on the box); p_solid, on a rigid child, minus the
    thermal share of its pairs' pressure work it would take as fluid, which no energy equation
    carries (a child is not compressed): the scheme's energy error at body surfaces, booked to be seen."""
    # the arrays come as tuples: CPython passes a call of more than 30 arguments as *args, which
    # numba's CUDA inliner cannot take
    pos, vel, h, m, kind, rho, T, chi, S, C = fields
    lo, length, periodic, csize, ncell, cell_start, hmax = grid
    korteweg, conduction, grad_h = flags
    cst = rates_constants(par)
    ad = rates_own(a, fields, par, korteweg, grad_h)
    src = (vel, m, kind, rho, T, chi, S, C)
    body, bX, bR, ref = bodies
    links = (pos, body, bX, bR, ref)
    bound = lb
    reach = pair_reach(ad.h, hmax_all, lb)
    sums = rates_zero()
    for img in range(2):
        st = walk_image(img, pos[0, a], pos[1, a], pos[2, a], reach, par, grid, axt, axg)
        q = ImageQuery(st.xq, st.yq, st.zq, img, image_weight(img, par), image_pattern(img, par))
        for j in range(st.ncx * st.ncy * st.ncz):
            cell = walk_cell(j, st, ad.h, bound, grid, axt, axg)
            if cell >= 0:
                for b in range(cell_start[cell], cell_start[cell + 1]):
                    geo = rates_range(a, b, b, pos, h, q, ad.h, cst, length, periodic)
                    if geo.ok:
                        t = rates_pair(a, b, b, geo, src, links, q, ad, cst, length, periodic, dim, flags)
                        sums = rates_add(sums, t, geo)
    rates_finish(a, sums, fields, out, par)


@inline
def rates_zero():
    """The rates sums before the first pair (rates_add)."""
    return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0)


@inline
def rates_constants(par):
    """The parameters the rates pairs read, once per particle; the viscosities and conductivities
    times the pair sums' normalisation par.lap_norm (cases.lattice.laplacian_norm)."""
    ln = par.lap_norm
    return RatesConstants(
        par.alpha,
        par.beta,
        par.kbar,
        par.cond_eps,
        par.lr_mode,
        par.lr_factor,
        par.lr_length,
        ln * par.kappa_v,
        ln * par.kappa_l,
        par.rho_v_ref,
        par.rho_l_ref,
        ln * par.eta_v,
        ln * par.eta_l,
        par.normal_axis,
        par.wall_t,
        par.noslip_beta,
    )


@inline
def rates_own(a, fields, par, korteweg, grad_h):
    """Particle a's own data in its rates pairs (RatesOwn)."""
    pos, vel, h, m, kind, rho, T, chi, S, C = fields
    kappa_a = par.lap_norm * blend_phase(rho[a], par.kappa_v, par.kappa_l, par.rho_v_ref, par.rho_l_ref)
    # a's viscosity once here, not in every one of its pairs (rates_pair)
    ln = par.lap_norm
    eta_a = blend_phase(rho[a], ln * par.eta_v, ln * par.eta_l, par.rho_v_ref, par.rho_l_ref)
    return RatesOwn(
        vel[0, a],
        vel[1, a],
        vel[2, a],
        h[a],
        rho[a],
        T[a],
        kappa_a,
        eta_a,
        (S[0, a], S[1, a], S[2, a], S[3, a], S[4, a], S[5, a]),
        chi[a] if grad_h else 0.0,
        (C[0, a], C[1, a], C[2, a], C[3, a], C[4, a], C[5, a]) if korteweg else (0.0,) * 6,
        kind[a],
    )


@inline
def rates_range(a, b, bs, pos, h, q, ha, cst, length, periodic):
    """Whether neighbour b takes part in a's rates (rates_particle) and the pair's geometry
    (PairGeometry) from a's query point q (ImageQuery).  b's data at slot bs of pos and h (the
    particle arrays, bs = b, or a tile staged in the GPU's shared memory)."""
    img = q.img
    if img == IMG_NONE and b == a:
        return PairGeometry(False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, False)
    dx, dy, dz, r2 = separation(q.x, q.y, q.z, pos, bs, length, periodic)
    if r2 == 0.0:  # coincident particles exert no central force (direction undefined)
        return PairGeometry(False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, False)
    dx, dy, dz = flip(img, cst.normal_axis, dx, dy, dz)
    hb = h[bs]
    sup = ha + hb
    Hab = long_range_pair(ha, hb, cst.lr_mode, cst.lr_factor, cst.lr_length)
    in_short = r2 < sup * sup
    if cst.lr_mode == LR_VARIATIONAL:
        # each end's own kernels: the pressure within 2 max(h_a, h_b), the cohesion within
        # 2 factor max(h_a, h_b) (H here is that larger range; rates_pair reads h_b as sup - h_a)
        hm = ha if ha > hb else hb
        in_short = r2 < 4.0 * hm * hm
        Hab = cst.lr_factor * hm
    in_long = r2 < 4.0 * Hab * Hab
    # 1.0 *: one type (float64) on every exit; in float32 runs h, and so sup, are float32
    return PairGeometry(in_short or in_long, dx, dy, dz, r2, 1.0 * sup, 1.0 * Hab, in_short, in_long)


@inline
def rates_pair(a, b, bs, geo, src, links, q, ad, cst, length, periodic, dim, flags):
    """Neighbour b of a in range (geo: rates_range): its terms of the rates sums of
    rates_particle (RatesTerms; rates_add adds them in the order they arise, so a sum is the same
    to the last bit as if the terms were added where they are made).  q (ImageQuery): a or its
    wall image, the image's cohesive weight and, on a patterned wall, the patch (image_pattern:
    each image pair then has its own weight, and the weight's gradient adds the force
    alpha m_b W(r, H) grad w of the patch's edge); ad: rates_own(a); cst: rates_constants;
    flags: (korteweg, conduction, chi).  The variational mode (rates_variational) has its own
    pressure pair and cohesion; the friction and conduction are every mode's.  b's data are read at slot bs of
    src = (vel, m, kind, rho, T, chi, S, C) (the particle arrays, bs = b, or a tile staged in the
    GPU's shared memory); the rare reads of a fluid-child pair go to
    links = (pos, body, bX, bR, ref), the particle positions at a and b and the bodies.
    Written with one exit: on the CPU, with numba's reference counting on, an array held across
    many exits of an inlined function was counted in and out of use at every pair (the pass
    bodies are now compiled without it, cpu.phys)."""
    axs = ays = azs = dew = dcs = pw = ptw = ps = deq = qw = ptq = axl = ayl = azl = dcl = ptl = nsf = nff = 0.0
    vel, m, kind, rho, T, chi, S, C = src
    korteweg, conduction, chi_on = flags
    vari = cst.lr_mode == LR_VARIATIONAL
    grad_h = chi_on and not vari
    xq, yq, zq, img, cf, pat = q
    vxa, vya, vza, ha, rhoa, Ta, kappa_a, eta_a, Sa, chia, Ca, kinda = ad
    alpha, beta, kbar, eps, mode, lfac, llen, kv, kl, rv, rl, etav, etal, nax, T_wall, nbeta = cst
    ok, dx, dy, dz, r2, sup, Hab, in_short, in_long = geo
    r = math.sqrt(r2)
    rinv = 1.0 / r  # one division for the pair's every 1 / r
    mb = m[bs]
    kindb = kind[bs]
    # relative velocity in the work terms: the rate at which x_a - x_b' changes
    # (the geometric image velocity R v_b for a wall image, physics.boundary)
    vbx, vby, vbz = flip(img, nax, vel[0, bs], vel[1, bs], vel[2, bs])
    vx = vxa - vbx
    vy = vya - vby
    vz = vza - vbz
    outside = kindb == KIND_BUFFER and kinda != KIND_BUFFER
    # the variational ends' own dW/dr(r, h), in the pressure pair and again in the cohesion's phi
    # terms: both zero beyond 2 max(h_a, h_b), where the pair is in the long range only (most pairs)
    dwa = dwb = 0.0
    if in_short:
        hab = 0.5 * sup
        fr = kernel_hyperbolic_dwdr(r, hab, dim) * rinv
        gx = fr * dx
        gy = fr * dy
        gz = fr * dz
        if vari:
            dwa = kernel_hyperbolic_dwdr(r, ha, dim)
            dwb = kernel_hyperbolic_dwdr(r, sup - ha, dim)
            # S is isotropic (no Korteweg in this mode), so a wall image's is its particle's
            f = pair_pressure_own(
                Sa[0],
                S[0, bs],
                mb,
                dwa,
                dwb,
                vx,
                vy,
                vz,
                dx * rinv,
                dy * rinv,
                dz * rinv,
            )
        else:
            Sb = (S[0, bs], S[1, bs], S[2, bs], S[3, bs], S[4, bs], S[5, bs])
            if img == IMG_WALL:
                rb = rho[bs]
                s_iso = -vdw_pressure_repulsive(rb, T[bs], beta, kbar) / (rb * rb)
                if grad_h:
                    s_iso -= chi[bs]
                Sb = image_stress(Sb, s_iso, nax, img)
            f = pair_stress_rate(Sa, Sb, mb, vx, vy, vz, gx, gy, gz)
        # a rigid child is not compressed: the thermal share of the pair it would take as fluid is
        # booked as solid work, with every neighbour, wall images and buffer included (the wall's
        # and the top's books count that share as received)
        ps = -f[3] if kinda == KIND_RIGID else 0.0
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
            eta_b = blend_phase(rhob, etav, etal, rv, rl)
            c = viscous_coefficient(mb, eta_a, eta_b, rhoa, rhob, fr * r2, r2, hab, eps)
            fv = viscous_pair_from(c, r2, dx, dy, dz, wx, wy, wz, dim)
            bf = 1.0
            share = 0.5  # each particle of a pair takes half its dissipation
            if img == IMG_NONE and (kinda == KIND_RIGID or kindb == KIND_RIGID):
                # fluid-child: no-slip extrapolation into the body; the fluid
                # particle takes all the heat (a child's e changes by conduction only)
                bf = child_noslip(a, b, kindb, links, length, periodic, nbeta)
                share = 1.0
            # the pair's largest friction rate on a (along the pair), the step limit's; a pair of
            # two fluid particles (wall images and the buffer's included) is also the fluid's own
            nsf = (dim + 3.0) * bf * c
            if kinda != KIND_RIGID and kindb != KIND_RIGID:
                nff = nsf
            f = (f[0] + bf * fv[0], f[1] + bf * fv[1], f[2] + bf * fv[2], f[3] + share * bf * fv[3])
        axs = f[0]
        ays = f[1]
        azs = f[2]
        # the grad-h part (chi) of S_a is cohesive work: it changes -alpha rho~
        # through dH/dt, not the thermal energy
        gv = mb * chia * (vx * gx + vy * gy + vz * gz) if grad_h else 0.0
        if kinda != KIND_RIGID:
            # a rigid child is not compressed: the work on it goes to its body's
            # motion, its thermal energy changes by conduction alone
            dew = f[3] - gv
            dcs = gv
        else:
            ps += gv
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
    if in_long and vari:
        axl, ayl, azl, dcl, ptl = rates_variational(
            a,
            b,
            bs,
            r,
            rinv,
            dwa,
            dwb,
            dx,
            dy,
            dz,
            vx,
            vy,
            vz,
            vbx,
            vby,
            vbz,
            mb,
            kindb,
            chi[bs],
            sup,
            q,
            ad,
            cst,
            length,
            periodic,
            dim,
        )
    elif in_long:
        fr = kernel_hyperbolic_dwdr(r, Hab, dim) * rinv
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
        if pat.on:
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
    return RatesTerms(axs, ays, azs, dew, dcs, pw, ptw, ps, deq, qw, ptq, axl, ayl, azl, dcl, ptl, nsf, nff)


@inline
def rates_variational(
    a,
    b,
    bs,
    r,
    rinv,
    dwa,
    dwb,
    dx,
    dy,
    dz,
    vx,
    vy,
    vz,
    vbx,
    vby,
    vbz,
    mb,
    kindb,
    phib,
    sup,
    q,
    ad,
    cst,
    length,
    periodic,
    dim,
):
    """The variational mode's cohesion of the pair (physics.pairs.cohesion_variational_pair), from a
    or its wall image q: s_a = w dW/dr(r, H_a) - phi_a dW/dr(r, h_a) and s_b the same with b's
    (h_b = sup - h_a, phi_b; H = factor h), w the image's cohesive weight (the phi terms come
    from the gather density, which counts images unweighted).  rho~_a leaves the buffer above the
    open top out, and the buffer's own rho~ is outside the box's energy: a pair with a buffer
    particle b has the whole pair's force (as if b were fluid, so nothing changes at the plane),
    of which the part that is not -grad U is external, and the box's energy changes by
    v_a . a + du (du: -alpha d rho~_a/dt through the pair) with U's books exact: that is the
    top's work.  On a patterned wall the weight's gradient adds
    alpha m_b (W(r, H_a) + W(r, H_b))/2 grad w to the force and -alpha m_b W(r, H_a) grad w . (v_a + v_b)/2
    to du.  dwa, dwb: dW/dr at (r, h_a) and (r, h_b), which the pair's pressure (rates_pair) shares;
    rinv = 1 / r.  Returns (ax, ay, az, du, p_top)."""
    xq, yq, zq, img, cf, pat = q
    ha = ad.h
    hb = sup - ha
    kinda = ad.kind
    alpha = cst.alpha
    Ha = cst.lr_factor * ha
    Hb = cst.lr_factor * hb
    w = cf
    gwx = gwy = gwz = 0.0
    if pat.on:
        w, gwx, gwy, gwz = image_pair_factor(pat, xq, yq, zq, dx, dy, dz, length, periodic)
    la = w * kernel_hyperbolic_dwdr(r, Ha, dim)
    s_a = la - ad.chi * dwa
    s_b = w * kernel_hyperbolic_dwdr(r, Hb, dim) - phib * dwb
    ex = dx * rinv
    ey = dy * rinv
    ez = dz * rinv
    f = cohesion_variational_pair(alpha, mb, s_a, s_b, vx, vy, vz, ex, ey, ez)
    du = f[3]
    if kindb == KIND_BUFFER and b != a:  # b is not in rho~_a: only its phi term is a's cohesive energy
        du = -alpha * mb * (s_a - la) * (vx * ex + vy * ey + vz * ez)
    ax = f[0]
    ay = f[1]
    az = f[2]
    if pat.on:
        wa = kernel_hyperbolic_w(r, Ha, dim)
        sw = 0.5 * alpha * mb * (wa + kernel_hyperbolic_w(r, Hb, dim))
        ax += sw * gwx
        ay += sw * gwy
        az += sw * gwz
        # a's share: w_ab in rho~_a moves with the pair's midpoint, (v_a + v_b)/2 along the wall
        du -= 0.5 * alpha * mb * wa * (gwx * (ad.vx + vbx) + gwy * (ad.vy + vby) + gwz * (ad.vz + vbz))
    pt = 0.0
    if kindb == KIND_BUFFER and kinda != KIND_BUFFER:
        pt = ad.vx * ax + ad.vy * ay + ad.vz * az + du
    return ax, ay, az, du, pt


def child_noslip(a, b, kindb, links, length, periodic, nbeta):
    """The no-slip factor bf of a fluid-child pair (a fluid particle and a rigid body's child, one of
    them at a, the other at b; kindb: b's kind): Morris, Fox & Zhu's extrapolation of the body's
    velocity to the child, physics.boundary.noslip_factor, from the fluid particle's distance to
    the body's surface and the child's depth below it.  links = (pos, body, bX, bR, ref).

    Not inlined into rates_pair (no @inline): a pair of a fluid particle and a child is rare, and
    with this branch written inline the rates pass of a drop without bodies ran 5-7 % slower on
    one thread (docs/performance.md)."""
    gpos, body, bX, bR, ref = links
    fi = a if kindb == KIND_RIGID else b
    ci = b if fi == a else a
    B = body[ci]
    cx = min_image(gpos[0, fi] - bX[0, B], length[0], periodic[0])
    cy = min_image(gpos[1, fi] - bX[1, B], length[1], periodic[1])
    cz = min_image(gpos[2, fi] - bX[2, B], length[2], periodic[2])
    # the child's depth below its body's surface, R_B - |r0_c|
    depth = bR[B] - math.sqrt(ref[0, ci] ** 2 + ref[1, ci] ** 2 + ref[2, ci] ** 2)
    return noslip_factor(math.sqrt(cx * cx + cy * cy + cz * cz) - bR[B], depth, nbeta)


@inline
def rates_add(sums, t, geo):
    """A pair's terms t (RatesTerms) added to the sums (ax, ay, az, de, dc, qw, pw, pt, ps, nsf, nff,
    cnt): the short range's when the pair is in it, then the long range's; nsf the sum of the pairs'
    friction rates, nff that of the pairs with fluid particles (the step limit's,
    integration.step_limit_particle)."""
    ax, ay, az, de, dc, qw, pw, pt, ps, nsf, nff, cnt = sums
    if geo.short:
        ax, ay, az = ax + t.ax_s, ay + t.ay_s, az + t.az_s
        de += t.de_work
        dc += t.dc_gradh
        pw += t.p_wall
        pt += t.p_top_work
        ps += t.p_solid
        de += t.de_heat
        qw += t.q_wall
        pt += t.p_top_heat
        nsf += t.friction
        nff += t.friction_fluid
    if geo.long:
        ax, ay, az = ax + t.ax_l, ay + t.ay_l, az + t.az_l
        dc += t.dc_long
        pt += t.p_top_long
    return ax, ay, az, de, dc, qw, pw, pt, ps, nsf, nff, cnt + 1


def rates_finish(a, sums, fields, out, par):
    """The wall's repulsion and the body force added to a's rates sums, and the rates written."""
    pos, vel = fields[0], fields[1]
    m = fields[3]
    acc, dedt, dudt, q_wall, p_wall, p_top, p_solid, friction, friction_fluid, pairs = out
    ax, ay, az, de, dc, qw, pw, pt, ps, nsf, nff, cnt = sums
    nax = par.normal_axis
    vxa = vel[0, a]
    vya = vel[1, a]
    vza = vel[2, a]
    if par.wall_on:
        aw = wall_repulsion(pos[nax, a] - par.wall_pos, par.wall_r0, par.wall_d)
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
    acc[0, a] = ax + par.gx
    acc[1, a] = ay + par.gy
    acc[2, a] = az + par.gz
    dedt[a] = de
    dudt[a] = de + dc
    ma = m[a]
    q_wall[a] = ma * qw
    p_wall[a] = ma * pw
    p_top[a] = ma * pt
    p_solid[a] = ma * ps
    friction[a] = nsf
    friction_fluid[a] = nff
    pairs[a] = cnt
