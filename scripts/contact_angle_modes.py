"""The isothermal contact angle of `coffeering validate contact_angle` for chosen wall factors and
cohesive-range modes, side by side: the wettability presets (config.WETTABILITY_PRESETS) were
chosen on the default range's curve, and a range that changes the liquid's cohesion near the
wall changes the angle a given factor gives.  Prints and writes JSON.

    python scripts/contact_angle_modes.py [--modes fixed variational] [--factor 2] [--w 1.5 1.0 0.6]
        [--dx 0.25] [--steps 6000] [--out contact_angle_modes.json]

(the full validation's drop: D = 8, dx = 0.25, T = 0.6, 6,000 steps; the angle is the mean of the
last third of the run, with its standard deviation).
"""

from __future__ import annotations

import argparse
import json
import time

from coffeering.errors import SimulationError
from coffeering.validation.wall import equilibrium_angle


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--modes", nargs="+", default=["fixed", "variational"])
    ap.add_argument("--factor", type=float, default=None, help="numerics.long_range.factor (default: the schema's)")
    ap.add_argument("--w", type=float, nargs="+", default=[1.5, 1.0, 0.6])
    ap.add_argument("--dx", type=float, default=0.25)
    ap.add_argument("--diameter", type=float, default=8.0)
    ap.add_argument("--steps", type=int, default=6000)
    ap.add_argument("--out", default="contact_angle_modes.json")
    a = ap.parse_args()
    rows = []
    for mode in a.modes:
        lr = {"mode": mode, **({"factor": a.factor} if a.factor is not None else {})}
        for w in a.w:
            t0 = time.perf_counter()
            try:
                c = equilibrium_angle(w, a.dx, a.diameter, a.steps, long_range=lr)
            except SimulationError as exc:  # e.g. a range that outgrew the box: recorded, and on
                rows.append({"mode": mode, "w": w, "failed": str(exc)})
                print(json.dumps(rows[-1]), flush=True)
                continue
            row = {
                "mode": mode,
                "factor": a.factor,
                "w": w,
                "angle": c["angle"],
                "angle_std": c["angle_std"],
                "contact_radius": c["contact_radius"],
                "wall_seconds": time.perf_counter() - t0,
            }
            rows.append(row)
            print(json.dumps(row), flush=True)
    with open(a.out, "w") as f:
        json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
