"""Fluid-core validations: liquid–vapour coexistence of flat slabs against the Maxwell
binodal, and conservation in an isolated periodic box."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..config import Case
from ..sim import Simulation
from . import register


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def periodic_mean(x: np.ndarray, L: float) -> float:
    """Mean position on a periodic axis of length L (circular mean: safe across the boundary)."""
    ang = 2 * math.pi * x / L
    return (math.atan2(np.sin(ang).mean(), np.cos(ang).mean()) * L / (2 * math.pi)) % L


# ------------------------------------------------------------------------------------------
def slab_case(
    T: float,
    dim: int,
    dx: float,
    mode: str | None = None,
    rows: int = 16,
    steps: int = 2000,
    vapour_factor: float = 1.0,
) -> Case:
    """A film of ``rows`` liquid layers held at T, in a box sized by the vapour's reach: the
    box is wider than twice the longest interaction range (adaptive 4 h_v, else 2 h_v, with a
    margin for the vapour's h to grow) and the vapour gap holds a bulk region more than one
    adaptive range from each interface.  The vapour starts at ``vapour_factor`` times the binodal
    density (the box is sized for the binodal's)."""
    base = Case(dim=dim)
    mode = mode or base.numerics.long_range.mode
    f = base.vdw()
    b = f.binodal(T)
    eps = base.numerics.smoothing_factor
    s_v = dx * (b.rho_l / b.rho_v) ** (1.0 / dim)
    reach = (4.0 if mode in ("adaptive", "variational") else 2.0) * eps * s_v
    lateral = max(24 * dx, 2.0 * 2.0 * reach)  # the vapour h fluctuates: keep a margin of 2
    gap = 3.0 * 4.0 * eps * s_v
    box = [lateral] * (dim - 1) + [rows * dx + gap]
    return Case.model_validate(
        {
            "name": f"slab_{dim}d_T{T:g}",
            "dim": dim,
            "case": {"kind": "slab", "dx": dx, "box": box, "thickness": rows * dx},
            "initial": {
                "temperature": T,
                "rho_liquid": "binodal",
                "vapour_density": "binodal" if vapour_factor == 1.0 else float(vapour_factor * b.rho_v),
            },
            "thermal": {"isothermal": True},
            "body": {"gravity": 0.0},
            "numerics": {"long_range": {"mode": mode}},
            "run": {"steps": steps},
        }
    )


def slab_bulk(sim: Simulation) -> tuple[float, float, np.ndarray, np.ndarray]:
    """Bulk densities far from the interfaces: the liquid in the middle half of the film,
    the vapour in the middle third of the gap (mean SPH densities).  Also the (normal
    coordinate, density) cloud."""
    rl, rv, d, rho, _ = _slab_regions(sim)
    return rl, rv, d, rho


def slab_vapour_mass_density(sim: Simulation) -> tuple[float, float]:
    """The far vapour's density as mass per volume (the particles' mass in the middle third of
    the gap over that region's volume), and the mass of the liquid (SPH density above the
    phases' mid density).  The SPH mean of a sparse vapour is not its density once it is
    disordered: a particle's own kernel term is 2/(pi eps_k^2) = 0.196 of its summation density
    in 2D, so an uncorrelated gas reads 1/(1 - 0.196) = 1.24 times its mass density, a clustered
    one more, a lattice about 1 (docs/validation.md, "What the coexistence films measure")."""
    *_, (mass_far, vol_far, mass_liq) = _slab_regions(sim)
    return mass_far / vol_far, mass_liq


def slab_sample(sim: Simulation) -> tuple[float, float, float, float, np.ndarray, np.ndarray]:
    """slab_bulk and slab_vapour_mass_density from one pass over the regions: the liquid's and
    the far vapour's mean SPH densities, the far vapour's mass per volume, the liquid's mass, and
    the (normal coordinate, density) cloud."""
    rl, rv, d, rho, (mass_far, vol_far, mass_liq) = _slab_regions(sim)
    return rl, rv, mass_far / vol_far, mass_liq, d, rho


def _slab_regions(sim: Simulation):
    """slab_bulk's regions: the liquid's and the far vapour's mean SPH densities, each particle's
    distance from the film's middle plane and its density, and (far vapour mass, far region
    volume, liquid mass)."""
    st = sim.state
    n = st.n
    ax = sim.case.dim - 1
    L = sim.info["box"][-1]
    z = st.pos[ax, :n]
    rho = st.rho[:n]
    mid = 0.5 * (sim.info["rho_l_binodal"] + sim.info["rho_v_binodal"])
    liq = rho > mid
    zc = periodic_mean(z[liq], L)  # the film may drift through the periodic boundary
    d = np.abs(((z - zc + 0.5 * L) % L) - 0.5 * L)
    thick = liq.sum() * st.m[0] / sim.info["rho_l_binodal"] / np.prod(sim.info["box"][:-1])
    inner = d < 0.25 * thick
    gap = L - thick
    far = d > 0.5 * thick + gap / 3.0
    m = st.m[:n]
    masses = (float(m[far].sum()), gap / 3.0 * float(np.prod(sim.info["box"][:-1])), float(m[liq].sum()))
    return float(rho[inner].mean()), float(rho[far].mean()), d, rho, masses


def run_slab(T, dim, dx, steps, mode=None, rows=16, samples=20, vapour_factor=1.0):
    case = slab_case(T, dim, dx, mode=mode, rows=rows, steps=steps, vapour_factor=vapour_factor)
    sim = Simulation(case)
    ref = sim.info
    start = steps // 2  # average over the second half of the run
    rl, rv, rvm = [], [], []
    _, liquid_start = slab_vapour_mass_density(sim)
    liquid_end = liquid_start  # the last sample's, below
    chunk = max(1, (steps - start) // samples)
    sim.run(steps=start)
    while sim.step < steps:
        sim.run(steps=min(chunk, steps - sim.step))
        a, b, vm, liquid_end, d, rho = slab_sample(sim)
        rl.append(a)
        rv.append(b)
        rvm.append(vm)
    point = {
        "T": T,
        "dim": dim,
        "mode": case.numerics.long_range.mode,
        "rho_l": float(np.mean(rl)),
        "rho_v": float(np.mean(rv)),
        "rho_l_std": float(np.std(rl)),
        "rho_v_std": float(np.std(rv)),
        # the far vapour's mass per volume, and how much liquid the run made or lost: where the
        # liquid's mass does not change the vapour has not exchanged with it, and its density is
        # still the one it started with (docs/validation.md)
        "rho_v_mass": float(np.mean(rvm)),
        "rho_v_mass_std": float(np.std(rvm)),
        "vapour_start_factor": vapour_factor,
        "liquid_mass_change": liquid_end / liquid_start - 1.0,
        "rho_l_ref": ref["rho_l_binodal"],
        "rho_v_ref": ref["rho_v_binodal"],
        "n_particles": ref["n_particles"],
        "steps": steps,
        "time": sim.t,
    }
    point["err_l"] = point["rho_l"] / point["rho_l_ref"] - 1.0
    point["err_v"] = point["rho_v"] / point["rho_v_ref"] - 1.0
    point["err_v_mass"] = point["rho_v_mass"] / point["rho_v_ref"] - 1.0
    return point, (d, rho)


@register("coexistence")
def coexistence(quick: bool, out: Path) -> dict:
    """Isothermal slabs: bulk densities against the Maxwell binodal, judged for the default
    long-range mode: the liquid's mean SPH density in the film's middle half, the vapour's mass per
    volume in the gap's middle third (the SPH mean of a disordered sparse vapour reads its own
    kernel term too, 1.24 times an uncorrelated gas's density in 2D: slab_vapour_mass_density;
    reported beside it).  Full: 2D at T = 0.6, 0.7, 0.8, a coarse 3D slab, the other long-range
    modes and starts at half the binodal for comparison.  Quick (CI): the 2D film at T = 0.8 alone,
    2,000 steps, the one temperature at which a CI-sized film exchanges mass with its vapour in every
    range within 3,000 steps (the default's liquid changed by 2.7 % within 2,000; at 0.6 the fixed
    range's vapour keeps whatever density it started with, so a reading there measures the start,
    not coexistence: docs/validation.md)."""
    tol_l, tol_v = 0.02, 0.10
    temps = [0.6, 0.7, 0.8]
    default = Case().numerics.long_range.mode
    # The coexistence state does not depend on dx (every length scales with it, and a flat
    # interface has no curvature), so dx = 0.5 is as good as finer; steps set the time.
    # quick: 2,000 steps read what 3,000 did (the default range: vapour +5.1 % by mass both,
    # liquid +0.74 % against +0.78 %; docs/validation.md) at two thirds of CI's minutes
    runs = [(0.8, 2, 0.5, 2000, default, 16, 1.0)]
    if not quick:
        runs = [
            (T, 2, 0.5, 6000, mode, 16, 1.0) for mode in ("hybrid", "adaptive", "fixed", "variational") for T in temps
        ]
        runs += [(0.8, 3, 0.5, 800, default, 8, 1.0)]
        # the same films with the vapour started at half the binodal density: whether the run
        # brings it to coexistence at all (reported, not judged; docs/validation.md)
        runs += [(T, 2, 0.5, 6000, default, 16, 0.5) for T in temps]
    points, profiles = [], {}
    for T, dim, dx, steps, mode, rows, vf in runs:
        p, prof = run_slab(T, dim, dx, steps, mode=mode, rows=rows, vapour_factor=vf)
        points.append(p)
        if vf == 1.0:
            profiles[(T, dim, mode)] = prof
    judged = [p for p in points if p["mode"] == default and p["vapour_start_factor"] == 1.0]
    passed = all(abs(p["err_l"]) <= tol_l and abs(p["err_v_mass"]) <= tol_v for p in judged)
    table = {}
    for p in points:
        tag = f"{p['dim']}D T={p['T']:g} {p['mode']}"
        if p["vapour_start_factor"] != 1.0:
            tag += f", vapour started at {p['vapour_start_factor']:g} x binodal"
        judged_here = p in judged
        table[f"rho_l {tag}"] = {
            "value": p["rho_l"],
            "reference": p["rho_l_ref"],
            "tolerance": "2 %" if judged_here else "reported",
        }
        table[f"rho_v as mass per volume {tag}"] = {
            "value": p["rho_v_mass"],
            "reference": p["rho_v_ref"],
            "tolerance": ("10 %" if judged_here else "reported")
            + f" (liquid mass change {p['liquid_mass_change']:+.3f})",
        }
        table[f"rho_v as mean SPH density {tag}"] = {
            "value": p["rho_v"],
            "reference": p["rho_v_ref"],
            "tolerance": "reported",
        }
    _coexistence_figure(out / "coexistence.png", points, profiles)
    return {
        "passed": passed,
        "metrics": {
            "max_abs_err_l": max(abs(p["err_l"]) for p in judged),
            "max_abs_err_v": max(abs(p["err_v_mass"]) for p in judged),
            "max_abs_err_v_sph_mean": max(abs(p["err_v"]) for p in judged),
        },
        "reference": "Maxwell construction of the vdW binodal (coffeering.thermo)",
        "tolerance": {"rho_l": tol_l, "rho_v_mass": tol_v},
        "points": points,
        "table": table,
        "figure": "coexistence.png",
    }


def _coexistence_figure(path, points, profiles):
    from ..thermo import STUDY_FLUID

    plt = _figure()
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.2))
    Ts = np.linspace(0.3 * STUDY_FLUID.T_c, 0.995 * STUDY_FLUID.T_c, 120)
    bs = [STUDY_FLUID.binodal(T) for T in Ts]
    axs[0].plot([b.rho_l for b in bs], Ts, "k-", lw=1, label="Maxwell binodal")
    axs[0].plot([b.rho_v for b in bs], Ts, "k-", lw=1)
    for p in points:
        if p["vapour_start_factor"] != 1.0:
            continue  # the relaxation runs are in the table
        mk = {"adaptive": "o", "fixed": "s", "hybrid": "D", "variational": "^"}[p["mode"]]
        col = "C0" if p["dim"] == 2 else "C3"
        axs[0].plot(
            [p["rho_l"], p["rho_v_mass"]],
            [p["T"], p["T"]],
            mk,
            color=col,
            mfc=col if p["mode"] == "hybrid" else "none",
            label=f"{p['dim']}D {p['mode']}",
        )
    h, lab = axs[0].get_legend_handles_labels()
    uniq = dict(zip(lab, h, strict=True))
    axs[0].legend(uniq.values(), uniq.keys(), fontsize=8)
    axs[0].set_xscale("log")
    axs[0].set_xlabel("density")
    axs[0].set_ylabel("temperature")
    axs[0].set_title("coexistence: slabs vs binodal")
    for (T, dim, mode), (d, rho) in profiles.items():
        if dim == 2 and mode == Case().numerics.long_range.mode:
            axs[1].plot(d, rho, ".", ms=2, label=f"T={T:g}")
    axs[1].set_yscale("log")
    axs[1].set_xlabel("distance from film centre")
    axs[1].set_ylabel("SPH density")
    axs[1].legend(fontsize=8)
    axs[1].set_title("density profiles (2D, end of run)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ------------------------------------------------------------------------------------------
def conservation_case(steps: int, dx: float = 0.25) -> Case:
    return Case.model_validate(
        {
            "name": "conservation",
            "dim": 2,
            "case": {"kind": "drop", "dx": dx, "diameter": 8.0, "box_factor": 7.5},
            "initial": {"temperature": 0.6, "rho_liquid": "binodal", "vapour_density": "binodal"},
            "body": {"gravity": 0.0},
            "run": {"steps": steps},
        }
    )


#: the free-drop runs of conservation and drop_stability, made once per process and step count:
#: the quick versions of both run the same case for the same 2,000 steps, so `validate conservation
#: drop_stability --quick` runs it once
_DROP_RUNS: dict = {}


def free_drop_run(steps: int) -> dict:
    """conservation_case(steps) run once, recording every 10 steps the total energy's and
    momentum's change (conservation) and every steps / 40 the drop's shape (drop_stability)."""
    if steps in _DROP_RUNS:
        return _DROP_RUNS[steps]
    case = conservation_case(steps)
    sim = Simulation(case)
    st = sim.state
    e0 = st.totals()
    s0 = drop_shape(sim)
    run = {
        "sim": sim,
        "e0": e0,
        "m0": float(np.sum(st.m[: st.n])),
        "thermal0": float(np.sum(st.m[: st.n] * case.cv() * st.T[: st.n])),
        "s0": s0,
        "rec": {"step": [], "dE": [], "dP": [], "P_scale": []},
        "pscale": 0.0,
        "hist": {k: [0 if k == "step" else s0[k]] for k in SHAPE_KEYS},
    }
    every = max(1, steps // 40)

    def cb(s, info):
        if s.step % 10 == 0:
            t = s.state.totals()
            ps = s.state.momentum_scale()
            run["pscale"] = max(run["pscale"], ps)
            rec = run["rec"]
            rec["step"].append(s.step)
            rec["dE"].append((t["total_energy"] - e0["total_energy"]) / abs(e0["total_energy"]))
            rec["dP"].append(float(np.max(np.abs(t["momentum"] - e0["momentum"]))))
            rec["P_scale"].append(ps)
        if s.step % every == 0 or s.step == steps:
            shape = drop_shape(s)
            for k in SHAPE_KEYS:
                run["hist"][k].append(s.step if k == "step" else shape[k])

    sim.run(steps=steps, callback=cb)
    _DROP_RUNS[steps] = run
    return run


#: the drop-shape series drop_stability keeps
SHAPE_KEYS = ("step", "aspect", "radius_gyration", "liquid_mass", "min_separation_over_dx")


@register("conservation")
def conservation(quick: bool, out: Path) -> dict:
    """An isolated periodic box with a drop, not isothermal: momentum, energy and mass (quick:
    drop_stability's run, free_drop_run)."""
    steps = 2000 if quick else 10000
    run = free_drop_run(steps)
    sim, rec, pscale, e0, m0 = run["sim"], run["rec"], run["pscale"], run["e0"], run["m0"]
    st = sim.state
    e1 = st.totals()
    m1 = float(np.sum(st.m[: st.n]))
    dP = float(np.max(np.abs(e1["momentum"] - e0["momentum"])))
    mom_rel = float(max(rec["dP"]) / pscale) if pscale > 0 else 0.0
    dE = abs(e1["total_energy"] - e0["total_energy"]) / abs(e0["total_energy"])
    dE_max = float(np.max(np.abs(rec["dE"])))
    dE_thermal = abs(e1["total_energy"] - e0["total_energy"]) / run["thermal0"]
    passed = mom_rel <= 1e-10 and dE_max <= 5e-3 and m1 == m0 and steps >= 2000
    plt = _figure()
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.8))
    axs[0].plot(rec["step"], rec["dE"])
    axs[0].set_xlabel("step")
    axs[0].set_ylabel("(E - E0)/|E0|")
    axs[0].set_title("total energy")
    axs[1].semilogy(rec["step"], np.array(rec["dP"]) / max(pscale, 1e-300) + 1e-300)
    axs[1].set_xlabel("step")
    axs[1].set_ylabel("|P - P0| / sum m|v|")
    axs[1].set_title("total momentum")
    fig.tight_layout()
    fig.savefig(out / "conservation.png", dpi=110)
    plt.close(fig)
    return {
        "passed": bool(passed),
        "metrics": {
            "steps": sim.step,
            "momentum_change_relative": mom_rel,
            "momentum_change_abs": dP,
            "energy_drift_relative_max": dE_max,
            "energy_drift_relative_end": dE,
            "energy_drift_over_thermal_energy": dE_thermal,
            "mass_change": m1 - m0,
            "n_particles": st.n,
            "time": sim.t,
        },
        "reference": "exact conservation (momentum to round-off, energy up to time-integration error, mass exact)",
        "tolerance": {"momentum_relative": 1e-10, "energy_relative": 5e-3, "mass": 0.0},
        "table": {
            "momentum change / sum m|v|": {"value": mom_rel, "reference": 0.0, "tolerance": "1e-10"},
            "max |E - E0| / |E0|": {"value": dE_max, "reference": 0.0, "tolerance": "0.5 %"},
            "mass change": {"value": m1 - m0, "reference": 0.0, "tolerance": "exact"},
        },
        "figure": "conservation.png",
    }


# ------------------------------------------------------------------------------------------
def drop_shape(sim: Simulation) -> dict:
    """Liquid mass, centroid (periodic-safe), radius of gyration, the ratio of the principal
    radii (1 for a round drop), and the smallest particle separation over dx (clumping)."""
    st = sim.state
    n = st.n
    dim = sim.case.dim
    L = np.asarray(sim.info["box"])
    mid = 0.5 * (sim.info["rho_l_binodal"] + sim.info["rho_v_binodal"])
    liq = st.rho[:n] > mid
    x = st.pos[:dim, :n][:, liq]
    c = np.empty(dim)
    for d in range(dim):
        c[d] = periodic_mean(x[d], L[d])
    dx = x - c[:, None]
    dx -= L[:, None] * np.round(dx / L[:, None])
    cov = dx @ dx.T / x.shape[1]
    ev = np.sort(np.linalg.eigvalsh(cov))
    # closest pair among liquid particles (cell-free brute force on a sample is enough here)
    pts = dx.T
    sample = pts[:: max(1, len(pts) // 400)]
    dmin = np.inf
    for p in sample:
        r = np.sqrt(((pts - p) ** 2).sum(1))
        r = r[r > 0]
        if r.size:
            dmin = min(dmin, float(r.min()))
    return {
        "liquid_mass": float(st.m[:n][liq].sum()),
        "radius_gyration": float(math.sqrt(ev.sum())),
        "aspect": float(math.sqrt(ev[-1] / ev[0])),
        "min_separation_over_dx": dmin / sim.info["dx"],
        "max_speed": float(np.sqrt((st.vel[:, :n] ** 2).sum(0)).max()),
    }


@register("drop_stability")
def drop_stability(quick: bool, out: Path) -> dict:
    """A free 2D drop in its vapour (not isothermal): it stays round, keeps its liquid, does
    not clump and does not blow up (full: 20,000 steps; quick: conservation's run, free_drop_run)."""
    steps = 2000 if quick else 20000
    run = free_drop_run(steps)
    sim, hist, s0 = run["sim"], run["hist"], run["s0"]
    e0 = run["e0"]["total_energy"]
    s1 = drop_shape(sim)
    dE = abs(sim.state.totals()["total_energy"] - e0) / abs(e0)
    late = slice(len(hist["aspect"]) // 2, None)
    aspect_late = float(np.max(hist["aspect"][late]))
    mass_ratio = s1["liquid_mass"] / s0["liquid_mass"]
    sep = float(np.min(hist["min_separation_over_dx"]))
    passed = aspect_late < 1.1 and 0.9 < mass_ratio < 1.1 and sep > 0.5 and dE < 5e-3 and sim.step >= steps
    plt = _figure()
    fig, axs = plt.subplots(1, 3, figsize=(13, 3.8))
    axs[0].plot(hist["step"], hist["aspect"])
    axs[0].set_title("principal-radius ratio (1 = round)")
    axs[1].plot(hist["step"], np.array(hist["liquid_mass"]) / s0["liquid_mass"])
    axs[1].set_title("liquid mass / initial")
    st = sim.state
    axs[2].scatter(st.pos[0, : st.n], st.pos[1, : st.n], c=np.log10(st.rho[: st.n]), s=1, cmap="viridis")
    axs[2].set_aspect("equal")
    axs[2].set_title(f"step {sim.step}: log10 density")
    for a in axs[:2]:
        a.set_xlabel("step")
    fig.tight_layout()
    fig.savefig(out / "drop_stability.png", dpi=110)
    plt.close(fig)
    return {
        "passed": bool(passed),
        "metrics": {
            "steps": sim.step,
            "time": sim.t,
            "aspect_late_max": aspect_late,
            "liquid_mass_ratio": mass_ratio,
            "min_separation_over_dx": sep,
            "energy_drift_relative": dE,
            "max_speed_end": s1["max_speed"],
            "radius_gyration_end": s1["radius_gyration"],
        },
        "reference": "a round drop (aspect 1), liquid mass kept, no pairing (separation >> 0), bounded energy",
        "tolerance": {
            "aspect": "< 1.1 over the second half",
            "liquid_mass_ratio": "within 10 %",
            "min_separation_over_dx": "> 0.5",
            "energy_relative": 5e-3,
        },
        "history": hist,
        "table": {
            "aspect (late max)": {"value": aspect_late, "reference": 1.0, "tolerance": "< 1.1"},
            "liquid mass ratio": {"value": mass_ratio, "reference": 1.0, "tolerance": "10 %"},
            "min separation / dx": {"value": sep, "reference": 1.0, "tolerance": "> 0.5"},
        },
        "figure": "drop_stability.png",
    }
