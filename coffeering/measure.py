"""Droplet measures of a state with a wall (docs/model.md §8), per output.

The liquid is every fluid particle denser than the threshold rho* = (rho_l + rho_v) / 2, the
mean of the binodal densities at the initial temperature (the middle of the diffuse interface;
``threshold`` overrides it).  From it:

* ``liquid_mass``; ``volume`` = liquid mass / rho_l (rho_l: the initial liquid density; an area
  in 2D);
* ``centroid`` (periodic-aware along the wall: circular mean);
* ``contact_radius``: the largest distance along the wall from the centroid of a liquid
  particle in the wall layer (within 1.5 dx of the wall), plus dx/2 (half a lattice spacing:
  the particle's own extent);
* ``contact_angle`` (degrees): a circle (2D) or sphere (3D) fitted by least squares (Kasa 1976)
  to the interface particles (density between 25 % and 75 % of the way from rho_v to rho_l) more
  than 2 dx above the wall; theta = arccos(-y_c / R) with y_c the fitted centre's height above
  the wall (90 degrees when the centre sits on the wall);
* ``cap_angle`` (degrees): the angle of the circular cap that holds the liquid's SPH volume
  (sum of m/rho over the liquid) on ``contact_radius`` (cap_angle): a check on the fit that needs
  no interface points, for drops only a few spacings high;
* ``mean_temperature`` of the liquid (mass-weighted) and ``wall_layer_temperature`` (its wall
  layer);
* ``vapour_pressure``: the volume-weighted mean vdW pressure of all the vapour in the box (it
  includes the vapour the hot wall heats and the drop's fresh vapour); ``ambient_pressure``: the
  same over the upper half of the box (between half the height and the open top), the box
  pressure away from the wall and the drop.
"""

from __future__ import annotations

import math

import numpy as np


def _circular_mean(x: np.ndarray, w: np.ndarray, lo: float, L: float) -> float:
    ang = 2 * math.pi * (x - lo) / L
    c = np.sum(w * np.cos(ang))
    s = np.sum(w * np.sin(ang))
    return lo + (math.atan2(s, c) * L / (2 * math.pi)) % L


def fit_sphere(pts: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares circle/sphere |x - c|^2 = R^2 through points (k, d), Kasa's linear form."""
    A = np.hstack([2 * pts, np.ones((len(pts), 1))])
    b = np.sum(pts * pts, axis=1)
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    c = sol[:-1]
    R = math.sqrt(max(sol[-1] + float(c @ c), 0.0))
    return c, R


def cap_size(dim: int, radius: float, theta: float) -> float:
    """The area (2D: a circular segment) or volume (3D: a spherical cap) of a drop of contact
    radius ``radius`` and contact angle ``theta`` (radians, 0 < theta < pi):
    2D R^2 (theta - sin theta cos theta) / sin^2 theta,
    3D (pi R^3 / 3)(2 + cos theta)(1 - cos theta)^2 / sin^3 theta."""
    s, c = math.sin(theta), math.cos(theta)
    if dim == 2:
        return radius**2 * (theta - s * c) / (s * s)
    return math.pi * radius**3 * (2.0 + c) * (1.0 - c) ** 2 / (3.0 * s**3)


def cap_angle(dim: int, size: float, radius: float) -> float:
    """The contact angle (degrees) of the circular cap whose base has radius ``radius`` and whose
    area (2D) or volume (3D) is ``size``: the inverse of cap_size (monotonic in theta), by
    bisection.  A check on the fitted angle that needs no interface points: when the drop is a few
    spacings high the fit has few points to go by, while the liquid's size and its reach along
    the wall are still measured.  droplet_measures hands it the liquid's SPH volume; given a run
    file's ``volume`` column instead (the liquid's mass over its initial density: analyze's
    fallback for files without ``cap_angle``), a drop warmed by the wall, being less dense, reads
    a little low (2D, small angles: by the density ratio, 12 % from T = 0.6 to 0.79).  NaN where
    the size or radius is not positive."""
    if not (size > 0.0 and radius > 0.0 and math.isfinite(size) and math.isfinite(radius)):
        return float("nan")
    lo, hi = 1e-9, math.pi - 1e-9
    if size >= cap_size(dim, radius, hi):
        return 180.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if cap_size(dim, radius, mid) < size:
            lo = mid
        else:
            hi = mid
    return math.degrees(0.5 * (lo + hi))


def droplet_measures(
    pos: np.ndarray,
    rho: np.ndarray,
    m: np.ndarray,
    T: np.ndarray,
    domain,
    dx: float,
    rho_l: float,
    rho_v: float,
    rho_l0: float,
    threshold: float | None = None,
) -> dict:
    """Measures of the drop; pos is (d, N) (or (3, N)), the other arrays (N,)."""
    dim = domain.dim
    nax = dim - 1
    pos = pos[:dim]
    thr = 0.5 * (rho_l + rho_v) if threshold is None else threshold
    liq = rho > thr
    out = {
        "threshold": thr,
        "liquid_mass": float(m[liq].sum()),
        "volume": float(m[liq].sum()) / rho_l0,
        "n_liquid": int(liq.sum()),
    }
    nan = float("nan")
    if liq.sum() < 3:
        out.update(
            centroid=[nan] * dim,
            contact_radius=nan,
            contact_angle=nan,
            cap_angle=nan,
            mean_temperature=nan,
            wall_layer_temperature=nan,
            n_interface=0,
        )
        return out
    wl = m[liq]
    c = np.zeros(dim)
    rel = np.zeros((dim, int(liq.sum())))
    for d in range(dim):
        x = pos[d, liq]
        if domain.periodic[d]:
            L = float(domain.length[d])
            c[d] = _circular_mean(x, wl, float(domain.lo[d]), L)
            r = x - c[d]
            rel[d] = r - L * np.round(r / L)
        else:
            c[d] = float(np.sum(wl * x) / wl.sum())
            rel[d] = x - c[d]
    out["centroid"] = c.tolist()
    out["mean_temperature"] = float(np.sum(wl * T[liq]) / wl.sum())
    ywall = domain.wall_pos
    height = pos[nax, liq] - ywall
    layer = height < 1.5 * dx
    if layer.any():
        radial = np.sqrt(np.sum(rel[:nax, layer] ** 2, axis=0))
        out["contact_radius"] = float(radial.max()) + 0.5 * dx
        out["wall_layer_temperature"] = float(np.mean(T[liq][layer]))
    else:
        out["contact_radius"] = 0.0
        out["wall_layer_temperature"] = nan
    # the liquid's own SPH volume (sum of m/rho: at the density it has, not the initial one)
    out["cap_angle"] = cap_angle(dim, float(np.sum(m[liq] / rho[liq])), out["contact_radius"])
    lo_b = rho_v + 0.25 * (rho_l - rho_v)
    hi_b = rho_v + 0.75 * (rho_l - rho_v)
    band = (rho > lo_b) & (rho < hi_b) & (pos[nax] - ywall > 2.0 * dx)
    pts = np.zeros((int(band.sum()), dim))
    for d in range(dim):
        x = pos[d, band]
        if domain.periodic[d]:
            L = float(domain.length[d])
            r = x - c[d]
            pts[:, d] = r - L * np.round(r / L)
        else:
            pts[:, d] = x - ywall if d == nax else x
    out["n_interface"] = int(band.sum())
    if band.sum() >= dim + 2:
        centre, R = fit_sphere(pts)
        yc = float(centre[nax])
        out["contact_angle"] = math.degrees(math.acos(max(-1.0, min(1.0, -yc / R)))) if R > 0 else nan
        out["fit_radius"] = R
        out["fit_centre_height"] = yc
    else:
        out["contact_angle"] = nan
    return out


def vapour_pressure(
    rho: np.ndarray, T: np.ndarray, m: np.ndarray, threshold: float, fluid, where: np.ndarray | None = None
) -> float:
    """Volume-weighted mean vdW pressure of the vapour (the particles below the threshold), of
    those selected by ``where`` if given."""
    from .physics.eos import vdw_pressure

    vap = rho <= threshold
    if where is not None:
        vap &= where
    if not vap.any():
        return float("nan")
    vol = m[vap] / rho[vap]
    p = vdw_pressure(rho[vap], T[vap], fluid.alpha, fluid.beta, fluid.kbar)
    return float(np.sum(vol * p) / vol.sum())


def sim_measures(sim) -> dict:
    st = sim.state
    n = st.n
    info = sim.info
    out = droplet_measures(
        st.pos[:, :n],
        st.rho[:n],
        st.m[:n],
        st.T[:n],
        sim.domain,
        info["dx"],
        info["rho_l_binodal"],
        info["rho_v_binodal"],
        info["rho_l"],
    )
    if "film_thickness" in info:  # a film covers the whole wall: it has no contact line to measure
        for k in ("contact_radius", "contact_angle", "cap_angle"):
            out[k] = float("nan")
    box = st.kind[:n] == 0
    out["vapour_pressure"] = vapour_pressure(st.rho[:n], st.T[:n], st.m[:n], out["threshold"], sim.case.fluid, box)
    if sim.domain.top:
        nax = sim.domain.normal_axis
        upper = box & (st.pos[nax, :n] > sim.domain.wall_pos + 0.5 * sim.domain.top_height)
        out["ambient_pressure"] = vapour_pressure(
            st.rho[:n], st.T[:n], st.m[:n], out["threshold"], sim.case.fluid, upper
        )
    out["pinned"] = 1.0 if sim.contact_line["pinned"] else 0.0
    return out
