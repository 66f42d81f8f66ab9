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


def check_backend(name: str) -> None:
    """A one-line ConfigError unless backend ``name`` can run here (checked before a run starts)."""
    if name in ("auto", "cpu"):
        return
    if name != "cuda":
        raise ConfigError(f"numerics.backend: unknown backend '{name}' (known: auto, {', '.join(BACKENDS)}, cuda)")
    import os

    why = "NUMBA_ENABLE_CUDASIM is set (the simulator is for tests)" if os.environ.get("NUMBA_ENABLE_CUDASIM") else None
    if why is None:
        try:
            from .cuda import usable
        except Exception as exc:  # numba-cuda missing or broken
            ok, why = False, f"numba.cuda cannot be imported ({exc}; pip install 'coffeering[cuda]')"
        else:
            ok, why = usable()
        if ok:
            why = None
    if why is not None:
        raise ConfigError(f"backend cuda: no usable GPU: {why}")
    raise ConfigError("backend cuda: the CUDA backend cannot run a step yet (its density, rates and integration "
                      "kernels exist, not the sort, the other passes or device-resident state; issue 5); use "
                      "--backend cpu")


def select_backend(name: str, domain, par, dim: int, eps_k: float, threads: int | None = None):
    """``auto`` picks the best usable backend: the CPU until the CUDA backend is complete (issue 5:
    backends/cuda.py holds its first kernels, checked against the CPU, but cannot run a step)."""
    check_backend(name)
    from .cpu import CPUBackend

    check_threads(threads)
    return CPUBackend(domain, par, dim, eps_k, threads=threads)
