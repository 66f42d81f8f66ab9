"""Lattices, the mass that makes a lattice's SPH density exact, and the factor that makes its
pair Laplacians exact (laplacian_norm)."""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np

from ..physics.kernels import kernel_hyperbolic_dwdr, kernel_hyperbolic_w


def lattice_points(lo, hi, counts) -> np.ndarray:
    """Cell-centred points of a regular lattice on the box [lo, hi), ``counts`` per axis."""
    axes = [lo[d] + (np.arange(counts[d]) + 0.5) * (hi[d] - lo[d]) / counts[d] for d in range(len(counts))]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in mesh], axis=1)


def lattice_kernel_sum(dim: int, eps_k: float) -> float:
    """sum over a unit square/cubic lattice of W(r, h = eps_k), i.e. rho dx^d / m on the lattice.

    With h = eps_k (m/rho)^(1/d), a lattice of spacing dx and mass m has SPH density
    m S / dx^d: setting m = rho_l dx^d / S starts the liquid exactly at rho_l.
    """
    h = eps_k
    n = int(math.ceil(2 * h)) + 1
    s = 0.0
    for idx in itertools.product(range(-n, n + 1), repeat=dim):
        r = math.sqrt(sum(i * i for i in idx))
        s += kernel_hyperbolic_w(r, h, dim)
    return s


def laplacian_norm(dim: int, eps_k: float, eps: float) -> float:
    """The factor that makes the pair sums of viscosity and conduction (physics.pairs.viscous_pair,
    heat_flux_cleary) exact in the bulk of the liquid's lattice at rest.

    Both sums act as (coefficient / (rho_a rho_b)) sum_b m_b F_ab (...), F_ab = -x_ab.grad W /
    (r^2 + eps h^2); their continuum limit needs the second moment sum_b V_b F_ab r_ab^2 = d.  On
    the unit square/cubic lattice (dx = m = 1) at rest, where h = eps_k (m / rho)^(1/d) and the
    SPH density rho = S = sum_b W(r_b, h) (a fixed point), the force (or heat) per unit volume of
    a field with curvature is (1 / S^2) M times its continuum value, M = (1/d) sum_{b != a} F r^2:
    S > 1 because the hyperbolic kernel's self term W(0) is large, and M < 1 from the lattice
    sampling and the eps guard.  At eps_k = 1.8, eps = 0.01: S = 1.026, M = 0.971, factor 1.084
    (2D); S = 1.012, M = 0.985, factor 1.040 (3D).  Measured: the 2D validation disc's drag
    scaled as the viscosity (-10.6 % of the reference with the bare sums, -3.8 % with the
    viscosity raised by this factor, validation/particles.run_flow at D/dx 10).  The sums' moment
    is the same in the disordered flow about the disc as on the lattice (0.947 and 0.948 with
    V_b = m/rho_b), so one factor serves the bulk of both phases (h/dx is the same in each)."""
    h, radii, S = _lattice_at_rest(dim, eps_k)
    M = sum(-r * kernel_hyperbolic_dwdr(r, h, dim) * r * r / (r * r + eps * h * h) for r in radii if r > 0) / dim
    return S * S / M


@functools.lru_cache(maxsize=None)
def friction_norm(dim: int, eps_k: float, eps: float) -> float:
    """K = gamma rho h^2 / eta on the liquid's lattice at rest: gamma = sum_b (d + 3) c_ab, the
    bound of a particle's pair friction rate (physics.pairs.viscous_coefficient, which the rates
    pass sums with the no-slip factor beside rigid bodies), and rho h^2 / eta the viscous step
    limit's length.  The friction limit dt <= C K / gamma (C = numerics.viscous_safety) is then
    the viscous limit C rho h^2 / eta in the bulk of either phase, and tightens where a
    particle's friction is stronger than the bulk's (integration.step_limit_particle).  In lattice
    units (dx = m = 1, rho = S): K = (d + 3) h^2 sum_b F_ab / S, F_ab = -r dW/dr / (r^2 + eps h^2);
    12.5 in 2D at eps_k = 1.8, eps = 0.01."""
    h, radii, S = _lattice_at_rest(dim, eps_k)
    F = sum(_friction_weight(r, h, dim, eps) for r in radii if r > 0)
    return (dim + 3) * h * h * F / S


@functools.lru_cache(maxsize=None)
def friction_mode_ratio(dim: int, eps_k: float, eps: float) -> float:
    """xi = lambda_max / gamma on the liquid's lattice at rest: the relaxation rate of the fastest
    velocity mode of the pairwise viscous friction (physics.pairs.viscous_pair) over gamma, a
    particle's sum of pair friction rates (friction_norm).  A mode of wave vector k relaxes at the
    largest eigenvalue of A(k) = sum_b c_b (1 - cos k.r_b) (I + (d + 2) e_b e_b^T), gamma =
    (d + 3) sum_b c_b; the largest over k (a grid on [0, pi]^d, refined about its best point).
    0.845 in 2D (k = (0, pi): rows moving against each other) and 0.581 in 3D at eps_k = 1.8,
    eps = 0.01.  The step (kick, drift, kick with the rates at the predicted velocity) damps a
    friction mode of rate lambda stably only while lambda dt < 1, so the fluid's friction limit
    is dt <= C / (xi gamma_f,a), gamma_f,a a particle's sum over its pairs with fluid particles
    (integration.step_limit_particle, numerics.friction_safety)."""
    h, _, _ = _lattice_at_rest(dim, eps_k)
    offs = np.array([o for o in _lattice_offsets(dim, eps_k) if any(o)], dtype=float)
    r = np.linalg.norm(offs, axis=1)
    F = np.array([_friction_weight(x, h, dim, eps) for x in r])
    keep = F > 0.0
    offs, r, F = offs[keep], r[keep], F[keep]
    e = offs / r[:, None]
    gamma = (dim + 3) * F.sum()

    def largest(ks):
        w = (1.0 - np.cos(ks @ offs.T)) * F  # (nk, nb)
        A = (dim + 2) * np.einsum("kb,bi,bj->kij", w, e, e) + w.sum(axis=1)[:, None, None] * np.eye(dim)
        lam = np.linalg.eigvalsh(A)[:, -1]
        i = int(np.argmax(lam))
        return float(lam[i]), ks[i]

    grid = np.linspace(0.0, math.pi, 17)
    best, k = largest(np.array(list(itertools.product(grid, repeat=dim))))
    step = grid[1]
    for _ in range(12):  # refine about the best point (the 3D maximum lies between grid points)
        local = np.linspace(-step, step, 5)
        ks = np.clip(k + np.array(list(itertools.product(local, repeat=dim))), 0.0, math.pi)
        best, k = max((best, k), largest(ks), key=lambda x: x[0])
        step *= 0.5
    return best / gamma


def _friction_weight(r: float, h: float, dim: int, eps: float) -> float:
    """F = -r dW/dr / (r^2 + eps h^2), the pair friction's weight (physics.pairs.viscous_coefficient)
    at distance r on the lattice."""
    return -r * kernel_hyperbolic_dwdr(r, h, dim) / (r * r + eps * h * h)


def _lattice_offsets(dim: int, eps_k: float) -> list:
    """The unit lattice's offsets (the origin included) out past the kernel's support 2 h, h <= eps_k."""
    n = int(math.ceil(2 * eps_k)) + 1
    return list(itertools.product(range(-n, n + 1), repeat=dim))


def _lattice_at_rest(dim: int, eps_k: float) -> tuple:
    """The unit square/cubic lattice at its fixed point h = eps_k S^(-1/d), S = sum_b W(r_b, h)
    (the SPH density of unit masses): (h, the radii of its offsets, S)."""
    h = eps_k
    radii = [math.sqrt(sum(i * i for i in idx)) for idx in _lattice_offsets(dim, eps_k)]
    for _ in range(100):
        S = sum(kernel_hyperbolic_w(r, h, dim) for r in radii)
        h_next = eps_k * S ** (-1.0 / dim)
        if abs(h_next - h) <= 1e-15 * h:
            break
        h = h_next
    S = sum(kernel_hyperbolic_w(r, h, dim) for r in radii)
    return h, radii, S
