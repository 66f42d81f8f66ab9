"""What the builders and the size estimate (cases/size.py) both compute from a case before any
particle exists: the initial densities, the particle mass, the vapour's lattice spacing and the
cap of a sessile drop."""

from __future__ import annotations

import math

from ..errors import ConfigError
from .lattice import lattice_kernel_sum


def resolve_densities(case) -> dict:
    """Initial liquid and vapour densities and the temperature, from the case's choices."""
    f = case.vdw()
    T = case.initial.temperature
    try:
        b = f.binodal(T)
    except (ArithmeticError, ValueError) as exc:  # numbers so extreme the Maxwell construction fails
        raise ConfigError(
            f"initial.temperature {T:g}: no liquid-vapour coexistence can be computed with this fluid "
            f"(fluid.alpha {case.fluid.alpha:g}, fluid.beta {case.fluid.beta:g}, fluid.kbar "
            f"{case.fluid.kbar:g}: {exc})"
        ) from None
    rl = b.rho_l if case.initial.rho_liquid == "binodal" else float(case.initial.rho_liquid)
    vd = case.initial.vapour_density
    if vd == "binodal":
        rv = b.rho_v
    elif isinstance(vd, float):
        rv = vd
    else:
        rv = vd.ratio * rl
    if not rv < rl:
        raise ConfigError(f"initial.vapour_density: {rv:g} is not below the liquid density {rl:g}")
    return {"T": T, "rho_l": rl, "rho_v": rv, "binodal": b}


def particle_mass(case, rho_l: float) -> float:
    """The one mass of every fluid particle: the liquid lattice of spacing dx at SPH density rho_l."""
    dx = case.case.dx
    return rho_l * dx**case.dim / lattice_kernel_sum(case.dim, case.numerics.smoothing_factor)


def vapour_spacing(case, m: float, rho_v: float) -> float:
    """The vapour lattice's spacing: particles of mass m at the lattice's SPH density rho_v."""
    return (m * lattice_kernel_sum(case.dim, case.numerics.smoothing_factor) / rho_v) ** (1.0 / case.dim)


def cap_geometry(diameter: float, angle_deg: float) -> tuple[float, float]:
    """Radius R and centre height y_c of the cap cut by the wall at contact angle theta:
    y_c = -R cos(theta) (theta = 90: the centre on the wall)."""
    R = 0.5 * diameter
    return R, -R * math.cos(math.radians(angle_deg))
