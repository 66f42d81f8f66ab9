"""coffeering: SPH simulation of evaporating van der Waals droplets carrying particles."""

__version__ = "0.1.0"
