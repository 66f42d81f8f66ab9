"""coffeering: SPH simulation of evaporating van der Waals droplets carrying particles."""

import hashlib as _hashlib
from pathlib import Path as _Path

__version__ = "0.1.0"


def source_digest(package=None) -> str:
    """A hash of every Python source file of the package (names and contents): the key of the
    compiled-code cache (backends/jitcache.py)."""
    root = _Path(package) if package is not None else _Path(__file__).resolve().parent
    h = _hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        h.update(str(f.relative_to(root)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()


try:  # the source as this process imported it (a file edited later turns the cache off)
    SOURCE_AT_IMPORT = source_digest()
except OSError:  # pragma: no cover - an unreadable install: nothing is cached
    SOURCE_AT_IMPORT = None
