"""The simulation: a built case, one backend, and the time loop (docs/model.md §7).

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

import dataclasses
import functools
import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .backends import select_backend
from .cases import build_case
from .cases.lattice import laplacian_norm
from .errors import ConfigError, SimulationError
from .physics import params as P
from .state import PERSISTENT, WORK

if TYPE_CHECKING:
    from .config import Case
    from .state import State


def initial_footprint(case: Case, info: dict, domain) -> float:
    """Where the built drop's lowest row ends (its chord of the drop's sphere at height dx/2): where
    the wetted footprint of wall.contact_line pinning wettability starts (Simulation._wet_edge)."""
    dx = info["dx"]
    r = 0.5 * info["diameter"]
    z = domain.wall_pos + 0.5 * dx - info["centre"][case.dim - 1]
    return math.sqrt(max(r * r - z * z, 0.0))


def build_params(case: Case, info: dict, domain=None) -> P.Params:
    """The parameter record the loop shells read (physics/params.py)."""
    f = case.fluid
    num = case.numerics
    lr = num.long_range
    fields = dict(
        alpha=f.alpha,
        beta=f.beta,
        kbar=f.kbar,
        cv=case.cv(),
        eta_l=f.eta_liquid,
        eta_v=f.eta_vapour,
        kappa_l=f.kappa_liquid,
        kappa_v=f.kappa_vapour,
        rho_l_ref=f.transport_rho_liquid or info["rho_l_binodal"],
        rho_v_ref=f.transport_rho_vapour or info["rho_v_binodal"],
        korteweg=f.korteweg,
        cond_eps=num.conduction_eps,
        noslip_beta=num.noslip_beta_max,
        lap_norm=laplacian_norm(case.dim, num.smoothing_factor, num.conduction_eps) if num.laplacian_norm else 1.0,
        lr_mode=P.LR_MODES[lr.mode],
        lr_factor=lr.factor,
        lr_length=lr.length if lr.length is not None else lr.factor * num.smoothing_factor * info["dx"],
        grad_h=lr.grad_h,
        isothermal=case.thermal.isothermal,
        t_hold=case.thermal.temperature or case.initial.temperature,
        normal_axis=case.dim - 1,
        wall_w=1.0,
    )
    g = np.zeros(3)
    g[case.dim - 1] = -case.body.value()
    if case.body.acceleration is not None:
        g[:] = 0.0
        g[: case.dim] = case.body.acceleration
    fields.update(gx=g[0], gy=g[1], gz=g[2])
    if domain is not None and domain.wall:
        fields.update(
            wall_on=True,
            wall_pos=domain.wall_pos,
            wall_t=case.initial.temperature + case.wall.superheat,
            wall_w=case.wall.factor(),
        )
        pat = case.wall.pattern
        cl = case.wall.contact_line
        wetting = cl.by_wettability
        if pat is not None or wetting:
            fields["pattern"] = True
            if wetting:  # the wetted footprint (Simulation._wet_edge moves its edge out)
                fields["pat_radius"] = initial_footprint(case, info, domain)
                fields["pat_in"], fields["pat_out"] = cl.factors()
                fields["pat_width"] = 0.5 * info["dx"]
            else:
                fields["pat_radius"] = pat.radius
                fields["pat_in"], fields["pat_out"] = pat.factors()
                fields["pat_width"] = pat.width if pat.width is not None else 0.5 * info["dx"]
            centre = info.get("centre", 0.5 * (domain.lo + domain.length)[: case.dim])
            for d in range(case.dim):
                fields[f"pat_c{d}"] = centre[d]
        fields["wall_r0"] = 0.5 * info["dx"]
        vdw = case.vdw()
        fields["wall_d"] = (
            case.wall.repulsion * vdw.sound_speed_isothermal(info["rho_l"], case.initial.temperature) ** 2
        )
    if domain is not None and domain.top:
        fields.update(top_on=True, top_pos=domain.top_pos, top_buffer=domain.buffer)
        if case.top.pressure == "fixed":
            from .physics.eos import vdw_pressure

            fields["top_pressure"] = case.top.target_pressure or vdw_pressure(
                info["rho_v"], case.initial.temperature, f.alpha, f.beta, f.kbar
            )
    return P.make_params(**fields)


#: rows of the liquid (from the wall) that a held contact line keeps at rest (Simulation._contact_line)
HOLD_ROWS = 3.0
#: what the contact line's check reads of the particles (on a GPU only these come to the host)
LINE_ARRAYS = ("pos", "rho", "m", "T", "kind")


@dataclass
class Budget:
    """What has crossed the box's boundaries since t = 0 (docs/model.md §4), in the units of E.

    Closure: E(t) - E(0) = wall_heat + wall_work + top_work + body_work + solid_work + contact_work
    - energy_out + energy_in, and mass(t) + mass_out - mass_in = mass(0)."""

    mass_out: float = 0.0
    mass_in: float = 0.0
    energy_out: float = 0.0  # carried by particles that left through the open top
    energy_in: float = 0.0  # carried by particles that entered through it
    wall_heat: float = 0.0  # conduction from the wall images
    wall_work: float = 0.0  # short-range work of the wall images (viscous friction only)
    top_work: float = 0.0  # work and conduction of the open top's images (flow work of the outside)
    body_work: float = 0.0  # work of the body force (on the fluid, and on the rigid bodies' material mass)
    solid_work: float = 0.0  # work of the rigid children's pressure no energy equation carries (scheme error)
    contact_work: float = 0.0  # kinetic energy the rigid bodies' contact rules took (<= 0; coupling.after_kick)
    n_out: int = 0
    n_in: int = 0

    def as_dict(self) -> dict:
        return dict(self.__dict__)


#: the State's per-particle arrays a checkpoint holds (all of them: the work arrays of the last
#: evaluation too, which the first half kick and the books of the next step read)
CHECKPOINT_ARRAYS = PERSISTENT + WORK + ("pairs",)


def _fields(obj) -> tuple[dict, dict]:
    """The ndarray and the plain scalar fields of a dataclass instance (bodies, points)."""
    arrays, scalars = {}, {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, np.ndarray):
            arrays[f.name] = v
        elif isinstance(v, (bool, int, float, np.integer, np.floating, np.bool_)):
            scalars[f.name] = v.item() if hasattr(v, "item") else v
    return arrays, scalars


@dataclass
class StepInfo:
    step: int
    time: float
    dt: float


@dataclass
class Simulation:
    case: Case
    backend_name: str | None = None
    threads: int | None = None
    t: float = field(init=False, default=0.0)
    _relaxing: bool = field(init=False, default=False)
    bodies: object = field(init=False, default=None)
    step: int = field(init=False, default=0)
    dt: float = field(init=False, default=0.0)
    #: a checkpoint (io.checkpoint.read_checkpoint) to continue from instead of starting at t = 0
    restore_from: dict | None = None
    #: let the cuda backend run on the Numba CUDA simulator (the parity tests)
    allow_simulator: bool = False

    # The particle state and the point particles live on the backend (the device, for cuda);
    # ``state`` and ``points`` are the host's copies, brought up to date when read.  Inside the
    # step loop only the backend's reductions are read (book_sums, probe, extent, step_limits),
    # so a GPU run copies its state to the host only for output and for a failed check's
    # message (the open top's exchange reads only the rows it needs: boundaries).
    @property
    def state(self) -> State:
        if self._host_stale:
            self.backend.download(self._state)
            self._host_stale = False
        return self._state

    @property
    def points(self):
        if self._points_stale and self._points is not None:
            self.backend.points_download(self._points)
            self._points_stale = False
        return self._points

    @property
    def par(self) -> P.Params:
        """The parameter record the backend runs with (a change is a new record: ``sim.par =
        P.replace(sim.par, gx=1.0)``)."""
        return self.backend.par

    @par.setter
    def par(self, value: P.Params) -> None:
        self.backend.par = value

    def push(self) -> None:
        """Changes made on the host copies (``state``, ``points``) become the backend's."""
        self.backend.upload(self.state)
        if self._points is not None:
            self.backend.points_upload(self.points)

    @classmethod
    def from_checkpoint(cls, case, data: dict, **kwargs) -> "Simulation":
        """The simulation a checkpoint continues (``data`` from io.checkpoint.read_checkpoint, of
        the same ``case``): built as a new one (lattice, bodies, points, backend), then every saved
        array and scalar put back, so the run goes on bit for bit."""
        return cls(case, restore_from=data, **kwargs)

    def checkpoint_data(self) -> dict:
        """What a checkpoint holds, as plain data (io.checkpoint.write_checkpoint writes it): the
        case, the live part of every state array (in the order of the last sort: the pair sums
        run in memory order), the bodies' and points' arrays, the parameter record and the scalars."""
        from .config import case_to_yaml

        st = self.state
        n = st.n
        meta = {
            "t": self.t,
            "step": self.step,
            "dt": self.dt,
            "next_pid": self.next_pid,
            "n": n,
            "capacity": st.capacity,
            "budget": self.budget.as_dict(),
            "contact_line": self.contact_line,
            "e0": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.e0.items()},
            "conduction": bool(self.backend.conduction),
            "stage_seconds": dict(self.backend.stage_seconds),
            "pair_counts": dict(self.backend.pair_counts),
        }
        data = {"case_yaml": case_to_yaml(self.case), "meta": meta, "params": P.as_sections(self.backend.par)}
        data["state"] = {
            name: getattr(st, name)[..., :n] for name in CHECKPOINT_ARRAYS if getattr(st, name) is not None
        }
        for label, obj in (("bodies", self.bodies), ("points", self.points)):
            if obj is None:
                data[label] = None
                continue
            arrays, scalars = _fields(obj)
            data[label] = arrays
            meta[label] = scalars
        return data

    def _restore(self, data: dict) -> None:
        """Put a checkpoint's data into this freshly built simulation of the same case."""
        meta = data["meta"]
        st = self.state
        st.reserve(int(meta["capacity"]))
        n = int(meta["n"])
        for name, arr in data["state"].items():
            getattr(st, name)[..., :n] = arr
        st.n = n
        for label in ("bodies", "points"):
            obj = getattr(self, label)
            saved = data[label]
            if (obj is None) != (saved is None):
                raise ConfigError(f"the checkpoint's {label} do not match the case")
            if obj is None:
                continue
            for k, v in saved.items():
                setattr(obj, k, v.copy())
            for k, v in meta.get(label, {}).items():
                setattr(obj, k, v)
        self.par = P.from_sections(data["params"])
        self.backend.conduction = bool(meta["conduction"])
        self.t = float(meta["t"])
        self.step = int(meta["step"])
        self.dt = float(meta["dt"])
        self.next_pid = int(meta["next_pid"])
        self.budget = Budget(**meta["budget"])
        self.contact_line.update(meta.get("contact_line", {}))
        self.e0 = {k: (np.asarray(v) if isinstance(v, list) else v) for k, v in meta["e0"].items()}
        self.backend.stage_seconds.update(meta.get("stage_seconds", {}))
        self.backend.pair_counts.update(meta.get("pair_counts", {}))
        self.new_events = []

    def __post_init__(self):
        case = self.case
        self._host_stale = False
        self._points_stale = False
        self._points = None
        self.refill_checks = 0  # steps whose open top looked only for the inflow's refill sites
        #: the contact line's state (wall.contact_line: hysteresis; checkpointed): pinned or not,
        #: the pin's axis and radius, the angle and radius last measured and when
        self.contact_line = {
            "pinned": False,
            "centre": [0.0, 0.0, 0.0],
            "radius": 0.0,
            "angle": float("nan"),
            "measured_radius": float("nan"),
            "checked_step": -1,
            "pins": 0,
            "releases": 0,
            "edge_set": False,  # pinning wettability: the wetted edge has been put at a measured radius
        }
        built = build_case(case)
        self.domain = built.domain
        self.info = built.info
        from .rigid import build_bodies

        built.state, self.bodies = build_bodies(case, built, self.info)
        self._state = built.state
        self.backend = select_backend(
            self.backend_name or case.numerics.backend,
            self.domain,
            build_params(case, self.info, self.domain),
            case.dim,
            case.numerics.smoothing_factor,
            threads=self.threads if self.threads is not None else case.numerics.threads,
            precision=case.numerics.precision,
            strategy=case.numerics.gpu_strategy,
            allow_simulator=self.allow_simulator,
        )
        st = self._state
        if case.numerics.precision == "float32":
            st.cast(np.float32)
        self.backend.bodies = self.bodies
        from .coupling import NoBodies, RigidCoupling

        self.coupling = (
            NoBodies()
            if self.bodies is None
            else RigidCoupling(self.bodies, self.backend, self.domain, self.info["dx"])
        )
        if self.restore_from is not None:
            from .particles import build_points

            self._points = build_points(case, self.info, self.domain, self.bodies)
            self._restore(self.restore_from)
            self.restore_from = None
            self.push()
            return
        # initial density, h and internal energy: the particles start at the initial temperature
        be = self.backend
        be.upload(st)
        be.sort(st)
        be.download(st, ("T",))
        T0 = st.T.copy()
        be.density(st, update_h=True, iterations=case.numerics.initial_h_iterations)
        be.download(st)
        st.T[:] = T0
        st.e[: st.n] = case.cv() * st.T[: st.n]
        be.upload(st)
        be.temperature(st)
        be.buffer(st)
        be.check_reach(st)
        self._rates()
        self._check_finite()
        self._host_stale = True
        self.dt = self._next_dt()
        self.next_pid = int(st.pid[: st.n].max()) + 1
        self.budget = Budget()
        if case.initial.relax_steps > 0:
            self._relax(case.initial.relax_steps, case.initial.relax_damping)
        self.budget = Budget()  # the books open at t = 0
        self.e0 = self.totals()
        from .particles import build_points

        self._points = build_points(case, self.info, self.domain, self.bodies)
        if self._points is not None:
            be.points_upload(self._points)
        self.new_events: list = []  # point particles that deposited or escaped in the last step

    def _relax(self, steps: int, damping: float) -> None:
        """Isothermal, damped steps before t = 0; then T back to its initial value, u from it,
        and the clock at zero (Initial.relax_steps)."""
        be = self.backend
        held = (be.par.isothermal, be.par.t_hold)
        be.par = P.replace(be.par, isothermal=True, t_hold=self.case.initial.temperature)
        be.conduction = False
        self._relaxing = True
        try:
            for _ in range(steps):
                self.advance()
                be.damp(self._state, 1.0 - damping)
        finally:
            self._relaxing = False
            be.par = P.replace(be.par, isothermal=held[0], t_hold=held[1])
            be.conduction = not held[0]
        T_start = self.case.initial.temperature
        if held[0] and self.case.thermal.temperature is not None:
            T_start = self.case.thermal.temperature
        st = self.state
        st.e[: st.n] = self.case.cv() * T_start
        be.upload(st)
        be.temperature(st)
        self._rates()
        self._host_stale = True
        self.t = 0.0
        self.step = 0
        self.dt = self._next_dt()

    # ------------------------------------------------------------------------------
    def _next_dt(self) -> float:
        """The next step's length (its floor numerics.dt_min: below it the run stops, naming the
        particle that set it).  Messages of the run's checks name the step being taken, 1-based."""
        num = self.case.numerics
        dt = self.backend.step_limits(self._state, num)
        dt = min(dt, self.coupling.step_limit(self.backend.friction_limit(num)))
        if num.dt_max is not None:
            dt = min(dt, num.dt_max)
        if not np.isfinite(dt) or dt < num.dt_min:
            st = self.state
            i = self.backend.limit_index
            who = ""
            if i is not None and 0 <= i < st.n:
                v = float(np.sqrt(np.sum(st.vel[:, i] ** 2)))
                a = float(np.sqrt(np.sum(st.acc[:, i] ** 2)))
                who = (
                    f", set by particle id {int(st.pid[i])} (density {st.rho[i]:.3g}, speed {v:.3g}, "
                    f"acceleration {a:.3g})"
                )
            raise SimulationError(
                f"step {self.step + 1}: time step {dt:.3g} fell below numerics.dt_min "
                f"({num.dt_min:g}) at t = {self.t:.6g}{who}"
            )
        return dt

    def _check_finite(self) -> None:
        """Every value finite and every T positive (the backend's probe: a few sums over n); on a
        failure the host copy names the particle."""
        probe, T_min = self.backend.probe(self._state)
        if np.isfinite(probe) and T_min > 0.0:
            return
        st = self.state
        n = st.n
        if np.isfinite(probe):
            i = int(np.argmin(st.T[:n]))
            raise SimulationError(
                f"step {self.step + 1}: temperature {st.T[i]:.3g} <= 0 at particle id "
                f"{int(st.pid[i])} (t = {self.t:.6g}, density {st.rho[i]:.3g})"
            )
        # name the quantity bad at the fewest particles: a NaN spreads from its origin to the
        # neighbours' rates and velocities within a step, so the rarest is nearest the cause
        fields = (
            ("temperature", st.T),
            ("thermal energy", st.e),
            ("density", st.rho),
            ("position", st.pos),
            ("velocity", st.vel),
            ("acceleration", st.acc),
            ("energy rate", st.dudt),
        )
        bad = {name: ~np.isfinite(arr[..., :n]).reshape(-1, n).all(axis=0) for name, arr in fields}
        found = [(int(m.sum()), name) for name, m in bad.items() if m.any()]
        if found:
            name = min(found, key=lambda x: x[0])[1]  # ties: the first in the order above
            idx = int(np.flatnonzero(bad[name])[0])
            total = int(np.logical_or.reduce(list(bad.values())).sum())
            raise SimulationError(
                f"step {self.step + 1}: non-finite {name} at particle id {int(st.pid[idx])} "
                f"(t = {self.t:.6g}; {total} particle(s) with non-finite values)"
            )
        raise SimulationError(f"step {self.step + 1}: non-finite values (t = {self.t:.6g})")

    def totals(self) -> dict:
        """The box's totals with the rigid bodies' momentum and kinetic energy."""
        return self.coupling.add_totals(self.state.totals())

    def _rates(self, vel=None) -> None:
        """The backend's rates at velocities ``vel`` (the state's, or "predicted"), then the force
        and torque they put on each rigid body (its children's accelerations, reduced)."""
        self.backend.rates(self._state, vel)
        self.coupling.after_rates(self._state, P.gravity(self.par))

    def _hysteresis(self) -> bool:
        return (
            self.domain.wall
            and self.case.wall.contact_line.model == "hysteresis"
            and not self._relaxing
            and self.t >= 0.0
        )

    @functools.cached_property
    def _vapour_spinodal(self) -> float:
        """The vapour's spinodal density at the initial temperature: the held line's barrier acts on
        every particle denser than it (passes.pin_particle)."""
        return float(self.case.vdw().spinodal(self.case.initial.temperature)[0])

    def _contact_line(self, st) -> None:
        """Contact-angle hysteresis (config.ContactLine): every check_every steps the drop's angle
        and contact radius are measured (measure.droplet_measures, on a host copy of LINE_ARRAYS).  At or
        above the receding angle the line is held (pinned at the radius measured then); between
        the receding and the advancing angle the held radius only follows the liquid's edge
        inward (as the line's own liquid evaporates), above the advancing angle it follows it
        outward too (the line advances); below the receding angle the line is released.  While
        held the backend holds the line's liquid at rest (passes.pin_particle); the kinetic
        energy the hold takes is booked as wall work."""
        from .measure import droplet_measures

        cfg = self.case.wall.contact_line
        cl = self.contact_line
        info = self.info
        dx = info["dx"]
        nax = self.domain.normal_axis
        if cl["checked_step"] < 0 or self.step - cl["checked_step"] >= cfg.check_every:
            h = self._state
            if self._host_stale:  # the rest of the host copy stays stale
                self.backend.download(h, LINE_ARRAYS)
            n = h.n
            fluid = h.kind[:n] == P.KIND_FLUID
            m = droplet_measures(
                h.pos[:, :n][:, fluid],
                h.rho[:n][fluid],
                h.m[:n][fluid],
                h.T[:n][fluid],
                self.domain,
                dx,
                info["rho_l_binodal"],
                info["rho_v_binodal"],
                info["rho_l"],
            )
            theta, R = m["cap_angle" if cfg.angle == "cap" else "contact_angle"], m["contact_radius"]
            cl["checked_step"] = self.step
            cl["angle"], cl["measured_radius"] = float(theta), float(R)
            if cfg.pinning == "wettability":
                self._wet_edge(st, float(R))
            elif math.isfinite(theta) and math.isfinite(R) and R > 0:
                held = theta >= cfg.receding_angle
                if held and not cl["pinned"]:
                    cl["pinned"] = True
                    cl["pins"] += 1
                    cl["radius"] = float(R)
                    c = [0.0, 0.0, 0.0]
                    c[: self.case.dim] = m["centroid"]
                    cl["centre"] = c
                elif held and theta > cfg.advancing_angle:
                    cl["radius"] = max(cl["radius"], float(R))  # advancing: the ring follows the edge out
                elif held:
                    cl["radius"] = min(cl["radius"], float(R))  # pinned: only as the line's liquid evaporates
                elif cl["pinned"]:
                    cl["pinned"] = False
                    cl["releases"] += 1
        if cfg.pinning == "wettability":
            return  # the wall's factor holds the line: nothing is held at rest
        if cl["pinned"]:
            c = cl["centre"]
            r_in = cl["radius"] - (0.5 + cfg.band) * dx
            # the three lowest rows of the liquid (lattice rows at dx/2, 3 dx/2, 5 dx/2): with only
            # the first held, the second rolled over it onto the wall outside (2D, dx = 0.25: the
            # radius of a pinned drop grew by 1.8 dx), with two the third (2.3 dx, a hemisphere on
            # a wall whose own angle is 40 degrees)
            pin = (
                float(c[0]),
                float(c[1]),
                float(c[2]),
                float(r_in),
                float(HOLD_ROWS * dx),
                float(0.5 * (info["rho_l_binodal"] + info["rho_v_binodal"])),
                float(self.domain.wall_pos),
                int(nax),
                # the barrier keeps the dry wall dry while the line is held; above the advancing
                # angle the line advances by liquid coming down beyond it, so then there is none
                math.inf if cl["angle"] > cfg.advancing_angle else float(cl["radius"]),
                float((HOLD_ROWS + 1.0) * dx),
                self._vapour_spinodal,
            )
            self.budget.wall_work -= self.backend.pin(st, pin)

    def _wet_edge(self, st, R: float) -> None:
        """pinning wettability: the wetted footprint's edge (the pattern's radius) is the outermost
        wall-layer liquid particle the line has had, R - dx/2 for a measured contact radius R (the
        droplet measures add half a spacing to that particle's distance).  It moves out only when
        that particle lies more than half a spacing beyond the edge, and never in (a receding line
        leaves wetted wall).  A line at rest sits on the step, its outermost particle within about
        a third of a spacing of the step's middle either way: an edge moved out to every
        measured radius (R itself) crept outward, 3.97 to 4.54 in 0.06 time units on the
        pinned_evaporation drop below its advancing angle.  The first check of the run puts the edge
        at the particle it finds (until then it lies where build_params estimated the built drop's
        footprint, initial_footprint).  The change of the wall's factor under the particles there
        changes their cohesive energy at fixed positions and thermal energy, by sum m (u_new -
        u_old) over the box; the wall does that work, so it is booked as wall work (a density pass
        with the new record gives u_new).  /droplet/pinned records whether the line is on the edge
        (its outermost particle within a spacing of it)."""
        cl = self.contact_line
        dx = self.info["dx"]
        edge = float(self.par.pat_radius)
        cl["radius"] = edge
        ok = math.isfinite(R) and R > 0
        outer = R - 0.5 * dx  # the outermost wall-layer liquid particle
        cl["pinned"] = bool(ok and outer >= edge - dx)
        if not (ok and (outer > edge + 0.5 * dx or not cl["edge_set"])):
            return
        cl["edge_set"] = True
        R = outer
        be = self.backend
        h = self._state
        be.download(h, ("u", "m", "kind"))
        n = h.n
        box = h.kind[:n] != P.KIND_BUFFER
        before = float(np.sum(h.m[:n][box] * h.u[:n][box]))
        self.par = P.replace(self.par, pat_radius=R)
        # the same positions and h: only the long-range sums (the wall images' factors) change
        be.density(st, update_h=False, iterations=1)
        be.temperature(st, "predicted")  # as the step had it before (the rates used it)
        be.download(h, ("u",))
        after = float(np.sum(h.m[:n][box] * h.u[:n][box]))
        self.budget.wall_work += after - before
        cl["radius"] = R
        cl["pinned"] = True

    def _book_rates(self, dt_half: float) -> None:
        """Add half a step of the boundary fluxes of the current rates to the budget (the kicks
        apply the rates half a step at a time, so this trapezoid is what the kicks integrate)."""
        b = self.budget
        g = P.gravity(self.par)
        q_wall, p_wall, p_top, gv, p_solid = self.backend.book_sums(self._state, g)
        if self.domain.wall:
            b.wall_heat += dt_half * q_wall
            b.wall_work += dt_half * p_wall
        if self.domain.top:
            b.top_work += dt_half * p_top
        if g.any():
            b.body_work += dt_half * gv  # the children's share is their body's (coupling.book)
        self.coupling.book(b, dt_half, g, p_solid)

    def _check_bounds(self) -> None:
        """Impermeability: a particle below the wall plane stops the run (never moved silently);
        and a particle outside the box on an axis that is not periodic stops it too (the cell
        search would clamp it into an edge cell and go on silently).  Periodic axes wrap; above an
        open top a particle past the buffer layer is the exchange's to delete.  The backend's
        extent is checked; on a failure the host copy names the particle."""
        d = self.domain
        lo_x, hi_x = self.backend.extent(self._state)
        nax = d.normal_axis
        bad = not (np.all(np.isfinite(lo_x)) and np.all(np.isfinite(hi_x)))
        bad = bad or (d.wall and lo_x[nax] < d.wall_pos)
        for ax in range(d.dim):
            if not d.periodic[ax]:
                hi = np.inf if (d.top and ax == nax) else float(d.lo[ax] + d.length[ax])
                bad = bad or not (lo_x[ax] >= d.lo[ax] and hi_x[ax] <= hi)
        if not bad:
            return
        st = self.state
        n = st.n
        if d.wall:
            y = st.pos[nax, :n]
            i = int(np.argmin(y))
            if y[i] < d.wall_pos:
                raise SimulationError(
                    f"step {self.step + 1}: particle id {int(st.pid[i])} crossed the wall "
                    f"({'xyz'[nax]} = {y[i]:.6g} < {d.wall_pos:g}) at t = {self.t:.6g}"
                )
        for ax in range(d.dim):
            if d.periodic[ax]:
                continue
            x = st.pos[ax, :n]
            lo, hi = float(d.lo[ax]), float(d.lo[ax] + d.length[ax])
            if d.top and ax == nax:
                hi = np.inf  # beyond the buffer layer: deleted by the next step's open_top_exchange
            out = (x < lo) | (x > hi) | ~np.isfinite(x)
            if out.any():
                i = int(np.flatnonzero(out)[0])
                raise SimulationError(
                    f"step {self.step + 1}: particle id {int(st.pid[i])} left the domain "
                    f"({'xyz'[ax]} = {x[i]:.6g} outside [{lo:g}, {hi:g}]) at t = {self.t:.6g}"
                )

    def _open_top(self) -> None:
        """The open top's exchange (boundaries.open_top_exchange) on the backend's state, on the
        steps the backend says it may have work; on those where only the inflow's refill may have
        work (on a GPU, most steps of an evaporating drop: the buffer moves in every step) the
        crossings are not looked for."""
        from .backends.base import TOP_EXCHANGE, TOP_NONE, TOP_REFILL

        work = self.backend.top_pending(self._state, self.domain, self.case.top.inflow)
        if work == TOP_NONE:
            return
        if work == TOP_REFILL:
            self.refill_checks += 1
        elif work != TOP_EXCHANGE:
            raise ValueError(f"top_pending: {work!r}")
        self._exchange_top(crossings=work == TOP_EXCHANGE)

    def _exchange_top(self, crossings: bool = True) -> None:
        """boundaries.open_top_exchange on the backend's state, with this run's books and ids."""
        from .boundaries import open_top_exchange

        top = self.case.top
        self.next_pid = open_top_exchange(
            self.backend,
            self._state,
            self.domain,
            self.par,
            self.budget,
            top.inflow_gap if top.inflow else None,
            self.next_pid,
            crossings,
        )
        self._host_stale = True  # the backend's state changed (a no-op to bring back on the CPU)

    def advance(self) -> StepInfo:
        """One kick–drift–kick step (see the module doc)."""
        st = self._state
        be = self.backend
        num = self.case.numerics
        if self.domain.top:
            self._open_top()
        dt = self.dt
        bodies = self.coupling
        relaxing = self._relaxing
        g = P.gravity(self.par)
        self._book_rates(0.5 * dt)
        be.kick(st, 0.5 * dt)
        bodies.after_kick(st, 0.5 * dt, g, relaxing)
        be.drift(st, dt)
        bodies.after_drift(st, dt, relaxing)
        self._check_bounds()
        be.sort(st)
        be.density(st, update_h=True, iterations=num.h_iterations)
        be.buffer(st)
        be.predict(st, 0.5 * dt)
        bodies.after_predict(st, 0.5 * dt, g, relaxing)
        be.temperature(st, "predicted")
        # checked before the rates too: a bad value in the state is named at its particle, before
        # the pair sums spread it to the neighbours (a few sums over n: nothing beside the passes)
        self._check_finite()
        self._rates("predicted")
        if self._hysteresis():
            self._contact_line(st)
        be.kick(st, 0.5 * dt)
        bodies.after_kick(st, 0.5 * dt, g, relaxing, final=True)
        self._book_rates(0.5 * dt)
        be.temperature(st)
        self._check_finite()
        self._host_stale = True
        if self._points is not None and self.t >= 0.0 and not self._relaxing:
            pts = self._points
            before = pts.state.copy()
            be.points_sample(st, pts)
            be.points_update(pts, dt, self.t, self.domain, self.step)  # brings pts.state to the host
            self.new_events = np.flatnonzero(pts.state != before).tolist()
            self._points_stale = True
        self.t += dt
        self.step += 1
        self.dt = self._next_dt()
        return StepInfo(self.step, self.t, dt)

    def dry_out(self) -> list[int]:
        """End of evaporation (run.stop_liquid_fraction reached): with confinement, the point
        particles the liquid's remnant still holds deposit beneath where they are, at this time
        (the remnant, a few particles wide, dries in place: below the resolution that could follow
        it).  Returns the indices that changed state."""
        pts = self.points
        if pts is None or not pts.confine:
            return []
        from .particles import DEPOSITED, SUSPENDED

        idx = np.flatnonzero((pts.state == SUSPENDED) & pts.liquid)
        nax = self.domain.normal_axis
        pts.pos[nax, idx] = self.domain.wall_pos + 0.5 * pts.diameter[idx]
        pts.vel[:, idx] = 0.0
        pts.state[idx] = DEPOSITED
        pts.event_time[idx] = self.t
        self.backend.points_upload(pts)
        return idx.tolist()

    def run(self, steps: int | None = None, t_end: float | None = None, callback=None) -> None:
        """Advance until ``steps`` steps or time ``t_end``, whichever comes first; after each step
        ``callback(sim, step_info)``, and a true return value stops the run there."""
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
            if callback is not None and callback(self, info):
                break

    # ------------------------------------------------------------------------------
    def record(self) -> dict:
        """Totals of the box and the budget so far (one row of /totals)."""
        out = self.totals()
        out["n_particles"] = self.state.n
        out.update(self.budget.as_dict())
        return out

    def closure(self) -> dict:
        """Mass and energy closure of the budget (docs/model.md §4) since t = 0."""
        b = self.budget
        now = self.totals()
        m0 = self.e0["mass"]
        mass_err = (now["mass"] + b.mass_out - b.mass_in - m0) / m0
        booked = (
            b.wall_heat
            + b.wall_work
            + b.top_work
            + b.body_work
            + b.solid_work
            + b.contact_work
            - b.energy_out
            + b.energy_in
        )
        de = now["total_energy"] - self.e0["total_energy"]
        return {
            "mass_closure_relative": mass_err,
            "energy_change": de,
            "energy_booked": booked,
            "energy_closure_error": de - booked,
            "energy_closure_relative_to_wall_heat": (de - booked) / abs(b.wall_heat) if b.wall_heat else None,
            "energy_closure_relative_to_energy": (de - booked) / abs(self.e0["total_energy"]),
            **{k: v for k, v in b.as_dict().items()},
        }

    def droplet(self) -> dict | None:
        """Droplet measures (measure.py) for cases with a wall, else None."""
        if not self.domain.wall:
            return None
        from .measure import sim_measures

        return sim_measures(self)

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
