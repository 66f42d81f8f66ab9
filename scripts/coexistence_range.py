"""Coexistence of the fixed cohesive range against its length: the isothermal 2D films of
`coffeering validate coexistence` (dx = 0.5, 16 rows) in the `fixed` mode with H = factor x h of
the liquid, for several factors, started with the vapour at the binodal and off it.

The one-fluid issue's second candidate is the consistent pair form "with a range that resolves
the vapour": the default H = 2 h_l reaches 2H = 7.2 liquid spacings, while the binodal vapour's
own spacing is (rho_l/rho_v)^(1/2) = 9.3 / 6.0 / 4.2 liquid spacings at T = 0.6 / 0.7 / 0.8 (2D),
so at 0.6 a vapour particle has no vapour neighbour inside the cohesive kernel.  A longer range
should let the vapour take part in the cohesion; whether the film then exchanges mass with it and
brings it to the binodal is what this measures.  Each film prints, every --every steps, the far
vapour's mass per volume and its SPH mean against the binodal, and the liquid's mass change
(docs/validation.md, "What the coexistence films measure"), and its cost per step.

    python scripts/coexistence_range.py [--T 0.7 0.8] [--factors 2 3 4] [--starts 1 0.5]
        [--steps 6000] [--every 500] [--widen 1] [--out coexistence_range.json]
"""

from __future__ import annotations

import argparse
import json
import time

from coffeering.config import Case
from coffeering.sim import Simulation
from coffeering.validation.fluid import slab_case, slab_sample, slab_vapour_mass_density

DX = 0.5  # the quick films' spacing (validate coexistence)


def film(T: float, factor: float, start: float, steps: int, every: int, widen: float = 1.0, mode="fixed") -> dict:
    if mode != "fixed":  # the mode's own film (validate coexistence's, 16 rows), H = factor h
        rows = 16
        d = slab_case(T, 2, DX, mode=mode, rows=rows, steps=steps, vapour_factor=start).model_dump()
        d["numerics"]["long_range"]["factor"] = factor
        d["case"]["box"][0] *= widen
        return _run(d, T, factor, start, steps, every, rows, f"{mode} H {factor:g} h")
    # the film scales with the range (16 rows at the default H = 2 h_l): its middle half must lie
    # beyond the cohesive kernel's support (2 H) from either face, or its core is not a bulk
    # liquid (at H = 4 h_l on 16 rows the middle read 16-22 % below the binodal after the start's relaxation)
    rows = round(8 * factor)
    d = slab_case(T, 2, DX, mode="fixed", rows=rows, steps=steps, vapour_factor=start).model_dump()
    d["numerics"]["long_range"]["factor"] = factor
    # the box must hold twice the cohesive kernel's support (2 H) across its width
    h_l = d["numerics"]["smoothing_factor"] * DX
    d["case"]["box"][0] = max(d["case"]["box"][0], 2.0 * 2.0 * factor * h_l * 1.25)
    # --widen: the same film in a wider box (whether the vapour's density depends on the box)
    d["case"]["box"][0] *= widen
    return _run(d, T, factor, start, steps, every, rows, f"H {factor:g} h_l")


def _run(d, T, factor, start, steps, every, rows, label):
    """The film of case data d, sampled every ``every`` steps."""
    sim = Simulation(Case.model_validate(d))
    rho_v_ref, rho_l_ref = sim.info["rho_v_binodal"], sim.info["rho_l_binodal"]
    _, liquid0 = slab_vapour_mass_density(sim)
    series = []
    t0 = time.perf_counter()
    while sim.step < steps:
        sim.run(steps=min(every, steps - sim.step))
        rl, rv, rvm, liq, _, _ = slab_sample(sim)
        series.append(
            {
                "step": sim.step,
                "t": sim.t,
                "err_l": rl / rho_l_ref - 1.0,
                "err_v_sph": rv / rho_v_ref - 1.0,
                "err_v_mass": rvm / rho_v_ref - 1.0,
                "liquid_mass_change": liq / liquid0 - 1.0,
            }
        )
        print(f"  T {T:g} {label} start {start:g}: " + json.dumps(series[-1]), flush=True)
    wall = time.perf_counter() - t0
    return {
        "T": T,
        "mode": d["numerics"]["long_range"]["mode"],
        "range_factor": factor,
        "vapour_start_factor": start,
        "rows": rows,
        "n_particles": sim.info["n_particles"],
        "box": d["case"]["box"],
        "seconds_per_step": wall / steps,
        "series": series,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--T", type=float, nargs="+", default=[0.7, 0.8])
    ap.add_argument("--factors", type=float, nargs="+", default=[2.0, 3.0, 4.0])
    ap.add_argument("--starts", type=float, nargs="+", default=[1.0, 0.5])
    ap.add_argument("--steps", type=int, default=6000)
    ap.add_argument("--every", type=int, default=500)
    ap.add_argument(
        "--widen",
        type=float,
        default=1.0,
        help="the box's width times this (box-size independence); not a whole number: a whole multiple "
        "of the periodic lattice start replays the narrow box's motion until round-off parts them",
    )
    ap.add_argument(
        "--mode",
        default="fixed",
        choices=["fixed", "variational"],
        help="fixed: H = factor h_l, the film scaled with it; variational: H_a = factor h_a, the 16-row film",
    )
    ap.add_argument("--out", default="coexistence_range.json")
    a = ap.parse_args()
    rows = []
    for T in a.T:
        for factor in a.factors:
            for start in a.starts:
                rows.append(film(T, factor, start, a.steps, a.every, a.widen, a.mode))
                last = rows[-1]["series"][-1]
                print(
                    json.dumps(
                        {
                            k: rows[-1][k]
                            for k in ("T", "range_factor", "vapour_start_factor", "n_particles", "seconds_per_step")
                        }
                        | {"final": last}
                    ),
                    flush=True,
                )
                with open(a.out, "w") as fh:  # rewritten after each film: a stopped sweep keeps what it ran
                    json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
