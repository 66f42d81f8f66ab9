"""JSON that every reader accepts: the files coffeering writes (analysis.json, a validation's
NAME.json, a sweep's summary.json) hold no NaN or Infinity, which Python writes by default but
JSON does not have; a value that is not a finite number is written as null."""

from __future__ import annotations

import json
import math

import numpy as np


def _clean(x):
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, (str, type(None))):
        return x
    return _clean(float(x)) if hasattr(x, "__float__") else str(x)


def dumps(obj, indent: int | None = 2) -> str:
    """``obj`` as strict JSON (non-finite numbers as null, numpy values as plain ones)."""
    return json.dumps(_clean(obj), indent=indent, allow_nan=False)
