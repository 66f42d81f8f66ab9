#!/usr/bin/env python
"""What the CPU's rates shell costs for taking its arrays as bundles (tuples): the same rates pass
through the shipped shell (cpu._rates_pass: fields, out, grid, bodies as tuples) and through an
njit(parallel=True) shell that takes every array as its own argument and builds the bundles
inside, alternately in random order in one process (same data, same threads), with the results
checked equal.  Prints the medians and writes them to JSON.

    python scripts/bench_bundles.py [--case configs/drop_2d_large.yaml] [--repeats 20] [--out PATH]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from numba import njit, prange

from coffeering.backends import bundles as B
from coffeering.backends import cpu
from coffeering.backends.cpu import _chunk, _chunks, phys

ROOT = Path(__file__).resolve().parents[1]


@njit(parallel=True, cache=False)
def rates_positional(
    n, nchunk, pos, vel, h, m, kind, rho, T, chi, S, C, acc, dedt, dudt, q_wall, p_wall, p_top, p_solid, pairs,
    lo, length, periodic, csize, ncell, cell_start, hmax, body, bX, bR, ref, par, dim, hmax_all, k1, k2, c0, l1, l2, e0,
    korteweg, conduction, chi_on,
):  # fmt: skip
    """The rates pass with its 43 arguments one by one (the alternative cpu._rates_pass is not)."""
    fields = (pos, vel, h, m, kind, rho, T, chi, S, C)
    out = (acc, dedt, dudt, q_wall, p_wall, p_top, p_solid, pairs)
    grid = (lo, length, periodic, csize, ncell, cell_start, hmax)
    bodies = (body, bX, bR, ref)
    lb = (k1, k2, c0, l1, l2, e0)
    flags = (korteweg, conduction, chi_on)
    for ch in prange(nchunk):
        axt, axg, a0, a1 = _chunk(ch, n, nchunk, grid)
        for a in range(a0, a1):
            phys.rates_particle(a, fields, out, grid, bodies, par, dim, hmax_all, lb, flags, axt, axg)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default=str(ROOT / "configs" / "drop_2d_large.yaml"))
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--out", type=Path, default=ROOT / "bench_out" / "bundles.json")
    a = ap.parse_args()
    from coffeering.config import load_case
    from coffeering.sim import Simulation

    sim = Simulation(load_case(a.case, ["initial.relax_steps=0"]), backend_name="cpu")
    sim.run(steps=2)
    be, st = sim.backend, sim.state
    n = st.n
    arrays = vars(st)
    hmax_all = be._refresh_hmax(st)
    bX, bR = be._bodies_arrays()
    args = (
        B.take(arrays, B.RATES_IN),
        B.take(arrays, B.RATES_OUT),
        be._grid_tuple(),
        (st.body, bX, bR, st.ref),
        be.par,
        be.dim,
        hmax_all,
        be.lb,
        (be.korteweg, be.conduction, be.chi_on),
    )
    flat = [x for arg in args for x in (arg if type(arg) is tuple else (arg,))]

    def bundles():
        be._launch("rates", n, *args)

    def positional():
        rates_positional(n, _chunks(n), *flat)

    runs = {"bundles": bundles, "positional": positional}
    results = {}
    for name, f in runs.items():
        f()
        results[name] = st.acc.copy()
    assert np.array_equal(results["bundles"], results["positional"]), "the two shells differ"
    times: dict = {k: [] for k in runs}
    rng = np.random.default_rng(0)
    for _ in range(a.repeats):
        for k in rng.permutation(list(runs)):
            t0 = time.perf_counter()
            runs[k]()
            times[k].append(time.perf_counter() - t0)
    med = {k: float(np.median(v)) for k, v in times.items()}
    out = {
        "case": a.case,
        "n_particles": n,
        "threads": cpu.numba.get_num_threads(),
        "repeats": a.repeats,
        "median_seconds": med,
        "bundles_over_positional": med["bundles"] / med["positional"],
    }
    for k, v in med.items():
        print(f"{k:11s} median {1e3 * v:8.2f} ms")
    print(f"bundles / positional: {out['bundles_over_positional']:.3f}")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(out, indent=2))
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
