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

import time

import numba
import numpy as np
from numba import njit, prange

from ..physics import params as P
from ..physics.compile import compile_physics
from ..physics.params import TOP_KEPT
from . import bundles as B
from . import jitcache, passes
from .base import Backend, point_capture, point_noise

# the physics and the pass bodies (backends/passes/), compiled for the CPU, in one namespace.
# Without the NRT (numba's reference counting): the bodies never allocate (their rule), and with
# it every array handed to an inlined pair function, or taken from a tuple, cost an atomic
# incref/decref per pair on counters both threads share (the rates pass ran 2.7x slower than
# with the pair written inline; without the NRT it is faster than that was: the commit's numbers)
phys = compile_physics(
    njit(cache=False, _nrt=False),
    "cpu",
    extra=passes.MODULES,
    inline_jit=njit(cache=False, inline="always", _nrt=False),
)


# --------------------------------------------------------------------------------------
# cells
# --------------------------------------------------------------------------------------
@njit(parallel=True, cache=False)
def _cell_ids(n, pos, lo, csize, ncell, cell_id):
    for i in prange(n):
        cell_id[i] = phys.cell_of(pos[0, i], pos[1, i], pos[2, i], lo, csize, ncell)


@njit(cache=False)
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


@njit(parallel=True, cache=False)
def _cell_hmax(ncells, cell_start, h, hmax):
    for c in prange(ncells):
        hmax[c] = phys.cell_hmax(c, cell_start, h)


@njit(inline="always")
def _scratch(grid):
    """Scratch of one neighbour search: the per-axis cell lists and gaps of passes.axis_list (an
    axis's list holds at most its cells)."""
    k = max(grid[4][0], max(grid[4][1], grid[4][2])) + 3
    return np.empty((3, k), np.int64), np.empty((3, k), np.float64)


@njit(inline="always")
def _chunk(ch, n, nchunk, grid):
    """Chunk ch of nchunk over n items: its scratch (_scratch) and its items [a0, a1)."""
    axt, axg = _scratch(grid)
    per = n // nchunk + 1
    a0 = ch * per
    return axt, axg, a0, min(n, a0 + per)


def _chunks(n: int) -> int:
    # Many more chunks than threads: the cost per particle varies (vapour vs liquid).  numba
    # splits the chunk loop statically; dynamic scheduling (set_parallel_chunksize(1)) was
    # measured 30 % slower on 2 threads (it applies to every prange loop, per-particle ones too).
    return max(1, min(n, 64 * numba.get_num_threads()))


# --------------------------------------------------------------------------------------
# passes: each a chunk loop (the pair passes, which need scratch) or an item loop over its
# pass body; every argument a bundle or a scalar as base.Backend hands them on
# --------------------------------------------------------------------------------------
@njit(parallel=True, cache=False)
def _density_pass(n, nchunk, fields, out, grid, par, dim, hmax_all, lb):
    """passes.density_particle for every particle."""
    for ch in prange(nchunk):
        axt, axg, a0, a1 = _chunk(ch, n, nchunk, grid)
        for a in range(a0, a1):
            phys.density_particle(a, fields, out, grid, par, dim, hmax_all, lb, axt, axg)


@njit(parallel=True, cache=False)
def _state_update(n, arrays, par, dim, eps_k, update_h):
    """T, u and h of every particle (passes.state_update_particle)."""
    for a in prange(n):
        phys.state_update_particle(a, arrays, par, dim, eps_k, update_h)


@njit(parallel=True, cache=False)
def _gradient_pass(n, nchunk, fields, out, grid, par, dim, hmax_all, lb, flags):
    """passes.gradient_particle for every particle."""
    for ch in prange(nchunk):
        axt, axg, a0, a1 = _chunk(ch, n, nchunk, grid)
        for a in range(a0, a1):
            phys.gradient_particle(a, fields, out, grid, par, dim, hmax_all, lb, flags, axt, axg)


@njit(parallel=True, cache=False)
def _rates_pass(n, nchunk, fields, out, grid, bodies, par, dim, hmax_all, lb, flags):
    """passes.rates_particle for every particle."""
    for ch in prange(nchunk):
        axt, axg, a0, a1 = _chunk(ch, n, nchunk, grid)
        for a in range(a0, a1):
            phys.rates_particle(a, fields, out, grid, bodies, par, dim, hmax_all, lb, flags, axt, axg)


@njit(parallel=True, cache=False)
def _virial_pass(n, fields, out, grid, bodies, par, dim, hmax_all, lb, flags):
    """passes.virial_particle for every particle (a validation's measurement, not a step's pass:
    each particle its own scratch)."""
    for i in prange(n):
        axt, axg = _scratch(grid)
        # a signed index: the parallel loop's own is unsigned, and a fluid-child pair picks one of
        # a and a neighbour's (signed) index, which numba would unify to a float
        phys.virial_particle(np.int64(i), fields, out, grid, bodies, par, dim, hmax_all, lb, flags, axt, axg)


@njit(parallel=True, cache=False)
def _buffer_state(n, nchunk, fields, grid, par, dim, hmax_all, eps_k):
    """The open top's buffer: passes.buffer_particle for every particle."""
    for ch in prange(nchunk):
        axt, axg, a0, a1 = _chunk(ch, n, nchunk, grid)
        for a in range(a0, a1):
            phys.buffer_particle(a, fields, grid, par, dim, hmax_all, eps_k, axt, axg)


# the point particles' passes: a few thousand items, each with its own scratch
@njit(parallel=True, cache=False)
def _points_sample(npts, pts, fluid, grid, par, dim, hmax_all, eps_k):
    """Fluid velocity, density and viscosity at each point particle (passes.points_sample_particle)."""
    for p in prange(npts):
        axt, axg = _scratch(grid)
        phys.points_sample_particle(p, pts, fluid, grid, par, dim, hmax_all, eps_k, axt, axg)


@njit(parallel=True, cache=False)
def _points_surface(npts, pts, fluid, grid, par, dim, hs, hmax_all, wedge):
    """The fluid's summation density and its gradient at each point particle, and at its wedge
    probe (passes.points_surface_particle)."""
    for p in prange(npts):
        axt, axg = _scratch(grid)
        phys.points_surface_particle(p, pts, fluid, grid, par, dim, hs, hmax_all, wedge, axt, axg)


@njit(parallel=True, cache=False)
def _points_update(npts, pts, g, dt, t0, dim, geom, capture, noise):
    """Every point particle over dt (passes.points_update_particle)."""
    for p in prange(npts):
        phys.points_update_particle(p, pts, g, dt, t0, dim, geom, capture, noise)


@njit(parallel=True, cache=False)
def _pin(n, arrays, out_ke, pin, dim, box):
    """The pinned contact line's hold (passes.pin_particle)."""
    for a in prange(n):
        phys.pin_particle(a, arrays, out_ke, pin, dim, box)


@njit(parallel=True, cache=False)
def _freeze_buffer(n, kind, acc, dedt, q_wall, p_wall, p_top):
    for a in prange(n):
        phys.freeze_buffer_particle(a, kind, acc, dedt, q_wall, p_wall, p_top)


@njit(cache=False)
def _top_select(n, kind, pos, nax, top, edge, which, out):
    for a in range(n):
        out[a] = phys.top_select(kind[a], pos[nax, a], top, edge, which)


@njit(parallel=True, cache=False)
def _child_place(n, pos, vel, body, ref, Q, X, V, omega, dim, box):
    lo, length, periodic = box
    for c in prange(n):
        phys.child_place_particle(c, pos, vel, body, ref, Q, X, V, omega, dim, lo, length, periodic)


@njit(parallel=True, cache=False)
def _child_velocity(n, out, body, ref, Q, V, omega):
    for c in prange(n):
        phys.child_velocity_particle(c, out, body, ref, Q, V, omega)


@njit(cache=False)
def _child_reduce(n, body, ref, Q, m, acc, friction, g, force, torque, fsum):
    """Each body's force and torque, and its children's sum of m friction (the body's friction
    coefficient, the coupling's step limit), summed in particle order (serial: a scatter)."""
    force[:] = 0.0
    torque[:] = 0.0
    fsum[:] = 0.0
    for c in range(n):
        B = body[c]
        if B < 0:
            continue
        fsum[B] += m[c] * friction[c]
        f = phys.child_load(c, body, ref, Q, m, acc, g[0], g[1], g[2])
        force[0, B] += f[0]
        force[1, B] += f[1]
        force[2, B] += f[2]
        torque[0, B] += f[3]
        torque[1, B] += f[4]
        torque[2, B] += f[5]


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
def _step_limit(n, arrays, par, safety, dt_out):
    for a in prange(n):
        dt_out[a] = phys.step_limit_particle(a, arrays, par, safety)


#: the shells by the kernel names of the shared stages (base.Backend._launch): (shell, takes a
#: chunk count)
SHELLS = {
    "density": (_density_pass, True),
    "state_update": (_state_update, False),
    "gradient": (_gradient_pass, True),
    "rates": (_rates_pass, True),
    "freeze": (_freeze_buffer, False),
    "buffer": (_buffer_state, True),
    "points_sample": (_points_sample, False),
    "points_surface": (_points_surface, False),
}

# every shell above is cached on disk, in a folder named by the package's source (jitcache)
CACHE_FOLDER = jitcache.enable(globals())


# --------------------------------------------------------------------------------------
# backend object
# --------------------------------------------------------------------------------------
class CPUBackend(Backend):
    """The CPU path: its state is the host State itself (upload/download do nothing)."""

    name = "cpu"

    def __init__(
        self, domain, par: P.Params, dim: int, eps_k: float, threads: int | None = None, precision: str = "float64"
    ):
        if threads is not None:
            numba.set_num_threads(int(threads))
        super().__init__(domain, par, dim, eps_k, precision)
        self.threads = numba.get_num_threads()
        self._grid = None
        self.vel_pred = np.zeros((3, 0))
        self.e_pred = np.zeros(0)

    # ---- the primitives the shared stages (base.Backend) run on ---------------------------
    def _count(self, stage, pairs, n):
        self._add_pairs(stage, int(pairs[:n].sum()))

    def _arrays(self, state):
        return vars(state)

    def _point_arrays(self, pts):
        return vars(pts)

    def _predicted(self, state):
        return self._pred(state)

    def _box(self):
        return self.lo, self.length, self.periodic

    def _launch(self, kernel: str, n: int, *args) -> None:
        shell, chunked = SHELLS[kernel]
        if chunked:
            shell(n, _chunks(n), *args)
        else:
            shell(n, *args)

    # ---- stages ----------------------------------------------------------------------
    def sort(self, state) -> None:
        """Rebuild the cell list and reorder the particle arrays by cell."""
        t0 = time.perf_counter()
        n = state.n
        csize, ncell = self.grid_shape(
            n, float(state.h[:n].min()), float(state.h[:n].max()) if self.cell_policy != "smallest" else 0.0
        )
        ncells = int(ncell.prod())
        cell_id = np.empty(n, np.int64)
        _cell_ids(n, state.pos, self.lo, csize, ncell, cell_id)
        cell_start = np.empty(ncells + 1, np.int64)
        order = np.empty(n, np.int64)
        _counting_sort(n, cell_id, ncells, cell_start, order)
        state.permute(order)
        self._grid = (csize, ncell, cell_start, np.empty(ncells))
        self._tick("neighbours", t0)

    def _grid_tuple(self):
        csize, ncell, cell_start, hmax = self._grid
        return (self.lo, self.length, self.periodic, csize, ncell, cell_start, hmax)

    def _refresh_hmax(self, state):
        csize, ncell, cell_start, hmax = self._grid
        _cell_hmax(cell_start.shape[0] - 1, cell_start, state.h, hmax)
        return float(hmax.max()) if hmax.size else 0.0

    def _pred(self, state):
        if self.vel_pred.shape[1] < state.capacity:
            self.vel_pred = np.zeros((3, state.capacity))
            self.e_pred = np.zeros(state.capacity)
        return self.vel_pred, self.e_pred

    def _bodies_arrays(self):
        b = self.bodies
        if b is None:
            return np.zeros((3, 1)), np.zeros(1)
        return b.X, b.radius

    def virial(self, state) -> np.ndarray:
        """Each particle's share of the pair virial (passes.virial_particle), (6, n): xx, yy, zz,
        xy, xz, yz.  Reads the stresses of the last rates call (call rates first)."""
        n = state.n
        out = np.zeros((6, n))
        bX, bR = self._bodies_arrays()
        _virial_pass(
            n,
            B.take(vars(state), B.RATES_IN),
            out,
            self._grid_tuple(),
            (state.body, bX, bR, state.ref),
            self.par,
            self.dim,
            self._refresh_hmax(state),
            self.lb,
            (self.korteweg, self.chi_on),
        )
        return out

    def points_update(self, pts, dt: float, t0: float, domain, step: int = 0) -> None:
        """Advance the point particles over dt (drag, gravity, Brownian motion, deposition, escape);
        ``step`` is the run's step, a counter of the Brownian random numbers."""
        tt = time.perf_counter()
        g = P.gravity(self.par)
        geom = self._point_geometry(domain)
        _points_update(
            pts.n,
            (
                pts.pos,
                pts.vel,
                pts.state,
                pts.event_time,
                pts.u,
                pts.rho_f,
                pts.mu_f,
                pts.T_f,
                pts.diameter,
                pts.density,
                pts.pid,
                pts.liquid,
                pts.rho_s,
                pts.grad_rho,
                pts.rho_w,
            ),
            g,
            dt,
            t0,
            self.dim,
            geom,
            point_capture(pts),
            point_noise(pts, step),
        )
        self._tick("particles", tt)

    def kick(self, state, dt: float) -> None:
        t0 = time.perf_counter()
        _kick(state.n, state.vel, state.acc, state.e, state.dedt, dt, self.dim, self.conduction)
        self._tick("integrate", t0)

    def predict(self, state, dt: float) -> None:
        """The predicted v*, e* (v + dt a, e + dt de/dt) into the backend's own arrays, for
        ``rates(state, "predicted")`` and ``temperature(state, "predicted")``."""
        vel_out, e_out = self._pred(state)
        _predict(state.n, state.vel, state.acc, state.e, state.dedt, dt, self.dim, vel_out, e_out)

    def drift(self, state, dt: float) -> None:
        t0 = time.perf_counter()
        _drift(state.n, state.pos, state.vel, dt, self.dim, self.lo, self.length, self.periodic)
        self._tick("integrate", t0)

    def step_limits(self, state, numerics) -> float:
        n = state.n
        out = np.empty(n)
        _step_limit(n, B.take(self._arrays(state), B.STEP_LIMIT), self.par, self._step_safety(numerics), out)
        if n == 0:
            return float("inf")
        self.limits = out  # every particle's limit (the parity test reads it)
        i = int(np.argmin(out))
        self.limit_index = i  # the particle that sets the step (named if the step falls below its floor)
        return float(out[i])

    # ---- rigid bodies' children -------------------------------------------------------
    def bodies_place(self, state, bodies) -> None:
        """Children's positions and velocities from their bodies' (rigid) motion."""
        _child_place(
            state.n,
            state.pos,
            state.vel,
            state.body,
            state.ref,
            bodies.Q,
            bodies.X,
            bodies.V,
            bodies.omega,
            self.dim,
            self._box(),
        )

    def bodies_velocity(self, state, bodies, target=None, V=None, omega=None) -> None:
        """Children's velocities (of the state, or the predicted ones: ``target`` "predicted") from
        body velocities V, omega (the bodies' own by default)."""
        out = state.vel if target is None else self._pred(state)[0]
        _child_velocity(
            state.n,
            out,
            state.body,
            state.ref,
            bodies.Q,
            bodies.V if V is None else V,
            bodies.omega if omega is None else omega,
        )

    def bodies_reduce(self, state, bodies, g) -> None:
        """Force and torque of the fluid on each body, from its children's accelerations, and its
        friction coefficient, from their friction rates."""
        _child_reduce(
            state.n,
            state.body,
            state.ref,
            bodies.Q,
            state.m,
            state.acc,
            state.friction,
            np.ascontiguousarray(g),
            bodies.force,
            bodies.torque,
            bodies.friction,
        )

    # ---- the run's reductions -----------------------------------------------------------
    def book_sums(self, state, g) -> tuple:
        """Over the box (buffer excluded): sum q_wall, sum p_wall, sum p_top, the fluid's
        sum m g.v and the rigid children's sum p_solid (what Simulation books, per unit time)."""
        n = state.n
        box = state.kind[:n] != P.KIND_BUFFER
        fluid = state.kind[:n] == P.KIND_FLUID
        gv = float(np.sum((state.m[:n] * (g @ state.vel[:, :n]))[fluid])) if np.any(g) else 0.0
        return (
            float(state.q_wall[:n][box].sum()),
            float(state.p_wall[:n][box].sum()),
            float(state.p_top[:n][box].sum()),
            gv,
            float(state.p_solid[:n][state.kind[:n] == P.KIND_RIGID].sum()),
        )

    def probe(self, state) -> tuple[float, float]:
        """(a sum that is finite only if every rate and state value is, the smallest T)."""
        n = state.n
        s = float(
            np.sum(state.acc[:, :n])
            + np.sum(state.dudt[:n])
            + np.sum(state.rho[:n])
            + np.sum(state.pos[:, :n])
            + np.sum(state.vel[:, :n])
            + np.sum(state.e[:n])
            + np.sum(state.T[:n])
        )
        return s, float(state.T[:n].min()) if n else np.inf

    def extent(self, state) -> tuple[np.ndarray, np.ndarray]:
        """Per axis, the smallest and largest coordinate of the live particles."""
        n = state.n
        return state.pos[:, :n].min(axis=1), state.pos[:, :n].max(axis=1)

    def pin(self, state, pin: tuple) -> float:
        """Hold the pinned contact line's liquid at rest (passes.pin_particle); returns the kinetic
        energy the hold took."""
        t0 = time.perf_counter()
        n = state.n
        ke = np.empty(n)
        _pin(n, B.take(vars(state), B.PIN), ke, pin, self.dim, self._box())
        self._tick("boundaries", t0)
        return float(ke.sum())

    def damp(self, state, factor: float) -> None:
        """v *= factor (the relaxation's damping)."""
        state.vel[:, : state.n] *= factor

    # ---- the open top's exchange (boundaries.open_top_exchange) ---------------------------
    def _top_mask(self, state, which, top, edge):
        out = np.empty(state.n, np.bool_)
        _top_select(state.n, state.kind, state.pos, self.dim - 1, float(top), float(edge), which, out)
        return out

    def top_rows(self, state, which, top, edge, names):
        idx = np.flatnonzero(self._top_mask(state, which, top, edge))
        return idx, {k: getattr(state, k)[..., idx] for k in names}

    def top_flip(self, state, idx) -> None:
        kind = state.kind[idx]
        state.kind[idx] = np.where(kind == P.KIND_BUFFER, P.KIND_FLUID, P.KIND_BUFFER)

    def top_delete(self, state, top, edge) -> int:
        keep = self._top_mask(state, TOP_KEPT, top, edge)
        gone = int(state.n - np.count_nonzero(keep))
        if gone:
            state.keep(keep)
        return gone

    def top_append(self, state, donors, at, pids) -> None:
        for k in range(len(donors)):
            state.append(int(donors[k]), at[:, k], int(pids[k]))
