"""Backends, chosen in one place (DESIGN.md).  Every backend offers the same entry points:
``sort``, ``density``, ``temperature``, ``rates``, ``kick``, ``predict``, ``drift``,
``step_limits``, ``check_reach``."""

from __future__ import annotations

from ..errors import ConfigError

BACKENDS = ("cpu",)


def check_threads(threads: int | None, label: str = "threads") -> None:
    """A thread count numba can run here (1 .. the cores it sees), or a one-line ConfigError."""
    if threads is None:
        return
    import numba

    if not 1 <= int(threads) <= numba.config.NUMBA_NUM_THREADS:
        raise ConfigError(f"{label}: {threads} is not between 1 and the {numba.config.NUMBA_NUM_THREADS} "
                          f"cores numba can use here")


def select_backend(name: str, domain, par, dim: int, eps_k: float, threads: int | None = None):
    """``auto`` picks the best usable backend (the CPU until the GPU backend lands)."""
    if name in ("auto", "cpu"):
        from .cpu import CPUBackend

        check_threads(threads)

        return CPUBackend(domain, par, dim, eps_k, threads=threads)
    raise ConfigError(f"numerics.backend: unknown backend '{name}' (known: auto, {', '.join(BACKENDS)})")
