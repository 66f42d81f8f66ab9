"""HDF5 run files and their XDMF companion.

Layout of ``run.h5`` (every array in the dimensionless units of docs/model.md §2)::

    /                      attrs: coffeering_version, backend, precision, threads, numba_version,
                                  command_line, created, dim, units, case (resolved YAML),
                                  info (JSON), summary (JSON, at the end)
    /snapshots/NNNNNN/     attrs: time, step, n_particles
        position (N, d)  velocity (N, d)  density  temperature  internal_energy
        smoothing_length  mass  pressure  kind  id
    /totals/               one row per record: time, step, n_particles, mass, momentum (d),
                           kinetic_energy, internal_energy, total_energy, and the budget
                           (sim.Budget): mass_out, mass_in, energy_out, energy_in, wall_heat,
                           wall_work, top_work, body_work, solid_work, contact_work (cumulative
                           since t = 0)
    /snapshots/NNNNNN/points/   with point particles: position (Np, d), velocity (Np, d), state
                           (0 suspended, 1 deposited, 2 escaped), id
    /snapshots/NNNNNN/bodies/   with rigid bodies: centre (B, d), velocity (B, d), orientation
                           (2D: angle (B, 1); 3D: rotation matrix (B, 3, 3)), angular_velocity
                           (2D (B, 1), 3D (B, 3)), force (B, d) of the fluid, radius, on_wall
                           (stuck to the wall), sliding (on it, sliding: wall_friction)
    /deposits/, /escapes/  point particles as they deposit on the wall / escape through the top,
                           appended (and flushed) when it happens: id, time, position (d)
    /droplet/              cases with a wall, one row per totals record (measure.py): time,
                           liquid_mass, volume, contact_radius, contact_angle, cap_angle, centroid (d),
                           mean_temperature, wall_layer_temperature, vapour_pressure,
                           ambient_pressure, pinned (1 while a hysteresis contact line is pinned)

Snapshot arrays are written in particle-id order; a snapshot's ``complete`` attribute is written
after its last dataset (readers take only marked ones: ``complete_snapshots``).  Each snapshot and
each batch of totals is flushed when written, so a run that stops, even by SIGKILL, keeps what it
wrote; ``failure`` (attr) says why a run stopped early, ``resumed`` (attr, JSON) lists
resumptions; the XDMF file beside it is rewritten after every snapshot, so ParaView opens a run in
progress too.
"""

from __future__ import annotations

import datetime
import json
import sys
from pathlib import Path

import h5py
import numpy as np

from .. import __version__

SNAPSHOT_FIELDS = {
    # name: (state attribute, is_vector)
    "position": ("pos", True),
    "velocity": ("vel", True),
    "density": ("rho", False),
    "temperature": ("T", False),
    "internal_energy": ("u", False),
    "smoothing_length": ("h", False),
    "mass": ("m", False),
    "kind": ("kind", False),
    "id": ("pid", False),
}

TOTAL_FIELDS = (
    "time",
    "step",
    "n_particles",
    "mass",
    "momentum",
    "kinetic_energy",
    "internal_energy",
    "total_energy",
    "mass_out",
    "mass_in",
    "energy_out",
    "energy_in",
    "wall_heat",
    "wall_work",
    "top_work",
    "body_work",
    "solid_work",
    "contact_work",
)
DROPLET_FIELDS = (
    "time",
    "liquid_mass",
    "volume",
    "contact_radius",
    "contact_angle",
    "cap_angle",
    "centroid",
    "mean_temperature",
    "wall_layer_temperature",
    "vapour_pressure",
    "ambient_pressure",
    "pinned",
)
INT_FIELDS = ("step", "n_particles")
#: the appended series of a run file and a dataset that counts their rows (a checkpoint stores
#: the counts, and a resumed run cuts each series back to them)
SERIES = {"totals": "time", "droplet": "time", "deposits": "id", "escapes": "id"}


class RunWriter:
    """Writes one run: snapshots, totals and provenance."""

    def __init__(
        self,
        path,
        case,
        backend,
        info: dict,
        dim: int,
        command_line: str | None = None,
        xdmf: bool = True,
        resume: dict | None = None,
    ):
        """A new run file at ``path``; with ``resume`` (the row counts of a checkpoint, see
        :meth:`counts`) the existing file is reopened and cut back to what it held at the
        checkpoint: snapshots, totals, droplet rows and events written after it are dropped (the
        resumed run writes them again)."""
        import numba

        from ..config import case_to_yaml

        self.path = Path(path)
        self.dim = dim
        self.xdmf = xdmf
        if resume is not None:
            self._reopen(resume, command_line)
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.f = h5py.File(self.path, "w")
        a = self.f.attrs
        a["coffeering_version"] = __version__
        a["backend"] = backend.name
        a["precision"] = backend.precision
        a["threads"] = getattr(backend, "threads", 0)
        a["numba_version"] = numba.__version__
        a["command_line"] = command_line if command_line is not None else " ".join(sys.argv)
        a["created"] = datetime.datetime.now(datetime.timezone.utc).isoformat()
        a["dim"] = dim
        a["case"] = case_to_yaml(case)
        a["info"] = json.dumps(info, default=float)
        a["units"] = "dimensionless: length 2.81e-9 m, time 1e-9 s, mass 1.247e-23 kg, temperature 562 K"
        self.snaps = self.f.create_group("snapshots")
        self._series("totals", TOTAL_FIELDS, ("momentum",))
        self._droplet = False
        self._snap_meta: list[tuple[str, float, int]] = []
        self.f.flush()

    def _reopen(self, counts: dict, command_line: str | None) -> None:
        self.f = h5py.File(self.path, "r+")
        f = self.f
        self.snaps = f["snapshots"]
        keep = int(counts["snapshots"])
        for name in sorted(self.snaps):
            if int(name) >= keep:
                del self.snaps[name]
        for group in SERIES:
            if group in f:
                k = int(counts.get(group, 0))
                for ds in f[group].values():
                    ds.resize(k, axis=0)
        self._droplet = "droplet" in f
        self._snap_meta = [
            (name, float(self.snaps[name].attrs["time"]), int(self.snaps[name].attrs["n_particles"]))
            for name in sorted(self.snaps)
        ]
        hist = json.loads(f.attrs.get("resumed", "[]"))
        hist.append(
            {
                "at_step": int(counts["step"]),
                "command_line": command_line or " ".join(sys.argv),
                "when": datetime.datetime.now(datetime.timezone.utc).isoformat(),
            }
        )
        f.attrs["resumed"] = json.dumps(hist)
        if "summary" in f.attrs:
            del f.attrs["summary"]
        f.flush()

    def counts(self, step: int) -> dict:
        """Rows of each series now (a checkpoint stores them to cut the file back on resume)."""
        out = {"step": step, "snapshots": len(self._snap_meta)}
        for group, key in SERIES.items():
            if group in self.f:
                out[group] = int(self.f[group][key].shape[0])
        return out

    def fail(self, message: str) -> None:
        """Record why the run stopped (the last good snapshot stays the last one)."""
        self.f.attrs["failure"] = message
        self.f.flush()

    # ------------------------------------------------------------------------------
    def snapshot(
        self, state, time: float, step: int, pressure: np.ndarray | None = None, points=None, bodies=None
    ) -> None:
        n = state.n
        order = np.argsort(state.pid[:n], kind="stable")
        name = f"{len(self._snap_meta):06d}"
        g = self.snaps.create_group(name)
        g.attrs["time"] = time
        g.attrs["step"] = step
        g.attrs["n_particles"] = n
        for key, (attr, vec) in SNAPSHOT_FIELDS.items():
            arr = getattr(state, attr)
            data = arr[: self.dim, :n][:, order].T if vec else arr[:n][order]
            g.create_dataset(key, data=np.ascontiguousarray(data))
        if pressure is not None:
            g.create_dataset("pressure", data=pressure[:n][order])
        if points is not None:
            pg = g.create_group("points")
            pg.create_dataset("position", data=np.ascontiguousarray(points.pos[: self.dim].T))
            pg.create_dataset("velocity", data=np.ascontiguousarray(points.vel[: self.dim].T))
            pg.create_dataset("state", data=points.state)
            pg.create_dataset("id", data=points.pid)
        if bodies is not None:
            bg = g.create_group("bodies")
            d = self.dim
            bg.create_dataset("centre", data=np.ascontiguousarray(bodies.X[:d].T))
            bg.create_dataset("velocity", data=np.ascontiguousarray(bodies.V[:d].T))
            bg.create_dataset("orientation", data=bodies.orientation())
            bg.create_dataset("angular_velocity", data=bodies.omega[2:3].T.copy() if d == 2 else bodies.omega.T.copy())
            bg.create_dataset("force", data=np.ascontiguousarray(bodies.force[:d].T))
            bg.create_dataset("radius", data=bodies.radius)
            bg.create_dataset("on_wall", data=bodies.on_wall)
            bg.create_dataset("sliding", data=bodies.sliding)
        g.attrs["complete"] = True  # written last: a snapshot cut short by a kill has no mark
        self._snap_meta.append((name, time, n))
        self.f.flush()
        if self.xdmf:
            write_xdmf(self.path, self._snap_meta, self.dim)

    def _series(self, group: str, fields, vectors) -> None:
        g = self.f.create_group(group)
        for name in fields:
            vec = name in vectors
            g.create_dataset(
                name,
                shape=(0, self.dim) if vec else (0,),
                maxshape=(None, self.dim) if vec else (None,),
                dtype="i8" if name in INT_FIELDS else "f8",
                chunks=True,
            )

    def _append(self, group: str, fields, vectors, row: dict) -> None:
        g = self.f[group]
        for name in fields:
            if name not in g:  # a run resumed into a file written before the field existed
                continue
            ds = g[name]
            k = ds.shape[0]
            ds.resize(k + 1, axis=0)
            val = row.get(name, np.nan)
            ds[k] = np.asarray(val, float)[: self.dim] if name in vectors else val

    def totals(self, time: float, step: int, totals: dict, droplet: dict | None = None) -> None:
        """One row of the totals (and, for cases with a wall, the droplet measures)."""
        self._append("totals", TOTAL_FIELDS, ("momentum",), {"time": time, "step": step, **totals})
        if droplet is not None:
            if not self._droplet:
                self._series("droplet", DROPLET_FIELDS, ("centroid",))
                self._droplet = True
            self._append("droplet", DROPLET_FIELDS, ("centroid",), {"time": time, **droplet})
        self.f.flush()

    def point_events(self, points, idx) -> None:
        """Append the point particles ``idx`` that just deposited or escaped to /deposits or /escapes."""
        for group, code in (("deposits", 1), ("escapes", 2)):
            sel = [i for i in idx if points.state[i] == code]
            if not sel:
                continue
            if group not in self.f:
                g = self.f.create_group(group)
                g.create_dataset("id", shape=(0,), maxshape=(None,), dtype="i8", chunks=True)
                g.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8", chunks=True)
                g.create_dataset("position", shape=(0, self.dim), maxshape=(None, self.dim), dtype="f8", chunks=True)
            g = self.f[group]
            k = g["id"].shape[0]
            m = len(sel)
            for name in ("id", "time", "position"):
                g[name].resize(k + m, axis=0)
            g["id"][k:] = points.pid[sel]
            g["time"][k:] = points.event_time[sel]
            g["position"][k:] = points.pos[: self.dim, sel].T
        self.f.flush()

    def flush(self) -> None:
        self.f.flush()

    def close(self, summary: dict | None = None) -> None:
        if summary is not None:
            self.f.attrs["summary"] = json.dumps(summary, default=float)
        self.f.close()


def write_xdmf(h5path: Path, snaps, dim: int) -> Path:
    """An XDMF 3 temporal collection of point clouds referencing the HDF5 datasets."""
    h5name = h5path.name
    geom = "XY" if dim == 2 else "XYZ"
    lines = [
        '<?xml version="1.0" ?>',
        '<Xdmf Version="3.0">',
        "  <Domain>",
        '    <Grid Name="particles" GridType="Collection" CollectionType="Temporal">',
    ]
    for name, t, n in snaps:
        base = f"{h5name}:/snapshots/{name}"
        lines += [
            f'      <Grid Name="step_{name}" GridType="Uniform">',
            f'        <Time Value="{t:.17g}"/>',
            f'        <Topology TopologyType="Polyvertex" NumberOfElements="{n}" NodesPerElement="1"/>',
            f'        <Geometry GeometryType="{geom}">',
            f'          <DataItem Dimensions="{n} {dim}" NumberType="Float" Precision="8" '
            f'Format="HDF">{base}/position</DataItem>',
            "        </Geometry>",
            '        <Attribute Name="velocity" AttributeType="Vector" Center="Node">',
            f'          <DataItem Dimensions="{n} {dim}" NumberType="Float" Precision="8" '
            f'Format="HDF">{base}/velocity</DataItem>',
            "        </Attribute>",
        ]
        for key in ("density", "temperature", "internal_energy", "smoothing_length", "mass", "pressure"):
            lines += [
                f'        <Attribute Name="{key}" AttributeType="Scalar" Center="Node">',
                f'          <DataItem Dimensions="{n}" NumberType="Float" Precision="8" '
                f'Format="HDF">{base}/{key}</DataItem>',
                "        </Attribute>",
            ]
        for key, prec in (("kind", 4), ("id", 8)):
            lines += [
                f'        <Attribute Name="{key}" AttributeType="Scalar" Center="Node">',
                f'          <DataItem Dimensions="{n}" NumberType="Int" Precision="{prec}" '
                f'Format="HDF">{base}/{key}</DataItem>',
                "        </Attribute>",
            ]
        lines.append("      </Grid>")
    lines += ["    </Grid>", "  </Domain>", "</Xdmf>", ""]
    from .paths import RunPaths

    out = RunPaths.of(h5path).xdmf
    tmp = out.with_suffix(".xdmf.tmp")
    tmp.write_text("\n".join(lines))
    tmp.replace(out)  # atomic: a reader never sees half a file
    return out


def run_header(path, need_snapshot: bool = True, flag: str = "") -> dict:
    """What a reader needs to trust a run file before it reads it: {"case" (dict), "info",
    "dim", "snapshots" (the complete ones' names), "finished" (a summary and no failure),
    "summary"}.  Anything wrong (missing, empty, not HDF5, not a coffeering run file, a damaged
    attribute, no complete snapshot when one is needed) is a one-line ConfigError that names the
    file and what is wrong."""
    import yaml

    from ..errors import ConfigError

    path = Path(path)
    where = f"{flag} {path}" if flag else str(path)
    if not path.is_file():
        raise ConfigError(f"{where}: no such file")
    if path.stat().st_size == 0:
        raise ConfigError(f"{where}: the run file is empty (a run killed before its first write?)")
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise ConfigError(f"{where}: not an HDF5 file") from None
    with f:
        missing = [k for k in ("case", "info", "dim") if k not in f.attrs]
        missing += [] if isinstance(f.get("snapshots"), h5py.Group) else ["snapshots"]
        if missing:
            raise ConfigError(f"{where}: not a complete coffeering run file (it has no {', '.join(missing)})")
        try:
            case = yaml.safe_load(str(f.attrs["case"]))
            info = json.loads(f.attrs["info"])
            dim = int(f.attrs["dim"])
            summary = json.loads(f.attrs["summary"]) if "summary" in f.attrs else None
            names = complete_snapshots(f)
        except (ValueError, TypeError, KeyError, OSError, yaml.YAMLError) as exc:
            raise ConfigError(f"{where}: the run file is damaged ({type(exc).__name__}: {exc})") from None
        if not isinstance(case, dict) or not isinstance(info, dict):
            raise ConfigError(f"{where}: the run file is damaged (its case or info attribute is not a mapping)")
        if need_snapshot and not names:
            raise ConfigError(f"{where}: the run file holds no complete snapshot (a run killed during its first?)")
        return {
            "case": case,
            "info": info,
            "dim": dim,
            "snapshots": names,
            "summary": summary,
            "finished": summary is not None and "failure" not in f.attrs,
        }


def complete_snapshots(f) -> list[str]:
    """Names of the snapshots of an open run file that were written to the end, in order (a run
    killed while writing one leaves it without its ``complete`` mark)."""
    return [k for k in sorted(f["snapshots"].keys()) if f["snapshots"][k].attrs.get("complete", False)]


def read_snapshot(path, index: int = -1) -> dict:
    """A snapshot as a dict of arrays plus its time and step (index -1: the last complete one)."""
    with h5py.File(path, "r") as f:
        names = complete_snapshots(f)
        g = f["snapshots"][names[index]]
        out = {k: g[k][()] for k in g.keys()}
        out["time"] = float(g.attrs["time"])
        out["step"] = int(g.attrs["step"])
    return out


def read_totals(path) -> dict:
    with h5py.File(path, "r") as f:
        return {k: f["totals"][k][()] for k in f["totals"].keys()}


def read_droplet(path) -> dict:
    """The droplet-measure time series (empty for cases without a wall)."""
    with h5py.File(path, "r") as f:
        if "droplet" not in f:
            return {}
        return {k: f["droplet"][k][()] for k in f["droplet"].keys()}
