"""A case's size before it is built: the particle count from its geometry and the memory that
count needs, so a case that cannot fit is refused in a line instead of dying in numpy."""

from __future__ import annotations

import math
import os

from ..errors import ConfigError

#: the run's memory per particle against the State's own arrays: the backend's sorted copy and
#: scratch, the neighbour cells and the output buffers (a generous factor: the estimate refuses
#: what cannot fit, it does not promise what can)
OVERHEAD = 3.0
#: bytes of the State's arrays per particle (PERSISTENT + WORK + pairs, vectors stored as (3, N)
#: in 2D too: 380 measured from State.from_arrays' nbytes; tests/test_bad_input.py keeps it honest)
STATE_BYTES = 380


def _unit_ball(dim: int) -> float:
    return math.pi if dim == 2 else 4.0 * math.pi / 3.0


def estimate(case) -> dict:
    """{"particles", "liquid", "vapour", "bytes", "drivers"} of ``case`` from its geometry alone
    (the liquid lattice at dx, the vapour's at its own spacing), without building anything; a
    count too large for a float (a tiny dx, a huge box) is infinite."""
    try:
        return _estimate(case)
    except (OverflowError, ZeroDivisionError):
        return {
            "particles": math.inf,
            "liquid": math.inf,
            "vapour": math.inf,
            "bytes": math.inf,
            "drivers": "case.dx against the case's lengths",
        }


def _wall_box_vapour(case, Lb: float, Lh: float, s_v: float) -> float:
    """The vapour lattice of a wall case's box (cases/wall_cases._on_wall's counts), Lb along the
    wall and Lh up to the open top, with the buffer's layers above it."""
    dim = case.dim
    nvb = max(1, round(Lb / s_v)) if math.isfinite(s_v) else 1
    nvh = max(1, round(Lh / s_v)) if math.isfinite(s_v) else 1
    sv = ((Lb / nvb) ** (dim - 1) * (Lh / nvh)) ** (1.0 / dim)
    nbuf = max(1, math.ceil(case.top.buffer_factor * case.numerics.smoothing_factor * sv / (Lh / nvh)))
    return float(nvb ** (dim - 1) * (nvh + nbuf))


def _estimate(case) -> dict:
    from .geometry import cap_geometry, particle_mass, resolve_densities, vapour_spacing

    c = case.case
    dim = case.dim
    dx = c.dx
    dens = resolve_densities(case)
    m = particle_mass(case, dens["rho_l"])
    s_v = vapour_spacing(case, m, dens["rho_v"]) if dens["rho_v"] > 0 else math.inf
    kind = c.kind
    if kind == "periodic_box":
        liquid, vapour, drivers = math.prod(c.box) / dx**dim, 0.0, "case.box, case.dx"
    elif kind == "slab":
        area = math.prod(c.box[:-1])
        liquid = area * c.thickness / dx**dim
        vapour = area * max(0.0, c.box[-1] - c.thickness) / s_v**dim
        drivers = "case.box, case.thickness, case.dx"
    elif kind == "drop":
        Lb = c.box_factor * c.diameter
        v_drop = _unit_ball(dim) * (0.5 * c.diameter) ** dim
        liquid = v_drop / dx**dim
        vapour = max(0.0, Lb**dim - v_drop) / s_v**dim
        drivers = "case.diameter, case.box_factor, case.dx"
    elif kind == "film_on_wall":
        Lb = max(2, round(c.width / dx)) * dx
        Lh = max(2, round(c.height / dx)) * dx
        liquid = Lb ** (dim - 1) * c.thickness / dx**dim
        vapour = _wall_box_vapour(case, Lb, Lh, s_v)  # the film's share of it not taken off
        drivers = "case.width, case.height, case.thickness, case.dx"
    else:  # droplet_on_wall: the builder's lattice counts; the cap's bounding ball bounds its liquid
        Lb = max(2, round(c.box_factor * c.diameter / dx)) * dx
        Lh = max(2, round(c.height_factor * c.diameter / dx)) * dx
        R, _ = cap_geometry(c.diameter, c.initial_contact_angle)
        liquid = _unit_ball(dim) * R**dim / dx**dim
        vapour = _wall_box_vapour(case, Lb, Lh, s_v)  # the hole the drop leaves in it not taken off
        drivers = "case.diameter, case.box_factor, case.height_factor, case.dx"
    n = liquid + vapour
    if not math.isfinite(n):
        n = liquid = math.inf
    return {
        "particles": n if math.isinf(n) else int(n),
        "liquid": liquid if math.isinf(liquid) else int(liquid),
        "vapour": vapour if math.isinf(vapour) else int(vapour),
        "bytes": float(n * STATE_BYTES * OVERHEAD),
        "drivers": drivers,
    }


def available_memory() -> float | None:
    """Bytes of memory available to a new allocation now (Linux's MemAvailable; elsewhere the
    free physical pages), or None where neither is known."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def human(nbytes: float) -> str:
    if not math.isfinite(nbytes):
        return "an unbounded amount"
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{nbytes:.0f} B"


def check_size(case, available: float | None = None) -> dict:
    """The estimate, or a one-line ConfigError when it exceeds the memory available."""
    est = estimate(case)
    avail = available_memory() if available is None else available
    if avail is not None and est["bytes"] > avail:
        if math.isinf(est["particles"]):
            raise ConfigError(f"the case's particle count overflows a float: {est['drivers']} are out of range")
        n = est["particles"]
        count = f"{n:,}" if n < 1e12 else f"{n:.3g}"
        raise ConfigError(
            f"the case needs about {human(est['bytes'])} ({count} particles) but "
            f"{human(avail)} is available: reduce {est['drivers']}"
        )
    return est


def preflight(case) -> dict:
    """What can be refused before anything is built: the memory (check_size) and an impossible
    point-particle count in the initial drop (check_point_fraction).  Returns the size estimate."""
    from .geometry import cap_geometry

    est = check_size(case)  # resolves the phases' densities too: a vapour denser than the liquid is refused
    pts = case.particles.points
    if pts.count and case.case.kind == "droplet_on_wall":
        R, yc = cap_geometry(case.case.diameter, case.case.initial_contact_angle)
        check_point_fraction(pts.count, pts.diameter, R, yc, max(pts.diameter, case.case.dx), case.dim)
    return est


def check_point_fraction(count: int, d_p: float, R: float, centre_height: float, margin: float, dim: int) -> None:
    """Refuse at once a point-particle count that random placement cannot reach: the particles'
    volume fraction in the part of the drop they may occupy (its cap shrunk by ``margin``) above
    random sequential adsorption's jamming limit (discs 0.547, spheres 0.384)."""
    if count > 0 and d_p >= R:
        raise ConfigError(f"particles.points.diameter {d_p:g}: not smaller than the drop's radius {R:g}")
    Rm = R - margin
    s = margin - centre_height  # the lowest allowed height, from the drop's centre
    if Rm <= 0 or s >= Rm:
        usable = 0.0
    elif dim == 2:
        s = max(s, -Rm)
        usable = Rm * Rm * math.acos(s / Rm) - s * math.sqrt(Rm * Rm - s * s)
    else:
        s = max(s, -Rm)
        usable = math.pi * (Rm - s) ** 2 * (2 * Rm + s) / 3.0
    v_p = _unit_ball(dim) * (0.5 * d_p) ** dim
    jam = 0.547 if dim == 2 else 0.384
    frac = count * v_p / usable if usable > 0 else math.inf
    if frac > jam:
        raise ConfigError(
            f"particles.points.count {count}: {count} particles of diameter {d_p:g} would fill "
            f"{frac:.3g} of the drop's interior (random placement jams at {jam:g}); fewer or smaller "
            f"particles"
        )
