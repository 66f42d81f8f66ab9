"""Whole runs, small enough for CI: conservation in an isolated periodic box, isothermal mode."""

import numpy as np

from coffeering.config import Case
from coffeering.sim import Simulation

from .helpers import in_fixed_range


def small_drop(**over):
    """A free 2D drop in the fixed range: the run's mechanics, not the range, are tested here
    (tests/helpers.py, FIXED_RANGE; the default range's conservation: `validate conservation`)."""
    data = {
        "dim": 2,
        "case": {"kind": "drop", "dx": 0.25, "diameter": 8.0, "box_factor": 7.5},
        "initial": {"rho_liquid": "binodal", "relax_steps": 300},
        "body": {"gravity": 0.0},
    }
    data.update(over)
    return Case.model_validate(in_fixed_range(data))


def test_isolated_box_conserves_momentum_energy_and_mass():
    sim = Simulation(small_drop())
    st = sim.state
    e0 = st.totals()
    m0 = st.m[: st.n].sum()
    pscale = 0.0
    worst_p = 0.0

    def cb(s, info):
        nonlocal pscale, worst_p
        t = s.state.totals()
        pscale = max(pscale, float(np.sum(s.state.m * np.sqrt((s.state.vel**2).sum(0)))))
        worst_p = max(worst_p, float(np.abs(t["momentum"] - e0["momentum"]).max()))

    sim.run(steps=300, callback=cb)
    e1 = st.totals()
    assert pscale > 1.0  # the drop and its vapour do move
    assert worst_p < 1e-10 * pscale
    assert abs(e1["total_energy"] - e0["total_energy"]) < 1e-4 * abs(e0["total_energy"])
    # and against the (much smaller) thermal energy, so the test can fail
    thermal = float(np.sum(st.m * sim.case.cv() * st.T))
    assert abs(e1["total_energy"] - e0["total_energy"]) < 2e-3 * thermal
    assert st.m[: st.n].sum() == m0
    assert np.all(np.isfinite(st.T)) and st.T.min() > 0


def test_energy_error_is_second_order_in_dt():
    """Halving the step divides the energy error over a fixed time by ~4 (KDK is 2nd order).

    Measured on the unrelaxed start, whose violent first steps make the time-integration error
    dominate round-off, and with the fixed cohesive range, whose semi-discrete equations conserve
    energy exactly (in the hybrid and adaptive modes H_ab follows h, and the cohesive work done
    through dH/dt, which no force carries, adds a modelling error that does not shrink with dt)."""
    errs = []
    for dtm in (4e-5, 2e-5):
        sim = Simulation(
            small_drop(
                numerics={"dt_max": dtm, "long_range": {"mode": "fixed"}},
                initial={"rho_liquid": "binodal", "relax_steps": 0},
            )
        )
        e0 = sim.state.totals()["total_energy"]
        sim.run(t_end=2e-3)
        errs.append(abs(sim.state.totals()["total_energy"] - e0))
    assert errs[1] < errs[0] / 2.5


def test_relaxation_starts_the_clock_at_rest_and_at_the_initial_temperature():
    sim = Simulation(small_drop())
    st = sim.state
    assert sim.t == 0.0 and sim.step == 0
    assert np.allclose(st.T[: st.n], 0.6)
    # damped: the lattice's start-up motion is gone (speeds far below the sound speed ~900)
    assert np.sqrt((st.vel**2).sum(0)).max() < 50.0


def test_isothermal_mode_holds_temperature():
    sim = Simulation(small_drop(thermal={"isothermal": True, "temperature": 0.65}))
    sim.run(steps=20)
    assert np.allclose(sim.state.T[: sim.state.n], 0.65)
    f = sim.case.fluid
    np.testing.assert_allclose(sim.state.u, sim.case.cv() * 0.65 - f.alpha * sim.state.rho_lr, rtol=1e-12)


def test_float32_precision_stores_float32_and_follows_the_float64_run():
    """numerics.precision float32: the particle arrays are float32, and over 40 steps of an
    isolated drop the run stays with the float64 one (total energy within 1e-5 relative, the
    particles within 1e-3 of a particle spacing), while momentum is still conserved to float32
    round-off of the pair sums (they run in float64 registers)."""
    runs = {}
    for prec in ("float64", "float32"):
        case = small_drop(initial={"rho_liquid": "binodal", "relax_steps": 0}, numerics={"precision": prec})
        sim = Simulation(case)
        e0 = sim.totals()
        o = np.argsort(sim.state.pid[: sim.state.n])
        start = sim.state.pos[:, : sim.state.n][:, o].astype(np.float64)
        sim.run(steps=40)
        st = sim.state
        o = np.argsort(st.pid[: st.n])
        runs[prec] = (st.pos[:, : st.n][:, o].astype(np.float64), sim.totals(), e0, st, start)
    p64, t64, e64, s64, start = runs["float64"]
    p32, t32, e32, s32, _ = runs["float32"]
    moved = np.abs(p64 - start).max()
    print(
        "moved",
        moved,
        "float32 - float64",
        np.abs(p32 - p64).max(),
        "energy",
        abs(t32["total_energy"] - t64["total_energy"]) / abs(t64["total_energy"]),
    )
    assert s32.pos.dtype == np.float32 and s32.rho.dtype == np.float32 and s64.pos.dtype == np.float64
    assert abs(t32["total_energy"] - t64["total_energy"]) < 1e-5 * abs(t64["total_energy"])
    assert np.abs(p32 - p64).max() < 1e-3 * 0.25 < 0.1 * moved  # the particles do move
    assert np.abs(t64["momentum"]).max() < 1e-9 * s64.momentum_scale()
    assert np.abs(t32["momentum"] - e32["momentum"]).max() < 1e-5 * s32.momentum_scale()


def test_run_fraction_counts_to_the_nearest_stop():
    """The progress bar's fraction (and so its ETA) is the run's nearest stop: a drop that reaches
    its stop fraction before t_end is done then, not at t_end."""
    from types import SimpleNamespace

    from coffeering.runner import Totals, run_fraction

    class Writer:
        def totals(self, *a):
            pass

    sim = SimpleNamespace(step=100, t=1.0, droplet=lambda: {"volume": 0.6}, record=lambda: {})
    tot = Totals(Writer(), 1, 0.2, 1.0)
    assert run_fraction(sim, None, 10.0, tot) == 0.1  # before the first row: by time
    tot(sim)  # 40 % of the volume gone out of the 80 % to go
    assert abs(tot.progress - 0.5) < 1e-12
    assert abs(run_fraction(sim, None, 10.0, tot) - 0.5) < 1e-12
    assert run_fraction(sim, 200, 10.0, tot) == 0.5  # steps 100 of 200 ties it
    assert run_fraction(SimpleNamespace(step=5, t=9.0), None, 10.0, tot) == 0.9  # time leads
    assert run_fraction(sim, None, None, None) == 0.0
    import io

    from rich.console import Console

    from coffeering.runner import ProgressBar

    sim.dt = 1e-3
    bar = ProgressBar(Console(file=io.StringIO()), sim, None, 10.0, tot)
    bar(sim)
    assert bar.bar.tasks[0].completed == 0.5 and bar.bar.tasks[0].total == 1.0
    bar.stop()
