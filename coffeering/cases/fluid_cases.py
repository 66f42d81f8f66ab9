"""The periodic fluid cases: ``slab`` (a flat film in its vapour) and ``drop`` (a free drop).

Every fluid particle has the same mass m (docs/model.md §6).  The liquid sits on a square/cubic
lattice of spacing dx and m is chosen so that this lattice's SPH density is exactly rho_l
(:func:`lattice_kernel_sum`); the vapour sits on a lattice of spacing dx (rho_l/rho_v)^(1/d),
fitted to the box, so it starts at rho_v.  Every particle starts at rest at the initial
temperature.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from ..state import State
from .base import Built, Domain, register_case
from .geometry import particle_mass, resolve_densities, vapour_spacing
from .lattice import lattice_points


def disordered(case, points: np.ndarray, domain: Domain) -> np.ndarray:
    """The liquid's lattice points displaced by initial.disorder (uniform in +-disorder dx per axis,
    seeded by initial.disorder_seed), wrapped back into the box on its periodic axes; unchanged
    at disorder 0."""
    d = case.initial.disorder
    if d <= 0.0 or len(points) == 0:
        return points
    rng = np.random.default_rng(case.initial.disorder_seed)
    out = points + rng.uniform(-d, d, points.shape) * case.case.dx
    for ax in range(points.shape[1]):
        if domain.periodic[ax]:
            lo, L = float(domain.lo[ax]), float(domain.length[ax])
            out[:, ax] = lo + np.mod(out[:, ax] - lo, L)
    return out


def _finish(
    case,
    liquid: np.ndarray,
    vapour: np.ndarray,
    m: float,
    dens: dict,
    domain: Domain,
    s_v: float,
    v_vapour: float,
    extra: dict,
) -> Built:
    dim = case.dim
    liquid = disordered(case, liquid, domain)
    pos = np.concatenate([liquid, vapour], axis=0)
    eps = case.numerics.smoothing_factor
    h = np.concatenate([np.full(len(liquid), eps * case.case.dx), np.full(len(vapour), eps * s_v)])
    rho = np.concatenate([np.full(len(liquid), dens["rho_l"]), np.full(len(vapour), dens["rho_v"])])
    state = State.from_arrays(pos, m=m, rho=rho, T=dens["T"], h=h)
    info = {
        "n_particles": int(len(pos)),
        "n_liquid": int(len(liquid)),
        "n_vapour": int(len(vapour)),
        "mass": m,
        "dx": case.case.dx,
        "vapour_spacing": s_v,
        "rho_l": dens["rho_l"],
        "rho_v": dens["rho_v"],
        "rho_v_lattice": len(vapour) * m / v_vapour if v_vapour > 0 else 0.0,
        "T": dens["T"],
        "rho_l_binodal": dens["binodal"].rho_l,
        "rho_v_binodal": dens["binodal"].rho_v,
        "box": [float(x) for x in domain.length[:dim]],
        **extra,
    }
    return Built(state=state, domain=domain, info=info)


@register_case("slab")
def build_slab(case) -> Built:
    c = case.case
    dim = case.dim
    dens = resolve_densities(case)
    m = particle_mass(case, dens["rho_l"])
    dx = c.dx
    counts = [max(1, round(L / dx)) for L in c.box]
    nw = max(1, round(c.thickness / dx))
    if nw >= counts[-1]:
        raise ConfigError("case.thickness: the film fills the box")
    box = np.array([n * dx for n in counts], float)  # snapped to the liquid lattice
    domain = Domain.periodic_box(box, dim)
    w = nw * dx
    Ln = box[-1]
    z0 = 0.5 * (Ln - w)
    lo = np.zeros(dim)
    hi = box.copy()
    lo[-1], hi[-1] = z0, z0 + w
    liquid = lattice_points(lo, hi, counts[:-1] + [nw])
    s_v = vapour_spacing(case, m, dens["rho_v"])
    gap = Ln - w
    vcounts = [max(1, round(L / s_v)) for L in box[:-1]] + [max(1, round(gap / s_v))]
    vlo = np.zeros(dim)
    vhi = box.copy()
    vlo[-1], vhi[-1] = z0 + w, z0 + w + gap
    vapour = lattice_points(vlo, vhi, vcounts)
    vapour[:, -1] = np.mod(vapour[:, -1], Ln)  # the gap wraps through the periodic boundary
    s_eff = float(np.prod([(vhi[d] - vlo[d]) / vcounts[d] for d in range(dim)]) ** (1.0 / dim))
    v_vap = float(np.prod(box[:-1]) * gap)
    return _finish(
        case,
        liquid,
        vapour,
        m,
        dens,
        domain,
        s_eff,
        v_vap,
        {"film": [float(z0), float(z0 + w)], "normal_axis": dim - 1},
    )


@register_case("drop")
def build_drop(case) -> Built:
    c = case.case
    dim = case.dim
    dens = resolve_densities(case)
    m = particle_mass(case, dens["rho_l"])
    dx = c.dx
    nb = max(2, round(c.box_factor * c.diameter / dx))
    Lb = nb * dx
    box = np.full(dim, Lb)
    domain = Domain.periodic_box(box, dim)
    R = 0.5 * c.diameter
    centre = np.full(dim, 0.5 * Lb)
    # liquid: the box lattice restricted to the drop's bounding cube, then to the ball
    i0 = int(math.floor((centre[0] - R) / dx)) - 1
    i1 = int(math.ceil((centre[0] + R) / dx)) + 1
    k = i1 - i0
    cube = lattice_points(np.full(dim, i0 * dx), np.full(dim, i1 * dx), [k] * dim)
    liquid = cube[np.sum((cube - centre) ** 2, axis=1) < R * R]
    s_v = vapour_spacing(case, m, dens["rho_v"])
    nv = max(1, round(Lb / s_v))
    sv = Lb / nv
    vap = lattice_points(np.zeros(dim), box, [nv] * dim)
    vapour = vap[np.sum((vap - centre) ** 2, axis=1) >= (R + 0.5 * sv) ** 2]
    unit_ball = math.pi if dim == 2 else 4.0 * math.pi / 3.0
    v_vap = Lb**dim - unit_ball * R**dim
    return _finish(
        case, liquid, vapour, m, dens, domain, sv, v_vap, {"centre": centre.tolist(), "diameter": c.diameter}
    )


@register_case("periodic_box")
def build_periodic_box(case) -> Built:
    """A periodic box of one fluid on a square/cubic lattice at initial.rho_liquid (any
    temperature: above T_c it is a single-phase gas)."""
    c = case.case
    dim = case.dim
    rho = float(case.initial.rho_liquid) if case.initial.rho_liquid != "binodal" else None
    if rho is None:
        raise ConfigError("initial.rho_liquid: give a number for a periodic box")
    counts = [max(2, round(L / c.dx)) for L in c.box]
    box = np.array([k * c.dx for k in counts], float)
    domain = Domain.periodic_box(box, dim)
    pts = disordered(case, lattice_points(np.zeros(dim), box, counts), domain)
    m = particle_mass(case, rho)
    eps = case.numerics.smoothing_factor
    vel = None
    if case.initial.velocity is not None:
        vel = np.tile(np.asarray(case.initial.velocity, float)[:dim], (len(pts), 1))
    state = State.from_arrays(pts, m=m, rho=rho, T=case.initial.temperature, h=eps * c.dx, vel=vel)
    info = {
        "n_particles": int(len(pts)),
        "n_liquid": int(len(pts)),
        "n_vapour": 0,
        "mass": m,
        "dx": c.dx,
        # one phase: the transport blend sits at its liquid end (set eta/kappa of both phases alike)
        "rho_l": rho,
        "rho_v": rho,
        "T": case.initial.temperature,
        "rho_l_binodal": rho,
        "rho_v_binodal": 0.0,
        "box": [float(x) for x in box],
    }
    return Built(state=state, domain=domain, info=info)
