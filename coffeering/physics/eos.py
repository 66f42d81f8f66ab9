"""Van der Waals equation of state, per particle (MODEL.md §2–3; Nugent & Posch 2000).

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
