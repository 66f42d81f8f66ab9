"""CUDA backend (issue 5, in progress): one thread per particle over the same pass bodies as the
CPU (backends/passes.py) and the same physics, compiled with ``numba.cuda.jit(device=True)``.

What exists: the device build of the physics and pass bodies, kernels for the density pass, the
rates pass, the state update, the kicks, the drift and the step limit, and host helpers that run them on arrays
(:func:`density_on_device`, :func:`launch`), checked against the CPU passes under
the Numba CUDA simulator (tests/test_cuda_parity.py) and compiled to PTX without a GPU
(tests/test_cuda_ptx.py).  What does not exist yet: the other passes as kernels, the device cell
sort, device-resident state, the rigid-body and point-particle stages, and so a ``cuda`` backend
a run can select (:func:`coffeering.backends.select_backend` says so).

Nothing physical is written here: the kernels are loop shells.
"""

from __future__ import annotations

import numpy as np
from numba import cuda

from ..physics.compile import compile_physics
from . import passes

THREADS = 128  # threads per block of the per-particle kernels
#: per-thread scratch of the neighbour search: cells per axis within a particle's reach
#: (check_scratch tells the host when a case needs more)
AXIS_CELLS = 64

#: the physics and the pass bodies compiled as CUDA device functions.  Kernels below are plain
#: module-level functions (the simulator swaps the module globals they name) wrapped by cuda.jit
#: on first use, or compiled to PTX by the compile check.
dev = compile_physics(cuda.jit(device=True, inline=True), "cuda", extra=(passes,))
_kernels: dict = {}


def usable() -> tuple[bool, str]:
    """(True, device name) when numba sees a CUDA GPU it can use, else (False, why not)."""
    try:
        if not cuda.is_available():
            return False, "numba.cuda.is_available() is False (no GPU or no CUDA driver)"
        return True, str(cuda.get_current_device().name)
    except Exception as exc:  # a driver that fails on first contact
        return False, f"the CUDA driver failed: {exc}"


def density_kernel(a0, a1, pos, h, m, kind, rho, rho_lr, drho_dh, zeta, par, pairs, dim, lo, length, periodic, csize,
                   ncell, cell_start, hmax, hmax_all, lb0, lb1, lb2):
    """The density pass, one thread per particle (passes.density_particle)."""
    a = a0 + cuda.grid(1)
    if a < a1:
        axt = cuda.local.array((3, AXIS_CELLS), np.int64)
        axg = cuda.local.array((3, AXIS_CELLS), np.float64)
        s, sl, sh, sz, cnt = dev.density_particle(a, pos, h, m, kind, par, dim, lo, length, periodic, csize, ncell,
                                                  cell_start, hmax, hmax_all, lb0, lb1, lb2, axt, axg)
        rho[a] = s
        rho_lr[a] = sl
        drho_dh[a] = sh
        zeta[a] = sz
        pairs[a] = cnt


def state_update_kernel(a0, a1, rho, rho_lr, drho_dh, e, u, T, h, m, par, dim, eps_k, update_h):
    a = a0 + cuda.grid(1)
    if a < a1:
        dev.state_update_particle(a, rho, rho_lr, drho_dh, e, u, T, h, m, par, dim, eps_k, update_h)


def kick_kernel(a0, a1, vel, acc, e, dedt, dt, dim, with_e):
    a = a0 + cuda.grid(1)
    if a < a1:
        dev.kick_particle(a, vel, acc, e, dedt, dt, dim, with_e)


def predict_kernel(a0, a1, vel, acc, e, dedt, dt, dim, vel_out, e_out):
    a = a0 + cuda.grid(1)
    if a < a1:
        dev.predict_particle(a, vel, acc, e, dedt, dt, dim, vel_out, e_out)


def drift_kernel(a0, a1, pos, vel, dt, dim, lo, length, periodic):
    a = a0 + cuda.grid(1)
    if a < a1:
        dev.drift_particle(a, pos, vel, dt, dim, lo, length, periodic)


def step_limit_kernel(a0, a1, h, rho, T, vel, acc, pos, e, dedt, par, cfl, visc, therm, force, cool, dt_out):
    a = a0 + cuda.grid(1)
    if a < a1:
        dt_out[a] = dev.step_limit_particle(a, h, rho, T, vel, acc, pos, e, dedt, par, cfl, visc, therm, force, cool)


def rates_kernel(a0, a1, pos, vel, h, m, kind, rho, T, chi, par, S, C, acc, dedt, dudt, q_wall, p_wall, p_top, p_solid,
                 pairs, dim, lo, length, periodic, csize, ncell, cell_start, hmax, hmax_all, korteweg, l1, l2, e0,
                 conduction, grad_h, body, bX, bR, depth):
    """The rates pass, one thread per particle (passes.rates_particle)."""
    a = a0 + cuda.grid(1)
    if a < a1:
        axt = cuda.local.array((3, AXIS_CELLS), np.int64)
        axg = cuda.local.array((3, AXIS_CELLS), np.float64)
        dev.rates_particle(a, (pos, vel, h, m, kind, rho, T, chi, S, C),
                           (acc, dedt, dudt, q_wall, p_wall, p_top, p_solid, pairs),
                           (lo, length, periodic, csize, ncell, cell_start, hmax), (body, bX, bR, depth), par, dim,
                           hmax_all, l1, l2, e0, korteweg, conduction, grad_h, axt, axg)


KERNELS = {"density": density_kernel, "rates": rates_kernel, "state_update": state_update_kernel, "kick": kick_kernel,
           "predict": predict_kernel, "drift": drift_kernel, "step_limit": step_limit_kernel}

_V = "float64[::1]"
_M = "float64[:, ::1]"
#: numba signatures of the kernels (the PTX compile check compiles each with these)
SIGNATURES = {
    "state_update": f"void(int64, int64, {_V}, {_V}, {_V}, {_V}, {_V}, {_V}, {_V}, {_V}, {_V}, int64, float64, boolean)",
    "kick": f"void(int64, int64, {_M}, {_M}, {_V}, {_V}, float64, int64, boolean)",
    "predict": f"void(int64, int64, {_M}, {_M}, {_V}, {_V}, float64, int64, {_M}, {_V})",
    "drift": f"void(int64, int64, {_M}, {_M}, float64, int64, {_V}, {_V}, boolean[::1])",
    "rates": f"void(int64, int64, {_M}, {_M}, {_V}, {_V}, int32[::1], {_V}, {_V}, {_V}, {_V}, {_M}, {_M}, {_M}, {_V}, {_V}, "
             f"{_V}, {_V}, {_V}, {_V}, int64[::1], int64, {_V}, {_V}, boolean[::1], {_V}, int64[::1], int64[::1], "
             f"{_V}, float64, boolean, float64, float64, float64, boolean, boolean, int64[::1], {_M}, {_V}, {_V})",
    "step_limit": f"void(int64, int64, {_V}, {_V}, {_V}, {_M}, {_M}, {_M}, {_V}, {_V}, {_V}, float64, float64, float64, "
                  f"float64, float64, {_V})",
}


def check_scratch(ncell, csize, periodic, reach: float) -> None:
    """The per-axis cell lists of every particle fit the kernels' scratch (AXIS_CELLS), or a
    one-line SimulationError (a case whose vapour reach spans more cells than that)."""
    from ..errors import SimulationError

    for d in range(3):
        need = min(int(ncell[d]), 2 * (int(reach / csize[d]) + 1) + 1)
        if need > AXIS_CELLS:
            raise SimulationError(f"cuda backend: a reach of {reach:.3g} spans {need} cells along axis {'xyz'[d]}, "
                                  f"more than the kernels' scratch holds ({AXIS_CELLS})")


def kernel(name: str):
    """Kernel ``name`` wrapped by cuda.jit (once)."""
    if name not in _kernels:
        _kernels[name] = cuda.jit(KERNELS[name])
    return _kernels[name]


def launch(name: str, a0: int, a1: int, *args) -> None:
    """Run kernel ``name`` over particles [a0, a1) on host arguments: every numpy array is copied
    to the device and back into itself afterwards (so in-place updates land on the host arrays).
    A test and parity helper: a run keeps its state on the device."""
    dargs = [cuda.to_device(np.ascontiguousarray(a)) if isinstance(a, np.ndarray) else a for a in args]
    blocks = max(1, (a1 - a0 + THREADS - 1) // THREADS)
    kernel(name)[blocks, THREADS](a0, a1, *dargs)
    for a, d in zip(args, dargs):
        if isinstance(a, np.ndarray):
            a[...] = d.copy_to_host()


SIGNATURES["density"] = (f"void(int64, int64, {_M}, {_V}, {_V}, int32[::1], {_V}, {_V}, {_V}, {_V}, {_V}, "
                         f"int64[::1], int64, {_V}, {_V}, boolean[::1], {_V}, int64[::1], int64[::1], {_V}, float64, "
                         f"float64, float64, float64)")


def density_on_device(n, pos, h, m, kind, par, dim, lo, length, periodic, csize, ncell, cell_start, hmax, hmax_all, lb):
    """The density kernel on host arrays: (rho, rho_lr, drho_dh, zeta, pairs) of the first n
    particles."""
    check_scratch(ncell, csize, periodic, max(2.0 * hmax_all, lb[0] * hmax_all + lb[1] * hmax_all + lb[2]))
    out = [np.zeros(n) for _ in range(4)] + [np.zeros(n, np.int64)]
    launch("density", 0, n, np.ascontiguousarray(pos), h, m, kind, *out[:4], par, out[4], dim, lo, length, periodic,
           csize, ncell, cell_start, hmax, hmax_all, lb[0], lb[1], lb[2])
    return tuple(out)
