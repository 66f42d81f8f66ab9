"""Van der Waals equation of state, per particle (docs/model.md §2–3; Nugent & Posch 2000).

    p   = p_r - alpha rho^2,   p_r = rho kbar T / (1 - beta rho)    (repulsive part: short range)
    u   = c_v T - alpha rho                                          (mean-field internal energy)

The repulsive part acts through the kernel with h, the cohesive part -alpha rho^2 through the
long-range kernel with H (see :mod:`coffeering.physics.pairs`).
"""


def vdw_pressure_repulsive(rho, T, beta, kbar):
    """p_r = rho kbar T / (1 - beta rho)."""
    return rho * kbar * T / (1.0 - beta * rho)


def vdw_pressure(rho, T, alpha, beta, kbar):
    """Full vdW pressure p_r - alpha rho^2."""
    return vdw_pressure_repulsive(rho, T, beta, kbar) - alpha * rho * rho


def vdw_temperature(u, rho, alpha, cv):
    """T from u = c_v T - alpha rho."""
    return (u + alpha * rho) / cv


def vdw_internal_energy(T, rho, alpha, cv):
    """u = c_v T - alpha rho."""
    return cv * T - alpha * rho


def vdw_sound_speed_bound(rho, T, beta, kbar, cv):
    """Upper bound of the adiabatic sound speed used for the acoustic step limit.

    c^2 = kbar T (1 + kbar/c_v) / (1 - beta rho)^2 - 2 alpha rho; the cohesive term only lowers
    it (and makes it negative in the spinodal), so the repulsive part alone bounds the signal
    speed everywhere, liquid, vapour and interface alike.
    """
    x = 1.0 - beta * rho
    return (kbar * T * (1.0 + kbar / cv)) ** 0.5 / x


def vdw_vapour_density(p, T, alpha, beta, kbar):
    """The vapour-branch density at pressure p and temperature T: the root of p(rho, T) = p below
    the vapour spinodal, by bisection (60 halvings: round-off).

    The spinodal is the smaller root of dp/drho = 0, i.e. of g(rho) = 2 alpha rho (1 - beta rho)^2
    = kbar T; g rises on [0, rho_c = 1/(3 beta)] to g(rho_c) = kbar T_c, so it is bracketed
    there.  At or above T_c the whole (0, 1/beta) is one branch.  A p above the branch's largest
    pressure returns the spinodal density."""
    rho_c = 1.0 / (3.0 * beta)
    top = 0.999999 / beta
    if 2.0 * alpha * rho_c * (1.0 - beta * rho_c) ** 2 > kbar * T:
        a = 0.0
        b = rho_c
        for _ in range(60):
            mid = 0.5 * (a + b)
            if 2.0 * alpha * mid * (1.0 - beta * mid) ** 2 < kbar * T:
                a = mid
            else:
                b = mid
        top = a
    lo = 0.0
    for _ in range(60):
        mid = 0.5 * (lo + top)
        if vdw_pressure(mid, T, alpha, beta, kbar) < p:
            lo = mid
        else:
            top = mid
    return 0.5 * (lo + top)
