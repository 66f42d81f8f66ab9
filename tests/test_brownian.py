"""Brownian motion of point particles: the constants, the exact Ornstein–Uhlenbeck update, the
counter-based random numbers, and the particles' diffusion in a still liquid."""

import math

import numba
import numpy as np
import pytest

from coffeering.physics.compile import compile_physics
from coffeering.physics.particles import (
    K_BOLTZMANN,
    counter_normal_pair,
    counter_uniform,
    drag_response_time,
    ou_noise,
    stokes_einstein,
    thermal_velocity_variance,
)


def test_boltzmann_constant_in_model_units():
    # energy unit m* L*^2 / t*^2 with m* = 1.247e-23 kg, L* = 2.81 nm, t* = 1 ns; T* = 562 K
    e_unit = 1.247e-23 * 2.81e-9**2 / 1e-9**2
    assert K_BOLTZMANN == pytest.approx(1.380649e-23 * 562 / e_unit, rel=1e-15)
    assert 78.7 < K_BOLTZMANN < 78.9  # the 78.8


@pytest.mark.parametrize("T, mu, d, rho_p", [(0.6, 101.0, 0.25, 1.87), (0.7, 10.0, 1.0, 3.0)])
def test_equipartition_times_stokes_time_is_stokes_einstein(T, mu, d, rho_p):
    """Fluctuation–dissipation: (k_B T / m_p) x the Stokes response time = k_B T / (3 pi mu d)."""
    tau = drag_response_time(rho_p, d, 1.0, mu, 0.0)
    assert thermal_velocity_variance(T, rho_p, d) * tau == pytest.approx(stokes_einstein(T, mu, d), rel=1e-13)
    assert stokes_einstein(T, mu, d) == pytest.approx(K_BOLTZMANN * T / (3 * math.pi * mu * d), rel=1e-15)


def covariance(var_v, tau, dt):
    """The covariance matrix of (v, x) that one ou_noise step adds."""
    svv, sxv, sxx = ou_noise(var_v, tau, dt)
    return np.array([[svv * svv, sxv * svv], [sxv * svv, sxv * sxv + sxx * sxx]])


@pytest.mark.parametrize("a", [1e-7, 1e-4, 9.9e-4, 1.01e-3, 0.3, 1.0, 7.0, 300.0])
def test_ou_step_composes_exactly(a):
    """The update is the exact transition of the OU process, so two steps of dt equal one of 2 dt:
    Cov(2dt) = A Cov(dt) A^T + Cov(dt), A = [[mu, 0], [tau (1 - mu), 1]] the deterministic map of
    (v, x).  Holds for any dt / tau (the series branch below 1e-3 included)."""
    var_v, tau = 2.5, 1.3e-4
    dt = a * tau
    mu = math.exp(-a)
    A = np.array([[mu, 0.0], [tau * (1 - mu), 1.0]])
    two = A @ covariance(var_v, tau, dt) @ A.T + covariance(var_v, tau, dt)
    ref = covariance(var_v, tau, 2 * dt)
    assert np.allclose(two, ref, rtol=1e-8, atol=0.0)


def test_ou_limits():
    var_v, tau = 2.0, 1e-3
    D = var_v * tau
    # dt >> tau: velocity fully thermalised, position variance 2 D dt - 3 D tau
    c = covariance(var_v, tau, 1000 * tau)
    assert c[0, 0] == pytest.approx(var_v, rel=1e-12)
    assert c[1, 1] == pytest.approx(2 * D * 1000 * tau - 3 * D * tau, rel=1e-12)
    # dt << tau: velocity variance 2 var_v dt / tau, position variance (2/3) var_v dt^3 / tau
    dt = 1e-6 * tau
    c = covariance(var_v, tau, dt)
    assert c[0, 0] == pytest.approx(2 * var_v * dt / tau, rel=1e-5)
    assert c[1, 1] == pytest.approx(2 / 3 * var_v * dt**3 / tau, rel=1e-5)
    assert ou_noise(0.0, tau, dt) == (0.0, 0.0, 0.0)


def test_counter_numbers_are_the_same_compiled_and_well_distributed():
    phys = compile_physics(numba.njit)
    for args in [(0, 0, 0, 0), (3, 17, 123456, 2), (2**40 + 5, 2**33 + 1, 2**35, 5)]:
        assert phys.counter_uniform(*args) == counter_uniform(*args)
        assert phys.counter_normal_pair(*args) == counter_normal_pair(*args)
    n = 40_000
    z = np.array([counter_normal_pair(7, i, 11, 0) for i in range(n)])  # over particles
    w = np.array([counter_normal_pair(7, 5, s, 0) for s in range(n)])  # over steps
    for x in (z[:, 0], z[:, 1], w[:, 0]):
        assert abs(x.mean()) < 4 / math.sqrt(n)
        assert abs(x.var() - 1) < 4 * math.sqrt(2 / n)
        assert abs(np.mean(((x - x.mean()) / x.std()) ** 4) - 3) < 4 * math.sqrt(96 / n)  # Gaussian kurtosis
    for x, y in ((z[:, 0], z[:, 1]), (z[:-1, 0], z[1:, 0]), (w[:-1, 0], w[1:, 0])):
        assert abs(np.corrcoef(x, y)[0, 1]) < 4 / math.sqrt(n)  # pairs, neighbours, successive steps
    u = np.array([counter_uniform(1, i, 0, 3) for i in range(n)])
    assert 0.0 < u.min() and u.max() < 1.0


def test_particles_diffuse_by_stokes_einstein_in_a_still_liquid():
    """The backend's passes (sampling T and mu at each particle, the OU update): 2D, 20,000
    particles in a frozen liquid at T = 0.6, dt = tau / 4 over 100 tau; MSD within 3 % of the OU
    law at every step, no drift beyond 4 standard errors, <v^2> = k_B T / m_p within 3 %."""
    from coffeering.validation.particles import brownian_run

    r = brownian_run(2, 20_000, 4.0, 400)
    assert r["fluid_temperature_sampled"] == pytest.approx(0.6, rel=1e-12)
    assert r["msd_error_max"] < 0.03
    assert max(abs(x) for x in r["drift_in_standard_errors"]) < 4.0
    assert abs(r["velocity_variance_error"]) < 0.03
    assert r["msd_over_2dDt_end"] == pytest.approx(1 - 1 / 100, abs=0.03)  # 2dD(t - tau) at t = 100 tau
