"""The hyperbolic kernel of Yang, Liu & Peng (2014), support 2h (docs/model.md §3).

    W(q) = sigma_d / h^d * { q^3 - 6 q + 6    0 <= q < 1
                           { (2 - q)^3        1 <= q < 2
                           { 0                q >= 2,       q = r / h

with sigma_1 = 1/7, sigma_2 = 1/(3 pi), sigma_3 = 15/(62 pi).  Its second derivative is
non-negative on [0, 2), which removes the tensile (pairing) instability at the interface,
and its slope at q -> 0 is -6 sigma_d / h^(d+1), not zero.
"""

import math


def kernel_hyperbolic_sigma(h, dim):
    """Normalisation sigma_d / h^d."""
    if dim == 1:
        return 1.0 / (7.0 * h)
    if dim == 2:
        return 1.0 / (3.0 * math.pi * h * h)
    return 15.0 / (62.0 * math.pi * h * h * h)


def kernel_hyperbolic_w(r, h, dim):
    """W(r, h)."""
    q = r / h
    if q < 1.0:
        f = q * q * q - 6.0 * q + 6.0
    elif q < 2.0:
        s = 2.0 - q
        f = s * s * s
    else:
        return 0.0
    return kernel_hyperbolic_sigma(h, dim) * f


def kernel_hyperbolic_dwdr(r, h, dim):
    """dW/dr at (r, h); the gradient is grad_a W_ab = dW/dr * (x_a - x_b) / r."""
    q = r / h
    if q < 1.0:
        f = 3.0 * q * q - 6.0
    elif q < 2.0:
        s = 2.0 - q
        f = -3.0 * s * s
    else:
        return 0.0
    return kernel_hyperbolic_sigma(h, dim) * f / h


def kernel_hyperbolic_w_dwdr(r, h, dim):
    """(W, dW/dr) together, sharing q and the normalisation."""
    q = r / h
    if q >= 2.0:
        return 0.0, 0.0
    sig = kernel_hyperbolic_sigma(h, dim)
    if q < 1.0:
        return sig * (q * q * q - 6.0 * q + 6.0), sig * (3.0 * q * q - 6.0) / h
    s = 2.0 - q
    return sig * s * s * s, -3.0 * sig * s * s / h


def kernel_hyperbolic_dwdh(r, h, dim):
    """dW/dh at fixed r: W = sigma_d h^-d w(r/h) gives dW/dh = -(d W + r dW/dr) / h."""
    w, dw = kernel_hyperbolic_w_dwdr(r, h, dim)
    return -(dim * w + r * dw) / h
