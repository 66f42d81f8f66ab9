"""Checkpoints: the whole state of a run, enough to continue it bit for bit.

A checkpoint of ``RUN.h5`` is ``RUN.ckpt.h5`` beside it.  It is written to ``RUN.ckpt.h5.tmp``,
flushed to disk (fsync) and renamed over the old one, so at every moment the checkpoint on disk
is a complete one: a run killed while writing keeps the previous checkpoint.

Layout::

    /               attrs: coffeering_version, case (resolved YAML), step, time, created, json
                    (the simulation's scalars, the runner's schedule and the run file's row counts)
    /state/         every per-particle array of sim.state (live part [..., :n], the order kept:
                    the cell order of the last sort, so sums run in the same order on resume)
    /bodies/        every array of sim.bodies       /points/  every array of sim.points
    /params/SECTION attrs: the parameter record's fields (physics.params.Params) by name, grouped
                    by the case file's section (fluid, numerics, thermal, body, wall, top).
                    (Checkpoints before the record hold a vector /par instead; it is read by its
                    old layout, physics.params.LEGACY_VECTOR.)

The particle order matters for bit-identity: the pair sums are taken in memory order, and the
counting sort is stable, so a resumed run that starts from the saved order sorts and sums
exactly as the uninterrupted one does.
"""

from __future__ import annotations

import datetime
import json
import os
from pathlib import Path

import h5py

from .. import __version__
from ..errors import ConfigError


def checkpoint_path(run_path) -> Path:
    from .paths import RunPaths

    return RunPaths.of(run_path).checkpoint


def write_checkpoint(data: dict, run_path, runner: dict) -> Path:
    """Write a simulation's checkpoint data (``Simulation.checkpoint_data``: the case, the live
    state arrays, the bodies' and points' arrays, the parameter record and the JSON-able
    metadata) and the runner's own state ``runner`` (JSON-able) as the checkpoint of
    ``run_path``."""
    out = checkpoint_path(run_path)
    tmp = out.with_name(out.name + ".tmp")
    meta = {**data["meta"], "runner": runner}
    with h5py.File(tmp, "w") as f:
        f.attrs["coffeering_version"] = __version__
        f.attrs["case"] = data["case_yaml"]
        f.attrs["step"] = meta["step"]
        f.attrs["time"] = meta["t"]
        f.attrs["created"] = datetime.datetime.now(datetime.timezone.utc).isoformat()
        g = f.create_group("state")
        for name, arr in data["state"].items():
            g.create_dataset(name, data=arr)
        for label in ("bodies", "points"):
            if data[label] is None:
                continue
            g = f.create_group(label)
            for k, v in data[label].items():
                g.create_dataset(k, data=v)
        g = f.create_group("params")
        for section, fields in data["params"].items():
            r = g.create_group(section)
            for k, v in fields.items():
                r.attrs[k] = v
        f.attrs["json"] = json.dumps(meta, default=float)
        f.flush()
        os.fsync(f.id.get_vfd_handle())
    os.replace(tmp, out)  # atomic: the checkpoint on disk is always a whole one
    return out


def _params(f) -> dict:
    """The parameter record by name, {section: {field: value}}, from /params or, in a checkpoint
    written before the record, from the vector /par."""
    from ..physics import params as P

    if "params" not in f:
        return P.as_sections(P.from_legacy_vector(f["par"][()]))  # a ValueError names the layout it lacks
    g = f["params"]
    return {name: {k: v.item() for k, v in g[name].attrs.items()} for name in g}


def read_checkpoint(run_path, arrays: bool = True) -> dict:
    """The checkpoint of ``run_path`` as {"case_yaml", "meta", "state", "bodies", "points", "params"};
    with ``arrays=False`` only the case and the metadata (what the CLI needs before the run)."""
    p = checkpoint_path(run_path)
    if not p.exists():
        raise ConfigError(f"--resume {run_path}: no checkpoint ({p.name}) beside it")
    bad = f"--resume {run_path}: the checkpoint {p}"
    try:
        f = h5py.File(p, "r")
    except OSError:
        raise ConfigError(f"{bad} is not an HDF5 file (damaged or foreign)") from None
    try:
        with f:
            missing = [k for k in ("case", "json") if k not in f.attrs]
            missing += [k for k in ("params", "state") if k not in f and not (k == "params" and "par" in f)]
            if missing:
                raise ConfigError(f"{bad} is incomplete: it has no {', '.join(missing)}")
            data = {"case_yaml": str(f.attrs["case"]), "meta": json.loads(f.attrs["json"])}
            need = ("t", "step", "dt", "n", "capacity", "budget", "e0", "next_pid", "conduction", "runner")
            lost = [k for k in need if k not in data["meta"]] if isinstance(data["meta"], dict) else list(need)
            if lost:
                raise ConfigError(f"{bad} is damaged: its metadata lacks {', '.join(lost)}")
            if arrays:
                data["params"] = _params(f)
                for label in ("state", "bodies", "points"):
                    data[label] = {k: f[label][k][()] for k in f[label]} if label in f else None
    except (OSError, KeyError, ValueError, TypeError, AttributeError) as exc:
        raise ConfigError(f"{bad} cannot be read ({type(exc).__name__}: {exc})") from None
    return data
