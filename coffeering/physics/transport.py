"""Phase-dependent transport coefficients (docs/model.md §2, a choice the study left open).

Viscosity and conductivity are linear in density between their vapour value (at rho_v_ref)
and their liquid value (at rho_l_ref), clipped at both ends, so that a particle in the
interface carries intermediate values and no particle ever gets a coefficient outside the
two phases' range.
"""


def phase_fraction(rho, rho_v_ref, rho_l_ref):
    """Liquid fraction (rho - rho_v)/(rho_l - rho_v), clipped to [0, 1]."""
    s = (rho - rho_v_ref) / (rho_l_ref - rho_v_ref)
    if s < 0.0:
        return 0.0
    if s > 1.0:
        return 1.0
    return s


def blend_phase(rho, value_v, value_l, rho_v_ref, rho_l_ref):
    """value_v + (value_l - value_v) * phase_fraction(rho)."""
    return value_v + (value_l - value_v) * phase_fraction(rho, rho_v_ref, rho_l_ref)


def conductivity_harmonic(kappa_a, kappa_b):
    """kappa_ab = 2 kappa_a kappa_b / (kappa_a + kappa_b) (Cleary & Monaghan 1999)."""
    return 2.0 * kappa_a * kappa_b / (kappa_a + kappa_b)
