"""Point particles: the drag law, the exact relaxation, deposition and escape, placement."""

import math

import numpy as np
import pytest

from coffeering.backends.cpu import CPUBackend
from coffeering.cases.base import Domain
from coffeering.cases.lattice import lattice_points
from coffeering.config import Case
from coffeering.particles import DEPOSITED, ESCAPED, SUSPENDED, PointParticles, place_in_cap
from coffeering.physics.particles import drag_coefficient_schiller_naumann, drag_response_time, relax_exact
from coffeering.sim import Simulation, build_params
from coffeering.state import State

from .helpers import FIXED_RANGE


@pytest.mark.parametrize("re", [1e-3, 0.5, 0.999, 1.0, 10.0, 500.0, 999.0, 1000.0, 5e4])
def test_schiller_naumann_in_every_regime(re):
    if re < 1:
        ref = 24 / re
    elif re < 1000:
        ref = 24 / re * (1 + 0.15 * re**0.687)
    else:
        ref = 0.44
    assert drag_coefficient_schiller_naumann(re) == pytest.approx(ref, rel=1e-14)


@pytest.mark.parametrize("slip", [0.0, 1e-3, 50.0, 5e3])
def test_response_time_is_the_drag_law(slip):
    rho_p, d, rho_f, mu = 1.87, 0.25, 1.39, 101.0
    tau = drag_response_time(rho_p, d, rho_f, mu, slip)
    re = rho_f * d * slip / mu
    if re < 1:
        assert tau == pytest.approx(rho_p * d * d / (18 * mu), rel=1e-14)  # Stokes
    else:
        # (3/8)(rho_f/rho_p)(C_D/r_p)|u| = 1/tau
        cd = drag_coefficient_schiller_naumann(re)
        assert 1 / tau == pytest.approx(3 / 8 * rho_f / rho_p * cd / (0.5 * d) * slip, rel=1e-12)


def uniform_fluid(u, dx=0.5):
    """A liquid lattice filling a wall box, every particle moving with velocity u (held fixed)."""
    case = Case.model_validate({"dim": 2, "body": {"gravity": 0.0}})
    dom = Domain.wall_box([10.0, 10.0], 2, 0.0)
    dom.top = True
    pts = lattice_points(np.zeros(2), np.array([10.0, 10.0]), [20, 20])
    st = State.from_arrays(pts, m=1.39 * dx * dx, rho=1.39, T=0.6, h=1.8 * dx, vel=np.tile(u, (len(pts), 1)))
    par = build_params(
        case, {"rho_l_binodal": 1.39, "rho_v_binodal": 0.016, "dx": dx, "rho_l": 1.39, "rho_v": 0.016}, dom
    )
    be = CPUBackend(dom, par, 2, 1.8)
    be.sort(st)
    be.density(st, update_h=False)
    return st, be, dom


def one_particle(x, y, d, rho_p):
    pos = np.zeros((3, 1))
    pos[:2, 0] = (x, y)
    return PointParticles(
        pos=pos,
        vel=np.zeros((3, 1)),
        diameter=np.array([d]),
        density=np.array([rho_p]),
        pid=np.array([0]),
        h=np.array([0.9]),
    )


@pytest.mark.parametrize("ratio", [1e-3, 1e-2, 1.0, 1e2, 1e3])
def test_stokes_relaxation_is_exact_for_any_tau_over_dt(ratio):
    """tau / dt from 1e-3 to 1e3: the particle's velocity and position follow the analytic Stokes
    relaxation v = U (1 - e^(-t/tau)) (from rest) to far better than 0.1 %."""
    U = np.array([1e-3, -5e-4])  # slow: Re_p << 1, the Stokes regime
    st, be, dom = uniform_fluid(U)
    d = 0.25
    dt = 1e-4
    tau = ratio * dt
    mu = 101.0  # the liquid viscosity at rho_l
    rho_p = tau * 18 * mu / d**2
    p = one_particle(5.0, 5.0, d, rho_p)
    x0 = p.pos[:2, 0].copy()
    t = 0.0
    for _ in range(50):
        be.points_sample(st, p)
        be.points_update(p, dt, t, dom)
        t += dt
    assert p.mu_f[0] == pytest.approx(mu, rel=1e-12)
    assert drag_response_time(rho_p, d, p.rho_f[0], p.mu_f[0], 0.0) == pytest.approx(tau, rel=1e-10)
    v_ref = U * (1 - math.exp(-t / tau))
    x_ref = x0 + U * (t - tau * (1 - math.exp(-t / tau)))
    np.testing.assert_allclose(p.vel[:2, 0], v_ref, rtol=1e-3, atol=1e-3 * np.abs(U).max() * 1e-3)
    np.testing.assert_allclose(p.pos[:2, 0] - x0, x_ref - x0, rtol=1e-3)


def test_relax_exact_limits():
    v, dxx = relax_exact(0.0, 2.0, 0.0, 1e-9, 1.0)  # tau << dt: at the fluid velocity, no overshoot
    assert v == pytest.approx(2.0) and dxx == pytest.approx(2.0, rel=1e-8)
    v, dxx = relax_exact(1.0, 0.0, 0.0, 1e9, 1e-3)  # tau >> dt: ballistic
    assert v == pytest.approx(1.0, rel=1e-9) and dxx == pytest.approx(1e-3, rel=1e-9)


@pytest.mark.parametrize("uy,expect", [(-1.0, DEPOSITED), (1.0, ESCAPED)])
def test_deposition_and_escape(uy, expect):
    st, be, dom = uniform_fluid(np.array([0.3, uy]))
    p = one_particle(5.0, 2.0 if uy < 0 else 8.0, 0.25, 1.87)
    t = 0.0
    dt = 1e-3
    for _ in range(3000):
        be.points_sample(st, p)
        be.points_update(p, dt, t, dom)
        t += dt
        if p.state[0] != SUSPENDED:
            break
    assert p.state[0] == expect
    if expect == DEPOSITED:
        assert p.pos[1, 0] == pytest.approx(0.125)  # resting on the wall: height = radius
        assert p.event_time[0] == pytest.approx((2.0 - 0.125) / 1.0, rel=1e-2)
        assert np.all(p.vel[:, 0] == 0)
        frozen = p.pos.copy()
        be.points_update(p, dt, t, dom)
        assert np.array_equal(p.pos, frozen)
    else:
        assert p.event_time[0] == pytest.approx((10.0 - 8.0) / 1.0, rel=1e-2)


def test_placement_is_seeded_inside_the_cap_and_not_overlapping():
    c = np.array([20.0, 0.0, 0.0])
    a = place_in_cap(120, 0.25, c, 4.0, 2, 0.0, seed=3, margin=0.5)
    b = place_in_cap(120, 0.25, c, 4.0, 2, 0.0, seed=3, margin=0.5)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, place_in_cap(120, 0.25, c, 4.0, 2, 0.0, seed=4, margin=0.5))
    assert np.all(np.sum((a - c[:2]) ** 2, axis=1) <= 3.5**2)
    assert np.all(a[:, 1] >= 0.5)
    d = np.sqrt(np.sum((a[:, None] - a[None]) ** 2, axis=2)) + np.eye(len(a)) * 10
    assert d.min() >= 0.25


def test_run_records_points_deposits_and_states(tmp_path):
    import h5py

    from coffeering.runner import run_case
    from coffeering.validation.wall import sessile_case

    case = sessile_case(
        0.5, 8.0, 0.3, "neutral", vapour={"ratio": 0.008}, height_factor=3.0, relax_steps=100, long_range=FIXED_RANGE
    )
    data = case.model_dump()
    # heavy particles under gravity settle onto the wall within the run (the fluid's hydrostatic
    # pressure, rho g D ~ 1e3, is small beside its ~1e5; settling speed ~7): deposits happen for sure
    data["particles"]["points"] = {"count": 60, "diameter": 0.25, "seed": 1, "density": 2000.0}
    data["body"] = {"gravity": 100.0}
    data["run"] = {"steps": 700, "t_end": None}
    data["output"]["every_steps"] = 100
    case = Case.model_validate(data)
    out = tmp_path / "p.h5"
    summary = run_case(case, out, progress=False)
    counts = summary["points"]
    assert sum(counts.values()) == 60
    assert counts["deposited"] > 0
    with h5py.File(out, "r") as f:
        snaps = sorted(f["snapshots"])
        last = f["snapshots"][snaps[-1]]["points"]
        state = last["state"][()]
        assert set(np.unique(state)) <= {0, 1, 2}
        dep = f["deposits"]
        assert dep["id"].shape[0] == int(np.sum(state == 1)) == counts["deposited"]
        assert np.all(np.abs(dep["position"][:, 1] - 0.125) < 1e-12)  # on the wall
        assert np.all(np.diff(dep["time"][()]) >= 0)  # appended as they happen
        first = f["snapshots"][snaps[0]]["points"]
        assert np.all(first["state"][()] == 0)


def test_analyze_writes_every_output(tmp_path):
    """analyze on a run with deposits (the run above, rebuilt small) and on two runs at once."""
    import json as _json

    import h5py
    from typer.testing import CliRunner

    from coffeering.cli import app
    from coffeering.io.hdf5 import run_header
    from coffeering.runner import run_case
    from coffeering.validation.wall import sessile_case

    paths = []
    for dT in (0.3, 0.25):
        case = sessile_case(
            0.5,
            8.0,
            dT,
            "neutral",
            vapour={"ratio": 0.008},
            height_factor=3.0,
            relax_steps=50,
            name=f"dT{dT}",
            long_range=FIXED_RANGE,
        )
        data = case.model_dump()
        data["particles"]["points"] = {"count": 40, "seed": 2}
        data["run"] = {"steps": 600, "t_end": None}
        data["output"]["every_steps"] = 200
        p = tmp_path / f"r{dT}.h5"
        run_case(Case.model_validate(data), p, progress=False)
        paths.append(str(p))
    out = tmp_path / "an"
    r = CliRunner().invoke(app, ["analyze", *paths, "--out", str(out), "--bins", "8", "--windows", "3"])
    assert r.exit_code == 0, r.output
    res = _json.loads((out / "analysis.json").read_text())
    assert len(res["runs"]) == 2 and "comparison" in res
    for run in res["runs"]:
        c = run["counts"]
        assert c["suspended"] + c["deposited"] + c["escaped"] == c["total"] == 40
        h = run["histogram"]
        assert sum(h["counts"]) == run["total_deposited"] == c["deposited"]
        # per unit length in 2D: sum(density * 2 dr) is the number deposited
        dr = np.diff(h["edges"])
        assert np.sum(np.array(h["density"]) * 2 * dr) == pytest.approx(c["deposited"])
        assert sum(w["deposited"] for w in run["windows"]) == c["deposited"]
        # the suspended particles' series, against the last snapshot read here directly
        s = run["suspended"]
        assert len(s["time"]) == len(s["count"]) == len(s["median_over_R"])
        with h5py.File(run["path"], "r") as f:
            last = f["snapshots"][sorted(f["snapshots"])[-1]]
            box = np.asarray(run_header(run["path"])["info"]["box"], float)
            keep = last["points"]["state"][()] == 0
            dxs = last["points"]["position"][()][keep, 0] - run["centroid"][0]
            dxs -= box[0] * np.round(dxs / box[0])
            R_last = np.interp(s["time"][-1], run["droplet"]["time"], run["droplet"]["contact_radius"])
        assert s["count"][-1] == c["suspended"] == int(keep.sum())
        if keep.any():
            assert s["median_distance"][-1] == pytest.approx(float(np.median(np.abs(dxs))), rel=1e-12)
            assert s["median_over_R"][-1] == pytest.approx(float(np.median(np.abs(dxs))) / R_last, rel=1e-12)
        assert run["max_contact_radius"] == pytest.approx(max(run["droplet"]["contact_radius"]))
        if c["deposited"]:
            with h5py.File(run["path"], "r") as f:
                dxd = f["deposits"]["position"][()][:, 0] - run["centroid"][0]
            dxd -= box[0] * np.round(dxd / box[0])
            x = np.abs(dxd) / run["max_contact_radius"]
            assert run["ring"]["edge_share"] == pytest.approx(np.mean((x >= 0.85) & (x <= 1.15)), abs=1e-12)
            assert run["ring"]["edge_share_even_coat"] == pytest.approx(0.15)
        for f in run["figures"]:
            assert (out / f).stat().st_size > 0
    assert (out / "compare.png").exists()
    bad = CliRunner().invoke(app, ["analyze", str(tmp_path / "nope.h5")])
    assert bad.exit_code == 2 and "no such file" in bad.output


def test_surface_return_lands_on_the_level_set_of_a_linear_density():
    from coffeering.physics.particles import surface_return

    rng = np.random.default_rng(2)
    for _ in range(10):
        G = rng.normal(size=3)
        x0 = rng.normal(size=3)
        rho = lambda x, G=G: 0.5 + G @ x  # noqa: E731
        mid = rho(x0) + 0.3 * np.linalg.norm(G)
        ok, *s = surface_return(rho(x0), mid, *G, 1.0)
        assert ok
        assert rho(x0 + np.array(s)) == pytest.approx(mid, rel=1e-12)  # exact for a linear field
        assert np.allclose(np.cross(s, G), 0.0, atol=1e-12)  # along the gradient
    assert surface_return(0.1, 0.7, 0.0, 0.0, 0.0, 1.0)[0] is False  # no surface in sight
    assert surface_return(0.1, 0.7, 0.01, 0.0, 0.0, 1.0)[0] is False  # surface beyond reach


def test_a_repelling_wall_reflects_instead_of_holding():
    """wall_contact: reflect.  A ballistic particle (no fluid sampled: no drag) crossing the contact
    height is mirrored there exactly, its normal velocity reversed, its tangential motion kept; in a
    liquid streaming into the wall it is pressed against it but never deposits and is carried along."""
    st, be, dom = uniform_fluid(np.array([0.3, -1.0]))
    p = one_particle(5.0, 0.125 + 0.01, 0.25, 1.87)
    p.reflect = True
    p.vel[:2, 0] = (0.5, -1.0)
    be.points_update(p, 0.02, 0.0, dom)  # would end 0.01 below the contact height: mirrored 0.01 above it
    assert p.state[0] == SUSPENDED
    assert p.pos[1, 0] == pytest.approx(0.125 + 0.01, abs=1e-12)
    assert p.pos[0, 0] == pytest.approx(5.0 + 0.5 * 0.02, abs=1e-12)
    assert p.vel[1, 0] == pytest.approx(1.0) and p.vel[0, 0] == pytest.approx(0.5)
    p = one_particle(5.0, 2.0, 0.25, 1.87)
    p.reflect = True
    t, dt, low = 0.0, 1e-3, np.inf
    for _ in range(3000):
        be.points_sample(st, p)
        be.points_update(p, dt, t, dom)
        t += dt
        low = min(low, p.pos[1, 0])
    assert p.state[0] == SUSPENDED
    assert low >= 0.125 - 1e-12 and p.pos[1, 0] < 0.2  # held against the wall by the flow, on it
    assert p.pos[0, 0] == pytest.approx(5.0 + 0.3 * t, rel=2e-2)  # and carried along it


def test_confinement_returns_held_particles_and_releases_or_deposits_stranded_ones():
    """In a drop at rest: a held particle just outside the surface is put back on it; a held one far
    in the vapour is released (suspended, no longer held); one stranded just above the wall, away
    from the drop, is left there deposited; a free particle outside is not touched."""
    from coffeering.validation.wall import sessile_case

    case = sessile_case(
        0.5, 8.0, 0.0, "neutral", isothermal=True, relax_steps=50, height_factor=3.0, long_range=FIXED_RANGE
    )
    data = case.model_dump()
    data["particles"]["points"] = {"count": 4, "diameter": 0.25, "seed": 0}
    sim = Simulation(Case.model_validate(data))
    pts, st, be = sim.points, sim.state, sim.backend
    cx = sim.info["centre"][0]
    # the drop's top: the highest liquid particle above the centre
    n = st.n
    liq = (st.rho[:n] > pts.rho_mid) & (np.abs(st.pos[0, :n] - cx) < 1.0)
    top = float(st.pos[1, :n][liq].max())
    pts.pos[:, 0] = [cx, top + 0.5, 0.0]  # just outside the surface, held
    pts.pos[:, 1] = [cx, top + 8.0, 0.0]  # far in the vapour, held
    pts.pos[:, 2] = [cx + 20.0, 0.4, 0.0]  # stranded on the wall away from the drop, held
    pts.pos[:, 3] = [cx, top + 0.5, 0.0]  # just outside, free
    pts.liquid[:] = [True, True, True, False]
    be.points_sample(st, pts)
    assert pts.rho_s[0] < pts.rho_mid and pts.rho_s[2] < pts.rho_mid  # outside the liquid's surface
    y3 = pts.pos[1, 3]
    be.points_update(pts, 1e-6, 0.0, sim.domain)
    be.points_sample(st, pts)
    assert pts.state[0] == SUSPENDED and pts.liquid[0]
    assert 0.7 * pts.rho_mid < pts.rho_s[0] < 1.3 * pts.rho_mid  # on the surface (a first-order step)
    assert pts.state[1] == SUSPENDED and not pts.liquid[1]
    assert pts.state[2] == DEPOSITED and pts.pos[1, 2] == pytest.approx(0.125) and pts.event_time[2] == 0.0
    assert pts.state[3] == SUSPENDED and pts.pos[1, 3] == pytest.approx(y3, abs=1e-3)


def test_the_wedge_takes_particles_in_thin_liquid_at_the_wall_not_under_an_overhang():
    """particles.points.wedge on a whole drop resting on the wall (180 degrees, as the study cases
    start): a held particle in the overhang beyond the footprint, whose probe one diameter above the
    wall finds the vapour under the drop's edge, stays suspended (it is not in any wedge: it used to
    be sent down onto the wall); a held particle within a diameter of the wall deposits where the
    probe finds no liquid, and not where it does."""
    from coffeering.validation.wall import sessile_case

    case = sessile_case(
        0.5, 8.0, 0.0, "neutral", isothermal=True, relax_steps=0, height_factor=3.0, long_range=FIXED_RANGE
    )
    data = case.model_dump()
    data["case"]["initial_contact_angle"] = 180.0
    data["particles"]["points"] = {"count": 3, "diameter": 0.25, "seed": 0}
    sim = Simulation(Case.model_validate(data))
    pts, st, be = sim.points, sim.state, sim.backend
    assert pts.wedge and pts.confine and not pts.reflect
    cx = sim.info["centre"][0]
    n = st.n
    liq = st.rho[:n] > pts.rho_mid
    x, y = st.pos[0, :n], st.pos[1, :n]
    side = liq & (np.abs(x - cx) > 2.9) & (np.abs(x - cx) < 3.6)
    i = np.flatnonzero(side)[np.argmin(y[side])]  # the lowest liquid particle of the overhang
    bottom = float(y[liq & (np.abs(x - cx) < 0.3)].min())
    pts.pos[:, 0] = [x[i], y[i] + 0.25, 0.0]  # in the overhang, over the vapour under the edge
    pts.pos[:, 1] = [cx, 0.24, 0.0]  # within a diameter of the wall, above the adhesion height 0.225
    pts.pos[:, 2] = [cx, 0.24, 0.0]
    pts.liquid[:] = True
    be.points_sample(st, pts)
    assert y[i] - 0.25 > 1.0 and bottom < 0.5  # an overhang indeed, and liquid on the wall at the axis
    assert pts.rho_s[0] >= pts.rho_mid and pts.rho_w[0] < pts.rho_mid  # held, and vapour beneath
    assert pts.rho_w[2] >= pts.rho_mid  # the liquid at the axis is thicker than the particle
    pts.rho_w[1] = 0.0  # as if the liquid there had thinned below the particle's diameter
    be.points_update(pts, 1e-6, 0.0, sim.domain)
    assert pts.state[0] == SUSPENDED
    assert pts.state[1] == DEPOSITED and pts.pos[1, 1] == pytest.approx(0.125)
    assert pts.state[2] == SUSPENDED
