"""Case builders, registered by name (docs/design.md): each turns a validated Case into an initial
State, its Domain and a dictionary of derived facts (actual densities, spacings, counts)."""

from .base import CASES, Built, Domain, build_case, register_case
from . import fluid_cases  # noqa: F401  (registers slab and drop)
from . import wall_cases  # noqa: F401  (registers droplet_on_wall)

__all__ = ["CASES", "Built", "Domain", "build_case", "register_case"]
