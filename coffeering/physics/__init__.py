"""The physics of coffeering, written once.

Every model term is a plain Python function of scalars (and small tuples) in one of the
modules listed in :data:`PHYSICS_MODULES`.  Nothing here is decorated: the backends compile
these same functions, ``numba.njit`` for the CPU (:mod:`coffeering.backends.cpu`) and
``numba.cuda.jit(device=True)`` for the GPU, through :func:`coffeering.physics.compile.compile_physics`,
so the two paths cannot drift apart.  The loop shells (which particles meet which) live in the
backends; the formulas live here.

Rules for these modules: only ``math`` and module-level constants, no numpy, no Python objects;
a function may call another physics function by its bare name.
"""

from . import boundary, eos, kernels, pairs, params, particles, transport

PHYSICS_MODULES = (params, kernels, eos, transport, pairs, boundary, particles)

__all__ = ["PHYSICS_MODULES", "boundary", "eos", "kernels", "pairs", "params", "particles", "transport"]
