"""The variational cohesive mode in the passes (numerics.long_range.mode: variational) against the
time derivatives of its energies: with h solved from its gather equation, each particle's cohesive
energy rate is -alpha d rho~_a/dt and its thermal rate (p_a/rho_a^2) d rho_a/dt, both checked
against central differences of the density sums along the velocities.  With the energy identity
of tests/test_energy.py (sum m (v . a + du) = 0 for any v) that makes the force the exact gradient
of the total energy: no term of it is missing (physics.pairs.cohesion_variational_pair)."""

import numpy as np
import pytest

from coffeering.backends.cpu import CPUBackend
from coffeering.physics import params as P

from .helpers import params_for, random_state


def solved(dim, shift=0.0, wall=False):
    """A two-phase random state (h varying twofold) moved by ``shift`` times its velocities, its h
    solved from the gather equation to round-off, the sums taken with that h; by particle id.
    ``wall``: a wall (w = 1.5) at y = 0 instead of the periodic y, and the top rows buffer
    particles (outside rho~, inside the gather density); "patch": the wall's factor a patch
    (1.5 within 4 of x = 10, 0.6 outside, an edge 1 wide)."""
    st, dom = random_state(dim=dim, n_side=40, seed=4)
    # isothermal: no conduction; the friction negligible (its harmonic mean needs eta > 0)
    case, par = params_for(dim, thermal__isothermal=True)
    par = P.replace(par, lr_mode=P.LR_VARIATIONAL, lr_factor=2.0, eta_l=1e-30, eta_v=1e-30)
    n = st.n
    if wall:
        dom.periodic[dim - 1] = False
        dom.wall = True
        par = P.replace(par, wall_on=True, wall_pos=0.0, wall_w=1.5, wall_r0=0.1, wall_d=1.0)
        st.kind[:n][st.pos[dim - 1, :n] > dom.length[dim - 1] - 1.5] = P.KIND_BUFFER
    if wall == "patch":
        par = P.replace(par, pattern=True, pat_radius=4.0, pat_in=1.5, pat_out=0.6, pat_width=1.0, pat_c0=10.0)
    st.pos[:dim, :n] += shift * st.vel[:dim, :n]
    st.pos[:dim, :n] %= dom.length[:dim, None]
    st.e[:n] = case.cv() * st.T[:n]
    be = CPUBackend(dom, par, dim, 1.8)
    be.reach_check = False  # h overshoots on its way to the solution: checked once solved
    be.sort(st)
    be.density(st, update_h=True, iterations=40)
    # every pair within one periodic image (the sums are smooth functions of the positions)
    assert be.reach(float(st.h[:n].max())) < 0.5 * dom.length[0]
    be.rates(st, st.vel)
    order = np.argsort(st.pid[:n])
    return st, par, order


@pytest.mark.parametrize("wall", [False, True, "patch"])
def test_variational_rates_are_the_energies_time_derivatives(wall, dim=2):
    st, par, o = solved(dim, wall=wall)
    n = st.n
    m = st.m[:n][o]
    h, rho = st.h[:n][o], st.rho[:n][o]
    # h solves h = eps_k (m / rho)^(1/d) with the sums taken at that h
    assert np.abs(h / (1.8 * (m / rho) ** (1.0 / dim)) - 1.0).max() < 1e-12
    assert h.max() / h.min() > 2.0  # the phases' lengths differ: the phi terms matter
    dc = (st.dudt[:n] - st.dedt[:n])[o]  # the cohesive part: -alpha d rho~/dt
    de = st.dedt[:n][o]
    eps = 1e-6
    plus, _, op = solved(dim, eps, wall)
    minus, _, om = solved(dim, -eps, wall)
    drt = (plus.rho_lr[:n][op] - minus.rho_lr[:n][om]) / (2 * eps)
    drho = (plus.rho[:n][op] - minus.rho[:n][om]) / (2 * eps)
    scale_c = np.abs(par.alpha * drt).max()
    err_c = np.abs(dc + par.alpha * drt).max() / scale_c
    p_over = (par.kbar * st.T[:n][o] / (1.0 - par.beta * rho)) / rho  # p_r / rho^2
    scale_e = np.abs(p_over * drho).max()
    err_e = np.abs(de - p_over * drho).max() / scale_e
    print(f"cohesive rate error {err_c:.2e}, thermal rate error {err_e:.2e} (of the largest)")
    assert err_c < 1e-6 and err_e < 1e-6
    # the total cohesive energy's rate, from the sums of the particles' shares
    assert np.sum(m * dc) == pytest.approx(-par.alpha * np.sum(m * drt), rel=1e-6)
