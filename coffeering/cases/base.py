from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import ConfigError

CASES: dict[str, Callable] = {}


@dataclass
class Domain:
    """The box: lower corner, lengths and periodicity per axis (3 entries; unused axes of a
    2D case have length 1 and are not periodic)."""

    lo: np.ndarray
    length: np.ndarray
    periodic: np.ndarray
    dim: int

    @classmethod
    def periodic_box(cls, lengths, dim: int) -> "Domain":
        L = np.ones(3)
        L[:dim] = lengths
        per = np.zeros(3, bool)
        per[:dim] = True
        return cls(lo=np.zeros(3), length=L, periodic=per, dim=dim)


@dataclass
class Built:
    state: object
    domain: Domain
    info: dict = field(default_factory=dict)


def register_case(name: str):
    def deco(fn):
        CASES[name] = fn
        return fn

    return deco


def build_case(case) -> Built:
    kind = case.case.kind
    if kind not in CASES:
        raise ConfigError(f"case.kind: unknown case '{kind}' (known: {', '.join(sorted(CASES))})")
    return CASES[kind](case)
