"""Backends, chosen in one place (docs/architecture.md).  Every backend offers the same entry points
(backends.base.Backend): ``cpu`` (numba ``njit(parallel=True)``) and ``cuda`` (numba.cuda, the
state resident on the GPU)."""

from __future__ import annotations

from ..errors import ConfigError

BACKENDS = ("cpu", "cuda")
PRECISIONS = ("float64", "float32")


def check_threads(threads: int | None, label: str = "threads") -> None:
    """A thread count numba can run here (1 .. the cores it sees), or a one-line ConfigError."""
    if threads is None:
        return
    import numba

    if not 1 <= int(threads) <= numba.config.NUMBA_NUM_THREADS:
        raise ConfigError(
            f"{label}: {threads} is not between 1 and the {numba.config.NUMBA_NUM_THREADS} cores numba can use here"
        )


def cuda_status(allow_simulator: bool = False) -> tuple[bool, str]:
    """(True, the GPU's name) when the cuda backend can run here, else (False, why not).  The
    Numba CUDA simulator (NUMBA_ENABLE_CUDASIM=1) counts only when ``allow_simulator`` (tests)."""
    import os

    if os.environ.get("NUMBA_ENABLE_CUDASIM") == "1":
        if allow_simulator:
            return True, "the Numba CUDA simulator"
        return False, "NUMBA_ENABLE_CUDASIM is set (the simulator is for tests)"
    try:
        from .cuda import usable
    except Exception as exc:  # numba-cuda missing or broken
        return False, f"numba.cuda cannot be imported ({exc}; pip install 'coffeering[cuda]')"
    return usable()


def resolve_backend(name: str, allow_simulator: bool = False) -> tuple[str, str]:
    """(the backend to run, why): ``auto`` is cuda when a usable GPU is present, else cpu; ``cuda``
    with no usable GPU is a one-line ConfigError."""
    if name not in ("auto", *BACKENDS):
        raise ConfigError(f"numerics.backend: unknown backend '{name}' (known: auto, {', '.join(BACKENDS)})")
    if name == "cpu":
        return "cpu", "asked for"
    ok, why = cuda_status(allow_simulator)
    if name == "cuda":
        if not ok:
            raise ConfigError(f"backend cuda: no usable GPU: {why}")
        return "cuda", f"asked for; {why}"
    return ("cuda", f"auto: {why}") if ok else ("cpu", f"auto: no usable GPU ({why})")


def check_backend(name: str, precision: str = "float64") -> None:
    """A one-line ConfigError unless backend ``name`` can run here (checked before a run starts)."""
    if precision not in PRECISIONS:
        raise ConfigError(f"numerics.precision: '{precision}' is not one of {', '.join(PRECISIONS)}")
    resolve_backend(name)


def select_backend(
    name: str,
    domain,
    par,
    dim: int,
    eps_k: float,
    threads: int | None = None,
    precision: str = "float64",
    strategy: str = "gather",
    allow_simulator: bool = False,
):
    """The backend object a Simulation runs on (``auto``: cuda when a GPU is usable)."""
    chosen, why = resolve_backend(name, allow_simulator)
    check_threads(threads)
    if chosen == "cuda":
        from .cuda import CUDABackend

        be = CUDABackend(domain, par, dim, eps_k, precision=precision, strategy=strategy)
    else:
        from .cpu import CPUBackend

        be = CPUBackend(domain, par, dim, eps_k, threads=threads, precision=precision)
    be.chosen_because = why
    return be
