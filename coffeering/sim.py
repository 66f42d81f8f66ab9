"""The simulation: a built case, one backend, and the time loop (MODEL.md §7).

Kick–drift–kick (velocity Verlet) with an adaptive step, second order:

1. half kick   v_{1/2} = v_n + dt/2 a_n,  e_{1/2} = e_n + dt/2 (de/dt)_n  (e = c_v T)
2. drift       x_{n+1} = x_n + dt v_{1/2}          (periodic wrap)
3. neighbours  cell lists rebuilt, particles reordered by cell
4. density     rho_{n+1} by summation with h_n, then h_{n+1} by one Newton step on
               h = eps_k (m/rho)^(1/d)
5. predict     v* = v_{1/2} + dt/2 a_n, e* likewise, T* = e*/c_v for the rates
6. rates       a_{n+1}, (de/dt)_{n+1} from the gradients and the pair terms at (x_{n+1}, v*, T*)
7. half kick   v_{n+1} = v_{1/2} + dt/2 a_{n+1},  e likewise; u = e - alpha rho~
8. next step   dt_{n+1} = min of the acoustic, viscous, thermal and force limits

Using the predicted v*, e* in step 6 keeps the energy error of the velocity-dependent terms
(viscosity, mechanical work) at O(dt^3) per step.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .backends import select_backend
from .cases import build_case
from .errors import SimulationError
from .physics import params as P


def build_params(case, info: dict) -> np.ndarray:
    """The parameter vector ``par`` of the loop shells (layout in physics/params.py)."""
    f = case.fluid
    par = np.zeros(P.N_PAR)
    par[P.P_ALPHA] = f.alpha
    par[P.P_BETA] = f.beta
    par[P.P_KBAR] = f.kbar
    par[P.P_CV] = case.cv()
    par[P.P_ETA_L] = f.eta_liquid
    par[P.P_ETA_V] = f.eta_vapour
    par[P.P_KAPPA_L] = f.kappa_liquid
    par[P.P_KAPPA_V] = f.kappa_vapour
    par[P.P_RHO_L_REF] = f.transport_rho_liquid or info["rho_l_binodal"]
    par[P.P_RHO_V_REF] = f.transport_rho_vapour or info["rho_v_binodal"]
    par[P.P_KORTEWEG] = f.korteweg
    par[P.P_COND_EPS] = case.numerics.conduction_eps
    lr = case.numerics.long_range
    par[P.P_LR_MODE] = {"adaptive": P.LR_ADAPTIVE, "fixed": P.LR_FIXED, "hybrid": P.LR_HYBRID}[lr.mode]
    par[P.P_LR_FACTOR] = lr.factor
    par[P.P_LR_LENGTH] = lr.length if lr.length is not None else lr.factor * case.numerics.smoothing_factor * info["dx"]
    par[P.P_GRAD_H] = 1.0 if lr.grad_h else 0.0
    par[P.P_ISOTHERMAL] = 1.0 if case.thermal.isothermal else 0.0
    par[P.P_T_HOLD] = case.thermal.temperature or case.initial.temperature
    g = case.body.value()
    par[P.P_GX + case.dim - 1] = -g
    return par


@dataclass
class StepInfo:
    step: int
    time: float
    dt: float


@dataclass
class Simulation:
    case: object
    backend_name: str | None = None
    threads: int | None = None
    state: object = field(init=False)
    t: float = field(init=False, default=0.0)
    step: int = field(init=False, default=0)
    dt: float = field(init=False, default=0.0)

    def __post_init__(self):
        case = self.case
        built = build_case(case)
        self.state = built.state
        self.domain = built.domain
        self.info = built.info
        self.par = build_params(case, self.info)
        self.backend = select_backend(self.backend_name or case.numerics.backend, self.domain, self.par, case.dim,
                                      case.numerics.smoothing_factor,
                                      threads=self.threads if self.threads is not None else case.numerics.threads)
        st = self.state
        n = st.pos.shape[1]
        self._vel_pred = np.zeros((3, n))
        self._e_pred = np.zeros(n)
        # initial density, h and internal energy: the particles start at the initial temperature
        be = self.backend
        be.sort(st)
        T0 = st.T.copy()
        be.density(st, update_h=True, iterations=case.numerics.initial_h_iterations)
        st.T[:] = T0
        st.e[: st.n] = case.cv() * st.T[: st.n]
        be.temperature(st, st.e)
        be.check_reach(st)
        be.rates(st, st.vel)
        self._check_finite()
        self.dt = self._next_dt()
        if case.initial.relax_steps > 0:
            self._relax(case.initial.relax_steps, case.initial.relax_damping)
        self.e0 = st.totals()

    def _relax(self, steps: int, damping: float) -> None:
        """Isothermal, damped steps before t = 0; then T back to its initial value, u from it,
        and the clock at zero (Initial.relax_steps)."""
        st = self.state
        be = self.backend
        par = be.par  # the vector the loop shells read
        held = (par[P.P_ISOTHERMAL], par[P.P_T_HOLD])
        par[P.P_ISOTHERMAL] = 1.0
        par[P.P_T_HOLD] = self.case.initial.temperature
        be.conduction = False
        try:
            for _ in range(steps):
                self.advance()
                st.vel[:, : st.n] *= 1.0 - damping
        finally:
            par[P.P_ISOTHERMAL], par[P.P_T_HOLD] = held
            be.conduction = not (held[0] > 0.5)
        T_start = self.case.initial.temperature
        if held[0] > 0.5 and self.case.thermal.temperature is not None:
            T_start = self.case.thermal.temperature
        st.e[: st.n] = self.case.cv() * T_start
        be.temperature(st, st.e)
        be.rates(st, st.vel)
        self.t = 0.0
        self.step = 0
        self.dt = self._next_dt()

    # ------------------------------------------------------------------------------
    def _next_dt(self) -> float:
        num = self.case.numerics
        dt = self.backend.step_limits(self.state, num)
        if num.dt_max is not None:
            dt = min(dt, num.dt_max)
        if not np.isfinite(dt) or dt < num.dt_min:
            raise SimulationError(f"step {self.step}: time step {dt:.3g} fell below numerics.dt_min "
                                  f"({num.dt_min:g}) at t = {self.t:.6g}")
        return dt

    def _check_finite(self) -> None:
        st = self.state
        n = st.n
        probe = float(np.sum(st.acc[:, :n]) + np.sum(st.dudt[:n]) + np.sum(st.rho[:n]) + np.sum(st.pos[:, :n]))
        if np.isfinite(probe):
            i = int(np.argmin(st.T[:n]))
            if st.T[i] <= 0.0:
                raise SimulationError(f"step {self.step}: temperature {st.T[i]:.3g} <= 0 at particle id "
                                      f"{int(st.pid[i])} (t = {self.t:.6g}, density {st.rho[i]:.3g})")
            return
        for name, arr in (("position", st.pos), ("density", st.rho), ("acceleration", st.acc),
                          ("energy rate", st.dudt), ("temperature", st.T)):
            a = arr[..., :n]
            bad = ~np.isfinite(a)
            if bad.any():
                idx = int(np.argwhere(bad.reshape(-1, n).any(axis=0))[0, 0])
                raise SimulationError(f"step {self.step}: non-finite {name} at particle id {int(st.pid[idx])} "
                                      f"(t = {self.t:.6g})")
        raise SimulationError(f"step {self.step}: non-finite values (t = {self.t:.6g})")

    def advance(self) -> StepInfo:
        """One kick–drift–kick step (see the module doc)."""
        st = self.state
        be = self.backend
        num = self.case.numerics
        dt = self.dt
        be.kick(st, 0.5 * dt)
        be.drift(st, dt)
        be.sort(st)
        be.density(st, update_h=True, iterations=num.h_iterations)
        be.predict(st, 0.5 * dt, self._vel_pred, self._e_pred)
        be.temperature(st, self._e_pred)
        be.rates(st, self._vel_pred)
        be.kick(st, 0.5 * dt)
        be.temperature(st, st.e)
        self._check_finite()
        self.t += dt
        self.step += 1
        self.dt = self._next_dt()
        return StepInfo(self.step, self.t, dt)

    def run(self, steps: int | None = None, t_end: float | None = None, callback=None) -> None:
        """Advance until ``steps`` steps or time ``t_end``, whichever comes first."""
        if steps is None and t_end is None:
            raise ValueError("give steps or t_end")
        s0 = self.step
        while True:
            if steps is not None and self.step - s0 >= steps:
                break
            if t_end is not None and self.t >= t_end * (1 - 1e-12):
                break
            if t_end is not None and self.t + self.dt > t_end:
                self.dt = max(t_end - self.t, 1e-300)
            info = self.advance()
            if callback is not None:
                callback(self, info)

    # ------------------------------------------------------------------------------
    def pair_interactions(self) -> int:
        return sum(self.backend.pair_counts.values())

    def wall_seconds(self) -> dict:
        return dict(self.backend.stage_seconds)


def timed_run(sim: Simulation, steps: int) -> dict:
    """Run ``steps`` steps and return the throughput figures of the benchmark."""
    be = sim.backend
    be.stage_seconds.clear()
    be.pair_counts.clear()
    t0 = time.perf_counter()
    sim.run(steps=steps)
    wall = time.perf_counter() - t0
    n = sim.state.n
    pairs = sum(be.pair_counts.values())
    return {
        "wall_seconds": wall,
        "particle_steps_per_s": n * steps / wall,
        "pair_interactions_per_s": pairs / wall,
        "pairs_per_step": pairs / max(steps, 1),
        "stage_seconds": dict(be.stage_seconds),
    }
