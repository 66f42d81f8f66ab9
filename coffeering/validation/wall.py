"""Heated-wall validations: the contact angle against the wall-attraction factor, the
evaporation of a sessile drop, and the flow inside an evaporating drop (MODEL.md §4, §8)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..config import WETTABILITY_PRESETS, Case
from ..measure import sim_measures
from ..sim import Simulation
from . import register
from .fluid import _figure


def sessile_case(dx: float, diameter: float, superheat: float, wettability, *, isothermal: bool = False,
                 height_factor: float = 7.5, box_factor: float = 7.5, vapour="binodal", relax_steps: int = 500,
                 smoothing_factor: float = 1.8, name: str = "sessile", steps=None, t_end=None) -> Case:
    """A 2D drop on the wall (the validation cases' common case)."""
    return Case.model_validate({
        "name": name,
        "dim": 2,
        "case": {"kind": "droplet_on_wall", "dx": dx, "diameter": diameter, "box_factor": box_factor,
                 "height_factor": height_factor},
        "initial": {"vapour_density": vapour, "relax_steps": relax_steps},
        "thermal": {"isothermal": isothermal},
        "wall": {"superheat": superheat, "wettability": wettability},
        "body": {"gravity": 0.0},
        "numerics": {"smoothing_factor": smoothing_factor},
        "run": {"steps": steps, "t_end": t_end} if (steps or t_end) else {"steps": 1000},
    })


# ------------------------------------------------------------------------------------------
def equilibrium_angle(w: float, dx: float, diameter: float, steps: int, every: int = 100) -> dict:
    """Run an isothermal sessile drop and average its contact angle over the last third."""
    sim = Simulation(sessile_case(dx, diameter, 0.0, w, isothermal=True, height_factor=3.0))
    t, ang, rad = [], [], []
    for _ in range(steps // every):
        sim.run(steps=every)
        me = sim_measures(sim)
        t.append(sim.t)
        ang.append(me["contact_angle"])
        rad.append(me["contact_radius"])
    a = np.array(ang)
    tail = a[len(a) * 2 // 3:]
    return {"factor": w, "angle": float(np.nanmean(tail)), "angle_std": float(np.nanstd(tail)),
            "contact_radius": float(np.mean(rad[len(rad) * 2 // 3:])), "time": t, "angle_series": ang,
            "min_height": float(sim.state.pos[1, : sim.state.n].min())}


@register("contact_angle")
def contact_angle(quick: bool, out: Path) -> dict:
    """Equilibrium contact angle of 2D sessile drops (isothermal, no superheat) against the
    wall-attraction factor w; checks that it falls strictly as w grows and that the presets
    fall either side of 90 degrees."""
    dx, D, steps = (0.5, 8.0, 3000) if quick else (0.25, 8.0, 6000)
    # quick (CI): the presets and 0.75, four drops; full: 0.5 ... 1.5 and the presets
    factors = sorted({0.75, *WETTABILITY_PRESETS.values()} | (set() if quick else {0.5, 1.25}))
    curve = [equilibrium_angle(w, dx, D, steps) for w in factors]
    angles = [c["angle"] for c in curve]
    decreasing = all(b < a for a, b in zip(angles, angles[1:]))
    preset = {k: angles[factors.index(v)] for k, v in WETTABILITY_PRESETS.items()}
    passed = bool(decreasing and preset["hydrophilic"] < 90.0 < preset["hydrophobic"])
    plt = _figure()
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.errorbar(factors, angles, yerr=[c["angle_std"] for c in curve], marker="o", capsize=3)
    for k, v in WETTABILITY_PRESETS.items():
        ax.annotate(k, (v, preset[k]), textcoords="offset points", xytext=(5, 5), fontsize=8)
    ax.axhline(90, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("wall-attraction factor w")
    ax.set_ylabel("equilibrium contact angle (deg)")
    ax.set_title(f"2D sessile drop, D = {D:g}, dx = {dx:g}, isothermal T = 0.6")
    fig.tight_layout()
    fig.savefig(out / "contact_angle.png", dpi=120)
    plt.close(fig)
    return {
        "passed": passed,
        "metrics": {"factors": factors, "angles": angles, "angle_std": [c["angle_std"] for c in curve],
                    "presets": preset, "strictly_decreasing": decreasing,
                    "lowest_particle": min(c["min_height"] for c in curve)},
        "reference": "angle falls strictly with w; hydrophilic < 90 deg < hydrophobic",
        "tolerance": "strict ordering; the std over the last third of each run is reported",
        "table": {
            **{f"angle at w = {w:g} (deg)": {"value": a, "reference": 90.0,
                                              "tolerance": "falls strictly with w"} for w, a in zip(factors, angles)},
            "hydrophilic (deg)": {"value": preset["hydrophilic"], "reference": 90.0, "tolerance": "< 90"},
            "hydrophobic (deg)": {"value": preset["hydrophobic"], "reference": 90.0, "tolerance": "> 90"},
        },
        "figure": "contact_angle.png",
        "curve": curve,
        "setup": {"dx": dx, "diameter": D, "steps": steps, "temperature": 0.6},
    }


# ------------------------------------------------------------------------------------------
def evaporation_series(sim: Simulation, t_end: float, every: int = 50, stop_fraction: float = 0.25,
                       on_record=None) -> dict:
    """Run an evaporating drop, recording the droplet measures and the books every ``every``
    steps, until t_end or until the liquid volume falls below ``stop_fraction`` of its start."""
    v0 = sim.droplet()["volume"]
    p0 = sim.droplet()["vapour_pressure"]
    pa0 = sim.droplet()["ambient_pressure"]
    rec = {k: [] for k in ("time", "volume", "contact_radius", "contact_angle", "mean_temperature",
                           "wall_layer_temperature", "vapour_pressure", "ambient_pressure", "wall_heat", "mass_out",
                           "energy_closure_relative_to_wall_heat", "mass_closure_relative", "n_particles")}
    lowest = np.inf

    def record():
        me = sim.droplet()
        c = sim.closure()
        rec["time"].append(sim.t)
        for k in ("volume", "contact_radius", "contact_angle", "mean_temperature", "wall_layer_temperature",
                  "vapour_pressure", "ambient_pressure"):
            rec[k].append(me[k])
        for k in ("wall_heat", "mass_out", "energy_closure_relative_to_wall_heat", "mass_closure_relative"):
            rec[k].append(c[k] if c[k] is not None else 0.0)
        rec["n_particles"].append(sim.state.n)
        if on_record is not None:
            on_record(sim)
        return me["volume"]

    record()
    while sim.t < t_end:
        sim.run(steps=every)
        lowest = min(lowest, float(sim.state.pos[sim.domain.normal_axis, : sim.state.n].min()))
        if record() < stop_fraction * v0:
            break
    rec["v0"] = v0
    rec["p0"] = p0
    rec["pa0"] = pa0
    rec["lowest_particle"] = lowest
    return rec


def evaporation_rate(rec: dict) -> float:
    """-dV/dt by a least-squares line through V(t) between 90 % and 50 % of V0 (the steady part
    after the drop has warmed); NaN when the drop never reaches half its volume."""
    t = np.array(rec["time"])
    v = np.array(rec["volume"]) / rec["v0"]
    sel = (v <= 0.9) & (v >= 0.5)
    if sel.sum() < 3:
        return float("nan")
    return float(-np.polyfit(t[sel], np.array(rec["volume"])[sel], 1)[0])


@register("sessile_evaporation")
def sessile_evaporation(quick: bool, out: Path) -> dict:
    """Volume against time of a 2D sessile drop at two superheats (study: 100 x 100 particles,
    h = 2.0 dx, open top, periodic sides).  The wall is neutral (w = 1), so the initial
    hemisphere is already the equilibrium shape and the volume change is evaporation alone, not
    spreading."""
    superheats = (0.2, 0.3)
    if quick:
        setup = {"dx": 0.5, "diameter": 8.0, "box_factor": 7.5, "height_factor": 3.0, "smoothing_factor": 1.8,
                 "t_end": 0.9}
    else:
        # the study's resolution: dx = D / 13.3 (100 spacings across 7.5 D) and h = 2.0 dx.  The box
        # is 10 D wide, not 7.5 D: with h = 2.0 dx the vapour at 0.008 rho_l reaches 2 h = 27 and
        # more as it heats, beyond half of a 7.5 D box (30), which the periodic sides cannot take
        setup = {"dx": 0.6, "diameter": 8.0, "box_factor": 10.0, "height_factor": 7.5, "smoothing_factor": 2.0,
                 "t_end": 1.5}
    runs = {}
    for dT in superheats:
        case = sessile_case(setup["dx"], setup["diameter"], dT, "neutral", vapour={"ratio": 0.008},
                            height_factor=setup["height_factor"], smoothing_factor=setup["smoothing_factor"],
                            box_factor=setup["box_factor"], name=f"sessile_dT{dT:g}")
        sim = Simulation(case)
        rec = evaporation_series(sim, setup["t_end"])
        rec["rate"] = evaporation_rate(rec)
        rec["final_fraction"] = rec["volume"][-1] / rec["v0"]
        p = np.array(rec["vapour_pressure"])
        rec["pressure_max_deviation"] = float(np.nanmax(np.abs(p / rec["p0"] - 1.0)))
        pa = np.array(rec["ambient_pressure"])
        rec["ambient_pressure_max_deviation"] = float(np.nanmax(np.abs(pa / rec["pa0"] - 1.0)))
        rec["energy_closure_max"] = float(np.max(np.abs(rec["energy_closure_relative_to_wall_heat"][1:])))
        rec["mass_closure_max"] = float(np.max(np.abs(rec["mass_closure_relative"])))
        rec["n_particles_start"] = int(sim.info["n_particles"])
        runs[f"{dT:g}"] = rec
    lo, hi = (runs[f"{d:g}"] for d in superheats)
    checks = {
        "volume_below_half": all(r["final_fraction"] < 0.5 for r in runs.values()),
        "faster_when_hotter": bool(hi["rate"] > lo["rate"]),
        "no_wall_crossing": all(r["lowest_particle"] > 0 for r in runs.values()),
        "mass_closes_1e-12": all(r["mass_closure_max"] <= 1e-12 for r in runs.values()),
        "energy_closes_1pct_of_wall_heat": all(r["energy_closure_max"] < 0.01 for r in runs.values()),
        "pressure_within_25pct": all(r["pressure_max_deviation"] <= 0.25 for r in runs.values()),
    }
    plt = _figure()
    fig, axs = plt.subplots(1, 2, figsize=(9, 3.6))
    for key, r in runs.items():
        t = np.array(r["time"])
        axs[0].plot(t, np.array(r["volume"]) / r["v0"], label=f"dT = {key} (rate {r['rate']:.3g})")
        line, = axs[1].plot(t, np.array(r["vapour_pressure"]) / r["p0"], label=f"dT = {key}, all vapour")
        axs[1].plot(t, np.array(r["ambient_pressure"]) / r["pa0"], ls="--", color=line.get_color(),
                    label=f"dT = {key}, upper half")
    axs[0].axhline(0.5, color="grey", lw=0.8, ls="--")
    axs[0].set_xlabel("t")
    axs[0].set_ylabel("V / V0")
    axs[0].legend(fontsize=8)
    axs[1].axhspan(0.75, 1.25, color="0.9")
    axs[1].set_xlabel("t")
    axs[1].set_ylabel("box pressure / initial")
    axs[1].legend(fontsize=7)
    fig.suptitle(f"2D sessile drop, D = {setup['diameter']:g}, dx = {setup['dx']:g}, neutral wall (w = 1)")
    fig.tight_layout()
    fig.savefig(out / "sessile_evaporation.png", dpi=120)
    plt.close(fig)
    return {
        "passed": all(checks.values()),
        "checks": checks,
        "metrics": {k: {m: r[m] for m in ("rate", "final_fraction", "pressure_max_deviation",
                                          "ambient_pressure_max_deviation", "energy_closure_max",
                                          "mass_closure_max", "lowest_particle", "n_particles_start")}
                    for k, r in runs.items()},
        "reference": "V falls below V0/2; rate(dT = 0.3) > rate(dT = 0.2); books close; pressure within 25 %",
        "tolerance": "mass 1e-12, energy 1 % of the wall heat, pressure 25 %",
        "table": {
            **{f"V_end / V0, dT = {k}": {"value": r["final_fraction"], "reference": 0.5, "tolerance": "< 0.5"}
               for k, r in runs.items()},
            **{f"rate -dV/dt, dT = {k}": {"value": r["rate"], "reference": lo["rate"],
                                          "tolerance": "hotter faster"} for k, r in runs.items()},
            **{f"max |p/p0 - 1|, dT = {k}": {"value": r["pressure_max_deviation"], "reference": 0.0,
                                             "tolerance": "<= 0.25"} for k, r in runs.items()},
            **{f"max |ambient p/p0 - 1|, dT = {k}": {"value": r["ambient_pressure_max_deviation"], "reference": 0.0,
                                                     "tolerance": "reported"} for k, r in runs.items()},
            **{f"energy closure / wall heat, dT = {k}": {"value": r["energy_closure_max"], "reference": 0.0,
                                                         "tolerance": "< 0.01"} for k, r in runs.items()},
            **{f"mass closure, dT = {k}": {"value": r["mass_closure_max"], "reference": 0.0,
                                           "tolerance": "<= 1e-12"} for k, r in runs.items()},
        },
        "figure": "sessile_evaporation.png",
        "setup": {**setup, "superheats": list(superheats)},
        "series": runs,
    }


# ------------------------------------------------------------------------------------------
class FlowAccumulator:
    """Time average of the fluid velocity and density binned on a grid over the drop."""

    def __init__(self, x0: float, width: float, height: float, cell: float):
        self.cell = cell
        self.x0 = x0
        self.nx = max(1, int(round(width / cell)))
        self.ny = max(1, int(round(height / cell)))
        self.sum_v = np.zeros((2, self.nx, self.ny))
        self.sum_rho = np.zeros((self.nx, self.ny))
        self.count = np.zeros((self.nx, self.ny))
        self.samples = 0

    def add(self, sim: Simulation) -> None:
        st = sim.state
        n = st.n
        L = sim.domain.length[0]
        c = sim.droplet()["centroid"][0]
        x = st.pos[0, :n] - c
        x -= L * np.round(x / L)  # about the drop's centroid, periodic-aware
        y = st.pos[1, :n]
        i = np.floor((x - self.x0) / self.cell).astype(int)
        j = np.floor(y / self.cell).astype(int)
        ok = (i >= 0) & (i < self.nx) & (j >= 0) & (j < self.ny) & (st.kind[:n] == 0)
        for d in range(2):
            np.add.at(self.sum_v[d], (i[ok], j[ok]), st.vel[d, :n][ok])
        np.add.at(self.sum_rho, (i[ok], j[ok]), st.rho[:n][ok])
        np.add.at(self.count, (i[ok], j[ok]), 1.0)
        self.samples += 1

    def fields(self):
        with np.errstate(invalid="ignore", divide="ignore"):
            v = self.sum_v / self.count
            rho = self.sum_rho / self.count
        xc = self.x0 + (np.arange(self.nx) + 0.5) * self.cell
        yc = (np.arange(self.ny) + 0.5) * self.cell
        return xc, yc, v, rho


@register("droplet_flow")
def droplet_flow(quick: bool, out: Path) -> dict:
    """The velocity field inside an evaporating 2D drop, binned on a grid and time-averaged over
    the evaporation (vapour bins hidden), and the vertical velocity along the centre line
    (study: 200 x 200 particles, h = 2.0 dx)."""
    dT = 0.2
    if quick:
        setup = {"dx": 0.5, "diameter": 8.0, "box_factor": 7.5, "height_factor": 3.0, "smoothing_factor": 1.8,
                 "t_start": 0.1, "t_end": 0.4}
    else:  # 200 x 200 liquid spacings in the 7.5 D box, h = 2.0 dx
        setup = {"dx": 0.3, "diameter": 8.0, "box_factor": 7.5, "height_factor": 7.5, "smoothing_factor": 2.0,
                 "t_start": 0.1, "t_end": 0.6}
    case = sessile_case(setup["dx"], setup["diameter"], dT, "neutral", vapour={"ratio": 0.008},
                        height_factor=setup["height_factor"], smoothing_factor=setup["smoothing_factor"],
                        box_factor=setup["box_factor"], name="droplet_flow")
    sim = Simulation(case)
    D = setup["diameter"]
    cell = 2.0 * setup["dx"]
    acc = FlowAccumulator(-1.0 * D, 2.0 * D, 1.0 * D, cell)

    def sample(s):
        if s.t >= setup["t_start"]:
            acc.add(s)

    rec = evaporation_series(sim, setup["t_end"], every=10, stop_fraction=0.3, on_record=sample)
    xc, yc, v, rho = acc.fields()
    thr = sim.droplet()["threshold"]
    liquid = rho > thr
    centre = int(np.argmin(np.abs(xc)))
    line = {"y": yc[liquid[centre]].tolist(), "v_y": v[1, centre][liquid[centre]].tolist(),
            "v_x": v[0, centre][liquid[centre]].tolist()}
    speed = np.where(liquid, np.hypot(v[0], v[1]), np.nan)
    plt = _figure()
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.8), gridspec_kw={"width_ratios": [2.2, 1]})
    X, Y = np.meshgrid(xc, yc, indexing="ij")
    im = axs[0].pcolormesh(X, Y, np.where(liquid, rho, np.nan), cmap="Blues", shading="nearest")
    axs[0].quiver(X[liquid], Y[liquid], v[0][liquid], v[1][liquid], color="k", angles="xy")
    fig.colorbar(im, ax=axs[0], label="density (liquid bins)")
    axs[0].set_aspect("equal")
    axs[0].set_xlabel("x - centroid")
    axs[0].set_ylabel("height above the wall")
    axs[0].set_title(f"time-averaged velocity, t in [{setup['t_start']:g}, {sim.t:.2f}], dT = {dT:g}")
    axs[1].plot(line["v_y"], line["y"], "o-")
    axs[1].axvline(0, color="grey", lw=0.8)
    axs[1].set_xlabel("v_y on the centre line")
    axs[1].set_ylabel("height")
    fig.tight_layout()
    fig.savefig(out / "droplet_flow.png", dpi=120)
    plt.close(fig)
    return {
        "passed": bool(acc.samples > 0 and len(line["y"]) >= 3),
        "metrics": {"samples": acc.samples, "liquid_bins": int(liquid.sum()),
                    "max_liquid_speed": float(np.nanmax(speed)) if liquid.any() else float("nan"),
                    "centre_line": line, "final_volume_fraction": rec["volume"][-1] / rec["v0"]},
        "reference": "figure and centre-line profile written (the flow is described in the README)",
        "tolerance": "none: a qualitative case",
        "table": {
            "time-averaged samples": {"value": acc.samples, "reference": 1, "tolerance": ">= 1"},
            "centre-line points": {"value": len(line["y"]), "reference": 3, "tolerance": ">= 3"},
            "max liquid speed": {"value": float(np.nanmax(speed)) if liquid.any() else float("nan"),
                                 "reference": 0.0, "tolerance": "reported"},
        },
        "figure": "droplet_flow.png",
        "setup": {**setup, "superheat": dT, "cell": cell},
        "grid": {"x": xc.tolist(), "y": yc.tolist(), "vx": np.where(liquid, v[0], np.nan).tolist(),
                 "vy": np.where(liquid, v[1], np.nan).tolist()},
    }
