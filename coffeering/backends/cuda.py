"""CUDA backend: the loop shells of every stage as ``numba.cuda`` kernels, over the same pass
bodies (backends/passes/) and physics as the CPU, compiled with
``numba.cuda.jit(device=True, inline=True)``.  Nothing physical is written here.

The particle state lives on the device for the whole run (:class:`CUDABackend`): the host
State is brought up to date only when the Simulation reads it (output, a failed check's
message).  Per step the host reads only scalars: the smallest and largest h (the cell grid),
the largest h per cell (the reach), pair counts, the run's checks and books, and the step
limit.  The open top's exchange (boundaries.open_top_exchange) runs on the device too, on the
steps ``top_pending`` flags: the particles it selects are compacted with a prefix sum, and only
their rows come to the host (those crossing the plane, for the books; the buffer layer's, for
the refill scan); kinds flip in place, deletion is a compaction of every array into its spare,
and the inflow's new particles are copies of their donors' rows.

Neighbour search on the device: cell ids, a count per cell with atomics, a chunked prefix sum,
a fill with atomics and then each cell's list put back in particle order (an insertion sort
per cell), so the order is exactly the CPU's stable counting sort; then every carried array is
gathered into that order.

Strategies of the pair passes (density, gradients, rates; numerics.gpu_strategy): ``gather``, one
thread per particle gathering over its neighbours (the CPU's loop, a thread per particle), and
``tiles``, one block per cell whose threads take the cell's particles and stage the particles of
the whole cell's stencil through shared memory, a run of adjacent cells at a time
(passes.tile_stencil, passes.row_run).  Both call the same pair functions (passes.*_pair) on the
same pairs; only the order of each sum may differ.  Which is faster has not been measured on a
GPU yet (scripts/bench.py --backend cuda times both): ``gather`` is the default.  The other
passes (the open top's buffer, point particles, children) are per-item gathers in both.
"""

from __future__ import annotations

import os as _os
import time

import numpy as np
from numba import config as _numba_config
from numba import cuda

from ..physics import params as P
from ..physics.compile import compile_physics
from ..physics.params import TOP_CROSSING, TOP_KEPT
from ..state import PERSISTENT, WORK
from . import bundles as B
from . import passes
from .base import Backend, point_capture, point_noise

#: threads per block of the per-particle kernels.  The Numba CUDA simulator runs each thread as a
#: Python thread and takes a lock around every device-function call: 128 threads contend for it
#: and a parity run took 1.3 to 15 minutes (the same run), so it gets few threads per block
THREADS = int(_os.environ.get("COFFEERING_CUDA_THREADS", 4 if _numba_config.ENABLE_CUDASIM else 128))
#: per-thread scratch of the neighbour search: cells per axis within a particle's reach
#: (check_scratch tells the host when a case needs more)
AXIS_CELLS = 64
#: threads per block of the tiles strategy, and the particles staged at a time: one warp (a
#: liquid cell of side 2 h_min holds ~10 particles in 2D, ~30 in 3D; not yet tuned on a GPU)
TILE = int(_os.environ.get("COFFEERING_CUDA_TILE", 4 if _numba_config.ENABLE_CUDASIM else 32))
SCAN_CHUNKS = 1024  # threads of the prefix sum over the cells

#: the physics and the pass bodies compiled as CUDA device functions.  Kernels below are plain
#: module-level functions (the simulator swaps the module globals they name) wrapped by cuda.jit
#: on first use, or compiled to PTX by the compile check.
dev = compile_physics(cuda.jit(device=True, inline=True), "cuda", extra=passes.MODULES)
_kernels: dict = {}


def usable() -> tuple[bool, str]:
    """(True, device name) when numba sees a CUDA GPU it can use, else (False, why not)."""
    try:
        if not cuda.is_available():
            return False, "numba.cuda.is_available() is False (no GPU or no CUDA driver)"
        return True, str(cuda.get_current_device().name)
    except Exception as exc:  # a driver that fails on first contact
        return False, f"the CUDA driver failed: {exc}"


@cuda.jit(device=True, inline=True)
def _scratch():
    """A thread's scratch for the neighbour search: the per-axis cell lists and gaps of
    passes.axis_list (check_scratch: a case's lists fit AXIS_CELLS)."""
    return cuda.local.array((3, AXIS_CELLS), np.int64), cuda.local.array((3, AXIS_CELLS), np.float64)


# --------------------------------------------------------------------------------------
# kernels: loop shells, one thread per particle (or cell, or point particle)
# --------------------------------------------------------------------------------------
def density_kernel(a0, a1, fields, out, grid, par, dim, hmax_all, lb):
    """The density pass (passes.density_particle)."""
    a = a0 + cuda.grid(1)
    if a < a1:
        axt, axg = _scratch()
        dev.density_particle(a, fields, out, grid, par, dim, hmax_all, lb, axt, axg)


def state_update_kernel(a0, a1, arrays, par, dim, eps_k, update_h):
    a = a0 + cuda.grid(1)
    if a < a1:
        dev.state_update_particle(a, arrays, par, dim, eps_k, update_h)


def kick_kernel(a0, a1, vel, acc, e, dedt, dt, dim, with_e):
    a = a0 + cuda.grid(1)
    if a < a1:
        dev.kick_particle(a, vel, acc, e, dedt, dt, dim, with_e)


def predict_kernel(a0, a1, vel, acc, e, dedt, dt, dim, vel_out, e_out):
    a = a0 + cuda.grid(1)
    if a < a1:
        dev.predict_particle(a, vel, acc, e, dedt, dt, dim, vel_out, e_out)


def drift_kernel(a0, a1, pos, vel, dt, dim, lo, length, periodic):
    a = a0 + cuda.grid(1)
    if a < a1:
        dev.drift_particle(a, pos, vel, dt, dim, lo, length, periodic)


def step_limit_kernel(a0, a1, arrays, par, safety, dt_out):
    a = a0 + cuda.grid(1)
    if a < a1:
        dt_out[a] = dev.step_limit_particle(a, arrays, par, safety)


def rates_kernel(a0, a1, fields, out, grid, bodies, par, dim, hmax_all, lb, flags):
    """The rates pass (passes.rates_particle)."""
    a = a0 + cuda.grid(1)
    if a < a1:
        axt, axg = _scratch()
        dev.rates_particle(a, fields, out, grid, bodies, par, dim, hmax_all, lb, flags, axt, axg)


def gradient_kernel(a0, a1, fields, out, grid, par, dim, hmax_all, lb, flags):
    """The gradient pass (passes.gradient_particle)."""
    a = a0 + cuda.grid(1)
    if a < a1:
        axt, axg = _scratch()
        dev.gradient_particle(a, fields, out, grid, par, dim, hmax_all, lb, flags, axt, axg)


# ---- the pair passes as cell tiles through shared memory (numerics.gpu_strategy: tiles) --------
# One block per cell: its threads take the cell's particles (TILE at a time) and walk the whole
# cell's stencil (passes.tile_stencil) as runs of cells adjacent in memory (passes.tile_next,
# row_run), staging each run's particles in shared memory TILE at a time; each thread then adds
# the staged particles to its own sums with the same pair functions as the gather (passes.*_pair
# reading slot s of the staged arrays).  Every thread of a block takes the same walk (it is the
# cell's, not the particle's), so the barriers are met by all; a thread past the cell's end
# stages and waits but adds nothing.


@cuda.jit(device=True, inline=True)
def _put1(src, dst, b, s):
    """Particle b's entry of a per-particle array into slot s of its staged copy."""
    dst[s] = src[b]


@cuda.jit(device=True, inline=True)
def _put2(src, dst, b, s):
    """Particle b's column of a (k, n) array into column s of its staged copy."""
    for r in range(src.shape[0]):
        dst[r, s] = src[r, b]


@cuda.jit(device=True, inline=True)
def _queries(a, pos, ha, hmax_all, lb, par):
    """Particle a's two query points, (ok, x, y, z, cohesive weight) for itself and its wall
    image (passes.image_query, image_weight), within a's reach."""
    reach = dev.pair_reach(ha, hmax_all, lb)
    nax = par.normal_axis
    ok0, x0, y0, z0 = dev.image_query(0, pos[0, a], pos[1, a], pos[2, a], nax, par, reach)
    ok1, x1, y1, z1 = dev.image_query(1, pos[0, a], pos[1, a], pos[2, a], nax, par, reach)
    return (ok0, x0, y0, z0, dev.image_weight(0, par)), (ok1, x1, y1, z1, dev.image_weight(1, par))


def _tiles(shared, stage, own, pair, finish):
    """A pair pass as cell tiles, from its five pieces (device functions): ``shared()`` the
    pass's staging arrays in shared memory; ``stage(fields, staged, b, s, flags)`` particle b
    into slot s; ``own(a, fields, par, flags)`` -> (walks, h_a, a's data, the empty sums), walks
    False when the pass needs no pairs (the gradients without Korteweg); ``pair(a, b, s, staged,
    q, own, sums, fields, bodies, length, periodic, par, dim, flags)`` -> the sums with the staged
    neighbour in slot s added (q: passes.ImageQuery); ``finish(a, sums, own, fields, out, par,
    dim, flags)``.  The kernel takes the rates pass's arguments (CUDABackend._pairs gives the
    density and gradient passes empty bodies and flags where they have none)."""

    def tiles_kernel(c0, c1, fields, out, grid, bodies, par, dim, hmax_all, lb, flags):
        lo, length, periodic, csize, ncell, cell_start, hmax = grid
        c = c0 + cuda.blockIdx.x
        if c >= c1 or cell_start[c] == cell_start[c + 1]:
            return
        t = cuda.threadIdx.x
        axt, axg = _scratch()
        staged = shared()
        for base in range(cell_start[c], cell_start[c + 1], TILE):
            a = base + t
            live = a < cell_start[c + 1]
            ai = a if live else base
            walks, ha, ad, sums = own(ai, fields, par, flags)
            q0, q1 = _queries(ai, fields[0], ha, hmax_all, lb, par)
            cur = (-1, 0, 0, 0, 0, 0)
            while walks:
                b0, b1, cur = dev.tile_next(
                    cur, c, hmax[c], hmax_all, lb, par, lo, csize, ncell, periodic, cell_start, hmax, axt, axg
                )
                if b0 < 0:
                    break
                img = cur[0]
                ok, xq, yq, zq, cf = q1 if img == 1 else q0
                q = dev.ImageQuery(xq, yq, zq, img, cf, dev.image_pattern(img, par))
                for nb in range(b0, b1, TILE):
                    k = min(TILE, b1 - nb)
                    if t < k:
                        stage(fields, staged, nb + t, t, flags)
                    cuda.syncthreads()
                    if live and ok:
                        for s in range(k):
                            sums = pair(
                                ai, nb + s, s, staged, q, ad, sums, fields, bodies, length, periodic, par, dim, flags
                            )
                    cuda.syncthreads()
            if live:
                finish(a, sums, ad, fields, out, par, dim, flags)

    return tiles_kernel


@cuda.jit(device=True, inline=True)
def _core_shared():
    """Staging arrays of pos, h, m and one more per-particle array (the density's and the rates'
    kind, held as a float64, which compares exactly with the kind constants; the gradients'
    rho)."""
    sp = cuda.shared.array((3, TILE), np.float64)
    sh = cuda.shared.array(TILE, np.float64)
    sm = cuda.shared.array(TILE, np.float64)
    sx = cuda.shared.array(TILE, np.float64)
    return sp, sh, sm, sx


@cuda.jit(device=True, inline=True)
def _core_stage(pos, h, m, x, staged, b, s):
    """pos, h, m and x of particle b into slot s of staged = (sp, sh, sm, sx)."""
    sp, sh, sm, sx = staged
    _put2(pos, sp, b, s)
    _put1(h, sh, b, s)
    _put1(m, sm, b, s)
    _put1(x, sx, b, s)


# the density pass (passes.density_pair over staged neighbours): staged (pos, h, m, kind)
@cuda.jit(device=True, inline=True)
def _density_stage(fields, staged, b, s, flags):
    pos, h, m, kind = fields
    _core_stage(pos, h, m, kind, staged, b, s)


@cuda.jit(device=True, inline=True)
def _density_own(a, fields, par, flags):
    ha = fields[1][a]
    return True, ha, (ha, par.lr_mode, par.lr_factor, par.lr_length), (0.0, 0.0, 0.0, 0.0, 0)


@cuda.jit(device=True, inline=True)
def _density_pair(a, b, s, staged, q, ad, sums, fields, bodies, length, periodic, par, dim, flags):
    ha, mode, lfac, llen = ad
    p = dev.density_pair(a, b, s, staged, q.x, q.y, q.z, ha, q.cf, q.pat, length, periodic, mode, lfac, llen, dim)
    if p.short or p.long:
        return dev.density_add(sums, p)
    return sums


@cuda.jit(device=True, inline=True)
def _density_finish(a, sums, ad, fields, out, par, dim, flags):
    dev.density_store(a, sums, out)


density_tiles_kernel = _tiles(_core_shared, _density_stage, _density_own, _density_pair, _density_finish)


# the gradient pass (passes.gradient_pair over staged neighbours, gradient_own and gradient_finish
# at the end): staged (pos, h, m, rho); without Korteweg no pairs
@cuda.jit(device=True, inline=True)
def _gradient_stage(fields, staged, b, s, flags):
    _core_stage(fields[0], fields[2], fields[3], fields[4], staged, b, s)


@cuda.jit(device=True, inline=True)
def _gradient_own(a, fields, par, flags):
    ha = fields[2][a]
    ad = (ha, fields[4][a], par.cond_eps, par.lr_mode, par.lr_factor, par.lr_length, par.normal_axis)
    return flags[0], ha, ad, (0.0, 0.0, 0.0, 0.0, 0)


@cuda.jit(device=True, inline=True)
def _gradient_pair(a, b, s, staged, q, ad, sums, fields, bodies, length, periodic, par, dim, flags):
    ha, rhoa, eps, mode, lfac, llen, nax = ad
    return dev.gradient_pair(
        a, b, s, staged, q.x, q.y, q.z, q.img, ha, rhoa, nax, length, periodic, mode, lfac, llen, eps, dim, sums
    )


@cuda.jit(device=True, inline=True)
def _gradient_finish(a, sums, ad, fields, out, par, dim, flags):
    korteweg, grad_h = flags
    dev.gradient_own(a, fields, out, par, dim, grad_h)
    if korteweg:
        dev.gradient_finish(a, sums, ad[1], out, par)
    else:
        out[5][a] = 0  # pairs


gradient_tiles_kernel = _tiles(_core_shared, _gradient_stage, _gradient_own, _gradient_pair, _gradient_finish)


# the rates pass (passes.rates_own, rates_pair over staged neighbours, rates_finish): staged
# ((pos, h), (vel, m, kind, rho, T, chi, S, C)), chi only with grad-h and C only with Korteweg
@cuda.jit(device=True, inline=True)
def _rates_shared():
    sp, sh, sm, sk = _core_shared()
    sv = cuda.shared.array((3, TILE), np.float64)
    sr = cuda.shared.array(TILE, np.float64)
    sT = cuda.shared.array(TILE, np.float64)
    sc = cuda.shared.array(TILE, np.float64)
    sS = cuda.shared.array((6, TILE), np.float64)
    sC = cuda.shared.array((6, TILE), np.float64)
    return (sp, sh), (sv, sm, sk, sr, sT, sc, sS, sC)


@cuda.jit(device=True, inline=True)
def _rates_stage(fields, staged, b, s, flags):
    pos, vel, h, m, kind, rho, T, chi, S, C = fields
    korteweg, conduction, grad_h = flags
    (sp, sh), (sv, sm, sk, sr, sT, sc, sS, sC) = staged
    _core_stage(pos, h, m, kind, (sp, sh, sm, sk), b, s)
    _put2(vel, sv, b, s)
    _put1(rho, sr, b, s)
    _put1(T, sT, b, s)
    _put2(S, sS, b, s)
    if grad_h:
        _put1(chi, sc, b, s)
    if korteweg:
        _put2(C, sC, b, s)


@cuda.jit(device=True, inline=True)
def _rates_own(a, fields, par, flags):
    korteweg, conduction, grad_h = flags
    own = dev.rates_own(a, fields, par, korteweg, grad_h)
    return True, own.h, (own, dev.rates_constants(par)), dev.rates_zero()


@cuda.jit(device=True, inline=True)
def _rates_pair(a, b, s, staged, q, ad, sums, fields, bodies, length, periodic, par, dim, flags):
    own, cst = ad
    (sp, sh), src = staged
    geo = dev.rates_range(a, b, s, sp, sh, q, own.h, cst, length, periodic)
    if not geo.ok:
        return sums
    body, bX, bR, ref = bodies
    links = (fields[0], body, bX, bR, ref)
    return dev.rates_add(sums, dev.rates_pair(a, b, s, geo, src, links, q, own, cst, length, periodic, dim, flags), geo)


@cuda.jit(device=True, inline=True)
def _rates_finish(a, sums, ad, fields, out, par, dim, flags):
    dev.rates_finish(a, sums, fields, out, par)


rates_tiles_kernel = _tiles(_rates_shared, _rates_stage, _rates_own, _rates_pair, _rates_finish)


def buffer_kernel(a0, a1, fields, grid, par, dim, hmax_all, eps_k):
    """The open top's buffer (passes.buffer_particle)."""
    a = a0 + cuda.grid(1)
    if a < a1:
        axt, axg = _scratch()
        dev.buffer_particle(a, fields, grid, par, dim, hmax_all, eps_k, axt, axg)


def freeze_kernel(a0, a1, kind, acc, dedt, q_wall, p_wall, p_top):
    a = a0 + cuda.grid(1)
    if a < a1:
        dev.freeze_buffer_particle(a, kind, acc, dedt, q_wall, p_wall, p_top)


def points_sample_kernel(p0, p1, pts, fluid, grid, par, dim, hmax_all, eps_k):
    p = p0 + cuda.grid(1)
    if p < p1:
        axt, axg = _scratch()
        dev.points_sample_particle(p, pts, fluid, grid, par, dim, hmax_all, eps_k, axt, axg)


def points_surface_kernel(p0, p1, pts, fluid, grid, par, dim, hs, hmax_all, wedge):
    p = p0 + cuda.grid(1)
    if p < p1:
        axt, axg = _scratch()
        dev.points_surface_particle(p, pts, fluid, grid, par, dim, hs, hmax_all, wedge, axt, axg)


def points_update_kernel(p0, p1, pts, g, dt, t0, dim, geom, capture, noise):
    p = p0 + cuda.grid(1)
    if p < p1:
        dev.points_update_particle(p, pts, g, dt, t0, dim, geom, capture, noise)


def child_place_kernel(a0, a1, pos, vel, body, ref, Q, X, V, omega, dim, box):
    lo, length, periodic = box
    a = a0 + cuda.grid(1)
    if a < a1:
        dev.child_place_particle(a, pos, vel, body, ref, Q, X, V, omega, dim, lo, length, periodic)


def child_velocity_kernel(a0, a1, out, body, ref, Q, V, omega):
    a = a0 + cuda.grid(1)
    if a < a1:
        dev.child_velocity_particle(a, out, body, ref, Q, V, omega)


def child_reduce_kernel(a0, a1, body, ref, Q, m, acc, friction, gx, gy, gz, force, torque, fsum):
    """Each child's force and torque added to its body's, and its m friction to the body's friction
    coefficient (atomics: a true scatter, docs/architecture.md)."""
    a = a0 + cuda.grid(1)
    if a < a1 and body[a] >= 0:
        B = body[a]
        cuda.atomic.add(fsum, B, m[a] * friction[a])
        f = dev.child_load(a, body, ref, Q, m, acc, gx, gy, gz)
        cuda.atomic.add(force, (0, B), f[0])
        cuda.atomic.add(force, (1, B), f[1])
        cuda.atomic.add(force, (2, B), f[2])
        cuda.atomic.add(torque, (0, B), f[3])
        cuda.atomic.add(torque, (1, B), f[4])
        cuda.atomic.add(torque, (2, B), f[5])


# ---- the cell sort ---------------------------------------------------------------------------
def cell_ids_kernel(a0, a1, pos, lo, csize, ncell, cell_id):
    a = a0 + cuda.grid(1)
    if a < a1:
        cell_id[a] = dev.cell_of(pos[0, a], pos[1, a], pos[2, a], lo, csize, ncell)


def cell_count_kernel(a0, a1, cell_id, counts):
    """counts[c + 1] += 1 per particle in cell c (counts zeroed first)."""
    a = a0 + cuda.grid(1)
    if a < a1:
        cuda.atomic.add(counts, cell_id[a] + 1, 1)


def scan_chunks_kernel(k, total, chunk, counts, sums):
    """Prefix sum, first pass: each thread sums its chunk of ``counts``."""
    t = cuda.grid(1)
    if t < k:
        s = 0
        for i in range(t * chunk, min(total, (t + 1) * chunk)):
            s += counts[i]
        sums[t] = s


def scan_offsets_kernel(k, sums):
    """Prefix sum, second pass (one thread): the chunks' exclusive offsets."""
    if cuda.grid(1) == 0:
        run = 0
        for t in range(k):
            s = sums[t]
            sums[t] = run
            run += s


def scan_apply_kernel(k, total, chunk, counts, sums):
    """Prefix sum, last pass: each chunk's inclusive sums, from its offset (counts -> cell_start)."""
    t = cuda.grid(1)
    if t < k:
        run = sums[t]
        for i in range(t * chunk, min(total, (t + 1) * chunk)):
            run += counts[i]
            counts[i] = run


def cell_fill_kernel(a0, a1, cell_id, cell_start, fill, order):
    a = a0 + cuda.grid(1)
    if a < a1:
        c = cell_id[a]
        slot = cuda.atomic.add(fill, c, 1)
        order[cell_start[c] + slot] = a


def cell_order_kernel(c0, c1, cell_start, order):
    """Each cell's particles back in particle order (the atomics fill them in any order): the
    stable counting sort of the CPU, exactly."""
    c = c0 + cuda.grid(1)
    if c < c1:
        for i in range(cell_start[c] + 1, cell_start[c + 1]):
            v = order[i]
            j = i - 1
            while j >= cell_start[c] and order[j] > v:
                order[j + 1] = order[j]
                j -= 1
            order[j + 1] = v


def cell_hmax_kernel(c0, c1, cell_start, h, hmax):
    c = c0 + cuda.grid(1)
    if c < c1:
        hmax[c] = dev.cell_hmax(c, cell_start, h)


def gather1_kernel(a0, a1, src, dst, order):
    """dst[i] = src[order[i]]."""
    a = a0 + cuda.grid(1)
    if a < a1:
        dst[a] = src[order[a]]


def gather2_kernel(a0, a1, src, dst, order):
    """dst[k, i] = src[k, order[i]] for every row k."""
    a = a0 + cuda.grid(1)
    if a < a1:
        for k in range(src.shape[0]):
            dst[k, a] = src[k, order[a]]


# ---- the run's reductions, per particle (summed by cuda.reduce) ----------------------------------
def probe_kernel(a0, a1, acc, dudt, rho, pos, vel, e, T, out):
    """A value finite only if every rate and state value of the particle is."""
    a = a0 + cuda.grid(1)
    if a < a1:
        out[a] = (
            acc[0, a]
            + acc[1, a]
            + acc[2, a]
            + dudt[a]
            + rho[a]
            + pos[0, a]
            + pos[1, a]
            + pos[2, a]
            + vel[0, a]
            + vel[1, a]
            + vel[2, a]
            + e[a]
            + T[a]
        )


def books_kernel(a0, a1, kind, m, vel, q_wall, p_wall, p_top, p_solid, g, out):
    """Per particle, what the Simulation books: q_wall, p_wall, p_top over the box; m g.v and
    p_solid over the rigid children."""
    gx, gy, gz = g
    a = a0 + cuda.grid(1)
    if a < a1:
        box = kind[a] != P.KIND_BUFFER
        fluid = kind[a] == P.KIND_FLUID
        out[0, a] = q_wall[a] if box else 0.0
        out[1, a] = p_wall[a] if box else 0.0
        out[2, a] = p_top[a] if box else 0.0
        out[3, a] = m[a] * (gx * vel[0, a] + gy * vel[1, a] + gz * vel[2, a]) if fluid else 0.0
        out[4, a] = p_solid[a] if kind[a] == P.KIND_RIGID else 0.0


def top_flags_kernel(a0, a1, pos, vel, kind, nax, top, edge, inflow, out):
    """2 where the open top's exchange has work: a particle crossing the plane or a buffer
    particle beyond the buffer layer (passes.top_select); else 1 for a buffer particle moving in
    (with inflow: the refill scan's donors); else 0 (Backend.top_pending)."""
    a = a0 + cuda.grid(1)
    if a < a1:
        y = pos[nax, a]
        k = kind[a]
        f = 0
        if dev.top_select(k, y, top, edge, TOP_CROSSING) or not dev.top_select(k, y, top, edge, TOP_KEPT):
            f = 2
        elif inflow and k == P.KIND_BUFFER and vel[nax, a] < 0.0:
            f = 1
        out[a] = f


def top_select_kernel(a0, a1, pos, kind, nax, top, edge, which, flags):
    """flags[a + 1] = 1 where particle a is in the open top's selection ``which``
    (passes.top_select), else 0; flags[0] is set to 0 first, and the prefix sum of flags then
    numbers the selected particles (compact_kernel)."""
    a = a0 + cuda.grid(1)
    if a < a1:
        flags[a + 1] = 1 if dev.top_select(kind[a], pos[nax, a], top, edge, which) else 0


def compact_kernel(a0, a1, flags, order):
    """order[flags[a]] = a where the prefix sum ``flags`` steps up at a: the selected particles'
    indices, in particle order."""
    a = a0 + cuda.grid(1)
    if a < a1:
        if flags[a + 1] > flags[a]:
            order[flags[a]] = a


def flip_kind_kernel(a0, a1, idx, kind):
    """Particles idx cross the open top's plane: a buffer particle becomes fluid, any other a buffer particle."""
    a = a0 + cuda.grid(1)
    if a < a1:
        i = idx[a]
        kind[i] = P.KIND_FLUID if kind[i] == P.KIND_BUFFER else P.KIND_BUFFER


def place_kernel(a0, a1, at, ids, pos, pid):
    """Particle a0 + k (k = 0, 1, ...) is put at at[:, k] with id ids[k] (the inflow's new particles)."""
    a = a0 + cuda.grid(1)
    if a < a1:
        k = a - a0
        pos[0, a] = at[0, k]
        pos[1, a] = at[1, k]
        pos[2, a] = at[2, k]
        pid[a] = ids[k]


def pin_kernel(a0, a1, arrays, out_ke, pin, dim, box):
    a = a0 + cuda.grid(1)
    if a < a1:
        dev.pin_particle(a, arrays, out_ke, pin, dim, box)


def damp_kernel(a0, a1, vel, factor):
    a = a0 + cuda.grid(1)
    if a < a1:
        vel[0, a] *= factor
        vel[1, a] *= factor
        vel[2, a] *= factor


def fill_kernel(a0, a1, arr, value):
    a = a0 + cuda.grid(1)
    if a < a1:
        arr[a] = value


#: the pair passes: a thread per particle, or a block per cell (numerics.gpu_strategy: CUDABackend._pairs)
PAIR_KERNELS = ("density", "gradient", "rates")

KERNELS = {name[: -len("_kernel")]: fn for name, fn in list(globals().items()) if name.endswith("_kernel")}

#: numba signatures of the kernels in float64 (the PTX compile check compiles each): their
#: arguments as numba type names, and the bundles by name (bundles.py: each a tuple of the arrays
#: it names, typed from bundles.ARRAY_TYPES), GRID, BODIES and BOX, PAR (the parameter record)
_V, _M, _I, _K = "float64[::1]", "float64[:, ::1]", "int64[::1]", "int32[::1]"
_PAIRS = "GRID, PAR, int64, float64, UniTuple(float64, 6)"  # grid, par, dim, hmax_all, lb
SIGNATURES = {
    "density": f"int64, int64, DENSITY_IN, DENSITY_OUT, {_PAIRS}",
    "state_update": "int64, int64, STATE, PAR, int64, float64, boolean",
    "kick": f"int64, int64, {_M}, {_M}, {_V}, {_V}, float64, int64, boolean",
    "predict": f"int64, int64, {_M}, {_M}, {_V}, {_V}, float64, int64, {_M}, {_V}",
    "drift": f"int64, int64, {_M}, {_M}, float64, int64, {_V}, {_V}, boolean[::1]",
    "step_limit": f"int64, int64, STEP_LIMIT, PAR, UniTuple(float64, 7), {_V}",
    "rates": "int64, int64, RATES_IN, RATES_OUT, GRID, BODIES, PAR, int64, float64, UniTuple(float64, 6), "
    "UniTuple(boolean, 3)",
    "gradient": f"int64, int64, GRADIENT_IN, GRADIENT_OUT, {_PAIRS}, UniTuple(boolean, 2)",
    "buffer": "int64, int64, BUFFER, GRID, PAR, int64, float64, float64",
    "freeze": f"int64, int64, {_K}, {_M}, {_V}, {_V}, {_V}, {_V}",
    "points_sample": "int64, int64, POINT_SAMPLE, SAMPLE_FLUID, GRID, PAR, int64, float64, float64",
    "points_surface": "int64, int64, POINT_SURFACE, SURFACE_FLUID, GRID, PAR, int64, float64, float64, boolean",
    "points_update": f"int64, int64, POINT_UPDATE, {_V}, float64, float64, int64, "
    "Tuple((int64, boolean, float64, boolean, float64, float64[::1], float64[::1], boolean[::1])), "
    "Tuple((boolean, float64, float64, float64, float64, boolean, boolean)), Tuple((boolean, int64, int64))",
    "pin": f"int64, int64, PIN, {_V}, "
    "Tuple((float64, float64, float64, float64, float64, float64, float64, int64, float64, float64, float64)), "
    "int64, BOX",
    "child_place": f"int64, int64, {_M}, {_M}, {_I}, {_M}, float64[:, :, ::1], {_M}, {_M}, {_M}, int64, BOX",
    "child_velocity": f"int64, int64, {_M}, {_I}, {_M}, float64[:, :, ::1], {_M}, {_M}",
    "child_reduce": f"int64, int64, {_I}, {_M}, float64[:, :, ::1], {_V}, {_M}, {_V}, float64, float64, float64, {_M}, "
    f"{_M}, {_V}",
    "cell_ids": f"int64, int64, {_M}, {_V}, {_V}, {_I}, {_I}",
    "cell_count": f"int64, int64, {_I}, {_I}",
    "scan_chunks": f"int64, int64, int64, {_I}, {_I}",
    "scan_offsets": f"int64, {_I}",
    "scan_apply": f"int64, int64, int64, {_I}, {_I}",
    "cell_fill": f"int64, int64, {_I}, {_I}, {_I}, {_I}",
    "cell_order": f"int64, int64, {_I}, {_I}",
    "cell_hmax": f"int64, int64, {_I}, {_V}, {_V}",
    "gather1": f"int64, int64, {_V}, {_V}, {_I}",
    "gather2": f"int64, int64, {_M}, {_M}, {_I}",
    "probe": f"int64, int64, {_M}, {_V}, {_V}, {_M}, {_M}, {_V}, {_V}, {_V}",
    "books": f"int64, int64, {_K}, {_V}, {_M}, {_V}, {_V}, {_V}, {_V}, UniTuple(float64, 3), {_M}",
    "top_flags": f"int64, int64, {_M}, {_M}, {_K}, int64, float64, float64, boolean, {_K}",
    "top_select": f"int64, int64, {_M}, {_K}, int64, float64, float64, int64, {_I}",
    "compact": f"int64, int64, {_I}, {_I}",
    "flip_kind": f"int64, int64, {_I}, {_K}",
    "place": f"int64, int64, {_M}, {_I}, {_M}, {_I}",
    "damp": f"int64, int64, {_M}, float64",
    "fill": f"int64, int64, {_I}, int64",
}

# the tiles take the rates pass's arguments, cells for particles (_tiles; the density and gradient
# passes with no bodies, the density with no flags)
SIGNATURES["density_tiles"] = (
    f"int64, int64, DENSITY_IN, DENSITY_OUT, GRID, Tuple(()), {_PAIRS.partition(', ')[2]}, Tuple(())"
)
SIGNATURES["gradient_tiles"] = (
    f"int64, int64, GRADIENT_IN, GRADIENT_OUT, GRID, Tuple(()), {_PAIRS.partition(', ')[2]}, UniTuple(boolean, 2)"
)
SIGNATURES["rates_tiles"] = SIGNATURES["rates"]


def signature(name: str):
    """The numba signature of kernel ``name`` (float64), from SIGNATURES' names: numba's types,
    the bundles (bundles.py), GRID, BODIES, BOX and PAR."""
    from numba import typeof, types

    from . import bundles

    ns = dict(vars(types))
    for k, v in vars(bundles).items():
        if isinstance(v, tuple) and k.isupper() and all(isinstance(x, str) for x in v):
            ns[k] = bundles.bundle_type(v, bundles.POINT_ARRAY_TYPES if k.startswith("POINT_") else None)
    ns.update(GRID=bundles.GRID_TYPE, BODIES=bundles.BODIES_TYPE, BOX=bundles.BOX_TYPE, PAR=typeof(P.make_params()))
    return types.void(*eval(f"({SIGNATURES[name]},)", ns))  # noqa: S307 (our own table)


def check_scratch(ncell, csize, periodic, reach: float) -> None:
    """The per-axis cell lists of every particle fit the kernels' scratch (AXIS_CELLS), or a
    one-line SimulationError (a case whose vapour reach spans more cells than that)."""
    from ..errors import SimulationError

    for d in range(3):
        need = min(int(ncell[d]), 2 * (int(reach / csize[d]) + 1) + 1)
        if need > AXIS_CELLS:
            raise SimulationError(
                f"cuda backend: a reach of {reach:.3g} spans {need} cells along axis {'xyz'[d]}, "
                f"more than the kernels' scratch holds ({AXIS_CELLS})"
            )


def kernel(name: str):
    """Kernel ``name`` wrapped by cuda.jit (once; compiled for each set of argument types)."""
    if name not in _kernels:
        _kernels[name] = cuda.jit(KERNELS[name])
    return _kernels[name]


def _go(name: str, a0: int, a1: int, *args) -> None:
    """Kernel ``name`` over items [a0, a1), one thread each."""
    if a1 > a0:
        kernel(name)[max(1, (a1 - a0 + THREADS - 1) // THREADS), THREADS](a0, a1, *args)


# reductions to one host scalar (numba's tree reduction; ``init`` takes part in it)
_sum = cuda.reduce(lambda a, b: a + b)
_min = cuda.reduce(lambda a, b: a if a < b else b)
_max = cuda.reduce(lambda a, b: a if a > b else b)

#: the point particles' arrays the device holds
POINT_ARRAYS = (
    "pos",
    "vel",
    "state",
    "event_time",
    "u",
    "rho_f",
    "mu_f",
    "T_f",
    "diameter",
    "density",
    "pid",
    "liquid",
    "rho_s",
    "grad_rho",
    "rho_w",
    "h",
)


# --------------------------------------------------------------------------------------
# backend object
# --------------------------------------------------------------------------------------
class CUDABackend(Backend):
    """The GPU path: the particle state resident on the device (module doc)."""

    name = "cuda"

    def __init__(
        self, domain, par: np.ndarray, dim: int, eps_k: float, precision: str = "float64", strategy: str = "gather"
    ):
        from ..errors import ConfigError

        if strategy not in ("gather", "tiles"):
            raise ConfigError(f"numerics.gpu_strategy: '{strategy}' is not one of gather, tiles")
        super().__init__(domain, par, dim, eps_k, precision)
        self.strategy = strategy
        self.threads = 1  # host threads (the run summary's)
        self.fdtype = np.float32 if precision == "float32" else np.float64
        self.d: dict = {}  # name -> device array, every per-particle array of the State
        self._spare: dict = {}  # the gather's second copy of the carried arrays
        self.cap = 0
        self.pd: dict = {}  # the point particles' arrays
        self._dlo = cuda.to_device(self.lo)
        self._dlength = cuda.to_device(self.length)
        self._dperiodic = cuda.to_device(self.periodic)
        self._grid = None
        self._cells_cap = -1
        self._sums = cuda.device_array(SCAN_CHUNKS, np.int64)  # the prefix sums' chunk offsets
        self._no_bodies = None  # the rates kernels' body arrays when there are no bodies
        self.host_copies = 0  # whole-state copies to the host (output, a failed check, the rare growth of the arrays)

    def _tick(self, stage, t0):
        # launches return at once: wait for the stage's kernels, so its time is its own (not the
        # next stage's that reads a result); the step's total is the same either way
        cuda.synchronize()
        super()._tick(stage, t0)

    # ---- device arrays ------------------------------------------------------------------
    def _cast(self, arr):
        if arr.dtype == np.float64:
            return np.ascontiguousarray(arr, self.fdtype)
        return np.ascontiguousarray(arr)

    def upload(self, state) -> None:
        names = PERSISTENT + WORK + ("pairs",)
        if state.capacity != self.cap:
            self.cap = state.capacity
            self.d = {k: cuda.to_device(self._cast(getattr(state, k))) for k in names}
            self._spare = {k: cuda.device_array_like(self.d[k]) for k in PERSISTENT}
            f = self.fdtype
            self.vel_pred = cuda.device_array((3, self.cap), f)
            self.e_pred = cuda.device_array(self.cap, f)
            self._dt_out = cuda.device_array(self.cap, f)
            self._scratch = cuda.device_array(self.cap, np.float64)
            self._books = cuda.device_array((5, self.cap), np.float64)
            self._flags = cuda.device_array(self.cap, np.int32)
            self._select = cuda.device_array(self.cap + 1, np.int64)
            self._cell_id = cuda.device_array(self.cap, np.int64)
            self._order = cuda.device_array(self.cap, np.int64)
        else:
            for k in names:
                self.d[k].copy_to_device(self._cast(getattr(state, k)))

    def download(self, state, names=None) -> None:
        if state.capacity < self.cap:
            state.reserve(self.cap)
        for k in names or (PERSISTENT + WORK + ("pairs",)):
            getattr(state, k)[...] = self.d[k].copy_to_host()
        if names is None:
            self.host_copies += 1

    def points_upload(self, pts) -> None:
        self.pd = {k: cuda.to_device(self._cast(getattr(pts, k))) for k in POINT_ARRAYS}

    def points_download(self, pts) -> None:
        for k in POINT_ARRAYS:
            getattr(pts, k)[...] = self.pd[k].copy_to_host()

    def _pairs(self, name: str, n: int, *args) -> None:
        """Pair pass ``name`` over the n particles: a thread per particle (gather) or a block per
        cell (tiles)."""
        if n == 0:
            return
        if self.strategy == "tiles":
            nc = self._grid[4].shape[0] - 1
            if name == "density":  # the tiles take the rates pass's arguments (_tiles)
                args = (*args[:3], (), *args[3:], ())
            elif name == "gradient":
                args = (*args[:3], (), *args[3:])
            kernel(f"{name}_tiles")[max(1, nc), TILE](0, nc, *args)
        else:
            _go(name, 0, n, *args)

    def _count(self, stage, pairs, n):
        if n:
            self._add_pairs(stage, int(_sum(pairs[:n], init=0)))

    # ---- the primitives the shared stages (base.Backend) run on ---------------------------
    def _arrays(self, state):
        return self.d

    def _point_arrays(self, pts):
        return self.pd

    def _predicted(self, state):
        return self.vel_pred, self.e_pred

    def _box(self):
        return self._dlo, self._dlength, self._dperiodic

    def _launch(self, kernel: str, n: int, *args) -> None:
        if kernel in PAIR_KERNELS:
            self._pairs(kernel, n, *args)
        else:
            _go(kernel, 0, n, *args)

    def _scan(self, arr, total: int) -> None:
        """arr[:total] -> its inclusive prefix sums, on the device (chunk sums, their offsets, the
        chunks' sums from their offsets)."""
        k = min(SCAN_CHUNKS, total)
        chunk = (total + k - 1) // k
        blocks = (k + THREADS - 1) // THREADS
        kernel("scan_chunks")[blocks, THREADS](k, total, chunk, arr, self._sums)
        kernel("scan_offsets")[1, 1](k, self._sums)
        kernel("scan_apply")[blocks, THREADS](k, total, chunk, arr, self._sums)

    def _gather(self, src, dst, a0, a1) -> None:
        """dst[..., i] = src[..., order[i]] for i in [a0, a1) (self._order)."""
        _go("gather1" if src.ndim == 1 else "gather2", a0, a1, src, dst, self._order)

    def _reorder(self, names, k: int) -> None:
        """Each array of ``names`` becomes its first k particles in the order of self._order: gathered
        into its spare, which becomes the array (the work arrays' spares are made at their first use,
        the open top's first deletion)."""
        d, spare = self.d, self._spare
        for name in names:
            src = d[name]
            if name not in spare:
                spare[name] = cuda.device_array_like(src)
            self._gather(src, spare[name], 0, k)
            d[name], spare[name] = spare[name], src

    # ---- stages ----------------------------------------------------------------------
    def sort(self, state) -> None:
        """Rebuild the cell list on the device and reorder the particle arrays by cell."""
        t0 = time.perf_counter()
        n = state.n
        d = self.d
        h_min = float(_min(d["h"][:n], init=np.inf))
        h_max = float(_max(d["h"][:n], init=0.0)) if self.cell_policy != "smallest" else 0.0
        csize, ncell = self.grid_shape(n, h_min, h_max)
        ncells = int(ncell.prod())
        if ncells + 1 > self._cells_cap:
            self._cells_cap = 2 * (ncells + 1)
            self._cell_start = cuda.device_array(self._cells_cap, np.int64)
            self._fill = cuda.device_array(self._cells_cap, np.int64)
            self._hmax = cuda.device_array(self._cells_cap, np.float64)
        dcs, dnc = cuda.to_device(csize), cuda.to_device(ncell)
        cell_id, order, start, fill = self._cell_id, self._order, self._cell_start, self._fill
        _go("cell_ids", 0, n, d["pos"], self._dlo, dcs, dnc, cell_id)
        _go("fill", 0, ncells + 1, start, 0)
        _go("cell_count", 0, n, cell_id, start)
        self._scan(start, ncells + 1)
        _go("fill", 0, ncells, fill, 0)
        _go("cell_fill", 0, n, cell_id, start, fill, order)
        _go("cell_order", 0, ncells, start, order)
        self._reorder(PERSISTENT, n)
        self._grid = (csize, ncell, dcs, dnc, start[: ncells + 1], self._hmax[:ncells])
        self._tick("neighbours", t0)

    def _grid_tuple(self):
        csize, ncell, dcs, dnc, start, hmax = self._grid
        return (self._dlo, self._dlength, self._dperiodic, dcs, dnc, start, hmax)

    def _refresh_hmax(self, state):
        csize, ncell, dcs, dnc, start, hmax = self._grid
        nc = hmax.shape[0]
        _go("cell_hmax", 0, nc, start, self.d["h"], hmax)
        hmax_all = float(_max(hmax, init=0.0)) if nc else 0.0
        # the tiles query a cell's centre, widened by half the largest cell side (tile_stencil)
        widen = 0.5 * float(max(csize)) if self.strategy == "tiles" else 0.0
        check_scratch(ncell, csize, self.periodic, self.reach(hmax_all) + widen)
        return hmax_all

    def _bodies_arrays(self):
        b = self.bodies
        if b is None:  # placeholders, uploaded once
            if self._no_bodies is None:
                self._no_bodies = (cuda.to_device(np.zeros((3, 1))), cuda.to_device(np.zeros(1)))
            return self._no_bodies
        return cuda.to_device(np.ascontiguousarray(b.X)), cuda.to_device(np.ascontiguousarray(b.radius))

    def points_update(self, pts, dt: float, t0: float, domain, step: int = 0) -> None:
        """Advance the point particles over dt; their states come back to the host (a byte each),
        and every point array when one of them changed (the run records the event)."""
        tt = time.perf_counter()
        q = self.pd
        g = cuda.to_device(P.gravity(self.par))
        args = (g, dt, t0, self.dim, self._point_geometry(domain), point_capture(pts), point_noise(pts, step))
        _go("points_update", 0, pts.n, B.take(q, B.POINT_UPDATE), *args)
        new = q["state"].copy_to_host()
        if not np.array_equal(new, pts.state):
            self.points_download(pts)
        self._tick("particles", tt)

    def kick(self, state, dt: float) -> None:
        t0 = time.perf_counter()
        d = self.d
        _go("kick", 0, state.n, d["vel"], d["acc"], d["e"], d["dedt"], dt, self.dim, self.conduction)
        self._tick("integrate", t0)

    def predict(self, state, dt: float) -> None:
        d = self.d
        _go("predict", 0, state.n, d["vel"], d["acc"], d["e"], d["dedt"], dt, self.dim, self.vel_pred, self.e_pred)

    def drift(self, state, dt: float) -> None:
        t0 = time.perf_counter()
        d = self.d
        _go("drift", 0, state.n, d["pos"], d["vel"], dt, self.dim, self._dlo, self._dlength, self._dperiodic)
        self._tick("integrate", t0)

    def step_limits(self, state, numerics) -> float:
        n = state.n
        if n == 0:
            return float("inf")
        d = self.d
        _go("step_limit", 0, n, B.take(d, B.STEP_LIMIT), self.par, self._step_safety(numerics), self._dt_out)
        self._limit_n = n
        return float(_min(self._dt_out[:n], init=np.inf))

    @property
    def limit_index(self):
        """The particle that set the last step limit (read from the device when asked: a failed step)."""
        n = getattr(self, "_limit_n", 0)
        return int(np.argmin(self._dt_out.copy_to_host()[:n])) if n else None

    @limit_index.setter
    def limit_index(self, value):  # the base class's initial None
        pass

    # ---- rigid bodies' children -------------------------------------------------------
    def _body_motion(self, bodies, V=None, omega=None):
        return (
            cuda.to_device(np.ascontiguousarray(bodies.Q)),
            cuda.to_device(np.ascontiguousarray(bodies.V if V is None else V)),
            cuda.to_device(np.ascontiguousarray(bodies.omega if omega is None else omega)),
        )

    def bodies_place(self, state, bodies) -> None:
        d = self.d
        Q, V, W = self._body_motion(bodies)
        _go(
            "child_place",
            0,
            state.n,
            d["pos"],
            d["vel"],
            d["body"],
            d["ref"],
            Q,
            cuda.to_device(np.ascontiguousarray(bodies.X)),
            V,
            W,
            self.dim,
            self._box(),
        )

    def bodies_velocity(self, state, bodies, target=None, V=None, omega=None) -> None:
        d = self.d
        Q, V, W = self._body_motion(bodies, V, omega)
        _go("child_velocity", 0, state.n, d["vel"] if target is None else self.vel_pred, d["body"], d["ref"], Q, V, W)

    def bodies_reduce(self, state, bodies, g) -> None:
        d = self.d
        force = cuda.to_device(np.zeros((3, bodies.n)))
        torque = cuda.to_device(np.zeros((3, bodies.n)))
        fsum = cuda.to_device(np.zeros(bodies.n))
        _go(
            "child_reduce",
            0,
            state.n,
            d["body"],
            d["ref"],
            cuda.to_device(np.ascontiguousarray(bodies.Q)),
            d["m"],
            d["acc"],
            d["friction"],
            float(g[0]),
            float(g[1]),
            float(g[2]),
            force,
            torque,
            fsum,
        )
        bodies.force[...] = force.copy_to_host()
        bodies.torque[...] = torque.copy_to_host()
        bodies.friction[...] = fsum.copy_to_host()

    # ---- the run's reductions -----------------------------------------------------------
    def book_sums(self, state, g) -> tuple:
        n = state.n
        d = self.d
        _go("books", 0, n, *B.take(d, B.BOOKS), (float(g[0]), float(g[1]), float(g[2])), self._books)
        return tuple(float(_sum(self._books[k][:n], init=0.0)) if n else 0.0 for k in range(5))

    def probe(self, state) -> tuple[float, float]:
        n = state.n
        if n == 0:
            return 0.0, np.inf
        d = self.d
        _go("probe", 0, n, d["acc"], d["dudt"], d["rho"], d["pos"], d["vel"], d["e"], d["T"], self._scratch)
        return float(_sum(self._scratch[:n], init=0.0)), float(_min(d["T"][:n], init=np.inf))

    def extent(self, state) -> tuple[np.ndarray, np.ndarray]:
        n = state.n
        pos = self.d["pos"]
        lo = np.array([float(_min(pos[k][:n], init=np.inf)) for k in range(3)])
        hi = np.array([float(_max(pos[k][:n], init=-np.inf)) for k in range(3)])
        return lo, hi

    def pin(self, state, pin: tuple) -> float:
        t0 = time.perf_counter()
        n = state.n
        if n == 0:
            return 0.0
        d = self.d
        _go("pin", 0, n, B.take(d, B.PIN), self._scratch, pin, self.dim, self._box())
        ke = float(_sum(self._scratch[:n], init=0.0))
        self._tick("boundaries", t0)
        return ke

    def damp(self, state, factor: float) -> None:
        _go("damp", 0, state.n, self.d["vel"], factor)

    def top_pending(self, state, domain, inflow: bool) -> int:
        n = state.n
        d = self.d
        top, edge = float(domain.top_pos), float(domain.top_pos + domain.buffer)
        _go("top_flags", 0, n, d["pos"], d["vel"], d["kind"], self.dim - 1, top, edge, bool(inflow), self._flags)
        return int(_max(self._flags[:n], init=0)) if n > 0 else 0

    # ---- the open top's exchange on the device (boundaries.open_top_exchange) -------------
    def _top_select(self, state, which, top, edge) -> int:
        """self._order[:k] = the live particles in selection ``which`` (passes.top_select), in
        particle order; returns k."""
        n = state.n
        flags = self._select
        _go("fill", 0, 1, flags, 0)
        _go("top_select", 0, n, self.d["pos"], self.d["kind"], self.dim - 1, float(top), float(edge), int(which), flags)
        self._scan(flags, n + 1)
        k = int(flags[n])
        if k:
            _go("compact", 0, n, flags, self._order)
        return k

    def top_rows(self, state, which, top, edge, names):
        k = self._top_select(state, which, top, edge)
        idx = self._order[:k].copy_to_host() if k else np.zeros(0, np.int64)
        rows = {}
        for name in names:
            src = self.d[name]
            dst = cuda.device_array(src.shape[:-1] + (max(k, 1),), src.dtype)
            self._gather(src, dst, 0, k)
            rows[name] = dst.copy_to_host()[..., :k]
        return idx, rows

    def top_flip(self, state, idx) -> None:
        if len(idx):
            _go("flip_kind", 0, len(idx), cuda.to_device(np.ascontiguousarray(idx, np.int64)), self.d["kind"])

    def top_delete(self, state, top, edge) -> int:
        """Compaction: the kept particles' rows gathered into the spare arrays, which become the state's."""
        n = state.n
        k = self._top_select(state, TOP_KEPT, top, edge)
        if k == n:
            return 0
        self._reorder(PERSISTENT + WORK, k)
        state.n = k
        return n - k

    def top_append(self, state, donors, at, pids) -> None:
        """Each donor's rows copied in place to the slots after the live particles (a donor is a
        live particle, below every slot written), then the new positions and ids.  Past the
        arrays' capacity the state grows on the host (State.reserve's rule) and comes back: the
        only whole-state round trip of the open top, once per growth."""
        n, k = state.n, len(donors)
        if k == 0:
            return
        if n + k > self.cap:
            self.download(state)
            for j in range(k):
                state.append(int(donors[j]), at[:, j], int(pids[j]))
            self.upload(state)
            return
        self._order[n : n + k].copy_to_device(np.ascontiguousarray(donors, np.int64))
        for name in PERSISTENT + WORK:
            self._gather(self.d[name], self.d[name], n, n + k)
        _go(
            "place",
            n,
            n + k,
            cuda.to_device(self._cast(at)),
            cuda.to_device(np.ascontiguousarray(pids, np.int64)),
            self.d["pos"],
            self.d["pid"],
        )
        state.n = n + k
