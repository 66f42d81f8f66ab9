"""Numba's on-disk cache for the CPU backend's compiled code, keyed by the package's source.

Compiling the CPU path takes 15-40 s per process (every stage's loop shell, with the physics
inlined); with the cache a second process loads it in under a second.  Numba checks a cached
function against its own file's time stamp only, not against the functions it calls: the shells
of ``backends/cpu.py`` inline the physics of ``coffeering/physics/`` and ``backends/passes.py``,
so an edit there would load stale code.  The cache therefore lives in a folder named by a hash of
every source file of the package (and numba's version): any edit, or another version installed,
gives a new folder.

Where: ``$NUMBA_CACHE_DIR/coffeering/`` when that is set, else ``$XDG_CACHE_HOME/coffeering/``
(``~/.cache/coffeering/``).  ``COFFEERING_JIT_CACHE=0`` turns the cache off (compile every time).
Folders of other sources not used for 30 days are removed.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import time
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parents[1]
KEEP_DAYS = 30


def enabled() -> bool:
    """Whether the compiled code is cached (COFFEERING_JIT_CACHE=0 turns it off)."""
    return os.environ.get("COFFEERING_JIT_CACHE", "1").strip().lower() not in ("0", "false", "no", "off")


def source_tag(package: Path = _PACKAGE) -> str:
    """A hash of every Python source file of the package (names and contents), with numba's
    version."""
    import numba

    h = hashlib.sha256(numba.__version__.encode())
    for f in sorted(Path(package).rglob("*.py")):
        h.update(str(f.relative_to(package)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def cache_root() -> Path:
    base = os.environ.get("NUMBA_CACHE_DIR") or os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "coffeering"


def _prune(root: Path, keep: Path) -> None:
    """Remove the folders of other sources that nothing has used for KEEP_DAYS."""
    cutoff = time.time() - KEEP_DAYS * 86400.0
    with contextlib.suppress(OSError):
        for d in root.iterdir():
            if d != keep and d.is_dir() and d.name.startswith("src-"):
                newest = max((f.stat().st_mtime for f in d.rglob("*")), default=d.stat().st_mtime)
                if newest < cutoff:
                    shutil.rmtree(d, ignore_errors=True)


_saved: list = []


def begin() -> bool:
    """From here to end(): functions decorated with ``cache=True`` keep their cache in this
    source's folder (numba picks a function's folder when its decorator runs).  Returns whether
    caching is on: off when turned off or the folder cannot be made (decorate with
    ``cache=begin()``'s value, so numba never falls back to a folder of its own choosing)."""
    import numba.core.config as config

    if not enabled():
        return False
    try:
        root = cache_root()
        path = root / f"src-{source_tag()}"
        path.mkdir(parents=True, exist_ok=True)
        (path / ".last_used").touch()  # what _prune goes by
    except (OSError, RuntimeError, KeyError):  # no home folder, or no writable one
        return False
    _prune(root, path)
    _saved.append(config.CACHE_DIR)
    config.CACHE_DIR = str(path)
    return True


def end() -> None:
    """Numba's cache setting as it was before begin(), so other code's caching is untouched."""
    import numba.core.config as config

    if _saved:
        config.CACHE_DIR = _saved.pop()
