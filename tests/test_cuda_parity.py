"""The CUDA path against the CPU path, stage by stage, under the Numba CUDA simulator
(NUMBA_ENABLE_CUDASIM=1 must be set before numba is imported: each check runs in a subprocess).
The same script runs unchanged on a real GPU (without the variable).

Covered so far (issue 5 is in progress): the density pass (rho, rho~, d rho/dh, zeta and the
pair count), the state update (T, u, h), the kicks, the prediction, the drift and the step limit,
on a drop on the heated wall (wall images, open top, buffer particles) and on a 3D periodic box
with a body (periodic wrap): float64 to 1e-12 relative."""

from .helpers import run_under_cudasim

SCRIPT = r"""
import sys
import numpy as np
from coffeering.backends import cuda as cb
from coffeering.sim import Simulation
from coffeering.validation.wall import sessile_case
from coffeering.validation.particles import flow_case

cases = {"wall": sessile_case(0.5, 8.0, 0.3, "neutral", vapour={"ratio": 0.008}, height_factor=3.0, relax_steps=0),
         "periodic3d": flow_case(3, 0.625, 5.0, 0.0)}
worst = 0.0
for label, case in cases.items():
    sim = Simulation(case)
    sim.run(steps=2)
    st, be = sim.state, sim.backend
    n = st.n
    csize, ncell, cell_start, hmax = be._grid
    hmax_all = be._refresh_hmax(st)
    be.density(st, update_h=False)
    ref = (st.rho[:n], st.rho_lr[:n], st.drho_dh[:n], st.zeta[:n], st.pairs[:n])
    got = cb.density_on_device(n, st.pos[:, :n], st.h[:n], st.m[:n], st.kind[:n], be.par, case.dim, be.lo, be.length,
                               be.periodic, csize, ncell, cell_start, hmax, hmax_all, be.lb)
    for name, a, b in zip(("rho", "rho_lr", "drho_dh", "zeta", "pairs"), ref, got):
        err = float(np.abs(a - b).max() / max(np.abs(a).max(), 1e-300))
        print(label, n, name, err)
        worst = max(worst, err)
    # the per-particle stages, on copies of the state (each path starts from the same arrays)
    from coffeering.backends import cpu
    num = case.numerics

    def both(cpu_fn, name, *args, sub=None):
        # the CPU pass over all particles and the kernel over [i0, i1) (sub; all by default:
        # the simulator runs each thread in Python, so the heavy passes check a slice), compared
        # on that slice of every array they write
        i0, i1 = sub if sub is not None else (0, n)
        a1 = [x.copy() if isinstance(x, np.ndarray) else x for x in args]
        a2 = [x.copy() if isinstance(x, np.ndarray) else x for x in args]
        cpu_fn(n, *a1)
        cb.launch(name, i0, i1, *a2)
        out = 0.0
        for x, y in zip(a1, a2):
            if isinstance(x, np.ndarray) and x.dtype.kind == "f" and x.shape[-1] >= n:  # per-particle arrays
                xs, ys = x[..., i0:i1], y[..., i0:i1]
                out = max(out, float(np.abs(xs - ys).max() / max(np.abs(xs).max(), 1e-300)))
        return out

    dt = sim.dt
    from coffeering.physics import params as P
    if sim.bodies is not None:
        bX, bR = sim.bodies.X, sim.bodies.radius
        ch = st.kind[:n] == P.KIND_RIGID
        depth = np.zeros(n)
        depth[ch] = bR[st.body[:n][ch]] - np.sqrt(np.sum(st.ref[:, :n][:, ch] ** 2, axis=0))
    else:
        bX, bR, depth = np.zeros((3, 1)), np.zeros(1), np.zeros(1)
    cap = st.capacity
    # the rates slice: 24 particles from the lowest cells (the wall's images) or about the body
    kids = np.flatnonzero(st.kind[:n] == P.KIND_RIGID)
    i0 = max(0, int(kids[0]) - 12) if kids.size else 0
    sub = (i0, min(n, i0 + 24))
    rates_out = [np.zeros((3, cap))] + [np.zeros(cap) for _ in range(6)] + [np.zeros(cap, np.int64)]
    rates_args = [st.pos, st.vel, st.h, st.m, st.kind, st.rho, st.T, st.chi, be.par, st.S, st.C, *rates_out, case.dim,
                  be.lo, be.length, be.periodic, csize, ncell, cell_start, hmax, hmax_all,
                  bool(be.par[P.P_KORTEWEG] != 0.0)]
    rates_tail = [bool(be.conduction), bool(be.par[P.P_GRAD_H] > 0.5), st.body, bX, bR, depth]

    def cpu_rates(n, *args):
        a = list(args)
        cpu._rates_pass(n, cpu._chunks(n), *a[:29], be.lb, *a[32:])

    errs = {
        "rates": both(cpu_rates, "rates", *rates_args, be.lb[0], be.lb[1], be.lb[2], *rates_tail, sub=sub),
        "state_update": both(cpu._state_update, "state_update", st.rho, st.rho_lr, st.drho_dh, st.e, st.u, st.T, st.h,
                             st.m, be.par, case.dim, num.smoothing_factor, True),
        "kick": both(cpu._kick, "kick", st.vel, st.acc, st.e, st.dedt, 0.5 * dt, case.dim, True),
        "predict": both(cpu._predict, "predict", st.vel, st.acc, st.e, st.dedt, 0.5 * dt, case.dim,
                        np.zeros_like(st.vel), np.zeros_like(st.e)),
        "drift": both(cpu._drift, "drift", st.pos, st.vel, dt, case.dim, be.lo, be.length, be.periodic),
        "step_limit": both(cpu._step_limit, "step_limit", st.h, st.rho, st.T, st.vel, st.acc, st.pos, st.e, st.dedt,
                           be.par, num.cfl, num.viscous_safety, num.thermal_safety, num.force_safety,
                           num.cooling_safety, np.zeros(st.capacity)),
    }
    for name, err in errs.items():
        print(label, n, name, err)
        worst = max(worst, err)
print("WORST", worst)
sys.exit(0 if worst <= 1e-12 else 1)
"""


def test_cuda_stages_match_the_cpu_under_the_cuda_simulator():
    r = run_under_cudasim(SCRIPT)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "WORST" in r.stdout
