"""What one particle does in a pass: the bodies of the loop shells, written once for every
backend (DESIGN.md: only the loop shells differ).

The CPU backend runs ``for a in prange(n): X_particle(a, ...)``; the CUDA backend runs one thread
per particle, ``a = cuda.grid(1); X_particle(a, ...)``.  Both compile these plain functions with
the physics (:func:`coffeering.physics.compile.compile_physics` puts them in the same namespace),
so the neighbour search, the images and the sums are the same code, and the same order of
summation, on both.

Rules, as for the physics modules: ``math`` and module-level constants only, no numpy, no
allocation (a device function cannot allocate), arrays only as arguments; a function may call
a physics function or another function here by its bare name.

Neighbour search without buffers.  The cells a particle must visit are found per axis (the
cells whose slab lies within the reach; on a periodic axis whose stencil would wrap, every cell
once, at its nearest image) and visited in the order z, y, x, each cell kept only if the gap
between the particle and the cell's box is below the bound of the pair with the largest h the
cell holds (see the CPU module's doc).  Nothing is stored: the per-axis entries are recomputed
inside the loops (a few flops against the pair sums they guard).
"""

from __future__ import annotations

import math

from ..physics.boundary import mirror_coordinate
from ..physics.eos import vdw_internal_energy, vdw_sound_speed_bound
from ..physics.kernels import kernel_hyperbolic_dwdh, kernel_hyperbolic_w
from ..physics.pairs import long_range_pair, smoothing_length_newton, step_limit
from ..physics.params import IMG_NONE, IMG_WALL, KIND_BUFFER, P_ALPHA, P_BETA, P_CV, P_ETA_L, P_ETA_V, P_ISOTHERMAL, \
    P_KAPPA_L, P_KAPPA_V, P_KBAR, P_LR_FACTOR, P_LR_LENGTH, P_LR_MODE, P_NORMAL_AXIS, P_RHO_L_REF, P_RHO_V_REF, \
    P_T_HOLD, P_WALL, P_WALL_POS, P_WALL_R0, P_WALL_W
from ..physics.transport import blend_phase

#: small helpers of the innermost loops, inlined in numba IR on the CPU (physics.compile)
INLINE = ("axis_gap", "pair_bound", "axis_setup", "axis_entry", "min_image", "image_query")


def axis_gap(o, f, c):
    """Gap along one axis between a point at offset f inside its cell and the cell o cells away."""
    if o > 0:
        return o * c - f
    if o < 0:
        return f - (o + 1) * c
    return 0.0


def pair_bound(ha, hb, k1, k2, c0, l1, l2, e0):
    """The largest separation at which a pass needs (a, b): the larger of two linear bounds
    k1 h_a + k2 h_b + c0 (short range) and l1 h_a + l2 h_b + e0 (long range, or zero)."""
    b1 = k1 * ha + k2 * hb + c0
    b2 = l1 * ha + l2 * hb + e0
    return b1 if b1 > b2 else b2


def axis_setup(x, lo, c, n, reach, periodic):
    """(k, f, L, count, full) of one axis: the point's cell k and its offset f in it, the half
    width L of the stencil, how many entries the axis loop visits, and whether it scans every
    cell once (a periodic axis whose stencil would wrap onto itself)."""
    k = int(math.floor((x - lo) / c))
    if k < 0:
        k = 0
    elif k >= n:
        k = n - 1
    f = x - lo - k * c
    L = int(reach / c) + 1
    full = periodic and 2 * L + 1 >= n
    count = n if full else 2 * L + 1
    return k, f, L, count, full


def axis_entry(j, k, f, L, full, n, c, periodic):
    """Entry j of an axis loop: (cell index t, gap to it, ok); ok is False for a cell off a
    closed axis."""
    if full:
        o = j - k
        g = axis_gap(o, f, c)
        g2 = axis_gap(o - n, f, c)
        g3 = axis_gap(o + n, f, c)
        if g2 < g:
            g = g2
        if g3 < g:
            g = g3
        return j, g, True
    o = j - L
    t = k + o
    if t < 0 or t >= n:
        if not periodic:
            return 0, 0.0, False
        # |o| <= L and 2 L + 1 < n here: one wrap at most (no integer modulo in the inner loop)
        t = t + n if t < 0 else t - n
    return t, axis_gap(o, f, c), True


def min_image(d, length, periodic):
    if periodic:
        half = 0.5 * length
        if d > half:
            return d - length
        if d < -half:
            return d + length
    return d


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


def density_particle(a, pos, h, m, kind, par, dim, lo, length, periodic, csize, ncell, cell_start, hmax, hmax_all,
                     lb0, lb1, lb2):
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
    wfac = par[P_WALL_W]
    ha = h[a]
    reach = pair_bound(ha, hmax_all, 1.0, 1.0, 0.0, lb0, lb1, lb2)
    s = 0.0
    sl = 0.0
    sh = 0.0
    sz = 0.0
    cnt = 0
    nx = ncell[0]
    ny = ncell[1]
    nz = ncell[2]
    for img in range(2):
        ok, xq, yq, zq = image_query(img, pos[0, a], pos[1, a], pos[2, a], nax, par, reach)
        if not ok:
            continue
        cf = wfac if img == IMG_WALL else 1.0
        kx, fx, Lx, cx, wx = axis_setup(xq, lo[0], csize[0], nx, reach, periodic[0])
        ky, fy, Ly, cy, wy = axis_setup(yq, lo[1], csize[1], ny, reach, periodic[1])
        kz, fz, Lz, cz, wz = axis_setup(zq, lo[2], csize[2], nz, reach, periodic[2])
        for jz in range(cz):
            tz, gz, okz = axis_entry(jz, kz, fz, Lz, wz, nz, csize[2], periodic[2])
            if not okz or gz >= reach:
                continue
            for jy in range(cy):
                ty, gy, oky = axis_entry(jy, ky, fy, Ly, wy, ny, csize[1], periodic[1])
                if not oky or gy >= reach:
                    continue
                gyz = gy * gy + gz * gz
                base = nx * (ty + ny * tz)
                for jx in range(cx):
                    tx, gx, okx = axis_entry(jx, kx, fx, Lx, wx, nx, csize[0], periodic[0])
                    if not okx or gx >= reach:
                        continue
                    cell = tx + base
                    if cell_start[cell + 1] == cell_start[cell]:
                        continue
                    bnd = pair_bound(ha, hmax[cell], 1.0, 1.0, 0.0, lb0, lb1, lb2)
                    if gx * gx + gyz >= bnd * bnd:
                        continue
                    for b in range(cell_start[cell], cell_start[cell + 1]):
                        dx = min_image(xq - pos[0, b], length[0], periodic[0])
                        dy = min_image(yq - pos[1, b], length[1], periodic[1])
                        dz = min_image(zq - pos[2, b], length[2], periodic[2])
                        r2 = dx * dx + dy * dy + dz * dz
                        hb = h[b]
                        sup = ha + hb
                        Hab = long_range_pair(ha, hb, mode, lfac, llen)
                        in_short = r2 < sup * sup
                        in_long = r2 < 4.0 * Hab * Hab
                        if in_short or in_long:
                            r = math.sqrt(r2)
                            cnt += 1
                            if in_short:
                                s += m[b] * kernel_hyperbolic_w(r, 0.5 * sup, dim)
                                sh += 0.5 * m[b] * kernel_hyperbolic_dwdh(r, 0.5 * sup, dim)
                            if in_long:
                                if kind[b] != KIND_BUFFER or b == a:
                                    sl += cf * m[b] * kernel_hyperbolic_w(r, Hab, dim)
                                sz += cf * m[b] * kernel_hyperbolic_dwdh(r, Hab, dim)
    return s, sl, sh, sz, cnt - 1  # the self term is not a pair


# ---- per-particle stages without neighbours ------------------------------------------------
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


def kick_particle(a, vel, acc, e, dedt, dt, dim, with_e):
    """v += dt a (and e += dt de/dt): half a kick of the velocity Verlet step."""
    for d in range(dim):
        vel[d, a] += dt * acc[d, a]
    if with_e:
        e[a] += dt * dedt[a]


def predict_particle(a, vel, acc, e, dedt, dt, dim, vel_out, e_out):
    """The predicted v*, e* at the end of the step, for the velocity-dependent rates."""
    for d in range(3):
        vel_out[d, a] = vel[d, a] + dt * acc[d, a] if d < dim else 0.0
    e_out[a] = e[a] + dt * dedt[a]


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
    eta = blend_phase(rho[a], par[P_ETA_V], par[P_ETA_L], par[P_RHO_V_REF], par[P_RHO_L_REF])
    kap = blend_phase(rho[a], par[P_KAPPA_V], par[P_KAPPA_L], par[P_RHO_V_REF], par[P_RHO_L_REF])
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
