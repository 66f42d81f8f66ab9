"""Point particles: the fluid sampled at each, the liquid surface probe (the confine capture and the
wedge), and the exact drag / Ornstein-Uhlenbeck update with deposition and escape."""

from __future__ import annotations

import math

from ...physics.kernels import kernel_hyperbolic_w_dwdr
from ...physics.pairs import smoothing_length_from_density
from ...physics.params import (
    KIND_BUFFER,
    POINT_DEPOSITED,
    POINT_SUSPENDED,
)
from ...physics.particles import (
    counter_normal_pair,
    drag_response_time,
    ou_noise,
    relax_exact,
    surface_return,
    thermal_velocity_variance,
)
from ...physics.transport import blend_phase
from .neighbours import flip, separation, walk_cell, walk_image, wrap_coordinate
from .sample import shepard_gather


def points_sample_particle(p, pts, fluid, grid, par, dim, hmax_all, eps_k, axt, axg):
    """Fluid velocity, density, temperature and viscosity at a suspended point particle: Shepard interpolation
    sum_b (m_b/rho_b) W(r, h_p) f_b / sum_b (m_b/rho_b) W(r, h_p) over the fluid, a gather with the
    particle's own sampling length h_p = eps_k (m/rho)^(1/d) of the density it saw last (so a
    particle in the liquid searches a liquid neighbourhood, not the vapour's reach); h_p doubles
    until the kernel holds a fluid particle.  Normalised, so no images are needed at the wall."""
    ppos, pstate, ph, out_u, out_rho, out_mu, out_T = pts
    if pstate[p] != POINT_SUSPENDED:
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
        sw, sr, st, s0, s1, s2, mm = shepard_gather(
            xq, yq, zq, hp, False, False, fluid, grid, par, hmax_all, dim, axt, axg
        )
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
    out_mu[p] = blend_phase(out_rho[p], par.eta_v, par.eta_l, par.rho_v_ref, par.rho_l_ref)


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
    if pstate[p] != POINT_SUSPENDED:
        return
    rs, g0, g1, g2 = surface_sum(ppos[0, p], ppos[1, p], ppos[2, p], fluid, grid, par, dim, hs, axt, axg)
    out_rs[p] = rs
    out_grad[0, p] = g0
    out_grad[1, p] = g1
    out_grad[2, p] = g2
    if wedge:
        nax = par.normal_axis
        q0 = ppos[0, p]
        q1 = ppos[1, p]
        q2 = ppos[2, p]
        hw = par.wall_pos + d_p[p]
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
    nax = par.normal_axis
    rs = 0.0
    g0 = 0.0
    g1 = 0.0
    g2 = 0.0
    bound = (2.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # the point's own support, 2 hs
    for img in range(2):
        st = walk_image(img, x, y, z, 2.0 * hs, par, grid, axt, axg)
        xq, yq, zq = st.xq, st.yq, st.zq
        for j in range(st.ncx * st.ncy * st.ncz):
            cell = walk_cell(j, st, hs, bound, grid, axt, axg)
            if cell >= 0:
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
    pstate[p] = POINT_DEPOSITED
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
    it is free and drifts with the vapour.  With ``wedge``, a held particle within its diameter of
    the wall whose wedge probe (points_surface_particle) finds the liquid there thinner than that
    diameter deposits on the wall beneath it (at this step's start).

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
    if pstate[p] != POINT_SUSPENDED:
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
        # the wedge: the liquid beneath is thinner than the particle (its probe, d_p above the wall,
        # finds no liquid) and the particle is in it (its centre within d_p of the wall). Without
        # the second condition a particle in the overhang of a drop steeper than 90 degrees, above
        # the vapour under the drop's edge, was sent down through that vapour onto the wall
        hgt = ppos[nax, p] - wall_pos
        if wall and liquid[p] and (hgt <= stick or (wedge and hgt <= d_p[p] and rho_w[p] < rho_mid)):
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
            x = wrap_coordinate(x, lo[d], length[d])
        ppos[d, p] = x
    if event == 1:
        ppos[nax, p] = wall_pos + r_p
        pvel[0, p] = 0.0
        pvel[1, p] = 0.0
        pvel[2, p] = 0.0
    if event != 0:
        pstate[p] = event
        pevent_t[p] = t0 + frac * dt
