"""The contact line: the wettability patch (its factor, and its edge force as the gradient of the
image cohesion), the hysteresis hold, and their config checks."""

import math

import numpy as np
import pytest
from typer.testing import CliRunner

from coffeering.cli import app
from coffeering.config import Case, load_case
from coffeering.errors import ConfigError
from coffeering.physics.boundary import wall_factor_patch

from .helpers import FIXED_RANGE


@pytest.mark.parametrize("xi", [0.0, 2.5, 3.9, 4.0, 4.1, 6.0, 50.0])
def test_patch_factor_is_a_smooth_step_and_its_derivative(xi):
    R, w_in, w_out, d = 4.0, 1.5, 0.6, 0.25
    w, dw = wall_factor_patch(xi, R, w_in, w_out, d)
    assert w == pytest.approx(w_out + (w_in - w_out) * 0.5 * (1 + math.tanh((R - xi) / d)), rel=1e-14)
    eps = 1e-6
    fd = (wall_factor_patch(xi + eps, R, w_in, w_out, d)[0] - wall_factor_patch(xi - eps, R, w_in, w_out, d)[0]) / (
        2 * eps
    )
    assert dw == pytest.approx(fd, rel=1e-6, abs=1e-9)  # the difference quotient rounds to ~1e-10
    assert min(w_in, w_out) <= w <= max(w_in, w_out)


def _patched(dx=0.5, seed=1, width=0.3):
    """A jittered 2D liquid block on a patterned wall (patch edge through it), at T = 0 and rest:
    the short-range pressure and the viscosity vanish, so the rates' acceleration is the
    cohesion alone."""
    from coffeering.backends.cpu import CPUBackend
    from coffeering.cases.base import Domain
    from coffeering.cases.lattice import lattice_points
    from coffeering.sim import build_params
    from coffeering.state import State

    rng = np.random.default_rng(seed)
    pts = lattice_points(np.array([3.0, 0.0]), np.array([9.0, 3.0]), [12, 6]) + rng.uniform(-0.15, 0.15, (72, 2)) * dx
    pts[:, 1] = np.abs(pts[:, 1]) + 0.26 * dx  # above the wall repulsion's range
    case = Case.model_validate(
        {
            "dim": 2,
            "case": {"kind": "droplet_on_wall"},
            "body": {"gravity": 0.0},
            "wall": {"pattern": {"radius": 1.5, "inside": 1.5, "outside": 0.6, "width": width}, "repulsion": 0.0},
            "numerics": {"long_range": FIXED_RANGE},
        }
    )
    dom = Domain.wall_box([12.0, 20.0], 2, 0.0)
    dom.top = False
    info = {
        "rho_l_binodal": 1.39,
        "rho_v_binodal": 0.016,
        "dx": dx,
        "rho_l": 1.39,
        "rho_v": 0.016,
        "centre": np.array([6.0, 0.0]),
    }
    par = build_params(case, info, dom)
    be = CPUBackend(dom, par, 2, 1.8)
    st = State.from_arrays(pts, m=1.39 * dx * dx, rho=1.39, T=0.0, h=1.8 * dx)
    return st, be, par


def test_patch_edge_force_is_the_gradient_of_the_image_cohesion():
    """The cohesive energy U = -alpha sum_a m_a rho~_a (rho~ from the density pass, images weighted
    by the pair's own factor w at its midpoint): for particles near the patch's edge the rates'
    acceleration along the wall equals -dU/dx_a / m_a by central differences (to 1e-6), which it
    would not without the edge term alpha m_b W grad w (checked: it differs there by more)."""

    st, be, par = _patched()
    alpha = par.alpha

    def energy():
        be.sort(st)
        be.density(st, update_h=False)
        return -alpha * float(np.sum(st.m[: st.n] * st.rho_lr[: st.n]))

    energy()
    be.rates(st)
    acc = st.acc[:, : st.n].copy()
    pid = st.pid[: st.n].copy()
    x_edge = 6.0 + 1.5
    near = np.argsort(np.abs(st.pos[0, : st.n] - x_edge) + 2 * st.pos[1, : st.n])[:4]  # low, at the edge
    checked = 0
    for k in near:
        ident = pid[k]
        for axis in (0, 1):
            eps = 1e-5
            i = int(np.flatnonzero(st.pid[: st.n] == ident)[0])
            st.pos[axis, i] += eps
            up = energy()
            i = int(np.flatnonzero(st.pid[: st.n] == ident)[0])
            st.pos[axis, i] -= 2 * eps
            dn = energy()
            i = int(np.flatnonzero(st.pid[: st.n] == ident)[0])
            st.pos[axis, i] += eps
            force = -(up - dn) / (2 * eps)
            a_fd = force / st.m[i]
            assert acc[axis, k] == pytest.approx(a_fd, rel=1e-6, abs=1e-6 * np.abs(acc).max())
            checked += 1
    assert checked == 8


#: a held radius beyond every particle: the pin tuple's barrier acts on none (the hold alone)
NO_LINE = 1e9


def test_hold_stops_the_lines_liquid_and_returns_its_kinetic_energy():

    st, be, par = _patched()
    n = st.n
    st.vel[:2, :n] = np.random.default_rng(0).normal(0.0, 1.0, (2, n))
    st.rho[:n] = 1.39
    st.acc[:2, :n] = 1.0
    x = st.pos[0, :n] - 6.0
    y = st.pos[1, :n]
    r_in, layer = 2.0, 0.5
    held = (np.abs(x) >= r_in) & (y < layer)
    ke = 0.5 * float(np.sum(st.m[:n][held] * np.sum(st.vel[:2, :n][:, held] ** 2, axis=0)))
    vel0 = st.vel[:, :n].copy()
    got = be.pin(st, (6.0, 0.0, 0.0, r_in, layer, 0.7, 0.0, 1, NO_LINE, layer, 0.7))
    assert held.sum() > 3 and got == pytest.approx(ke, rel=1e-14)
    assert np.all(st.vel[:, :n][:, held] == 0.0) and np.all(st.acc[:, :n][:, held] == 0.0)
    assert np.array_equal(st.vel[:, :n][:, ~held], vel0[:, ~held]) and np.all(st.acc[:2, :n][:, ~held] == 1.0)
    st.rho[:n] = 0.5  # vapour is never held
    st.vel[:, :n] = vel0
    assert be.pin(st, (6.0, 0.0, 0.0, r_in, layer, 0.7, 0.0, 1, NO_LINE, layer, 0.7)) == 0.0


def test_barrier_keeps_liquid_and_interface_beyond_the_line_off_the_dry_wall():
    # beyond the held radius r_line and below top, a particle denser than rho_bar (the vapour
    # spinodal: liquid or interface) loses only its wall-ward velocity and acceleration; one
    # moving up, one inside r_line, one above top and the vapour keep theirs
    st, be, par = _patched()
    n = st.n
    rng = np.random.default_rng(2)
    st.vel[:2, :n] = rng.normal(0.0, 1.0, (2, n))
    st.acc[:2, :n] = rng.normal(0.0, 1.0, (2, n))
    st.rho[:n] = rng.choice([0.05, 0.5, 1.39], n)  # vapour, interface, liquid
    x = np.abs(st.pos[0, :n] - 6.0)
    y = st.pos[1, :n]
    r_in, layer, rho_mid, r_line, top, rho_bar = 1.0, 0.5, 0.7, 1.5, 2.0, 0.16
    held = (st.rho[:n] > rho_mid) & (y < layer) & (x >= r_in)
    barred = (st.rho[:n] > rho_bar) & ~held & (y < top) & (x >= r_line)
    vel0, acc0 = st.vel[:, :n].copy(), st.acc[:, :n].copy()
    down = barred & (vel0[1] < 0.0)
    ke = 0.5 * float(np.sum(st.m[:n][held] * np.sum(vel0[:2, held] ** 2, axis=0)))
    ke += 0.5 * float(np.sum(st.m[:n][down] * vel0[1, down] ** 2))
    got = be.pin(st, (6.0, 0.0, 0.0, r_in, layer, rho_mid, 0.0, 1, r_line, top, rho_bar))
    assert down.sum() > 3 and (barred & ~down).sum() > 3 and got == pytest.approx(ke, rel=1e-14)
    assert np.all(st.vel[1, :n][barred] == np.maximum(vel0[1, barred], 0.0))
    assert np.all(st.acc[1, :n][barred] == np.maximum(acc0[1, barred], 0.0))
    assert np.array_equal(st.vel[0, :n][barred], vel0[0, barred]) and np.array_equal(
        st.acc[0, :n][barred], acc0[0, barred]
    )
    free = ~held & ~barred
    assert free.sum() > 3 and np.array_equal(st.vel[:, :n][:, free], vel0[:, free])
    assert np.array_equal(st.acc[:, :n][:, free], acc0[:, free])


def test_hold_measures_the_distance_from_the_pin_axis_at_its_nearest_periodic_image():
    # the block spans x = 3..9 of a box periodic in x with length 12; an axis at x = 11 lies
    # 2 to 8 from the block directly and 2 to 4 across the periodic edge (x - 11 + 12)
    st, be, par = _patched()
    n = st.n
    st.vel[:2, :n] = 1.0
    st.rho[:n] = 1.39
    r_in, layer = 4.5, 0.5
    d = st.pos[0, :n] - 11.0
    d = d - 12.0 * np.round(d / 12.0)  # the nearest image
    held = (np.abs(d) >= r_in) & (st.pos[1, :n] < layer)
    direct = (np.abs(st.pos[0, :n] - 11.0) >= r_in) & (st.pos[1, :n] < layer)
    assert held.sum() > 0 and (direct & ~held).sum() > 0  # the two measures disagree here
    ke = be.pin(st, (11.0, 0.0, 0.0, r_in, layer, 0.7, 0.0, 1, NO_LINE, layer, 0.7))
    assert ke == pytest.approx(0.5 * float(np.sum(st.m[:n][held] * 2.0)), rel=1e-14)
    assert np.all(st.vel[:, :n][:, held] == 0.0) and np.all(st.vel[:2, :n][:, ~held] == 1.0)


@pytest.mark.parametrize(
    "sets, words",
    [
        (["wall.contact_line.model=hysteresis"], "needs receding_angle and advancing_angle"),
        (
            [
                "wall.contact_line.model=hysteresis",
                "wall.contact_line.receding_angle=60",
                "wall.contact_line.advancing_angle=40",
            ],
            "is above advancing_angle",
        ),
        (
            [
                "wall.contact_line.model=hysteresis",
                "wall.contact_line.receding_angle=-5",
                "wall.contact_line.advancing_angle=40",
            ],
            "receding_angle",
        ),
        (
            [
                "wall.contact_line.model=hysteresis",
                "wall.contact_line.receding_angle=20",
                "wall.contact_line.advancing_angle=180",
            ],
            "advancing_angle",
        ),
        (
            [
                "wall.contact_line.model=hysteresis",
                "wall.contact_line.receding_angle=0",
                "wall.contact_line.advancing_angle=90",
            ],
            "receding_angle",
        ),
        (
            [
                "wall.contact_line.model=hysteresis",
                "wall.contact_line.receding_angle=.nan",
                "wall.contact_line.advancing_angle=90",
            ],
            "receding_angle",
        ),
        (
            [
                "wall.contact_line.model=hysteresis",
                "wall.contact_line.receding_angle=60",
                "wall.contact_line.advancing_angle=100",
                "wall.pattern={radius: 3, inside: 1.5, outside: 0.6}",
            ],
            "remove wall.pattern",
        ),
        (["wall.contact_line.pinning=glue"], "pinning"),
        (["wall.contact_line.angle=tangent"], "angle"),
        (["wall.pattern={radius: 0, inside: 1.5, outside: 0.6}"], "radius"),
        (["wall.pattern={radius: -2, inside: 1.5, outside: 0.6}"], "radius"),
        (["wall.pattern={radius: .inf, inside: 1.5, outside: 0.6}"], "radius"),
        (["wall.pattern={radius: 3, inside: -1, outside: 0.6}"], "inside"),
        (["wall.pattern={radius: 3, inside: 1.5}"], "outside"),
        (["wall.pattern={radius: 3, inside: 1.5, outside: 0.6, width: 0}"], "width"),
    ],
)
def test_bad_contact_line_and_pattern_values_are_one_line_errors(sets, words, tmp_path):
    from pathlib import Path

    cfg = Path(__file__).resolve().parents[1] / "configs" / "droplet_2d.yaml"
    with pytest.raises(ConfigError) as err:
        load_case(cfg, sets)
    msg = str(err.value)
    assert "\n" not in msg and words in msg, msg
    r = CliRunner().invoke(
        app, ["run", str(cfg), "--out", str(tmp_path / "x.h5"), *sum((["--set", s] for s in sets), [])]
    )
    assert r.exit_code == 2 and "Traceback" not in r.output


@pytest.mark.parametrize("angle", ["fit", "cap"])
def test_the_line_check_compares_the_angle_it_is_told_to(angle):
    """wall.contact_line.angle: the check reads the fitted angle or the cap angle of the droplet
    measures of the state it checks, and pins at the radius they measure."""
    from coffeering.config import Case
    from coffeering.sim import Simulation
    from coffeering.validation.wall import sessile_case

    d = sessile_case(0.5, 8.0, 0.2, "hydrophilic", relax_steps=0, height_factor=3.0, long_range=FIXED_RANGE).model_dump(
        mode="json"
    )
    d["case"]["initial_contact_angle"] = 60.0
    d["wall"]["contact_line"] = {
        "model": "hysteresis",
        "pinning": "hold",
        "receding_angle": 10.0,
        "advancing_angle": 170.0,
        "angle": angle,
    }
    sim = Simulation(Case.model_validate(d))
    m = sim.droplet()
    assert abs(m["cap_angle"] - m["contact_angle"]) > 0.1  # the two measures differ here, so the test can tell
    sim._contact_line(sim._state)
    cl = sim.contact_line
    assert cl["angle"] == m["cap_angle" if angle == "cap" else "contact_angle"]
    assert cl["pinned"] and cl["radius"] == m["contact_radius"]


@pytest.mark.parametrize("advancing", [20.0, 170.0])
def test_the_barrier_is_off_while_the_line_advances(advancing):
    """Above the advancing angle the line advances by liquid coming down beyond it: the hold's
    barrier radius is then infinite; at or below it, the held radius."""
    from coffeering.config import Case
    from coffeering.sim import Simulation
    from coffeering.validation.wall import sessile_case

    d = sessile_case(0.5, 8.0, 0.2, "hydrophilic", relax_steps=0, height_factor=3.0, long_range=FIXED_RANGE).model_dump(
        mode="json"
    )
    d["case"]["initial_contact_angle"] = 60.0
    d["wall"]["contact_line"] = {
        "model": "hysteresis",
        "pinning": "hold",
        "receding_angle": 10.0,
        "advancing_angle": advancing,
    }
    sim = Simulation(Case.model_validate(d))
    seen = []
    pin = sim.backend.pin
    sim.backend.pin = lambda st, p: seen.append(p) or pin(st, p)
    sim._contact_line(sim._state)
    cl = sim.contact_line
    assert cl["pinned"] and len(seen) == 1
    if cl["angle"] > advancing:
        assert advancing == 20.0 and seen[0][8] == float("inf")
    else:
        assert advancing == 170.0 and seen[0][8] == cl["radius"]


def test_the_young_relation_of_the_image_cohesion():
    """w = 1 + cos(theta): a mirror (w = 1) is 90 degrees, no attraction 180, twice a mirror complete
    wetting; the inverse returns the angle; angles outside (0, 180) are refused."""
    from coffeering.wetting import angle_for_factor, factor_for_angle

    assert factor_for_angle(90.0) == pytest.approx(1.0, abs=1e-15)
    assert factor_for_angle(60.0) == pytest.approx(1.5, abs=1e-15)
    assert factor_for_angle(120.0) == pytest.approx(0.5, abs=1e-15)
    for theta in (5.0, 15.0, 47.0, 95.0, 140.0, 175.0):
        assert angle_for_factor(factor_for_angle(theta)) == pytest.approx(theta, abs=1e-9)
    assert angle_for_factor(2.5) == 0.0 and angle_for_factor(-0.1) == 180.0
    for theta in (0.0, 180.0, -5.0):
        with pytest.raises(ValueError, match="is not a contact angle"):
            factor_for_angle(theta)


def _wetting_sim(receding=50.0, advancing=60.0, dx=0.5):
    from coffeering.sim import Simulation
    from coffeering.validation.wall import sessile_case

    d = sessile_case(dx, 8.0, 0.2, "hydrophilic", relax_steps=0, height_factor=3.0, long_range=FIXED_RANGE).model_dump(
        mode="json"
    )
    d["case"]["initial_contact_angle"] = 75.0
    d["wall"]["contact_line"] = {"model": "hysteresis", "receding_angle": receding, "advancing_angle": advancing}
    return Simulation(Case.model_validate(d))


def test_the_wetted_footprint_starts_at_the_drops_contact_radius_with_the_two_angles_factors():
    from coffeering.wetting import factor_for_angle

    sim = _wetting_sim()
    par = sim.par
    assert par.pattern and par.pat_in == factor_for_angle(50.0) and par.pat_out == factor_for_angle(60.0)
    dx = sim.info["dx"]
    # before the first check: the lowest lattice row's chord of the drop's sphere
    assert abs(par.pat_radius - (sim.droplet()["contact_radius"] - 0.5 * dx)) < 2 * dx
    sim.run(steps=1)  # the first check puts the edge at the outermost wall-layer liquid particle
    cl = sim.contact_line
    assert cl["edge_set"] and sim.par.pat_radius == cl["measured_radius"] - 0.5 * dx == cl["radius"]


def test_moving_the_wetted_edge_out_books_the_energy_it_gives_the_fluid_as_wall_work():
    """The edge moves out under liquid: the image cohesion there changes (the wall's factor goes
    from the dry one to the wetted one) at fixed positions and thermal energy; the change of the
    box's energy is booked as wall work, to rounding."""
    sim = _wetting_sim()
    sim.run(steps=5)
    st = sim.state
    e0, w0 = sim.totals()["total_energy"], sim.budget.wall_work
    edge = sim.par.pat_radius
    sim.backend.temperature(sim._state, "predicted")  # as at the check inside a step
    dx = sim.info["dx"]
    sim._wet_edge(sim._state, edge + 1.0 + 0.5 * dx)  # a contact radius one length unit beyond it
    assert sim.par.pat_radius == edge + 1.0 and sim.contact_line["radius"] == edge + 1.0
    sim.backend.temperature(sim._state)
    sim._host_stale = True
    e1 = sim.totals()["total_energy"]
    booked = sim.budget.wall_work - w0
    # the wetted factor is the larger: the liquid over the new wetted ring is bound more strongly
    assert booked < 0 and abs(booked) > 1e-6 * abs(e0)
    assert e1 - e0 == pytest.approx(booked, rel=1e-9)
    assert np.all(np.isfinite(st.u[: st.n]))
    # a line within half a spacing beyond the edge leaves it (the noise of a line at rest on the
    # step), and one inside it too (a receding line leaves wetted wall)
    sim._wet_edge(sim._state, edge + 1.0 + 0.5 * dx + 0.4 * dx)
    assert sim.par.pat_radius == edge + 1.0 and sim.contact_line["pinned"]
    sim._wet_edge(sim._state, edge)
    assert sim.par.pat_radius == edge + 1.0 and not sim.contact_line["pinned"]
