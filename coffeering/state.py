"""Particle state: one struct of flat arrays, the same layout on host and device (docs/architecture.md).

Vectors are stored as (3, N) arrays (component-major, so each component is contiguous, as
coalesced GPU access wants); symmetric tensors as (6, N) in the order xx, yy, zz, xy, xz, yz.
In 2D the z components are zero.  ``n`` is the number of live particles (the arrays may have
a larger capacity for cases whose particle count changes).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .physics.params import KIND_BUFFER, KIND_FLUID, KIND_RIGID  # noqa: E402,F401  (particle kinds)

#: arrays carried from step to step (and reordered with the particles).  rho, u and dudt are
#: not: the density pass, the state update and the rates pass rewrite them after every sort
#: before anything reads them.  T is (the builder's T sets the initial thermal energy).
PERSISTENT = ("pos", "vel", "e", "T", "h", "m", "kind", "pid", "acc", "dedt", "body", "ref")
#: arrays of the last evaluation (compacted with the particles when some leave the box)
WORK = (
    "rho",
    "u",
    "dudt",
    "rho_lr",
    "drho_dh",
    "zeta",
    "chi",
    "S",
    "C",
    "grad_rho",
    "lap_rho",
    "q_wall",
    "p_wall",
    "p_top",
    "p_solid",
    "friction",
    "friction_fluid",
)


@dataclass
class State:
    pos: np.ndarray
    vel: np.ndarray
    rho: np.ndarray
    u: np.ndarray
    T: np.ndarray
    h: np.ndarray
    m: np.ndarray
    kind: np.ndarray
    pid: np.ndarray
    acc: np.ndarray = field(default=None)
    e: np.ndarray = field(default=None)  # thermal energy per unit mass c_v T: the integrated energy variable
    dedt: np.ndarray = field(default=None)  # its rate (short-range work and conduction)
    dudt: np.ndarray = field(default=None)  # rate of u = e - alpha rho~ (with the cohesive work): diagnostics
    # work arrays of a step (not carried)
    S: np.ndarray = field(default=None)
    C: np.ndarray = field(default=None)
    grad_rho: np.ndarray = field(default=None)
    lap_rho: np.ndarray = field(default=None)
    rho_lr: np.ndarray = field(default=None)  # long-range density rho~ (cohesion), recomputed each step
    drho_dh: np.ndarray = field(default=None)  # d rho_a / d h_a, for the Newton update of h
    zeta: np.ndarray = field(default=None)  # sum_b m_b dW/dH (r_ab, H_ab), for the cohesion grad-h term
    chi: np.ndarray = field(default=None)  # the grad-h term itself (a p/rho^2), per particle
    q_wall: np.ndarray = field(default=None)  # per particle: heat from the wall images (energy / time)
    p_wall: np.ndarray = field(default=None)  # per particle: short-range work of the wall images
    p_top: np.ndarray = field(default=None)  # per particle: work and conduction of the open top's images
    p_solid: np.ndarray = field(default=None)  # per child: its unbooked share of its pairs' pressure work
    friction: np.ndarray = field(default=None)  # per particle: sum of its pairs' friction rates (1/time)
    friction_fluid: np.ndarray = field(default=None)  # the same over its pairs with fluid particles only
    pairs: np.ndarray = field(default=None)
    body: np.ndarray = field(default=None)  # rigid body of a child particle (-1: not a child)
    ref: np.ndarray = field(default=None)  # (3, N) a child's offset from its body's centre in the body frame
    n: int = 0

    @classmethod
    def from_arrays(cls, pos, m, rho, T, h, vel=None, kind=None) -> "State":
        """A state from host arrays: pos (and vel) of shape (N, d), d = 1, 2 or 3."""
        pos = np.atleast_2d(np.asarray(pos, dtype=np.float64))
        n, d = pos.shape
        p3 = np.zeros((3, n))
        p3[:d] = pos.T
        v3 = np.zeros((3, n))
        if vel is not None:
            v3[:d] = np.asarray(vel, dtype=np.float64).reshape(n, d).T
        full = lambda x: np.broadcast_to(np.asarray(x, np.float64), (n,)).copy()  # noqa: E731
        st = cls(
            pos=p3,
            vel=v3,
            rho=full(rho),
            u=np.zeros(n),
            T=full(T),
            h=full(h),
            m=full(m),
            kind=np.full(n, KIND_FLUID, np.int32) if kind is None else np.asarray(kind, np.int32).copy(),
            pid=np.arange(n, dtype=np.int64),
            n=n,
        )
        st.allocate_work()
        return st

    def allocate_work(self) -> None:
        n = self.pos.shape[1]
        self.acc = np.zeros((3, n)) if self.acc is None else self.acc
        self.body = np.full(n, -1, np.int64) if self.body is None else self.body
        self.ref = np.zeros((3, n)) if self.ref is None else self.ref
        self.dudt = np.zeros(n) if self.dudt is None else self.dudt
        self.e = np.zeros(n) if self.e is None else self.e
        self.dedt = np.zeros(n) if self.dedt is None else self.dedt
        self.S = np.zeros((6, n))
        self.C = np.zeros((6, n))
        self.grad_rho = np.zeros((3, n))
        self.lap_rho = np.zeros(n)
        self.rho_lr = np.zeros(n)
        self.drho_dh = np.zeros(n)
        self.zeta = np.zeros(n)
        self.chi = np.zeros(n)
        self.q_wall = np.zeros(n)
        self.p_wall = np.zeros(n)
        self.p_top = np.zeros(n)
        self.p_solid = np.zeros(n)
        self.friction = np.zeros(n)
        self.friction_fluid = np.zeros(n)
        self.pairs = np.zeros(n, np.int64)

    def cast(self, dtype) -> None:
        """Every floating-point per-particle array in ``dtype`` (numerics.precision: float32 halves
        the memory and the bandwidth of the passes; the pair sums still run in float64 registers)."""
        for name in PERSISTENT + WORK:
            arr = getattr(self, name)
            if arr is not None and arr.dtype.kind == "f" and arr.dtype != dtype:
                setattr(self, name, np.ascontiguousarray(arr, dtype))

    @property
    def capacity(self) -> int:
        return self.pos.shape[1]

    def reserve(self, capacity: int) -> None:
        """Grow every per-particle array to ``capacity`` particles, the live ones kept."""
        if capacity <= self.capacity:
            return
        for name in PERSISTENT + WORK + ("pairs",):
            old = getattr(self, name)
            new = np.zeros(old.shape[:-1] + (capacity,), old.dtype)
            new[..., : self.n] = old[..., : self.n]
            setattr(self, name, new)

    def keep(self, mask: np.ndarray) -> None:
        """Drop the live particles where ``mask`` is False, keeping the order of the rest
        (compaction: live particles stay in [0, n)).  Every per-particle array is compacted, so
        quantities of the last evaluation (rho, rho~, the rates) stay with their particles."""
        n = self.n
        idx = np.flatnonzero(mask[:n])
        k = idx.size
        for name in PERSISTENT + WORK:
            arr = getattr(self, name)
            if arr is None:
                continue
            if arr.ndim == 1:
                arr[:k] = arr[:n][idx]
            else:
                arr[:, :k] = arr[:, :n][:, idx]
        self.n = k

    def append(self, src: int, pos: np.ndarray, pid: int) -> None:
        """Add one particle at ``pos`` with every quantity of live particle ``src`` (the open
        top's inflow: a zero-gradient copy of the particle below it)."""
        if self.n >= self.capacity:
            self.reserve(max(self.capacity + 16, int(1.25 * self.capacity)))
        k = self.n
        for name in PERSISTENT + WORK:
            arr = getattr(self, name)
            if arr is None:
                continue
            arr[..., k] = arr[..., src]
        self.pos[:, k] = pos
        self.pid[k] = pid
        self.n = k + 1

    def momentum_scale(self) -> float:
        """sum m |v|: the scale against which a change of total momentum is judged."""
        n = self.n
        return float(np.sum(self.m[:n] * np.sqrt(np.sum(self.vel[:, :n] ** 2, axis=0))))

    def permute(self, order: np.ndarray) -> None:
        """Reorder the live particles: new particle i is old particle order[i]."""
        n = self.n
        for name in PERSISTENT:
            arr = getattr(self, name)
            if arr.ndim == 1:
                arr[:n] = arr[:n][order]
            else:
                arr[:, :n] = arr[:, :n][:, order]

    # ---- totals ----------------------------------------------------------------------
    def totals(self) -> dict:
        """Mass, momentum and energy of the box (buffer particles above an open top are outside)."""
        n = self.n
        box = self.kind[:n] != KIND_BUFFER
        fluid = self.kind[:n] == KIND_FLUID  # the kinetic energy of rigid children is their body's
        m = self.m[:n][box]
        mf = self.m[:n][fluid]
        v = self.vel[:, :n][:, fluid]
        ke = 0.5 * float(np.sum(mf * np.sum(v * v, axis=0)))
        ie = float(np.sum(m * self.u[:n][box]))
        return {
            "mass": float(m.sum()),
            "momentum": (v * mf).sum(axis=1),
            "kinetic_energy": ke,
            "internal_energy": ie,
            "total_energy": ke + ie,
        }
