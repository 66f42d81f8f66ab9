"""What every backend shares: the contract a Simulation relies on (:class:`BackendContract`),
the parameters it runs with, the stage timers and pair counters, the reach check, the sizing of
the cell grid, and the stages written once (density, temperature, rates, the open top's buffer,
the point particles' sampling) over a few primitives each backend provides (:class:`Primitives`:
its arrays, its grid, a launch).  Host-side and backend-neutral; the kernels are the backends'
(cpu.py, cuda.py) over the shared pass bodies (passes/)."""

from __future__ import annotations

import time
from typing import Any, Mapping, Protocol, runtime_checkable

import numpy as np

from ..cases.lattice import friction_mode_ratio, friction_norm
from ..physics import params as P
from . import bundles as B


def long_bound(mode: int, factor: float, length: float) -> tuple[float, float, float, float, float, float]:
    """The pair bound (k1, k2, c0, l1, l2, e0) of a cohesive mode: a pass needs (a, b) when
    r < max(k1 h_a + k2 h_b + c0, l1 h_a + l2 h_b + e0), the first for the short range and the
    second for the long one (passes.pair_bound).  The short range is (1, 1, 0), r < h_a + h_b = 2 h_ab,
    but in the variational mode, whose pairs are a's own sums (r < 2 factor h_a) and b's
    (r < 2 factor h_b): max(2 factor h_a, 2 factor h_b), with factor >= 1 covering either short range."""
    if mode == P.LR_VARIATIONAL:
        return (2.0 * factor, 0.0, 0.0, 0.0, 2.0 * factor, 0.0)
    if mode == P.LR_ADAPTIVE:
        return (1.0, 1.0, 0.0, factor, factor, 0.0)
    # fixed: 2H; hybrid: max(2H, h_a + h_b), whose second part is the short-range bound
    return (1.0, 1.0, 0.0, 0.0, 0.0, 2.0 * length)


#: Backend.top_pending's answers
TOP_NONE, TOP_REFILL, TOP_EXCHANGE = 0, 1, 2


@runtime_checkable
class BackendContract(Protocol):
    """What a Simulation (and boundaries.open_top_exchange) calls on a backend, and reads of it.
    ``state`` is the host :class:`coffeering.state.State`; a backend may hold the arrays elsewhere
    (the device) and brings the host's up to date in ``download``."""

    name: str
    par: P.Params
    conduction: bool
    stage_seconds: dict
    pair_counts: dict

    def sort(self, state) -> None: ...
    def density(self, state, update_h: bool = True, iterations: int = 1) -> None: ...
    def temperature(self, state, e=None) -> None: ...
    def buffer(self, state) -> None: ...
    def rates(self, state, vel=None) -> None: ...
    def predict(self, state, dt: float) -> None: ...
    def kick(self, state, dt: float) -> None: ...
    def drift(self, state, dt: float) -> None: ...
    def step_limits(self, state, numerics) -> float: ...
    def points_sample(self, state, pts) -> None: ...
    def points_update(self, pts, dt: float, t0: float, domain, step: int = 0) -> None: ...
    def bodies_place(self, state, bodies) -> None: ...
    def bodies_velocity(self, state, bodies, target=None, V=None, omega=None) -> None: ...
    def bodies_reduce(self, state, bodies, g) -> None: ...
    def book_sums(self, state, g) -> tuple: ...
    def probe(self, state) -> tuple[float, float]: ...
    def extent(self, state) -> tuple[np.ndarray, np.ndarray]: ...
    def pin(self, state, pin: tuple) -> float: ...
    def damp(self, state, factor: float) -> None: ...
    def check_reach(self, state, h_max: float | None = None) -> None: ...
    def upload(self, state) -> None: ...
    def download(self, state, names=None) -> None: ...
    def points_upload(self, pts) -> None: ...
    def points_download(self, pts) -> None: ...
    def top_pending(self, state, domain, inflow: bool) -> int: ...
    def top_rows(self, state, which: int, top: float, edge: float, names) -> tuple: ...
    def top_flip(self, state, idx) -> None: ...
    def top_delete(self, state, top: float, edge: float) -> int: ...
    def top_append(self, state, donors, at, pids) -> None: ...


@runtime_checkable
class Primitives(Protocol):
    """What a backend provides for the stages :class:`Backend` writes once: everything that
    differs between the CPU and the GPU lives behind these."""

    def _arrays(self, state) -> Mapping[str, Any]: ...
    def _point_arrays(self, pts) -> Mapping[str, Any]: ...
    def _predicted(self, state) -> tuple: ...
    def _grid_tuple(self) -> tuple: ...
    def _refresh_hmax(self, state) -> float: ...
    def _bodies_arrays(self) -> tuple: ...
    def _count(self, stage: str, pairs, n: int) -> None: ...
    def _launch(self, kernel: str, n: int, *args) -> None: ...
    def _box(self) -> tuple: ...


class Backend:
    """The shared part of every backend (:class:`BackendContract` is what it offers): the stages
    that read the same on the CPU and the GPU are written here once, over :class:`Primitives`;
    a backend adds the primitives and the stages whose data movement differs (the sort, the
    integration, the reductions, the open top's exchange).  ``download`` / ``upload`` move the
    particle state between the backend and the host State (no-ops where the backend's state is
    the host's)."""

    name = "base"

    def __init__(self, domain, par: P.Params, dim: int, eps_k: float, precision: str = "float64"):
        self.dim = dim
        self.eps_k = float(eps_k)
        self.precision = precision
        #: the parameter record every loop shell reads (physics.params.Params; replaced whole)
        self.par = par
        self.lo = np.ascontiguousarray(domain.lo, dtype=np.float64)
        self.length = np.ascontiguousarray(domain.length, dtype=np.float64)
        self.periodic = np.ascontiguousarray(domain.periodic, dtype=np.bool_)
        self.korteweg = bool(par.korteweg != 0.0)
        self.conduction = not par.isothermal
        self.grad_h = bool(par.grad_h and par.lr_mode == P.LR_ADAPTIVE)
        #: the variational cohesion (physics.pairs.cohesion_variational_pair): gather sums, and its
        #: phi_a in the chi array
        self.variational = par.lr_mode == P.LR_VARIATIONAL
        #: whether the rates read the per-particle chi (grad-h's term or the variational phi)
        self.chi_on = self.grad_h or self.variational
        self.open_top = bool(par.top_on)
        #: the rigid bodies (set by the sim; None without): their centres and radii place the
        #: fluid-child pairs' no-slip extrapolation
        self.bodies = None
        #: long_bound of the cohesive range, as the kernels take it (six floats)
        self.lb = tuple(float(x) for x in long_bound(par.lr_mode, par.lr_factor, par.lr_length))
        #: the variational density pass's bound: a's own sums, r < 2 factor h_a (long_bound's
        #: first half; the second, 2 factor h_b, is for the pair passes)
        self.lb_gather = (*self.lb[:3], 0.0, 0.0, 0.0)
        self.stage_seconds: dict[str, float] = {}
        self.pair_counts: dict[str, int] = {}
        #: cell size policy: "smallest" support (default) or "largest" (one cell size set by the
        #: largest reach, the textbook choice; kept to measure the difference, scripts/bench_neighbours.py)
        self.cell_policy = "smallest"
        #: the reach check of every density pass (unit tests of pair sums in tiny boxes turn it off)
        self.reach_check = True
        #: index of the particle that set the last step_limits (named when the step falls below its floor)
        self.limit_index = None

    # ---- bookkeeping -----------------------------------------------------------------
    def _tick(self, stage, t0):
        self.stage_seconds[stage] = self.stage_seconds.get(stage, 0.0) + time.perf_counter() - t0

    def _add_pairs(self, stage, count: int):
        self.pair_counts[stage] = self.pair_counts.get(stage, 0) + int(count)

    def reach(self, h_max: float) -> float:
        """Largest pair distance any pass can need for the given largest h."""
        k1, k2, c0, l1, l2, e0 = self.lb
        return max((k1 + k2) * h_max + c0, (l1 + l2) * h_max + e0)

    def check_reach(self, state, h_max: float | None = None) -> None:
        """Error out if a pair could interact through more than one periodic image."""
        if h_max is None:
            self.download(state, ("h",))
            h_max = float(state.h[: state.n].max())
        r = self.reach(h_max)
        for d in range(self.dim):
            if self.periodic[d] and r >= 0.5 * self.length[d]:
                from ..errors import SimulationError

                raise SimulationError(
                    f"interaction reach {r:.4g} exceeds half the periodic box ({0.5 * self.length[d]:.4g}) "
                    f"along axis {'xyz'[d]}: enlarge the box or refine the vapour"
                )

    def grid_shape(self, n: int, h_min: float, h_max: float):
        """(cell size, cells per axis) of the cell grid: cells of the smallest short-range support
        2 h_min (or the largest reach, cell_policy "largest"), grown until there are at most 2n + 64
        (O(N) memory, whatever the spread of h)."""
        csize = np.ones(3)
        ncell = np.ones(3, np.int64)
        target = 2.0 * h_min if self.cell_policy == "smallest" else self.reach(h_max)
        for _ in range(60):
            for d in range(3):
                if d < self.dim:
                    ncell[d] = max(1, int(self.length[d] / target))
                    csize[d] = self.length[d] / ncell[d]
                else:
                    ncell[d] = 1
                    csize[d] = 1.0
            if ncell.prod() <= 2 * n + 64:
                break
            target *= 1.25
        return csize, ncell

    # ---- what each backend provides: its arrays, its grid and a launch --------------------
    def _arrays(self, state):
        """The particle arrays the kernels read, by name (the State's on the CPU, the device's)."""
        raise NotImplementedError

    def _point_arrays(self, pts):
        """The point particles' arrays, by name."""
        raise NotImplementedError

    def _predicted(self, state) -> tuple:
        """(v*, e*): the backend's arrays that :meth:`predict` fills."""
        raise NotImplementedError

    def _grid_tuple(self) -> tuple:
        """The cell grid of the last sort as the kernels take it (bundles.GRID_TYPE)."""
        raise NotImplementedError

    def _refresh_hmax(self, state) -> float:
        """Each cell's largest h (after h changed); returns the largest of all."""
        raise NotImplementedError

    def _bodies_arrays(self) -> tuple:
        """(centres, radii) of the rigid bodies, or placeholders without bodies."""
        raise NotImplementedError

    def _count(self, stage: str, pairs, n: int) -> None:
        """Add the pairs the last pass counted (``pairs[:n]``) to the stage's total."""
        raise NotImplementedError

    def _launch(self, kernel: str, n: int, *args) -> None:
        """Run kernel ``kernel`` (a name of cuda.KERNELS, or the CPU shell of the same name) over
        items [0, n) with ``args``."""
        raise NotImplementedError

    def _box(self) -> tuple:
        """(lo, length, periodic) of the box, as the kernels take it (bundles.BOX_TYPE)."""
        raise NotImplementedError

    # ---- the stages, written once over those primitives ---------------------------------
    def _point_geometry(self, domain) -> tuple:
        """The geometry the point particles' update reads (passes.points_update_particle)."""
        return (
            self.dim - 1,
            bool(domain.wall),
            float(domain.wall_pos),
            bool(domain.top),
            float(domain.top_pos),
            *self._box(),
        )

    def _step_safety(self, numerics) -> tuple:
        """The step limit's safety factors (cfl, viscous, thermal, force, cooling, friction, mode);
        the thermal and cooling limits only with conduction; friction = viscous x K
        (cases.lattice.friction_norm), the limit on a friction rate's sum, and mode = C_f / xi (C_f =
        numerics.friction_safety, xi = cases.lattice.friction_mode_ratio), the limit on the sum
        over the fluid pairs (integration.step_limit_particle)."""
        therm = numerics.thermal_safety if self.conduction else 0.0
        cool = numerics.cooling_safety if self.conduction else 0.0
        return (
            float(numerics.cfl),
            float(numerics.viscous_safety),
            float(therm),
            float(numerics.force_safety),
            float(cool),
            self.friction_limit(numerics),
            float(numerics.friction_safety / friction_mode_ratio(self.dim, self.eps_k, self.par.cond_eps)),
        )

    def friction_limit(self, numerics) -> float:
        """C K of the friction limit dt <= C K / gamma (C = numerics.viscous_safety, K =
        cases.lattice.friction_norm): the particles' (integration.step_limit_particle) and the
        rigid bodies' (rigid.RigidBodies.step_limit)."""
        return float(numerics.viscous_safety * friction_norm(self.dim, self.eps_k, self.par.cond_eps))

    def density(self, state, update_h: bool = True, iterations: int = 1) -> None:
        """Summation density with the current h, then T (from e), u and h (a Newton step from rho).
        In the variational mode a last pass with the new h follows, without a Newton step: the
        force is the cohesive energy's gradient only for the h the sums were taken with.  The
        passes before it serve the Newton step alone, which needs only a's gather sums: they walk
        r < 2 h_a (their long sums, cut short, are the last pass's to replace).  The last pass is
        a's gather too, r < 2 factor h_a: it walks a's own reach, not the pair bound's (which
        takes in the largest h of all, the sparse vapour's, and so had every liquid particle walk
        the vapour's range; the pairs met are the same)."""
        t0 = time.perf_counter()
        n = state.n
        a = self._arrays(state)
        passes = max(1, iterations)
        last = self.variational and update_h
        for k in range(passes + (1 if last else 0)):
            newton = update_h and k < passes
            if self.variational:  # a's own sums: the Newton passes' short ones, then the last pass's
                lb = (2.0, 0.0, 0.0, 0.0, 0.0, 0.0) if newton else self.lb_gather
            else:
                lb = self.lb
            hmax_all = self._refresh_hmax(state)
            self._launch(
                "density",
                n,
                B.take(a, B.DENSITY_IN),
                B.take(a, B.DENSITY_OUT),
                self._grid_tuple(),
                self.par,
                self.dim,
                hmax_all,
                lb,
            )
            self._count("density", a["pairs"], n)
            if self.reach_check:
                self.check_reach(state, hmax_all)  # every pass: the largest h is at hand
            self._launch("state_update", n, B.take(a, B.STATE), self.par, self.dim, self.eps_k, newton)
        self._tick("density", t0)

    def temperature(self, state, e=None) -> None:
        """T (and u) from a thermal energy: the state's own (``e`` None), the step's predicted one
        (``e`` = "predicted", from :meth:`predict`) or a given array."""
        a = self._arrays(state)
        e = a["e"] if e is None else (self._predicted(state)[1] if isinstance(e, str) else e)
        self._launch("state_update", state.n, B.take(a, B.STATE, e=e), self.par, self.dim, self.eps_k, False)

    def rates(self, state, vel=None) -> None:
        """Gradients then rates, with velocities ``vel``: the state's (None), the step's predicted
        ones ("predicted", from :meth:`predict`) or a given array."""
        n = state.n
        a = self._arrays(state)
        vel = a["vel"] if vel is None else (self._predicted(state)[0] if isinstance(vel, str) else vel)
        hmax_all = self._refresh_hmax(state)
        grid = self._grid_tuple()
        t0 = time.perf_counter()
        # the long-range gradient only with Korteweg
        lb = self.lb if self.korteweg else (*self.lb[:3], 0.0, 0.0, 0.0)
        self._launch(
            "gradient",
            n,
            B.take(a, B.GRADIENT_IN),
            B.take(a, B.GRADIENT_OUT),
            grid,
            self.par,
            self.dim,
            hmax_all,
            lb,
            (self.korteweg, self.grad_h),
        )
        self._count("gradients", a["pairs"], n)
        self._tick("gradients", t0)
        t0 = time.perf_counter()
        bX, bR = self._bodies_arrays()
        self._launch(
            "rates",
            n,
            B.take(a, B.RATES_IN, vel=vel),
            B.take(a, B.RATES_OUT),
            grid,
            (a["body"], bX, bR, a["ref"]),
            self.par,
            self.dim,
            hmax_all,
            self.lb,
            (self.korteweg, self.conduction, self.chi_on),
        )
        self._count("rates", a["pairs"], n)
        if self.open_top:
            self._launch("freeze", n, *B.take(a, B.FREEZE))
        self._tick("rates", t0)

    def buffer(self, state) -> None:
        """The open top's buffer particles take the fluid's state at the plane (after the density
        pass, before the rates)."""
        if not self.open_top:
            return
        t0 = time.perf_counter()
        hmax_all = self._refresh_hmax(state)
        a = self._arrays(state)
        self._launch(
            "buffer", state.n, B.take(a, B.BUFFER), self._grid_tuple(), self.par, self.dim, hmax_all, self.eps_k
        )
        self._tick("boundaries", t0)

    def points_sample(self, state, pts) -> None:
        """Fluid velocity, density, temperature and viscosity at the suspended point particles
        (and, with confinement, the fluid's summation density and its gradient there)."""
        t0 = time.perf_counter()
        hmax_all = self._refresh_hmax(state)
        grid = self._grid_tuple()
        a, q = self._arrays(state), self._point_arrays(pts)
        fluid = B.take(a, B.SAMPLE_FLUID)
        self._launch(
            "points_sample", pts.n, B.take(q, B.POINT_SAMPLE), fluid, grid, self.par, self.dim, hmax_all, self.eps_k
        )
        if pts.confine:
            self._launch(
                "points_surface",
                pts.n,
                B.take(q, B.POINT_SURFACE),
                B.take(a, B.SURFACE_FLUID),
                grid,
                self.par,
                self.dim,
                float(pts.h_surface),
                hmax_all,
                bool(pts.wedge),
            )
        self._tick("particles", t0)

    # ---- the host's view of the state ---------------------------------------------------
    def upload(self, state) -> None:
        """The host State's arrays become the backend's (after a change made on the host)."""

    def download(self, state, names=None) -> None:
        """The backend's arrays (``names``, or all) copied into the host State."""

    def points_download(self, pts) -> None:
        """The point particles' arrays copied to the host Points."""

    def points_upload(self, pts) -> None:
        """The host Points' arrays become the backend's."""

    # ---- the open top's exchange (boundaries.open_top_exchange drives it) -------------------
    def top_pending(self, state, domain, inflow: bool) -> int:
        """What the open top's exchange may have to do this step: TOP_NONE, TOP_REFILL (only
        buffer particles moving inwards: the refill scan may add particles at the buffer's edge)
        or TOP_EXCHANGE (a particle crosses the plane or leaves the buffer).  The CPU just runs
        the exchange (it finds nothing to do cheaply)."""
        return TOP_EXCHANGE

    def top_rows(self, state, which: int, top: float, edge: float, names) -> tuple:
        """(indices, {name: array[..., indices]}) of the live particles in the open top's
        selection ``which`` (passes.top_select), in particle order, as host arrays."""
        raise NotImplementedError

    def top_flip(self, state, idx) -> None:
        """Particles ``idx`` cross the plane: a buffer particle becomes fluid, any other a buffer
        particle."""
        raise NotImplementedError

    def top_delete(self, state, top: float, edge: float) -> int:
        """Drop the buffer particles beyond the buffer layer (passes.TOP_KEPT), the order of the
        rest kept (State.keep), and return how many went."""
        raise NotImplementedError

    def top_append(self, state, donors, at, pids) -> None:
        """Add particle k at ``at[:, k]`` with id ``pids[k]`` and every other quantity of live
        particle ``donors[k]`` (State.append), after the live ones."""
        raise NotImplementedError


def point_capture(pts) -> tuple:
    """The point particles' capture settings as the update takes them (passes.points_update_particle)."""
    return (
        bool(pts.confine),
        float(pts.h_surface),
        float(pts.rho_mid),
        float(pts.release_height),
        float(pts.adhesion),
        bool(pts.wedge and pts.confine),
        bool(pts.reflect),
    )


def point_noise(pts, step: int) -> tuple:
    """The Brownian motion's switch and counters (physics.particles.counter_normal_pair)."""
    return bool(pts.brownian), int(pts.seed), int(step)
