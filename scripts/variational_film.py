"""A prototype of the one-fluid issue's first candidate, the variational adaptive cohesive range,
on the isothermal 2D films of `coffeering validate coexistence`: does it bring the vapour to the
binodal?

The model here is the gather form throughout.  Each particle has its own smoothing length g_a,
solved (Newton, physics.pairs.smoothing_length_newton) from g_a = eps_k (m/sigma_a)^(1/d),
sigma_a = sum_b m_b W(r_ab, g_a), and its own cohesive range H_a = factor g_a.  At fixed T the
run is the gradient flow, with the fluid's viscosity as the friction, of the Helmholtz energy

    F = sum_a m_a [psi_r(sigma_a) - alpha rho~_a],   psi_r = kbar T ln(sigma / (1 - beta sigma)),
    rho~_a = sum_b m_b W(r_ab, H_a),

whose exact gradient is the grad-h pressure pair (Springel & Hernquist 2002) plus the variational
cohesion (physics.pairs.cohesion_variational_phi / cohesion_variational_pair; their derivation
and finite-difference test in tests/physics/test_cohesion_variational.py).  In a bulk phase
rho~ = sigma = the density, so F per unit mass is the vdW free energy in either phase however
sparse, with the range always 2 factor eps_k spacings of the particle's own phase: a film in
equilibrium should sit at the Maxwell binodal, up to the interface's discretisation.

It is a prototype, not a backend: all pairs (O(N^2)) in a periodic box, no wall, no heat, no
buffers; the run's own passes use the symmetric short range h_ab (physics.pairs), and this form
would be a new long-range mode.  --check runs it without viscosity and prints the drift of
F + kinetic energy (zero to the time integration's error if the forces are F's gradient).
--drop runs a free drop of a case file instead (isothermal at its temperature) and prints its
shape (validation.fluid.drop_shape).  Each film prints every --every steps the far vapour's mass
per volume and its SPH mean against the binodal, the liquid's SPH density and its mass change
(validation.fluid.slab_sample, on the same regions as the coexistence
films), from step 0; the JSON (--out, rewritten after each film) adds the cost per step.
docs/validation.md, "The variational adaptive range", has what it measured.

    python scripts/variational_film.py [--T 0.8 0.7] [--starts 1 0.5] [--factor 2] [--steps 6000]
        [--every 500] [--check] [--no-phi] [--widen 1] [--out variational_film.json]
    python scripts/variational_film.py --drop configs/drop_2d_small.yaml --steps 20000 --every 1000
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numba
import numpy as np
from numba import prange

from coffeering.config import Case, load_case
from coffeering.physics import compile as pcompile
from coffeering.sim import Simulation
from coffeering.validation.fluid import drop_shape, slab_case, slab_sample, slab_vapour_mass_density

phys = pcompile.compile_physics(numba.njit)
DIM = 2


@numba.njit(inline="always")
def _sep(pos, a, b, L0, L1):
    dx = pos[0, a] - pos[0, b]
    dy = pos[1, a] - pos[1, b]
    dx -= L0 * round(dx / L0)
    dy -= L1 * round(dy / L1)
    return dx, dy


@numba.njit(parallel=True)
def gather(pos, m, g, factor, L0, L1):
    """sigma_a, d sigma_a / d g_a at the own g_a, rho~_a and zeta_a at H_a = factor g_a (self
    included; factor 0: sigma and its derivative only)."""
    n = pos.shape[1]
    sig = np.zeros(n)
    dsig = np.zeros(n)
    rt = np.zeros(n)
    zeta = np.zeros(n)
    for a in prange(n):
        ga = g[a]
        Ha = factor * ga
        reach2 = 4.0 * max(ga, Ha) ** 2
        long = factor > 0.0
        s0 = s1 = s2 = s3 = 0.0
        for b in range(n):
            dx, dy = _sep(pos, a, b, L0, L1)
            r2 = dx * dx + dy * dy
            if r2 < reach2:
                r = math.sqrt(r2)
                s0 += m[b] * phys.kernel_hyperbolic_w(r, ga, DIM)
                s1 += m[b] * phys.kernel_hyperbolic_dwdh(r, ga, DIM)
                if long:
                    s2 += m[b] * phys.kernel_hyperbolic_w(r, Ha, DIM)
                    s3 += m[b] * phys.kernel_hyperbolic_dwdh(r, Ha, DIM)
        sig[a] = s0
        dsig[a] = s1
        rt[a] = s2
        zeta[a] = s3
    return sig, dsig, rt, zeta


@numba.njit(parallel=True)
def newton(pos, m, g, eps_k, L0, L1):
    """One Newton step of every g_a on its gather equation; returns the largest relative change."""
    sig, dsig, _, _ = gather(pos, m, g, 0.0, L0, L1)
    n = g.shape[0]
    out = np.empty(n)
    for a in prange(n):
        out[a] = phys.smoothing_length_newton(g[a], m[a], sig[a], dsig[a], eps_k, DIM)
    return out, np.max(np.abs(out / g - 1.0))


@numba.njit(parallel=True)
def accel(pos, vel, m, g, sig, dsig, rt, zeta, T, alpha, beta, kbar, factor, with_phi, visc, L0, L1):
    """Accelerations: the grad-h repulsive pressure, the variational cohesion and (visc) the fluid's
    viscous friction (physics.pairs.viscous_pair, h_ab = (g_a + g_b)/2, eta blended by density)."""
    eta_l, eta_v, rho_v_ref, rho_l_ref, eps_c, on = visc
    n = pos.shape[1]
    P = np.empty(n)
    phi = np.empty(n)
    om = np.empty(n)
    for a in range(n):
        om[a] = phys.smoothing_omega(g[a], sig[a], dsig[a], DIM)
        P[a] = phys.vdw_pressure_repulsive(sig[a], T, beta, kbar) / (om[a] * sig[a] * sig[a])
        phi[a] = phys.cohesion_variational_phi(factor, zeta[a], g[a], sig[a], dsig[a], DIM) if with_phi else 0.0
    acc = np.zeros((2, n))
    for a in prange(n):
        ga = g[a]
        Ha = factor * ga
        ax = ay = 0.0
        for b in range(n):
            if b == a:
                continue
            gb = g[b]
            Hb = factor * gb
            dx, dy = _sep(pos, a, b, L0, L1)
            r2 = dx * dx + dy * dy
            reach = 2.0 * max(max(ga, gb), max(Ha, Hb))
            if r2 >= reach * reach or r2 == 0.0:
                continue
            r = math.sqrt(r2)
            ex = dx / r
            ey = dy / r
            dwa = phys.kernel_hyperbolic_dwdr(r, ga, DIM)
            dwb = phys.kernel_hyperbolic_dwdr(r, gb, DIM)
            # grad-h pressure: -sum_b m_b [P_a/(Om_a s_a^2) grad W(g_a) + P_b/(Om_b s_b^2) grad W(g_b)]
            c = -m[b] * (P[a] * dwa + P[b] * dwb)
            ax += c * ex
            ay += c * ey
            s_a = phys.kernel_hyperbolic_dwdr(r, Ha, DIM) - phi[a] * dwa
            s_b = phys.kernel_hyperbolic_dwdr(r, Hb, DIM) - phi[b] * dwb
            vx = vel[0, a] - vel[0, b]
            vy = vel[1, a] - vel[1, b]
            f = phys.cohesion_variational_pair(alpha, m[b], s_a, s_b, vx, vy, 0.0, ex, ey, 0.0)
            ax += f[0]
            ay += f[1]
            hab = 0.5 * (ga + gb)
            if on and r < 2.0 * hab:
                fr = phys.kernel_hyperbolic_dwdr(r, hab, DIM) / r
                ea = phys.blend_phase(sig[a], eta_v, eta_l, rho_v_ref, rho_l_ref)
                eb = phys.blend_phase(sig[b], eta_v, eta_l, rho_v_ref, rho_l_ref)
                fv = phys.viscous_pair(
                    m[b], ea, eb, sig[a], sig[b], fr * r2, r2, hab, eps_c, dx, dy, 0.0, vx, vy, 0.0, DIM
                )
                ax += fv[0]
                ay += fv[1]
        acc[0, a] = ax
        acc[1, a] = ay
    return acc


def helmholtz(m, sig, rt, T, alpha, beta, kbar):
    return float(np.sum(m * (kbar * T * np.log(sig / (1.0 - beta * sig)) - alpha * rt)))


def simulate(sim, T, factor, steps, every, check, with_phi, measure, label):
    """Run sim's initial state (2D, periodic) isothermally at T in this prototype for ``steps``
    steps, calling measure(sig, pos, vel) -> dict every ``every`` steps; returns the series, dt
    and the cost per step."""
    st = sim.state
    n = st.n
    par = sim.par
    L0, L1 = (float(v) for v in sim.info["box"][:2])
    pos = np.ascontiguousarray(st.pos[:2, :n], dtype=np.float64)
    vel = np.zeros((2, n))
    m = np.ascontiguousarray(st.m[:n], dtype=np.float64)
    g = np.ascontiguousarray(st.h[:n], dtype=np.float64)
    eps_k = float(sim.case.numerics.smoothing_factor)
    for _ in range(8):
        g, _ = newton(pos, m, g, eps_k, L0, L1)
    ln = par.lap_norm
    visc = (ln * par.eta_l, ln * par.eta_v, par.rho_v_ref, par.rho_l_ref, par.cond_eps, not check)
    # the acoustic and viscous limits on the liquid (docs/model.md section 7, CFL 0.25 / 0.125);
    # c^2 <= d p_r / d rho = kbar T / (1 - beta rho)^2, the cohesion only lowers it
    rl = sim.info["rho_l_binodal"]
    c2 = par.kbar * T / (1.0 - par.beta * rl) ** 2
    h_min = float(g.min())
    dt = min(0.25 * h_min / math.sqrt(c2), 0.125 * rl * h_min**2 / (ln * par.eta_l))
    if check:
        dt *= 0.5

    def forces():
        sig, dsig, rt, zeta = gather(pos, m, g, factor, L0, L1)
        a = accel(pos, vel, m, g, sig, dsig, rt, zeta, T, par.alpha, par.beta, par.kbar, factor, with_phi, visc, L0, L1)
        return a, sig, rt

    acc, sig, rt = forces()
    e0 = helmholtz(m, sig, rt, T, par.alpha, par.beta, par.kbar)
    series = []
    t0 = time.perf_counter()
    worst = 0.0
    for step in range(0, steps + 1):
        if step > 0:  # step 0: the start's reading
            vel += 0.5 * dt * acc
            pos += dt * vel
            pos[0] %= L0
            pos[1] %= L1
            for _ in range(2):  # two Newton steps a step: g_res, the largest last change, is printed
                g, res = newton(pos, m, g, eps_k, L0, L1)
            worst = max(worst, res)
            acc, sig, rt = forces()
            vel += 0.5 * dt * acc
        if step % every == 0 or step == steps:
            if 2.0 * max(factor, 1.0) * g.max() > 0.5 * min(L0, L1):
                raise SystemExit(f"the range 2H = {2 * factor * g.max():.3g} outgrew half the box ({L0:g} x {L1:g})")
            row = {"step": step, "t": step * dt} | measure(sig, pos, vel)
            row |= {"v_max": float(np.sqrt((vel**2).sum(0)).max()), "g_res": worst}
            if check:
                e = helmholtz(m, sig, rt, T, par.alpha, par.beta, par.kbar) + 0.5 * float(np.sum(m * (vel**2).sum(0)))
                row["energy_drift"] = (e - e0) / abs(e0)
            worst = 0.0
            series.append(row)
            print(f"  {label}: " + json.dumps(row), flush=True)
    return {
        "range_factor": factor,
        "n_particles": n,
        "box": [L0, L1],
        "dt": dt,
        "check": check,
        "with_phi": with_phi,
        "seconds_per_step": (time.perf_counter() - t0) / max(steps, 1),
        "series": series,
    }


def write_state(sim, sig, pos, vel):
    """The prototype's positions, velocities and densities into sim's state, for the measures."""
    st = sim.state
    n = st.n
    st.pos[:2, :n] = pos
    st.vel[:2, :n] = vel
    st.rho[:n] = sig


def film(T, start, factor, steps, every, check, with_phi=True, widen=1.0):
    d = slab_case(T, DIM, 0.5, mode="adaptive", rows=16, steps=steps, vapour_factor=start).model_dump()
    d["case"]["box"][0] *= widen  # --widen: the same film in a narrower or wider box
    # the box is the adaptive range's (its vapour's reach 4 h_v); the run's own check of that reach
    # would refuse a narrowed box, which this prototype's range (2 H_v = 4 g_v) still fits
    d["numerics"]["long_range"]["mode"] = "fixed"
    sim = Simulation(Case.model_validate(d))
    rho_v_ref, rho_l_ref = sim.info["rho_v_binodal"], sim.info["rho_l_binodal"]
    liquid0 = slab_vapour_mass_density(sim)[1]

    def measure(sig, pos, vel):
        write_state(sim, sig, pos, vel)
        rl_, rv_, rvm, liq, _, _ = slab_sample(sim)
        return {
            "err_l": rl_ / rho_l_ref - 1.0,
            "err_v_sph": rv_ / rho_v_ref - 1.0,
            "err_v_mass": rvm / rho_v_ref - 1.0,
            "liquid_mass_change": liq / liquid0 - 1.0,
        }

    out = simulate(sim, T, factor, steps, every, check, with_phi, measure, f"T {T:g} start {start:g}")
    return {"T": T, "vapour_start_factor": start, "widen": widen} | out


def drop(path, factor, steps, every, check, with_phi=True):
    """A free drop of a case file (2D, periodic: configs/drop_2d_small.yaml), isothermal at its
    initial temperature, from its lattice (no relaxation): validation.fluid.drop_shape's aspect
    ratio, liquid mass and smallest separation (clumping)."""
    sim = Simulation(load_case(path, ["initial.relax_steps=0"]))
    T = float(sim.case.initial.temperature)

    def measure(sig, pos, vel):
        write_state(sim, sig, pos, vel)
        return drop_shape(sim)

    out = simulate(sim, T, factor, steps, every, check, with_phi, measure, f"drop {path}")
    return {"case": path, "T": T} | out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--T", type=float, nargs="+", default=[0.8, 0.7])
    ap.add_argument("--starts", type=float, nargs="+", default=[1.0, 0.5])
    ap.add_argument("--factor", type=float, default=2.0, help="H_a = factor g_a (the study's 2)")
    ap.add_argument("--steps", type=int, default=6000)
    ap.add_argument("--every", type=int, default=500)
    ap.add_argument("--check", action="store_true", help="no viscosity: print the drift of F + kinetic energy")
    ap.add_argument("--no-phi", action="store_true", help="the control: the own-range pair force without the phi terms")
    ap.add_argument("--widen", type=float, default=1.0, help="the box's width times this (box-size independence)")
    ap.add_argument("--drop", default=None, help="a free-drop case file instead of the films (its own T)")
    ap.add_argument("--out", default="variational_film.json")
    a = ap.parse_args()
    rows = []
    if a.drop:
        rows.append(drop(a.drop, a.factor, a.steps, a.every, a.check, not a.no_phi))
        with open(a.out, "w") as fh:
            json.dump(rows, fh, indent=1)
        return
    for T in a.T:
        for start in a.starts:
            rows.append(film(T, start, a.factor, a.steps, a.every, a.check, not a.no_phi, a.widen))
            with open(a.out, "w") as fh:  # rewritten after each film: a stopped sweep keeps what it ran
                json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
