#!/usr/bin/env bash
# Wheels a GPU machine without network needs beside its own packages (numba, numba-cuda, numpy,
# h5py, typer, pyyaml, rich, pytest, matplotlib): pydantic and its needs, for CPython 3.12 on
# x86-64 Linux, into .whl/ (git-ignored).  Run where pip reaches PyPI, then carry .whl/ with the
# tree and run scripts/gpu_check.sh there.
#     bash scripts/fetch_gpu_wheels.sh [PYTHON_VERSION (3.12)]
set -euo pipefail
py=${1:-3.12}
mkdir -p .whl
grep -qx '/.whl/' .git/info/exclude 2>/dev/null || echo '/.whl/' >> .git/info/exclude
python3 -m pip download -q --no-deps --only-binary=:all: --python-version "$py" --implementation cp \
  --platform manylinux_2_28_x86_64 --platform manylinux_2_17_x86_64 --platform manylinux2014_x86_64 \
  -d .whl "pydantic==2.14.4" "pydantic-core==2.50.5" "annotated-types==0.8.0" "typing-inspection==0.4.5" \
  "typing-extensions==4.16.0"
ls -1 .whl
