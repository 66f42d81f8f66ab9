"""Does this fluid carry a thermal Marangoni stress?  A flat periodic 2D film along x (its two
faces normal to y, `validate surface_tension`'s film builder, not isothermal after t = 0) starts
with T = T0 + dT sin(kx), k = 2 pi / L_x, in liquid and vapour alike.  At intervals the liquid's
x-velocity is fitted by A cos(kx) + B sin(kx) + C, over the whole film, over its surface layer
(within 1 of either face) and over its middle, and its temperature by the same form.

What to expect: a surface stress (d sigma/dT)(dT/dx) at both faces drives the faces toward the
cold side first (a shear layer that viscosity spreads through the film), then the film as a plug
at the Trouton-limited u = (d sigma/dT) dT / (4 mu h k), h the half-thickness.  The bulk's own
thermal pressure also pushes hot to cold, but as a sound wave: the middle of the film oscillates
about zero while it settles.  A persistent one-signed surface-minus-middle A is the Marangoni
stress.  d sigma/dT is taken from the measured film tensions (docs/model.md, section 3).

    python scripts/marangoni_film.py [--T 0.7] [--dT 0.05] [--steps 1500] [--out marangoni_film.json]

About 4 minutes on one core at dx = 0.5 (1,684 particles).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from coffeering.config import Case
from coffeering.sim import Simulation
from coffeering.validation.fluid import slab_case

#: sigma of this fluid's film at T = 0.6 and 0.7 (dx = 0.5, 6,000 steps, on the lattice: the values the
#: user guide's Marangoni numbers were computed with; started disordered the film gives 33,298 and
#: 26,040, docs/model.md section 3, so d sigma / dT is 3 % steeper)
SIGMA_06, SIGMA_07 = 32607.0, 25563.0


def fit(k: float, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    M = np.stack([np.cos(k * x), np.sin(k * x), np.ones_like(x)], 1)
    return np.linalg.lstsq(M, v, rcond=None)[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--T", type=float, default=0.7)
    ap.add_argument("--dT", type=float, default=0.05)
    ap.add_argument("--steps", type=int, default=1500)
    ap.add_argument("--samples", type=int, default=30)
    ap.add_argument("--out", type=Path, default=Path("marangoni_film.json"))
    a = ap.parse_args()
    dx, rows = 0.5, 16
    data = slab_case(a.T, 2, dx, rows=rows, steps=a.steps).model_dump()
    data["thermal"]["isothermal"] = False
    case = Case.model_validate(data)
    sim = Simulation(case)
    L = float(sim.info["box"][0])
    k = 2.0 * math.pi / L
    st = sim.state
    n = st.n
    T = a.T + a.dT * np.sin(k * st.pos[0, :n])
    st.T[:n] = T
    st.e[:n] = case.cv() * T
    sim.push()
    sim.backend.temperature(st)
    b = case.vdw().binodal(a.T)
    h = 0.5 * rows * dx
    mu = case.fluid.eta_liquid
    dsig_dT = (SIGMA_07 - SIGMA_06) / 0.1
    print(f"film: L = {L:.2f}, half-thickness {h}, {n} particles; d sigma/dT = {dsig_dT:.0f}, mu = {mu}")
    mid = 0.5 * (b.rho_l + b.rho_v)
    rows_out = []
    for _ in range(a.samples):
        sim.run(steps=max(1, a.steps // a.samples))
        s = sim.state
        m = s.rho[: s.n] > mid
        x, y, u, Ts = s.pos[0, : s.n][m], s.pos[1, : s.n][m], s.vel[0, : s.n][m], s.T[: s.n][m]
        surf = np.abs(y - np.median(y)) > h - 1.0
        A = fit(k, x, u)[0]
        A_s, A_m = fit(k, x[surf], u[surf])[0], fit(k, x[~surf], u[~surf])[0]
        dT_now = fit(k, x, Ts)[1]
        u_plug = dsig_dT * dT_now / (4.0 * mu * h * k)
        r = {"t": sim.t, "A": A, "A_surface": A_s, "A_middle": A_m, "T_amplitude": dT_now, "u_trouton": u_plug}
        rows_out.append(r)
        print(
            f"t {sim.t:.4f}  u cos-amplitude: film {A:+.3f}, surface {A_s:+.3f}, middle {A_m:+.3f}, "
            f"surface - middle {A_s - A_m:+.3f} | T amplitude {dT_now:.4f} | Trouton plug {u_plug:+.3f}",
            flush=True,
        )
    a.out.write_text(json.dumps({"T": a.T, "dT": a.dT, "L": L, "h": h, "dsigma_dT": dsig_dT, "samples": rows_out}))
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
