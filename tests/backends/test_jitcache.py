"""The CPU backend's on-disk cache of compiled code (coffeering.backends.jitcache): a second
process loads every shell it uses instead of compiling it, from the folder named by the package's
source (so an edit to the physics, which numba's own check misses, gives a new one) and from
nowhere else; numba's settings for other code are untouched; a source edited after the package
was imported, and COFFEERING_JIT_CACHE=0, turn it off."""

import json
import os
import subprocess
import sys

from coffeering.backends import jitcache

PROBE = r"""
import json
import numpy as np
import numba.core.config as config
from numba.core.registry import CPUDispatcher
before = config.CACHE_DIR
from coffeering.backends import cpu
shells = [f for f in vars(cpu).values() if isinstance(f, CPUDispatcher) and f.py_func.__module__ == cpu.__name__]
paths = sorted({str(getattr(f._cache, "cache_path", None)) for f in shells})
n = 64
pos = np.random.default_rng(0).random((3, n))
vel = np.ones((3, n))
lo, length, periodic = np.zeros(3), np.ones(3), np.ones(3, dtype=np.bool_)
cpu._drift(n, pos, vel, 0.1, 3, lo, length, periodic)
cell = np.empty(n, np.int64)
cpu._cell_ids(n, pos, lo, np.full(3, 0.25), np.full(3, 4, np.int64), cell)
s = [f.stats for f in (cpu._drift, cpu._cell_ids)]
print(json.dumps({"hits": sum(sum(x.cache_hits.values()) for x in s),
                  "misses": sum(sum(x.cache_misses.values()) for x in s),
                  "folder": str(cpu.CACHE_FOLDER) if cpu.CACHE_FOLDER else None, "paths": paths,
                  "shells": len(shells), "untouched": config.CACHE_DIR == before,
                  "cell": cell.tolist(), "pos": pos.tolist()}))
"""


def _probe(env):
    r = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_second_process_loads_the_compiled_shells_from_the_source_keyed_folder(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "COFFEERING_JIT_CACHE")}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    first, second = _probe(env), _probe(env)
    folder = tmp_path / "coffeering" / f"src-{jitcache.source_tag()}"
    assert first["folder"] == second["folder"] == str(folder)
    # every shell of the CPU backend keeps its cache there, and only there
    assert first["shells"] >= 20 and len(first["paths"]) == 1 and first["paths"][0].startswith(str(folder))
    assert first["misses"] == 2 and first["hits"] == 0  # compiled and saved
    assert second["hits"] == 2 and second["misses"] == 0  # loaded
    assert first["untouched"] and second["untouched"]
    assert first["cell"] == second["cell"] and first["pos"] == second["pos"]  # the same code
    off = _probe(dict(env, COFFEERING_JIT_CACHE="0"))
    assert off["folder"] is None and off["paths"] == ["None"] and off["hits"] == 0 and off["cell"] == first["cell"]


def test_no_cache_when_the_source_changed_since_import(tmp_path, monkeypatch):
    import coffeering

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.delenv("COFFEERING_JIT_CACHE", raising=False)
    assert jitcache.folder() == tmp_path / "coffeering" / f"src-{jitcache.source_tag()}"
    monkeypatch.setattr(coffeering, "SOURCE_AT_IMPORT", "an edit since")
    assert jitcache.folder() is None


def test_source_tag_follows_every_source_file(tmp_path):
    (tmp_path / "physics").mkdir()
    f = tmp_path / "physics" / "pairs.py"
    f.write_text("def w(q):\n    return 1.0 - q\n")
    (tmp_path / "cpu.py").write_text("x = 1\n")
    tag = jitcache.source_tag(tmp_path)
    assert jitcache.source_tag(tmp_path) == tag
    f.write_text("def w(q):\n    return 1.0 - q * q\n")  # a physics edit the shells' file does not show
    assert jitcache.source_tag(tmp_path) != tag
