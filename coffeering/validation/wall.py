"""Heated-wall validations: the contact angle against the wall-attraction factor, the
evaporation of a sessile drop, and the flow inside an evaporating drop (docs/model.md §4, §8)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..config import WETTABILITY_PRESETS, Case, LongRange
from ..measure import sim_measures
from ..sim import Simulation
from . import quick_range, register
from .fluid import _figure


def sessile_case(
    dx: float,
    diameter: float,
    superheat: float,
    wettability,
    *,
    isothermal: bool = False,
    height_factor: float = 7.5,
    box_factor: float | None = None,
    vapour="binodal",
    relax_steps: int = 500,
    smoothing_factor: float = 1.8,
    name: str = "sessile",
    steps=None,
    t_end=None,
    long_range: dict | None = None,
) -> Case:
    """A 2D drop on the wall (the validation cases' common case); ``long_range``: the
    numerics.long_range fields (default: the schema's); ``box_factor`` None: wall_box_factor's."""
    if box_factor is None:
        lr = LongRange.model_validate(long_range or {})
        box_factor = wall_box_factor(dx, diameter, vapour, smoothing_factor, lr.mode, lr.factor)
    return Case.model_validate(
        {
            "name": name,
            "dim": 2,
            "case": {
                "kind": "droplet_on_wall",
                "dx": dx,
                "diameter": diameter,
                "box_factor": box_factor,
                "height_factor": height_factor,
            },
            "initial": {"vapour_density": vapour, "relax_steps": relax_steps},
            "thermal": {"isothermal": isothermal},
            "wall": {"superheat": superheat, "wettability": wettability},
            "body": {"gravity": 0.0},
            "numerics": {"smoothing_factor": smoothing_factor, **({"long_range": long_range} if long_range else {})},
            "run": {"steps": steps, "t_end": t_end} if (steps or t_end) else {"steps": 1000},
        }
    )


#: how far a wall case's vapour h may grow above the uniform vapour's eps s_v as it heats, thins and
#: fluctuates.  Measured on the variational range (2026-12-25, boxes wide enough not to bind): the
#: quick sessile drops at superheat 0.2 / 0.3 and the quick pinned drops at 0.2 reach 1.09-1.10 of it
#: over their runs; but in a 114-wide box one open-top buffer particle read 1.42 at t = 0.23 (it
#: takes the density of the fluid at the plane below it, there 0.0055 against 0.0093 around).  1.45
#: covers that, and keeps the fixed range's boxes at dx = 0.5 the study's 7.5 D (which hold 1.49).
VAPOUR_H_MARGIN = 1.45


def vapour_reach(dx, vapour, smoothing_factor, mode, factor, dim=2, T=0.6) -> float:
    """The interaction reach of a wall case's vapour particle: h_v = VAPOUR_H_MARGIN eps s_v with
    s_v = dx (rho_l / rho_v)^(1/d); the reach is 2 h_v in the fixed range and 2 factor h_v (twice
    that at factor 2) in the adaptive and variational ones (backends.base.long_bound).  ``vapour``:
    "binodal" (at T) or {"ratio": rho_v / rho_l}."""
    if isinstance(vapour, dict):
        ratio = float(vapour["ratio"])
    else:
        b = Case().vdw().binodal(T)
        ratio = b.rho_v / b.rho_l
    h_v = VAPOUR_H_MARGIN * smoothing_factor * dx * ratio ** (-1.0 / dim)
    return (2.0 * factor if mode in ("adaptive", "variational") else 2.0) * h_v


def wall_box_factor(dx, diameter, vapour, smoothing_factor, mode, factor, T=0.6, least=7.5) -> float:
    """The box side along the wall, as a multiple of the drop's diameter, of a 2D drop case: at least
    ``least`` (7.5 D, the study's), and wide enough for the vapour's interaction reach (vapour_reach):
    the periodic sides need reach < half the box (Backend.check_reach)."""
    return max(least, periodic_side(vapour_reach(dx, vapour, smoothing_factor, mode, factor, T=T)) / diameter)


def periodic_side(reach: float) -> float:
    """The shortest periodic side that holds an interaction reach: twice it, with 1 % to spare."""
    return 2.0 * reach * 1.01


def _box(setup: dict, vapour, long_range: dict | None = None) -> float:
    """A validation setup's box factor: its own, or wider where its range's vapour needs it
    (``long_range``: the numerics.long_range fields, default the schema's)."""
    lr = LongRange.model_validate(long_range or {})
    return wall_box_factor(
        setup["dx"], setup["diameter"], vapour, setup["smoothing_factor"], lr.mode, lr.factor, least=setup["box_factor"]
    )


# ------------------------------------------------------------------------------------------
def equilibrium_angle(
    w: float, dx: float, diameter: float, steps: int, every: int = 100, long_range: dict | None = None
) -> dict:
    """Run an isothermal sessile drop and average its contact angle over the last third."""
    sim = Simulation(sessile_case(dx, diameter, 0.0, w, isothermal=True, height_factor=3.0, long_range=long_range))
    t, ang, rad = [], [], []
    for _ in range(steps // every):
        sim.run(steps=every)
        me = sim_measures(sim)
        t.append(sim.t)
        ang.append(me["contact_angle"])
        rad.append(me["contact_radius"])
    a = np.array(ang)
    tail = a[len(a) * 2 // 3 :]
    return {
        "factor": w,
        "angle": float(np.nanmean(tail)),
        "angle_std": float(np.nanstd(tail)),
        "contact_radius": float(np.mean(rad[len(rad) * 2 // 3 :])),
        "time": t,
        "angle_series": ang,
        "min_height": float(sim.state.pos[1, : sim.state.n].min()),
    }


@register("contact_angle")
def contact_angle(quick: bool, out: Path) -> dict:
    """Equilibrium contact angle of 2D sessile drops (isothermal, no superheat) against the
    wall-attraction factor w; checks that it falls strictly as w grows and that the presets
    fall either side of 90 degrees."""
    dx, D, steps = (0.5, 8.0, 3000) if quick else (0.25, 8.0, 6000)
    # quick (CI): the presets and 0.75, four drops; full: 0.5 ... 1.5 and the presets
    factors = sorted({0.75, *WETTABILITY_PRESETS.values()} | (set() if quick else {0.5, 1.25}))
    lr = quick_range(quick)
    curve = [equilibrium_angle(w, dx, D, steps, long_range=lr) for w in factors]
    angles = [c["angle"] for c in curve]
    decreasing = all(b < a for a, b in zip(angles, angles[1:], strict=False))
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
        "metrics": {
            "factors": factors,
            "angles": angles,
            "angle_std": [c["angle_std"] for c in curve],
            "presets": preset,
            "strictly_decreasing": decreasing,
            "lowest_particle": min(c["min_height"] for c in curve),
        },
        "reference": "angle falls strictly with w; hydrophilic < 90 deg < hydrophobic",
        "tolerance": "strict ordering; the std over the last third of each run is reported",
        "table": {
            **{
                f"angle at w = {w:g} (deg)": {"value": a, "reference": 90.0, "tolerance": "falls strictly with w"}
                for w, a in zip(factors, angles, strict=True)
            },
            "hydrophilic (deg)": {"value": preset["hydrophilic"], "reference": 90.0, "tolerance": "< 90"},
            "hydrophobic (deg)": {"value": preset["hydrophobic"], "reference": 90.0, "tolerance": "> 90"},
        },
        "figure": "contact_angle.png",
        "curve": curve,
        "setup": {"dx": dx, "diameter": D, "steps": steps, "temperature": 0.6},
    }


# ------------------------------------------------------------------------------------------
def evaporation_series(
    sim: Simulation, t_end: float, every: int = 50, stop_fraction: float = 0.25, on_record=None
) -> dict:
    """Run an evaporating drop, recording the droplet measures and the books every ``every``
    steps, until t_end or until the liquid volume falls below ``stop_fraction`` of its start."""
    v0 = sim.droplet()["volume"]
    p0 = sim.droplet()["vapour_pressure"]
    pa0 = sim.droplet()["ambient_pressure"]
    rec = {
        k: []
        for k in (
            "time",
            "volume",
            "contact_radius",
            "contact_angle",
            "mean_temperature",
            "wall_layer_temperature",
            "vapour_pressure",
            "ambient_pressure",
            "wall_heat",
            "mass_out",
            "energy_closure_relative_to_wall_heat",
            "mass_closure_relative",
            "n_particles",
        )
    }
    lowest = np.inf

    def record():
        me = sim.droplet()
        c = sim.closure()
        rec["time"].append(sim.t)
        for k in (
            "volume",
            "contact_radius",
            "contact_angle",
            "mean_temperature",
            "wall_layer_temperature",
            "vapour_pressure",
            "ambient_pressure",
        ):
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
        setup = {
            "dx": 0.5,
            "diameter": 8.0,
            "box_factor": 7.5,
            "height_factor": 3.0,
            "smoothing_factor": 1.8,
            "t_end": 0.9,
        }
    else:
        # the study's resolution: dx = D / 13.3 (100 spacings across 7.5 D) and h = 2.0 dx.  The box
        # is 10 D wide, not 7.5 D: with h = 2.0 dx the vapour at 0.008 rho_l reaches 2 h = 27 and
        # more as it heats, beyond half of a 7.5 D box (30), which the periodic sides cannot take
        setup = {
            "dx": 0.6,
            "diameter": 8.0,
            "box_factor": 10.0,
            "height_factor": 7.5,
            "smoothing_factor": 2.0,
            "t_end": 1.5,
        }
    runs = {}
    lr = quick_range(quick)
    for dT in superheats:
        case = sessile_case(
            setup["dx"],
            setup["diameter"],
            dT,
            "neutral",
            vapour={"ratio": 0.008},
            height_factor=setup["height_factor"],
            smoothing_factor=setup["smoothing_factor"],
            box_factor=_box(setup, {"ratio": 0.008}, lr),
            name=f"sessile_dT{dT:g}",
            long_range=lr,
        )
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
        (line,) = axs[1].plot(t, np.array(r["vapour_pressure"]) / r["p0"], label=f"dT = {key}, all vapour")
        axs[1].plot(
            t,
            np.array(r["ambient_pressure"]) / r["pa0"],
            ls="--",
            color=line.get_color(),
            label=f"dT = {key}, upper half",
        )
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
        "metrics": {
            k: {
                m: r[m]
                for m in (
                    "rate",
                    "final_fraction",
                    "pressure_max_deviation",
                    "ambient_pressure_max_deviation",
                    "energy_closure_max",
                    "mass_closure_max",
                    "lowest_particle",
                    "n_particles_start",
                )
            }
            for k, r in runs.items()
        },
        "reference": "V falls below V0/2; rate(dT = 0.3) > rate(dT = 0.2); books close; pressure within 25 %",
        "tolerance": "mass 1e-12, energy 1 % of the wall heat, pressure 25 %",
        "table": {
            **{
                f"V_end / V0, dT = {k}": {"value": r["final_fraction"], "reference": 0.5, "tolerance": "< 0.5"}
                for k, r in runs.items()
            },
            **{
                f"rate -dV/dt, dT = {k}": {"value": r["rate"], "reference": lo["rate"], "tolerance": "hotter faster"}
                for k, r in runs.items()
            },
            **{
                f"max |p/p0 - 1|, dT = {k}": {
                    "value": r["pressure_max_deviation"],
                    "reference": 0.0,
                    "tolerance": "<= 0.25",
                }
                for k, r in runs.items()
            },
            **{
                f"max |ambient p/p0 - 1|, dT = {k}": {
                    "value": r["ambient_pressure_max_deviation"],
                    "reference": 0.0,
                    "tolerance": "reported",
                }
                for k, r in runs.items()
            },
            **{
                f"energy closure / wall heat, dT = {k}": {
                    "value": r["energy_closure_max"],
                    "reference": 0.0,
                    "tolerance": "< 0.01",
                }
                for k, r in runs.items()
            },
            **{
                f"mass closure, dT = {k}": {"value": r["mass_closure_max"], "reference": 0.0, "tolerance": "<= 1e-12"}
                for k, r in runs.items()
            },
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
        setup = {
            "dx": 0.5,
            "diameter": 8.0,
            "box_factor": 7.5,
            "height_factor": 3.0,
            "smoothing_factor": 1.8,
            "t_start": 0.1,
            "t_end": 0.4,
        }
    else:  # 200 x 200 liquid spacings in the 7.5 D box, h = 2.0 dx
        setup = {
            "dx": 0.3,
            "diameter": 8.0,
            "box_factor": 7.5,
            "height_factor": 7.5,
            "smoothing_factor": 2.0,
            "t_start": 0.1,
            "t_end": 0.6,
        }
    lr = quick_range(quick)
    case = sessile_case(
        setup["dx"],
        setup["diameter"],
        dT,
        "neutral",
        vapour={"ratio": 0.008},
        height_factor=setup["height_factor"],
        smoothing_factor=setup["smoothing_factor"],
        box_factor=_box(setup, {"ratio": 0.008}, lr),
        name="droplet_flow",
        long_range=lr,
    )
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
    line = {
        "y": yc[liquid[centre]].tolist(),
        "v_y": v[1, centre][liquid[centre]].tolist(),
        "v_x": v[0, centre][liquid[centre]].tolist(),
    }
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
        "metrics": {
            "samples": acc.samples,
            "liquid_bins": int(liquid.sum()),
            "max_liquid_speed": float(np.nanmax(speed)) if liquid.any() else float("nan"),
            "centre_line": line,
            "final_volume_fraction": rec["volume"][-1] / rec["v0"],
        },
        "reference": "figure and centre-line profile written (the flow is described in docs/validation.md)",
        "tolerance": "none: a qualitative case",
        "table": {
            "time-averaged samples": {"value": acc.samples, "reference": 1, "tolerance": ">= 1"},
            "centre-line points": {"value": len(line["y"]), "reference": 3, "tolerance": ">= 3"},
            "max liquid speed": {
                "value": float(np.nanmax(speed)) if liquid.any() else float("nan"),
                "reference": 0.0,
                "tolerance": "reported",
            },
        },
        "figure": "droplet_flow.png",
        "setup": {**setup, "superheat": dT, "cell": cell},
        "grid": {
            "x": xc.tolist(),
            "y": yc.tolist(),
            "vx": np.where(liquid, v[0], np.nan).tolist(),
            "vy": np.where(liquid, v[1], np.nan).tolist(),
        },
    }


# ------------------------------------------------------------------------------------------
def pinned_case(
    dx: float,
    diameter: float,
    superheat: float,
    contact_line: dict,
    t_end: float,
    name: str = "pinned",
    points: int = 0,
    long_range: dict | None = None,
) -> Case:
    """A 2D drop cap of 75 degrees on a hydrophilic heated wall with an open top (``long_range``:
    the numerics.long_range fields, default the schema's), the given wall.contact_line and
    ``points`` point particles of D_p = 0.25; snapshots every 0.02 (the evaporation events are read
    from them), the droplet measures every 10 steps, run to t_end or the end of evaporation (5 % of
    the liquid left)."""
    case = sessile_case(
        dx,
        diameter,
        superheat,
        "hydrophilic",
        vapour={"ratio": 0.008},
        height_factor=3.0,
        name=name,
        t_end=t_end,
        long_range=long_range,
    )
    data = case.model_dump()
    data["case"]["initial_contact_angle"] = 75.0
    data["wall"]["contact_line"] = contact_line
    data["particles"]["points"] = {"count": points, "diameter": 0.25, "seed": 0}
    data["run"]["stop_liquid_fraction"] = 0.05
    data["output"] = {
        **data["output"],
        "every_time": 0.02,
        "totals_every": 10,
        "checkpoint_every_time": 1e6,
        "xdmf": False,
    }
    return Case.model_validate(data)


_PINNED_RUNS: dict = {}


def pinned_setup(quick: bool) -> dict:
    """The drops of pinned_evaporation, evaporation_flux and deposition_pattern: 2D, dx = 0.25
    (at 0.5 the pinned line's own liquid evaporated faster than the flow fed it: the radius fell
    by 1.2 dx while pinned, the angle stayed near 70 degrees), superheat 0.2, a hydrophilic wall
    (hot, its free drop recedes at about 40 degrees), a cap of 75 degrees and the advancing angle
    100 degrees (it pins at once).  On a neutral wall (hot: 105-115 degrees) a held line still
    receded as fast as a free one: its liquid evaporated unfed, at a constant angle.  Quick (CI): D = 6 to t = 0.9,
    receding 55 degrees (one run fewer than the full: CI time); full: D = 8 to the end of evaporation (it dries
    by t = 2), receding 45 and 55 degrees."""
    if quick:
        return {"dx": 0.25, "D": 6.0, "dT": 0.2, "recedings": (55.0,), "t_end": 0.9, "long_range": quick_range(quick)}
    return {"dx": 0.25, "D": 8.0, "dT": 0.2, "recedings": (45.0, 55.0), "t_end": 4.0, "long_range": None}


def pinned_run(
    out: Path,
    dx: float,
    D: float,
    dT: float,
    receding: float | None,
    t_end: float,
    points: int = 60,
    long_range: dict | None = None,
) -> Path:
    """The run file of the pinned_evaporation drop (receding None: a free line), made once per
    process and output folder: pinned_evaporation, evaporation_flux and deposition_pattern read
    the same runs."""
    from ..runner import run_case

    name = "free" if receding is None else f"hysteresis_{receding:g}"
    path = Path(out) / "runs" / f"{name}_dx{dx:g}_D{D:g}_dT{dT:g}.h5"
    key = (str(path), t_end, points, str(long_range))
    if key not in _PINNED_RUNS:
        cl = (
            {"model": "free"}
            if receding is None
            else {"model": "hysteresis", "receding_angle": receding, "advancing_angle": 100.0}
        )
        path.parent.mkdir(parents=True, exist_ok=True)
        for old in (path, path.with_name(path.stem + ".ckpt.h5")):
            old.unlink(missing_ok=True)  # the validation's own output folder
        run_case(
            pinned_case(dx, D, dT, cl, t_end, name=name, points=points, long_range=long_range), path, progress=False
        )
        _PINNED_RUNS[key] = path
    return _PINNED_RUNS[key]


def pinned_series(path: Path) -> dict:
    """A run file's droplet series (time, volume, contact radius and angle, pinned) and its
    evaporation events: each fluid particle that was liquid in one snapshot and vapour in the
    next (the droplet measures' threshold), at its distance from the drop's axis along the wall
    and its height in the earlier one, with the contact radius of the later."""
    import json

    import h5py

    from ..io.hdf5 import complete_snapshots, read_droplet

    d = read_droplet(path)
    keys = ("time", "volume", "contact_radius", "contact_angle", "cap_angle", "pinned")
    rec = {k: np.asarray(d[k], float).tolist() for k in keys}
    rec["v0"] = rec["volume"][0]
    ev = {"time": [], "r": [], "height": [], "mass": [], "contact_radius": []}
    with h5py.File(path, "r") as f:
        info = json.loads(f.attrs["info"])
        dim = int(f.attrs["dim"])
        mid = 0.5 * (info["rho_l_binodal"] + info["rho_v_binodal"])
        L = np.asarray(info["box"][: dim - 1], float)
        prev = None
        for name in complete_snapshots(f):
            g = f["snapshots"][name]
            t = float(g.attrs["time"])
            fluid = g["kind"][()] == 0
            pid = g["id"][()][fluid]
            pos = g["position"][()][fluid]
            liq = g["density"][()][fluid] > mid
            m = g["mass"][()][fluid]
            if prev is not None and liq.any():
                k = int(np.argmin(np.abs(np.asarray(d["time"]) - t)))
                c = np.asarray(d["centroid"][k][: dim - 1], float)
                ppid, pliq, ppos, pm = prev
                gone = np.setdiff1d(ppid[pliq], pid[liq])
                sel = np.isin(ppid, gone)
                lat = ppos[sel, : dim - 1] - c
                lat -= L * np.round(lat / L)
                ev["r"] += np.sqrt(np.sum(lat**2, axis=1)).tolist()
                ev["height"] += ppos[sel, dim - 1].tolist()
                ev["mass"] += pm[sel].tolist()
                ev["time"] += [t] * int(sel.sum())
                ev["contact_radius"] += [float(d["contact_radius"][k])] * int(sel.sum())
            prev = (pid, liq, pos, m)
    rec["events"] = ev
    return rec


def pinning_phases(
    rec: dict, receding: float, dx: float, window: float = 5.0, v_stop: float = 0.3, angle: str = "cap_angle"
) -> dict:
    """Split a hysteresis run into the pinned phase (from the first pin to the first release) and
    the receding phase after it (until the volume falls below v_stop of its start, where the
    drop's last particles no longer make a contact line), and measure each: the contact radius's
    largest departure from its value at the pin, the angle at the release, and in the receding
    phase the radius's fall and the angles' median and spread.  The angle is the cap angle (the
    circular cap that holds the liquid's volume on the contact radius; ``angle``): the drop is
    only a few spacings high by the time it recedes, where the fitted angle sees little but the
    apex and reads high (docs/user-guide.md, "A receding angle of water on glass").  With pinning
    wettability the pinned flag says the line is within a spacing of its wetted edge, so the
    release is the line's first step in and what tests the pinning is the angle then."""
    t = np.array(rec["time"])
    R = np.array(rec["contact_radius"])
    th = np.array(rec[angle])
    pin = np.array(rec["pinned"]) > 0.5
    v = np.array(rec["volume"]) / rec["v0"]
    out = {"pinned_at_all": bool(pin.any())}
    if not pin.any():
        return out
    i0 = int(np.argmax(pin))
    rel = np.flatnonzero(~pin[i0:])
    i1 = i0 + int(rel[0]) if rel.size else len(t)
    out.update(
        pin_time=float(t[i0]),
        release_time=float(t[i1]) if i1 < len(t) else None,
        radius_at_pin=float(R[i0]),
        pinned_radius_departure=float(np.max(np.abs(R[i0:i1] - R[i0]))),
        angle_at_pin=float(th[i0]),
        angle_before_release=float(th[i1 - 1]),
        angle_at_release=float(th[i1]) if i1 < len(t) else None,
    )
    if i1 < len(t):
        late = np.arange(i1, len(t))
        late = late[v[late] >= v_stop]
        if late.size:
            a = th[late]
            out.update(
                receding_radius_fall=float(R[i1] - R[late[-1]]),
                receding_angle_median=float(np.median(a)),
                receding_angle_within_window=float(np.mean(np.abs(a - receding) <= window)),
                receding_angle_p10_p90=[float(np.percentile(a, 10)), float(np.percentile(a, 90))],
                receding_samples=int(late.size),
                receding_end_time=float(t[late[-1]]),
            )
    out["pinned_radius_within_dx"] = bool(out["pinned_radius_departure"] <= dx)
    out["release_angle_within_window"] = bool(
        out.get("angle_at_release") is not None and abs(out["angle_before_release"] - receding) <= window
    )
    return out


@register("pinned_evaporation")
def pinned_evaporation(quick: bool, out: Path) -> dict:
    """A 2D drop evaporating on a hydrophilic wall at superheat 0.2 (pinned_setup), with
    contact-angle hysteresis (advancing angle 100 degrees, so the cap it starts as pins at once)
    at two receding angles, and the same drop with a free line.  With hysteresis the contact radius
    must stay within one spacing of its value at the pin while the angle falls to the receding
    angle (within 5 degrees when the line lets go), and the line must then recede (by more than
    two spacings) with the angle within 5 degrees of the receding angle (median; and the share
    of samples within 5 degrees is reported); the free line recedes from the start."""
    su = pinned_setup(quick)
    dx, D, dT, recedings, t_end = su["dx"], su["D"], su["dT"], su["recedings"], su["t_end"]
    runs = {}
    for th_r in recedings:
        rec = pinned_series(pinned_run(out, dx, D, dT, th_r, t_end, long_range=su["long_range"]))
        rec["phases"] = pinning_phases(rec, th_r, dx)
        runs[f"hysteresis_{th_r:g}"] = rec
    free = pinned_series(pinned_run(out, dx, D, dT, None, t_end, long_range=su["long_range"]))
    runs["free"] = free
    R = np.array(free["contact_radius"])
    v = np.array(free["volume"]) / free["v0"]
    half = int(np.argmax(v < 0.5)) if (v < 0.5).any() else len(v) - 1
    free_fall = float(R[0] - R[half])
    checks = {}
    for th_r in recedings:
        ph = runs[f"hysteresis_{th_r:g}"]["phases"]
        checks[f"{th_r:g}: pinned radius within dx"] = bool(ph.get("pinned_radius_within_dx", False))
        checks[f"{th_r:g}: released within 5 deg of receding"] = bool(ph.get("release_angle_within_window", False))
        checks[f"{th_r:g}: recedes after release"] = bool(ph.get("receding_radius_fall", 0.0) > 2 * dx)
        checks[f"{th_r:g}: receding angle median within 5 deg"] = bool(
            "receding_angle_median" in ph and abs(ph["receding_angle_median"] - th_r) <= 5.0
        )
    checks["free: recedes from the start (by V/V0 = 0.5)"] = bool(free_fall > 2 * dx)
    plt = _figure()
    fig, axs = plt.subplots(1, 3, figsize=(13, 3.6))
    for key, r in runs.items():
        t = np.array(r["time"])
        (line,) = axs[0].plot(t, r["contact_radius"], label=key)
        axs[1].plot(t, r["cap_angle"], color=line.get_color())
        axs[1].plot(t, r["contact_angle"], color=line.get_color(), lw=0.6, ls=":")
        axs[2].plot(t, np.array(r["volume"]) / r["v0"], color=line.get_color())
        if key.startswith("hysteresis"):
            axs[1].axhline(float(key.split("_")[1]), color=line.get_color(), ls="--", lw=0.8)
    axs[0].set_ylabel("contact radius R")
    axs[1].set_ylabel("cap angle (deg; dotted: fitted)")
    axs[1].set_ylim(0, 180)
    axs[2].set_ylabel("V / V0")
    for a in axs:
        a.set_xlabel("t")
    axs[0].legend(fontsize=8)
    fig.suptitle(f"2D drop D = {D:g}, dx = {dx:g}, superheat {dT:g}, hydrophilic wall (dashed: receding angles)")
    fig.tight_layout()
    fig.savefig(out / "pinned_evaporation.png", dpi=110)
    plt.close(fig)
    table = {}
    for th_r in recedings:
        ph = runs[f"hysteresis_{th_r:g}"]["phases"]
        ok = lambda key, th_r=th_r: checks[f"{th_r:g}: {key}"]  # noqa: E731  (each row's own verdict)
        table[f"{th_r:g}: |R - R_pin| max while pinned"] = {
            "value": ph.get("pinned_radius_departure", float("nan")),
            "reference": 0.0,
            "tolerance": f"<= dx = {dx:g}",
            "passed": ok("pinned radius within dx"),
        }
        table[f"{th_r:g}: angle at release"] = {
            "value": ph.get("angle_before_release", float("nan")),
            "reference": th_r,
            "tolerance": "5 deg",
            "passed": ok("released within 5 deg of receding"),
        }
        table[f"{th_r:g}: receding angle (median)"] = {
            "value": ph.get("receding_angle_median", float("nan")),
            "reference": th_r,
            "tolerance": "5 deg",
            "passed": ok("receding angle median within 5 deg"),
        }
        table[f"{th_r:g}: radius fall after release"] = {
            "value": ph.get("receding_radius_fall", float("nan")),
            "reference": 2 * dx,
            "tolerance": "> 2 dx",
            "passed": ok("recedes after release"),
        }
    table["free: radius fall by V/V0 = 0.5"] = {
        "value": free_fall,
        "reference": 2 * dx,
        "tolerance": "> 2 dx",
        "passed": checks["free: recedes from the start (by V/V0 = 0.5)"],
    }
    strip = lambda r: {k: v for k, v in r.items() if k != "events"}  # noqa: E731
    return {
        "passed": bool(all(checks.values())),
        "metrics": {
            "checks": checks,
            "phases": {k: r["phases"] for k, r in runs.items() if "phases" in r},
            "free_radius_fall_to_half_volume": free_fall,
            "dx": dx,
        },
        "reference": "contact-angle hysteresis: constant contact radius while receding_angle <= angle, then "
        "receding at the receding angle (Deegan et al. 1997 stick; Hu & Larson 2002)",
        "tolerance": {"radius": "within 1 dx while pinned", "angle": "5 degrees of the receding angle"},
        "table": table,
        "figure": "pinned_evaporation.png",
        "series": {k: strip(r) for k, r in runs.items()},
    }


def deegan_exponent(theta_deg: float) -> float:
    """lambda = (pi - 2 theta) / (2 pi - 2 theta) of Deegan et al. (2000)'s edge flux
    J ~ (R - r)^-lambda of a diffusion-limited drop of contact angle theta."""
    th = np.radians(theta_deg)
    return float((np.pi - 2 * th) / (2 * np.pi - 2 * th))


def flux_profile(rec: dict, t0: float, t1: float, bins: int = 10) -> dict:
    """The evaporated mass per unit time and unit length along the wall (both sides of the 2D
    drop counted) against r / R, from the evaporation events of pinned_series between t0 and t1
    (R the contact radius at each event)."""
    ev = rec["events"]
    t = np.asarray(ev["time"])
    sel = (t > t0) & (t <= t1)
    x = np.asarray(ev["r"])[sel] / np.asarray(ev["contact_radius"])[sel]
    m = np.asarray(ev["mass"])[sel]
    edges = np.linspace(0.0, 1.2, int(bins * 1.2) + 1)
    mass, _ = np.histogram(x, bins=edges, weights=m)
    R = float(np.mean(np.asarray(ev["contact_radius"])[sel])) if sel.any() else float("nan")
    J = mass / (2.0 * np.diff(edges) * R * max(t1 - t0, 1e-300))
    return {
        "edges": edges.tolist(),
        "flux": J.tolist(),
        "events": int(sel.sum()),
        "mass": float(m.sum()),
        "mean_radius": R,
        "t0": t0,
        "t1": t1,
        "height_mean": float(np.mean(np.asarray(ev["height"])[sel])) if sel.any() else float("nan"),
    }


@register("evaporation_flux")
def evaporation_flux(quick: bool, out: Path) -> dict:
    """The local evaporative flux along the interface of the pinned drop of pinned_evaporation
    (pinned_setup: the first receding angle; its pinned phase): each fluid particle that goes from liquid to
    vapour between two records is counted where it was, by its distance from the axis over the
    contact radius, as mass per unit time and unit length along the wall.  Reported: the profile,
    the ratio of the mean flux beyond 0.8 R to the flux within 0.2 R (the apex), and the slope of
    log J against log(1 - r/R) over 0.3 R ... 0.95 R against Deegan's -lambda at the mean angle.
    Pass: the flux is measured (events in every bin inside the drop) and is stronger at the edge
    than at the apex, as both diffusion-limited evaporation and the heated wall's conduction to
    the line predict."""
    su = pinned_setup(quick)
    dx, D, dT, th_r, t_end = su["dx"], su["D"], su["dT"], su["recedings"][0], su["t_end"]
    rec = pinned_series(pinned_run(out, dx, D, dT, th_r, t_end, long_range=su["long_range"]))
    ph = pinning_phases(rec, th_r, dx)
    t0 = ph.get("pin_time", 0.0)
    t1 = ph.get("release_time") or rec["time"][-1]
    prof = flux_profile(rec, t0, t1)
    e = np.array(prof["edges"])
    c = 0.5 * (e[1:] + e[:-1])
    J = np.array(prof["flux"])
    inside = c < 1.0
    apex = float(np.mean(J[c < 0.2]))
    edge = float(np.mean(J[(c > 0.8) & inside]))
    ratio = edge / apex if apex > 0 else float("inf")
    fit = (c > 0.3) & (c < 0.95) & (J > 0)
    slope = float(np.polyfit(np.log(1.0 - c[fit]), np.log(J[fit]), 1)[0]) if fit.sum() >= 3 else float("nan")
    t = np.array(rec["time"])
    th = np.array(rec["contact_angle"])
    wsel = (t >= t0) & (t <= t1)
    theta_mean = float(np.nanmean(th[wsel])) if wsel.any() else float("nan")
    lam = deegan_exponent(theta_mean)
    measured = bool(np.all(J[c < 0.9] > 0))
    passed = measured and ratio > 1.0
    plt = _figure()
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.step(e[:-1], J, where="post", label="measured (pinned phase)")
    rr = np.linspace(0.0, 0.97, 100)
    j0 = apex if apex > 0 else 1.0
    ax.plot(rr, j0 * (1 - rr) ** (-lam), "--", label=f"Deegan (1 - r/R)^-{lam:.2f}, theta = {theta_mean:.0f}")
    ax.set_xlabel("r / R")
    ax.set_ylabel("evaporative flux (mass / time / length)")
    ax.legend(fontsize=8)
    ax.set_title(f"2D drop, superheat {dT:g}, pinned (receding {th_r:g} deg)")
    fig.tight_layout()
    fig.savefig(out / "evaporation_flux.png", dpi=120)
    plt.close(fig)
    return {
        "passed": bool(passed),
        "metrics": {
            "profile": prof,
            "edge_over_apex": ratio,
            "apex_flux": apex,
            "edge_flux": edge,
            "loglog_slope": slope,
            "deegan_lambda": lam,
            "mean_angle": theta_mean,
            "window": [t0, t1],
            "every_bin_measured": measured,
        },
        "reference": "Deegan et al. 2000 (Phys Rev E 62:756): J ~ (R - r)^-lambda, lambda = (pi - 2 theta)/(2 pi - "
        "2 theta) for diffusion-limited evaporation; the heated wall adds conduction to the edge",
        "tolerance": "edge flux (r > 0.8 R) above the apex flux (r < 0.2 R); slope and lambda reported",
        "table": {
            "flux ratio edge / apex": {"value": ratio, "reference": 1.0, "tolerance": "> 1"},
            "log-log slope": {"value": slope, "reference": -lam, "tolerance": "reported"},
        },
        "figure": "evaporation_flux.png",
    }
