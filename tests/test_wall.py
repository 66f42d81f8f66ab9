"""The heated wall, the open top and the books, on small 2D drops (docs/model.md §4, §6)."""

import math

import numpy as np
import pytest

from coffeering.boundaries import exchange_energies
from coffeering.config import Case
from coffeering.errors import SimulationError
from coffeering.measure import droplet_measures, fit_sphere
from coffeering.physics.params import KIND_BUFFER, KIND_FLUID
from coffeering.sim import Simulation
from coffeering.validation.wall import sessile_case

from .helpers import FIXED_RANGE


def test_images_continue_the_lattice_through_the_wall():
    """A lattice film whose first layer sits dx/2 above the wall is continued exactly by its
    mirror images: its wall layer has the density of the bulk layers above it (to round-off),
    and the cohesive density with w = 1 likewise; with w = 0.5 only the cohesive one changes."""
    from coffeering.backends.cpu import CPUBackend
    from coffeering.cases.base import Domain
    from coffeering.cases.lattice import lattice_points
    from coffeering.config import Case
    from coffeering.sim import build_params
    from coffeering.state import State

    dx = 0.5
    pts = lattice_points(np.zeros(2), np.array([12.0, 6.0]), [24, 12])
    out = {}
    for w in (1.0, 0.5):
        case = Case.model_validate({"dim": 2, "wall": {"wettability": w}, "body": {"gravity": 0.0}})
        dom = Domain.wall_box([12.0, 20.0], 2, 0.0)
        dom.top = False
        st = State.from_arrays(pts, m=0.25, rho=1.0, T=0.6, h=1.8 * dx)
        par = build_params(
            case, {"rho_l_binodal": 1.39, "rho_v_binodal": 0.016, "dx": dx, "rho_l": 1.39, "rho_v": 0.016}, dom
        )
        be = CPUBackend(dom, par, 2, 1.8)
        be.sort(st)
        be.density(st, update_h=False)
        y = st.pos[1, : st.n]
        out[w] = {
            k: (st.rho[: st.n][np.abs(y - yy) < 1e-9], st.rho_lr[: st.n][np.abs(y - yy) < 1e-9])
            for k, yy in (("wall", 0.25), ("bulk", 1.75))
        }
    for k in (0, 1):
        np.testing.assert_allclose(out[1.0]["wall"][k], out[1.0]["bulk"][k].mean(), rtol=1e-12)
    np.testing.assert_allclose(out[0.5]["wall"][0], out[1.0]["wall"][0], rtol=1e-14)  # density: kinematic
    assert np.all(out[0.5]["wall"][1] < 0.9 * out[1.0]["wall"][1])  # cohesion: scaled by w


@pytest.fixture(scope="module")
def evaporating():
    """A 2D drop on a wall 0.3 above it: heats, evaporates, vapour leaves through the top."""
    case = sessile_case(
        0.5, 8.0, 0.3, 1.0, vapour={"ratio": 0.008}, height_factor=3.0, relax_steps=300, long_range=FIXED_RANGE
    )
    sim = Simulation(case)
    lowest = np.inf
    v0 = sim.droplet()["volume"]

    def cb(s, info):
        nonlocal lowest
        lowest = min(lowest, float(s.state.pos[1, : s.state.n].min()))

    sim.run(steps=900, callback=cb)
    return sim, lowest, v0


def test_evaporation_run_keeps_its_books(evaporating):
    sim, lowest, v0 = evaporating
    c = sim.closure()
    b = sim.budget
    assert lowest > 0.0  # no particle crossed the wall (a crossing would have raised)
    assert b.wall_heat > 1e5  # heat did flow in ...
    assert b.n_out > 0  # ... and vapour did leave
    assert abs(c["mass_closure_relative"]) <= 1e-12
    assert abs(c["energy_closure_relative_to_wall_heat"]) < 1e-2
    me = sim.droplet()
    assert me["volume"] < 0.8 * v0  # the drop evaporates


def test_fluid_at_the_wall_reaches_the_wall_temperature():
    """0.1 above the drop (which does not evaporate at T_w = 0.7 in this model): the wall layer
    reaches T_w and the drop follows; the heat that came in is what warmed it."""
    sim = Simulation(
        sessile_case(
            0.5, 8.0, 0.1, 1.0, vapour={"ratio": 0.008}, height_factor=3.0, relax_steps=300, long_range=FIXED_RANGE
        )
    )
    sim.run(steps=800)
    me = sim.droplet()
    Tw = sim.info["wall_temperature"]
    assert me["wall_layer_temperature"] == pytest.approx(Tw, abs=0.005)
    assert me["mean_temperature"] > 0.6 + 0.8 * (Tw - 0.6)
    c = sim.closure()
    assert c["wall_heat"] > 0
    assert abs(c["energy_closure_relative_to_wall_heat"]) < 1e-2


def _crossing(sim):
    """The state made consistent (one density pass at the same h), and the three highest fluid
    particles and the two lowest buffer particles as a crossing."""
    st, be = sim.state, sim.backend
    be.sort(st)
    be.density(st, update_h=False)
    be.temperature(st, st.e)
    n = st.n
    fluid = np.flatnonzero(st.kind[:n] == KIND_FLUID)
    buffer = np.flatnonzero(st.kind[:n] == KIND_BUFFER)
    return fluid[np.argsort(st.pos[1, fluid])[-3:]], buffer[np.argsort(st.pos[1, buffer])[:2]]


def _box_energy_change(sim, leaving, entering) -> float:
    """The box energy's change when ``leaving`` and ``entering`` cross, recomputed from scratch
    (one extra density pass)."""
    st, be = sim.state, sim.backend
    e_before = st.totals()["total_energy"]
    st.kind[leaving] = KIND_BUFFER
    st.kind[entering] = KIND_FLUID
    be.density(st, update_h=False)
    be.temperature(st, st.e)
    return st.totals()["total_energy"] - e_before


def test_exchange_energy_is_exact_for_a_fixed_range(evaporating):
    """The booked energy of particles crossing the top equals the change of the box energy
    recomputed from scratch (one extra density pass), several particles at once."""
    sim, _, _ = evaporating
    leaving, entering = _crossing(sim)
    e0 = sim.state.totals()["total_energy"]
    out, inn = exchange_energies(sim.domain, sim.par, sim.state, leaving, entering)
    assert _box_energy_change(sim, leaving, entering) == pytest.approx(inn - out, rel=1e-10, abs=1e-8 * abs(e0))


def test_exchange_energy_is_exact_with_each_particles_own_range():
    """The variational mode: each particle's rho~ at its own range H_a.  A sparse vapour particle
    at the top reaches the film far below with its range while the liquid's ranges do not reach
    it, so what it gives the others' rho~ (given_sums) is a small part of its own rho~ (the
    symmetric formula missed by 0.9 of the crossing particle's cohesive share on this film).  With
    it the booked energies equal the change of the box energy recomputed from scratch."""
    from coffeering.boundaries import given_sums
    from coffeering.validation.evaporation import film_case

    d = film_case(True).model_dump()
    d["numerics"]["long_range"]["mode"] = "variational"
    d["case"]["width"] = 128.0  # the vapour's range is 41 here
    d["initial"]["relax_steps"] = 0  # the built state: its top vapour already reaches the film
    sim = Simulation(Case.model_validate(d))
    leaving, entering = _crossing(sim)
    st = sim.state
    n = st.n
    box = np.flatnonzero(st.kind[:n] != KIND_BUFFER)
    sigma = np.zeros(n)
    cross = np.concatenate([leaving, entering])
    sigma[cross] = given_sums(sim.domain, sim.par, (st.pos[:, box], st.h[box], st.m[box]), box, st.pos[:, cross], cross)
    assert np.all(sigma[leaving] < 0.5 * st.rho_lr[leaving])  # far from the symmetric rho~ - s
    e0 = st.totals()["total_energy"]
    out, inn = exchange_energies(sim.domain, sim.par, st, leaving, entering, sigma)
    sym_out, _ = exchange_energies(sim.domain, sim.par, st, leaving, entering)
    share = sim.par.alpha * float(np.sum(st.m[leaving] * st.rho_lr[leaving]))
    assert _box_energy_change(sim, leaving, entering) == pytest.approx(inn - out, rel=1e-10, abs=1e-8 * abs(e0))
    assert abs(sym_out - out) > 0.5 * share  # what the symmetric formula would have missed


def test_crossing_the_wall_is_an_error():
    sim = Simulation(sessile_case(0.5, 8.0, 0.0, 1.0, isothermal=True, relax_steps=0, long_range=FIXED_RANGE))
    st = sim.state
    i = int(np.argmin(st.pos[1, : st.n]))
    st.vel[1, i] = -1e4  # thrown at the wall far faster than the step can follow
    sim.dt = 1e-4
    with pytest.raises(SimulationError, match="crossed the wall"):
        for _ in range(5):
            sim.advance()
            sim.dt = 1e-4


def test_circle_fit_and_contact_angle_of_a_synthetic_cap():
    theta = 60.0
    R = 4.0
    yc = -R * math.cos(math.radians(theta))
    phi = np.linspace(0, math.pi, 200)
    pts = np.stack([10 + R * np.cos(phi), yc + R * np.sin(phi)], axis=1)
    pts = pts[pts[:, 1] > 0.5]
    c, r = fit_sphere(pts)
    assert r == pytest.approx(R, rel=1e-10)
    assert math.degrees(math.acos(-c[1] / r)) == pytest.approx(theta, rel=1e-10)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("theta", [5.0, 30.0, 75.0, 90.0, 140.0, 175.0])
def test_cap_angle_inverts_the_size_of_a_circular_cap(dim, theta):
    """cap_angle against caps measured by quadrature (the part above the wall of the circle of
    radius Rc whose centre sits Rc cos(theta) below it, integrated in vertical chords, so the
    overhang of an angle above 90 degrees counts): the angle back to 1e-6 degrees."""
    from coffeering.measure import cap_angle, cap_size

    R = 3.0
    th = math.radians(theta)
    Rc = R / math.sin(th)
    yc = -Rc * math.cos(th)
    x = np.linspace(0.0, Rc, 400001)
    half = np.sqrt(np.maximum(Rc * Rc - x * x, 0.0))
    height = np.maximum(yc + half - np.maximum(yc - half, 0.0), 0.0)
    f = 2.0 * height if dim == 2 else 2.0 * math.pi * x * height
    size = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))
    assert cap_size(dim, R, th) == pytest.approx(size, rel=1e-6)
    assert cap_angle(dim, size, R) == pytest.approx(theta, abs=1e-6)
    if theta == 90.0:  # a half disc, a hemisphere
        assert size == pytest.approx(math.pi * R * R / 2 if dim == 2 else 2 * math.pi * R**3 / 3, rel=1e-6)
    assert math.isnan(cap_angle(dim, 0.0, R)) and math.isnan(cap_angle(dim, size, 0.0))
    assert cap_angle(dim, 1e30, R) == 180.0  # larger than any cap on that base


def test_droplet_measures_of_a_lattice_cap():
    from coffeering.cases.base import Domain

    dx = 0.25
    dom = Domain.wall_box([40.0, 20.0], 2, 2.0)
    xs = (np.arange(160) + 0.5) * dx
    ys = (np.arange(80) + 0.5) * dx
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    R, yc = 6.0, -3.0  # cos(theta) = 0.5: 60 degrees
    inside = (X - 20.0) ** 2 + (Y - yc) ** 2 < R * R
    rho = np.where(inside, 1.3, 0.02).ravel()
    # a diffuse band at the edge for the fit
    r = np.sqrt((X - 20.0) ** 2 + (Y - yc) ** 2).ravel()
    rho = np.where(np.abs(r - R) < 0.5 * dx, 0.66, rho)
    pos = np.stack([X.ravel(), Y.ravel()])
    m = np.full(rho.size, 1.3 * dx * dx)
    out = droplet_measures(pos, rho, m, np.full(rho.size, 0.6), dom, dx, 1.3, 0.02, 1.3)
    assert out["contact_angle"] == pytest.approx(60.0, abs=3.0)
    assert out["contact_radius"] == pytest.approx(R * math.sin(math.radians(60)), abs=dx)
    # the cap that holds the liquid's SPH volume on that radius: the same 60 degrees
    assert out["cap_angle"] == pytest.approx(60.0, abs=3.0)
    assert out["centroid"][0] == pytest.approx(20.0, abs=1e-9)
    # volume: the liquid mass (above the threshold) over rho_l; the cap's area within its band
    assert out["volume"] == pytest.approx(float(np.sum(rho > 0.66)) * dx * dx, rel=1e-12)
    # ... which is the circular segment above the wall, cut at the threshold surface r = R - dx/2
    Rt = R - 0.5 * dx
    th = math.acos(-yc / Rt)
    assert out["volume"] == pytest.approx(Rt * Rt * (th - math.sin(th) * math.cos(th)), rel=0.03)


def test_inflow_through_the_open_top_is_booked_and_refills_the_buffer():
    """Vapour pushed into the box from above (as when the box's pressure drops): buffer particles
    enter and are booked in, the buffer's edge is refilled, and the books still close."""
    sim = Simulation(
        sessile_case(0.5, 8.0, 0.0, 1.0, isothermal=True, relax_steps=0, height_factor=3.0, long_range=FIXED_RANGE)
    )
    st = sim.state
    n = st.n
    nbuf0 = int(np.sum(st.kind[:n] == KIND_BUFFER))
    sel = st.pos[1, :n] > 12.0
    st.vel[1, :n][sel] = -150.0  # the upper vapour and the buffer move down, near the vapour's sound speed
    counts = [nbuf0]
    for _ in range(16):
        sim.run(steps=25)
        counts.append(int(np.sum(st.kind[: st.n] == KIND_BUFFER)))
    c = sim.closure()
    assert sim.budget.n_in > 0 and sim.budget.mass_in > 0
    # buffer particles entered (the count fell) and the edge was refilled (it rose again): the
    # refill comes in rows, once the layer's outer edge has moved a refill gap inwards
    assert min(counts) < nbuf0
    assert any(b > a for a, b in zip(counts, counts[1:], strict=False))
    assert abs(c["mass_closure_relative"]) <= 1e-12
    ids = st.pid[: st.n]
    assert len(np.unique(ids)) == st.n  # new particles got new ids


def test_books_of_a_hot_vapour_box_once_the_film_has_dried():
    """A thin film (two rows) on the wall at superheat 0.2 dries within 0.1, then the box holds
    only hot, sparse vapour, where the fluid's friction mode limit binds (the acoustic one does in
    a liquid).  There the step damps the fastest friction mode stably only while its rate times dt
    stays below 1 (cases.lattice.friction_mode_ratio); with only the rate-sum limit C K / gamma
    (C = 0.125) the mode grew and the books were off by +0.73 of the wall heat at t = 1 (+0.08 by
    t = 0.39, +0.116 at this test's t = 0.6).  With the mode limit they close to the time
    integration's error."""
    from coffeering.validation.evaporation import film_case

    d = film_case(False).model_dump()
    d["case"].update(width=64.0, thickness=0.5)  # the vapour's reach grows to 30 as it heats
    d["numerics"]["long_range"] = {"mode": "variational", "factor": 2.0}
    d["run"]["t_end"] = 0.6
    sim = Simulation(Case.model_validate(d))
    sim.run(t_end=0.6)
    st = sim.state
    n = st.n
    fluid = st.kind[:n] == KIND_FLUID
    mid = 0.5 * (sim.info["rho_l_binodal"] + sim.info["rho_v_binodal"])
    assert st.rho[:n][fluid].max() < 0.5 * mid  # dry: vapour only
    c = sim.closure()
    assert abs(c["mass_closure_relative"]) <= 1e-12
    assert abs(c["energy_closure_relative_to_wall_heat"]) < 5e-3


@pytest.mark.parametrize("mode,box", [("fixed", 60.0), ("variational", None)])
def test_the_wall_drops_box_holds_its_ranges_vapour_reach(mode, box):
    """validation.wall.wall_box_factor: the study's 7.5 D where the fixed range's vapour reach (2 h_v)
    fits half of it, so the validations' fixed-range cases are unchanged; wide enough for the
    variational vapour's 4 h_v (which a 7.5 D box is not: reach 41 against 30), through 300 steps of
    a heated drop whose vapour thins and its h grows (every density pass checks the reach)."""
    case = sessile_case(
        0.5, 8.0, 0.3, "neutral", vapour={"ratio": 0.008}, height_factor=3.0, relax_steps=20, long_range={"mode": mode}
    )
    L = case.case.box_factor * case.case.diameter
    if box is not None:
        assert L == box
    else:
        assert L > 60.0
        small = case.model_dump(mode="json")
        small["case"]["box_factor"] = 7.5
        with pytest.raises(SimulationError, match="interaction reach"):
            Simulation(Case.model_validate(small))
    sim = Simulation(case)
    sim.run(steps=300)
    assert sim.step == 300 and 2.0 * sim.backend.reach(float(sim.state.h[: sim.state.n].max())) < L
