"""Signs and factors of the pair terms, fixed by conservation (docs/model.md §3).

The semi-discrete rates must satisfy, for any state of an isolated periodic box,
    sum_a m_a a_a = 0                      (momentum, to round-off)
    sum_a m_a (v_a . a_a + du_a/dt) = 0    (total energy E = sum m (u + v^2/2))
"""

import math

import numpy as np
import pytest

from coffeering.backends.cpu import CPUBackend
from coffeering.config import Case
from coffeering.physics import pairs
from coffeering.physics import params as P
from coffeering.sim import Simulation

from .helpers import params_for, random_state


def rates_of(dim, korteweg=0.0, mode="adaptive", seed=1, isothermal=False, grad_h=False):
    st, dom = random_state(dim=dim, n_side=12 if dim == 2 else 6, seed=seed)
    case, par = params_for(dim, fluid__korteweg=korteweg, thermal__isothermal=isothermal)

    mode = P.LR_MODES[mode]
    par = P.replace(par, lr_mode=mode, grad_h=grad_h, lr_length=1.8)
    be = CPUBackend(dom, par, dim, 1.8)
    be.reach_check = False  # tiny box: the identities hold for any box, minimum image or not
    be.sort(st)
    be.density(st, update_h=False)
    st.u[: st.n] = case.cv() * st.T[: st.n] - case.fluid.alpha * st.rho_lr[: st.n]
    be.rates(st, st.vel)
    return st


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("korteweg", [0.0, 50.0])
@pytest.mark.parametrize(
    "mode,grad_h",
    [("adaptive", False), ("adaptive", True), ("fixed", False), ("hybrid", False), ("variational", False)],
)
def test_rates_conserve_momentum_and_energy(dim, korteweg, mode, grad_h):
    st = rates_of(dim, korteweg, mode, grad_h=grad_h)
    n = st.n
    m = st.m[:n]
    f = st.acc[:, :n] * m
    scale_p = np.abs(f).sum()
    assert np.abs(f.sum(axis=1)).max() < 1e-12 * scale_p
    work = (st.vel[:, :n] * st.acc[:, :n]).sum(0) * m
    heat = st.dudt[:n] * m
    scale_e = np.abs(work).sum() + np.abs(heat).sum()
    assert abs(work.sum() + heat.sum()) < 1e-11 * scale_e


@pytest.mark.parametrize("mode", ["fixed", "adaptive", "variational"])
def test_rigid_childrens_uncarried_work_is_what_the_books_get(mode, dim=2):
    """A rigid body against a wall, moving rigidly: its children take no thermal share of their
    pairs' pressure work (a child is not compressed), so sum m (v . a + du/dt) over the box is
    no longer zero but must equal the children's booked p_solid, with the wall images and the
    other bodies' children included (missing the image pairs, the books were off by 0.4 % of
    the box's work rate here); the wall's books p_wall stay zero (isothermal, no friction)."""
    import types

    st, dom = random_state(dim=dim, n_side=24, seed=4)
    case, par = params_for(dim, thermal__isothermal=True)
    par = P.replace(par, lr_mode=P.LR_MODES[mode], lr_factor=2.0, lr_length=1.8, eta_l=1e-30, eta_v=1e-30)
    dom.periodic[dim - 1] = False
    dom.wall = True
    par = P.replace(par, wall_on=True, wall_pos=0.0, wall_w=1.5, wall_r0=0.1, wall_d=1.0)
    n = st.n
    centre = np.array([4.5, 1.5, 0.0])
    d = st.pos[:, :n] - centre[:, None]
    d[2] = 0.0
    child = np.sqrt((d * d).sum(0)) < 1.6
    st.kind[:n][child] = P.KIND_RIGID
    st.body[:n][child] = 0
    st.ref[:, :n][:, child] = d[:, child]
    V, omega = np.array([1.3, -0.7, 0.0]), np.array([0.0, 0.0, 2.1])
    st.vel[:, :n][:, child] = V[:, None] + np.cross(omega, d[:, child].T).T
    st.e[:n] = case.cv() * st.T[:n]
    be = CPUBackend(dom, par, dim, 1.8)
    be.bodies = types.SimpleNamespace(X=centre[:, None].copy(), radius=np.array([1.6]))
    be.reach_check = False
    be.sort(st)
    be.density(st, update_h=mode == "variational", iterations=40)
    be.rates(st, st.vel)
    m = st.m[:n]
    work = (st.vel[:, :n] * st.acc[:, :n]).sum(0) * m
    heat = st.dudt[:n] * m
    scale = np.abs(work).sum() + np.abs(heat).sum()
    rigid = st.kind[:n] == P.KIND_RIGID
    solid = st.p_solid[:n][rigid].sum()
    assert abs(st.p_solid[:n][~rigid]).max() == 0.0
    assert abs(solid) > 1e-3 * scale  # the children's share matters here
    assert abs(st.p_wall[:n].sum()) < 1e-14 * scale
    assert abs(work.sum() + heat.sum() - solid) < 1e-13 * scale


def test_conduction_moves_heat_from_hot_to_cold_and_conserves_it():
    # two particles: the hotter one loses energy at the rate the colder gains it
    r, h = 0.7, 0.9
    from coffeering.physics.kernels import kernel_hyperbolic_dwdr

    g = kernel_hyperbolic_dwdr(r, h, 2)  # (x_a - x_b) . grad_a W = r dW/dr
    ka, kb, m, ra, rb, Ta, Tb = 3.0, 1.0, 0.5, 1.2, 0.9, 0.8, 0.6
    qa = pairs.heat_flux_cleary(ka, kb, m, ra, rb, Ta, Tb, r * g, r * r, h, 0.01)
    qb = pairs.heat_flux_cleary(kb, ka, m, rb, ra, Tb, Ta, r * g, r * r, h, 0.01)
    assert qa < 0 < qb
    assert qa * m + qb * m == pytest.approx(0.0, abs=1e-15)
    expected = 2 * (2 * ka * kb / (ka + kb)) * m * r * g * (Ta - Tb) / (ra * rb * (r * r + 0.01 * h * h))
    assert qa == pytest.approx(expected, rel=1e-14)


def _conduction_ratio(dim, dx, L, norm):
    """de/dt of a temperature wave dT sin(k x) on the liquid's lattice at rest (one rates pass),
    over its continuum value -kappa k^2 dT / rho with rho = m / dx^d, the mass per volume."""
    import math

    from coffeering.validation.particles import flow_case

    data = flow_case(dim, dx, L, 0.0).model_dump()
    data["particles"]["rigid"] = []
    data["initial"]["velocity"] = None
    data["thermal"]["isothermal"] = False
    data["numerics"]["laplacian_norm"] = norm
    case = Case.model_validate(data)
    sim = Simulation(case)
    st = sim.state
    n = st.n
    k = 2 * math.pi / L
    dT = 0.01
    st.e[:n] = case.cv() * (case.initial.temperature + dT * np.sin(k * st.pos[0, :n]))
    sim.push()
    sim.backend.temperature(st)
    sim._rates()
    st = sim.state
    amplitude = 2 * np.mean(st.dedt[:n] * np.sin(k * st.pos[0, :n]))
    kappa = case.fluid.kappa_liquid
    return amplitude / (-kappa * k * k * dT / (st.m[0] / dx**dim)), sim.par.lap_norm


def test_conduction_converges_to_the_continuum_with_the_lattice_norm():
    """The conduction pair sum of a temperature wave converges to kappa lap T / rho as (k h)^2 with
    the lattice normalisation (cases.lattice.laplacian_norm; measured 2D 0.9940 at kh 0.28, 0.9985
    at kh 0.14), and to 1/norm of it without (the bare sums: 0.9170, 0.9211 -> 0.9225 in 2D)."""
    from coffeering.cases.lattice import laplacian_norm

    coarse, norm = _conduction_ratio(2, 0.25, 10.0, True)
    fine, _ = _conduction_ratio(2, 0.125, 10.0, True)
    bare, one = _conduction_ratio(2, 0.125, 10.0, False)
    assert norm == pytest.approx(laplacian_norm(2, 1.8, 0.01), rel=1e-15) and one == 1.0
    assert abs(coarse - 1) < 0.01 and abs(fine - 1) < 0.003
    assert abs(coarse - 1) > 2.5 * abs(fine - 1)  # second order in k h
    assert bare * norm == pytest.approx(fine, rel=1e-12)  # the factor is the only difference


def test_pressure_pair_is_repulsive_and_cohesion_attractive():
    # b at +x from a: grad_a W points towards b (negative x-component along x_ab < 0 direction)
    gx = 0.3  # grad_a W_ab for x_ab = x_a - x_b = -|r| e_x points along +x (towards b)
    S = (-1.0, -1.0, -1.0, 0.0, 0.0, 0.0)  # pure pressure: S = -p/rho^2 I
    fx, _, _, _ = pairs.pair_stress_rate(S, S, 1.0, 0.0, 0.0, 0.0, gx, 0.0, 0.0)
    assert fx < 0  # pushed away from b
    cx, _, _, _ = pairs.pair_cohesion_rate(2.0, 1.0, 0.0, 0.0, 0.0, gx, 0.0, 0.0)
    assert cx > 0  # pulled towards b
    # cohesion with C = alpha I through the general tensor form is the same term
    C = (2.0, 2.0, 2.0, 0.0, 0.0, 0.0)
    assert pairs.pair_stress_rate(C, C, 1.0, 0.1, 0.2, 0.0, gx, 0.1, 0.0) == pytest.approx(
        pairs.pair_cohesion_rate(2.0, 1.0, 0.1, 0.2, 0.0, gx, 0.1, 0.0), rel=1e-14
    )


@pytest.mark.parametrize("dim", [2, 3])
def test_viscous_pair_continuum_limit(dim):
    """On a lattice, the pairwise viscous sum of a quadratic velocity field reproduces
    (eta/rho)(lap v + grad div v), the divergence of eta (grad v + grad v^T) (docs/model.md §3), for a
    field with both parts non-zero: within 3 % for a wide kernel (h = 3 dx), where the lattice
    sums approach the kernel's moments.  At the default h = 1.8 dx the 2D lattice's second moment
    sum_b V_b F r^2 / d is 0.961 (3D 0.983) and its fourth moments are anisotropic by up to 9 %:
    the operator is that much weaker on a perfect 2D lattice (checked below as a bound)."""
    eta = 0.7
    for eps_k, tol in ((3.0, 0.03), (1.8, 0.1)):
        _check_viscous_lattice(dim, eps_k, eta, tol)


def _check_viscous_lattice(dim, eps_k, eta, tol):
    import itertools

    from coffeering.cases.lattice import lattice_kernel_sum
    from coffeering.physics.kernels import kernel_hyperbolic_dwdr

    S = lattice_kernel_sum(dim, eps_k)  # rho dx^d / m on the lattice (dx = 1, m = 1)
    rho = S
    rng = np.random.default_rng(3)
    B = rng.normal(size=(dim, dim, dim))
    B = 0.5 * (B + B.transpose(0, 2, 1))  # v_i = sum_jk B_ijk x_j x_k
    expected = np.zeros(3)
    for i in range(dim):
        lap = 2 * np.trace(B[i])
        graddiv = sum(2 * B[j, j, i] for j in range(dim))
        expected[i] = eta / rho * (lap + graddiv)
    acc = np.zeros(3)
    n = int(2 * eps_k) + 1
    for idx in itertools.product(range(-n, n + 1), repeat=dim):
        if not any(idx):
            continue
        xb = np.array(idx, float)
        r = np.linalg.norm(xb)
        if r >= 2 * eps_k:
            continue
        vb = np.einsum("ijk,j,k->i", B, xb, xb)
        v = np.zeros(3)
        v[:dim] = -vb  # v_a - v_b with v_a = 0 at the origin
        x = np.zeros(3)
        x[:dim] = -xb  # x_a - x_b
        xg = r * kernel_hyperbolic_dwdr(r, eps_k, dim)  # x_ab . grad_a W_ab
        f = pairs.viscous_pair(1.0, eta, eta, rho, rho, xg, r * r, eps_k, 0.0, *x, *v, dim)
        acc += np.array(f[:3])
        assert f[3] >= -1e-15 or np.dot(v, v) == 0  # friction heats
    np.testing.assert_allclose(acc[:dim], expected[:dim], rtol=tol, atol=tol * np.abs(expected).max())


def test_viscous_pair_antisymmetric_and_dissipative():
    rng = np.random.default_rng(0)
    for _ in range(20):
        x = rng.normal(size=3)
        v = rng.normal(size=3)
        r2 = float(x @ x)
        xg = -0.3 * r2  # x.grad W < 0
        ma, mb, ra, rb, ea, eb = 1.3, 0.7, 0.9, 1.2, 0.5, 0.8
        fa = pairs.viscous_pair(mb, ea, eb, ra, rb, xg, r2, 1.0, 0.01, *x, *v, 3)
        fb = pairs.viscous_pair(ma, eb, ea, rb, ra, xg, r2, 1.0, 0.01, *(-x), *(-v), 3)
        np.testing.assert_allclose(ma * np.array(fa[:3]), -mb * np.array(fb[:3]), rtol=1e-12, atol=1e-14)
        assert fa[3] > 0 and ma * fa[3] == pytest.approx(mb * fb[3], rel=1e-12)
        # the heat is the kinetic energy the pair loses: m_a a_a . v_a + m_b a_b . v_b = -m_a heat_a
        assert ma * np.dot(fa[:3], v) == pytest.approx(-ma * fa[3], rel=1e-12)


def test_stress_pressure_formula():
    rho, T, beta, kbar = 1.2, 0.7, 0.58, 32846.0
    S = pairs.stress_pressure(rho, T, beta, kbar, 0.0)
    p_r = rho * kbar * T / (1 - beta * rho)
    assert S[0] == S[1] == S[2] == pytest.approx(-p_r / rho**2)
    assert S[3:] == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("dim", [2, 3])
def test_friction_rate_of_the_bulk_lattice_is_the_viscous_limits(dim):
    """The rates pass's friction-rate sum gamma_a = sum_b (d + 3) c_ab (the friction step limit's,
    integration.step_limit_particle) on the liquid's lattice at rest equals K eta / (rho h^2), K =
    cases.lattice.friction_norm: the friction limit C K / gamma is then the viscous limit
    C rho h^2 / eta in the bulk, so it changes nothing away from bodies."""
    from coffeering.cases.lattice import friction_norm

    data = {
        "dim": dim,
        "case": {"kind": "periodic_box", "dx": 0.5, "box": [8.0] * dim},
        "initial": {"relax_steps": 0},
        "thermal": {"isothermal": True},
        "body": {"gravity": 0.0},
    }
    sim = Simulation(Case.model_validate(data))
    st, par = sim.state, sim.par
    n = st.n
    eta = par.lap_norm * par.eta_l
    K = st.friction[:n] * st.rho[:n] * st.h[:n] ** 2 / eta
    K0 = friction_norm(dim, sim.case.numerics.smoothing_factor, par.cond_eps)
    assert K0 > 10.0
    assert np.abs(K / K0 - 1.0).max() < 1e-9


@pytest.mark.parametrize("dim, n", [(2, 16), (3, 10)])
def test_fastest_friction_mode_of_the_lattice(dim, n):
    """cases.lattice.friction_mode_ratio, xi = lambda_max / gamma from the modes' formula, against
    the largest eigenvalue of the friction operator assembled pair by pair from
    physics.pairs.viscous_pair on a periodic lattice of n^d unit masses at rest (h, rho of the
    lattice's fixed point): equal in 2D, where the fastest mode (k = (0, pi)) lies on the periodic
    lattice's wave vectors; in 3D it lies between them (|k| about 2.5), so the lattice's is the
    largest of those it has: below xi and within 1 % of it."""
    import itertools

    from coffeering.cases.lattice import _lattice_at_rest, friction_mode_ratio
    from coffeering.physics.kernels import kernel_hyperbolic_dwdr

    eps = 0.01
    h, _, S = _lattice_at_rest(dim, 1.8)
    reach = int(math.ceil(2.0 * h))
    offsets = [o for o in itertools.product(range(-reach, reach + 1), repeat=dim) if any(o)]
    cells = list(itertools.product(range(n), repeat=dim))
    index = {c: i for i, c in enumerate(cells)}
    L = np.zeros((dim * len(cells), dim * len(cells)))
    gamma = 0.0
    for o in offsets:
        x = np.array(o, dtype=float)
        r = float(np.linalg.norm(x))
        x_dot_grad = r * kernel_hyperbolic_dwdr(r, h, dim)
        if x_dot_grad >= 0.0:
            continue
        gamma += (dim + 3) * pairs.viscous_coefficient(1.0, 1.0, 1.0, S, S, x_dot_grad, r * r, h, eps)
        # the acceleration of a for each unit relative velocity component: the pair's 2x2 block
        d3 = (*x, 0.0, 0.0)[:3]
        block = np.zeros((dim, dim))
        for j in range(dim):
            v = [0.0, 0.0, 0.0]
            v[j] = 1.0
            acc = pairs.viscous_pair(1.0, 1.0, 1.0, S, S, x_dot_grad, r * r, h, eps, *d3, *v, dim)
            block[:, j] = -np.array(acc[:dim])
        for c in cells:
            a = index[c]
            b = index[tuple((ci - oi) % n for ci, oi in zip(c, o, strict=True))]
            L[dim * a : dim * a + dim, dim * a : dim * a + dim] += block
            L[dim * a : dim * a + dim, dim * b : dim * b + dim] -= block
    lam = np.linalg.eigvalsh(0.5 * (L + L.T))[-1]
    xi = friction_mode_ratio(dim, 1.8, eps)
    if dim == 2:
        assert lam / gamma == pytest.approx(xi, rel=1e-10)
        assert xi == pytest.approx(0.8448, abs=1e-4)
    else:
        assert 0.99 * xi < lam / gamma <= xi * (1 + 1e-12)
        assert xi == pytest.approx(0.5813, abs=1e-4)
