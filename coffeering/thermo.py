"""Van der Waals thermodynamics of the coffeering fluid (docs/model.md §2–3).

All quantities are dimensionless (docs/model.md §2 gives the scales).  The fluid is

    p(rho, T) = rho kbar T / (1 - beta rho) - alpha rho^2       (van der Waals)
    u(rho, T) = c_v T - alpha rho                               (mean-field energy)

This module is the host-side reference used to set up cases, to print ``coffeering eos`` and
to judge the coexistence validation.  The SPH kernels use the scalar functions of
:mod:`coffeering.physics.eos`; both follow the same formulas and the tests compare them.

The binodal (liquid–vapour coexistence) is found by the Maxwell construction, written as the
equality of pressure and chemical potential of the two phases.  It is solved by nested
bisection on the vapour density in log space, which is monotone (d(mu_l - mu_v) =
dp (1/rho_l - 1/rho_v) < 0 along the branches) and therefore robust from 0.3 T_c, where the
vapour density is ~1e-6 of the liquid's, up to 0.99 T_c, where the two meet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["VdWFluid", "Binodal", "STUDY_FLUID"]


@dataclass(frozen=True)
class Binodal:
    """Coexisting states at one temperature (Maxwell construction)."""

    T: float
    rho_l: float
    rho_v: float
    p_sat: float
    latent_heat: float  # enthalpy of vaporisation per unit mass, h_v - h_l


@dataclass(frozen=True)
class VdWFluid:
    """A van der Waals fluid: attraction ``alpha``, co-volume ``beta``, gas constant ``kbar``
    and heat capacity at constant volume ``cv`` (per unit mass)."""

    alpha: float
    beta: float
    kbar: float
    cv: float

    # ---- critical point -------------------------------------------------------------
    @property
    def T_c(self) -> float:
        return 8.0 * self.alpha / (27.0 * self.kbar * self.beta)

    @property
    def rho_c(self) -> float:
        return 1.0 / (3.0 * self.beta)

    @property
    def p_c(self) -> float:
        return self.alpha / (27.0 * self.beta**2)

    # ---- equation of state ----------------------------------------------------------
    def pressure(self, rho, T):
        return rho * self.kbar * T / (1.0 - self.beta * rho) - self.alpha * rho**2

    def pressure_repulsive(self, rho, T):
        return rho * self.kbar * T / (1.0 - self.beta * rho)

    def dp_drho_T(self, rho, T):
        return self.kbar * T / (1.0 - self.beta * rho) ** 2 - 2.0 * self.alpha * rho

    def internal_energy(self, rho, T):
        return self.cv * T - self.alpha * rho

    def temperature(self, rho, u):
        return (u + self.alpha * rho) / self.cv

    def sound_speed(self, rho, T):
        """Adiabatic sound speed sqrt((dp/drho)_s); NaN inside the spinodal where c^2 < 0.

        (dp/drho)_s = kbar T (1 + kbar/c_v) / (1 - beta rho)^2 - 2 alpha rho, from
        (dp/drho)_T + (dp/dT)_rho (dT/drho)_s with c_v dT = p_r / rho^2 drho.
        """
        c2 = self.kbar * T * (1.0 + self.kbar / self.cv) / (1.0 - self.beta * rho) ** 2 - 2.0 * self.alpha * rho
        return math.sqrt(c2) if c2 > 0 else float("nan")

    def sound_speed_isothermal(self, rho, T):
        c2 = self.dp_drho_T(rho, T)
        return math.sqrt(c2) if c2 > 0 else float("nan")

    def chemical_potential(self, rho, T):
        """Chemical potential per unit mass, up to a function of T alone (which cancels in
        the Maxwell construction): mu = kbar T [ln(rho/(1-beta rho)) + 1/(1-beta rho)] - 2 alpha rho."""
        x = 1.0 - self.beta * rho
        return self.kbar * T * (math.log(rho / x) + 1.0 / x) - 2.0 * self.alpha * rho

    # ---- spinodal and binodal -------------------------------------------------------
    def spinodal(self, T: float) -> tuple[float, float]:
        """Densities where (dp/drho)_T = 0, vapour side and liquid side (T < T_c)."""
        self._check_subcritical(T)
        # kbar T = 2 alpha rho (1 - beta rho)^2 ; the right side rises on (0, rho_c), falls on (rho_c, 1/beta)
        g = lambda r: 2.0 * self.alpha * r * (1.0 - self.beta * r) ** 2 - self.kbar * T  # noqa: E731
        return _bisect(g, 0.0, self.rho_c), _bisect(lambda r: -g(r), self.rho_c, 1.0 / self.beta)

    def liquid_density_at_pressure(self, p: float, T: float) -> float:
        """The liquid-branch root of p(rho, T) = p (p above the liquid spinodal pressure)."""
        _, rs_l = self.spinodal(T)
        if p <= self.pressure(rs_l, T):
            return rs_l  # at (or, by round-off, just below) the spinodal pressure
        hi = 1.0 / self.beta * (1.0 - 1e-15)
        return _bisect(lambda r: self.pressure(r, T) - p, rs_l, hi)

    def binodal(self, T: float) -> Binodal:
        """Coexisting liquid and vapour at temperature T by the Maxwell construction.

        Valid for 0 < T < T_c; tested from 0.3 T_c to 0.99 T_c.
        """
        self._check_subcritical(T)
        rs_v, rs_l = self.spinodal(T)
        p_floor = 0.0  # the coexistence pressure is positive; below zero the liquid root is absent

        def mismatch(log_rv: float) -> float:
            rv = math.exp(log_rv)
            p = self.pressure(rv, T)
            rl = self.liquid_density_at_pressure(max(p, p_floor), T)
            return self.chemical_potential(rl, T) - self.chemical_potential(rv, T)

        # The vapour branch is searched where a liquid root of the same pressure exists: above
        # the liquid spinodal's pressure when that is positive (near T_c), else from p ~ 0.
        p_spin_l = self.pressure(rs_l, T)
        if p_spin_l > 0.0:
            lo = math.log(_bisect(lambda r: self.pressure(r, T) - p_spin_l, 0.0, rs_v))
        else:
            lo = math.log(rs_v) - 60.0  # vapour density ~1e-26 of the spinodal's: below any binodal
        hi = math.log(rs_v)
        log_rv = _bisect(lambda x: -mismatch(x), lo, hi)
        rho_v = math.exp(log_rv)
        p_sat = self.pressure(rho_v, T)
        rho_l = self.liquid_density_at_pressure(p_sat, T)
        latent = self.alpha * (rho_l - rho_v) + p_sat * (1.0 / rho_v - 1.0 / rho_l)
        return Binodal(T=T, rho_l=rho_l, rho_v=rho_v, p_sat=p_sat, latent_heat=latent)

    def _check_subcritical(self, T: float) -> None:
        if not (0.0 < T < self.T_c):
            raise ValueError(f"temperature {T:g} is not below the critical temperature {self.T_c:.6g}")

    def summary(self, T: float) -> dict:
        """Everything ``coffeering eos`` prints, as plain numbers."""
        out = {
            "fluid": {"alpha": self.alpha, "beta": self.beta, "kbar": self.kbar, "cv": self.cv},
            "critical": {"T_c": self.T_c, "rho_c": self.rho_c, "p_c": self.p_c},
            "T": T,
            "T_over_Tc": T / self.T_c,
        }
        if T < self.T_c:
            b = self.binodal(T)
            rs_v, rs_l = self.spinodal(T)
            out["binodal"] = {
                "rho_l": b.rho_l,
                "rho_v": b.rho_v,
                "ratio_l_over_v": b.rho_l / b.rho_v,
                "p_sat": b.p_sat,
                "latent_heat": b.latent_heat,
                "spinodal_rho_v": rs_v,
                "spinodal_rho_l": rs_l,
                "sound_speed_liquid": self.sound_speed(b.rho_l, T),
                "sound_speed_liquid_isothermal": self.sound_speed_isothermal(b.rho_l, T),
                "sound_speed_vapour": self.sound_speed(b.rho_v, T),
                "u_liquid": self.internal_energy(b.rho_l, T),
                "u_vapour": self.internal_energy(b.rho_v, T),
            }
        return out


def _bisect(f, lo: float, hi: float, iters: int = 200) -> float:
    """Root of f on [lo, hi] with f(lo) < 0 < f(hi) (or the reverse): plain bisection to the
    last bit, because the branches it is used on are monotone but steep."""
    flo = f(lo)
    fhi = f(hi)
    if flo == 0.0:
        return lo
    if fhi == 0.0:
        return hi
    if (flo > 0) == (fhi > 0):
        raise ValueError("root not bracketed")
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        fm = f(mid)
        if fm == 0.0:
            return mid
        if (fm > 0) == (flo > 0):
            lo, flo = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


#: The study's fluid (docs/model.md §2) with the default c_v = d/2 kbar for d = 2 and 3.
def study_fluid(dim: int = 2) -> VdWFluid:
    kbar = 32846.97509
    return VdWFluid(alpha=74379.1386, beta=0.583371015, kbar=kbar, cv=0.5 * dim * kbar)


STUDY_FLUID = study_fluid(2)
