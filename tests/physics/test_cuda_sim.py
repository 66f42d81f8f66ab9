"""The physics functions compile as CUDA device functions, unchanged (docs/architecture.md: physics written
once).  Runs under the Numba CUDA simulator in a subprocess (NUMBA_ENABLE_CUDASIM must be set
before numba is imported) and compares a kernel's results with the plain functions."""

from ..helpers import run_under_cudasim

SCRIPT = r"""
import numpy as np
from numba import cuda
from coffeering.physics.compile import compile_physics
from coffeering.physics import kernels, pairs, transport, eos, boundary, particles
dev = compile_physics(cuda.jit(device=True), "cuda")

@cuda.jit
def k(r, out):
    i = cuda.grid(1)
    if i < r.size:
        w, dw = dev.kernel_hyperbolic_w_dwdr(r[i], 1.0, 3)
        f = dev.pair_stress_rate((1., 2., 3., .1, .2, .3), (1., 1., 1., 0., 0., 0.), .5, .1, .2, .3, w, dw, .1)
        out[i, 0] = f[0]
        out[i, 1] = f[3]
        out[i, 2] = dev.heat_flux_cleary(1., 2., .5, 1., 1.2, .7, .6, -.3, r[i] * r[i], 1., .01)
        out[i, 3] = dev.smoothing_length_newton(1.0 + r[i], .1, 1.2, .01, 1.8, 3)
        out[i, 4] = dev.blend_phase(r[i], 10., 101., .016, 1.39) + dev.vdw_sound_speed_bound(r[i], .6, .58, 3e4, 3e4)
        out[i, 5] = dev.long_range_pair(r[i], 1.0, 2, 2.0, 1.8) + dev.kernel_hyperbolic_dwdh(r[i], 1.1, 2)
        v = dev.viscous_pair(.5, 101., 10., 1.3, .02, -r[i] * dw, r[i] * r[i], 1., .01, r[i], .3, -.2, .1, .2, .3, 3)
        ok, sx, sy, sz = dev.surface_return(.4, .7, .3, -.2 * r[i], .1, 1.5)
        out[i, 6] = v[0] + v[3] + dev.noslip_factor(r[i] - 1.0, .3, 8.0) + sx + sy
        out[i, 7] = (dev.stress_pressure(1. + .1 * r[i], .6, .58, 3e4, .01)[0]
                     + dev.drag_response_time(1.87, .25, 1.3, 101., r[i]))

r = np.linspace(0.05, 1.95, 32)
out = np.zeros((32, 8))
k[1, 32](r, out)
ref = np.zeros_like(out)
for i, x in enumerate(r):
    w, dw = kernels.kernel_hyperbolic_w_dwdr(x, 1.0, 3)
    f = pairs.pair_stress_rate((1., 2., 3., .1, .2, .3), (1., 1., 1., 0., 0., 0.), .5, .1, .2, .3, w, dw, .1)
    ref[i] = [f[0], f[3], pairs.heat_flux_cleary(1., 2., .5, 1., 1.2, .7, .6, -.3, x * x, 1., .01),
              pairs.smoothing_length_newton(1.0 + x, .1, 1.2, .01, 1.8, 3),
              transport.blend_phase(x, 10., 101., .016, 1.39) + eos.vdw_sound_speed_bound(x, .6, .58, 3e4, 3e4),
              pairs.long_range_pair(x, 1.0, 2, 2.0, 1.8) + kernels.kernel_hyperbolic_dwdh(x, 1.1, 2), 0.0, 0.0]
    v = pairs.viscous_pair(.5, 101., 10., 1.3, .02, -x * dw, x * x, 1., .01, x, .3, -.2, .1, .2, .3, 3)
    ok, sx, sy, sz = particles.surface_return(.4, .7, .3, -.2 * x, .1, 1.5)
    ref[i, 6] = v[0] + v[3] + boundary.noslip_factor(x - 1.0, .3, 8.0) + sx + sy
    ref[i, 7] = (pairs.stress_pressure(1. + .1 * x, .6, .58, 3e4, .01)[0]
                 + particles.drag_response_time(1.87, .25, 1.3, 101., x))
err = np.abs(out - ref).max() / np.abs(ref).max()
print("ERR", err)
assert err < 1e-14, err
"""


def test_physics_runs_as_cuda_device_functions():
    r = run_under_cudasim(SCRIPT, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "ERR" in r.stdout
