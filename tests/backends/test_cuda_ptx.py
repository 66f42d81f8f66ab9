"""The CUDA kernels compile to PTX without a GPU (numba-cuda with the CUDA toolkit's NVVM from
its wheels, the [test] extra): the simulator accepts code the CUDA compiler rejects, so every
kernel is compiled here for sm_90 (H100; one architecture keeps CI short: what the front end
rejects, it rejects for every target).
A kernel that does not compile fails this test; without NVVM it fails too (with the reason)."""

import os
import subprocess
import sys

SCRIPT = r"""
import re, sys
from numba import cuda
from coffeering.backends import cuda as cb
sigs = cb.SIGNATURES
assert set(sigs) == set(cb.KERNELS), "every kernel needs its signature here"
# worker k of m compiles every m-th kernel, the pair passes (the largest) spread first
names = sorted(cb.KERNELS, key=lambda k: (not k.startswith(("rates", "density", "gradient", "points")), k))
k, m = int(sys.argv[1]), int(sys.argv[2])
for name in names[k::m]:
    fn = cb.KERNELS[name]
    for cc in ((9, 0),):
        ptx, _ = cuda.compile_ptx(fn, cb.signature(name), cc=cc)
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
    # NVVM compiles on one core: a process per core shares out the kernels
    m = max(1, min(4, os.cpu_count() or 1))
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", SCRIPT, str(k), str(m)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        for k in range(m)
    ]
    for p in procs:
        out, err = p.communicate(timeout=900)
        assert p.returncode == 0 and "OK" in out, out + err[-3000:]
