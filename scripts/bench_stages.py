"""Per-step stage times of one case: the minimum and median over many single steps (a benchmark,
not a timed test).

scripts/bench.py sums each stage over a block of steps, so one burst of load on a shared machine
moves the whole figure; here every step is timed on its own and the minimum over the steps is
reported beside the median.  The minimum is the figure to compare two trees by: a step cannot
run faster than its code allows, only slower when the machine is busy.  Run the old tree and the
new one alternately, each first on PYTHONPATH, and compare their minima.

    python scripts/bench_stages.py [--case configs/drop_2d_large.yaml] [--steps 40] [--threads 1]
                                   [--set KEY=VALUE ...] [--out bench_out/stages.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", type=Path, default=ROOT / "configs" / "drop_2d_large.yaml")
    ap.add_argument("--steps", type=int, default=40, help="steps timed one by one (after two warm-up steps)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], help="a case override, KEY=VALUE")
    ap.add_argument("--out", type=Path, default=Path("bench_out") / "stages.json")
    a = ap.parse_args()

    import numba

    numba.set_num_threads(a.threads)
    from coffeering.config import load_case
    from coffeering.sim import Simulation

    # no relaxation before t = 0: the lattice start is a fair load, as in scripts/bench.py
    case = load_case(a.case, ["initial.relax_steps=0", *a.set])
    sim = Simulation(case, threads=a.threads)
    sim.run(steps=2)  # compiles what the first rates did not, and warms the caches
    steps = []
    for _ in range(a.steps):
        sim.backend.stage_seconds.clear()
        sim.run(steps=1)
        steps.append(dict(sim.backend.stage_seconds))
    stages = {
        k: {"min_s": min(s[k] for s in steps), "median_s": statistics.median(s[k] for s in steps)} for k in steps[0]
    }
    total = [sum(s.values()) for s in steps]
    out = {
        "case": str(a.case),
        "n_particles": sim.state.n,
        "threads": a.threads,
        "steps": a.steps,
        "stages": stages,
        "step_min_s": min(total),
        "step_median_s": statistics.median(total),
    }
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(out, indent=2))
    print(
        f"{case.name} N={sim.state.n} threads={a.threads}: step min {out['step_min_s']:.4f} s, "
        f"median {out['step_median_s']:.4f} s; "
        + ", ".join(f"{k} {v['min_s']:.4f}/{v['median_s']:.4f}" for k, v in stages.items())
        + f" (min/median s); wrote {a.out}"
    )


if __name__ == "__main__":
    main()
