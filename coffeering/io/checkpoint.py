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
    /par            the parameter vector of the loop shells

The particle order matters for bit-identity: the pair sums are taken in memory order, and the
counting sort is stable, so a resumed run that starts from the saved order sorts and sums
exactly as the uninterrupted one does.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import os
from pathlib import Path

import h5py
import numpy as np

from .. import __version__
from ..errors import ConfigError

#: the State's per-particle arrays a checkpoint holds (all of them: the work arrays of the last
#: evaluation too, which the first half kick and the books of the next step read)
from ..state import PERSISTENT, WORK

STATE_ARRAYS = PERSISTENT + WORK + ("pairs",)


def checkpoint_path(run_path) -> Path:
    from .paths import RunPaths

    return RunPaths.of(run_path).checkpoint


def _arrays(obj) -> dict:
    """The ndarray and plain scalar fields of a dataclass instance."""
    arrays, scalars = {}, {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, np.ndarray):
            arrays[f.name] = v
        elif isinstance(v, (bool, int, float, np.integer, np.floating, np.bool_)):
            scalars[f.name] = v.item() if hasattr(v, "item") else v
    return arrays, scalars


def write_checkpoint(sim, run_path, runner: dict) -> Path:
    """Write the checkpoint of ``sim`` (and the runner's own state ``runner``, JSON-able)."""
    from ..config import case_to_yaml

    out = checkpoint_path(run_path)
    tmp = out.with_name(out.name + ".tmp")
    st = sim.state
    n = st.n
    meta = {
        "t": sim.t,
        "step": sim.step,
        "dt": sim.dt,
        "next_pid": sim.next_pid,
        "n": n,
        "capacity": st.capacity,
        "budget": sim.budget.as_dict(),
        "contact_line": sim.contact_line,
        "e0": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in sim.e0.items()},
        "conduction": bool(sim.backend.conduction),
        "stage_seconds": dict(sim.backend.stage_seconds),
        "pair_counts": dict(sim.backend.pair_counts),
        "runner": runner,
    }
    with h5py.File(tmp, "w") as f:
        f.attrs["coffeering_version"] = __version__
        f.attrs["case"] = case_to_yaml(sim.case)
        f.attrs["step"] = sim.step
        f.attrs["time"] = sim.t
        f.attrs["created"] = datetime.datetime.now(datetime.timezone.utc).isoformat()
        g = f.create_group("state")
        for name in STATE_ARRAYS:
            arr = getattr(st, name)
            if arr is not None:
                g.create_dataset(name, data=arr[..., :n])
        for label, obj in (("bodies", sim.bodies), ("points", sim.points)):
            if obj is None:
                continue
            arrays, scalars = _arrays(obj)
            g = f.create_group(label)
            for k, v in arrays.items():
                g.create_dataset(k, data=v)
            meta[label] = scalars
        f.create_dataset("par", data=sim.backend.par)
        f.attrs["json"] = json.dumps(meta, default=float)
        f.flush()
        os.fsync(f.id.get_vfd_handle())
    os.replace(tmp, out)  # atomic: the checkpoint on disk is always a whole one
    return out


def read_checkpoint(run_path, arrays: bool = True) -> dict:
    """The checkpoint of ``run_path`` as {"case_yaml", "meta", "state", "bodies", "points", "par"};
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
            missing += [k for k in ("par", "state") if k not in f]
            if missing:
                raise ConfigError(f"{bad} is incomplete: it has no {', '.join(missing)}")
            data = {"case_yaml": str(f.attrs["case"]), "meta": json.loads(f.attrs["json"])}
            need = ("t", "step", "dt", "n", "capacity", "budget", "e0", "next_pid", "conduction", "runner")
            lost = [k for k in need if k not in data["meta"]] if isinstance(data["meta"], dict) else list(need)
            if lost:
                raise ConfigError(f"{bad} is damaged: its metadata lacks {', '.join(lost)}")
            if arrays:
                data["par"] = f["par"][()]
                for label in ("state", "bodies", "points"):
                    data[label] = {k: f[label][k][()] for k in f[label]} if label in f else None
    except (OSError, KeyError, ValueError, TypeError, AttributeError) as exc:
        raise ConfigError(f"{bad} cannot be read ({type(exc).__name__}: {exc})") from None
    return data


def restore(sim, data: dict) -> None:
    """Put a checkpoint's state into a freshly built ``sim`` of the same case."""
    from ..sim import Budget

    meta = data["meta"]
    st = sim.state
    st.reserve(int(meta["capacity"]))
    n = int(meta["n"])
    for name, arr in data["state"].items():
        getattr(st, name)[..., :n] = arr
    st.n = n
    for label in ("bodies", "points"):
        obj = getattr(sim, label)
        saved = data[label]
        if (obj is None) != (saved is None):
            raise ConfigError(f"the checkpoint's {label} do not match the case")
        if obj is None:
            continue
        for k, v in saved.items():
            setattr(obj, k, v.copy())
        for k, v in meta.get(label, {}).items():
            setattr(obj, k, v)
    sim.par[:] = data["par"]
    sim.backend.par[:] = data["par"]
    sim.backend.conduction = bool(meta["conduction"])
    sim.t = float(meta["t"])
    sim.step = int(meta["step"])
    sim.dt = float(meta["dt"])
    sim.next_pid = int(meta["next_pid"])
    sim.budget = Budget(**meta["budget"])
    sim.contact_line.update(meta.get("contact_line", {}))
    sim.e0 = {k: (np.asarray(v) if isinstance(v, list) else v) for k, v in meta["e0"].items()}
    sim.backend.stage_seconds.update(meta.get("stage_seconds", {}))
    sim.backend.pair_counts.update(meta.get("pair_counts", {}))
    sim.new_events = []
