"""Liquid–vapour coexistence of an isothermal film (a CI-sized slice of `validate coexistence`).

At T = 0.6, the study's temperature, the default (fixed-range) film reaches the Maxwell binodal
within the validation's targets: 2 % for the liquid, 10 % for the vapour.  At 0.7 and 0.8 the
vapour does not yet (the sparse vapour lacks its own mean-field cohesion; numbers in the closing
note of the fluid-core issue and in `coffeering validate coexistence`).
"""

from coffeering.validation.fluid import run_slab


def test_film_at_T06_coexists_at_the_binodal():
    p, (d, rho) = run_slab(0.6, 2, 0.5, 3000, mode="fixed")
    assert abs(p["err_l"]) < 0.02
    assert abs(p["err_v"]) < 0.10
    # the film is still a film: a dense core and a dilute far field
    assert rho.max() > 0.9 * p["rho_l_ref"] and rho.min() < 3 * p["rho_v_ref"]
