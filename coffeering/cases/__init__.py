"""Case builders, registered by name (docs/architecture.md): each turns a validated Case into an initial
State, its Domain and a dictionary of derived facts (actual densities, spacings, counts)."""

from . import (
    fluid_cases,  # noqa: F401  (registers slab and drop)
    wall_cases,  # noqa: F401  (registers droplet_on_wall)
)
from .base import CASES, Built, Domain, build_case, register_case

__all__ = ["CASES", "Built", "Domain", "build_case", "register_case"]
