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

The GPU (``--backend cuda``): the study's 3D case (configs/superheat_0.1.yaml: a drop of D = 8 on
the heated wall with an open top), with 2000 of its 8000 point particles and none of its 14 rigid
bodies (at the coarse sizes the drop cannot hold them all; both cost little beside the fluid), at
the particle counts of ``--sizes`` (dx from N ~ dx^-3, N as built is reported), every precision of ``--precisions``
and every strategy of ``--strategies`` (gather, tiles), in one process so each kernel
compiles once per precision.  The single-core CPU reference is measured on the same machine at
``--cpu-size`` particles (one thread) and extrapolated per pair interaction to each size (the
JSON says so: ``cpu_reference``); speed-up = CPU seconds per step / GPU seconds per step.

    python scripts/bench.py --backend cuda [--sizes 1e4,3.2e4,1e5,3.2e5] [--precisions float64,float32]
                            [--strategies gather,tiles] [--steps 5] [--cpu-size 1e4] [--out bench_out/bench_cuda.json]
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


STUDY_3D = ROOT / "configs" / "superheat_0.1.yaml"
STUDY_N, STUDY_DX = 130_000, 0.25  # its particle count at its resolution (configs/superheat_0.1.yaml)


def one_study(
    size: float, steps: int, backend: str, precision: str, threads: int | None = None, strategies: tuple = ("gather",)
) -> list[dict]:
    """The study's 3D case at about ``size`` particles: seconds per step and pairs per second, one
    record per strategy (one build: the strategy is switched on the built run, which goes on)."""
    import time

    from coffeering.config import load_case
    from coffeering.sim import Simulation, timed_run

    dx = STUDY_DX * (STUDY_N / float(size)) ** (1.0 / 3.0)
    case = load_case(
        STUDY_3D,
        [
            "initial.relax_steps=0",
            "particles.rigid=[]",
            "particles.points.count=2000",
            f"case.dx={dx:.5f}",
            f"numerics.backend={backend}",
            f"numerics.precision={precision}",
            f"numerics.gpu_strategy={strategies[0]}",
        ],
    )
    t0 = time.perf_counter()
    sim = Simulation(case, threads=threads)
    build = time.perf_counter() - t0
    rows = []
    for strategy in strategies:
        if hasattr(sim.backend, "strategy"):
            sim.backend.strategy = strategy
        t0 = time.perf_counter()
        sim.run(steps=2)  # compiles the strategy's kernels and warms up
        warm = time.perf_counter() - t0
        rec = timed_run(sim, steps)
        rows.append(
            {
                "backend": sim.backend.name,
                "precision": precision,
                "strategy": getattr(sim.backend, "strategy", None),
                "dx": dx,
                "n_particles": sim.state.n,
                "steps": steps,
                "build_s": build,
                "warm_up_s": warm,
                "seconds_per_step": rec["wall_seconds"] / steps,
                "pair_interactions_per_s": rec["pair_interactions_per_s"],
                "pairs_per_step": rec["pairs_per_step"],
                "stage_seconds": rec["stage_seconds"],
                "host_copies": getattr(sim.backend, "host_copies", 0),
                "refill_checks": sim.refill_checks,
            }
        )
    return rows


def _write(out: Path, cpu: dict, strategies: list, rows: list) -> None:
    rec = {
        "cpu_reference": {
            **cpu,
            "how": "measured on one thread at cpu_size particles; extrapolated per pair interaction to each size",
        },
        "strategies": strategies,
        "cases": rows,
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rec, indent=2))


def bench_cuda(a) -> None:
    """The GPU benchmark (module doc)."""
    sizes = [float(x) for x in a.sizes.split(",")]
    rows = []
    cmd = [sys.executable, __file__, "--one-study", str(float(a.cpu_size)), str(a.steps), "cpu", "float64"]
    out = subprocess.run(cmd, capture_output=True, text=True, check=False, env=dict(os.environ, NUMBA_NUM_THREADS="1"))
    if out.returncode != 0:
        sys.exit(f"CPU reference failed:\n{out.stderr[-3000:]}")
    cpu = json.loads(out.stdout.strip().splitlines()[-1])[0]
    cpu_pairs_per_s = cpu["pair_interactions_per_s"]
    print(
        f"cpu 1 thread N={cpu['n_particles']}: {cpu['seconds_per_step']:.3f} s/step, {cpu_pairs_per_s:.3g} pairs/s",
        flush=True,
    )
    strategies = a.strategies.split(",")
    for prec in a.precisions.split(","):
        for size in sorted(sizes, reverse=True):  # the largest first: a time limit cuts the cheap ones
            for r in one_study(size, a.steps, "cuda", prec, strategies=tuple(strategies)):
                cpu_s = r["pairs_per_step"] / cpu_pairs_per_s  # the single core's time per step, per pair
                r["cpu_seconds_per_step_extrapolated"] = cpu_s
                r["speedup_vs_one_core"] = cpu_s / r["seconds_per_step"]
                rows.append(r)
                _write(a.out, cpu, strategies, rows)  # kept so far, should a time limit stop the run
                print(
                    f"cuda {prec} {r['strategy']} N={r['n_particles']:7d}: {r['seconds_per_step'] * 1e3:.2f} ms/step, "
                    f"{r['pair_interactions_per_s']:.3g} pairs/s, speed-up {r['speedup_vs_one_core']:.0f}x "
                    f"(host copies {r['host_copies']}, refill checks {r['refill_checks']})",
                    flush=True,
                )
    _write(a.out, cpu, strategies, rows)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        for prec in a.precisions.split(","):
            for strat in strategies:
                rs = sorted(
                    (r for r in rows if r["precision"] == prec and r["strategy"] == strat),
                    key=lambda r: r["n_particles"],
                )
                ns = [r["n_particles"] for r in rs]
                ax[0].loglog(ns, [r["speedup_vs_one_core"] for r in rs], "o-", label=f"{strat}, {prec}")
                ax[1].loglog(ns, [r["pair_interactions_per_s"] for r in rs], "o-", label=f"{strat}, {prec}")
        ax[0].set(xlabel="particles", ylabel="speed-up over one CPU core (per-pair extrapolation)")
        ax[1].set(xlabel="particles", ylabel="pair interactions per second")
        for x in ax:
            x.legend()
            x.grid(True, which="both", alpha=0.3)
        fig.tight_layout()
        fig.savefig(a.out.with_suffix(".png"), dpi=120)
    except ImportError:
        print("matplotlib missing: no plot")
    print(f"wrote {a.out}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--backend", default="cpu", choices=("cpu", "cuda"))
    ap.add_argument("--sizes", default="1e4,3.2e4,1e5,3.2e5", help="cuda: particle counts (comma-separated)")
    ap.add_argument("--precisions", default="float64,float32", help="cuda: precisions (comma-separated)")
    ap.add_argument("--strategies", default="gather,tiles", help="cuda: numerics.gpu_strategy values (comma-separated)")
    ap.add_argument("--steps", type=int, default=5, help="cuda: timed steps per size")
    ap.add_argument("--cpu-size", type=float, default=1e4, help="cuda: particles of the one-core CPU reference")
    ap.add_argument("--one-study", nargs=4, metavar=("SIZE", "STEPS", "BACKEND", "PRECISION"), help=argparse.SUPPRESS)
    ap.add_argument("--steps-2d", type=int, default=20)
    ap.add_argument("--steps-3d", type=int, default=4)
    ap.add_argument("--threads", default=f"1,{os.cpu_count()}", help="comma-separated thread counts")
    ap.add_argument("--cases", default="drop_2d,drop_3d")
    ap.add_argument("--set", action="append", default=[], help="case override a.b=VALUE (applied to every case)")
    ap.add_argument("--out", type=Path, default=ROOT / "bench_out" / "bench.json")
    ap.add_argument("--one", nargs=3, metavar=("CASE", "THREADS", "STEPS"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one_study:
        print(
            json.dumps(
                one_study(
                    float(a.one_study[0]),
                    int(a.one_study[1]),
                    a.one_study[2],
                    a.one_study[3],
                    threads=1 if a.one_study[2] == "cpu" else None,
                )
            )
        )  # a list of records
        return
    if a.backend == "cuda":
        if a.out == ROOT / "bench_out" / "bench.json":
            a.out = ROOT / "bench_out" / "bench_cuda.json"
        bench_cuda(a)
        return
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
            print(
                f"{name:8s} N={r['n_particles']:6d} threads={t}: {r['seconds_per_step']:.3f} s/step, "
                f"{r['particle_steps_per_s']:.3g} particle-steps/s, {r['pair_interactions_per_s']:.3g} pairs/s "
                f"({r['pairs_per_particle_per_step']:.0f} pairs/particle/step), peak {r['peak_rss_mb']:.0f} MB [{st}]",
                flush=True,
            )
    for name in a.cases.split(","):
        rs = {r["threads"]: r for r in results if r["name"] == name}
        if 1 in rs and len(rs) > 1:
            tmax = max(rs)
            print(
                f"{name}: speed-up 1 -> {tmax} threads: "
                f"{rs[tmax]['pair_interactions_per_s'] / rs[1]['pair_interactions_per_s']:.2f}x"
            )
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps({"cases": results}, indent=2))
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
