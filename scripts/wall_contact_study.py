"""Where the pinned_evaporation drop's point particles deposit, by particle-wall contact model.

Runs the 2D drop of `validate pinned_evaporation` (dx = 0.25, hydrophilic wall, superheat 0.2,
a 75-degree cap; D = 8 by default) with 60 point particles to the end of evaporation, for
``particles.points.wall_contact`` stick and reflect with contact-angle hysteresis (receding
``--receding``, default 45, advancing 100 degrees) and reflect with a free line.  Prints, per
run, the deposits in bins of distance from the axis over the pinned contact radius, how many
deposited before the end and when the line last let go, and writes the numbers to JSON.  About
2.5-3 minutes per run on 2 cores (dx = 0.25).

    python scripts/wall_contact_study.py [--diameter 8] [--dx 0.25] [--receding 45] [--pinning wettability|hold]
        [--runs NAME ...] [--out DIR]

(--dx 0.5 and 0.125 with --runs hysteresis_stick: the resolution study of the deposit.)
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import h5py
import numpy as np

from coffeering.config import Case
from coffeering.runner import run_case
from coffeering.validation.wall import pinned_case

RUNS = {
    "hysteresis_stick": ("hysteresis", "stick"),
    "hysteresis_reflect": ("hysteresis", "reflect"),
    "free_reflect": ("free", "reflect"),
}


def deposit_profile(path: Path, bins: int = 6, span: float = 1.2) -> dict:
    with h5py.File(path, "r") as f:
        g = f["droplet"]
        t = g["time"][()]
        R = g["contact_radius"][()]
        pinned = g["pinned"][()]
        V = g["volume"][()]
        cx = float(g["centroid"][0][0])
        d = f["deposits"]
        r = np.abs(d["position"][()][:, 0] - cx)
        when = d["time"][()]
    R0 = float(R[np.argmax(pinned > 0)] if pinned.any() else R[0])
    on = np.flatnonzero(pinned > 0)
    off = on[-1] + 1 if on.size and on[-1] + 1 < t.size else None  # the last release
    hist, edges = np.histogram(r / R0, bins=bins, range=(0.0, span))
    return {
        "R_reference": R0,
        "bin_edges_over_R": edges.tolist(),
        "deposits_per_bin": hist.tolist(),
        "beyond": int(np.sum(r / R0 >= span)),
        "deposited": int(r.size),
        "deposited_before_end": int(np.sum(when < t[-1] - 1e-9)),
        "t_end": float(t[-1]),
        "R_end": float(R[-1]),
        "t_release": float(t[off]) if off is not None else None,
        "volume_left_at_release": float(V[off] / V[0]) if off is not None else None,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--diameter", type=float, default=8.0)
    ap.add_argument("--dx", type=float, default=0.25)
    ap.add_argument("--receding", type=float, default=45.0, help="receding angle, degrees (hysteresis runs)")
    ap.add_argument(
        "--pinning",
        choices=("wettability", "hold"),
        default="wettability",
        help="the hysteresis mechanism (wall.contact_line.pinning; the user guide's runs before 2026-12-18: hold)",
    )
    ap.add_argument("--runs", nargs="+", choices=list(RUNS), default=list(RUNS))
    ap.add_argument("--out", type=Path, default=Path("wall_contact_study"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    results = {}
    for name in args.runs:
        line, contact = RUNS[name]
        cl = (
            {"model": "free"}
            if line == "free"
            else {
                "model": "hysteresis",
                "pinning": args.pinning,
                "receding_angle": args.receding,
                "advancing_angle": 100.0,
            }
        )
        data = pinned_case(args.dx, args.diameter, 0.2, cl, 8.0, name=name, points=60).model_dump()
        data["particles"]["points"]["wall_contact"] = contact
        tag = f"_r{args.receding:g}_{args.pinning}" if line == "hysteresis" else ""
        path = args.out / f"{name}{tag}_D{args.diameter:g}_dx{args.dx:g}.h5"
        for old in (path, path.with_name(path.stem + ".ckpt.h5")):
            old.unlink(missing_ok=True)  # this script's own output folder
        summary = run_case(Case.model_validate(data), path, progress=False)
        results[name] = {**deposit_profile(path), "wall_seconds": summary["wall_seconds"], "dx": args.dx}
        if line == "hysteresis":
            results[name]["receding_angle"] = args.receding
        r = results[name]
        print(
            f"{name}: deposits per {r['bin_edges_over_R'][1]:.1f} R_pin bin {r['deposits_per_bin']} "
            f"(+{r['beyond']} beyond), {r['deposited_before_end']} of {r['deposited']} before the end "
            f"(t = {r['t_end']:.3g}), released at t = {r['t_release']} with {r['volume_left_at_release']} "
            f"of the volume, {summary['wall_seconds']:.0f} s",
            flush=True,
        )
    js = args.out / f"wall_contact_study_D{args.diameter:g}_dx{args.dx:g}_r{args.receding:g}.json"
    js.write_text(json.dumps(results, indent=2))
    print(f"wrote {js}")


if __name__ == "__main__":
    main()
