#!/usr/bin/env python
"""Measures what the neighbour search design buys: the same steps with cells sized for the
smallest support (coffeering's default: per-cell max h, each particle scans what its own h
and its neighbours' h need) and with one cell size set by the largest reach (every liquid
particle then scans cells as wide as the vapour's reach).  Same pairs are found either way
(the pair counts are printed to show it); the difference is the wasted distance checks.

    python scripts/bench_neighbours.py [--case configs/drop_2d_large.yaml] [--steps 10] [--out PATH]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default=str(ROOT / "configs" / "drop_2d_large.yaml"))
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--out", type=Path, default=ROOT / "bench_out" / "neighbours.json")
    a = ap.parse_args()
    from coffeering.config import load_case
    from coffeering.sim import Simulation

    case = load_case(a.case, ["initial.relax_steps=0"])
    sim = Simulation(case)
    sim.run(steps=1)
    out = {"case": a.case, "n_particles": sim.state.n, "steps": a.steps, "policies": {}}
    for policy in ("smallest", "largest", "smallest"):
        be = sim.backend
        be.cell_policy = policy
        sim.run(steps=1)  # warm-up with this grid
        be.stage_seconds.clear()
        be.pair_counts.clear()
        t0 = time.perf_counter()
        sim.run(steps=a.steps)
        wall = time.perf_counter() - t0
        csize = be._grid[0]
        rec = {
            "seconds_per_step": wall / a.steps,
            "pairs_per_step": sum(be.pair_counts.values()) / a.steps,
            "cell_size": float(csize[0]),
            "n_cells": int(be._grid[1].prod()),
        }
        out["policies"][policy] = rec  # the second 'smallest' run replaces the first (noise check)
        print(
            f"cells sized by the {policy:8s} support: {rec['seconds_per_step']:.3f} s/step, "
            f"{rec['pairs_per_step']:.4g} pairs/step, cell {rec['cell_size']:.3g}, {rec['n_cells']} cells",
            flush=True,
        )
    small, large = out["policies"]["smallest"], out["policies"]["largest"]
    out["speedup"] = large["seconds_per_step"] / small["seconds_per_step"]
    print(f"adaptive cells are {out['speedup']:.2f}x faster than cells sized by the largest reach")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
