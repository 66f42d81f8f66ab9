"""Numba's on-disk cache for the CPU backend's compiled code, keyed by the package's source.

Compiling the CPU path takes 15-40 s per process (every stage's loop shell, with the physics
inlined); with the cache a second process loads it in under a second.  Numba checks a cached
function against its own file only, not against the functions it calls: the shells of
``backends/cpu.py`` inline the physics of ``coffeering/physics/`` and ``backends/passes/``,
so an edit there would load stale code.  The cache therefore lives in a folder named by a hash
of every source file of the package and of what else shapes the machine code (numba's,
llvmlite's and numpy's versions, numba's optimisation level and bounds checking): any edit, or
another version installed, gives a new folder.  Numba's own index inside it still keys each
entry by signature, CPU and bytecode.

The shells are decorated without ``cache`` and then given a cache of this module's kind
(:func:`enable`): its folder is the only place it looks (numba's own fallbacks, such as the
package's ``__pycache__``, are never used), numba's global settings are not touched, and an I/O
error of the cache (a full disk, a folder removed under a running process) costs a compile, not
the run.  When the source on disk no longer matches what the process imported (a file edited
between the package's import and the CPU backend's), nothing is cached in that process.

Where: ``$NUMBA_CACHE_DIR/coffeering/`` when that is set, else ``$XDG_CACHE_HOME/coffeering/``
or ``~/.cache/coffeering/``.  ``COFFEERING_JIT_CACHE=0`` turns the cache off (compile every
time).  Folders of other sources unused for 30 days are removed.  Numba writes each entry to a
temporary file and renames it, so processes sharing the folder never read half a file.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import time
import warnings
from pathlib import Path

from .. import source_digest

KEEP_DAYS = 30


def enabled() -> bool:
    """Whether the compiled code is cached (COFFEERING_JIT_CACHE=0 turns it off)."""
    return os.environ.get("COFFEERING_JIT_CACHE", "1").strip().lower() not in ("0", "false", "no", "off")


def source_tag(package=None, digest: str | None = None) -> str:
    """The folder's name: a hash of every Python source file of the package (names and
    contents: ``digest``, else coffeering.source_digest(package)) and of the compiler's versions
    and settings."""
    import llvmlite
    import numba
    import numba.core.config as config
    import numpy

    h = hashlib.sha256(
        f"{numba.__version__} {llvmlite.__version__} {numpy.__version__} {config.OPT} {config.BOUNDSCHECK}".encode()
    )
    h.update((digest or source_digest(package)).encode())
    return h.hexdigest()[:16]


def cache_root() -> Path:
    base = os.environ.get("NUMBA_CACHE_DIR") or os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "coffeering"


def _prune(root: Path, keep: Path) -> None:
    """Remove the folders of other sources that nothing has used for KEEP_DAYS (each folder
    alone: one that cannot be read or removed is left)."""
    cutoff = time.time() - KEEP_DAYS * 86400.0
    try:
        folders = [d for d in root.iterdir() if d != keep and d.is_dir() and d.name.startswith("src-")]
    except OSError:
        return
    for d in folders:
        try:
            newest = max((f.stat().st_mtime for f in d.rglob("*")), default=d.stat().st_mtime)
        except OSError:
            continue
        if newest < cutoff:
            shutil.rmtree(d, ignore_errors=True)


def folder() -> Path | None:
    """This source's cache folder, made and marked used; None when caching is off, the source on
    disk is not what was imported, or no writable folder can be made."""
    from .. import SOURCE_AT_IMPORT

    if not enabled():
        return None
    try:
        digest = source_digest()
        if digest != SOURCE_AT_IMPORT:
            return None
        root = cache_root()
        path = root / f"src-{source_tag(digest=digest)}"
        path.mkdir(parents=True, exist_ok=True)
        (path / ".last_used").touch()  # what _prune goes by
    except (OSError, RuntimeError, KeyError):  # no home folder, or no writable one
        return None
    _prune(root, path)
    return path


def _cache_class(path: Path):
    """numba's FunctionCache, looking only in ``path`` and never failing a run on I/O."""
    from numba.core.caching import CompileResultCacheImpl, FunctionCache, UserProvidedCacheLocator

    class Locator(UserProvidedCacheLocator):
        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._cache_path = os.path.join(str(path), self.get_suitable_cache_subpath(py_file))

        @classmethod
        def from_function(cls, py_func, py_file):
            self = cls(py_func, py_file)
            self.ensure_cache_path()  # OSError when it cannot be used: enable() leaves the function uncached
            return self

    class Impl(CompileResultCacheImpl):
        _locator_classes = [Locator]

    class Cache(FunctionCache):
        _impl_class = Impl

        def load_overload(self, sig, target_context):
            try:
                return super().load_overload(sig, target_context)
            except OSError as exc:
                warnings.warn(f"coffeering: compiled-code cache not read ({exc}); compiling", stacklevel=2)
                return None

        def save_overload(self, sig, data):
            try:
                super().save_overload(sig, data)
            except OSError as exc:
                warnings.warn(f"coffeering: compiled-code cache not written ({exc})", stacklevel=2)

    return Cache, Locator


def enable(namespace: dict) -> Path | None:
    """Give every numba dispatcher defined in ``namespace`` (a module's globals) a cache in this
    source's folder; returns the folder, or None when nothing is cached."""
    from numba.core.registry import CPUDispatcher

    path = folder()
    if path is None:
        return None
    Cache, Locator = _cache_class(path)
    name = namespace.get("__name__")
    done = 0
    for obj in list(namespace.values()):
        if isinstance(obj, CPUDispatcher) and getattr(obj.py_func, "__module__", None) == name:
            try:
                cache = Cache(obj.py_func)
            except (OSError, RuntimeError):
                continue
            if isinstance(cache._impl.locator, Locator):  # not a locator NUMBA_CACHE_LOCATOR_CLASSES named
                obj._cache = cache  # what Dispatcher.enable_caching sets
                done += 1
    return path if done else None
