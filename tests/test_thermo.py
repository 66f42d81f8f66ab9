"""vdW thermodynamics against its formulas: critical point, Maxwell construction, latent heat."""

import math

import numpy as np
import pytest

from coffeering.physics import eos
from coffeering.thermo import STUDY_FLUID, study_fluid

f = STUDY_FLUID


def test_critical_point_formulas():
    a, b, k = 74379.1386, 0.583371015, 32846.97509
    assert f.T_c == pytest.approx(8 * a / (27 * k * b), rel=1e-15)
    assert f.T_c == pytest.approx(1.1501, abs=1e-4)
    assert f.rho_c == pytest.approx(1 / (3 * b), rel=1e-15)
    assert f.rho_c == pytest.approx(0.5714, abs=1e-4)
    assert f.p_c == pytest.approx(a / (27 * b * b), rel=1e-15)
    # the critical point is the inflection: dp/drho = d2p/drho2 = 0
    eps = 1e-5
    d1 = (f.pressure(f.rho_c + eps, f.T_c) - f.pressure(f.rho_c - eps, f.T_c)) / (2 * eps)
    d2 = (f.pressure(f.rho_c + eps, f.T_c) - 2 * f.pressure(f.rho_c, f.T_c) + f.pressure(f.rho_c - eps, f.T_c)) / eps**2
    assert abs(d1) < 1e-4 * f.p_c / f.rho_c
    assert abs(d2) < 1e-2 * f.p_c / f.rho_c**2
    assert f.pressure(f.rho_c, f.T_c) == pytest.approx(f.p_c, rel=1e-12)


def test_study_liquid_density_on_binodal():
    b = f.binodal(0.6)
    assert b.rho_l == pytest.approx(1.3875, abs=1e-4)
    assert b.rho_v < 0.008 * 1.3875 * 2  # the study's 0.008 rho_l vapour is undersaturated
    assert b.rho_v > 0.008 * 1.3875


@pytest.mark.parametrize("tr", np.linspace(0.3, 0.99, 12))
def test_maxwell_construction(tr):
    T = tr * f.T_c
    b = f.binodal(T)
    assert b.rho_v < f.rho_c < b.rho_l
    # equal pressure and equal chemical potential ...
    assert f.pressure(b.rho_l, T) == pytest.approx(b.p_sat, rel=1e-9, abs=1e-9 * f.p_c)
    assert f.pressure(b.rho_v, T) == pytest.approx(b.p_sat, rel=1e-9)
    mu_scale = f.kbar * T
    assert abs(f.chemical_potential(b.rho_l, T) - f.chemical_potential(b.rho_v, T)) < 1e-9 * mu_scale
    # ... is the equal-area rule: integral of p dv between the phases = p_sat (v_v - v_l)
    # (p(v) = kbar T/(v - beta) - alpha/v^2 integrates in closed form)
    vl, vv = 1 / b.rho_l, 1 / b.rho_v
    area = f.kbar * T * math.log((vv - f.beta) / (vl - f.beta)) + f.alpha * (1 / vv - 1 / vl)
    assert area == pytest.approx(b.p_sat * (vv - vl), rel=1e-9)


def test_binodal_approaches_critical_point():
    b = f.binodal(0.999 * f.T_c)
    # vdW near T_c: rho_l - rho_v ~ 4 rho_c sqrt(1 - T/T_c)
    assert (b.rho_l - b.rho_v) / f.rho_c == pytest.approx(4 * math.sqrt(0.001), rel=0.02)


def test_latent_heat_is_enthalpy_difference():
    T = 0.7
    b = f.binodal(T)
    hv = f.internal_energy(b.rho_v, T) + b.p_sat / b.rho_v
    hl = f.internal_energy(b.rho_l, T) + b.p_sat / b.rho_l
    assert b.latent_heat == pytest.approx(hv - hl, rel=1e-12)
    # Clausius–Clapeyron: dp_sat/dT = L / (T (v_v - v_l))
    dT = 1e-4
    dp = (f.binodal(T + dT).p_sat - f.binodal(T - dT).p_sat) / (2 * dT)
    assert dp == pytest.approx(b.latent_heat / (T * (1 / b.rho_v - 1 / b.rho_l)), rel=1e-5)


def test_sound_speed_is_isentropic_derivative():
    fl = study_fluid(3)
    rho, T = 1.3875, 0.6
    # along an isentrope: c_v dT = p_r / rho^2 drho  (T (1/rho - beta)^(kbar/c_v) constant)
    s = lambda r: T * ((1 / rho - fl.beta) / (1 / r - fl.beta)) ** (fl.kbar / fl.cv)  # noqa: E731
    eps = 1e-6
    dp = (fl.pressure(rho + eps, s(rho + eps)) - fl.pressure(rho - eps, s(rho - eps))) / (2 * eps)
    assert fl.sound_speed(rho, T) == pytest.approx(math.sqrt(dp), rel=1e-6)
    assert fl.sound_speed_isothermal(rho, T) == pytest.approx(580, abs=1)
    # the step-limit bound is never below the true adiabatic speed
    assert eos.vdw_sound_speed_bound(rho, T, fl.beta, fl.kbar, fl.cv) >= fl.sound_speed(rho, T)


def test_device_eos_matches_host():
    for rho, T in ((1.3875, 0.6), (0.0159, 0.6), (0.5, 1.0)):
        assert eos.vdw_pressure(rho, T, f.alpha, f.beta, f.kbar) == pytest.approx(f.pressure(rho, T), rel=1e-14)
        u = f.internal_energy(rho, T)
        assert eos.vdw_temperature(u, rho, f.alpha, f.cv) == pytest.approx(T, rel=1e-12)


def test_supercritical_is_rejected():
    with pytest.raises(ValueError):
        f.binodal(1.2)
