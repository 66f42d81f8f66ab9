"""Errors a user can act on.  The CLI prints them as one line and exits with code 2."""


class CoffeeringError(Exception):
    """Base of every error that is the user's input or the run's physics, not a bug."""


class ConfigError(CoffeeringError):
    """A case file that is missing, malformed or invalid (names the file and the field)."""


class SimulationError(CoffeeringError):
    """A run that cannot go on (non-finite values, a reach larger than the box, ...)."""


class RunFailed(SimulationError):
    """A run that started and then failed in its time loop (the CLI exits 3: not the input's
    fault as far as it can tell; the run file keeps its last good snapshot)."""
