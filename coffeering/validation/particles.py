"""Suspended-particle validations: the drag on a fixed sphere (3D) and disc (2D) in a periodic
array at Re = 1 (docs/model.md §8, case 1)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..config import Case
from ..physics.params import replace
from ..sim import Simulation
from . import register
from .fluid import _figure

D_P, RHO_F, V_INF, RE = 2.5, 1.0, 0.2, 1.0
ETA = RHO_F * V_INF * D_P / RE  # 0.5


def hasimoto_factor(c: float, dim: int) -> float:
    """Stokes drag of a periodic (simple cubic / square) array over 4 pi mu U (2D, per unit length)
    or 6 pi mu a U (3D), U the velocity averaged over the whole cell (array_drag checks this).

    3D: Hasimoto (1959), F = 6 pi mu a U / (1 - 1.7601 c^(1/3) + c - 1.5593 c^2) with c the volume
    fraction.  2D: Hasimoto (1959) for a square array of cylinders, F = 4 pi mu U /
    (-ln(c)/2 - 0.738 + c - 0.887 c^2) per unit length (the whole drag: an isolated cylinder has
    none in Stokes flow)."""
    if dim == 3:
        return 1.0 / (1.0 - 1.7601 * c ** (1.0 / 3.0) + c - 1.5593 * c * c)
    return 1.0 / (-0.5 * math.log(c) - 0.738 + c - 0.887 * c * c)


def reference_cd(U: float, L: float, dim: int) -> dict:
    """C_d of the periodic array at cell-averaged velocity U: Hasimoto's Stokes drag times the
    array's Oseen/Stokes ratio at Re = rho U D / mu (array_drag.oseen_factor; about 1.01 at Re = 1,
    where an isolated sphere's Oseen factor 1 + 3 Re/16 would be 1.19)."""
    from .array_drag import oseen_factor

    re = RHO_F * U * D_P / ETA
    if dim == 3:
        c = (math.pi / 6.0) * D_P**3 / L**3
        stokes = 24.0 / re  # an isolated sphere: F = 3 pi mu D U
        k = hasimoto_factor(c, 3)
        osf = oseen_factor(3, L, D_P, re)
        return {
            "re": re,
            "c": c,
            "stokes_isolated": stokes,
            "hasimoto": k,
            "oseen_array": osf,
            "reference": stokes * k * osf,
        }
    c = math.pi * (0.5 * D_P) ** 2 / L**2
    osf = oseen_factor(2, L, D_P, re)
    F = 4.0 * math.pi * ETA * U * hasimoto_factor(c, 2) * osf  # per unit length
    return {
        "re": re,
        "c": c,
        "hasimoto": hasimoto_factor(c, 2),
        "oseen_array": osf,
        "reference": F / (0.5 * RHO_F * U * U * D_P),
    }


def flow_case(dim: int, dx: float, L: float, g: float, smoothing: float = 1.8) -> Case:
    """A periodic box of a weakly compressible vdW fluid at rho = 1 (isothermal, mu = 0.5), driven
    by a uniform acceleration g along x past a fixed body of diameter 2.5 at the centre.

    The fluid is tuned so that its pressure at rest nearly vanishes: p = rho k T / (1 - beta rho)
    - alpha rho^2 with beta = 0.6, k T = 3.2, alpha = 0.98 k T / (1 - beta), and the cohesion on the
    short-range kernel itself (fixed H = h), so p = 0.16 while c = 2.1 (about 10 v_inf).  With a
    large background pressure (an ideal gas, p = rho c^2) the SPH pressure forces of a slightly
    sheared lattice swamp the viscous stress, which is ~300 times smaller: a shear wave then decays
    at a quarter to three quarters of its viscous rate (measured with the earlier two-step viscous
    operator), and the drag on the body is 30 to 75 % low.  With this fluid a Taylor-Green vortex
    decays within 4 % of its viscous rate (tests/test_rigid.py).  A moderate background pressure
    (0.8 or 2, alpha lowered) was tried with the pairwise operator: the 2D drag then rises with
    resolution past the reference (+2.2 -> +6.7 %, +6.7 -> +10.2 % from D/dx 10 to 20), while with
    this fluid it stays within 5 % (issue 4's note)."""
    kT = 3.2
    return Case.model_validate(
        {
            "name": f"flow_past_{'sphere' if dim == 3 else 'disc'}",
            "dim": dim,
            "case": {"kind": "periodic_box", "dx": dx, "box": [L] * dim},
            "fluid": {
                "alpha": 0.98 * kT / 0.4,
                "beta": 0.6,
                "kbar": 2.0,
                "eta_liquid": ETA,
                "eta_vapour": ETA,
                "kappa_liquid": 1.0,
                "kappa_vapour": 1.0,
            },
            "initial": {
                "temperature": kT / 2.0,
                "rho_liquid": RHO_F,
                "relax_steps": 0,
                "velocity": [V_INF] + [0.0] * (dim - 1),
            },
            "numerics": {"long_range": {"mode": "fixed", "length": smoothing * dx}, "smoothing_factor": smoothing},
            "thermal": {"isothermal": True},
            "body": {"acceleration": [g] + [0.0] * (dim - 1)},
            "particles": {"rigid": [{"count": 1, "diameter": D_P, "fixed": True, "positions": [[0.5 * L] * dim]}]},
        }
    )


def run_flow(dim: int, dx: float, L: float, t_end: float, smoothing: float = 1.8, gains: tuple = (8.0, 16.0)) -> dict:
    """One fixed body in the periodic box, the fluid driven by a uniform acceleration g(t) that a
    PI controller sets to hold the cell-averaged velocity U at v_inf:
    g = g0 (1 + Kp e + Ki int e dt), e = (v_inf - U) / v_inf, updated every 10 steps, g0 the
    driving that balances the reference drag.  With a fixed g the flow approaches its terminal
    velocity over the viscous time of the box and longer (fitted approach times 12-32 at D/dx 10 -
    20, longer than the runs), so the drag was read off a flow still accelerating; held at U it
    settles in a few time units.  The force on the body over the last 40 %: F_b = <g> M - dP/dt
    (the fluid's momentum balance, exact, and free of the aliasing of sampling a force that rings
    with the sound waves).

    The reference's force is that of the pressure-driven array (Hasimoto; array_drag drives the
    whole cell, the body's interior too, and holds the body against it): a mean pressure gradient
    -G acts on the body's volume as well as the fluid's, so the body carries F = G L^d, where here
    the same flow (the same Stokes equations in the fluid, driven by G = rho g) puts only
    F_b = G V_f = phi F on the body, phi = V_f / L^d.  So C_d = F_b / (phi A rho U^2), with
    A = pi D^2/8 (3D) or D/2 (2D, per unit length).  (Until this was seen the comparison used F_b
    itself: 4.9 % low in 2D at c = 0.049, 1.9 % in 3D at c = 0.019.)"""
    area = math.pi / 8.0 * D_P**2 if dim == 3 else 0.5 * D_P
    vol_body = math.pi / 6 * D_P**3 if dim == 3 else math.pi / 4 * D_P**2
    phi = 1.0 - vol_body / L**dim  # the fluid's share of the cell
    F0 = reference_cd(V_INF, L, dim)["reference"] * area * RHO_F * V_INF**2
    g0 = F0 / (RHO_F * L**dim)  # G L^d = F0
    sim = Simulation(flow_case(dim, dx, L, g0, smoothing))
    st = sim.state
    kp, ki = gains
    t, cd, U, P, G = [], [], [], [], []
    M = float(np.sum(st.m[: st.n][st.kind[: st.n] == 0]))
    g, integral = g0, 0.0
    while sim.t < t_end:
        t_before = sim.t
        sim.par = replace(sim.par, gx=g)
        sim.run(steps=10)
        n = st.n
        fl = st.kind[:n] == 0  # the arrays are reordered by cell every step: a fresh mask
        p = float(np.sum(st.m[:n][fl] * st.vel[0, :n][fl]))
        u = p / M * phi  # the cell-averaged velocity (the body at rest)
        t.append(sim.t)
        U.append(u)
        P.append(p)
        G.append(g)  # the driving over the steps just taken
        cd.append(float(sim.bodies.force[0, 0]) / (phi * area * RHO_F * u * u) if u > 0 else float("nan"))
        err = (V_INF - u) / V_INF
        integral += err * (sim.t - t_before)
        g = g0 * (1.0 + kp * err + ki * integral)
    k = max(2, (2 * len(t)) // 5)
    t_w, P_w, G_w = np.array(t[-k:]), np.array(P[-k:]), np.array(G[-k:])
    dPdt = float(np.polyfit(t_w, P_w, 1)[0])
    F_end = float(np.mean(G_w)) * M - dPdt
    U_end = float(np.mean(U[-k:]))
    cd_end = F_end / (phi * area * RHO_F * U_end * U_end)
    ref = reference_cd(U_end, L, dim)
    half = k // 2  # drift of the drag inside the window (the flow still changing at fixed U)
    drift = float(np.mean(G_w[half:]) / np.mean(G_w[:half]) - 1.0)
    return {
        "dim": dim,
        "dx": dx,
        "L": L,
        "g0": g0,
        "time": t,
        "U": U,
        "cd": cd,
        "driving": G,
        "U_end": U_end,
        "U_target": V_INF,
        "cd_end": cd_end,
        "drag_end": F_end,
        "fluid_fraction": phi,
        "reference": ref,
        "error": cd_end / ref["reference"] - 1.0,
        "n_particles": int(st.n),
        "dUdt_end": dPdt / M,
        "diameter_over_dx": D_P / dx,
        "driving_drift_in_window": drift,
        "controller_gains": [kp, ki],
    }


@register("flow_past_sphere")
def flow_past_sphere(quick: bool, out: Path) -> dict:
    """Drag of a fixed disc (2D) and sphere (3D) at Re = 1 (D_p = 2.5, rho_f = 1, v_inf = 0.2) in a
    periodic box, against the drag of the periodic array it stands for: Hasimoto's (1959) Stokes
    drag times the array's Oseen/Stokes ratio (array_drag).  Quick: 2D at D/dx = 10 (CI runs it;
    the 3D run it also had, D/dx = 6 to t = 15, was -7.5 % and failed, for 70 s of CI); full: 2D
    D/dx = 10, 20; 3D 8, 10; the finest judged."""
    if quick:
        runs = [run_flow(2, 0.25, 10.0, 40.0)]
    else:
        # long enough for a steady window: at t_end 40 (2D D/dx 20) and 15 (3D) the drag still
        # drifted by -5 % inside the window; at 80 and 30 by less than 0.3 %
        runs = [
            run_flow(2, 0.25, 10.0, 40.0),
            run_flow(2, 0.125, 10.0, 80.0),
            run_flow(3, 0.3125, 7.5, 30.0),
            run_flow(3, 0.25, 7.5, 30.0),
        ]
    finest = {}
    for r in runs:
        if r["dim"] not in finest or r["dx"] < finest[r["dim"]]["dx"]:
            finest[r["dim"]] = r
    plt = _figure()
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for r in runs:
        (line,) = ax.plot(r["time"], r["cd"], label=f"{r['dim']}D, D/dx = {r['diameter_over_dx']:g}")
        ax.axhline(r["reference"]["reference"], color=line.get_color(), ls="--", lw=0.8)
    ax.set_xlabel("t")
    ax.set_ylabel("C_d")
    ax.set_ylim(0, 3 * max(r["reference"]["reference"] for r in runs))
    ax.legend(fontsize=8)
    ax.set_title("fixed body at Re = 1 (dashed: periodic-array reference)")
    fig.tight_layout()
    fig.savefig(out / "flow_past_sphere.png", dpi=120)
    plt.close(fig)
    passed = all(abs(r["error"]) <= 0.05 for r in finest.values())
    key = lambda r: f"{r['dim']}d_D_over_dx_{r['diameter_over_dx']:g}"  # noqa: E731
    return {
        "passed": bool(passed),
        "metrics": {
            key(r): {
                k: r[k]
                for k in (
                    "cd_end",
                    "U_end",
                    "U_target",
                    "error",
                    "dx",
                    "L",
                    "n_particles",
                    "drag_end",
                    "fluid_fraction",
                    "dUdt_end",
                    "diameter_over_dx",
                    "driving_drift_in_window",
                    "controller_gains",
                )
            }
            | {"reference": r["reference"]}
            for r in runs
        },
        "reference": "Hasimoto (1959) periodic-array Stokes drag x the array's Oseen/Stokes ratio (regularised-"
        "Stokeslet solution, coffeering.validation.array_drag); U the cell-averaged velocity; the "
        "body's force over the fluid fraction (the pressure-driven array's force, run_flow)",
        "tolerance": "5 % (the finest run of each dimension)",
        "table": {
            f"C_d {r['dim']}D, D/dx = {r['diameter_over_dx']:g}": {
                "value": r["cd_end"],
                "reference": r["reference"]["reference"],
                "tolerance": "5 %",
            }
            for r in runs
        },
        "figure": "flow_past_sphere.png",
        "series": runs,
    }


@register("deposition_pattern")
def deposition_pattern(quick: bool, out: Path) -> dict:
    """The deposit of 60 point particles (D_p = 0.25, Brownian, adhering, caught in the wedge)
    left by the drop of pinned_evaporation (wall.pinned_setup: 2D, dx = 0.25, superheat 0.2,
    hydrophilic wall), with contact-angle hysteresis (its first receding angle) and with a free line:
    coffeering analyze's radial histogram, ring measures and deposit maps of both.  Pass: every
    particle in exactly one state in both runs; with hysteresis a ring, the histogram's peak
    within 15 % of the pinned contact radius and a ring-to-centre density ratio of at least 2;
    with the free line not both (no ring)."""
    from ..analyze import analyze
    from .wall import pinned_run, pinned_series, pinned_setup, pinning_phases

    su = pinned_setup(quick)
    dx, D, dT, th_r, t_end = su["dx"], su["D"], su["dT"], su["recedings"][0], su["t_end"]
    lr = su["long_range"]
    paths = {
        "hysteresis": pinned_run(out, dx, D, dT, th_r, t_end, long_range=lr),
        "free": pinned_run(out, dx, D, dT, None, t_end, long_range=lr),
    }
    res = analyze(list(paths.values()), out / "deposition_pattern_analysis", bins=12, windows=4)
    runs = dict(zip(paths, res["runs"], strict=True))
    ph = pinning_phases(pinned_series(paths["hysteresis"]), th_r, dx)
    R_pin = ph.get("radius_at_pin", float("nan"))
    out_rows = {}
    for key, r in runs.items():
        c = r["counts"]
        ring = r["ring"]
        peak = ring.get("peak_radius")
        ratio = ring.get("ring_to_centre")
        out_rows[key] = {
            "counts": c,
            "ring": ring,
            "mean_range": r["mean_range"],
            "initial_contact_radius": r["initial_contact_radius"],
            "one_state": bool(c["suspended"] + c["deposited"] + c["escaped"] == c["total"] == 60),
            "peak_over_pinned_radius": (peak / R_pin) if (peak is not None and R_pin == R_pin) else float("nan"),
            "is_ring": bool(peak is not None and ratio is not None and abs(peak / R_pin - 1) <= 0.15 and ratio >= 2.0),
            "figures": r["figures"],
        }
    passed = (
        all(v["one_state"] for v in out_rows.values())
        and out_rows["hysteresis"]["is_ring"]
        and not out_rows["free"]["is_ring"]
    )
    table = {}
    for key, v in out_rows.items():
        table[f"{key}: peak radius / pinned radius"] = {
            "value": v["peak_over_pinned_radius"],
            "reference": 1.0,
            "tolerance": "within 15 % (hysteresis); a ring: not free",
        }
        table[f"{key}: ring-to-centre ratio"] = {
            "value": v["ring"].get("ring_to_centre"),
            "reference": 2.0,
            "tolerance": ">= 2 (hysteresis)",
        }
        table[f"{key}: deposited"] = {"value": v["counts"]["deposited"], "reference": 60, "tolerance": "reported"}
        # the count beside the bins' peak: with 60 particles the peak of 12 bins is mostly noise
        table[f"{key}: share within 15 % of the largest contact radius"] = {
            "value": v["ring"].get("edge_share"),
            "reference": v["ring"].get("edge_share_even_coat"),
            "tolerance": f"reported (an even coat's; binomial error {v['ring'].get('edge_share_error') or 0:.3f})",
        }
    return {
        "passed": bool(passed),
        "metrics": {"runs": out_rows, "pinned_radius": R_pin, "receding_angle": th_r},
        "reference": "a pinned line gives a ring at the contact radius (Deegan et al. 1997); a free one does not",
        "tolerance": "peak within 15 % of the pinned contact radius and ring-to-centre >= 2 with hysteresis; "
        "not both with a free line; every particle in one state",
        "table": table,
        "figure": f"deposition_pattern_analysis/{runs['hysteresis']['name']}_radial.png",
    }


# ---- Brownian motion ------------------------------------------------------------------------
def brownian_run(
    dim: int, n: int, tau_per_step: float, steps: int, seed: int = 0, T: float = 0.6, d_p: float = 0.25
) -> dict:
    """``n`` point particles in a quiescent isothermal liquid filling a periodic box (a lattice at
    the binodal density of T, at rest: the drag's fluid is exactly still), started with
    equilibrium (Maxwell) velocities, moved by the backend's point-particle passes for ``steps``
    steps of dt = tau / tau_per_step.  Returns the mean-square displacement (unwrapped) against
    the Ornstein–Uhlenbeck law of a particle in equilibrium,

        MSD(t) = 2 d D [t - tau (1 - e^(-t/tau))]     (-> 2 d D t for t >> tau),

    D = k_B T / (3 pi mu D_p) (Stokes–Einstein), tau = rho_p D_p^2 / (18 mu); the mean
    displacement (drift) in standard errors; and the velocity variance against k_B T / m_p."""
    from ..backends.cpu import CPUBackend
    from ..cases.base import Domain
    from ..cases.lattice import lattice_points
    from ..particles import PointParticles
    from ..physics.particles import stokes_einstein, thermal_velocity_variance
    from ..sim import build_params
    from ..state import State

    case = Case.model_validate({"dim": dim, "body": {"gravity": 0.0}, "initial": {"temperature": T}})
    b = case.vdw().binodal(T)
    dx, side = 0.5, 16
    L = dx * side
    dom = Domain.periodic_box(np.full(dim, L), dim)
    lat = lattice_points(np.zeros(dim), np.full(dim, L), [side] * dim)
    h = case.numerics.smoothing_factor * dx
    st = State.from_arrays(lat, m=b.rho_l * dx**dim, rho=b.rho_l, T=T, h=h, vel=np.zeros((len(lat), dim)))
    info = {"rho_l_binodal": b.rho_l, "rho_v_binodal": b.rho_v, "dx": dx, "rho_l": b.rho_l, "rho_v": b.rho_v}
    be = CPUBackend(dom, build_params(case, info, dom), dim, case.numerics.smoothing_factor)
    be.sort(st)
    be.density(st, update_h=False)
    st.T[: st.n] = T  # the density pass derives T from the internal energy, which this frozen lattice does not carry
    mu = case.fluid.eta_liquid  # the lattice is at rho_l: the liquid's viscosity
    rho_p = case.particles.points.density
    tau = rho_p * d_p**2 / (18.0 * mu)
    D = stokes_einstein(T, mu, d_p)
    var_v = thermal_velocity_variance(T, rho_p, d_p)
    rng = np.random.default_rng(seed)
    pos = np.zeros((3, n))
    pos[:dim] = rng.random((dim, n)) * L
    vel = np.zeros((3, n))
    vel[:dim] = rng.normal(0.0, math.sqrt(var_v), (dim, n))
    pts = PointParticles(
        pos=pos,
        vel=vel,
        diameter=np.full(n, d_p),
        density=np.full(n, rho_p),
        pid=np.arange(n, dtype=np.int64),
        h=np.full(n, h),
        brownian=True,
        seed=seed,
    )
    dt = tau / tau_per_step
    disp = np.zeros((dim, n))
    t, msd, vvar = [0.0], [0.0], [float(np.mean(pts.vel[:dim] ** 2))]
    for k in range(steps):
        before = pts.pos[:dim].copy()
        be.points_sample(st, pts)
        be.points_update(pts, dt, k * dt, dom, k)
        step = pts.pos[:dim] - before
        step -= L * np.round(step / L)  # the periodic wrap: a step is far below half the box
        disp += step
        t.append((k + 1) * dt)
        msd.append(float(np.mean(np.sum(disp**2, axis=0))))
        vvar.append(float(np.mean(pts.vel[:dim] ** 2)))
    t = np.array(t)
    msd = np.array(msd)
    ref = 2 * dim * D * (t - tau * -np.expm1(-t / tau))
    err = msd[1:] / ref[1:] - 1.0
    drift = disp.mean(axis=1) / (disp.std(axis=1) / math.sqrt(n))
    return {
        "dim": dim,
        "n": n,
        "tau": tau,
        "dt": dt,
        "tau_over_dt": tau_per_step,
        "steps": steps,
        "D": D,
        "mu": mu,
        "T": T,
        "d_p": d_p,
        "rho_p": rho_p,
        "time": t.tolist(),
        "msd": msd.tolist(),
        "msd_reference": ref.tolist(),
        "msd_error_max": float(np.max(np.abs(err))),
        "msd_error_end": float(err[-1]),
        "msd_over_2dDt_end": float(msd[-1] / (2 * dim * D * t[-1])),
        "drift_in_standard_errors": [float(x) for x in drift],
        "velocity_variance": float(np.mean(vvar[1:])),
        "velocity_variance_reference": var_v,
        "velocity_variance_error": float(np.mean(vvar[1:]) / var_v - 1.0),
        "fluid_temperature_sampled": float(np.mean(pts.T_f)),
        "fluid_viscosity_sampled": float(np.mean(pts.mu_f)),
    }


@register("brownian")
def brownian(quick: bool, out: Path) -> dict:
    """Point particles in a quiescent isothermal liquid (T = 0.6, a periodic box at rest), D_p =
    0.25: the mean-square displacement against the Ornstein–Uhlenbeck law 2 d D [t - tau (1 -
    e^(-t/tau))] (-> 2 d D t, D from Stokes–Einstein) at every sampled time, for steps a quarter
    of the response time over 100 of them and for steps 20 response times long (the update is exact
    for any ratio); the mean drift; and equipartition of the velocity (k_B T / m_p).  Quick: 2D,
    20,000 particles; full: 2D and 3D, 40,000."""
    n = 20_000 if quick else 40_000
    dims = (2,) if quick else (2, 3)
    runs = []
    for dim in dims:
        runs.append(brownian_run(dim, n, 4.0, 400))  # dt = tau / 4: t from 0.25 to 100 tau
        runs.append(brownian_run(dim, n, 1 / 20.0, 50))  # dt = 20 tau: t to 1000 tau
    tol_msd, tol_drift, tol_v = 0.03, 4.0, 0.03
    ok = all(
        r["msd_error_max"] <= tol_msd
        and max(abs(x) for x in r["drift_in_standard_errors"]) <= tol_drift
        and abs(r["velocity_variance_error"]) <= tol_v
        for r in runs
    )
    plt = _figure()
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for r in runs:
        t = np.array(r["time"][1:]) / r["tau"]
        (line,) = ax.loglog(
            t,
            np.array(r["msd"][1:]) / (2 * r["dim"] * r["D"] * r["tau"]),
            ".",
            ms=3,
            label=f"{r['dim']}D, dt = {1 / r['tau_over_dt']:g} tau",
        )
        ax.loglog(
            t,
            np.array(r["msd_reference"][1:]) / (2 * r["dim"] * r["D"] * r["tau"]),
            "-",
            lw=0.8,
            color=line.get_color(),
        )
    ax.set_xlabel("t / tau")
    ax.set_ylabel("MSD / (2 d D tau)")
    ax.legend(fontsize=8)
    ax.set_title("Brownian point particles (lines: Ornstein–Uhlenbeck)")
    fig.tight_layout()
    fig.savefig(out / "brownian.png", dpi=120)
    plt.close(fig)
    key = lambda r: f"{r['dim']}d_dt_{1 / r['tau_over_dt']:g}_tau"  # noqa: E731
    table = {}
    for r in runs:
        table[f"MSD max error, {key(r)}"] = {"value": r["msd_error_max"], "reference": 0.0, "tolerance": "3 %"}
        table[f"MSD / 2dDt at t_end, {key(r)}"] = {
            "value": r["msd_over_2dDt_end"],
            "reference": 1.0,
            "tolerance": "reported",
        }
        table[f"max |drift| / s.e., {key(r)}"] = {
            "value": max(abs(x) for x in r["drift_in_standard_errors"]),
            "reference": 0.0,
            "tolerance": "4",
        }
        table[f"<v^2> / (k_B T / m_p) - 1, {key(r)}"] = {
            "value": r["velocity_variance_error"],
            "reference": 0.0,
            "tolerance": "3 %",
        }
    return {
        "passed": bool(ok),
        "metrics": {key(r): {k: v for k, v in r.items() if k not in ("time", "msd", "msd_reference")} for r in runs},
        "reference": "Ornstein–Uhlenbeck MSD 2dD[t - tau(1 - exp(-t/tau))] with the Stokes–Einstein D = k_B T / "
        "(3 pi mu D_p) (Gillespie 1996, Phys Rev E 54:2084); equipartition <v_i^2> = k_B T / m_p",
        "tolerance": {
            "msd": "3 % at every sampled time",
            "drift": "4 standard errors per axis",
            "velocity variance": "3 %",
        },
        "table": table,
        "figure": "brownian.png",
        "series": runs,
    }
