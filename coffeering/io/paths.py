"""Every path a run or a sweep writes, decided in one place.

A run file ``RUN.h5`` has two companions beside it: ``RUN.xdmf`` (for ParaView, unless
``output.xdmf`` is false) and ``RUN.ckpt.h5`` (its checkpoint); each is written to ``NAME.tmp``
first and renamed.  :func:`run_paths` refuses an output that would make two of them one file (an
``--out`` that is not ``*.h5``, or that is itself a checkpoint's name); :func:`claim_run` refuses,
without ``--overwrite``, any of them that exists, so a run never replaces a file it was not told
to.  Names that become paths (a case's ``name``, a sweep's and its cases') are slugs:
:func:`check_slug`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError

_SLUG = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.=+-]*")


def check_slug(name: str, what: str) -> str:
    """``name`` if it can be one path component (letters, digits and ``_ . = + -``, not starting
    with a dot or a dash: no separator, no ``.`` or ``..``, no hidden file), else a ConfigError."""
    if not isinstance(name, str) or not _SLUG.fullmatch(name) or len(name) > 200:
        raise ConfigError(
            f"{what} {name!r}: not a usable name (letters, digits, '_', '.', '=', '+', '-'; "
            "no '/', not starting with '.' or '-', at most 200 characters): it becomes a file name"
        )
    return name


@dataclass(frozen=True)
class RunPaths:
    """The files of one run."""

    run: Path
    xdmf: Path
    checkpoint: Path

    @classmethod
    def of(cls, out) -> "RunPaths":
        """The companions of ``out`` (unchecked: run_paths checks a user's name)."""
        out = Path(out)
        return cls(out, out.with_suffix(".xdmf"), out.with_name(out.stem + ".ckpt.h5"))

    def written(self, xdmf: bool = True) -> list[Path]:
        """The files the run will write (the XDMF only when it writes one)."""
        return [self.run, *([self.xdmf] if xdmf else []), self.checkpoint]


def run_paths(out, flag: str = "--out") -> RunPaths:
    """The run file ``out`` (``*.h5``) and its companions; refuses a name whose companions would
    coincide with it or with another run's files."""
    out = Path(out)
    if out.suffix != ".h5" or out.name.endswith(".ckpt.h5") or out.name == ".h5":
        raise ConfigError(
            f"{flag} {out}: a run file's name must end in .h5 (and not .ckpt.h5, a checkpoint's): "
            f"its XDMF and checkpoint go beside it as NAME.xdmf and NAME.ckpt.h5"
        )
    return RunPaths.of(out)


def claim_run(paths: RunPaths, *, xdmf: bool, overwrite: bool, flag: str = "--out") -> None:
    """Refuse to start a new run over existing files (any of them) unless ``overwrite``."""
    for p in paths.written(xdmf):
        if p.is_dir():
            raise ConfigError(f"{flag} {paths.run}: {p} is a directory")
    if overwrite:
        return
    there = [p for p in paths.written(xdmf) if p.exists()]
    if there:
        names = ", ".join(str(p) for p in there)
        raise ConfigError(
            f"{flag} {paths.run}: {names} exist{'s' if len(there) == 1 else ''} (--overwrite replaces "
            f"{'it' if len(there) == 1 else 'them'}; --resume {paths.run} continues a run)"
        )


def inside(base: Path, path: Path, what: str) -> Path:
    """``path`` if it lies inside ``base`` (both resolved), else a ConfigError."""
    b, p = Path(base).resolve(), Path(path).resolve()
    if p != b and b not in p.parents:
        raise ConfigError(f"{what} {path}: would be written outside {base}")
    return path
