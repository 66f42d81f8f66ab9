"""The neighbour search of every pair pass: the per-axis cell lists, the cells within a pair's reach, the
periodic minimum image, the wall image of a query, and the stencil walked as one flat loop (per
particle, or per tile of a cell on the GPU)."""

from __future__ import annotations

import math
from typing import NamedTuple

from ...physics.boundary import mirror_coordinate
from ...physics.compile import inline
from ...physics.params import IMG_NONE


@inline
def axis_gap(o, f, c):
    """Gap along one axis between a point at offset f inside its cell and the cell o cells away."""
    if o > 0:
        return o * c - f
    if o < 0:
        return f - (o + 1) * c
    return 0.0


@inline
def pair_bound(ha, hb, k1, k2, c0, l1, l2, e0):
    """The largest separation at which a pass needs (a, b): the larger of two linear bounds
    k1 h_a + k2 h_b + c0 (short range) and l1 h_a + l2 h_b + e0 (long range, or zero)."""
    b1 = k1 * ha + k2 * hb + c0
    b2 = l1 * ha + l2 * hb + e0
    return b1 if b1 > b2 else b2


def pair_reach(ha, hb, lb):
    """pair_bound with a pass's bound lb = (k1, k2, c0, l1, l2, e0) (base.long_bound) as one tuple."""
    return pair_bound(ha, hb, lb[0], lb[1], lb[2], lb[3], lb[4], lb[5])


def axis_list(d, x, lo, c, n, reach, periodic, axt, axg):
    """Fill row d of axt / axg with the cells of axis d within ``reach`` of coordinate x and
    their gaps, in increasing order; return their count.  A periodic axis whose stencil would
    wrap onto itself is scanned once, cell by cell, at each cell's nearest image, so no pair is
    counted twice.  axt, axg: scratch (3, K) arrays of the loop shell (NumPy on the CPU,
    cuda.local.array on the GPU; the shell checks that K holds every list of the pair passes:
    a list longer than K, possible only for a point particle whose sampling length has doubled
    past the grid, is cut at K rather than written past the scratch)."""
    k = int(math.floor((x - lo) / c))
    if k < 0:
        k = 0
    elif k >= n:
        k = n - 1
    f = x - lo - k * c
    L = int(reach / c) + 1
    cnt = 0
    if periodic and 2 * L + 1 >= n:
        for t in range(n):
            o = t - k
            g = axis_gap(o, f, c)
            g2 = axis_gap(o - n, f, c)
            g3 = axis_gap(o + n, f, c)
            if g2 < g:
                g = g2
            if g3 < g:
                g = g3
            if g < reach and cnt < axt.shape[1]:
                axt[d, cnt] = t
                axg[d, cnt] = g
                cnt += 1
    else:
        for o in range(-L, L + 1):
            t = k + o
            if periodic:
                t = t % n
            elif t < 0 or t >= n:
                continue
            g = axis_gap(o, f, c)
            if g < reach and cnt < axt.shape[1]:
                axt[d, cnt] = t
                axg[d, cnt] = g
                cnt += 1
    return cnt


@inline
def cell_in_reach(cell, cell_start, hmax, ha, k1, k2, c0, l1, l2, e0, gap2):
    """A cell to visit: it holds particles, and its box (squared gap gap2 from the particle) lies
    within the pair bound of the largest h it holds."""
    if cell_start[cell + 1] == cell_start[cell]:
        return False
    b = pair_bound(ha, hmax[cell], k1, k2, c0, l1, l2, e0)
    return gap2 < b * b


@inline
def wrap_coordinate(x, lo, length):
    """x brought into the periodic box [lo, lo + length) along one axis (the drift, the point
    particles' move and the rigid children's placement)."""
    y = x - lo
    y -= length * math.floor(y / length)
    if y >= length:  # round-off at the upper edge
        y -= length
    return lo + y


@inline
def min_image(d, length, periodic):
    if periodic:
        half = 0.5 * length
        if d > half:
            return d - length
        if d < -half:
            return d + length
    return d


@inline
def separation(xa, ya, za, pos, b, length, periodic):
    """x_a - x_b (minimum image on periodic axes) and its squared length."""
    dx = min_image(xa - pos[0, b], length[0], periodic[0])
    dy = min_image(ya - pos[1, b], length[1], periodic[1])
    dz = min_image(za - pos[2, b], length[2], periodic[2])
    return dx, dy, dz, dx * dx + dy * dy + dz * dz


@inline
def flip(img, nax, dx, dy, dz):
    """Separation from a query point to b -> separation x_a - R x_b (normal component reversed)."""
    if img == IMG_NONE:
        return dx, dy, dz
    if nax == 0:
        return -dx, dy, dz
    if nax == 1:
        return dx, -dy, dz
    return dx, dy, -dz


@inline
def image_query(img, xa, ya, za, nax, par, reach):
    """The point whose ordinary neighbours are a's wall images (physics.boundary): a reflected
    through the wall plane; ok = False when there is no wall or it is out of reach."""
    if img == IMG_NONE:
        return True, xa, ya, za
    yp = par.wall_pos
    if nax == 0:
        dist = abs(xa - yp)
    elif nax == 1:
        dist = abs(ya - yp)
    else:
        dist = abs(za - yp)
    if not par.wall_on or dist >= reach:
        return False, xa, ya, za
    if nax == 0:
        return True, mirror_coordinate(xa, yp), ya, za
    if nax == 1:
        return True, xa, mirror_coordinate(ya, yp), za
    return True, xa, ya, mirror_coordinate(za, yp)


@inline
def stencil_lists(xq, yq, zq, reach, lo, csize, ncell, periodic, axt, axg):
    """The three per-axis cell lists of a query point (axis_list); their counts."""
    ncx = axis_list(0, xq, lo[0], csize[0], ncell[0], reach, periodic[0], axt, axg)
    ncy = axis_list(1, yq, lo[1], csize[1], ncell[1], reach, periodic[1], axt, axg)
    ncz = axis_list(2, zq, lo[2], csize[2], ncell[2], reach, periodic[2], axt, axg)
    return ncx, ncy, ncz


@inline
def visit_cell(j, ncx, ncy, ncell, axt, axg, cell_start, hmax, ha, k1, k2, c0, l1, l2, e0):
    """Cell j of a stencil, j = jx + ncx (jy + ncy jz) (x fastest, then y, then z), or -1 when it
    is empty or out of the pair bound (cell_in_reach).  Every pass loops
    ``for j in range(ncx * ncy * ncz)`` over its query point's stencil_lists."""
    jx = j % ncx
    jyz = j // ncx
    jy = jyz % ncy
    jz = jyz // ncy
    gx = axg[0, jx]
    gy = axg[1, jy]
    gz = axg[2, jz]
    cell = axt[0, jx] + ncell[0] * (axt[1, jy] + ncell[1] * axt[2, jz])
    if cell_in_reach(cell, cell_start, hmax, ha, k1, k2, c0, l1, l2, e0, gx * gx + (gy * gy + gz * gz)):
        return cell
    return -1


class Stencil(NamedTuple):
    """One query point of a gather's walk (walk_image): the point (the particle itself, or its
    wall image) and its per-axis cell counts (their lists in the scratch axt / axg)."""

    xq: float
    yq: float
    zq: float
    ncx: int
    ncy: int
    ncz: int


@inline
def walk_image(img, xa, ya, za, reach, par, grid, axt, axg):
    """The gather's neighbour walk, image img of the point (xa, ya, za): 0 the point itself, 1 its
    wall image (image_query).  Returns its Stencil, with no cells when the wall is out of reach;
    a pass walks ``for img in range(2)`` (the Shepard gathers only the point itself), then
    ``for j in range(ncx * ncy * ncz)`` over walk_cell, so every sum is added in the same order
    wherever the walk runs.  (A walk written as one function that returns the next cell was
    measured 5-7 % slower on two threads, none on one.)"""
    lo, length, periodic, csize, ncell, cell_start, hmax = grid
    ok, xq, yq, zq = image_query(img, xa, ya, za, par.normal_axis, par, reach)
    if not ok:
        return Stencil(xq, yq, zq, 0, 0, 0)
    ncx, ncy, ncz = stencil_lists(xq, yq, zq, reach, lo, csize, ncell, periodic, axt, axg)
    return Stencil(xq, yq, zq, ncx, ncy, ncz)


@inline
def walk_cell(j, st, ha, bound, grid, axt, axg):
    """The cell at stencil position j of a walk's Stencil st, or -1 where visit_cell skips it
    (empty, or beyond the pair bound ``bound`` = (k1, k2, c0, l1, l2, e0) at h = ha).  The
    passes then loop over the cell's particles themselves: returning its range instead, empty
    for a skipped cell, measured 4 % slower density and rates passes on two threads."""
    k1, k2, c0, l1, l2, e0 = bound
    return visit_cell(j, st.ncx, st.ncy, grid[4], axt, axg, grid[5], grid[6], ha, k1, k2, c0, l1, l2, e0)


@inline
def tile_stencil(img, c, hc, hmax_all, lb, par, lo, csize, ncell, periodic, axt, axg):
    """The stencil of a whole cell (the GPU's tiles strategy: a block of threads takes cell c's
    particles and stages each neighbour cell once for all of them): the cells within the reach of
    any point of cell c's box, or of the box's wall image (img), hc the largest h in cell c.
    Returns (ok, ncx, ncy, ncz) with the per-axis lists in axt / axg as stencil_lists, each gap
    lowered to the smallest over the box, so visit_cell(..., hc, ...) keeps every cell that any
    particle of c would visit; each pair is then tested at its own separation, so the pairs met
    are exactly the gather's (only their order may differ)."""
    kx = c % ncell[0]
    ky = (c // ncell[0]) % ncell[1]
    kz = c // (ncell[0] * ncell[1])
    hw = 0.5 * max(csize[0], max(csize[1], csize[2]))
    reach = pair_reach(hc, hmax_all, lb) + hw
    xc = lo[0] + (kx + 0.5) * csize[0]
    yc = lo[1] + (ky + 0.5) * csize[1]
    zc = lo[2] + (kz + 0.5) * csize[2]
    ok, xq, yq, zq = image_query(img, xc, yc, zc, par.normal_axis, par, reach)
    if not ok:
        return False, 0, 0, 0
    ncx, ncy, ncz = stencil_lists(xq, yq, zq, reach, lo, csize, ncell, periodic, axt, axg)
    nc = (ncx, ncy, ncz)
    for d in range(3):
        for j in range(nc[d]):
            g = axg[d, j] - 0.5 * csize[d]
            axg[d, j] = g if g > 0.0 else 0.0
    return True, ncx, ncy, ncz


@inline
def row_run(row, jx, ncx, ncy, ncell, axt, axg, cell_start, hmax, ha, k1, k2, c0, l1, l2, e0):
    """From position jx of stencil row ``row`` (the cells jx = 0..ncx-1 at fixed y and z,
    j = jx + ncx row as visit_cell), the next run of cells adjacent in memory: the first cell
    visit_cell keeps, and the cells after it while their x index goes up by one, to the last kept.
    Returns (b0, b1, jx_next): the particles [b0, b1) of the run (cells between two kept ones come
    along: a pair out of range is refused by its own test) and where the next run starts; b0 = b1
    when the row has no kept cell left.  The tiles stage a whole run at a time (fewer, fuller
    tiles and barriers than cell by cell)."""
    j0 = ncx * row
    while jx < ncx and visit_cell(j0 + jx, ncx, ncy, ncell, axt, axg, cell_start, hmax, ha, k1, k2, c0, l1, l2, e0) < 0:
        jx += 1
    if jx >= ncx:
        return 0, 0, ncx
    first = visit_cell(j0 + jx, ncx, ncy, ncell, axt, axg, cell_start, hmax, ha, k1, k2, c0, l1, l2, e0)
    last = first
    jx += 1
    while jx < ncx and axt[0, jx] == axt[0, jx - 1] + 1:
        cell = visit_cell(j0 + jx, ncx, ncy, ncell, axt, axg, cell_start, hmax, ha, k1, k2, c0, l1, l2, e0)
        if cell >= 0:
            last = cell
        jx += 1
    return cell_start[first], cell_start[last + 1], jx


def tile_next(cur, c, hc, hmax_all, lb, par, lo, csize, ncell, periodic, cell_start, hmax, axt, axg):
    """The tiles' walk over cell c's stencil, one run of particles at a time: cur = (img, row, jx,
    ncx, ncy, ncz) says where the walk stands (start from (-1, 0, 0, 0, 0, 0)); returns
    (b0, b1, cur) with [b0, b1) the next run (row_run), the real cells' runs first and then the
    wall image's (tile_stencil), and b0 = -1 when the walk is over.  Every thread of a block takes
    the same walk (it depends on the cell only), so they meet at the same barriers."""
    img, row, jx, ncx, ncy, ncz = cur
    while True:
        if img < 0 or row >= ncy * ncz:
            img += 1
            if img >= 2:
                return -1, -1, (img, row, jx, ncx, ncy, ncz)
            ok, ncx, ncy, ncz = tile_stencil(img, c, hc, hmax_all, lb, par, lo, csize, ncell, periodic, axt, axg)
            row = 0
            jx = 0
            if not ok:
                ncy = 0
            continue
        if jx >= ncx:
            row += 1
            jx = 0
            continue
        k1, k2, c0, l1, l2, e0 = lb
        b0, b1, jx = row_run(row, jx, ncx, ncy, ncell, axt, axg, cell_start, hmax, hc, k1, k2, c0, l1, l2, e0)
        if b1 > b0:
            return b0, b1, (img, row, jx, ncx, ncy, ncz)


@inline
def cell_of(x, y, z, lo, csize, ncell):
    """The cell holding a point (clamped into the grid: the run's domain check stops a particle
    that has left a non-periodic box before the cells are built)."""
    c = 0
    stride = 1
    xs = (x, y, z)
    for d in range(3):
        k = int(math.floor((xs[d] - lo[d]) / csize[d]))
        if k < 0:
            k = 0
        elif k >= ncell[d]:
            k = ncell[d] - 1
        c += k * stride
        stride *= ncell[d]
    return c


def cell_hmax(c, cell_start, h):
    """The largest h in cell c (0 for an empty cell)."""
    mx = 0.0
    for j in range(cell_start[c], cell_start[c + 1]):
        if h[j] > mx:
            mx = h[j]
    return mx
