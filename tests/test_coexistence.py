"""Liquid–vapour coexistence of an isothermal film (a CI-sized slice of `validate coexistence`).

The validation's targets are 2 % (liquid) and 10 % (vapour) from the Maxwell binodal.  The
liquid meets its target; the vapour does not yet (the default long-range mode gives +12 % at
T = 0.6 and +13 % at T = 0.7 in 3,000 steps, see the closing note of the fluid-core issue).
This test holds the liquid to the target and the vapour to the measured state, so that a
change that moves coexistence further from the binodal fails here.
"""

from coffeering.validation.fluid import run_slab


def test_film_at_T07_coexists_near_the_binodal():
    p, (d, rho) = run_slab(0.7, 2, 0.5, 2000)
    assert abs(p["err_l"]) < 0.02
    assert abs(p["err_v"]) < 0.25
    # the film is still a film: a dense core and a dilute far field
    assert rho.max() > 0.9 * p["rho_l_ref"] and rho.min() < 3 * p["rho_v_ref"]
