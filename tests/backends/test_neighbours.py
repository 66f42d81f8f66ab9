"""The cell-list search with adaptive h against brute force over every pair."""

import numpy as np
import pytest

from coffeering.backends.cpu import CPUBackend
from coffeering.physics.kernels import kernel_hyperbolic_w

from ..helpers import params_for, random_state


def brute_density(st, dom, dim, mode, H_factor=2.0, H_length=1.8):
    n = st.n
    x = st.pos[:, :n]
    rho = np.zeros(n)
    rho_lr = np.zeros(n)
    pairs = 0
    for a in range(n):
        d = x[:, a : a + 1] - x
        for k in range(dim):
            L = dom.length[k]
            d[k] -= L * np.round(d[k] / L)
        r = np.sqrt((d * d).sum(0))
        hab = 0.5 * (st.h[a] + st.h[:n])
        Hab = H_factor * hab if mode == "adaptive" else np.maximum(H_length, hab)
        for b in range(n):
            inside = False
            if r[b] < 2 * hab[b]:
                rho[a] += st.m[b] * kernel_hyperbolic_w(r[b], hab[b], dim)
                inside = True
            if r[b] < 2 * Hab[b]:
                rho_lr[a] += st.m[b] * kernel_hyperbolic_w(r[b], Hab[b], dim)
                inside = True
            if inside and b != a:
                pairs += 1
    return rho, rho_lr, pairs


@pytest.mark.parametrize("mode", ["adaptive", "hybrid"])
@pytest.mark.parametrize("dim,n_side,box_scale", [(2, 16, 1.0), (2, 10, 1.0), (3, 7, 1.0), (2, 12, 2.5)])
def test_density_matches_brute_force(dim, n_side, box_scale, mode):
    st, dom = random_state(dim=dim, n_side=n_side, seed=dim + n_side, box_scale=box_scale)
    case, par = params_for(dim)
    from coffeering.physics import params as P

    par = P.replace(par, lr_mode=P.LR_ADAPTIVE if mode == "adaptive" else P.LR_HYBRID, lr_length=1.8)
    be = CPUBackend(dom, par, dim, 1.8)
    be.reach_check = False  # small boxes keep brute force cheap; both sides use the minimum image
    pid_before = st.pid.copy()
    be.sort(st)
    assert sorted(st.pid) == sorted(pid_before)  # a permutation, nothing lost
    be.density(st, update_h=False)
    ref, ref_lr, pairs = brute_density(st, dom, dim, mode)
    np.testing.assert_allclose(st.rho[: st.n], ref, rtol=1e-12)
    np.testing.assert_allclose(st.rho_lr[: st.n], ref_lr, rtol=1e-12)
    assert be.pair_counts["density"] == pairs


def test_cells_follow_the_liquid_spacing():
    """Cells are sized by the smallest support, not the largest: a liquid particle does not scan
    the whole box even when the vapour h is several times larger."""
    st, dom = random_state(dim=2, n_side=40, seed=3)
    case, par = params_for(2)
    be = CPUBackend(dom, par, 2, 1.8)
    be.sort(st)
    csize, ncell, cell_start, _ = be._grid
    assert csize[0] <= 2.2 * st.h.min()
    assert ncell.prod() > 100


def test_sort_is_stable_and_deterministic():
    st1, dom = random_state(dim=2, n_side=12, seed=5)
    st2, _ = random_state(dim=2, n_side=12, seed=5)
    case, par = params_for(2)
    be = CPUBackend(dom, par, 2, 1.8)
    be.sort(st1)
    be.sort(st2)
    assert np.array_equal(st1.pid, st2.pid)
    cs = be._grid[2]
    for c in range(len(cs) - 1):  # within a cell, original order is kept
        ids = st1.pid[cs[c] : cs[c + 1]]
        assert np.all(np.diff(ids) > 0)
