"""Heated-wall validations: the contact angle against the wall-attraction factor, the
evaporation of a sessile drop, and the flow inside an evaporating drop (MODEL.md §4, §8)."""

from __future__ import annotations

import math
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
    factors = sorted({0.5, 0.75, 1.0, 1.25, 1.5, *WETTABILITY_PRESETS.values()})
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
        "curve": curve,
        "setup": {"dx": dx, "diameter": D, "steps": steps, "temperature": 0.6},
    }
