"""The pinned contact line's hold on the wall layer's liquid (wall.contact_line: hysteresis)."""

from __future__ import annotations

from ...physics.params import KIND_FLUID
from .neighbours import min_image


def pin_particle(a, arrays, out_ke, pin, dim, box):
    """A pinned contact line (wall.contact_line: hysteresis): a fluid particle of the wall layer
    (height below ``layer``) that is liquid (rho > rho_mid) and lies at least ``r_in`` from the pin
    axis along the wall (the ring of the line's liquid and anything beyond it) is held at rest by
    the wall's static friction: its velocity and acceleration are set to zero.  A held particle
    then does no work and none is done on it; out_ke[a] is the kinetic energy the hold took from
    it now (nonzero when it was caught moving), which the run books as wall work.
    The dry wall beyond the line stays dry (the run passes r_line = inf while the line advances):
    a fluid particle denser than the vapour's spinodal (``rho_bar``: liquid, or the interface
    between the phases) that lies farther than ``r_line`` from the axis and lower than ``top`` may
    not move towards the wall (its wall-ward velocity and acceleration are taken, their kinetic
    energy booked the same way).  Without it the drop's
    interface particles slid out over the held rows onto the wall beyond the line, where their
    wall images raised their density above rho_mid, and the line stepped outward by two spacings.
    pin = (cx, cy, cz, r_in, layer, rho_mid, wall_pos, normal axis, r_line, top, rho_bar);
    ``arrays``: bundles.PIN;
    ``box``: (lo, length, periodic), the distance from the axis taken at its nearest periodic
    image."""
    pos, vel, acc, rho, kind, m = arrays
    lo, length, periodic = box
    cx, cy, cz, r_in, layer, rho_mid, wall_pos, nax, r_line, top, rho_bar = pin
    out_ke[a] = 0.0
    if kind[a] != KIND_FLUID or rho[a] <= rho_bar:
        return
    ex = min_image(pos[0, a] - cx, length[0], periodic[0])
    ey = min_image(pos[1, a] - cy, length[1], periodic[1])
    ez = min_image(pos[2, a] - cz, length[2], periodic[2])
    if nax == 1:
        hgt = pos[1, a] - wall_pos
        lat2 = ex**2
    elif nax == 2:
        hgt = pos[2, a] - wall_pos
        lat2 = ex**2 + ey**2
    else:
        hgt = pos[0, a] - wall_pos
        lat2 = ey**2 + ez**2
    if rho[a] <= rho_mid or hgt >= layer:
        if hgt < top and lat2 >= r_line * r_line:
            vn = vel[nax, a]
            if vn < 0.0:
                vel[nax, a] = 0.0
                out_ke[a] = 0.5 * m[a] * vn * vn
            if acc[nax, a] < 0.0:
                acc[nax, a] = 0.0
        return
    if lat2 < r_in * r_in:
        return
    ke = 0.0
    for d in range(dim):
        ke += vel[d, a] * vel[d, a]
        vel[d, a] = 0.0
        acc[d, a] = 0.0
    out_ke[a] = 0.5 * m[a] * ke
