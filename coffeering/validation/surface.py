"""The surface tension of this fluid, two ways: the mechanical definition across a flat film (the
pressure tensor's anisotropy, from the pair virial) and the Laplace law of free drops."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..config import Case
from ..sim import Simulation
from . import quick_range, register
from .fluid import _figure, periodic_mean, slab_bulk, slab_case


def pressure_tensor_sum(sim: Simulation) -> tuple[np.ndarray, np.ndarray]:
    """Per particle (d, d) contributions to V P: the pair virial share (backend.virial, after a
    rates evaluation at the state's velocities) plus m v (x) v.  Returns (diag (3, n), volume
    weights m / rho)."""
    st = sim.state
    be = sim.backend
    be.rates(st)
    w = be.virial(st)
    n = st.n
    v = st.vel[:, :n]
    diag = w[:3] + st.m[:n] * v * v
    return diag, st.m[:n] / st.rho[:n]


#: the liquid of the films and drops starts disordered (initial.disorder, in dx): particles at rest
#: keep the lattice they start on, and a lattice holds stresses a liquid cannot.  On the lattice
#: a film's sigma grew with its thickness (31,279 / 32,240 / 33,722 at 4 / 8 / 16 thick, T = 0.6:
#: the box fixes the lattice's spacing along the film and its bulk kept P_T below P_N by ~370),
#: and a drop's core pressure varied across it (D = 32: Delta p 2,496 within 0.2 R, 2,216 within
#: 0.7 R).  Disordered by 0.2 dx: 33,653 / 33,230 at 8 / 16 thick, the drops' core uniform.
DISORDER = 0.2


def _disordered(case: Case) -> Case:
    data = case.model_dump()
    data["initial"]["disorder"] = DISORDER
    return Case.model_validate(data)


def film_tension(
    T: float, dim: int, dx: float, steps: int, samples: int = 10, rows: int = 16, mode: str | None = None
) -> dict:
    """sigma = (L_N / 2)(P_N - P_T) of a periodic box holding a flat film (two interfaces),
    P the box's pressure tensor (virial + kinetic), averaged over the second half of the run.
    Also kappa, the film's bulk SPH density over its number density (the particles in the middle
    half of the film over that slab's volume): the SPH volumes m / rho of this liquid are 1 / kappa
    of the volume each particle fills (the kernel's self term), which the drops' core pressure
    needs (drop_pressures)."""
    case = _disordered(slab_case(T, dim, dx, mode=mode, rows=rows, steps=steps))
    sim = Simulation(case)
    box = np.asarray(sim.info["box"], float)
    nax = dim - 1
    area = float(np.prod(box[:nax]))
    half = 0.25 * rows * dx  # the middle half of the film
    sim.run(steps=steps // 2)
    chunk = max(1, (steps - sim.step) // samples)
    sig, kap = [], []
    while sim.step < steps:
        sim.run(steps=min(chunk, steps - sim.step))
        diag, _ = pressure_tensor_sum(sim)
        tot = diag.sum(axis=1)
        pn = tot[nax]
        pt = float(np.mean(tot[:nax]))
        sig.append((pn - pt) / (2.0 * area))  # V (P_N - P_T) / (2 A) = (L_N / 2)(P_N - P_T)
        _, _, d, rho = slab_bulk(sim)  # d: each particle's distance from the film's middle plane
        core = d < half
        kap.append(float(np.mean(rho[core]) / (np.sum(sim.state.m[: sim.state.n][core]) / (area * 2.0 * half))))
    return {
        "T": T,
        "dim": dim,
        "dx": dx,
        "steps": steps,
        "sigma": float(np.mean(sig)),
        "sigma_std": float(np.std(sig)),
        "samples": sig,
        "kappa": float(np.mean(kap)),
        "kappa_std": float(np.std(kap)),
        "n_particles": int(sim.state.n),
    }


def drop_case(T: float, dim: int, dx: float, D: float, steps: int, mode: str | None = None) -> Case:
    """An isothermal free drop of diameter D in its vapour, in a periodic box wide enough for the
    vapour's reach (5 D, at least 40); ``mode``: the cohesive range (default the schema's)."""
    return Case.model_validate(
        {
            "name": f"laplace_{dim}d_T{T:g}_D{D:g}",
            "dim": dim,
            "case": {"kind": "drop", "dx": dx, "diameter": D, "box_factor": max(5.0, 40.0 / D)},
            "initial": {"temperature": T, "rho_liquid": "binodal", "vapour_density": "binodal"},
            "thermal": {"isothermal": True},
            "body": {"gravity": 0.0},
            "numerics": {"long_range": {"mode": mode or Case().numerics.long_range.mode}},
            "run": {"steps": steps},
        }
    )


def drop_pressures(
    T: float,
    dim: int,
    dx: float,
    D: float,
    steps: int,
    samples: int = 10,
    kappa: float = 1.0,
    mode: str | None = None,
) -> dict:
    """The pressure jump of a free drop: inside, the virial pressure of the particles within half
    the equimolar radius of the centre (the per-particle half shares of each pair: exact in a
    uniform region, over the volume they fill: their SPH volumes m / rho times ``kappa``, the
    liquid's SPH density over its number density, film_tension); outside, the box's mean pressure
    (the virial theorem makes the box's pressure the outside pressure whatever the drop); the
    equimolar radius from the box's mass, R_e^(d) = (M - rho_v V) / (c_d (rho_l - rho_v)) with
    the core's and the far vapour's mean densities (c_d = pi in 2D, 4 pi / 3 in 3D).  Averaged
    over the second half of the run."""
    case = _disordered(drop_case(T, dim, dx, D, steps, mode=mode))
    sim = Simulation(case)
    L = np.asarray(sim.info["box"], float)
    V = float(np.prod(L))
    cd = math.pi if dim == 2 else 4.0 * math.pi / 3.0
    mid = 0.5 * (sim.info["rho_l_binodal"] + sim.info["rho_v_binodal"])
    sim.run(steps=steps // 2)
    chunk = max(1, (steps - sim.step) // samples)
    rows = []
    while sim.step < steps:
        sim.run(steps=min(chunk, steps - sim.step))
        st = sim.state
        n = st.n
        diag, vol = pressure_tensor_sum(sim)
        x = st.pos[:dim, :n]
        liq = st.rho[:n] > mid
        c = np.array([periodic_mean(x[d, liq], L[d]) for d in range(dim)])
        rel = x - c[:, None]
        rel -= L[:, None] * np.round(rel / L[:, None])
        r = np.sqrt(np.sum(rel**2, axis=0))
        R0 = (np.sum(st.m[:n][liq]) / sim.info["rho_l_binodal"] / cd) ** (1.0 / dim)
        core = r < 0.5 * R0
        far = r > R0 + 0.25 * L.min()
        rho_l = float(np.mean(st.rho[:n][core]))
        rho_v = float(np.mean(st.rho[:n][far])) if far.any() else float(sim.info["rho_v_binodal"])
        M = float(np.sum(st.m[:n]))
        Re = ((M - rho_v * V) / (cd * (rho_l - rho_v))) ** (1.0 / dim)
        p_in = float(np.sum(diag[:dim, core]) / (dim * kappa * np.sum(vol[core])))
        p_out = float(np.sum(diag[:dim]) / (dim * V))
        rows.append((Re, p_in, p_out, rho_l, rho_v))
    a = np.array(rows)
    Re, p_in, p_out = float(a[:, 0].mean()), float(a[:, 1].mean()), float(a[:, 2].mean())
    dp = p_in - p_out
    return {
        "T": T,
        "dim": dim,
        "dx": dx,
        "D": D,
        "steps": steps,
        "R_e": Re,
        "p_in": p_in,
        "p_out": p_out,
        "dp": dp,
        "dp_std": float(np.std(a[:, 1] - a[:, 2])),
        "rho_l_core": float(a[:, 3].mean()),
        "rho_v_far": float(a[:, 4].mean()),
        "sigma_laplace": dp * Re / (dim - 1),
        "kappa": kappa,
        "n_particles": int(sim.state.n),
    }


@register("surface_tension")
def surface_tension(quick: bool, out: Path) -> dict:
    """Surface tension of the vdW fluid (2D, isothermal; full: the default cohesive range, quick: the
    fixed one, quick_range): the
    mechanical definition, sigma = (L_N/2)(P_N - P_T) across a periodic flat film
    (the box's pressure tensor from the pair virial of the very forces the run integrates), and
    the Laplace law of free drops of three radii, Delta p = sigma / R_s at the surface of tension
    R_s = R_e - delta (Delta p from the core's virial pressure and the box's; R_e the equimolar
    radius, which a diffuse interface's width puts a constant delta outside R_s): 1 / Delta p is
    linear in R_e with slope 1 / sigma_L.  Pass: sigma_L within 5 % of the film's at each
    temperature.  dx = 0.5, drops D = 16, 24, 32; quick (CI): T = 0.6, 1,000 steps (after the 1,000
    relaxation steps; the film's sigma moved by 0.15 % from 1,000 to 2,000, the drops' Delta p R_e by
    0.5-1.4 %, on the lattice); full: T = 0.6 and 0.7, 6,000 steps.  The liquid starts disordered
    (DISORDER); on the lattice the drops' Delta p R_e came out 12-15 % above the film's sigma.
    Smaller drops are not a cheaper quick: on the lattice at D = 12, 16, 20 each drop's Delta p R_e
    came out 36,950 / 34,800 / 35,270 (not monotone in R), so the fit's slope was set by the noise;
    disordered, D = 12, 16, 24 read sigma_L 9.4 % below the film, and half the relaxation 7.0 %
    (docs/validation.md)."""
    dx = 0.5
    steps_film, steps_drop = (1000, 1000) if quick else (6000, 6000)
    temps = (0.6,) if quick else (0.6, 0.7)
    sizes = (16.0, 24.0, 32.0)
    mode = (quick_range(quick) or {}).get("mode")
    rows = []
    for T in temps:
        film = film_tension(T, 2, dx, steps_film, mode=mode)
        drops = [drop_pressures(T, 2, dx, D, steps_drop, kappa=film["kappa"], mode=mode) for D in sizes]
        Re = np.array([d["R_e"] for d in drops])
        dp = np.array([d["dp"] for d in drops])
        slope, intercept = np.polyfit(Re, 1.0 / dp, 1)  # 1/dp = (R_e - delta) / sigma
        sig_l = float(1.0 / slope)
        rows.append(
            {
                "T": T,
                "film": film,
                "drops": drops,
                "sigma_film": film["sigma"],
                "sigma_laplace": sig_l,
                "delta": float(-intercept * sig_l),
                "sigma_laplace_each_at_R_e": [d["sigma_laplace"] for d in drops],
                "error": sig_l / film["sigma"] - 1.0,
            }
        )
    passed = all(abs(r["error"]) <= 0.05 for r in rows)
    plt = _figure()
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for r in rows:
        R = np.array([d["R_e"] for d in r["drops"]])
        dp = np.array([d["dp"] for d in r["drops"]])
        (line,) = ax.plot(R, 1 / dp, "o", label=f"T = {r['T']:g}: drops")
        xs = np.linspace(0, 1.1 * R.max(), 20)
        ax.plot(
            xs,
            (xs - r["delta"]) / r["sigma_film"],
            "-",
            color=line.get_color(),
            lw=0.8,
            label="(R - delta) / sigma_film",
        )
        ax.plot(
            xs,
            (xs - r["delta"]) / r["sigma_laplace"],
            ":",
            color=line.get_color(),
            lw=0.8,
            label="fit: slope 1 / sigma_L",
        )
    ax.set_xlabel("equimolar radius R_e")
    ax.set_ylabel("1 / Delta p")
    ax.legend(fontsize=7)
    ax.set_title("Laplace law against the film's mechanical tension")
    fig.tight_layout()
    fig.savefig(out / "surface_tension.png", dpi=120)
    plt.close(fig)
    table = {}
    for r in rows:
        table[f"sigma film T = {r['T']:g}"] = {"value": r["sigma_film"], "reference": "-", "tolerance": "reported"}
        table[f"sigma Laplace T = {r['T']:g}"] = {
            "value": r["sigma_laplace"],
            "reference": r["sigma_film"],
            "tolerance": "5 %",
        }
    return {
        "passed": bool(passed),
        "metrics": {
            f"T_{r['T']:g}": {k: v for k, v in r.items() if k not in ("film", "drops")}
            | {
                "drops": [
                    {
                        k: d[k]
                        for k in (
                            "D",
                            "R_e",
                            "dp",
                            "dp_std",
                            "p_in",
                            "p_out",
                            "rho_l_core",
                            "rho_v_far",
                            "sigma_laplace",
                        )
                    }
                    for d in r["drops"]
                ],
                "film_sigma_std": r["film"]["sigma_std"],
                "kappa": r["film"]["kappa"],
            }
            for r in rows
        },
        "reference": "mechanical definition sigma = integral (p_N - p_T) dz across a flat film (Kirkwood & Buff "
        "1949) against the Laplace law Delta p = sigma / R (2D) of free drops",
        "tolerance": "Laplace sigma within 5 % of the film's at each temperature",
        "table": table,
        "figure": "surface_tension.png",
        "sigma_T": {f"{r['T']:g}": r["sigma_film"] for r in rows},
    }
