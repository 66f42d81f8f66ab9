"""The hyperbolic kernel against its definition: normalisation, gradient, support."""

import math

import numpy as np
import pytest
from numba import njit

from coffeering.physics.compile import compile_physics
from coffeering.physics.kernels import kernel_hyperbolic_dwdr, kernel_hyperbolic_w, kernel_hyperbolic_w_dwdr


def _gauss_legendre_integral(f, a, b, n=64, pieces=8):
    x, w = np.polynomial.legendre.leggauss(n)
    total = 0.0
    edges = np.linspace(a, b, pieces + 1)
    for lo, hi in zip(edges[:-1], edges[1:], strict=False):
        xm = 0.5 * (hi - lo) * x + 0.5 * (hi + lo)
        total += 0.5 * (hi - lo) * sum(wi * f(xi) for xi, wi in zip(xm, w, strict=True))
    return total


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("h", [0.37, 1.0, 2.5])
def test_kernel_integrates_to_one(dim, h):
    # radial quadrature with the kink at r = h and the cut at 2h on piece edges
    shell = {1: lambda r: 2.0, 2: lambda r: 2 * math.pi * r, 3: lambda r: 4 * math.pi * r * r}[dim]
    f = lambda r: kernel_hyperbolic_w(r, h, dim) * shell(r)  # noqa: E731
    integral = _gauss_legendre_integral(f, 0.0, h) + _gauss_legendre_integral(f, h, 2 * h)
    assert abs(integral - 1.0) < 1e-6


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_kernel_integrates_to_one_on_cartesian_grid(dim):
    # an independent check, summing W on a fine Cartesian grid (2nd-order accurate)
    h = 1.0
    dx = 0.02 if dim < 3 else 0.05
    ax = np.arange(-2 * h + dx / 2, 2 * h, dx)
    grids = np.meshgrid(*([ax] * dim), indexing="ij")
    r = np.sqrt(sum(g * g for g in grids))
    w = np.vectorize(lambda x: kernel_hyperbolic_w(x, h, dim))(r)
    assert abs(w.sum() * dx**dim - 1.0) < 5e-3


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_gradient_matches_finite_differences(dim):
    h = 0.8
    for r in np.linspace(0.01, 1.99 * h, 57):
        if abs(r - h) < 1e-3:
            continue
        eps = 1e-6
        fd = (kernel_hyperbolic_w(r + eps, h, dim) - kernel_hyperbolic_w(r - eps, h, dim)) / (2 * eps)
        an = kernel_hyperbolic_dwdr(r, h, dim)
        assert abs(fd - an) <= 1e-6 * max(1.0, abs(an))
        w, dw = kernel_hyperbolic_w_dwdr(r, h, dim)
        assert w == pytest.approx(kernel_hyperbolic_w(r, h, dim), rel=1e-14)
        assert dw == pytest.approx(an, rel=1e-14)


def test_kernel_shape():
    h = 1.3
    for dim in (1, 2, 3):
        # continuous with a continuous slope at q = 1, zero at and beyond 2h, slope -6 sigma/h at 0
        assert kernel_hyperbolic_w(h * (1 - 1e-12), h, dim) == pytest.approx(
            kernel_hyperbolic_w(h * (1 + 1e-12), h, dim)
        )
        assert kernel_hyperbolic_dwdr(h * (1 - 1e-12), h, dim) == pytest.approx(
            kernel_hyperbolic_dwdr(h * (1 + 1e-12), h, dim)
        )
        assert kernel_hyperbolic_w(2 * h, h, dim) == 0.0
        assert kernel_hyperbolic_dwdr(2.5 * h, h, dim) == 0.0
        sig = kernel_hyperbolic_w(0.0, h, dim) / 6.0
        assert kernel_hyperbolic_dwdr(0.0, h, dim) == pytest.approx(-6.0 * sig / h)
        # second derivative non-negative (the point of this kernel): slope rises with r
        rs = np.linspace(0, 2 * h, 200, endpoint=False)
        slopes = [kernel_hyperbolic_dwdr(r, h, dim) for r in rs]
        assert np.all(np.diff(slopes) >= -1e-12)


def test_compiled_equals_plain():
    phys = compile_physics(njit, "test")

    @njit
    def both(r, h, dim):
        return phys.kernel_hyperbolic_w(r, h, dim), phys.kernel_hyperbolic_dwdr(r, h, dim)

    for dim in (1, 2, 3):
        for r in (0.0, 0.3, 1.1, 1.9, 2.4):
            w, dw = both(r, 1.0, dim)
            assert w == kernel_hyperbolic_w(r, 1.0, dim)
            assert dw == kernel_hyperbolic_dwdr(r, 1.0, dim)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_h_derivative_matches_finite_differences(dim):
    from coffeering.physics.kernels import kernel_hyperbolic_dwdh, kernel_hyperbolic_w_dwdh

    for h in (0.5, 1.3):
        for r in np.linspace(0.0, 2.2 * h, 41):
            if abs(r - h) < 1e-3 or abs(r - 2 * h) < 1e-3:
                continue
            eps = 1e-7
            fd = (kernel_hyperbolic_w(r, h + eps, dim) - kernel_hyperbolic_w(r, h - eps, dim)) / (2 * eps)
            assert kernel_hyperbolic_dwdh(r, h, dim) == pytest.approx(fd, rel=1e-5, abs=1e-9)
            # the pair the density pass takes: the same W, and dW/dh = -(d W + r dW/dr) / h
            w, dwdh = kernel_hyperbolic_w_dwdh(r, h, dim)
            assert w == pytest.approx(kernel_hyperbolic_w(r, h, dim), rel=1e-14)
            ref = -(dim * w + r * kernel_hyperbolic_dwdr(r, h, dim)) / h
            assert dwdh == pytest.approx(ref, rel=1e-13, abs=1e-15)
