"""What every backend shares: the parameters it runs with, the stage timers and pair counters,
the reach check and the sizing of the cell grid.  Host-side and backend-neutral; the passes
themselves are the backends' (cpu.py, cuda.py) over the shared pass bodies (passes/)."""

from __future__ import annotations

import time

import numpy as np

from ..physics import params as P


def long_bound(mode: int, factor: float, length: float) -> tuple[float, float, float]:
    """Linear upper bound (k1, k2, c0) of 2 H_ab: a pass needs (a, b) when r < k1 h_a + k2 h_b + c0
    (the short range is (1, 1, 0): r < h_a + h_b = 2 h_ab)."""
    if mode == P.LR_ADAPTIVE:
        return (factor, factor, 0.0)
    # fixed: 2H; hybrid: max(2H, h_a + h_b), whose second part is the short-range bound
    return (0.0, 0.0, 2.0 * length)


#: Backend.top_pending's answers
TOP_NONE, TOP_REFILL, TOP_EXCHANGE = 0, 1, 2


class Backend:
    """The entry points a Simulation calls, identical on every backend: ``sort``, ``density``,
    ``buffer``, ``predict``, ``temperature``, ``rates``, ``kick``, ``drift``, ``step_limits``,
    ``points_sample``, ``points_update``, the rigid bodies' ``bodies_place``, ``bodies_velocity``
    and ``bodies_reduce``, and the run's reductions ``book_sums``, ``probe`` and ``extent``.
    ``download`` / ``upload`` move the particle state between the backend and the host State
    (no-ops where the backend's state is the host's)."""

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
        self.open_top = bool(par.top_on)
        #: the rigid bodies (set by the sim; None without): their centres and radii place the
        #: fluid-child pairs' no-slip extrapolation
        self.bodies = None
        self.lb = np.array(long_bound(par.lr_mode, par.lr_factor, par.lr_length))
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
        k = max(2.0, self.lb[0] + self.lb[1]) * h_max
        return max(k, self.lb[2])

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
