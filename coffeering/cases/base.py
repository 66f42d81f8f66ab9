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
    #: a heated no-slip wall at the bottom of the last axis (lo); an open top at ``top_height``
    #: above it with a buffer layer of ``buffer`` above that (the box's last length spans both)
    wall: bool = False
    top: bool = False
    top_height: float = 0.0
    buffer: float = 0.0

    @property
    def normal_axis(self) -> int:
        return self.dim - 1

    @property
    def wall_pos(self) -> float:
        return float(self.lo[self.dim - 1])

    @property
    def top_pos(self) -> float:
        return float(self.lo[self.dim - 1] + self.top_height)

    @classmethod
    def periodic_box(cls, lengths, dim: int) -> "Domain":
        L = np.ones(3)
        L[:dim] = lengths
        per = np.zeros(3, bool)
        per[:dim] = True
        return cls(lo=np.zeros(3), length=L, periodic=per, dim=dim)

    @classmethod
    def wall_box(cls, lengths, dim: int, buffer: float) -> "Domain":
        """Periodic along the wall, a wall at 0, an open top at the last length and a buffer
        layer of thickness ``buffer`` above it."""
        L = list(lengths)
        top = float(L[-1])
        L[-1] = top + buffer
        d = cls.periodic_box(L, dim)
        d.periodic[dim - 1] = False
        d.wall = True
        d.top = True
        d.top_height = top
        d.buffer = float(buffer)
        return d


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
    from .size import check_size

    check_size(case)  # before any lattice is allocated
    return CASES[kind](case)
