"""Small states for tests: a jittered two-phase lattice in a periodic box."""

import numpy as np

from coffeering.cases.base import Domain
from coffeering.config import Case
from coffeering.sim import build_params
from coffeering.state import State


def random_state(dim=2, n_side=14, seed=0, spacing=0.5, two_phase=True, box_scale=1.0):
    """Liquid lattice on the left part of the box, sparse 'vapour' on the right, jittered,
    with random velocities and temperatures; h varies by a factor ~3 across the phases."""
    rng = np.random.default_rng(seed)
    L = n_side * spacing * box_scale
    pts = []
    hs = []
    ax = (np.arange(n_side) + 0.5) * spacing
    grid = np.stack(np.meshgrid(*([ax] * dim), indexing="ij"), -1).reshape(-1, dim)
    for p in grid:
        if two_phase and p[0] > 0.5 * L:
            if rng.random() < 0.7:  # sparse side
                continue
            hs.append(3.0 * spacing)
        else:
            hs.append(1.8 * spacing)
        pts.append(p + rng.uniform(-0.2, 0.2, dim) * spacing)
    pos = np.array(pts) % L
    n = len(pos)
    st = State.from_arrays(
        pos, m=spacing**dim, rho=1.0, T=rng.uniform(0.5, 0.7, n), h=np.array(hs), vel=rng.normal(0, 5.0, (n, dim))
    )
    dom = Domain.periodic_box(np.full(dim, L), dim)
    return st, dom


#: the cohesive range of the tests whose subject is not the range itself (the wall's books and
#: mechanics, the contact line, the particles, the run's plumbing): named, so that each tests the same
#: thing whatever the schema's default is.  The fixed range is the cheapest, and its short-reaching
#: vapour fits the small periodic boxes these cases use; the variational range's sparse vapour
#: reaches 2 x 2 H_a = 4 factor h_a (41 in the tests' wall drop with vapour ratio 0.008, against the
#: box's half-width 30), so it needs boxes some twice as wide.  The ranges themselves are tested by
#: name (test_energy, test_variational, the CUDA parity, the quick validations of the default).
FIXED_RANGE = {"mode": "fixed"}


def in_fixed_range(data: dict) -> dict:
    """A case's data with FIXED_RANGE as its numerics.long_range unless it names one, its other
    numerics kept."""
    data["numerics"] = {"long_range": FIXED_RANGE, **data.get("numerics", {})}
    return data


def params_for(dim=2, long_range=FIXED_RANGE, **over):
    data = {"dim": dim, "body": {"gravity": 0.0}, "numerics": {"long_range": dict(long_range)}}
    for k, v in over.items():
        sec, key = k.split("__")
        data.setdefault(sec, {})[key] = v
    case = Case.model_validate(data)
    f = case.vdw()
    b = f.binodal(case.initial.temperature)
    info = {"rho_l_binodal": b.rho_l, "rho_v_binodal": b.rho_v, "dx": 0.5}
    return case, build_params(case, info)


#: steps of the tiny run (tiny_case_file)
STEPS = 60


def tiny_case_file(path, every=10, ckpt=5):
    """A 2D drop on a heated wall with an open top, 20 point particles (Brownian) and one body, and
    a hysteresis contact line (pinning wettability) whose 90-degree drop advances past its
    advancing angle, so the wetted edge and the parameter record it lives in change during the run
    (every part of the state a checkpoint must carry), 180 particles, 60 steps."""
    import yaml

    from coffeering.validation.wall import sessile_case

    case = sessile_case(
        0.5,
        8.0,
        0.3,
        "neutral",
        vapour={"ratio": 0.008},
        height_factor=3.0,
        relax_steps=20,
        name="tiny",
        long_range=FIXED_RANGE,
    )
    d = case.model_dump(mode="json")
    d["particles"]["points"] = {"count": 20, "seed": 3}
    d["particles"]["rigid"] = [{"count": 1, "diameter": 1.5}]
    d["wall"]["contact_line"] = {
        "model": "hysteresis",
        "receding_angle": 47.0,
        "advancing_angle": 69.0,
        "check_every": 7,
    }
    d["run"] = {"steps": STEPS, "t_end": None}
    d["output"]["every_steps"] = every
    d["output"]["checkpoint_every_steps"] = ckpt
    path.write_text(yaml.safe_dump(d))
    return path


#: prepended to a script run under the simulator: Numba's simulator runs each block's threads as
#: Python threads while its main thread polls them in a busy loop, so the poller and the block's
#: threads contend for the GIL (each block, and each barrier, costs switch intervals: the tiles
#: kernels' barriers made a 290-particle density pass take minutes).  This block manager starts
#: the threads, lets them meet at a threading.Barrier in syncthreads and joins them; a thread that
#: raises breaks the barrier, and its exception is raised as the simulator's would be.  It needs
#: every thread of a block to reach the same barriers (as CUDA does: a kernel whose threads leave
#: early before a barrier is wrong on a GPU too).
SIM_FAST_BLOCKS = r"""
import threading as _threading
import numpy as _np
from numba.cuda.simulator import kernel as _simk

def _run_block(self, grid_point, *args):
    barrier = _threading.Barrier(int(_np.prod(self._block_dim)))
    threads = []
    for block_point in _np.ndindex(*self._block_dim):
        def target():
            try:
                self._f(*args)
            except BaseException:
                barrier.abort()
                raise
        t = _simk.BlockThread(target, self, grid_point, block_point, self._debug)
        t._barrier = barrier
        threads.append(t)
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    errors = [t.exception for t in threads if t.exception]
    if errors:
        first = [e for e in errors if not isinstance(e[0], _threading.BrokenBarrierError)] or errors
        raise first[0][0].with_traceback(first[0][1])

def _syncthreads(self):
    self._barrier.wait()

_simk.BlockManager.run = _run_block
_simk.BlockThread.syncthreads = _syncthreads
"""


def run_under_cudasim(script: str, timeout: int = 900, args=()):
    """Run ``script`` (with ``args``) in a subprocess under the Numba CUDA simulator
    (NUMBA_ENABLE_CUDASIM must be set before numba is imported), or on the real GPU when
    COFFEERING_CUDA_TESTS=gpu (scripts/gpu_check.sh); skips when numba has no CUDA target.
    Returns the result."""
    import os
    import subprocess
    import sys

    import pytest

    try:
        import numba.cuda  # noqa: F401
    except Exception as exc:  # pragma: no cover - numba without its CUDA target
        pytest.skip(f"numba.cuda unavailable: {exc}")
    # scripts/gpu_check.sh runs the same tests on a real GPU: COFFEERING_CUDA_TESTS=gpu
    real = os.environ.get("COFFEERING_CUDA_TESTS") == "gpu"
    env = dict(os.environ) if real else dict(os.environ, NUMBA_ENABLE_CUDASIM="1")
    if not real:
        script = SIM_FAST_BLOCKS + script
    return subprocess.run(
        [sys.executable, "-c", script, *args], env=env, capture_output=True, text=True, timeout=timeout
    )


def assert_same_groups(a, b, same_keys: bool = False) -> None:
    """Every dataset under the HDF5 group ``a`` equals, bit for bit, the one at the same path
    under ``b`` (with ``same_keys``, the groups also hold the same names)."""
    import h5py
    import numpy as np

    if same_keys:
        assert sorted(a) == sorted(b), a.name
    for key in a:
        if isinstance(a[key], h5py.Group):
            assert_same_groups(a[key], b[key], same_keys)
        else:
            assert np.array_equal(a[key][()], b[key][()]), (a.name, key)


def two_density_cluster(seed=7):
    """A jittered 5 x 5 lattice (unit spacing) beside ten scattered particles: the smoothing
    length solved on it varies about threefold (the grad-h and variational cohesion tests)."""
    rng = np.random.default_rng(seed)
    dense = np.stack(np.meshgrid(np.arange(5), np.arange(5)), -1).reshape(-1, 2) * 1.0
    sparse = rng.uniform(0, 1, (10, 2)) * np.array([8.0, 8.0]) + np.array([6.0, -2.0])
    return np.concatenate([dense + rng.uniform(-0.1, 0.1, dense.shape), sparse])


def central_difference_forces(energy, x, step=1e-5):
    """-dU/dx of a function U(x) of the (n, d) positions, by central differences."""
    fd = np.zeros_like(x)
    for i in range(len(x)):
        for k in range(x.shape[1]):
            xp = x.copy()
            xm = x.copy()
            xp[i, k] += step
            xm[i, k] -= step
            fd[i, k] = -(energy(xp) - energy(xm)) / (2 * step)
    return fd


def vectorized_kernels():
    """The hyperbolic kernel's W, dW/dr and dW/dh as numpy-vectorized functions (small tests)."""
    from coffeering.physics import kernels

    return (
        np.vectorize(kernels.kernel_hyperbolic_w),
        np.vectorize(kernels.kernel_hyperbolic_dwdr),
        np.vectorize(kernels.kernel_hyperbolic_dwdh),
    )


def solve_smoothing_lengths(x, m, h0, eps, dim, gather):
    """Every h_a = eps (m/rho_a)^(1/d) solved to round-off by Newton steps
    (physics.pairs.smoothing_length_newton) on the (n, d) positions x, with rho_a summed at a's own
    h_a (gather: the variational range's g) or at the pair mean h_ab (the fluid's h).  Returns h,
    rho, d rho_a / d h_a (h_b fixed) and the pair distances."""
    from coffeering.physics import pairs

    w, _, dwdh = vectorized_kernels()
    r = np.linalg.norm(x[:, None] - x[None], axis=-1)

    def sums(h):
        width = h[:, None] if gather else 0.5 * (h[:, None] + h[None])
        return (m * w(r, width, dim)).sum(1), ((1.0 if gather else 0.5) * m * dwdh(r, width, dim)).sum(1)

    h = h0.copy()
    for _ in range(200):
        rho, drho = sums(h)
        new = np.array([pairs.smoothing_length_newton(h[i], m, rho[i], drho[i], eps, dim) for i in range(len(h))])
        done = np.max(np.abs(new - h)) < 1e-14 * np.max(h)
        h = new
        if done:
            break
    rho, drho = sums(h)
    return h, rho, drho, r
