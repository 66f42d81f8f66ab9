#!/usr/bin/env bash
# The GPU check of issue 5, one prepared command for a machine with an NVIDIA GPU and no network
# (under 8 minutes on an H100):
#   1. installs the wheels carried in .whl/ (scripts/fetch_gpu_wheels.sh) into a private folder;
#   2. launches one kernel (a driver that cannot load numba-cuda's code fails here, in seconds);
#   3. runs the CUDA parity tests on the real GPU (tests/backends/test_cuda_parity.py, unchanged: the
#      variable COFFEERING_CUDA_TESTS=gpu makes them run without the simulator; the PTX check needs
#      no GPU and runs in CI);
#   4. runs the GPU benchmark (scripts/bench.py --backend cuda): the study's 3D drop from 3.2e5
#      down to 1e4 particles, float32 then float64, both strategies (gather, tiles) on one build per
#      size, with the one-core CPU reference of the same machine (the JSON is rewritten after each
#      size: a time limit keeps what was measured, the largest sizes first).
# Everything it writes goes to OUT_DIR (default $OUT, else gpu_check_out/): parity.log,
# bench.log, bench_cuda.json, bench_cuda.png, nvidia-smi.txt.  Exit status: the first failure's.
#     bash scripts/gpu_check.sh [OUT_DIR]
set -uo pipefail
cd "$(dirname "$0")/.."
out=${1:-${OUT:-gpu_check_out}}
mkdir -p "$out"
t0=$(date +%s)
if compgen -G ".whl/*.whl" > /dev/null; then
  python3 -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --upgrade --target /tmp/coffeering-site \
    .whl/*.whl || { echo "gpu_check: the wheels in .whl/ did not install"; exit 1; }
  export PYTHONPATH=/tmp/coffeering-site${PYTHONPATH:+:$PYTHONPATH}
fi
export PYTHONPATH=$PWD:$PYTHONPATH PYTHONUNBUFFERED=1 MPLBACKEND=Agg NUMBA_CUDA_LOW_OCCUPANCY_WARNINGS=0
nvidia-smi > "$out/nvidia-smi.txt" 2>&1 || true
python3 - <<'PY' || { echo "gpu_check: the environment is not complete"; exit 1; }
import numba, numba.cuda, pydantic, h5py, typer, yaml, rich, pytest  # noqa: F401
from coffeering.backends import cuda_status
ok, why = cuda_status()
print("numba", numba.__version__, "| pydantic", pydantic.VERSION, "| GPU:", why)
if not ok:
    raise SystemExit(1)
import numpy as np
from numba import cuda

@cuda.jit
def _twice(x):
    i = cuda.grid(1)
    if i < x.size:
        x[i] *= 2.0

x = cuda.to_device(np.arange(256.0))
_twice[2, 128](x)
assert np.array_equal(x.copy_to_host(), 2.0 * np.arange(256.0)), "a kernel ran wrong"
try:
    versions = f"driver {cuda.cudadrv.driver.driver.get_version()} | runtime {cuda.runtime.get_version()}"
except Exception as exc:  # the versions are for the log only
    versions = f"versions unknown ({exc})"
print(versions, "| a kernel ran")
PY
status=0
COFFEERING_CUDA_TESTS=gpu timeout 210 python3 -m pytest -q -p no:cacheprovider tests/backends/test_cuda_parity.py 2>&1 \
  | tee "$out/parity.log" || status=1
echo "gpu_check: parity done after $(( $(date +%s) - t0 )) s (status $status)"
timeout 250 python3 scripts/bench.py --backend cuda --sizes 1e4,3.2e4,1e5,3.2e5 --precisions float32,float64 \
  --strategies gather,tiles --steps 5 --cpu-size 1e4 --out "$out/bench_cuda.json" 2>&1 | tee "$out/bench.log" || status=1
echo "gpu_check: finished after $(( $(date +%s) - t0 )) s, status $status"
exit $status
