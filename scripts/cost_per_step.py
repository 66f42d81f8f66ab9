"""Cost per step of a case at its configured resolution, without running it through.

Builds the case (relaxation skipped unless --relax), takes one step to compile and warm up, then
times --steps single steps; prints and writes JSON (``--json PATH``, default
``bench_out/cost_per_step.json``): particle count, build time, first step, per-step times and
their median, threads, pair interactions per step and the backend's seconds per stage.

    python scripts/cost_per_step.py configs/superheat_0.1.yaml
    python scripts/cost_per_step.py configs/superheat_0.1.yaml --set case.dx=0.5 --steps 5
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case")
    ap.add_argument("--set", action="append", default=[], help="override a case field: a.b=VALUE")
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--relax", action="store_true", help="keep the case's initial relaxation")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--json", default="bench_out/cost_per_step.json")
    args = ap.parse_args()

    import numba

    from coffeering.config import load_case
    from coffeering.sim import Simulation

    if args.threads:
        numba.set_num_threads(args.threads)
    overrides = list(args.set) + ([] if args.relax else ["initial.relax_steps=0"])
    t0 = time.perf_counter()
    sim = Simulation(load_case(args.case, overrides))
    t1 = time.perf_counter()
    sim.run(steps=1)
    t2 = time.perf_counter()
    steps = []
    sim.backend.pair_counts.clear()
    for _ in range(args.steps):
        a = time.perf_counter()
        sim.run(steps=1)
        steps.append(time.perf_counter() - a)
    med = sorted(steps)[len(steps) // 2]
    out = {
        "case": args.case,
        "overrides": args.set,
        "n_particles": int(sim.state.n),
        "points": int(sim.points.n) if sim.points is not None else 0,
        "bodies": int(sim.bodies.n) if sim.bodies is not None else 0,
        "build_s": t1 - t0,
        "first_step_s": t2 - t1,
        "step_s": steps,
        "step_s_median": med,
        "threads": numba.get_num_threads(),
        "dt": sim.dt,
        "pairs_per_step": sum(sim.backend.pair_counts.values()) / max(args.steps, 1),
        "stage_seconds": sim.backend.stage_seconds,
    }
    print(json.dumps(out, indent=1))
    p = Path(args.json)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
