"""The open top's particle exchange (docs/model.md §4; physics.boundary for the buffer layer).

Called at the start of every step, while the state is consistent (densities, long-range
densities and rates all belong to the current positions):

* a fluid particle at or above the top plane leaves the box: it becomes a buffer particle;
* a buffer particle below the plane enters the box: it becomes a fluid particle;
* a buffer particle beyond the buffer layer is deleted;
* where the outer edge of the buffer has thinned while the buffer moves inwards (inflow), a
  zero-gradient copy of the nearest buffer particle is added at the edge.

Mass and energy that cross the plane are booked exactly.  The box's energy is
E = sum_box m (e + |v|^2/2) + Phi with the cohesive pair potential
Phi = -alpha sum_{a,b in box} m_a m_b K_ab, K_ab = W(r_ab, H_ab) + w W(|x_a - R x_b|, H_ab)
(pairs ordered, self pairs included, R the wall mirror).  With the long-range densities
rho~_a = sum_{b in box} m_b K_ab the change of Phi when the set L leaves and the set A enters
needs, besides rho~ of each, only the pairs inside L and A (brute force: a handful per step);
exact for a fixed cohesive range H.  In the variational mode each rho~_a is at a's own range
H_a, and Phi is the pair potential of the symmetrised kernel (K_a(b) + K_b(a))/2: a crossing
particle's share of it needs, besides its own rho~, what it gives the others, sigma_c = sum_b
m_b K_b(c) (physics.boundary.removal_energy_own), summed here over the box on the host.

The exchange runs on the backend's state through four backend calls (``top_rows``,
``top_flip``, ``top_delete``, ``top_append``; the selection rule is passes.top_select): on the
GPU the particles never leave the device, and the host sees only the rows of the few particles
the books and the refill scan read (those crossing the plane, the buffer layer's).
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np

from .physics import params as P
from .physics.boundary import removal_energy, removal_energy_own
from .physics.kernels import kernel_hyperbolic_w
from .physics.pairs import long_range_pair
from .physics.params import TOP_BUFFERED, TOP_CROSSING

if TYPE_CHECKING:
    from .state import State

#: the arrays of a crossing particle the books read (exchange_energies)
CROSSING_READS = ("kind", "pos", "vel", "h", "m", "e", "rho_lr")
#: the arrays of a buffer particle the refill scan reads (refill_sites)
REFILL_READS = ("kind", "m", "rho", "pos", "vel")


def _pair_K(dom, par: P.Params, st: State, i: int, j: int) -> float:
    """K_ij of the cohesive potential (module doc), periodic along the wall; rows i, j of ``st``."""
    dim = dom.dim
    nax = dom.normal_axis
    hi, hj = float(st.h[i]), float(st.h[j])
    H = long_range_pair(hi, hj, par.lr_mode, par.lr_factor, par.lr_length)
    # the variational mode's ranges are each end's own: j in rho~_i at H_i, i in rho~_j at H_j
    Hj = long_range_pair(hj, hi, par.lr_mode, par.lr_factor, par.lr_length)

    def k(r):
        return 0.5 * (kernel_hyperbolic_w(r, H, dim) + kernel_hyperbolic_w(r, Hj, dim))

    d = st.pos[:dim, i] - st.pos[:dim, j]
    for ax in range(dim):
        if dom.periodic[ax]:
            d[ax] -= dom.length[ax] * np.round(d[ax] / dom.length[ax])
    K = k(float(np.sqrt(d @ d)))
    if dom.wall:
        d[nax] = (st.pos[nax, i] - dom.wall_pos) + (st.pos[nax, j] - dom.wall_pos)
        K += par.wall_w * k(float(np.sqrt(d @ d)))
    return K


def _set_sum(dom, par: P.Params, st: State, idx_a, idx_b, distinct: bool = False) -> float:
    """sum over i in idx_a, j in idx_b of m_i m_j K_ij (distinct: without the pairs i = j)."""
    return sum(
        float(st.m[i] * st.m[j]) * _pair_K(dom, par, st, i, j)
        for i in idx_a
        for j in idx_b
        if not (distinct and i == j)
    )


def given_sums(dom, par: P.Params, box, box_index: np.ndarray, points: np.ndarray, index: np.ndarray) -> np.ndarray:
    """sigma_i = sum_{b in box, b != i} m_b K_b(i) for the particles at ``points`` (d, k) whose
    state indices are ``index``: each one's share in the others' rho~ at their own ranges H_b
    (the variational mode's crossing energy, physics.boundary.removal_energy_own).  ``box``:
    (pos, h, m) of the box's particles (the leaving ones still among them), ``box_index`` their
    state indices.  The pair's wall image is weighted by the uniform wall factor, as _pair_K's
    (a crossing particle is far above a patterned wall's images)."""
    pos, h, m = box
    dim, nax = dom.dim, dom.normal_axis
    out = np.zeros(len(index))
    H = par.lr_factor * h
    for k, i in enumerate(index):
        xi = points[:dim, k]
        d = pos[:dim] - xi[:, None]
        for ax in range(dim):
            if dom.periodic[ax]:
                d[ax] -= dom.length[ax] * np.round(d[ax] / dom.length[ax])
        # the pair itself, then b's image seeing i (|R x_b - x_i| = |x_b - R x_i|: only the
        # normal component differs)
        terms = [(1.0, d)]
        if dom.wall:
            di = d.copy()
            di[nax] = (pos[nax] - dom.wall_pos) + (xi[nax] - dom.wall_pos)
            terms.append((par.wall_w, di))
        for w, dd in terms:
            r = np.sqrt(np.sum(dd * dd, axis=0))
            near = np.flatnonzero((r < 2.0 * H) & (box_index != i))
            out[k] += w * sum(float(m[b]) * kernel_hyperbolic_w(float(r[b]), float(H[b]), dim) for b in near)
    return out


def _single(dom, par: P.Params, st: State, i: int, sigma: float | None = None) -> float:
    """The energy particle i carries across the plane on its own (physics.boundary.removal_energy;
    with ``sigma``, its given sum, removal_energy_own)."""
    if sigma is not None:
        return removal_energy_own(
            float(st.m[i]), float(st.e[i]), float(np.sum(st.vel[:, i] ** 2)), float(st.rho_lr[i]), sigma, par.alpha
        )
    return removal_energy(
        float(st.m[i]),
        float(st.e[i]),
        float(np.sum(st.vel[:, i] ** 2)),
        float(st.rho_lr[i]),
        float(st.m[i]) * _pair_K(dom, par, st, i, i),
        par.alpha,
    )


def exchange_energies(
    dom, par: P.Params, st, leaving: np.ndarray, entering: np.ndarray, sigma: np.ndarray | None = None
) -> tuple[float, float]:
    """(energy out, energy in) when ``leaving`` (fluid) leave the box and ``entering`` (buffer)
    enter it at once; exact for a fixed H (module doc), and with ``sigma`` (given_sums of every
    row, indexed like ``st``) for each particle's own range too.  Indices into ``st`` (a State, or
    the rows of CROSSING_READS), whose rho~ are the last evaluation's; ``dom`` the domain.

    Each particle alone carries removal_energy (its rho~ counts the box and itself); crossing
    together, the pairs among the leaving were taken out twice and are given back once, and the
    entering do not gain each other twice nor the leaving at all:
        out = sum_L E_c + alpha P(L, L),   in = sum_A E_k - alpha P(A, A) + 2 alpha P(A, L),
    with P the pair sums m_i m_j K_ij over distinct pairs (ordered)."""
    alpha = par.alpha

    def given(i):
        return None if sigma is None else float(sigma[i])

    out = sum(_single(dom, par, st, c, given(c)) for c in leaving) + alpha * _set_sum(
        dom, par, st, leaving, leaving, distinct=True
    )
    inn = (
        sum(_single(dom, par, st, k, given(k)) for k in entering)
        - alpha * _set_sum(dom, par, st, entering, entering, distinct=True)
        + 2.0 * alpha * _set_sum(dom, par, st, entering, leaving)
    )
    return out, inn


def refill_sites(dom, st, inflow_gap: float) -> list[tuple[int, np.ndarray]]:
    """(donor, position) of each buffer particle to add at the buffer's outer edge: candidate
    points on a lattice of the buffer's spacing s, s/2 inside the edge, with no buffer particle
    within ``inflow_gap`` * s (top.inflow_gap), whose nearest buffer particle moves inwards.  Reads
    only REFILL_READS of ``st`` (a State, or the buffer layer's rows); the donors are indices into
    it."""
    dim = dom.dim
    nax = dom.normal_axis
    n = st.n
    buf = np.flatnonzero(st.kind[:n] == P.KIND_BUFFER)
    if buf.size == 0 or not np.any(st.vel[nax, buf] < 0.0):
        return []  # a site needs a donor moving inwards: with none, skip the per-step candidate scan
    edge = dom.top_pos + dom.buffer
    spacing = (st.m[buf] / st.rho[buf]) ** (1.0 / dim)
    s = float(np.median(spacing))
    gap = inflow_gap * s
    L = dom.length[: dim - 1]
    counts = [max(1, int(L[d] / s)) for d in range(dim - 1)]
    axes = [dom.lo[d] + (np.arange(counts[d]) + 0.5) * L[d] / counts[d] for d in range(dim - 1)]
    mesh = np.meshgrid(*axes, indexing="ij")
    cand = np.zeros((mesh[0].size, dim))
    for d in range(dim - 1):
        cand[:, d] = mesh[d].ravel()
    cand[:, nax] = edge - 0.5 * s
    pts = st.pos[:dim, buf].T.copy()
    owner = list(buf)
    sites = []
    for c in cand:
        d = pts - c
        for k in range(dim - 1):  # periodic along the wall
            d[:, k] -= L[k] * np.round(d[:, k] / L[k])
        r = np.sqrt(np.sum(d * d, axis=1))
        j = int(np.argmin(r))
        if r[j] < gap:
            continue
        donor = int(owner[j])
        if st.vel[nax, donor] >= 0.0:
            continue  # outflow or rest: the edge thins by leaving, nothing comes in
        sites.append((donor, c.copy()))
        pts = np.vstack([pts, c[None, :]])
        owner.append(donor)
    return sites


def _rows(idx: np.ndarray, arrays: dict) -> SimpleNamespace:
    """Rows taken from the backend's state (Backend.top_rows) as a small state of their own."""
    return SimpleNamespace(n=int(idx.size), **arrays)


def open_top_exchange(
    be, st: State, dom, par: P.Params, budget, inflow_gap: float | None, next_pid: int, crossings: bool = True
) -> int:
    """The step's exchange at the open top (module doc), on the backend ``be``'s state ``st``:
    the crossings booked into ``budget`` (Simulation's Budget), deletion beyond the buffer layer,
    and with ``inflow_gap`` (top.inflow; None without inflow) the refill at the layer's edge,
    whose new particles get ids from ``next_pid`` on.  Returns the next free id.  ``crossings``
    False: the backend has told (Backend.top_pending) that nothing crosses the plane or leaves
    the buffer, so only the inflow's refill is looked for."""
    top, edge = dom.top_pos, dom.top_pos + dom.buffer
    if crossings:
        idx, arrays = be.top_rows(st, TOP_CROSSING, top, edge, CROSSING_READS)
        if idx.size:
            rows = _rows(idx, arrays)
            buf = rows.kind == P.KIND_BUFFER
            leaving, entering = np.flatnonzero(~buf), np.flatnonzero(buf)
            sigma = None
            if par.lr_mode == P.LR_VARIATIONAL:  # each particle's own range: the shares it gives
                be.download(st, ("pos", "h", "m", "kind"))
                box = np.flatnonzero(st.kind[: st.n] != P.KIND_BUFFER)
                sigma = given_sums(dom, par, (st.pos[:, box], st.h[box], st.m[box]), box, rows.pos, idx)
            out, inn = exchange_energies(dom, par, rows, leaving, entering, sigma)
            budget.energy_out += out
            budget.energy_in += inn
            budget.mass_out += float(rows.m[leaving].sum())
            budget.mass_in += float(rows.m[entering].sum())
            budget.n_out += int(leaving.size)
            budget.n_in += int(entering.size)
            be.top_flip(st, idx)
        be.top_delete(st, top, edge)
    if inflow_gap is not None:
        idx, arrays = be.top_rows(st, TOP_BUFFERED, top, edge, REFILL_READS)
        sites = refill_sites(dom, _rows(idx, arrays), inflow_gap) if idx.size else []
        if sites:
            donors = idx[np.array([d for d, _ in sites], np.int64)]
            at = np.zeros((3, len(sites)))
            for k, (_, p) in enumerate(sites):
                at[: len(p), k] = p
            be.top_append(st, donors, at, np.arange(next_pid, next_pid + len(sites), dtype=np.int64))
            next_pid += len(sites)
    return next_pid
