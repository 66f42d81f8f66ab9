"""The heat that evaporation takes: ``latent_heat``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..config import Case, LongRange
from ..physics.params import KIND_FLUID
from . import quick_range, register
from .fluid import _figure


def film_case(quick: bool) -> Case:
    """The evaporating film of latent_heat: 2D, 12 rows (thickness 3) of liquid at T = 0.6 on a
    hydrophilic wall at superheat 0.2, under an open top 24 above the wall, in a vapour at 0.008
    rho_l.  Quick (6 rows at dx = 0.5): the fixed range (quick_range), 60 wide; full (dx = 0.25): the
    default range, at least 30 wide.  Either way the box is more than twice the vapour's reach with
    its margin for heating (wall.vapour_reach): the fixed range's 9.6 and 19.2 at the start grow by a
    quarter as the vapour heats; the variational range's vapour reaches twice as far (the full
    film is then 59 wide)."""
    from .wall import periodic_side, vapour_reach

    dx, width, t_end = (0.5, 60.0, 1.0) if quick else (0.25, 30.0, 2.4)
    lr = LongRange.model_validate(quick_range(quick) or {})
    reach = vapour_reach(dx, {"ratio": 0.008}, Case().numerics.smoothing_factor, lr.mode, lr.factor)
    width = max(width, round(periodic_side(reach) / dx + 0.5) * dx)
    return Case.model_validate(
        {
            "name": "latent_heat",
            "dim": 2,
            "case": {"kind": "film_on_wall", "dx": dx, "width": width, "height": 24.0, "thickness": 3.0},
            "initial": {"vapour_density": {"ratio": 0.008}},
            "wall": {"superheat": 0.2, "wettability": "hydrophilic"},
            "body": {"gravity": 0.0},
            "numerics": {"long_range": lr.model_dump()},
            "run": {"t_end": t_end},
        }
    )


def film_records(case: Case, every: int) -> dict:
    """Run the film, keeping every ``every`` steps each particle's id, density, mass,
    temperature, kind and specific energy e = u + v^2/2 (u with its cohesive share, so that the
    box's energy is the sum of m e), the books' wall heat and their energy closure error so far
    (Simulation.closure)."""
    from ..sim import Simulation

    sim = Simulation(case)
    recs = []

    def keep():
        st = sim.state
        n = st.n
        recs.append(
            {
                "t": sim.t,
                "pid": st.pid[:n].copy(),
                "rho": st.rho[:n].copy(),
                "m": st.m[:n].copy(),
                "T": st.T[:n].copy(),
                "kind": st.kind[:n].copy(),
                "y": st.pos[sim.domain.normal_axis, :n].copy(),
                "e": st.u[:n] + 0.5 * np.sum(st.vel[:, :n] ** 2, axis=0),
                "wall_heat": sim.budget.wall_heat,
                "closure_error": sim.closure()["energy_closure_error"],
            }
        )

    keep()
    while sim.t < case.run.t_end:
        sim.run(steps=every)
        keep()
    return {"records": recs, "info": sim.info, "closure": sim.closure()}


def _liquid(rec: dict, mid: float) -> np.ndarray:
    """The fluid particles of a record denser than ``mid``: the liquid."""
    return (rec["rho"] > mid) & (rec["kind"] == KIND_FLUID)


def heat_balance(a: dict, b: dict, fluid, mid: float, dx: float) -> dict:
    """Between two records a and b of the film: the wall's heat Q, the change of the liquid's
    energy E_L = sum of m e over the particles denser than ``mid`` (the liquid, with its side of
    the interface), the mass it lost m_e, the mean temperature T_i that mass had in a (the
    surface's), and the net heat into evaporation Q_net = Q - (Delta E_L + m_e u_l(T_i)): the wall
    heat less the change of the sensible and kinetic energy of the liquid that stays, which is
    Delta E_L less what its lost mass took away at the bulk liquid's specific energy u_l (the vdW
    value; the model's bulk liquid holds it to 0.1 %).  For a flat film the interface and its
    excess energy stay the same, so Q_net = m_e L(T_i) is what thermodynamics asks."""
    la, lb = _liquid(a, mid), _liquid(b, mid)
    e_a = float(np.sum(a["m"][la] * a["e"][la]))
    e_b = float(np.sum(b["m"][lb] * b["e"][lb]))
    m_e = float(a["m"][la].sum() - b["m"][lb].sum())
    still = np.isin(a["pid"], b["pid"][lb])
    gone = la & ~still
    T_i = float(np.average(a["T"][gone], weights=a["m"][gone])) if gone.any() else float("nan")
    out = {"t": [float(a["t"]), float(b["t"])], "Q": float(b["wall_heat"] - a["wall_heat"]), "dE_liquid": e_b - e_a}
    out.update(mass_evaporated=m_e, T_surface=T_i)
    if gone.any() and m_e > 0:
        bin_ = fluid.binodal(T_i)
        u_l = float(fluid.internal_energy(bin_.rho_l, T_i))
        q_net = out["Q"] - (out["dE_liquid"] + m_e * u_l)
        out.update(u_liquid=u_l, latent_heat=float(bin_.latent_heat), Q_net=q_net)
        out["ratio"] = q_net / (m_e * bin_.latent_heat)
    wall_layer = (b["kind"] == KIND_FLUID) & (b["y"] < dx)  # the first row, at dx/2
    out["wall_layer_liquid_fraction"] = float(np.mean(b["rho"][wall_layer] > mid)) if wall_layer.any() else 0.0
    return out


def film_heat(case: Case, every: int) -> dict:
    """Run the film and measure its heat balance (heat_balance) over the steady part of the run:
    from when the liquid has lost a tenth of its mass at t = 0.1 (after the film has warmed) to
    35 % of its start left or the end; and over that window's three thirds.  The energy books'
    closure is given at the window's end as well as at the run's: once the film has dried the box
    holds only vapour, the step grows several times, and the books take in that phase too (where
    they drifted until the particles' friction limit was mended, docs/validation.md, latent_heat)."""
    run = film_records(case, every)
    recs = run["records"]
    info = run["info"]
    fluid = case.vdw()
    mid = 0.5 * (info["rho_l_binodal"] + info["rho_v_binodal"])
    mass = np.array([float(r["m"][_liquid(r, mid)].sum()) for r in recs])
    t = np.array([r["t"] for r in recs])
    m0 = mass[0]
    # the film's top row reads as vapour within the first 0.05 (a surface particle's SPH density is
    # below the threshold): the steady window starts once a tenth of what is left at t = 0.1 has gone
    m1 = mass[int(np.argmax(t >= 0.1))]
    start = int(np.argmax(mass <= 0.9 * m1)) if (mass <= 0.9 * m1).any() else len(mass) - 1
    below = np.flatnonzero(mass <= 0.35 * m0)
    end = int(below[0]) if below.size else len(mass) - 1
    whole = heat_balance(recs[start], recs[end], fluid, mid, info["dx"]) if end > start else {}
    thirds = []
    if end - start >= 3:
        cut = np.linspace(start, end, 4).round().astype(int)
        pairs = zip(cut[:-1], cut[1:], strict=True)
        thirds = [heat_balance(recs[i], recs[j], fluid, mid, info["dx"]) for i, j in pairs]
    # cumulative, from the window's start
    cum = [heat_balance(recs[start], recs[j], fluid, mid, info["dx"]) for j in range(start + 1, end + 1)]
    return {
        "whole": whole,
        "thirds": thirds,
        "cumulative": [c for c in cum if "ratio" in c],
        "time": t,
        "mass": mass,
        "window": (start, end),
        "info": info,
        "closure": run["closure"],
        "closure_at_window_end": recs[end]["closure_error"] / abs(recs[end]["wall_heat"])
        if recs[end]["wall_heat"]
        else None,
    }


@register("latent_heat")
def latent_heat(quick: bool, out: Path) -> dict:
    """A flat film evaporating from the heated wall (film_case): the net heat into evaporation,
    Q_net (heat_balance), against the mass evaporated times the vdW latent heat L(T) of
    ``coffeering eos`` at the surface's temperature, over the steady part of the run and its three
    thirds (film_heat).  Pass: within 10 %.  The film keeps the wall covered (every wall-layer
    particle liquid at the end: all the wall's heat goes into the liquid)."""
    case = film_case(quick)
    fh = film_heat(case, every=25 if quick else 50)
    whole, thirds, cum, info = fh["whole"], fh["thirds"], fh["cumulative"], fh["info"]
    t, mass = fh["time"], fh["mass"]
    start, end = fh["window"]
    m0 = mass[0]
    ratio = whole.get("ratio", float("nan"))
    covered = whole.get("wall_layer_liquid_fraction", 0.0) == 1.0
    passed = bool(np.isfinite(ratio) and abs(ratio - 1.0) <= 0.10 and covered)
    plt = _figure()
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.6))
    axs[0].plot(t, mass / m0)
    axs[0].axvspan(t[start], t[end], color="0.9")
    axs[0].set_xlabel("t")
    axs[0].set_ylabel("liquid mass / initial")
    tc = [c["t"][1] for c in cum]
    axs[1].plot(tc, [c["Q_net"] for c in cum], label="Q_net (wall heat less the liquid's own change)")
    axs[1].plot(tc, [c["mass_evaporated"] * c["latent_heat"] for c in cum], "--", label="m_e L(T_surface)")
    axs[1].set_xlabel("t")
    axs[1].set_ylabel("energy since the window's start")
    axs[1].legend(fontsize=8)
    fig.suptitle(f"2D film on the heated wall (superheat 0.2, dx = {info['dx']:g}): Q_net / (m_e L) = {ratio:.3f}")
    fig.tight_layout()
    fig.savefig(out / "latent_heat.png", dpi=110)
    plt.close(fig)
    table = {
        "Q_net / (m_e L), steady window": {
            "value": ratio,
            "reference": 1.0,
            "tolerance": "10 %",
            "passed": bool(np.isfinite(ratio) and abs(ratio - 1.0) <= 0.10),
        },
        **{
            f"Q_net / (m_e L), third {k + 1}": {
                "value": th.get("ratio", float("nan")),
                "reference": 1.0,
                "tolerance": "reported",
            }
            for k, th in enumerate(thirds)
        },
        "mass evaporated in the window": {
            "value": whole.get("mass_evaporated", 0.0),
            "reference": 0.0,
            "tolerance": "> 0",
        },
        "energy books' closure / wall heat, at the window's end": {
            "value": fh["closure_at_window_end"],
            "reference": 0.0,
            "tolerance": "reported",
        },
        "wall layer liquid at the window's end": {
            "value": whole.get("wall_layer_liquid_fraction", 0.0),
            "reference": 1.0,
            "tolerance": "reported",
            "passed": covered,
        },
    }
    return {
        "passed": passed,
        "metrics": {
            "window": whole,
            "thirds": thirds,
            "time": t.tolist(),
            "liquid_mass": mass.tolist(),
            "energy_closure_relative_to_wall_heat": fh["closure"]["energy_closure_relative_to_wall_heat"],
            "energy_closure_at_window_end_relative_to_wall_heat": fh["closure_at_window_end"],
            "dx": info["dx"],
        },
        "reference": "energy balance of an evaporating flat film: Q_wall - (change of the liquid's sensible and "
        "kinetic energy) = m_evaporated L(T_surface), L the vdW latent heat (coffeering eos)",
        "tolerance": "10 %",
        "table": table,
        "figure": "latent_heat.png",
    }
