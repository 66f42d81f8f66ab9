"""CPU backend: ``numba.njit(parallel=True)`` loop shells over the physics of
:mod:`coffeering.physics`.

Neighbour search
----------------
Cell-linked lists rebuilt every step by a stable counting sort (O(N) memory: a cell index per
particle, a start offset per cell).  The particle arrays are reordered by cell, so the
neighbours of a particle sit together in memory.

The smoothing length follows the density (h = eps_k (m/rho)^(1/d)), so vapour particles carry
an h several times the liquid's, and the long range doubles it again.  The cells are sized
for the *smallest* short-range support (2 h_min) and each cell records the largest h it holds.
A pass needs the pair (a, b) when r_ab < B(h_a, h_b), a bound linear in the two lengths
(short range: h_a + h_b = 2 h_ab; adaptive long range: 2 H_ab; fixed: 2 H).
Particle a visits a cell only if the gap between a and the cell's box is below
B(h_a, h_max(cell)): a liquid particle deep in the drop scans the few liquid cells around it
and only reaches out to a distant cell when that cell holds a large-h vapour particle that can
touch it.  Every pair is then evaluated at its own h_ab (and H_ab), so all sums are symmetric
and momentum is conserved to round-off.

Periodic axes use the minimum image per pair; the cell gap on a periodic axis is the smallest
over the images, and an axis whose stencil would wrap is scanned once, cell by cell, so no
pair is ever counted twice.  The reach must stay below half the box on periodic axes
(checked by :meth:`CPUBackend.check_reach`).
"""

from __future__ import annotations

import math
import time

import numba
import numpy as np
from numba import njit, prange

from ..physics import params as P
from ..physics.compile import compile_physics
from . import passes

# the physics and the pass bodies (backends/passes.py), compiled for the CPU, in one namespace
phys = compile_physics(njit(cache=False), "cpu", extra=(passes,), inline_jit=njit(cache=False, inline="always"))

def long_bound(mode: int, factor: float, length: float) -> tuple[float, float, float]:
    """Linear upper bound (k1, k2, c0) of 2 H_ab: a pass needs (a, b) when r < k1 h_a + k2 h_b + c0
    (the short range is (1, 1, 0): r < h_a + h_b = 2 h_ab)."""
    if mode == P.LR_ADAPTIVE:
        return (factor, factor, 0.0)
    # fixed: 2H; hybrid: max(2H, h_a + h_b), whose second part is the short-range bound
    return (0.0, 0.0, 2.0 * length)


# --------------------------------------------------------------------------------------
# cells
# --------------------------------------------------------------------------------------
@njit(parallel=True, cache=True)
def _cell_ids(n, pos, lo, csize, ncell, cell_id):
    for i in prange(n):
        c = 0
        stride = 1
        for d in range(3):
            k = int(math.floor((pos[d, i] - lo[d]) / csize[d]))
            if k < 0:
                k = 0
            elif k >= ncell[d]:
                k = ncell[d] - 1
            c += k * stride
            stride *= ncell[d]
        cell_id[i] = c


@njit(cache=True)
def _counting_sort(n, cell_id, ncells, cell_start, order):
    """Stable counting sort of particles by cell: cell_start[c]..cell_start[c+1] index ``order``."""
    for c in range(ncells + 1):
        cell_start[c] = 0
    for i in range(n):
        cell_start[cell_id[i] + 1] += 1
    for c in range(ncells):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:ncells].copy()
    for i in range(n):
        c = cell_id[i]
        order[fill[c]] = i
        fill[c] += 1


@njit(parallel=True, cache=True)
def _cell_hmax(ncells, cell_start, h, hmax):
    for c in prange(ncells):
        m = 0.0
        for j in range(cell_start[c], cell_start[c + 1]):
            if h[j] > m:
                m = h[j]
        hmax[c] = m


@njit
def _stencil(xa, ya, za, ha, k1, k2, c0, l1, l2, e0, hmax_all, lo, length, periodic, csize, ncell,
             cell_start, hmax, axt, axg, nax, cbuf):
    """Fill cbuf with the cells particle a must scan; return their count (see module doc; the
    per-axis lists are passes.axis_list, which the shared pass bodies use directly)."""
    reach = phys.pair_bound(ha, hmax_all, k1, k2, c0, l1, l2, e0)
    xs = (xa, ya, za)
    for d in range(3):
        nax[d] = phys.axis_list(d, xs[d], lo[d], csize[d], ncell[d], reach, periodic[d], axt, axg)
    nc = 0
    nx = ncell[0]
    ny = ncell[1]
    for iz in range(nax[2]):
        gz = axg[2, iz]
        tz = axt[2, iz]
        for iy in range(nax[1]):
            gy = axg[1, iy]
            gyz = gy * gy + gz * gz
            base = nx * (axt[1, iy] + ny * tz)
            for ix in range(nax[0]):
                cell = axt[0, ix] + base
                gx = axg[0, ix]
                if phys.cell_in_reach(cell, cell_start, hmax, ha, k1, k2, c0, l1, l2, e0, gx * gx + gyz):
                    cbuf[nc] = cell
                    nc += 1
    return nc


@njit(inline="always")
def _search_buffers(ncells):
    """Per-chunk scratch of _stencil: per-axis cell lists and gaps, their counts, the cells."""
    return (np.empty((3, ncells + 3), np.int64), np.empty((3, ncells + 3), np.float64), np.empty(3, np.int64),
            np.empty(ncells, np.int64))


def _chunks(n: int) -> int:
    # Many more chunks than threads: the cost per particle varies (vapour vs liquid).  numba
    # splits the chunk loop statically; dynamic scheduling (set_parallel_chunksize(1)) was
    # measured 30 % slower on 2 threads (it applies to every prange loop, per-particle ones too).
    return max(1, min(n, 64 * numba.get_num_threads()))


# --------------------------------------------------------------------------------------
# passes
# --------------------------------------------------------------------------------------
@njit(parallel=True, cache=False)
def _density_pass(n, nchunk, pos, h, m, kind, rho, rho_lr, drho_dh, zeta, par, pairs, dim, lo, length, periodic, csize,
                  ncell, cell_start, hmax, hmax_all, lb):
    """The density pass: passes.density_particle for every particle."""
    per = n // nchunk + 1
    ncells = cell_start.shape[0] - 1
    for ch in prange(nchunk):
        axt, axg, nax_, cbuf = _search_buffers(ncells)
        a0 = ch * per
        a1 = min(n, a0 + per)
        for a in range(a0, a1):
            s, sl, sh, sz, cnt = phys.density_particle(a, pos, h, m, kind, par, dim, lo, length, periodic, csize, ncell,
                                                       cell_start, hmax, hmax_all, lb[0], lb[1], lb[2], axt, axg)
            rho[a] = s
            rho_lr[a] = sl
            drho_dh[a] = sh
            zeta[a] = sz
            pairs[a] = cnt


@njit(parallel=True, cache=False)
def _state_update(n, rho, rho_lr, drho_dh, e, u, T, h, m, par, dim, eps_k, update_h):
    """T, u and h of every particle (passes.state_update_particle)."""
    for a in prange(n):
        phys.state_update_particle(a, rho, rho_lr, drho_dh, e, u, T, h, m, par, dim, eps_k, update_h)


@njit(parallel=True, cache=False)
def _gradient_pass(n, nchunk, pos, kind, h, m, rho, T, drho_dh, zeta, chi_out, par, S, C, grad_rho, lap_rho, pairs, dim,
                   lo, length, periodic, csize, ncell, cell_start, hmax, hmax_all, korteweg, lb, grad_h):
    """Per particle: the short-range pressure stress S = -p_r/rho^2 I (with the grad-h term chi of
    the adaptive cohesion); with Korteweg, grad rho and lap rho over the long range (wall images
    included) -> long stress C = M_H/rho^2.  The viscous stress is not a per-particle tensor: the
    rates pass applies it pairwise (physics.pairs.viscous_pair).

    Rigid children carry their own pressure, p_r of their summation density and temperature, as
    they carry their own cohesion: in every conservative term a child is a fluid particle.  The
    fluid's pressure extrapolated into them (Adami, Hu & Adams 2012; coffeering until this
    version) is inconsistent at the liquid's surface, where a child facing the vapour kept the
    liquid's large repulsive pressure without the cohesion that balances it: bodies at the surface
    were thrown out of the drop (|V| to 270 against a liquid rms velocity of 1-20; with their own
    pressure they move with the liquid, |V| ~ 1-2).  The drag costs little: 2D disc at Re = 1,
    D/dx = 10, t = 40: -10.0 % against -9.5 % (a child's pressure from the Shepard average of the
    fluid's density, tried too, gave -9.6 % and also kept the bodies in the drop)."""
    ncells = cell_start.shape[0] - 1
    per = n // nchunk + 1
    alpha = par[P.P_ALPHA]
    beta = par[P.P_BETA]
    kbar = par[P.P_KBAR]
    K = par[P.P_KORTEWEG]
    eps = par[P.P_COND_EPS]
    mode = int(par[P.P_LR_MODE])
    lfac = par[P.P_LR_FACTOR]
    llen = par[P.P_LR_LENGTH]
    nax = int(par[P.P_NORMAL_AXIS])
    l1, l2, e0 = (lb[0], lb[1], lb[2]) if korteweg else (0.0, 0.0, 0.0)
    for ch in prange(nchunk):
        axt, axg, nax_, cbuf = _search_buffers(ncells)
        a0 = ch * per
        a1 = min(n, a0 + per)
        for a in range(a0, a1):
            ha = h[a]
            rhoa = rho[a]
            chi = 0.0
            if grad_h:
                chi = phys.cohesion_grad_h(alpha, lfac, zeta[a], ha, rhoa, drho_dh[a], dim)
            chi_out[a] = chi
            s = phys.stress_pressure(rhoa, T[a], beta, kbar, chi)
            for k in range(6):
                S[k, a] = s[k]
            if not korteweg:
                pairs[a] = 0
                continue
            reach = phys.pair_bound(ha, hmax_all, 1.0, 1.0, 0.0, l1, l2, e0)
            gr0 = 0.0
            gr1 = 0.0
            gr2 = 0.0
            lap = 0.0
            cnt = 0
            for img in range(2):
                ok, xq, yq, zq = phys.image_query(img, pos[0, a], pos[1, a], pos[2, a], nax, par, reach)
                if not ok:
                    continue
                nc = _stencil(xq, yq, zq, ha, 1.0, 1.0, 0.0, l1, l2, e0, hmax_all, lo, length, periodic,
                              csize, ncell, cell_start, hmax, axt, axg, nax_, cbuf)
                for ic in range(nc):
                    cell = cbuf[ic]
                    for b in range(cell_start[cell], cell_start[cell + 1]):
                        if img == P.IMG_NONE and b == a:
                            continue
                        dx, dy, dz, r2 = phys.separation(xq, yq, zq, pos, b, length, periodic)
                        dx, dy, dz = phys.flip(img, nax, dx, dy, dz)
                        Hab = phys.long_range_pair(ha, h[b], mode, lfac, llen)
                        if r2 < 4.0 * Hab * Hab and r2 > 0.0:
                            r = math.sqrt(r2)
                            fr = phys.kernel_hyperbolic_dwdr(r, Hab, dim) / r
                            vol_b = m[b] / rho[b]
                            g = phys.density_gradient_pair(vol_b, rho[b] - rhoa, fr * dx, fr * dy, fr * dz)
                            gr0 += g[0]
                            gr1 += g[1]
                            gr2 += g[2]
                            lap += phys.laplacian_pair(vol_b, rhoa, rho[b], fr * r2, r2, Hab * Hab, eps)
                            cnt += 1
            pairs[a] = cnt
            grad_rho[0, a] = gr0
            grad_rho[1, a] = gr1
            grad_rho[2, a] = gr2
            lap_rho[a] = lap
            cc = phys.stress_long(rhoa, gr0, gr1, gr2, lap, K, alpha)
            for k in range(6):
                C[k, a] = cc[k]


@njit(parallel=True, cache=False)
def _rates_pass(n, nchunk, pos, vel, h, m, kind, rho, T, chi, par, S, C, acc, dedt, dudt, q_wall, p_wall, p_top, p_solid,
                pairs,
                dim, lo, length, periodic, csize, ncell, cell_start, hmax, hmax_all, korteweg, lb, conduction, grad_h,
                body, bX, bR, depth):
    """The rates pass: passes.rates_particle for every particle."""
    per = n // nchunk + 1
    fields = (pos, vel, h, m, kind, rho, T, chi, S, C)
    out = (acc, dedt, dudt, q_wall, p_wall, p_top, p_solid, pairs)
    grid = (lo, length, periodic, csize, ncell, cell_start, hmax)
    bodies = (body, bX, bR, depth)
    ncells = cell_start.shape[0] - 1
    for ch in prange(nchunk):
        axt, axg, nax_, cbuf = _search_buffers(ncells)
        a0 = ch * per
        a1 = min(n, a0 + per)
        for a in range(a0, a1):
            phys.rates_particle(a, fields, out, grid, bodies, par, dim, hmax_all, lb[0], lb[1], lb[2], korteweg,
                                conduction, grad_h, axt, axg)


@njit(parallel=True, cache=False)
def _buffer_state(n, nchunk, pos, vel, h, m, kind, rho, T, e, acc, dedt, fields, par, dim, lo, length, periodic, csize,
                  ncell, cell_start, hmax, hmax_all, eps_k):
    """Open top (physics.boundary): every buffer particle takes the fluid's density, temperature
    and velocity at the plane below it (Shepard interpolation over the fluid particles around
    the point of the plane under it: zero normal gradient), its h from that density, and no rates
    of its own.  With a pressure outlet (P_TOP_PRESSURE > 0) the density is instead the vapour
    density of that pressure at the interpolated temperature.  ``fields`` is (rho, T, v) stacked."""
    ncells = cell_start.shape[0] - 1
    per = n // nchunk + 1
    nax = int(par[P.P_NORMAL_AXIS])
    top = par[P.P_TOP_POS]
    cv = par[P.P_CV]
    p_out = par[P.P_TOP_PRESSURE]
    for ch in prange(nchunk):
        axt, axg, nax_, cbuf = _search_buffers(ncells)
        out = np.empty(5)
        a0 = ch * per
        a1 = min(n, a0 + per)
        for a in range(a0, a1):
            if kind[a] != P.KIND_BUFFER:
                continue
            xq = pos[0, a]
            yq = pos[1, a]
            zq = pos[2, a]
            if nax == 0:
                xq = top
            elif nax == 1:
                yq = top
            else:
                zq = top
            sw = _fluid_shepard(xq, yq, zq, h[a], fields, out, pos, h, m, rho, kind, dim, lo, length, periodic, csize,
                                ncell, cell_start, hmax, hmax_all, axt, axg, nax_, cbuf)
            if sw > 0.0:
                rho[a] = out[0]
                T[a] = out[1]
                if p_out > 0.0:  # pressure outlet: the density that gives p_out at this temperature
                    rho[a] = phys.vdw_vapour_density(p_out, T[a], par[P.P_ALPHA], par[P.P_BETA], par[P.P_KBAR])
                e[a] = cv * T[a]
                vel[0, a] = out[2]
                vel[1, a] = out[3]
                vel[2, a] = out[4]
                h[a] = phys.smoothing_length_from_density(m[a], rho[a], eps_k, dim)
            for d in range(3):
                acc[d, a] = 0.0
            dedt[a] = 0.0


@njit(parallel=True, cache=False)
def _points_sample(npts, nchunk, ppos, pstate, ph, out_u, out_rho, out_mu, n, pos, vel, h, m, kind, rho, par, dim,
                   lo, length, periodic, csize, ncell, cell_start, hmax, hmax_all, eps_k):
    """Fluid velocity, density and viscosity at each suspended point particle: Shepard
    interpolation sum_b (m_b/rho_b) W(r, h_p) f_b / sum_b (m_b/rho_b) W(r, h_p) over the fluid, a
    gather with the particle's own sampling length h_p = eps_k (m/rho)^(1/d) of the density it
    saw last (so a particle in the liquid searches a liquid neighbourhood, not the vapour's reach);
    h_p doubles until the kernel holds a fluid particle.  Normalised, so no images are needed at
    the wall."""
    ncells = cell_start.shape[0] - 1
    per = npts // nchunk + 1
    for ch in prange(nchunk):
        axt, axg, nax_, cbuf = _search_buffers(ncells)
        a0 = ch * per
        a1 = min(npts, a0 + per)
        for p in range(a0, a1):
            if pstate[p] != 0:
                continue
            xq = ppos[0, p]
            yq = ppos[1, p]
            zq = ppos[2, p]
            hp = ph[p]
            sw = 0.0
            for attempt in range(8):
                nc = _stencil(xq, yq, zq, hp, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, hmax_all, lo, length, periodic,
                              csize, ncell, cell_start, hmax, axt, axg, nax_, cbuf)
                sw = 0.0
                sr = 0.0
                s0 = 0.0
                s1 = 0.0
                s2 = 0.0
                mm = 0.0
                for ic in range(nc):
                    cell = cbuf[ic]
                    for b in range(cell_start[cell], cell_start[cell + 1]):
                        if kind[b] == P.KIND_BUFFER:
                            continue
                        dx, dy, dz, r2 = phys.separation(xq, yq, zq, pos, b, length, periodic)
                        if r2 < 4.0 * hp * hp:
                            w = m[b] / rho[b] * phys.kernel_hyperbolic_w(math.sqrt(r2), hp, dim)
                            sw += w
                            sr += w * rho[b]
                            s0 += w * vel[0, b]
                            s1 += w * vel[1, b]
                            s2 += w * vel[2, b]
                            mm = m[b]
                if sw > 0.0:
                    break
                hp *= 2.0
            if sw > 0.0:
                out_rho[p] = sr / sw
                out_u[0, p] = s0 / sw
                out_u[1, p] = s1 / sw
                out_u[2, p] = s2 / sw
                ph[p] = phys.smoothing_length_from_density(mm, out_rho[p], eps_k, dim)
            else:  # no fluid within reach (cannot happen inside the box): no drag
                out_rho[p] = 0.0
                out_u[0, p] = 0.0
                out_u[1, p] = 0.0
                out_u[2, p] = 0.0
            out_mu[p] = phys.blend_phase(out_rho[p], par[P.P_ETA_V], par[P.P_ETA_L], par[P.P_RHO_V_REF],
                                         par[P.P_RHO_L_REF])


@njit(parallel=True, cache=False)
def _points_surface(npts, nchunk, ppos, pstate, hs, out_rs, out_grad, pos, m, kind, par, dim, lo, length, periodic,
                    csize, ncell, cell_start, hmax, hmax_all):
    """The fluid's summation density rho_s(x) = sum_b m_b W(|x - x_b|, h_s) at each suspended point
    particle, wall images included, and its gradient: the field whose level set rho_s = rho_mid is
    the liquid's surface for confinement (physics.particles.surface_return).  One fixed length h_s
    (the liquid's smoothing length) resolves the surface at the liquid's spacing; a Shepard average
    of the particles' densities, as the drag samples, is no use there: outside the liquid its few,
    sparse vapour neighbours leave it near the liquid's value up to a kernel's reach away."""
    ncells = cell_start.shape[0] - 1
    per = npts // nchunk + 1
    nax = int(par[P.P_NORMAL_AXIS])
    for ch in prange(nchunk):
        axt, axg, nax_, cbuf = _search_buffers(ncells)
        a0 = ch * per
        a1 = min(npts, a0 + per)
        for p in range(a0, a1):
            if pstate[p] != 0:
                continue
            rs = 0.0
            g0 = 0.0
            g1 = 0.0
            g2 = 0.0
            for img in range(2):
                ok, xq, yq, zq = phys.image_query(img, ppos[0, p], ppos[1, p], ppos[2, p], nax, par, 2.0 * hs)
                if not ok:
                    continue
                nc = _stencil(xq, yq, zq, hs, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, hmax_all, lo, length, periodic,
                              csize, ncell, cell_start, hmax, axt, axg, nax_, cbuf)
                for ic in range(nc):
                    cell = cbuf[ic]
                    for b in range(cell_start[cell], cell_start[cell + 1]):
                        if kind[b] == P.KIND_BUFFER:
                            continue
                        dx, dy, dz, r2 = phys.separation(xq, yq, zq, pos, b, length, periodic)
                        if r2 < 4.0 * hs * hs:
                            dx, dy, dz = phys.flip(img, nax, dx, dy, dz)
                            r = math.sqrt(r2)
                            w, dw = phys.kernel_hyperbolic_w_dwdr(r, hs, dim)
                            rs += m[b] * w
                            if r > 0.0:
                                fg = m[b] * dw / r
                                g0 += fg * dx
                                g1 += fg * dy
                                g2 += fg * dz
            out_rs[p] = rs
            out_grad[0, p] = g0
            out_grad[1, p] = g1
            out_grad[2, p] = g2


@njit(parallel=True, cache=False)
def _points_update(npts, ppos, pvel, pstate, pevent_t, u, rho_f, mu_f, d_p, rho_p, g, dt, t0, dim, nax, wall, wall_pos,
                   top, top_pos, lo, length, periodic, confine, liquid, rho_s, grad, h_s, rho_mid, release):
    """Advance every suspended point particle over dt by the exact relaxation (physics.particles);
    a particle that reaches the wall (height <= its radius) deposits there, frozen, at the time it
    touched; one that crosses the open top escapes.  States: 0 suspended, 1 deposited, 2 escaped.

    With confinement, a particle held by the liquid (its summation density rho_s >= rho_mid) that
    now finds rho_s < rho_mid is first put back on the liquid's surface (surface_return) and
    moves with the fluid there; if no surface is within its kernel's reach the liquid has gone:
    within ``release`` of the wall it is left there, deposited (at this step's start), elsewhere
    it is free and drifts with the vapour."""
    for p in prange(npts):
        if pstate[p] != 0:
            continue
        r_p = 0.5 * d_p[p]
        if confine:
            if rho_s[p] >= rho_mid:
                liquid[p] = True
            elif liquid[p]:
                ok, sx, sy, sz = phys.surface_return(rho_s[p], rho_mid, grad[0, p], grad[1, p], grad[2, p], h_s)
                if ok:
                    ppos[0, p] += sx
                    ppos[1, p] += sy
                    ppos[2, p] += sz
                    for d in range(3):
                        pvel[d, p] = u[d, p]
                else:
                    liquid[p] = False
                    if wall and ppos[nax, p] - wall_pos <= release:
                        ppos[nax, p] = wall_pos + r_p
                        for d in range(3):
                            pvel[d, p] = 0.0
                        pstate[p] = 1
                        pevent_t[p] = t0
                        continue
                if wall and ppos[nax, p] - wall_pos <= r_p:
                    ppos[nax, p] = wall_pos + r_p
                    for d in range(3):
                        pvel[d, p] = 0.0
                    pstate[p] = 1
                    pevent_t[p] = t0
                    continue
        if rho_f[p] > 0.0:
            sx = u[0, p] - pvel[0, p]
            sy = u[1, p] - pvel[1, p]
            sz = u[2, p] - pvel[2, p]
            slip = math.sqrt(sx * sx + sy * sy + sz * sz)
            tau = phys.drag_response_time(rho_p[p], d_p[p], rho_f[p], mu_f[p], slip)
        else:
            tau = 1e300
        y_old = ppos[nax, p]
        d0 = 0.0
        d1 = 0.0
        d2 = 0.0
        for d in range(dim):
            if tau < 1e299:
                vn, dd = phys.relax_exact(pvel[d, p], u[d, p], g[d], tau, dt)
            else:
                vn = pvel[d, p] + g[d] * dt
                dd = pvel[d, p] * dt + 0.5 * g[d] * dt * dt
            pvel[d, p] = vn
            if d == 0:
                d0 = dd
            elif d == 1:
                d1 = dd
            else:
                d2 = dd
        dn = d0 if nax == 0 else (d1 if nax == 1 else d2)
        y_new = y_old + dn
        frac = 1.0
        event = 0
        if wall and y_new - wall_pos <= r_p:
            # touched the wall during the step: stop where the path reaches height r_p
            if dn < 0.0 and y_old - wall_pos > r_p:
                frac = (y_old - wall_pos - r_p) / (-dn)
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
            for d in range(3):
                pvel[d, p] = 0.0
        if event != 0:
            pstate[p] = event
            pevent_t[p] = t0 + frac * dt


@njit(inline="always")
def _fluid_shepard(xq, yq, zq, hq, F, out, pos, h, m, rho, kind, dim, lo, length, periodic, csize, ncell, cell_start,
                   hmax, hmax_all, axt, axg, nax_, cbuf):
    """Shepard average over the fluid particles around a point, each with its pair's kernel
    W(r, (h_q + h_b)/2): out[k] = sum_b V_b W F[k, b] / sum_b V_b W (V_b = m_b/rho_b).  Returns
    the weight sum (0: no fluid in reach, out untouched).  Used wherever the fluid's state is
    carried somewhere else (the buffer above the open top)."""
    nf = F.shape[0]
    nc = _stencil(xq, yq, zq, hq, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, hmax_all, lo, length, periodic,
                  csize, ncell, cell_start, hmax, axt, axg, nax_, cbuf)
    sw = 0.0
    acc = np.zeros(nf)
    for ic in range(nc):
        cell = cbuf[ic]
        for b in range(cell_start[cell], cell_start[cell + 1]):
            if kind[b] != P.KIND_FLUID:
                continue
            dx, dy, dz, r2 = phys.separation(xq, yq, zq, pos, b, length, periodic)
            sup = hq + h[b]
            if r2 < sup * sup:
                w = m[b] / rho[b] * phys.kernel_hyperbolic_w(math.sqrt(r2), 0.5 * sup, dim)
                sw += w
                for k in range(nf):
                    acc[k] += w * F[k, b]
    if sw > 0.0:
        for k in range(nf):
            out[k] = acc[k] / sw
    return sw


@njit(parallel=True, cache=True)
def _freeze_buffer(n, kind, acc, dedt, q_wall, p_wall, p_top, kbuf):
    for a in prange(n):
        if kind[a] == kbuf:
            acc[0, a] = 0.0
            acc[1, a] = 0.0
            acc[2, a] = 0.0
            dedt[a] = 0.0
            q_wall[a] = 0.0
            p_wall[a] = 0.0
            p_top[a] = 0.0


@njit(parallel=True, cache=False)
def _kick(n, vel, acc, e, dedt, dt, dim, with_e):
    for a in prange(n):
        phys.kick_particle(a, vel, acc, e, dedt, dt, dim, with_e)


@njit(parallel=True, cache=False)
def _predict(n, vel, acc, e, dedt, dt, dim, vel_out, e_out):
    for a in prange(n):
        phys.predict_particle(a, vel, acc, e, dedt, dt, dim, vel_out, e_out)


@njit(parallel=True, cache=False)
def _drift(n, pos, vel, dt, dim, lo, length, periodic):
    for a in prange(n):
        phys.drift_particle(a, pos, vel, dt, dim, lo, length, periodic)


@njit(parallel=True, cache=False)
def _step_limit(n, h, rho, T, vel, acc, pos, e, dedt, par, cfl, visc, therm, force, cool, dt_out):
    for a in prange(n):
        dt_out[a] = phys.step_limit_particle(a, h, rho, T, vel, acc, pos, e, dedt, par, cfl, visc, therm, force, cool)


# --------------------------------------------------------------------------------------
# backend object
# --------------------------------------------------------------------------------------
class CPUBackend:
    """The CPU path.  Entry points (identical on every backend): ``sort``, ``density``,
    ``rates``, ``kick``, ``drift``, ``predict``, ``step_limits``."""

    name = "cpu"
    precision = "float64"

    def __init__(self, domain, par: np.ndarray, dim: int, eps_k: float, threads: int | None = None):
        if threads is not None:
            numba.set_num_threads(int(threads))
        self.threads = numba.get_num_threads()
        self.dim = dim
        self.eps_k = float(eps_k)
        self.par = np.ascontiguousarray(par, dtype=np.float64)
        self.lo = np.ascontiguousarray(domain.lo, dtype=np.float64)
        self.length = np.ascontiguousarray(domain.length, dtype=np.float64)
        self.periodic = np.ascontiguousarray(domain.periodic, dtype=np.bool_)
        self.korteweg = bool(self.par[P.P_KORTEWEG] != 0.0)
        self.conduction = not (self.par[P.P_ISOTHERMAL] > 0.5)
        self.grad_h = bool(self.par[P.P_GRAD_H] > 0.5 and int(self.par[P.P_LR_MODE]) == P.LR_ADAPTIVE)
        self.open_top = bool(self.par[P.P_TOP] > 0.5)
        #: the rigid bodies (set by the sim; None without): their centres and radii place the
        #: fluid-child pairs' no-slip extrapolation
        self.bodies = None
        self.lb = np.array(long_bound(int(self.par[P.P_LR_MODE]), self.par[P.P_LR_FACTOR], self.par[P.P_LR_LENGTH]))
        self.stage_seconds: dict[str, float] = {}
        self.pair_counts: dict[str, int] = {}
        self._grid = None
        #: cell size policy: "smallest" support (default) or "largest" (one cell size set by the
        #: largest reach, the textbook choice; kept to measure the difference, scripts/bench_neighbours.py)
        self.cell_policy = "smallest"
        #: the reach check of every density pass (unit tests of pair sums in tiny boxes turn it off)
        self.reach_check = True

    # ---- bookkeeping -----------------------------------------------------------------
    def _tick(self, stage, t0):
        self.stage_seconds[stage] = self.stage_seconds.get(stage, 0.0) + time.perf_counter() - t0

    def _count(self, stage, pairs, n):
        self.pair_counts[stage] = self.pair_counts.get(stage, 0) + int(pairs[:n].sum())

    def reach(self, h_max: float) -> float:
        """Largest pair distance any pass can need for the given largest h."""
        k = max(2.0, self.lb[0] + self.lb[1]) * h_max
        return max(k, self.lb[2])

    def check_reach(self, state, h_max: float | None = None) -> None:
        """Error out if a pair could interact through more than one periodic image."""
        n = state.n
        r = self.reach(float(state.h[:n].max()) if h_max is None else h_max)
        for d in range(self.dim):
            if self.periodic[d] and r >= 0.5 * self.length[d]:
                from ..errors import SimulationError

                raise SimulationError(
                    f"interaction reach {r:.4g} exceeds half the periodic box ({0.5 * self.length[d]:.4g}) "
                    f"along axis {'xyz'[d]}: enlarge the box or refine the vapour"
                )

    # ---- stages ----------------------------------------------------------------------
    def sort(self, state) -> None:
        """Rebuild the cell list and reorder the particle arrays by cell."""
        t0 = time.perf_counter()
        n = state.n
        h_min = float(state.h[:n].min())
        csize = np.ones(3)
        ncell = np.ones(3, np.int64)
        target = 2.0 * h_min if self.cell_policy == "smallest" else self.reach(float(state.h[:n].max()))
        for _ in range(60):
            for d in range(3):
                if d < self.dim:
                    ncell[d] = max(1, int(self.length[d] / target))
                    csize[d] = self.length[d] / ncell[d]
                else:
                    ncell[d] = 1
                    csize[d] = 1.0
            if ncell.prod() <= 2 * n + 64:  # O(N) memory, whatever the spread of h
                break
            target *= 1.25
        ncells = int(ncell.prod())
        cell_id = np.empty(n, np.int64)
        _cell_ids(n, state.pos, self.lo, csize, ncell, cell_id)
        cell_start = np.empty(ncells + 1, np.int64)
        order = np.empty(n, np.int64)
        _counting_sort(n, cell_id, ncells, cell_start, order)
        state.permute(order)
        self._grid = (csize, ncell, cell_start, np.empty(ncells))
        self._tick("neighbours", t0)

    def _refresh_hmax(self, state):
        csize, ncell, cell_start, hmax = self._grid
        _cell_hmax(cell_start.shape[0] - 1, cell_start, state.h, hmax)
        return float(hmax.max()) if hmax.size else 0.0

    def density(self, state, update_h: bool = True, iterations: int = 1) -> None:
        """Summation density with the current h, then T (from e), u and h (a Newton step from rho)."""
        t0 = time.perf_counter()
        n = state.n
        csize, ncell, cell_start, hmax = self._grid
        for _ in range(max(1, iterations)):
            hmax_all = self._refresh_hmax(state)
            _density_pass(n, _chunks(n), state.pos, state.h, state.m, state.kind, state.rho, state.rho_lr, state.drho_dh,
                          state.zeta, self.par,
                          state.pairs, self.dim, self.lo, self.length, self.periodic, csize, ncell, cell_start, hmax,
                          hmax_all, self.lb)
            self._count("density", state.pairs, n)
            if self.reach_check:
                self.check_reach(state, hmax_all)  # every pass: the largest h is at hand
            _state_update(n, state.rho, state.rho_lr, state.drho_dh, state.e, state.u, state.T, state.h, state.m,
                          self.par, self.dim, self.eps_k, update_h)
        self._tick("density", t0)

    def temperature(self, state, e) -> None:
        """T (and u) from a given thermal energy (the step's predicted e, or the state's own)."""
        n = state.n
        _state_update(n, state.rho, state.rho_lr, state.drho_dh, e, state.u, state.T, state.h, state.m, self.par,
                      self.dim, self.eps_k, False)

    def rates(self, state, vel) -> None:
        """Gradients then rates, with velocities ``vel`` (the step's predicted velocity)."""
        n = state.n
        csize, ncell, cell_start, hmax = self._grid
        hmax_all = self._refresh_hmax(state)
        t0 = time.perf_counter()
        bodies = self.bodies
        if bodies is not None:
            bX, bR = bodies.X, bodies.radius
            depth = np.zeros(n)
            ch = state.body[:n] >= 0
            depth[ch] = bR[state.body[:n][ch]] - np.sqrt(np.sum(state.ref[:, :n][:, ch] ** 2, axis=0))
        else:
            bX, bR, depth = np.zeros((3, 1)), np.zeros(1), np.zeros(1)
        _gradient_pass(n, _chunks(n), state.pos, state.kind, state.h, state.m, state.rho, state.T, state.drho_dh,
                       state.zeta, state.chi, self.par, state.S, state.C, state.grad_rho, state.lap_rho, state.pairs,
                       self.dim, self.lo, self.length, self.periodic, csize, ncell, cell_start, hmax, hmax_all,
                       self.korteweg, self.lb, self.grad_h)
        self._count("gradients", state.pairs, n)
        self._tick("gradients", t0)
        t0 = time.perf_counter()
        _rates_pass(n, _chunks(n), state.pos, vel, state.h, state.m, state.kind, state.rho, state.T, state.chi, self.par, state.S,
                    state.C, state.acc, state.dedt, state.dudt, state.q_wall, state.p_wall, state.p_top, state.p_solid,
                    state.pairs, self.dim, self.lo, self.length, self.periodic, csize, ncell,
                    cell_start, hmax, hmax_all, self.korteweg, self.lb, self.conduction, self.grad_h, state.body,
                    bX, bR, depth)
        self._count("rates", state.pairs, n)
        if self.open_top:
            _freeze_buffer(n, state.kind, state.acc, state.dedt, state.q_wall, state.p_wall, state.p_top, P.KIND_BUFFER)
        self._tick("rates", t0)

    def buffer(self, state) -> None:
        """The open top's buffer particles take the fluid's state at the plane (after the density
        pass, before the rates)."""
        if not self.open_top:
            return
        t0 = time.perf_counter()
        n = state.n
        csize, ncell, cell_start, hmax = self._grid
        fields = np.vstack([state.rho[None, :n], state.T[None, :n], state.vel[:, :n]])
        _buffer_state(n, _chunks(n), state.pos, state.vel, state.h, state.m, state.kind, state.rho, state.T, state.e,
                      state.acc, state.dedt, fields, self.par, self.dim, self.lo, self.length, self.periodic, csize,
                      ncell, cell_start, hmax, self._refresh_hmax(state), self.eps_k)
        self._tick("boundaries", t0)

    def points_sample(self, state, pts) -> None:
        """Fluid velocity, density and viscosity at the suspended point particles."""
        t0 = time.perf_counter()
        csize, ncell, cell_start, hmax = self._grid
        _points_sample(pts.n, _chunks(pts.n), pts.pos, pts.state, pts.h, pts.u, pts.rho_f, pts.mu_f, state.n,
                       state.pos, state.vel, state.h, state.m, state.kind, state.rho, self.par, self.dim, self.lo,
                       self.length, self.periodic, csize, ncell, cell_start, hmax, self._refresh_hmax(state), self.eps_k)
        if pts.confine:
            _points_surface(pts.n, _chunks(pts.n), pts.pos, pts.state, float(pts.h_surface), pts.rho_s,
                            pts.grad_rho, state.pos, state.m, state.kind, self.par, self.dim, self.lo, self.length,
                            self.periodic, csize, ncell, cell_start, hmax, self._refresh_hmax(state))
        self._tick("particles", t0)

    def points_update(self, pts, dt: float, t0: float, domain) -> None:
        """Advance the point particles over dt (drag, gravity, deposition, escape)."""
        tt = time.perf_counter()
        g = np.ascontiguousarray(self.par[P.P_GX: P.P_GX + 3])
        _points_update(pts.n, pts.pos, pts.vel, pts.state, pts.event_time, pts.u, pts.rho_f, pts.mu_f, pts.diameter,
                       pts.density, g, dt, t0, self.dim, self.dim - 1, bool(domain.wall), domain.wall_pos,
                       bool(domain.top), domain.top_pos, self.lo, self.length, self.periodic, bool(pts.confine),
                       pts.liquid, pts.rho_s, pts.grad_rho, float(pts.h_surface), float(pts.rho_mid),
                       float(pts.release_height))
        self._tick("particles", tt)

    def kick(self, state, dt: float) -> None:
        t0 = time.perf_counter()
        _kick(state.n, state.vel, state.acc, state.e, state.dedt, dt, self.dim, self.conduction)
        self._tick("integrate", t0)

    def predict(self, state, dt: float, vel_out, e_out) -> None:
        _predict(state.n, state.vel, state.acc, state.e, state.dedt, dt, self.dim, vel_out, e_out)

    def drift(self, state, dt: float) -> None:
        t0 = time.perf_counter()
        _drift(state.n, state.pos, state.vel, dt, self.dim, self.lo, self.length, self.periodic)
        self._tick("integrate", t0)

    def step_limits(self, state, numerics) -> float:
        n = state.n
        out = np.empty(n)
        therm = numerics.thermal_safety if self.conduction else 0.0
        cool = numerics.cooling_safety if self.conduction else 0.0
        _step_limit(n, state.h, state.rho, state.T, state.vel, state.acc, state.pos, state.e, state.dedt, self.par,
                    numerics.cfl, numerics.viscous_safety, therm, numerics.force_safety, cool, out)
        if n == 0:
            return float("inf")
        i = int(np.argmin(out))
        self.limit_index = i  # the particle that sets the step (named if the step falls below its floor)
        return float(out[i])
