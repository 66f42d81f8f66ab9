"""Rigid particles (micro-particles, two-way coupled; docs/model.md §5, the study's eqs. 10-16).

A body is a disc (2D) or sphere (3D) of diameter D_r made of child particles on the fluid's
lattice (spacing dx, the fluid's particle mass), which replace the fluid particles there.  The
children take part in every SPH pass like fluid particles (density, stress, conduction), so the
force on body B is the sum over its children of the same pair terms the fluid feels,

    F_B = sum_{c in B} m_c (a_c - g),     T_B = sum_{c in B} (x_c - X_B) x m_c (a_c - g),

and momentum is exchanged exactly (the pair forces are antisymmetric; the pairs inside a body
cancel in the sum).  The body moves with its material mass M = rho_s V and moment of inertia
(disc M R^2 / 2, sphere 2 M R^2 / 5):  M dV/dt = F_B + M g,  I dOmega/dt = T_B (isotropic I, so no
gyroscopic term); its children are placed and moved rigidly, x_c = X + Q r_c, v_c = V + Omega x (x_c - X).

Contacts.  A body whose surface comes within dx of the wall (no room left for a layer of fluid
particles between them) has reached it.  Without a wall friction (``wall_friction: null``) it
stays there for good (at rest, like a deposited particle: adhesion).  With a static friction
coefficient mu_s it obeys Coulomb's law: it sticks (at rest) while the tangential force on it,
fluid and weight, is at most mu_s times its load N onto the wall (the normal force pressing it
there, zero or less when the fluid pulls it off), and slides once that is exceeded; a sliding
body keeps its tangential motion and spin, the wall takes its wall-ward velocity and
acceleration (the normal reaction, which does no work), and it sticks again when the
tangential force falls back within mu_s N, or leaves when it is pulled off.  Two
bodies closer than the sum of their radii plus dx/2 and approaching lose their normal relative
velocity (a perfectly inelastic impulse along the line of centres: momentum conserving), so no
body overlaps another.  A fixed body (flow past a
sphere) never moves; its force is still recorded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError
from .physics.params import KIND_RIGID


def _rotation(axis_angle: np.ndarray) -> np.ndarray:
    """Rotation matrix of the rotation vector (Rodrigues)."""
    th = float(np.linalg.norm(axis_angle))
    if th < 1e-300:
        return np.eye(3)
    k = axis_angle / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * (K @ K)


@dataclass
class RigidBodies:
    X: np.ndarray  # (3, B) centres
    V: np.ndarray  # (3, B)
    omega: np.ndarray  # (3, B); in 2D only the z component
    Q: np.ndarray  # (B, 3, 3) orientations
    mass: np.ndarray  # (B,) material mass
    inertia: np.ndarray  # (B,)
    radius: np.ndarray  # (B,)
    fixed: np.ndarray  # (B,) bool
    on_wall: np.ndarray  # (B,) bool
    dim: int
    force: np.ndarray = None  # (3, B) the fluid's force (last rates)
    torque: np.ndarray = None  # (3, B)
    friction: np.ndarray = None  # (B,) sum of m gamma over the children (last rates): the friction coefficient
    mu_s: np.ndarray = None  # (B,) static friction coefficient on the wall; NaN: adheres for good
    sliding: np.ndarray = None  # (B,) bool: in contact with the wall and sliding (not stuck)

    def __post_init__(self):
        nb = self.n
        self.force = np.zeros((3, nb))
        self.torque = np.zeros((3, nb))
        self.friction = np.zeros(nb)
        if self.mu_s is None:
            self.mu_s = np.full(nb, np.nan)
        if self.sliding is None:
            self.sliding = np.zeros(nb, bool)

    @property
    def n(self) -> int:
        return int(self.mass.shape[0])

    def frozen(self) -> np.ndarray:
        return self.fixed | self.on_wall

    # ---- dynamics ------------------------------------------------------------------
    def accelerations(self, g: np.ndarray):
        a = self.force / self.mass + g[:, None]
        alpha = self.torque / self.inertia
        if self.dim == 2:
            alpha[:2] = 0.0
            a[2] = 0.0
        fr = self.frozen()
        a[:, fr] = 0.0
        alpha[:, fr] = 0.0
        # the wall's normal reaction on a sliding body: no acceleration into the wall
        nax = self.dim - 1
        into = self.sliding & (a[nax] < 0.0)
        a[nax, into] = 0.0
        return a, alpha

    def step_limit(self, fric: float) -> float:
        """The friction limit of a free body, dt <= fric M_eff / sum_c m_c gamma_c (fric = C K, the
        particles' friction limit, integration.step_limit_particle): its children's pairs with the
        fluid rub on the body as on a particle of the effective mass M_eff = 1 / (1/M + R^2/I) of
        its surface sliding tangentially (translation and rotation together: M/3 for a disc).  A
        light body against the fluid beside it is the stiffest friction a case has (a disc of
        D = 0.75 in the 2D study case oscillated with period two at the fluid particles' own limit)."""
        move = ~self.frozen() & (self.friction > 0.0)
        if not move.any():
            return math.inf
        m_eff = 1.0 / (1.0 / self.mass[move] + self.radius[move] ** 2 / self.inertia[move])
        return float(np.min(fric * m_eff / self.friction[move]))

    def kick(self, dt: float, g: np.ndarray) -> None:
        a, alpha = self.accelerations(g)
        self.V += dt * a
        self.omega += dt * alpha

    def predicted(self, dt: float, g: np.ndarray):
        a, alpha = self.accelerations(g)
        return self.V + dt * a, self.omega + dt * alpha

    def drift(self, dt: float, domain) -> None:
        for k in range(self.n):
            if self.frozen()[k]:
                continue
            self.X[:, k] += dt * self.V[:, k]
            self.Q[k] = _rotation(dt * self.omega[:, k]) @ self.Q[k]
        for d in range(self.dim):
            if domain.periodic[d]:
                self.X[d] = domain.lo[d] + np.mod(self.X[d] - domain.lo[d], domain.length[d])

    def holds(self, k: int, g: np.ndarray) -> bool:
        """Coulomb's static friction on the wall for body k: the tangential force on it (the
        fluid's, last rates, and its weight's) is at most mu_s N, N = -(F_n + M g_n) its load
        onto the wall (the wall below, its normal +axis d-1); a body not pressed onto the wall
        (N <= 0) is not held (no adhesion in Coulomb's law: pulled off, it leaves)."""
        nax = self.dim - 1
        f = self.force[:, k] + self.mass[k] * g
        load = -float(f[nax])
        ft = f.copy()
        ft[nax] = 0.0
        if self.dim == 2:
            ft[2] = 0.0
        return load > 0.0 and float(np.linalg.norm(ft)) <= self.mu_s[k] * load

    def contacts(self, domain, dx: float, g: np.ndarray | None = None) -> list[int]:
        """Wall contact (the body stays, or with a wall friction sticks and slides by Coulomb's
        law: the module doc) and body-body inelastic contact; returns the bodies that stuck to
        the wall now.  ``g``: the body force per unit mass (its weight's share of the load)."""
        nax = self.dim - 1
        g = np.zeros(3) if g is None else np.asarray(g, float)
        new = []

        def stick(k):
            self.on_wall[k] = True
            self.sliding[k] = False
            self.V[:, k] = 0.0
            self.omega[:, k] = 0.0
            new.append(k)

        if domain.wall:
            for k in range(self.n):
                if self.fixed[k]:
                    continue
                touching = self.X[nax, k] - self.radius[k] - domain.wall_pos <= dx
                if np.isnan(self.mu_s[k]):  # adheres for good
                    if touching and not self.on_wall[k]:
                        stick(k)
                    continue
                if not touching:
                    self.sliding[k] = False
                    continue
                if self.on_wall[k]:
                    if not self.holds(k, g):  # the friction gives: it slides from rest
                        self.on_wall[k] = False
                        self.sliding[k] = True
                    continue
                if self.V[nax, k] < 0.0:  # the wall takes the wall-ward velocity (inelastic)
                    self.V[nax, k] = 0.0
                if self.holds(k, g):
                    stick(k)
                else:
                    self.sliding[k] = True
        for i in range(self.n):
            for j in range(i + 1, self.n):
                d = self.X[:, j] - self.X[:, i]
                for a in range(self.dim):
                    if domain.periodic[a]:
                        d[a] -= domain.length[a] * np.round(d[a] / domain.length[a])
                dist = float(np.linalg.norm(d))
                if dist >= self.radius[i] + self.radius[j] + 0.5 * dx or dist == 0.0:
                    continue
                nrm = d / dist
                vn = float((self.V[:, j] - self.V[:, i]) @ nrm)
                if vn >= 0.0:
                    continue  # separating
                fi, fj = self.frozen()[i], self.frozen()[j]
                if fi and fj:
                    continue
                if fi:
                    self.V[:, j] -= vn * nrm
                elif fj:
                    self.V[:, i] += vn * nrm
                else:
                    mi, mj = self.mass[i], self.mass[j]
                    J = vn * mi * mj / (mi + mj)
                    self.V[:, i] += J / mi * nrm
                    self.V[:, j] -= J / mj * nrm
        return new

    def momentum(self) -> np.ndarray:
        return (self.V * self.mass).sum(axis=1)

    def kinetic_energy(self) -> float:
        w2 = np.sum(self.omega**2, axis=0)
        return float(0.5 * np.sum(self.mass * np.sum(self.V**2, axis=0)) + 0.5 * np.sum(self.inertia * w2))

    def orientation(self) -> np.ndarray:
        """(B, 1) angle in 2D, (B, 3, 3) rotation matrices in 3D."""
        if self.dim == 2:
            return np.arctan2(self.Q[:, 1, 0], self.Q[:, 0, 0])[:, None]
        return self.Q.copy()


def child_offsets(radius: float, dx: float, dim: int) -> np.ndarray:
    """Lattice points (spacing dx, centred on the body) inside the disc/sphere of this radius."""
    k = int(math.ceil(radius / dx)) + 1
    ax = (np.arange(-k, k) + 0.5) * dx
    g = np.stack(np.meshgrid(*([ax] * dim), indexing="ij"), -1).reshape(-1, dim)
    return g[np.sum(g * g, axis=1) < radius * radius]


def add_bodies(state, domain, specs: list[dict], dx: float, dim: int, fluid_mass: float, pid_start: int):
    """Insert bodies into a built state: fluid particles within r + dx/2 of each body are
    removed, children added (kind KIND_RIGID, body index, reference offsets).  specs: dicts with
    centre (dim), diameter, density, fixed, wall_friction (None: adheres).  Returns (new state, RigidBodies)."""
    from .state import State

    n = state.n
    pos = state.pos[:dim, :n].T
    keep = np.ones(n, bool)
    kids, kid_body, kid_ref = [], [], []
    for b, sp in enumerate(specs):
        c = np.asarray(sp["centre"], float)
        R = 0.5 * sp["diameter"]
        d = pos - c
        for a in range(dim):
            if domain.periodic[a]:
                d[:, a] -= domain.length[a] * np.round(d[:, a] / domain.length[a])
        keep &= np.sum(d * d, axis=1) >= (R + 0.5 * dx) ** 2
        off = child_offsets(R, dx, dim)
        if len(off) == 0:
            raise ConfigError(
                f"particles.rigid: a body of diameter {sp['diameter']:g} holds no lattice point at dx = {dx:g}"
            )
        kids.append(c + off)
        kid_body += [b] * len(off)
        kid_ref.append(off)
    kids = np.vstack(kids)
    ref = np.vstack(kid_ref)
    fl = np.flatnonzero(keep)
    nf = fl.size
    nk = len(kids)
    new_pos = np.zeros((nf + nk, dim))
    new_pos[:nf] = pos[fl]
    new_pos[nf:] = kids
    T0 = float(np.mean(state.T[:n]))
    h_l = float(np.min(state.h[:n]))
    st = State.from_arrays(new_pos, m=fluid_mass, rho=1.0, T=T0, h=1.0)
    for name in ("rho", "T", "h", "m", "kind"):
        getattr(st, name)[:nf] = getattr(state, name)[:n][fl]
    st.vel[:, :nf] = state.vel[:, :n][:, fl]
    st.rho[nf:] = state.rho[:n].max()
    st.h[nf:] = h_l
    st.kind[nf:] = KIND_RIGID
    st.pid[:nf] = state.pid[:n][fl]
    st.pid[nf:] = pid_start + np.arange(nk)
    st.body[nf:] = np.array(kid_body)
    st.ref[:dim, nf:] = ref.T
    nb = len(specs)
    R = np.array([0.5 * s["diameter"] for s in specs])
    vol = math.pi * R**2 if dim == 2 else 4.0 / 3.0 * math.pi * R**3
    M = np.array([s["density"] for s in specs]) * vol
    inertia = 0.5 * M * R**2 if dim == 2 else 0.4 * M * R**2
    X = np.zeros((3, nb))
    X[:dim] = np.array([s["centre"] for s in specs]).T
    bodies = RigidBodies(
        X=X,
        V=np.zeros((3, nb)),
        omega=np.zeros((3, nb)),
        Q=np.tile(np.eye(3), (nb, 1, 1)),
        mass=M,
        inertia=inertia,
        radius=R,
        fixed=np.array([bool(s.get("fixed")) for s in specs]),
        on_wall=np.zeros(nb, bool),
        dim=dim,
        mu_s=np.array([np.nan if s.get("wall_friction") is None else float(s["wall_friction"]) for s in specs]),
    )
    return st, bodies


def place_bodies(radii: list[float], centre: np.ndarray, R: float, dim: int, wall_pos: float, dx: float, seed: int):
    """Centres at random (seeded) inside the drop's cap, each body at least dx inside the drop's
    surface and above the wall and at least dx clear of the others."""
    rng = np.random.default_rng(seed)
    out: list[np.ndarray] = []
    for r in radii:
        for _ in range(20000):
            p = centre[:dim] + (2 * rng.random(dim) - 1) * R
            if np.linalg.norm(p - centre[:dim]) > R - r - dx or p[dim - 1] - wall_pos < r + dx:
                continue
            if all(np.linalg.norm(p - q) >= r + rq + dx for q, rq in zip(out, radii, strict=False)):
                out.append(p)
                break
        else:
            raise ConfigError(
                f"particles.rigid: could not place a body of diameter {2 * r:g} in the drop "
                f"(placed {len(out)}); fewer or smaller bodies"
            )
    return out


def build_bodies(case, built, info: dict):
    """The case's rigid bodies inserted into the built state (or the state unchanged and None)."""
    groups = case.particles.rigid
    if not groups:
        return built.state, None
    dim = case.dim
    specs = []
    radii_random = []
    for g in groups:
        for k in range(g.count):
            sp = {
                "diameter": g.diameter,
                "density": g.density,
                "fixed": g.fixed,
                "wall_friction": g.wall_friction,
                "centre": g.positions[k] if g.positions is not None else None,
            }
            if sp["centre"] is not None and len(sp["centre"]) != dim:
                raise ConfigError(f"particles.rigid: a position has {len(sp['centre'])} coordinates for dim = {dim}")
            specs.append(sp)
            if sp["centre"] is None:
                radii_random.append(0.5 * g.diameter)
    if radii_random:
        if "centre" not in info or not built.domain.wall:
            raise ConfigError(
                "particles.rigid: bodies without positions are placed in a drop on a wall; give positions for this case"
            )
        cs = place_bodies(
            radii_random,
            np.asarray(info["centre"], float),
            0.5 * info["diameter"],
            dim,
            built.domain.wall_pos,
            info["dx"],
            case.particles.seed,
        )
        it = iter(cs)
        for sp in specs:
            if sp["centre"] is None:
                sp["centre"] = next(it).tolist()
    st = built.state
    state, bodies = add_bodies(st, built.domain, specs, info["dx"], dim, float(st.m[0]), int(st.pid[: st.n].max()) + 1)
    info["n_rigid_children"] = int(np.sum(state.kind[: state.n] == KIND_RIGID))
    info["n_particles"] = int(state.n)
    info["rigid_centres"] = [sp["centre"] for sp in specs]
    return state, bodies
