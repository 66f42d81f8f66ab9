"""Lattices and the mass that makes a lattice's SPH density exact."""

from __future__ import annotations

import itertools
import math

import numpy as np

from ..physics.kernels import kernel_hyperbolic_w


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
