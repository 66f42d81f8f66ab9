"""Validation cases, registered by name.  Each returns a result dict and writes
``DIR/NAME.json`` ({"name", "passed", "metrics", "reference", "tolerance", ...}) and a PNG."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Callable

REGISTRY: dict[str, Callable] = {}


def register(name: str):
    def deco(fn):
        REGISTRY[name] = fn
        return fn

    return deco


def run_validation(name: str, quick: bool, out: Path) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    result = REGISTRY[name](quick=quick, out=out)
    result["name"] = name
    result["quick"] = quick
    result["wall_seconds"] = time.perf_counter() - t0
    (out / f"{name}.json").write_text(json.dumps(result, indent=2, default=float))
    return result


from . import fluid  # noqa: E402,F401  (registers coexistence, conservation and drop_stability)
from . import wall  # noqa: E402,F401  (registers contact_angle, sessile_evaporation and droplet_flow)
from . import particles  # noqa: E402,F401  (registers flow_past_sphere)
