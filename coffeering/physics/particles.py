"""Point particles (nano-particles, one-way coupled; docs/model.md §5, the study's eqs. 17-20).

    dV_p/dt = (3/8)(rho_f / rho_p)(C_D / r_p) |U - V_p| (U - V_p) + g,
    Re_p    = rho_f D_p |U - V_p| / mu_f,
    C_D     = 24 / Re_p                              Re_p < 1
              24 / Re_p (1 + 0.15 Re_p^0.687)        1 <= Re_p < 1000     (Schiller & Naumann 1933)
              0.44                                   Re_p >= 1000

with U, rho_f, mu_f the fluid's velocity, density and viscosity at the particle.  Written as a
relaxation dV_p/dt = (U - V_p) / tau + g, the response time is

    tau = 4 rho_p D_p^2 / (3 mu_f C_D Re_p)  ( = rho_p D_p^2 / (18 mu_f), the Stokes time, for Re_p < 1).

The update holds U, g and tau over the step and integrates exactly (the exponential relaxation),
so it is stable and exact for Stokes drag whatever tau / dt is: a nano-particle's tau can be
orders of magnitude below the fluid's step.
"""

import math


def drag_coefficient_schiller_naumann(re):
    """C_D(Re_p) of Schiller & Naumann (1933), with Stokes' 24/Re below Re = 1 and 0.44 above 1000."""
    if re < 1.0:
        return 24.0 / re
    if re < 1000.0:
        return 24.0 / re * (1.0 + 0.15 * re**0.687)
    return 0.44


def drag_response_time(rho_p, d_p, rho_f, mu_f, slip):
    """tau of dV/dt = (U - V)/tau for the drag law above; slip = |U - V_p|.

    tau = 4 rho_p D_p^2 / (3 mu_f C_D Re_p); for Re_p < 1 (and at zero slip, its limit) C_D Re_p = 24,
    the Stokes time rho_p D_p^2 / (18 mu_f)."""
    re = rho_f * d_p * slip / mu_f
    if re < 1.0:
        cd_re = 24.0
    else:
        cd_re = drag_coefficient_schiller_naumann(re) * re
    return 4.0 * rho_p * d_p * d_p / (3.0 * mu_f * cd_re)


def relax_exact(v, u, g, tau, dt):
    """One component over a step with U, g, tau held: the exact solution of dv/dt = (u - v)/tau + g.

    Returns (v_new, displacement).  With w = u + g tau the terminal velocity,
        v(dt) = w + (v - w) e^(-dt/tau),   x(dt) - x = w dt + (v - w) tau (1 - e^(-dt/tau)).
    For dt/tau -> 0 it is the explicit update; for dt/tau -> infinity v -> w without overshoot.
    """
    w = u + g * tau
    a = dt / tau
    if a > 700.0:
        return w, w * dt + (v - w) * tau
    e = math.exp(-a)
    one_minus = -math.expm1(-a)
    return w + (v - w) * e, w * dt + (v - w) * tau * one_minus


def surface_return(rho, rho_mid, gx, gy, gz, reach):
    """Displacement that puts a point particle the liquid holds back on the liquid's surface.

    The surface is the level set rho = rho_mid of the fluid's density; one Newton step along the
    density gradient g from where the particle sampled rho < rho_mid,

        s = (rho_mid - rho) g / |g|^2,

    reaches it to first order (the interface is a few spacings thick, so the step is a fraction
    of one, and a particle crosses it by a small fraction of a spacing per step).  Returns (ok, sx,
    sy, sz); ok is False where there is no surface within ``reach`` (no gradient, or a step longer
    than reach): the liquid around the particle has gone.  With reach one smoothing length, a lone
    vapour particle's density bump (peak m W(0, h), below the phases' mid density) is not taken
    for a surface: its step is about two smoothing lengths.
    The capture model is coffeering's (the study moved point particles by drag alone; docs/model.md §5): a
    nano-particle at a liquid surface is held by capillarity, whose energy (~gamma pi r^2) exceeds
    the drag's work by orders of magnitude, so the receding surface carries it along."""
    g2 = gx * gx + gy * gy + gz * gz
    if g2 <= 0.0:
        return False, 0.0, 0.0, 0.0
    c = (rho_mid - rho) / g2
    sx = c * gx
    sy = c * gy
    sz = c * gz
    if sx * sx + sy * sy + sz * sz > reach * reach:
        return False, 0.0, 0.0, 0.0
    return True, sx, sy, sz


# ---- Brownian motion -------------------------------------------------------------------------
#: Boltzmann's constant in the model's units (length 2.81 nm, time 1 ns, mass 1.247e-23 kg,
#: temperature 562 K, so energy m* L*^2 / t*^2 = 9.85e-23 J; docs/user-guide.md, "Case files"): about 78.8
K_BOLTZMANN = 1.380649e-23 * 562.0 / (1.247e-23 * (2.81e-9) ** 2 / (1e-9) ** 2)


def stokes_einstein(temperature, mu_f, d_p):
    """Stokes–Einstein diffusivity of a sphere of diameter d_p in a fluid of viscosity mu_f at
    temperature T: D = k_B T / (3 pi mu_f d_p).  (A point particle is a sphere in 2D cases too.)"""
    return K_BOLTZMANN * temperature / (3.0 * math.pi * mu_f * d_p)


def thermal_velocity_variance(temperature, rho_p, d_p):
    """Equipartition: each velocity component of a free sphere of mass m_p = rho_p pi d_p^3 / 6
    has variance k_B T / m_p.  With the Stokes response time tau = rho_p d_p^2 / (18 mu_f) this is
    D / tau, D the Stokes–Einstein diffusivity (fluctuation–dissipation)."""
    return K_BOLTZMANN * temperature / (rho_p * math.pi * d_p * d_p * d_p / 6.0)


def ou_noise(var_v, tau, dt):
    """Amplitudes of the exact Ornstein–Uhlenbeck update (Gillespie 1996, Phys Rev E 54:2084,
    eqs. 2.26-2.27) of a particle under dv = (w - v)/tau dt + sqrt(2 var_v / tau) dW, dx = v dt,
    over a step dt with w and tau held: the deterministic part is relax_exact; the random part is

        v += s_vv n1,     x += s_xv n1 + s_xx n2,      n1, n2 independent standard normals,

    with, mu = e^(-dt/tau),
        s_vv^2            = var_v (1 - mu^2)                      (velocity variance)
        s_xv s_vv         = var_v tau (1 - mu)^2                  (position–velocity covariance)
        s_xv^2 + s_xx^2   = var_v tau^2 [2 dt/tau - (1 - mu)(3 - mu)]   (position variance).
    Exact for any dt/tau: for dt >> tau the position variance tends to 2 D dt - 3 D tau with
    D = var_v tau; for dt << tau to (2/3) var_v dt^3 / tau (series used below a = 1e-3, where the
    closed form loses its digits to cancellation).  Returns (s_vv, s_xv, s_xx)."""
    if var_v <= 0.0 or tau <= 0.0:
        return 0.0, 0.0, 0.0
    a = dt / tau
    if a > 700.0:
        e1 = 1.0
    else:
        e1 = -math.expm1(-a)  # 1 - mu
    if a < 1e-3:
        # 2a - (1 - mu)(3 - mu) = 2a^3/3 - a^4/2 + 7a^5/30 - a^6/12 + ...: truncated at a^6 the
        # relative error is below a^3 / 2 (5e-10 at a = 1e-3)
        fx = a * a * a * (2.0 / 3.0 - a * (0.5 - a * (7.0 / 30.0 - a / 12.0)))
    else:
        fx = 2.0 * a - e1 * (2.0 + e1)
    var_vv = var_v * e1 * (2.0 - e1)  # 1 - mu^2 = e1 (2 - e1)
    cov = var_v * tau * e1 * e1
    var_xx = var_v * tau * tau * fx
    s_vv = math.sqrt(var_vv)
    s_xv = cov / s_vv if s_vv > 0.0 else 0.0
    rest = var_xx - s_xv * s_xv
    s_xx = math.sqrt(rest) if rest > 0.0 else 0.0
    return s_vv, s_xv, s_xx


def _mul32(x, c):
    """(x * c) mod 2^32 for x, c < 2^32, in products below 2^48: the same integers in plain
    Python, numba's int64 and CUDA (no overflow anywhere)."""
    lo = x & 0xFFFF
    hi = x >> 16
    return (lo * c + (((hi * c) & 0xFFFF) << 16)) & 0xFFFFFFFF


def hash32(x):
    """A 32-bit integer hash with full avalanche (C. Wellons' 'lowbias32', 2018)."""
    x &= 0xFFFFFFFF
    x ^= x >> 16
    x = _mul32(x, 0x7FEB352D)
    x ^= x >> 15
    x = _mul32(x, 0x846CA68B)
    x ^= x >> 16
    return x


def counter_uniform(seed, pid, step, k):
    """A uniform number in (0, 1) that depends only on (seed, particle id, step, draw k):
    counter-based, so no generator state is kept or checkpointed, every particle draws
    independently of the order the backend visits them in, and a resumed run draws the same
    numbers.  The four counters are folded in one after another through hash32."""
    h = hash32(seed & 0xFFFFFFFF)
    h = hash32(h ^ ((seed >> 32) & 0xFFFFFFFF))
    h = hash32(h ^ (pid & 0xFFFFFFFF))
    h = hash32(h ^ ((pid >> 32) & 0xFFFFFFFF))
    h = hash32(h ^ (step & 0xFFFFFFFF))
    h = hash32(h ^ ((step >> 32) & 0xFFFFFFFF))
    h = hash32(h ^ (k & 0xFFFFFFFF))
    return (h + 0.5) * 2.3283064365386963e-10  # 2^-32


def counter_normal_pair(seed, pid, step, k):
    """Two independent standard normal numbers (Box–Muller) from draws 2k and 2k + 1 of
    counter_uniform."""
    u1 = counter_uniform(seed, pid, step, 2 * k)
    u2 = counter_uniform(seed, pid, step, 2 * k + 1)
    r = math.sqrt(-2.0 * math.log(u1))
    return r * math.cos(2.0 * math.pi * u2), r * math.sin(2.0 * math.pi * u2)
