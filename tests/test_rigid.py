"""Rigid bodies: exact momentum exchange, the rigid motion, contacts, fixed bodies, output."""

import numpy as np
import pytest

from coffeering.config import Case
from coffeering.sim import Simulation

from .helpers import FIXED_RANGE, in_fixed_range


def drop_with_bodies(bodies, **over):
    data = {
        "dim": 2,
        "case": {"kind": "drop", "dx": 0.25, "diameter": 8.0, "box_factor": 7.5},
        "initial": {"rho_liquid": "binodal", "relax_steps": 100},
        "body": {"gravity": 0.0},
        "particles": {"rigid": bodies},
    }
    data.update(over)
    # the fixed range: the bodies, not the range, are tested here (tests/helpers.py, FIXED_RANGE)
    return Case.model_validate(in_fixed_range(data))


def test_momentum_is_exchanged_exactly_between_fluid_and_bodies():
    """A periodic box without a wall: two free bodies thrown through the drop; the total momentum
    of fluid and bodies is conserved to round-off while each changes by orders of magnitude more."""
    sim = Simulation(drop_with_bodies([{"count": 2, "diameter": 2.0, "positions": [[30.0, 30.5], [33.0, 30.0]]}]))
    b = sim.bodies
    b.V[:, 0] = (2.0, 0.5, 0.0)
    b.omega[2, 1] = 3.0
    sim.backend.bodies_velocity(sim.state, sim.bodies)
    p0 = sim.totals()["momentum"].copy()
    scale = sim.state.momentum_scale() + float(np.sum(b.mass * np.linalg.norm(b.V, axis=0)))
    body0 = b.momentum().copy()
    worst = 0.0
    for _ in range(4):
        sim.run(steps=50)
        worst = max(worst, float(np.abs(sim.totals()["momentum"] - p0).max()))
    assert np.abs(b.momentum() - body0).max() > 1e-3 * scale  # the bodies did exchange momentum
    assert worst < 1e-10 * scale


def test_children_move_rigidly():
    sim = Simulation(drop_with_bodies([{"count": 1, "diameter": 2.0, "positions": [[30.0, 30.0]]}]))
    b = sim.bodies
    b.omega[2, 0] = 2.0
    sim.backend.bodies_velocity(sim.state, sim.bodies)
    sim.run(steps=40)
    st = sim.state
    kids = np.flatnonzero(st.body[: st.n] == 0)
    r = st.pos[:2, kids] - b.X[:2, [0]]
    # children keep their distance from the centre and move as V + omega x r
    np.testing.assert_allclose(np.linalg.norm(r, axis=0), np.linalg.norm(st.ref[:2, kids], axis=0), atol=1e-12)
    v = b.V[:2, [0]] + b.omega[2, 0] * np.array([-r[1], r[0]])
    np.testing.assert_allclose(st.vel[:2, kids], v, atol=1e-12)


def test_bodies_do_not_overlap():
    sim = Simulation(drop_with_bodies([{"count": 2, "diameter": 2.0, "positions": [[28.5, 30.0], [31.5, 30.0]]}]))
    b = sim.bodies
    b.V[0] = (20.0, -20.0)  # head on, fast
    sim.backend.bodies_velocity(sim.state, sim.bodies)
    closest = np.inf
    for _ in range(60):
        sim.run(steps=5)
        closest = min(closest, float(np.linalg.norm(b.X[:, 1] - b.X[:, 0])))
    assert closest >= 2.0  # the sum of the radii


def test_body_reaching_the_wall_stays():
    """The contact rule: a body whose surface comes within dx of the wall is stopped there and
    never moves again, whatever the fluid does (a body pushed at the wall through the liquid
    meets a lubrication film first; in a 2D drop at -5 it bounced back at a gap of 0.31)."""
    from coffeering.validation.wall import sessile_case

    case = sessile_case(0.5, 8.0, 0.0, 1.0, isothermal=True, relax_steps=50, long_range=FIXED_RANGE)
    data = case.model_dump()
    data["particles"]["rigid"] = [{"count": 1, "diameter": 1.0, "positions": [[30.0, 0.95]]}]
    sim = Simulation(Case.model_validate(data))
    b = sim.bodies
    assert not b.on_wall[0]  # placed with its surface 0.45 above the wall: within dx = 0.5
    b.V[:, 0] = (3.0, -5.0, 0.0)
    sim.backend.bodies_velocity(sim.state, sim.bodies)
    sim.advance()
    assert b.on_wall[0] and np.all(b.V[:, 0] == 0)
    x = b.X.copy()
    sim.run(steps=50)
    np.testing.assert_array_equal(b.X, x)
    assert b.X[1, 0] - b.radius[0] >= 0.0
    # the same throw on a frictionless wall (wall_friction 0): the body slides along it, never
    # into it, and the fluid's drag slows it
    data["particles"]["rigid"][0]["wall_friction"] = 0.0
    sim = Simulation(Case.model_validate(data))
    b = sim.bodies
    b.V[:, 0] = (3.0, -5.0, 0.0)
    sim.backend.bodies_velocity(sim.state, sim.bodies)
    sim.advance()
    gap0 = b.X[1, 0] - b.radius[0]
    assert b.sliding[0] and not b.on_wall[0] and b.V[1, 0] >= 0.0 and b.V[0, 0] > 0.0
    x0, u0 = b.X[0, 0], b.V[0, 0]
    for _ in range(10):
        sim.run(steps=5)
        assert b.X[1, 0] - b.radius[0] >= gap0 - 1e-12
    assert b.X[0, 0] > x0 and 0.0 < b.V[0, 0] < u0


def test_the_contact_rules_kinetic_energy_is_booked():
    """The contact rules are not forces: a body stopped on the wall loses all its kinetic energy,
    M V^2 / 2 + I w^2 / 2, and a perfectly inelastic head-on collision of two equal bodies the
    relative motion's, mu v_n^2 / 2 with mu = M / 2, and no pair term carries either.  The books
    hold them as contact_work (taken at the step's end, booked by its last book call)."""
    from coffeering.validation.wall import sessile_case

    case = sessile_case(0.5, 8.0, 0.0, 1.0, relax_steps=10, long_range=FIXED_RANGE)
    data = case.model_dump()
    data["particles"]["rigid"] = [{"count": 3, "diameter": 1.0, "positions": [[30.0, 0.95], [25.0, 6.0], [26.05, 6.0]]}]
    sim = Simulation(Case.model_validate(data))
    b, cp, g = sim.bodies, sim.coupling, np.zeros(3)
    b.V[:, 0] = (3.0, -5.0, 0.0)
    b.omega[2, 0] = 2.0
    b.V[:, 1] = (4.0, 0.0, 0.0)  # the pair 1.05 apart: within the contact distance, closing
    b.V[:, 2] = (-4.0, 0.0, 0.0)
    M, inertia = float(b.mass[0]), float(b.inertia[0])
    assert np.allclose(b.mass, M)
    wall = 0.5 * M * 34.0 + 0.5 * inertia * 4.0
    pair = 0.5 * (0.5 * M) * 8.0**2
    before = sim.budget.contact_work
    cp.after_kick(sim.state, 0.0, g, False, final=True)  # a zero kick, then the contacts
    cp.book(sim.budget, 0.0, g, 0.0)
    assert b.on_wall[0] and np.all(b.V[:, 0] == 0) and np.abs(b.V[:, 1:]).max() < 1e-14
    assert sim.budget.contact_work - before == pytest.approx(-(wall + pair), rel=1e-12)
    cp.book(sim.budget, 0.0, g, 0.0)  # booked once
    assert sim.budget.contact_work - before == pytest.approx(-(wall + pair), rel=1e-12)


def test_fixed_body_feels_the_flow(tmp_path):
    import h5py

    from coffeering.runner import run_case
    from coffeering.validation.particles import flow_case

    case = flow_case(2, 0.5, 10.0, 0.01)
    data = case.model_dump()
    data["run"] = {"steps": 300, "t_end": None}
    data["output"]["every_steps"] = 30
    out = tmp_path / "f.h5"
    run_case(Case.model_validate(data), out, progress=False)
    with h5py.File(out, "r") as f:
        names = sorted(f["snapshots"])
        g = f["snapshots"][names[-1]]["bodies"]
        assert np.allclose(g["centre"][()], 5.0)  # did not move
        assert g["orientation"].shape == (1, 1)
        fx = [f["snapshots"][k]["bodies"]["force"][0, 0] for k in names[len(names) // 2 :]]
        assert np.mean(fx) > 0  # dragged downstream (on average: the impulsive start rings)


def test_rigid_config_errors():
    from coffeering.errors import ConfigError

    with pytest.raises(Exception, match="positions"):
        drop_with_bodies([{"count": 2, "diameter": 2.0, "positions": [[30.0, 30.0]]}])
    with pytest.raises(ConfigError, match="placed in a drop on a wall"):
        Simulation(drop_with_bodies([{"count": 1, "diameter": 2.0}]))


def _taylor_green_rate(norm: bool) -> float:
    """Decay rate of a Taylor-Green vortex v = U (sin kx cos ky, -cos kx sin ky) in a periodic box
    over 2 nu k^2 (analytic), nu = eta / rho with rho = m / dx^d, the mass per volume, for the
    low-background-pressure fluid of the flow validation, from a fit of the mode's amplitude over
    t = 0..3 (k h = 0.56)."""
    import math

    from coffeering.validation.particles import flow_case

    L, dx = 10.0, 0.5
    data = flow_case(2, dx, L, 0.0).model_dump()
    data["particles"]["rigid"] = []
    data["initial"]["velocity"] = None
    data["numerics"]["laplacian_norm"] = norm
    sim = Simulation(Case.model_validate(data))
    st = sim.state
    n = st.n
    k = 2 * math.pi / L
    x, y = st.pos[0, :n], st.pos[1, :n]
    st.vel[:, :n] = 0.0
    st.vel[0, :n] = 0.2 * np.sin(k * x) * np.cos(k * y)
    st.vel[1, :n] = -0.2 * np.cos(k * x) * np.sin(k * y)
    sim.push()
    sim.backend.rates(st, st.vel)

    def amplitude():
        s = sim.state
        x, y = s.pos[0, : s.n], s.pos[1, : s.n]
        return 2 * np.mean(
            s.vel[0, : s.n] * np.sin(k * x) * np.cos(k * y) - s.vel[1, : s.n] * np.cos(k * x) * np.sin(k * y)
        )

    t, a = [0.0], [amplitude()]
    while sim.t < 3.0:
        sim.run(t_end=sim.t + 0.5)
        t.append(sim.t)
        a.append(amplitude())
    nu = float(data["fluid"]["eta_liquid"]) / (float(st.m[0]) / dx**2)
    return -np.polyfit(t, np.log(a), 1)[0] / (2 * nu * k * k)


def test_taylor_green_vortex_decays_at_the_viscous_rate():
    """With the pair sums' lattice normalisation the vortex decays at its viscous rate within 4 %
    (measured +2.3 %; at dx 0.25, t = 0..6: +1.7 %); the bare sums are 5.7 % slow (0.943, which is
    what the normalisation corrects: the 2D disc's drag was 10.6 % low with them).  A shear wave
    v_x = sin(k y) on the unrotated lattice is not a test of the operator: its particle rows slide
    over each other and it decays 10-20 % fast with either (measured 1.10 bare, 1.18 normalised)."""
    normed = _taylor_green_rate(True)
    assert normed == pytest.approx(1.0, abs=0.04)
    assert _taylor_green_rate(False) < normed - 0.04  # the normalisation is what brings it there


def test_energy_books_close_with_bodies_in_a_heated_drop():
    """A drop with two bodies on a wall 0.2 hotter: E(t) - E(0) equals what the books hold (wall heat
    and work, top flow, body force, and the rigid children's pressure work, which no energy
    equation carries and is booked on its own) to 0.1 % of the wall heat over 300 steps (measured
    -3.3e-5, the solid work 6.3 % of the wall heat; +3.1e-4 before the children's share of their
    pairs with the wall's images was booked, 5.7 % before any of it was), and the mass to round-off."""
    from coffeering.validation.wall import sessile_case

    case = sessile_case(
        0.5, 8.0, 0.2, "neutral", vapour={"ratio": 0.008}, height_factor=3.0, relax_steps=100, long_range=FIXED_RANGE
    )
    data = case.model_dump()
    data["particles"]["rigid"] = [{"count": 2, "diameter": 1.5}]
    sim = Simulation(Case.model_validate(data))
    sim.run(steps=300)
    c = sim.closure()
    assert sim.budget.wall_heat > 0
    assert abs(c["energy_closure_relative_to_wall_heat"]) < 1e-3
    assert abs(c["mass_closure_relative"]) < 1e-12
    assert sim.budget.solid_work != 0.0  # the children's share is there and booked


@pytest.mark.parametrize("limit", [True, False])
def test_a_light_body_thrown_into_the_liquid_slows_down(limit, monkeypatch):
    """A light disc (D = 0.75, a twentieth of the liquid's density) thrown at 1 through the drop:
    drag only slows it, so its speed must never exceed the throw.  Its friction with the liquid
    beside it is the stiffest of the case (rigid.RigidBodies.step_limit: the rate sum of its
    children's pairs over its effective mass M/3); at the fluid's own step limit it is past the
    explicit step's stability and the disc's velocity flips sign every step with a growing
    amplitude (the 2D study case's small discs did so, and their books then missed by 0.9 of
    the wall heat).  ``limit=False`` takes the bodies' limit away and must show that failure."""
    sim = Simulation(drop_with_bodies([{"count": 1, "diameter": 0.75, "density": 0.07, "positions": [[30.0, 30.0]]}]))
    if not limit:
        monkeypatch.setattr(sim.coupling, "step_limit", lambda fric: float("inf"))
        sim.dt = sim._next_dt()
    b = sim.bodies
    b.V[:, 0] = (1.0, 0.0, 0.0)
    sim.backend.bodies_velocity(sim.state, sim.bodies)
    speeds = []
    for _ in range(60):
        sim.run(steps=1)
        speeds.append(float(np.linalg.norm(b.V[:, 0])))
    if limit:
        assert max(speeds) <= 1.0 + 1e-9
        assert speeds[-1] < 0.9  # the drag did slow it
    else:
        assert max(speeds) > 2.0


def _one_body_on_the_wall(mu):
    from types import SimpleNamespace

    from coffeering.rigid import RigidBodies

    b = RigidBodies(
        X=np.array([[5.0], [1.0 + 0.2], [0.0]]),  # R = 1, its surface 0.2 above the wall: touching at dx 0.25
        V=np.zeros((3, 1)),
        omega=np.zeros((3, 1)),
        Q=np.eye(3)[None],
        mass=np.array([2.0]),
        inertia=np.array([1.0]),
        radius=np.array([1.0]),
        fixed=np.array([False]),
        on_wall=np.array([False]),
        dim=2,
        mu_s=np.array([mu]),
    )
    dom = SimpleNamespace(wall=True, wall_pos=0.0, periodic=(True, False, False), length=(10.0, 10.0, 1.0))
    return b, dom


def test_a_body_on_the_wall_sticks_and_slides_by_coulombs_law():
    """wall_friction mu_s: a body touching the wall sticks while the tangential force on it is at
    most mu_s N (N its load onto the wall, the fluid's normal force and its weight), slides past
    that from rest, keeps sliding without its wall-ward velocity and acceleration, sticks again
    when the force falls back, and is not held once pulled off; without a friction it adheres."""
    g = np.array([0.0, -1.0, 0.0])  # weight M g = -2: a load of 2 before the fluid's
    b, dom = _one_body_on_the_wall(0.5)
    b.force[:, 0] = (1.4, -1.0, 0.0)  # load 3, limit 1.5: holds
    b.V[:, 0] = (0.3, -0.2, 0.0)
    assert b.contacts(dom, 0.25, g) == [0]
    assert b.on_wall[0] and not b.sliding[0] and np.all(b.V == 0)
    b.force[:, 0] = (1.6, -1.0, 0.0)  # past mu_s N = 1.5: the friction gives
    b.contacts(dom, 0.25, g)
    assert not b.on_wall[0] and b.sliding[0] and np.all(b.V == 0)
    a, _ = b.accelerations(g)
    assert a[0, 0] == pytest.approx(0.8) and a[1, 0] == 0.0  # slides along; the wall bears the load
    b.V[:, 0] = (0.5, -0.1, 0.0)
    b.contacts(dom, 0.25, g)  # still past: slides on, its wall-ward velocity taken
    assert b.sliding[0] and tuple(b.V[:2, 0]) == (0.5, 0.0)
    b.force[:, 0] = (-1.0, 0.0, 0.0)  # load 2, limit 1.0: holds again
    assert b.contacts(dom, 0.25, g) == [0] and b.on_wall[0] and np.all(b.V == 0)
    b.force[:, 0] = (0.0, 2.5, 0.0)  # pulled off (load -0.5): not held
    b.contacts(dom, 0.25, g)
    assert not b.on_wall[0] and b.sliding[0]
    a, _ = b.accelerations(g)
    assert a[1, 0] == pytest.approx(0.25)  # and it lifts away
    b.X[1, 0] = 1.5  # its surface 0.5 above the wall: out of contact
    b.contacts(dom, 0.25, g)
    assert not b.sliding[0] and not b.on_wall[0]
    adh, dom = _one_body_on_the_wall(np.nan)  # wall_friction null: adheres whatever the force
    adh.force[:, 0] = (50.0, 50.0, 0.0)
    assert adh.contacts(dom, 0.25, g) == [0] and adh.on_wall[0]
    adh.contacts(dom, 0.25, g)
    assert adh.on_wall[0] and not adh.sliding[0]


def test_wall_friction_config():
    data = drop_with_bodies([{"count": 1, "diameter": 1.0, "wall_friction": 0.4}]).model_dump()
    assert data["particles"]["rigid"][0]["wall_friction"] == 0.4
    for bad in (-0.1, "high"):
        data["particles"]["rigid"][0]["wall_friction"] = bad
        with pytest.raises(ValueError):
            Case.model_validate(data)
