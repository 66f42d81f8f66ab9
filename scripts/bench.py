#!/usr/bin/env python
"""Throughput benchmark of the CPU fluid core (a benchmark, not a timed test).

Cases: the standard 2D drop (configs/drop_2d_large.yaml, ~23,000 particles) and 3D drop
(configs/drop_3d.yaml, ~50,000), each for a fixed number of steps on 1 thread and on all
threads.  Each (case, threads) runs in its own process so that peak RSS is its own; numba
compilation and one warm-up step are excluded from the timing.

Pair interactions count the pairs within support (self excluded), summed over every
neighbour pass of a step: density (short and long range), gradients (short range) and rates
(short and long range).

    python scripts/bench.py [--steps-2d 20] [--steps-3d 4] [--threads 1,2] [--out bench_out/bench.json]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = {"drop_2d": ROOT / "configs" / "drop_2d_large.yaml", "drop_3d": ROOT / "configs" / "drop_3d.yaml"}


def one(name: str, threads: int, steps: int, overrides: list[str]) -> dict:
    import numba

    numba.set_num_threads(threads)
    from coffeering.config import load_case
    from coffeering.sim import Simulation, timed_run

    # no relaxation before t = 0: the benchmark times steps, and the lattice start is a fair load
    case = load_case(CASES[name], ["initial.relax_steps=0", *overrides])
    sim = Simulation(case, threads=threads)  # compiles and evaluates the first rates
    sim.run(steps=1)  # warm-up step
    rec = timed_run(sim, steps)
    return {
        "name": name,
        "dim": case.dim,
        "n_particles": sim.state.n,
        "threads": threads,
        "steps": steps,
        "wall_seconds": rec["wall_seconds"],
        "seconds_per_step": rec["wall_seconds"] / steps,
        "particle_steps_per_s": rec["particle_steps_per_s"],
        "pair_interactions_per_s": rec["pair_interactions_per_s"],
        "pairs_per_step": rec["pairs_per_step"],
        "pairs_per_particle_per_step": rec["pairs_per_step"] / sim.state.n,
        "stage_seconds": rec["stage_seconds"],
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps-2d", type=int, default=20)
    ap.add_argument("--steps-3d", type=int, default=4)
    ap.add_argument("--threads", default=f"1,{os.cpu_count()}", help="comma-separated thread counts")
    ap.add_argument("--cases", default="drop_2d,drop_3d")
    ap.add_argument("--set", action="append", default=[], help="case override a.b=VALUE (applied to every case)")
    ap.add_argument("--out", type=Path, default=ROOT / "bench_out" / "bench.json")
    ap.add_argument("--one", nargs=3, metavar=("CASE", "THREADS", "STEPS"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one:
        print(json.dumps(one(a.one[0], int(a.one[1]), int(a.one[2]), a.set)))
        return
    results = []
    threads = sorted({int(t) for t in a.threads.split(",")})
    for name in a.cases.split(","):
        steps = a.steps_2d if name.endswith("2d") else a.steps_3d
        for t in threads:
            cmd = [sys.executable, __file__, "--one", name, str(t), str(steps)] + [f"--set={s}" for s in a.set]
            out = subprocess.run(cmd, capture_output=True, text=True, check=False)
            if out.returncode != 0:
                sys.exit(f"benchmark {name} on {t} threads failed:\n{out.stderr}")
            r = json.loads(out.stdout.strip().splitlines()[-1])
            results.append(r)
            st = ", ".join(f"{k} {v:.2f}s" for k, v in r["stage_seconds"].items())
            print(f"{name:8s} N={r['n_particles']:6d} threads={t}: {r['seconds_per_step']:.3f} s/step, "
                  f"{r['particle_steps_per_s']:.3g} particle-steps/s, {r['pair_interactions_per_s']:.3g} pairs/s "
                  f"({r['pairs_per_particle_per_step']:.0f} pairs/particle/step), peak {r['peak_rss_mb']:.0f} MB [{st}]",
                  flush=True)
    for name in a.cases.split(","):
        rs = {r["threads"]: r for r in results if r["name"] == name}
        if 1 in rs and len(rs) > 1:
            tmax = max(rs)
            print(f"{name}: speed-up 1 -> {tmax} threads: "
                  f"{rs[tmax]['pair_interactions_per_s'] / rs[1]['pair_interactions_per_s']:.2f}x")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps({"cases": results}, indent=2))
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
