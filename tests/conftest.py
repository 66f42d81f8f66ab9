import os

os.environ.setdefault("MPLBACKEND", "Agg")


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


# Under pytest-xdist (pyproject's addopts: a worker per core) each worker is its own process: the
# cores are shared out among them, so that the numba-parallel runs of two workers do not
# oversubscribe the machine.  Set before any test module imports numba; an explicit
# NUMBA_NUM_THREADS wins.
_workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
if _workers > 1 and "NUMBA_NUM_THREADS" not in os.environ:
    os.environ["NUMBA_NUM_THREADS"] = str(max(1, _cores() // _workers))
