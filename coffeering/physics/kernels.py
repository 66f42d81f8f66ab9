"""The hyperbolic kernel of Yang, Liu & Peng (2014), support 2h (docs/model.md §3).

    W(q) = sigma_d / h^d * { q^3 - 6 q + 6    0 <= q < 1
                           { (2 - q)^3        1 <= q < 2
                           { 0                q >= 2,       q = r / h

with sigma_1 = 1/7, sigma_2 = 1/(3 pi), sigma_3 = 15/(62 pi).  Its second derivative is
non-negative on [0, 2), which removes the tensile (pairing) instability at the interface,
and its slope at q -> 0 is -6 sigma_d / h^(d+1), not zero.

Each evaluation divides once, for 1/h, and multiplies by it after: these run in the innermost
loop of every pair pass, where the up to five divisions each took before (with W and dW/dh
evaluated apart) cost 14-18 % of the density pass (docs/performance.md, 2026-12-25).
"""

import math

#: sigma_d of W, by dimension
KERNEL_NORM_1 = 1.0 / 7.0
KERNEL_NORM_2 = 1.0 / (3.0 * math.pi)
KERNEL_NORM_3 = 15.0 / (62.0 * math.pi)


def kernel_hyperbolic_norm(hinv, dim):
    """sigma_d / h^d from 1/h."""
    if dim == 1:
        return KERNEL_NORM_1 * hinv
    if dim == 2:
        return KERNEL_NORM_2 * hinv * hinv
    return KERNEL_NORM_3 * hinv * hinv * hinv


def kernel_hyperbolic_sigma(h, dim):
    """Normalisation sigma_d / h^d."""
    return kernel_hyperbolic_norm(1.0 / h, dim)


def kernel_hyperbolic_w(r, h, dim):
    """W(r, h)."""
    hinv = 1.0 / h
    q = r * hinv
    if q < 1.0:
        f = q * q * q - 6.0 * q + 6.0
    elif q < 2.0:
        s = 2.0 - q
        f = s * s * s
    else:
        return 0.0
    return kernel_hyperbolic_norm(hinv, dim) * f


def kernel_hyperbolic_dwdr(r, h, dim):
    """dW/dr at (r, h); the gradient is grad_a W_ab = dW/dr * (x_a - x_b) / r."""
    hinv = 1.0 / h
    q = r * hinv
    if q < 1.0:
        f = 3.0 * q * q - 6.0
    elif q < 2.0:
        s = 2.0 - q
        f = -3.0 * s * s
    else:
        return 0.0
    return kernel_hyperbolic_norm(hinv, dim) * f * hinv


def kernel_hyperbolic_w_dwdr(r, h, dim):
    """(W, dW/dr) together, sharing q and the normalisation."""
    hinv = 1.0 / h
    q = r * hinv
    if q >= 2.0:
        return 0.0, 0.0
    sig = kernel_hyperbolic_norm(hinv, dim)
    if q < 1.0:
        return sig * (q * q * q - 6.0 * q + 6.0), sig * (3.0 * q * q - 6.0) * hinv
    s = 2.0 - q
    return sig * s * s * s, -3.0 * sig * s * s * hinv


def kernel_hyperbolic_w_dwdh(r, h, dim):
    """(W, dW/dh) together at fixed r: W = sigma_d h^-d w(r/h) gives dW/dh = -(d W + r dW/dr) / h,
    with r dW/dr = sigma_d h^-d q w'(q)."""
    hinv = 1.0 / h
    q = r * hinv
    if q >= 2.0:
        return 0.0, 0.0
    sig = kernel_hyperbolic_norm(hinv, dim)
    if q < 1.0:
        w = sig * (q * q * q - 6.0 * q + 6.0)
        qdw = sig * q * (3.0 * q * q - 6.0)
    else:
        s = 2.0 - q
        w = sig * s * s * s
        qdw = -3.0 * sig * q * s * s
    return w, -(dim * w + qdw) * hinv


def kernel_hyperbolic_dwdh(r, h, dim):
    """dW/dh at fixed r: W = sigma_d h^-d w(r/h) gives dW/dh = -(d W + r dW/dr) / h."""
    return kernel_hyperbolic_w_dwdh(r, h, dim)[1]
