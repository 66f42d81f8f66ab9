"""Point particles (nano-particles): their state, their placement in the drop, their events.

One-way coupled (docs/model.md §5): the fluid moves them, they do not act on it.  After each fluid
step the backend samples the fluid at every suspended particle (velocity, density, temperature,
viscosity) and advances it by the exact drag relaxation (physics/particles.py) with gravity and,
with ``brownian``, the exact Ornstein–Uhlenbeck noise of Brownian motion; a particle that comes
within the adhesion distance of the wall deposits (frozen, its time and position recorded), as
does a held particle in the contact line's wedge; one that crosses the open top escapes.  Every
particle is at every moment exactly one of: suspended (0), deposited (1), escaped (2).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import ConfigError
from .physics.params import POINT_DEPOSITED as DEPOSITED
from .physics.params import POINT_ESCAPED as ESCAPED
from .physics.params import POINT_SUSPENDED as SUSPENDED

STATE_NAMES = {SUSPENDED: "suspended", DEPOSITED: "deposited", ESCAPED: "escaped"}


@dataclass
class PointParticles:
    pos: np.ndarray  # (3, N)
    vel: np.ndarray  # (3, N)
    diameter: np.ndarray  # (N,)
    density: np.ndarray  # (N,)
    pid: np.ndarray  # (N,)
    state: np.ndarray = field(default=None)  # (N,) int8
    event_time: np.ndarray = field(default=None)  # deposition or escape time (NaN while suspended)
    u: np.ndarray = field(default=None)  # fluid velocity at the particle (3, N)
    rho_f: np.ndarray = field(default=None)
    mu_f: np.ndarray = field(default=None)
    T_f: np.ndarray = field(default=None)  # the fluid's temperature at the particle (Brownian motion)
    h: np.ndarray = field(default=None)  # sampling length of the fluid interpolation (backend-maintained)
    rho_s: np.ndarray = field(default=None)  # (N,) the fluid's summation density at the particle (length h_surface)
    grad_rho: np.ndarray = field(default=None)  # (3, N) its gradient
    liquid: np.ndarray = field(default=None)  # (N,) bool: held by the liquid (confinement)
    rho_w: np.ndarray = field(default=None)  # (N,) rho_s at the wedge probe, d_p above the wall beneath
    confine: bool = False
    rho_mid: float = 0.0  # the phases' mid density: the liquid's surface
    release_height: float = 0.0
    h_surface: float = 1.0  # the liquid's smoothing length: the length of rho_s
    brownian: bool = False
    seed: int = 0  # of the Brownian motion's counter-based random numbers
    adhesion: float = 0.0  # the wall holds a particle whose gap to it is below this
    wedge: bool = False  # deposit held particles where the liquid beneath is thinner than they are
    reflect: bool = False  # the wall repels: a particle bounces off it instead of adhering

    def __post_init__(self):
        n = self.n
        self.state = np.zeros(n, np.int8) if self.state is None else self.state
        self.event_time = np.full(n, np.nan) if self.event_time is None else self.event_time
        self.u = np.zeros((3, n))
        self.rho_f = np.zeros(n)
        self.mu_f = np.zeros(n)
        self.T_f = np.zeros(n)
        if self.h is None:
            self.h = np.ones(n)
        self.rho_s = np.zeros(n)
        self.grad_rho = np.zeros((3, n))
        self.rho_w = np.zeros(n)
        if self.liquid is None:
            self.liquid = np.zeros(n, np.bool_)

    @property
    def n(self) -> int:
        return int(self.pid.shape[0])

    def counts(self) -> dict:
        return {name: int(np.sum(self.state == k)) for k, name in STATE_NAMES.items()}


def place_in_cap(
    count: int,
    d_p: float,
    centre: np.ndarray,
    R: float,
    dim: int,
    wall_pos: float,
    seed: int,
    margin: float,
    avoid: list | None = None,
) -> np.ndarray:
    """``count`` points at random (seeded) inside the drop's cap (the ball of radius R about
    ``centre``, above the wall), at least ``margin`` inside its surface and above the wall and at
    least d_p apart, and clear of the spheres ``avoid`` [(centre, radius)] (rigid bodies) by d_p.
    Rejection sampling with a cell hash; a clear error if they do not fit."""
    rng = np.random.default_rng(seed)
    lo = centre - R
    lo[dim - 1] = max(lo[dim - 1], wall_pos)
    hi = centre + R
    cell = max(d_p, 1e-12)
    grid: dict = {}
    out = []
    tries = 0
    limit = 200 * count + 1000
    while len(out) < count:
        tries += 1
        if tries > limit:
            raise ConfigError(
                f"particles.points: could not place {count} particles of diameter {d_p:g} in the drop "
                f"(placed {len(out)}); fewer or smaller particles"
            )
        p = lo[:dim] + rng.random(dim) * (hi[:dim] - lo[:dim])
        if np.sum((p - centre[:dim]) ** 2) > (R - margin) ** 2 or p[dim - 1] - wall_pos < margin:
            continue
        if avoid and any(np.sum((p - np.asarray(c)[:dim]) ** 2) < (r + d_p) ** 2 for c, r in avoid):
            continue
        key = tuple(np.floor(p / cell).astype(int))
        ok = True
        for off in np.ndindex(*([3] * dim)):
            k = tuple(key[i] + off[i] - 1 for i in range(dim))
            for q in grid.get(k, ()):
                if np.sum((p - q) ** 2) < d_p * d_p:
                    ok = False
                    break
            if not ok:
                break
        if ok:
            grid.setdefault(key, []).append(p)
            out.append(p)
    return np.array(out).reshape(count, dim)


def build_points(case, info: dict, domain, bodies=None) -> PointParticles | None:
    cfg = case.particles.points
    if cfg.count == 0:
        return None
    if "centre" not in info or not domain.wall:
        raise ConfigError("particles.points: point particles need a case with a drop on a wall (droplet_on_wall)")
    dim = case.dim
    centre = np.array(info["centre"], float)
    R = 0.5 * info["diameter"]
    avoid = [(bodies.X[:dim, k], bodies.radius[k]) for k in range(bodies.n)] if bodies is not None else None
    from .cases.size import check_point_fraction

    margin = max(cfg.diameter, info["dx"])
    check_point_fraction(cfg.count, cfg.diameter, R, centre[dim - 1] - domain.wall_pos, margin, dim)
    pts = place_in_cap(cfg.count, cfg.diameter, centre, R, dim, domain.wall_pos, cfg.seed, margin=margin, avoid=avoid)
    pos = np.zeros((3, cfg.count))
    pos[:dim] = pts.T
    return PointParticles(
        pos=pos,
        vel=np.zeros((3, cfg.count)),
        diameter=np.full(cfg.count, cfg.diameter),
        density=np.full(cfg.count, cfg.density),
        pid=np.arange(cfg.count, dtype=np.int64),
        h=np.full(cfg.count, case.numerics.smoothing_factor * info["dx"]),
        confine=cfg.confine,
        rho_mid=0.5 * (info["rho_l_binodal"] + info["rho_v_binodal"]),
        release_height=(
            cfg.release_height if cfg.release_height is not None else case.numerics.smoothing_factor * info["dx"]
        ),
        h_surface=case.numerics.smoothing_factor * info["dx"],
        brownian=cfg.brownian,
        seed=cfg.seed,
        adhesion=cfg.adhesion_distance,
        wedge=cfg.wedge,
        reflect=cfg.wall_contact == "reflect",
    )
