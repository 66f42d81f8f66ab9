import os

os.environ.setdefault("MPLBACKEND", "Agg")
# Under pytest-xdist (pyproject: `-n auto`, one worker per core) each worker is its own process:
# one numba thread each, so the workers share the cores instead of oversubscribing them (an
# OpenMP thread spins while it waits for a busy core).  On 2 cores two one-thread workers ran the
# quick validations 1.5 times faster than one two-thread process.  Set before numba is imported.
if os.environ.get("PYTEST_XDIST_WORKER") and "NUMBA_NUM_THREADS" not in os.environ:
    os.environ["NUMBA_NUM_THREADS"] = "1"


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        "heavy(seconds): a test that runs for minutes (about `seconds` on 2 cores); "
        "the heavy tests are handed out first, longest first",
    )


def pytest_collection_modifyitems(config, items):
    # xdist's load scheduling hands tests out in collection order: the longest first, so that no
    # worker starts a long one when the others are nearly done (stable: the rest keep their order)
    def cost(item):
        m = item.get_closest_marker("heavy")
        return -(m.args[0] if m and m.args else 0.0)

    items.sort(key=cost)
