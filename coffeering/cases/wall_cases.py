"""The cases on the heated wall, periodic sides, open top (docs/model.md §6).

``droplet_on_wall``: a sessile drop, a cap of a disc (2D) or sphere (3D) of diameter D cut by
the wall at the initial contact angle (90 degrees: a hemisphere; 180: the whole disc touching the
wall).  ``film_on_wall``: a flat film of the given thickness covering the wall.  The liquid
lattice has spacing dx with its first layer dx/2 above the wall, so its mirror images continue
the lattice through the wall and the wall layer starts at rho_l too; the vapour lattice, of
spacing dx (rho_l/rho_v)^(1/d) fitted to the box, does the same at the wall and at the open
top.  Every particle has the same mass (cases/fluid_cases.py).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from ..physics.params import KIND_BUFFER
from .base import Domain, register_case
from .fluid_cases import _finish
from .geometry import cap_geometry, particle_mass, resolve_densities, vapour_spacing
from .lattice import lattice_points


def _on_wall(case, nb: int, nh: int, liquid_top: float, in_liquid, v_liquid: float, extra: dict, size_field: str):
    """The liquid lattice below ``liquid_top`` kept where ``in_liquid(points, 0)`` holds, the vapour
    lattice outside the liquid (``in_liquid`` of the points grown by half a vapour spacing) and the
    buffer above the open top, in a box of nb spacings along the wall and nh up to the top.  A
    liquid of fewer than 4 particles is refused, naming ``size_field``."""
    dim = case.dim
    dx = case.case.dx
    dens = resolve_densities(case)
    m = particle_mass(case, dens["rho_l"])
    Lb = nb * dx
    Lh = nh * dx
    box = np.array([Lb] * (dim - 1) + [Lh], float)
    counts = [nb] * (dim - 1) + [max(1, int(math.ceil(liquid_top / dx)) + 1)]
    hi = np.array([Lb] * (dim - 1) + [counts[-1] * dx])
    pts = lattice_points(np.zeros(dim), hi, counts)
    liquid = pts[in_liquid(pts, 0.0)]
    if len(liquid) < 4:
        raise ConfigError(f"{size_field}: the liquid holds fewer than 4 particles at this dx")
    s_v = vapour_spacing(case, m, dens["rho_v"])
    nvb = max(1, round(Lb / s_v))
    nvh = max(1, round(Lh / s_v))
    sv = float(np.prod(box / np.array([nvb] * (dim - 1) + [nvh])) ** (1.0 / dim))
    # the buffer above the open top: the vapour lattice continued, layer by layer
    sy = Lh / nvh
    nbuf = max(1, int(math.ceil(case.top.buffer_factor * case.numerics.smoothing_factor * sv / sy)))
    domain = Domain.wall_box(box, dim, nbuf * sy)
    vap = lattice_points(np.zeros(dim), np.array([Lb] * (dim - 1) + [Lh + nbuf * sy]), [nvb] * (dim - 1) + [nvh + nbuf])
    vap = vap[~in_liquid(vap, 0.5 * sv)]
    vapour = vap[vap[:, -1] < Lh]
    buffer = vap[vap[:, -1] >= Lh]
    built = _finish(
        case,
        liquid,
        np.vstack([vapour, buffer]),
        m,
        dens,
        domain,
        sv,
        float(np.prod(box)) - v_liquid,
        {
            **extra,
            "wall_temperature": dens["T"] + case.wall.superheat,
            "wall_factor": case.wall.factor(),
            "n_buffer": int(len(buffer)),
            "buffer_thickness": domain.buffer,
            "top": float(Lh),
        },
    )
    built.state.kind[len(liquid) + len(vapour) :] = KIND_BUFFER
    built.info["n_vapour"] = int(len(vapour))
    built.info["n_particles"] = int(len(liquid) + len(vapour))
    return built


@register_case("droplet_on_wall")
def build_droplet_on_wall(case):
    c = case.case
    dim = case.dim
    dx = c.dx
    nb = max(2, round(c.box_factor * c.diameter / dx))
    nh = max(2, round(c.height_factor * c.diameter / dx))
    Lb = nb * dx
    R, yc = cap_geometry(c.diameter, c.initial_contact_angle)
    if yc + R >= nh * dx:
        raise ConfigError("case.height_factor: the drop does not fit below the open top")
    centre = np.array([0.5 * Lb] * (dim - 1) + [yc])
    # the cap's volume (area in 2D): the part of the disc/sphere above the wall
    if dim == 2:
        th = math.acos(max(-1.0, min(1.0, -yc / R)))
        v_drop = R * R * (th - math.sin(th) * math.cos(th))
    else:
        hcap = R + yc
        v_drop = math.pi * hcap * hcap * (3 * R - hcap) / 3.0

    def in_drop(p, grow):
        return np.sum((p - centre) ** 2, axis=1) < (R + grow) ** 2

    extra = {"centre": centre.tolist(), "diameter": c.diameter, "drop_volume": v_drop}
    return _on_wall(case, nb, nh, yc + R, in_drop, v_drop, extra, "case.diameter")


@register_case("film_on_wall")
def build_film_on_wall(case):
    c = case.case
    dim = case.dim
    dx = c.dx
    nb = max(2, round(c.width / dx))
    nh = max(2, round(c.height / dx))
    nt = max(1, round(c.thickness / dx))
    top = nt * dx  # the film's surface, on the lattice: nt rows of liquid
    if top >= 0.5 * nh * dx:
        raise ConfigError("case.thickness: the film must be thinner than half the box height")

    def in_film(p, grow):
        return p[:, -1] < top + grow

    v_film = (nb * dx) ** (dim - 1) * top
    extra = {"film_thickness": top, "film_volume": v_film}
    return _on_wall(case, nb, nh, top, in_film, v_film, extra, "case.thickness")
