"""Backends, chosen in one place (DESIGN.md).  Every backend offers the same entry points:
``sort``, ``density``, ``temperature``, ``rates``, ``kick``, ``predict``, ``drift``,
``step_limits``, ``check_reach``."""

from __future__ import annotations

from ..errors import ConfigError

BACKENDS = ("cpu",)


def select_backend(name: str, domain, par, dim: int, eps_k: float, threads: int | None = None):
    """``auto`` picks the best usable backend (the CPU until the GPU backend lands)."""
    if name in ("auto", "cpu"):
        from .cpu import CPUBackend

        return CPUBackend(domain, par, dim, eps_k, threads=threads)
    raise ConfigError(f"numerics.backend: unknown backend '{name}' (known: auto, {', '.join(BACKENDS)})")
