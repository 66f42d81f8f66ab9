"""CUDA backend (issue 5, in progress): one thread per particle over the same pass bodies as the
CPU (backends/passes.py) and the same physics, compiled with ``numba.cuda.jit(device=True)``.

What exists: the device build of the physics and pass bodies, kernels for the density pass, the
state update, the kicks, the drift and the step limit, and host helpers that run them on arrays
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


def density_kernel(n, pos, h, m, kind, rho, rho_lr, drho_dh, zeta, par, pairs, dim, lo, length, periodic, csize,
                   ncell, cell_start, hmax, hmax_all, lb0, lb1, lb2):
    """The density pass, one thread per particle (passes.density_particle)."""
    a = cuda.grid(1)
    if a < n:
        s, sl, sh, sz, cnt = dev.density_particle(a, pos, h, m, kind, par, dim, lo, length, periodic, csize, ncell,
                                                  cell_start, hmax, hmax_all, lb0, lb1, lb2)
        rho[a] = s
        rho_lr[a] = sl
        drho_dh[a] = sh
        zeta[a] = sz
        pairs[a] = cnt


def state_update_kernel(n, rho, rho_lr, drho_dh, e, u, T, h, m, par, dim, eps_k, update_h):
    a = cuda.grid(1)
    if a < n:
        dev.state_update_particle(a, rho, rho_lr, drho_dh, e, u, T, h, m, par, dim, eps_k, update_h)


def kick_kernel(n, vel, acc, e, dedt, dt, dim, with_e):
    a = cuda.grid(1)
    if a < n:
        dev.kick_particle(a, vel, acc, e, dedt, dt, dim, with_e)


def predict_kernel(n, vel, acc, e, dedt, dt, dim, vel_out, e_out):
    a = cuda.grid(1)
    if a < n:
        dev.predict_particle(a, vel, acc, e, dedt, dt, dim, vel_out, e_out)


def drift_kernel(n, pos, vel, dt, dim, lo, length, periodic):
    a = cuda.grid(1)
    if a < n:
        dev.drift_particle(a, pos, vel, dt, dim, lo, length, periodic)


def step_limit_kernel(n, h, rho, T, vel, acc, pos, e, dedt, par, cfl, visc, therm, force, cool, dt_out):
    a = cuda.grid(1)
    if a < n:
        dt_out[a] = dev.step_limit_particle(a, h, rho, T, vel, acc, pos, e, dedt, par, cfl, visc, therm, force, cool)


KERNELS = {"density": density_kernel, "state_update": state_update_kernel, "kick": kick_kernel,
           "predict": predict_kernel, "drift": drift_kernel, "step_limit": step_limit_kernel}

_V = "float64[::1]"
_M = "float64[:, ::1]"
#: numba signatures of the kernels (the PTX compile check compiles each with these)
SIGNATURES = {
    "state_update": f"void(int64, {_V}, {_V}, {_V}, {_V}, {_V}, {_V}, {_V}, {_V}, {_V}, int64, float64, boolean)",
    "kick": f"void(int64, {_M}, {_M}, {_V}, {_V}, float64, int64, boolean)",
    "predict": f"void(int64, {_M}, {_M}, {_V}, {_V}, float64, int64, {_M}, {_V})",
    "drift": f"void(int64, {_M}, {_M}, float64, int64, {_V}, {_V}, boolean[::1])",
    "step_limit": f"void(int64, {_V}, {_V}, {_V}, {_M}, {_M}, {_M}, {_V}, {_V}, {_V}, float64, float64, float64, "
                  f"float64, float64, {_V})",
}


def launch(name: str, n: int, *args) -> None:
    """Run kernel ``name`` over n particles on host arguments: every numpy array is copied to
    the device and back into itself afterwards (so in-place updates land on the host arrays).
    A test and parity helper: a run keeps its state on the device."""
    dargs = [cuda.to_device(np.ascontiguousarray(a)) if isinstance(a, np.ndarray) else a for a in args]
    blocks = max(1, (n + THREADS - 1) // THREADS)
    kernel(name)[blocks, THREADS](n, *dargs)
    for a, d in zip(args, dargs):
        if isinstance(a, np.ndarray):
            a[...] = d.copy_to_host()


def kernel(name: str):
    if name not in _kernels:
        _kernels[name] = cuda.jit(KERNELS[name])
    return _kernels[name]


SIGNATURES["density"] = ("void(int64, float64[:, ::1], float64[::1], float64[::1], int32[::1], float64[::1], "
                     "float64[::1], float64[::1], float64[::1], float64[::1], int64[::1], int64, float64[::1], "
                     "float64[::1], boolean[::1], float64[::1], int64[::1], int64[::1], float64[::1], float64, "
                     "float64, float64, float64)")
DENSITY_SIGNATURE = SIGNATURES["density"]


def density_on_device(n, pos, h, m, kind, par, dim, lo, length, periodic, csize, ncell, cell_start, hmax, hmax_all, lb):
    """Run the density kernel on host arrays (copied to the device and back): returns
    (rho, rho_lr, drho_dh, zeta, pairs) for the first n particles."""
    d = {k: cuda.to_device(np.ascontiguousarray(v)) for k, v in
         dict(pos=pos, h=h, m=m, kind=kind, par=par, lo=lo, length=length, periodic=periodic, csize=csize,
              ncell=ncell, cell_start=cell_start, hmax=hmax).items()}
    out = [cuda.device_array(n) for _ in range(4)] + [cuda.device_array(n, np.int64)]
    blocks = (n + THREADS - 1) // THREADS
    kernel("density")[blocks, THREADS](n, d["pos"], d["h"], d["m"], d["kind"], *out[:4], d["par"], out[4], dim,
                                       d["lo"], d["length"], d["periodic"], d["csize"], d["ncell"], d["cell_start"],
                                       d["hmax"], hmax_all, lb[0], lb[1], lb[2])
    return tuple(o.copy_to_host() for o in out)
