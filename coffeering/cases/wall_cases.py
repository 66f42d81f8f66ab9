"""``droplet_on_wall``: a sessile drop on the heated wall, periodic sides, open top (docs/model.md §6).

The drop is a cap of a disc (2D) or sphere (3D) of diameter D cut by the wall at the initial
contact angle (90 degrees: a hemisphere; 180: the whole disc touching the wall).  The liquid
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


@register_case("droplet_on_wall")
def build_droplet_on_wall(case):
    c = case.case
    dim = case.dim
    dens = resolve_densities(case)
    m = particle_mass(case, dens["rho_l"])
    dx = c.dx
    nb = max(2, round(c.box_factor * c.diameter / dx))
    nh = max(2, round(c.height_factor * c.diameter / dx))
    Lb = nb * dx
    Lh = nh * dx
    box = np.array([Lb] * (dim - 1) + [Lh], float)
    R, yc = cap_geometry(c.diameter, c.initial_contact_angle)
    if yc + R >= Lh:
        raise ConfigError("case.height_factor: the drop does not fit below the open top")
    centre = np.array([0.5 * Lb] * (dim - 1) + [yc])
    counts = [nb] * (dim - 1) + [max(1, int(math.ceil((yc + R) / dx)) + 1)]
    hi = np.array([Lb] * (dim - 1) + [counts[-1] * dx])
    pts = lattice_points(np.zeros(dim), hi, counts)
    liquid = pts[np.sum((pts - centre) ** 2, axis=1) < R * R]
    if len(liquid) < 4:
        raise ConfigError("case.diameter: the drop holds fewer than 4 liquid particles at this dx")
    s_v = vapour_spacing(case, m, dens["rho_v"])
    nvb = max(1, round(Lb / s_v))
    nvh = max(1, round(Lh / s_v))
    sv = float(np.prod(box / np.array([nvb] * (dim - 1) + [nvh])) ** (1.0 / dim))
    # the buffer above the open top: the vapour lattice continued, layer by layer
    sy = Lh / nvh
    nbuf = max(1, int(math.ceil(case.top.buffer_factor * case.numerics.smoothing_factor * sv / sy)))
    domain = Domain.wall_box(box, dim, nbuf * sy)
    vap = lattice_points(np.zeros(dim), np.array([Lb] * (dim - 1) + [Lh + nbuf * sy]), [nvb] * (dim - 1) + [nvh + nbuf])
    vap = vap[np.sum((vap - centre) ** 2, axis=1) >= (R + 0.5 * sv) ** 2]
    vapour = vap[vap[:, -1] < Lh]
    buffer = vap[vap[:, -1] >= Lh]
    # the cap's volume (area in 2D): the part of the disc/sphere above the wall
    if dim == 2:
        th = math.acos(max(-1.0, min(1.0, -yc / R)))
        v_drop = R * R * (th - math.sin(th) * math.cos(th))
    else:
        hcap = R + yc
        v_drop = math.pi * hcap * hcap * (3 * R - hcap) / 3.0
    v_vap = float(np.prod(box)) - v_drop
    built = _finish(
        case,
        liquid,
        np.vstack([vapour, buffer]),
        m,
        dens,
        domain,
        sv,
        v_vap,
        {
            "centre": centre.tolist(),
            "diameter": c.diameter,
            "drop_volume": v_drop,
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
