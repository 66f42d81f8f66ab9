"""The CUDA kernels compile to PTX without a GPU (numba-cuda with the CUDA toolkit's NVVM from
its wheels, the [test] extra): the simulator accepts code the CUDA compiler rejects, so every
kernel is compiled here for sm_90 (H100; one architecture keeps CI short: what the front end
rejects, it rejects for every target).
A kernel that does not compile fails this test; without NVVM it fails too (with the reason)."""

import subprocess
import sys

SCRIPT = r"""
import re
from numba import cuda
from coffeering.backends import cuda as cb
sigs = cb.SIGNATURES
assert set(sigs) == set(cb.KERNELS), "every kernel needs its signature here"
for name, fn in cb.KERNELS.items():
    for cc in ((9, 0),):
        ptx, _ = cuda.compile_ptx(fn, sigs[name], cc=cc)
        assert ".entry" in ptx and f"sm_{cc[0]}{cc[1]}" in ptx
        # our device functions are inlined: a call left in the PTX to anything but the CUDA
        # maths library (__internal_*, __nv_*) is a device function that was not (slow on the GPU)
        targets = re.findall(r"call\.uni\s*(?:\([^)]*\),\s*)?([\w$.]+)", ptx)
        ours = [t for t in targets if not t.startswith(("__internal", "__nv_"))]
        assert not ours, (name, ours[:5])
        print(name, cc, len(ptx))
print("OK")
"""


def test_every_kernel_compiles_to_ptx():
    r = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0 and "OK" in r.stdout, r.stdout + r.stderr[-3000:]
