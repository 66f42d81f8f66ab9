"""Per-particle stages without neighbours: the state update (T, u, h from the density), kick,
predict, drift and the step-size limits."""

from __future__ import annotations

import math

from ...physics.compile import inline
from ...physics.eos import vdw_internal_energy, vdw_sound_speed_bound
from ...physics.pairs import smoothing_length_newton, step_limit
from ...physics.params import KIND_RIGID
from ...physics.transport import blend_phase
from .neighbours import wrap_coordinate


def state_update_particle(a, arrays, par, dim, eps_k, update_h):
    """T from the thermal energy e = c_v T (or held, isothermal), u = e - alpha rho~ (the cohesive
    energy is -alpha rho~, with rho~ what the long-range kernel sees), and h from rho (a Newton
    step, smoothing_length_newton).  The integrated variable is the thermal part e, changed only
    by the short-range work and conduction: T never moves with the bookkeeping of rho~.
    ``arrays``: bundles.STATE."""
    rho, rho_lr, drho_dh, e, u, T, h, m = arrays
    cv = par.cv
    if par.isothermal:
        T[a] = par.t_hold
        e[a] = cv * T[a]
    else:
        T[a] = e[a] / cv
    u[a] = vdw_internal_energy(T[a], rho_lr[a], par.alpha, cv)
    if update_h:
        h[a] = smoothing_length_newton(h[a], m[a], rho[a], drho_dh[a], eps_k, dim)


@inline
def kick_particle(a, vel, acc, e, dedt, dt, dim, with_e):
    """v += dt a (and e += dt de/dt): half a kick of the velocity Verlet step."""
    for d in range(dim):
        vel[d, a] += dt * acc[d, a]
    if with_e:
        e[a] += dt * dedt[a]


@inline
def predict_particle(a, vel, acc, e, dedt, dt, dim, vel_out, e_out):
    """The predicted v*, e* at the end of the step, for the velocity-dependent rates."""
    for d in range(3):
        vel_out[d, a] = vel[d, a] + dt * acc[d, a] if d < dim else 0.0
    e_out[a] = e[a] + dt * dedt[a]


@inline
def drift_particle(a, pos, vel, dt, dim, lo, length, periodic):
    """x += dt v, wrapped on periodic axes."""
    for d in range(dim):
        x = pos[d, a] + dt * vel[d, a]
        if periodic[d]:
            x = wrap_coordinate(x, lo[d], length[d])
        pos[d, a] = x


def step_limit_particle(a, arrays, par, safety):
    """The largest step particle a allows (physics.pairs.step_limit), with the wall's two
    guards: inside the wall's short repulsion the length that matters is its range r0, not h (a
    vapour particle's h is many times r0); and a particle approaching the wall never covers more
    than a quarter of its gap in one step, so the repulsion is always felt before the plane is
    reached (fast hot vapour).  And two friction limits; an explicit friction step is unstable
    (period two) once a friction mode's rate times dt passes 1.  dt <= C K / gamma_a, gamma_a the
    sum of a's pair friction rates (the rates pass's, with the no-slip factor beta of its pairs with
    rigid children; C = numerics.viscous_safety, K = cases.lattice.friction_norm): the viscous
    limit in the bulk, tighter beside a body, where a pair with a child rubs beta times harder (up
    to numerics.noslip_beta_max).  And dt <= C_f / (xi gamma_f,a), gamma_f,a the sum over a's
    pairs with fluid particles: xi gamma_f the rate of the fastest mode of the fluid's friction on
    its lattice (cases.lattice.friction_mode_ratio, xi = 0.845 in 2D), which the first limit puts
    at 1.32 times its edge in 2D; it binds in a sparse hot vapour (in a liquid the acoustic limit
    is tighter).  The children beside a fluid particle move with their body, not with the pair,
    and keep the first limit, which the runs beside bodies were stable at.  A rigid child is its
    body's (coupling: the body's own limit).  ``arrays``: bundles.STEP_LIMIT; ``safety``: (cfl,
    viscous, thermal, force, cooling, C K, C_f / xi, C_f = numerics.friction_safety)."""
    h, rho, T, vel, acc, pos, e, dedt, friction, friction_fluid, kind = arrays
    cfl, visc, therm, force, cool, fric, fmode = safety
    c = vdw_sound_speed_bound(rho[a], T[a], par.beta, par.kbar, par.cv)
    vmag = math.sqrt(vel[0, a] ** 2 + vel[1, a] ** 2 + vel[2, a] ** 2)
    # the coefficients the rates pass acts with (its normalisation included)
    eta = par.lap_norm * blend_phase(rho[a], par.eta_v, par.eta_l, par.rho_v_ref, par.rho_l_ref)
    kap = par.lap_norm * blend_phase(rho[a], par.kappa_v, par.kappa_l, par.rho_v_ref, par.rho_l_ref)
    amag = math.sqrt(acc[0, a] ** 2 + acc[1, a] ** 2 + acc[2, a] ** 2)
    dt = step_limit(h[a], rho[a], c + vmag, eta, kap, par.cv, amag, cfl, visc, therm, force, e[a], dedt[a], cool)
    if par.wall_on:
        nax = par.normal_axis
        r0 = par.wall_r0
        y = pos[nax, a] - par.wall_pos
        if y < r0 and amag > 0.0:
            df = force * math.sqrt(r0 / amag)
            if df < dt:
                dt = df
        vn = vel[nax, a]
        if y < 2.0 * r0 and vn < 0.0 and y > 0.0:
            dg = 0.25 * y / (-vn)
            if dg < dt:
                dt = dg
    if friction[a] > 0.0 and kind[a] != KIND_RIGID:
        dr = fric / friction[a]
        if dr < dt:
            dt = dr
        if friction_fluid[a] > 0.0:
            dm = fmode / friction_fluid[a]
            if dm < dt:
                dt = dm
    return dt
