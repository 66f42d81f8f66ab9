"""Compile the plain physics functions for one backend.

``compile_physics(jit)`` returns a module object whose attributes are the functions of
:data:`coffeering.physics.PHYSICS_MODULES` compiled with ``jit`` (``numba.njit`` on the CPU,
``numba.cuda.jit(device=True, inline=True)`` on the GPU).  Each compiled function sees the
compiled versions of its siblings under their bare names, so ``pairs.heat_flux_cleary`` may
call ``kernels.kernel_hyperbolic_w`` and the call is resolved inside the backend.  Loop shells
use the result as ``phys.kernel_hyperbolic_w(...)``: numba resolves attributes of a module
global at compile time.

The functions are rebuilt with ``types.FunctionType`` over a shared globals dictionary; the
source modules stay plain Python, importable and testable without numba.
"""

from __future__ import annotations

import inspect
import types


def inline(f):
    """Mark a pass helper for numba IR inlining on the CPU (``compile_physics``'s ``inline_jit``):
    the small helpers of the innermost loops.  Returns ``f`` itself, still a plain function.

    Not for a function that writes to arrays it takes inside a tuple and that a ``prange`` loop
    calls directly: numba 0.68 inlines it so that the writes are lost (a two-array reproducer:
    ``x, y = arrays; x[a] = 1.0`` inlined into ``for a in prange(n)`` leaves x unchanged), which
    is why passes.state_update_particle, which takes the STATE bundle, is compiled on its own."""
    f._coffeering_inline = True
    return f


def physics_functions(extra=()) -> dict:
    """name -> plain function, over every physics module and the ``extra`` modules (the pass
    bodies of coffeering.backends.passes); names must be unique."""
    from . import PHYSICS_MODULES

    out: dict = {}
    for mod in (*PHYSICS_MODULES, *extra):
        for name, obj in vars(mod).items():
            if inspect.isfunction(obj) and obj.__module__ == mod.__name__:
                if name in out:
                    raise RuntimeError(f"physics function {name} is defined twice")
                out[name] = obj
    return out


def compile_physics(jit, name: str = "compiled", extra=(), inline_jit=None) -> types.ModuleType:
    """The physics (and the ``extra`` modules written under the same rules) compiled with ``jit``,
    as one namespace.  Functions marked with :func:`inline` are compiled with ``inline_jit``
    when given (the CPU: numba IR inlining of the neighbour-search helpers in the innermost
    loops, measured 10-20 % on the density pass; inlining everything doubled the start-up
    compile time)."""
    from . import PHYSICS_MODULES

    shared: dict = {}
    for mod in (*PHYSICS_MODULES, *extra):  # constants and imports (math) of every module
        shared.update({k: v for k, v in vars(mod).items() if not k.startswith("__")})
    shared["__builtins__"] = __builtins__
    module = types.ModuleType(f"coffeering.physics.{name}")
    functions = physics_functions(extra)
    inline_names = {n for n, f in functions.items() if getattr(f, "_coffeering_inline", False)}
    for fname, f in functions.items():
        g = types.FunctionType(f.__code__, shared, fname, f.__defaults__, f.__closure__)
        g.__doc__ = f.__doc__
        g.__module__ = f.__module__
        g.__qualname__ = f.__qualname__
        compiled = (inline_jit if (inline_jit is not None and fname in inline_names) else jit)(g)
        shared[fname] = compiled
        setattr(module, fname, compiled)
    for k, v in shared.items():  # constants too, so shells can read e.g. phys.LR_FIXED
        if not hasattr(module, k) and not k.startswith("__") and not isinstance(v, types.ModuleType):
            setattr(module, k, v)
    return module
