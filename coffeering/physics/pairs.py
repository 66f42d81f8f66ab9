"""SPH pair terms of the vdW fluid (docs/model.md §3; Nugent & Posch 2000; Sigalotti et al. 2003).

Symmetric tensors are 6-tuples (xx, yy, zz, xy, xz, yz); vectors are 3-tuples or three scalars.
In 2D every z component is zero and the same formulas hold.

Sign conventions, fixed by total-energy conservation in an isolated box:

* momentum  dv_a/dt = sum_b m_b (S_a + S_b) . grad_a W_ab,        S = M / rho^2,
* energy    du_a/dt = -sum_b m_b (v_a - v_b) . S_a . grad_a W_ab,

so that sum_a m_a (v_a . dv_a/dt + du_a/dt) = 1/2 sum_ab m_a m_b v_ab . (S_b - S_a) . grad_a W_ab = 0
(the summand is odd under a <-> b since grad_a W_ab = -grad_b W_ba).
The short-range stress S uses the kernel with h_ab, the long-range (cohesive) stress C the
kernel with H_ab.

The time loop integrates the thermal energy e = c_v T with the short-range work and the
conduction; the cohesive work is the change of -alpha rho~ (rho~ the long-range density), so
u = e - alpha rho~.  With a fixed H the cohesive force is the exact gradient of
-alpha sum m_a m_b W(r_ab, H) and E = sum m (u + v^2/2) is conserved up to time-integration
error; where H_ab follows h (adaptive, hybrid) rho~ also changes through dH/dt, work that no
force carries (see cohesion_grad_h).
"""

import math

from .params import LR_ADAPTIVE, LR_HYBRID, LR_VARIATIONAL
from .transport import conductivity_harmonic


def long_range_pair(h_a, h_b, mode, factor, length):
    """Range H_ab of the cohesive interaction.

    adaptive: H_ab = factor * h_ab (the study's H = 2h with factor 2);
    fixed:    H_ab = length, a molecular range independent of the local spacing;
    hybrid:   H_ab = max(length, h_ab): the molecular range where the pair resolves it (liquid),
              and never shorter than the pair's own short range.  Vapour–vapour pairs then keep
              a mean-field cohesion over their own neighbourhood (the fixed range alone leaves the
              sparse vapour almost without cohesion, which raises its coexistence density), and a
              vapour particle's cohesive reach into the liquid is half the adaptive one;
    variational: H_a = factor * h_a, a's own (its sums rho~_a, zeta_a; cohesion_variational_pair).
    """
    if mode == LR_VARIATIONAL:
        return factor * h_a
    if mode == LR_ADAPTIVE:
        return factor * 0.5 * (h_a + h_b)
    if mode == LR_HYBRID:
        h_ab = 0.5 * (h_a + h_b)
        return length if length > h_ab else h_ab
    return length


def smoothing_length_from_density(m, rho, eps_k, dim):
    """h = eps_k (m / rho)^(1/d) (docs/model.md §3)."""
    return eps_k * (m / rho) ** (1.0 / dim)


def smoothing_length_newton(h, m, rho, drho_dh, eps_k, dim):
    """One Newton step on g(h) = h - eps_k (m / rho(h))^(1/d) = 0 (Springel & Hernquist 2002).

    The plain update h <- eps_k (m/rho)^(1/d) is a fixed-point map with multiplier
    mu = -(h_f / (d rho)) drho/dh.  For a vapour particle next to the liquid a larger h takes in
    more liquid, drho/dh > 0 and mu < -1: the plain map flips h between two values every step,
    the forces jitter, and the energy error becomes first order in dt.  Newton,
    h - (h - h_f)/(1 - mu), damps that flip (it is the plain map relaxed by 1/(1 - mu)).
    Guards: 1 - mu is kept >= 0.5 (a particle with almost no neighbours has mu -> 1 and no
    fixed point), and h moves by at most a factor 1.5 per call.
    """
    h_f = eps_k * (m / rho) ** (1.0 / dim)
    mu = -(h_f / (dim * rho)) * drho_dh
    gp = 1.0 - mu
    if gp < 0.5:
        gp = 0.5
    h_new = h - (h - h_f) / gp
    if h_new > 1.5 * h:
        h_new = 1.5 * h
    elif h_new < h / 1.5:
        h_new = h / 1.5
    return h_new


def smoothing_omega(h, rho, drho_dh, dim):
    """Omega = 1 + (h / (d rho)) d rho/dh, the grad-h factor of h = eps_k (m/rho)^(1/d)
    (Springel & Hernquist 2002): dh/dx = -(h / (d rho Omega)) d rho/dx at fixed h.  Kept >= 0.5,
    as smoothing_length_newton keeps its 1 - mu: a particle with almost no neighbours has
    Omega -> 0 (rho ~ m W(0, h) ~ h^-d) and no fixed point."""
    mu = -(h / (dim * rho)) * drho_dh
    omega = 1.0 - mu
    return omega if omega > 0.5 else 0.5


def cohesion_grad_h(alpha, factor, zeta, h, rho, drho_dh, dim):
    """The grad-h term of the adaptive cohesion, as an extra p/rho^2 (coffeering's derivation).

    With H_ab = factor (h_a + h_b)/2 the cohesive energy U = -alpha sum_ab m_a m_b W(r_ab, H_ab)
    also changes when h changes.  Its full gradient adds to the pair force on c

        -m_c sum_b m_b (chi_c + chi_b) grad_c W(r_cb, h_cb),
        chi_a = alpha factor zeta_a h_a / (d rho_a Omega_a),  zeta_a = sum_b m_b dW/dH (r_ab, H_ab),

    from dh_a/dx = -(h_a / (d rho_a Omega_a)) d rho_a/dx (h = eps_k (m/rho)^(1/d); Omega_a =
    1 - mu_a, mu_a as in smoothing_length_newton, kept >= 0.5: smoothing_omega).  It acts exactly like a pressure
    term chi = p/rho^2 in the short-range stress, so momentum and the energy identity hold.
    Without it the cohesive force is not the gradient of any energy where h varies (at the
    interface), and a vapour particle's long reach into the liquid pulls the vapour in.
    """
    return alpha * factor * zeta * h / (dim * rho * smoothing_omega(h, rho, drho_dh, dim))


def cohesion_variational_phi(factor, zeta, g, sigma, dsigma_dg, dim):
    """phi_a of the variational adaptive cohesion (cohesion_variational_pair).

    The cohesive energy U = -alpha sum_a m_a rho~_a, rho~_a = sum_b m_b W(r_ab, H_a), with each
    particle's own range H_a = factor g_a and g_a its gather smoothing length, the solution of
    g_a = eps_k (m_a / sigma_a)^(1/d), sigma_a = sum_b m_b W(r_ab, g_a) (Springel & Hernquist
    2002; Price 2012, J Comput Phys 231:759, section 3).  Then g_a is a function of the positions
    alone, dg_a/dx = -(g_a / (d sigma_a Omega_a)) d sigma_a/dx|_g with
    Omega_a = 1 + (g_a / (d sigma_a)) d sigma_a/d g_a, and

        d rho~_a / dx = sum_b m_b [grad_a W(r_ab, H_a) - phi_a grad_a W(r_ab, g_a)] (delta_a - delta_b),
        phi_a = factor zeta_a g_a / (d sigma_a Omega_a),  zeta_a = sum_b m_b dW/dH (r_ab, H_a)

    (sums with the self term).  Unlike cohesion_grad_h, which treats the symmetric pair range
    H_ab of the fluid's own h and so drops d rho_a/d h_b, nothing is approximated: the force is
    the gradient of U to the accuracy to which g_a solves its equation."""
    return factor * zeta * g / (dim * sigma * smoothing_omega(g, sigma, dsigma_dg, dim))


def cohesion_variational_pair(alpha, m_b, s_a, s_b, vx, vy, vz, ex, ey, ez):
    """Acceleration and cohesive energy rate on a from b for the variational adaptive cohesion
    (cohesion_variational_phi): with s_a = dW/dr(r, H_a) - phi_a dW/dr(r, g_a) and s_b the same
    with b's H_b, g_b, phi_b, and e = (x_a - x_b)/r, v = v_a - v_b,

        a  = alpha m_b (s_a + s_b) e            (-grad_a U / m_a; antisymmetric: momentum exact)
        du = -alpha m_b s_a (v . e)             (-alpha d rho~_a/dt, a's own share)

    so sum_a m_a (v_a . a_a + du_a) = 0 pair by pair, as pair_cohesion_rate, to which it reduces
    when H_a = H_b = H and phi = 0.  Returns (ax, ay, az, du)."""
    c = alpha * m_b * (s_a + s_b)
    return c * ex, c * ey, c * ez, -alpha * m_b * s_a * (vx * ex + vy * ey + vz * ez)


def density_gradient_pair(vol_b, drho, gx, gy, gz):
    """One neighbour's share of grad rho_a = sum_b (m_b/rho_b)(rho_b - rho_a) grad_a W; drho = rho_b - rho_a."""
    s = vol_b * drho
    return s * gx, s * gy, s * gz


def laplacian_pair(vol_b, f_a, f_b, x_dot_grad, r2, H2, eps):
    """Brookshaw (1985) Laplacian share 2 (m_b/rho_b)(f_a - f_b) x_ab.grad_a W / (r^2 + eps H^2)."""
    return 2.0 * vol_b * (f_a - f_b) * x_dot_grad / (r2 + eps * H2)


def stress_pressure(rho, T, beta, kbar, chi):
    """S = M / rho^2 for the short-range pressure, M = -p_r I (p_r the repulsive vdW pressure),
    plus the grad-h pressure term chi of the adaptive cohesion (cohesion_grad_h; 0 when not
    used).  The short range's viscous stress acts through viscous_pair."""
    s = -rho * kbar * T / (1.0 - beta * rho) / (rho * rho) - chi
    return (s, s, s, 0.0, 0.0, 0.0)


def stress_pressure_own(rho, T, beta, kbar, omega):
    """The isotropic S = -p_r / (Omega rho^2) of the variational mode's short range, whose density is
    the gather sum rho_a = sum_b m_b W(r_ab, h_a) (Omega: smoothing_omega; pair_pressure_own)."""
    return -kbar * T / (1.0 - beta * rho) / (rho * omega)


def pair_pressure_own(s_a, s_b, m_b, dwa, dwb, vx, vy, vz, ex, ey, ez):
    """Acceleration and energy rate on a from b of the grad-h pressure pair (Springel & Hernquist
    2002; Price 2012 section 3.2), each particle's stress with its own kernel: s = -p_r/(Omega rho^2)
    (stress_pressure_own), dwa = dW/dr(r, h_a), dwb = dW/dr(r, h_b), e = (x_a - x_b)/r,
    v = v_a - v_b:

        a  = m_b (s_a dwa + s_b dwb) e          (antisymmetric: momentum exact)
        du = -m_b s_a dwa (v . e)               (= (p_a/rho_a^2) d rho_a/dt, a's adiabatic law)

    With h_a solving h_a = eps_k (m/rho_a)^(1/d) it is the exact gradient of sum_a m_a e(rho_a) at
    fixed entropy; the energy identity holds pair by pair for any h.  Returns (ax, ay, az, du)."""
    c = m_b * (s_a * dwa + s_b * dwb)
    return c * ex, c * ey, c * ez, -m_b * s_a * dwa * (vx * ex + vy * ey + vz * ez)


def stress_long(rho, grx, gry, grz, lap, K, alpha):
    """C = M_H / rho^2 with M_H = alpha rho^2 I + M_C, and the Korteweg tensor
    M_C = K (rho lap rho + |grad rho|^2 / 2) I - K grad rho (x) grad rho (docs/model.md §3)."""
    inv = 1.0 / (rho * rho)
    iso = alpha + K * (rho * lap + 0.5 * (grx * grx + gry * gry + grz * grz)) * inv
    return (
        iso - K * grx * grx * inv,
        iso - K * gry * gry * inv,
        iso - K * grz * grz * inv,
        -K * grx * gry * inv,
        -K * grx * grz * inv,
        -K * gry * grz * inv,
    )


def pair_stress_rate(Sa, Sb, m_b, vx, vy, vz, gx, gy, gz):
    """Acceleration and energy rate on a from b for stresses S = M/rho^2 (see module doc).

    v = v_a - v_b, g = grad_a W_ab.  Returns (ax, ay, az, du) with
        a  = m_b (S_a + S_b) . g                     (antisymmetric: momentum to round-off)
        du = -m_b v . S_a . g                        (a's own stress: Monaghan 1992)
    The energy rate uses a's own stress, not the pair mean: both conserve the total energy
    exactly with this momentum equation (the difference sums to zero over pairs), but only
    this one gives every particle its own adiabatic law, du_a = (p_a/rho_a^2) d rho_a.  With
    the pair mean, a vapour particle beside the liquid gets half its expansion work from the
    liquid's much smaller p/rho^2, cools below zero and stops the run (tests/test_run.py).
    """
    fx = m_b * (Sa[0] * gx + Sa[3] * gy + Sa[4] * gz)
    fy = m_b * (Sa[3] * gx + Sa[1] * gy + Sa[5] * gz)
    fz = m_b * (Sa[4] * gx + Sa[5] * gy + Sa[2] * gz)
    du = -(vx * fx + vy * fy + vz * fz)
    fx += m_b * (Sb[0] * gx + Sb[3] * gy + Sb[4] * gz)
    fy += m_b * (Sb[3] * gx + Sb[1] * gy + Sb[5] * gz)
    fz += m_b * (Sb[4] * gx + Sb[5] * gy + Sb[2] * gz)
    return fx, fy, fz, du


def pair_cohesion_rate(alpha, m_b, vx, vy, vz, gx, gy, gz):
    """pair_stress_rate for C_a = C_b = alpha I (no Korteweg term): the mean-field attraction
    2 alpha m_b grad_a W(H), the gradient of the pair potential -alpha m_a m_b W(H); the energy
    rate -alpha m_b v . grad W(H) is -alpha d(rho~_a)/dt, so T = (u + alpha rho~)/c_v is
    unchanged by cohesion."""
    s = 2.0 * alpha * m_b
    fx = s * gx
    fy = s * gy
    fz = s * gz
    return fx, fy, fz, -0.5 * (vx * fx + vy * fy + vz * fz)


def heat_flux_cleary(kappa_a, kappa_b, m_b, rho_a, rho_b, T_a, T_b, x_dot_grad, r2, h_ab, eps):
    """Conduction du_a/dt share, Cleary & Monaghan (1999):

        2 kappa_ab m_b (x_ab . grad_a W_ab)(T_a - T_b) / (rho_a rho_b (r^2 + eps h_ab^2))

    with kappa_ab the harmonic mean.  eps (default 0.01) keeps the denominator finite for
    near-coincident particles without changing the flux at normal spacings (r ~ h).
    Antisymmetric in a <-> b, so it conserves energy exactly.
    """
    k_ab = conductivity_harmonic(kappa_a, kappa_b)
    return 2.0 * k_ab * m_b * x_dot_grad * (T_a - T_b) / (rho_a * rho_b * (r2 + eps * h_ab * h_ab))


def step_limit(h, rho, c, eta, kappa, cv, acc, cfl, visc, therm, force, e, dedt, cool):
    """Largest stable step for one particle (docs/model.md §7): acoustic C h/c, viscous
    C rho h^2/eta, thermal C rho c_v h^2/kappa (skipped when therm <= 0), force C sqrt(h/|a|),
    and cooling C e/|de/dt| while de/dt < 0 (skipped when cool <= 0).

    The cooling limit is coffeering's: a liquid particle that leaves the surface expands to
    vapour and, adiabatically, would lose about five times its thermal energy e = c_v T (the
    latent heat of the vdW fluid); conduction must supply it while it expands.  Bounding the
    fraction of e a step may remove keeps T positive through that expansion instead of
    stepping across zero."""
    dt = cfl * h / c
    dv = visc * rho * h * h / eta
    if dv < dt:
        dt = dv
    if therm > 0.0:
        dth = therm * rho * cv * h * h / kappa
        if dth < dt:
            dt = dth
    if acc > 0.0:
        df = force * math.sqrt(h / acc)
        if df < dt:
            dt = df
    if cool > 0.0 and dedt < 0.0:
        dc = cool * e / (-dedt)
        if dc < dt:
            dt = dc
    return dt


def viscous_coefficient(m_b, eta_a, eta_b, rho_a, rho_b, x_dot_grad, r2, h_ab, eps):
    """c = m_b (eta_a + eta_b) F_ab / (2 rho_a rho_b) of viscous_pair: the pair's friction on a per
    unit relative velocity across the pair; along the pair it is (d + 3) c, the pair's largest
    rate (the step limit's, integration.step_limit_particle)."""
    F = -x_dot_grad / (r2 + eps * h_ab * h_ab)
    return m_b * 0.5 * (eta_a + eta_b) * F / (rho_a * rho_b)


def viscous_pair(m_b, eta_a, eta_b, rho_a, rho_b, x_dot_grad, r2, h_ab, eps, dx, dy, dz, vx, vy, vz, dim):
    """Pairwise viscous acceleration on a from b for the stress eta (grad v + grad v^T):

        dv_a/dt = -sum_b m_b (eta_a + eta_b) / (2 rho_a rho_b) F_ab [v_ab + (d + 2) (e_ab . v_ab) e_ab],
        F_ab = -x_ab . grad_a W_ab / (r^2 + eps h^2) >= 0,  e_ab = x_ab / r,

    whose continuum limit is (eta/rho)(lap v + grad div v), the divergence of the study's viscous
    stress (second moments of the kernel: sum_b V_b F v_ab -> -lap v / 2 and
    sum_b V_b F e (e . v_ab) -> -(lap v + 2 grad div v) / (2 (d + 2))); the form of Espanol &
    Revenga (2003) without bulk viscosity.  Returns (ax, ay, az, heat) with heat = -a . v_ab >= 0,
    the pair's dissipation per unit mass of a (the energy the pair's friction turns into heat)."""
    c = viscous_coefficient(m_b, eta_a, eta_b, rho_a, rho_b, x_dot_grad, r2, h_ab, eps)
    return viscous_pair_from(c, r2, dx, dy, dz, vx, vy, vz, dim)


def viscous_pair_from(c, r2, dx, dy, dz, vx, vy, vz, dim):
    """viscous_pair from its coefficient c = viscous_coefficient(...): for a caller that needs c
    itself too (the rates pass sums it for the friction step limit)."""
    ev = (dx * vx + dy * vy + dz * vz) * (dim + 2.0) / r2
    ax = -c * (vx + ev * dx)
    ay = -c * (vy + ev * dy)
    az = -c * (vz + ev * dz)
    return ax, ay, az, -(ax * vx + ay * vy + az * vz)
