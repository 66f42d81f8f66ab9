"""The open top's buffer: its particles' state from the vapour below, the selections of the exchange
(coffeering.boundaries) and the frozen buffer."""

from __future__ import annotations

from ...physics.compile import inline
from ...physics.eos import vdw_vapour_density
from ...physics.pairs import smoothing_length_from_density
from ...physics.params import (
    KIND_BUFFER,
    TOP_BUFFERED,
    TOP_CROSSING,
)
from .sample import shepard_gather


def buffer_particle(a, fields, grid, par, dim, hmax_all, eps_k, axt, axg):
    """Open top (physics.boundary): a buffer particle takes the fluid's density, temperature and
    velocity at the plane below it (zero normal gradient): a Shepard average over the fluid
    particles around the point of the plane under it, each with its pair's kernel
    W(r, (h_q + h_b)/2); then its h from that density, and no rates of its own.  With a pressure
    outlet (P_TOP_PRESSURE > 0) the density is instead the vapour density of that pressure at the
    interpolated temperature.  Only fluid particles are read and only buffer particles written,
    so the particles of a pass can run in any order."""
    pos, vel, h, m, kind, rho, T, e, acc, dedt = fields
    if kind[a] != KIND_BUFFER:
        return
    nax = par.normal_axis
    top = par.top_pos
    xq = top if nax == 0 else pos[0, a]
    yq = top if nax == 1 else pos[1, a]
    zq = top if nax == 2 else pos[2, a]
    hq = h[a]
    sw, s_rho, s_T, s0, s1, s2, _ = shepard_gather(
        xq, yq, zq, hq, True, True, (pos, vel, h, m, kind, rho, T), grid, par, hmax_all, dim, axt, axg
    )
    if sw > 0.0:
        rho[a] = s_rho / sw
        T[a] = s_T / sw
        if par.top_pressure > 0.0:  # pressure outlet: the density that gives p_out at this temperature
            rho[a] = vdw_vapour_density(par.top_pressure, T[a], par.alpha, par.beta, par.kbar)
        e[a] = par.cv * T[a]
        vel[0, a] = s0 / sw
        vel[1, a] = s1 / sw
        vel[2, a] = s2 / sw
        h[a] = smoothing_length_from_density(m[a], rho[a], eps_k, dim)
    acc[0, a] = 0.0
    acc[1, a] = 0.0
    acc[2, a] = 0.0
    dedt[a] = 0.0


def top_select(kind, y, top, edge, which):
    """Whether a particle of ``kind`` at height y belongs to the open top's selection ``which``:
    TOP_CROSSING, crossing the plane at ``top`` (a non-buffer particle at or above it leaves the
    box, a buffer particle below it enters); TOP_BUFFERED, a buffer particle; TOP_KEPT, not a
    buffer particle at or beyond the buffer layer's outer edge (those are deleted)."""
    buf = kind == KIND_BUFFER
    if which == TOP_CROSSING:
        return (buf and y < top) or ((not buf) and y >= top)
    if which == TOP_BUFFERED:
        return buf
    return not (buf and y >= edge)


@inline
def freeze_buffer_particle(a, kind, acc, dedt, q_wall, p_wall, p_top):
    """A buffer particle above the open top has no rates of its own (its state is the plane's)."""
    if kind[a] == KIND_BUFFER:
        acc[0, a] = 0.0
        acc[1, a] = 0.0
        acc[2, a] = 0.0
        dedt[a] = 0.0
        q_wall[a] = 0.0
        p_wall[a] = 0.0
        p_top[a] = 0.0
