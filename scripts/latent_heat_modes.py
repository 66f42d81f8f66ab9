"""The latent-heat balance of `coffeering validate latent_heat` for each cohesive-range mode: the
same evaporating film (2D, dx = 0.25, superheat 0.2; coffeering.validation.evaporation.film_case),
run once per `numerics.long_range.mode`, and its Q_net / (m_e L) over the steady window.  Where the
model's vapour at coexistence is off the binodal (`validate coexistence`), the heat a unit of
evaporated mass takes is off the vdW latent heat too: this prints how far, mode by mode.

    python scripts/latent_heat_modes.py [--modes fixed hybrid adaptive] [--width 64] [--factor F]
        [--thickness 3] [--out latent_heat_modes.json]

--factor sets numerics.long_range.factor (the fixed range H = factor h_l; the adaptive one
factor h_ab).  The film must be thicker than the cohesive kernel's support 2H for its core to be
a bulk liquid: 3 (12 rows) holds the default fixed range's 2H = 3.6 h_l = 1.6, not H = 4 h_l's
3.6; take --thickness 6 there.

The adaptive and hybrid ranges grow with the vapour's smoothing length, so their box must be
wider than the fixed mode's: at 48 the hybrid range reached 24.3 and the run stopped (a mode that
fails is recorded with its error).  The fixed mode at 48 (2,300 liquid particles) took 17 minutes
on 2 cores beside another job.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from coffeering.config import Case
from coffeering.errors import SimulationError
from coffeering.validation.evaporation import film_case, film_heat


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--modes", nargs="+", default=["fixed", "hybrid", "adaptive"])
    ap.add_argument("--width", type=float, default=64.0, help="box length along the wall")
    ap.add_argument("--t-end", type=float, default=2.4)
    ap.add_argument("--factor", type=float, default=None, help="numerics.long_range.factor (default: the mode's)")
    ap.add_argument("--thickness", type=float, default=None, help="the film's thickness (default: film_case's, 3)")
    ap.add_argument("--out", default="latent_heat_modes.json")
    a = ap.parse_args()
    rows = []
    for mode in a.modes:
        d = film_case(False).model_dump()
        d["case"]["width"] = a.width
        d["run"]["t_end"] = a.t_end
        d["numerics"]["long_range"]["mode"] = mode
        if a.factor is not None:
            d["numerics"]["long_range"]["factor"] = a.factor
        if a.thickness is not None:
            d["case"]["thickness"] = a.thickness
        t0 = time.perf_counter()
        try:
            fh = film_heat(Case.model_validate(d), every=50)
        except SimulationError as exc:  # e.g. the range outgrew the box: recorded, and on to the next mode
            rows.append({"mode": mode, "failed": str(exc), "wall_seconds": time.perf_counter() - t0})
            print(json.dumps(rows[-1]), flush=True)
            continue
        w = fh["whole"]
        row = {
            "mode": mode,
            "ratio": w.get("ratio"),
            "thirds": [th.get("ratio") for th in fh["thirds"]],
            "window": w.get("t"),
            "mass_evaporated": w.get("mass_evaporated"),
            "T_surface": w.get("T_surface"),
            "latent_heat": w.get("latent_heat"),
            "energy_closure_relative_to_wall_heat": fh["closure"]["energy_closure_relative_to_wall_heat"],
            "energy_closure_at_window_end_relative_to_wall_heat": fh["closure_at_window_end"],
            "wall_seconds": time.perf_counter() - t0,
        }
        rows.append(row)
        print(json.dumps(row), flush=True)
    meta = {"width": a.width, "t_end": a.t_end, "factor": a.factor, "thickness": a.thickness}
    Path(a.out).write_text(json.dumps(meta | {"rows": rows}, indent=1))
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
