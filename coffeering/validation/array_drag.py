"""Reference drag of a periodic array of discs (2D) or spheres (3D), Stokes and Oseen.

The flow_past_sphere validation compares the SPH drag on a body in a periodic box with the drag
of the periodic array it stands for.  Hasimoto (1959) gives the Stokes drag of the array; this
module checks that formula independently and supplies the first effect of inertia in the array:

* regularised-Stokeslet immersed boundary on a periodic FFT grid: point forces on the body's
  surface (Gaussian-spread, width one grid spacing), the flow they drive solved spectrally,
  the forces chosen so that the velocity vanishes at the surface points; the mean flow U is the
  zero mode, i.e. the velocity averaged over the whole cell (the body's interior at rest), which
  is the U of Hasimoto's formula (Sangani & Acrivos 1982 define it the same way): with the
  fluid-only mean velocity instead the 2D array's drag coefficient is 5 % lower at c = 0.049;
* Stokes: (mu k^2) u = P f;  Oseen (linearised about the mean flow): (mu k^2 + i rho U k_x) u = P f,
  P the divergence-free projection.

The regularisation makes the body look slightly larger; the error falls with the grid spacing.
In 2D (grids 256, 512, extrapolated) the Stokes drag agrees with Hasimoto's to 0.1 %.  The
Oseen/Stokes ratio converges much faster than either and is what the validation multiplies into
Hasimoto's drag: at Re = 1 it is 1.012 (2D, c = 0.049) and 1.011 (3D, c = 0.0082), far below the
isolated sphere's Oseen factor 1 + 3 Re/16 = 1.19: the periodic images screen the Oseen wake.
"""

from __future__ import annotations

import math

import numpy as np


def surface_points(dim: int, a: float, spacing: float) -> np.ndarray:
    if dim == 2:
        M = max(8, int(round(2 * math.pi * a / spacing)))
        th = 2 * math.pi * np.arange(M) / M
        return np.stack([a * np.cos(th), a * np.sin(th)], axis=1)
    M = max(20, int(round(4 * math.pi * a * a / spacing**2)))
    i = np.arange(M) + 0.5
    phi = np.arccos(1 - 2 * i / M)
    th = math.pi * (1 + 5**0.5) * i
    return a * np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], axis=1)


def array_drag(dim: int, L: float, a: float, N: int, rho_u: float, mu: float = 1.0) -> float:
    """Drag per body over mu U (U = 1 the cell-averaged velocity along x); rho_u = rho U (0: Stokes)."""
    h = L / N
    sig = h
    k1 = 2 * np.pi * np.fft.fftfreq(N, d=h)
    K = np.meshgrid(*([k1] * dim), indexing="ij")
    k2 = sum(k * k for k in K)
    k2[(0,) * dim] = 1.0
    g2 = np.exp(-k2 * sig * sig)  # spread and interpolate: the Gaussian twice
    den = mu * k2 + 1j * rho_u * K[0]
    V = L**dim
    G = np.empty((dim, dim) + (N,) * dim)
    for j in range(dim):  # unit force along j
        kj = K[j] / k2
        for i in range(dim):
            uh = g2 * ((1.0 if i == j else 0.0) - K[i] * kj) / den
            uh[(0,) * dim] = 0.0
            G[i, j] = np.real(np.fft.ifftn(uh)) * N**dim / V
    X = surface_points(dim, a, h)
    M = X.shape[0]
    D = (X[:, None, :] - X[None, :, :]) % L / h  # grid coordinates of the separations
    i0 = np.floor(D).astype(np.int64)
    t = D - i0
    A = np.zeros((dim * M, dim * M))
    corners = np.array(np.meshgrid(*([[0, 1]] * dim), indexing="ij")).reshape(dim, -1).T
    for i in range(dim):
        for j in range(dim):
            acc = np.zeros((M, M))
            for c in corners:
                w = np.ones((M, M))
                idx = []
                for d in range(dim):
                    w = w * (t[..., d] if c[d] else 1.0 - t[..., d])
                    idx.append((i0[..., d] + c[d]) % N)
                acc += w * G[i, j][tuple(idx)]
            A[i * M : (i + 1) * M, j * M : (j + 1) * M] = acc
    rhs = np.zeros(dim * M)
    rhs[:M] = -1.0  # U + sum_j G F_j = 0 at the surface, U = 1 along x
    F = np.linalg.solve(A, rhs)
    return float(-F[:M].sum()) / mu


def hasimoto(dim: int, L: float, a: float) -> float:
    if dim == 2:
        c = math.pi * a * a / L**2
        return 4 * math.pi / (-0.5 * math.log(c) - 0.738 + c - 0.887 * c * c)
    c = 4 / 3 * math.pi * a**3 / L**3
    return 6 * math.pi * a / (1 - 1.7601 * c ** (1 / 3) + c - 1.5593 * c * c)


def oseen_factor(dim: int, L: float, diameter: float, re: float, grids=None) -> float:
    """Drag of the periodic array at Reynolds number re (rho U D / mu, U the cell average) over
    its Stokes drag, from the Oseen and Stokes solutions on the same grid (the finer of two)."""
    if re <= 0:
        return 1.0
    N = (grids or ((256,) if dim == 2 else (48,)))[-1]
    a = 0.5 * diameter
    return array_drag(dim, L, a, N, re / diameter) / array_drag(dim, L, a, N, 0.0)
