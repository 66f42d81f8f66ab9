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


def kernel_hyperbolic_w(r, h, dim):
    """W(r, h)."""
    hinv = 1.0 / h
    return kernel_hyperbolic_parts(r * hinv, hinv, dim)[0]


def kernel_hyperbolic_dwdr(r, h, dim):
    """dW/dr at (r, h); the gradient is grad_a W_ab = dW/dr * (x_a - x_b) / r."""
    hinv = 1.0 / h
    return kernel_hyperbolic_parts(r * hinv, hinv, dim)[1] * hinv


def kernel_hyperbolic_parts(q, hinv, dim):
    """(W, h dW/dr) at q = r / h from 1/h: sigma_d h^-d times the shape w(q) and its slope w'(q)."""
    if q >= 2.0:
        return 0.0, 0.0
    sig = kernel_hyperbolic_norm(hinv, dim)
    if q < 1.0:
        return sig * (q * q * q - 6.0 * q + 6.0), sig * (3.0 * q * q - 6.0)
    s = 2.0 - q
    return sig * s * s * s, -3.0 * sig * s * s


def kernel_hyperbolic_w_dwdr(r, h, dim):
    """(W, dW/dr) together, sharing q and the normalisation."""
    hinv = 1.0 / h
    w, g = kernel_hyperbolic_parts(r * hinv, hinv, dim)
    return w, g * hinv


def kernel_hyperbolic_w_dwdh(r, h, dim):
    """(W, dW/dh) together at fixed r: W = sigma_d h^-d w(r/h) gives dW/dh = -(d W + r dW/dr) / h,
    with r dW/dr = q (h dW/dr)."""
    hinv = 1.0 / h
    q = r * hinv
    w, g = kernel_hyperbolic_parts(q, hinv, dim)
    return w, -(dim * w + q * g) * hinv


def kernel_hyperbolic_dwdh(r, h, dim):
    """dW/dh at fixed r: W = sigma_d h^-d w(r/h) gives dW/dh = -(d W + r dW/dr) / h."""
    return kernel_hyperbolic_w_dwdh(r, h, dim)[1]
