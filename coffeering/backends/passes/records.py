"""The named results and arguments of the pair bodies (NamedTuples: numba lowers them as plain
tuples on both backends, so reading a field by name costs nothing)."""

from __future__ import annotations

from typing import NamedTuple


class WallPatch(NamedTuple):
    """The wettability patch as the pair functions take it (image_pattern): on only for the wall's
    images of a patterned wall (wall.pattern); its radius, the wall factors inside and outside,
    the width of its edge, its centre (c0, c1, c2) and the wall's normal axis."""

    on: bool
    radius: float
    w_in: float
    w_out: float
    width: float
    c0: float
    c1: float
    c2: float
    nax: int


class DensityTerms(NamedTuple):
    """density_pair's terms of the density sums, and whether the pair lies in each range."""

    rho: float
    rho_lr: float
    drho_dh: float
    zeta: float
    short: bool
    long: bool


class ImageQuery(NamedTuple):
    """The point a rates or density pair is measured from: particle a itself (img = IMG_NONE) or
    its wall image (IMG_WALL), the image's cohesive weight cf (image_weight) and the wall's
    patch (image_pattern)."""

    x: float
    y: float
    z: float
    img: int
    cf: float
    pat: tuple


class RatesConstants(NamedTuple):
    """The parameters the rates pairs read (rates_constants)."""

    alpha: float
    beta: float
    kbar: float
    eps: float
    lr_mode: int
    lr_factor: float
    lr_length: float
    kappa_v: float
    kappa_l: float
    rho_v: float
    rho_l: float
    eta_v: float
    eta_l: float
    normal_axis: int
    wall_t: float
    noslip_beta: float


class RatesOwn(NamedTuple):
    """Particle a's own data in its rates pairs (rates_own)."""

    vx: float
    vy: float
    vz: float
    h: float
    rho: float
    T: float
    kappa: float
    eta: float
    S: tuple
    chi: float
    C: tuple
    kind: int


class PairGeometry(NamedTuple):
    """A rates pair's geometry (rates_range): whether it takes part, the separation from a's
    query point (the wall image's normal reversed), r^2, h_a + h_b, H_ab, and whether it lies in
    the short and in the long range."""

    ok: bool
    dx: float
    dy: float
    dz: float
    r2: float
    sup: float
    H: float
    short: bool
    long: bool


class RatesTerms(NamedTuple):
    """rates_pair's entries: the short-range force, work (thermal, cohesive grad-h, wall, top) and
    the children's pressure work; the conduction (thermal, wall, top); the long-range force, work
    and top work.  rates_add adds them in the order they arise."""

    ax_s: float
    ay_s: float
    az_s: float
    de_work: float
    dc_gradh: float
    p_wall: float
    p_top_work: float
    p_solid: float
    de_heat: float
    q_wall: float
    p_top_heat: float
    ax_l: float
    ay_l: float
    az_l: float
    dc_long: float
    p_top_long: float
    friction: float
    friction_fluid: float
