"""``coffeering analyze``: what the drops left on the wall (docs/model.md §8).

For each run file: the radial histogram of the deposit about the drop's initial centroid (in the
wall plane; periodic-aware), normalised per unit length in 2D (both sides of the centre counted
together, so a uniform deposit of n per unit length reads n) or per unit area in 3D; deposits per
time window and their mean distance from the centroid; the deposit map coloured by deposition
time; volume, contact radius and contact angle against time; the ring measures (peak radius, also
over the largest contact radius the drop reached; ring width as the full width at half maximum
around the peak; ring-to-centre ratio: the peak's density over the mean density within half the
peak radius; the edge share, the deposit's share within 15 % of that radius, beside an even
coat's); counts suspended / deposited / escaped; where the particles still suspended are at
each snapshot (their median distance from the axis, also over the contact radius then); and
morphology figures of chosen snapshots (fluid coloured by density, vapour below the threshold
hidden, point particles drawn; a slice through the centre in 3D).  With several runs: total
deposited against mean deposition range, and the histograms overlaid, each labelled by its case.
"""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np

from .errors import ConfigError
from .io.hdf5 import complete_snapshots


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def load_run(path: Path) -> dict:
    from .io.hdf5 import run_header

    path = Path(path)
    head = run_header(path)
    case, info, dim, names = head["case"], head["info"], head["dim"], head["snapshots"]
    try:
        with h5py.File(path, "r") as f:
            run = {
                "path": str(path),
                "name": case.get("name", path.stem),
                "dim": dim,
                "info": info,
                "case": case,
                "box": info.get("box"),
            }
            for group in ("deposits", "escapes", "droplet"):
                run[group] = {k: f[group][k][()] for k in f[group]} if group in f else {}
            run["snapshot_times"] = [float(f["snapshots"][n].attrs["time"]) for n in names]
            # where the suspended point particles are at each snapshot (analyze_run's "suspended")
            run["suspended_positions"] = []
            for n in names:
                g = f["snapshots"][n]
                pts = g["points"] if "points" in g else None
                run["suspended_positions"].append(
                    pts["position"][()][pts["state"][()] == 0] if pts is not None else np.zeros((0, dim))
                )
            last = f["snapshots"][names[-1]]
            run["final_states"] = last["points"]["state"][()] if "points" in last else np.zeros(0, np.int8)
            run["n_points"] = int(run["final_states"].size)
    except (KeyError, OSError, ValueError) as exc:
        raise ConfigError(f"{path}: the run file is damaged ({type(exc).__name__}: {exc})") from None
    if not run["box"]:
        raise ConfigError(f"{path}: the run has no box information")
    return run


def _planar_distance(pos: np.ndarray, centre: np.ndarray, box, dim: int) -> np.ndarray:
    d = pos[:, : dim - 1] - centre[: dim - 1]
    L = np.asarray(box[: dim - 1], float)
    d -= L * np.round(d / L)
    return np.sqrt(np.sum(d * d, axis=1))


def analyze_run(run: dict, bins: int = 20, windows: int = 5) -> dict:
    dim = run["dim"]
    drop = run["droplet"]
    if drop and "centroid" in drop and len(drop["centroid"]):
        centre = np.asarray(drop["centroid"][0], float)
        r0 = float(drop["contact_radius"][0])
    else:
        centre = np.asarray(run["info"].get("centre", [0.0] * dim), float)
        r0 = 0.5 * float(run["info"].get("diameter", 1.0))
    dep = run["deposits"]
    pos = np.asarray(dep.get("position", np.zeros((0, dim))), float).reshape(-1, dim)
    t_dep = np.asarray(dep.get("time", np.zeros(0)), float)
    r = _planar_distance(pos, centre, run["box"], dim) if len(pos) else np.zeros(0)
    r_edge = max(1.5 * r0, float(r.max()) * 1.0001 if r.size else 0.0, 1e-9)
    edges = np.linspace(0.0, r_edge, bins + 1)
    counts, _ = np.histogram(r, bins=edges)
    if dim == 2:
        measure = 2.0 * np.diff(edges)  # both sides of the centre
        unit = "per unit length"
    else:
        measure = math.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
        unit = "per unit area"
    density = counts / measure
    centres = 0.5 * (edges[1:] + edges[:-1])
    ring = {
        "peak_radius": None,
        "ring_width": None,
        "ring_to_centre": None,
        "peak_over_max_contact_radius": None,
        "edge_share": None,
        "edge_share_even_coat": None,
        "edge_share_error": None,
    }
    if counts.sum() > 0:
        k = int(np.argmax(density))
        half = 0.5 * density[k]
        lo = k
        while lo > 0 and density[lo - 1] >= half:
            lo -= 1
        hi = k
        while hi < bins - 1 and density[hi + 1] >= half:
            hi += 1
        ring["peak_radius"] = float(centres[k])
        ring["ring_width"] = float(edges[hi + 1] - edges[lo])
        inner = centres < 0.5 * centres[k]
        centre_density = float(np.sum(counts[inner]) / np.sum(measure[inner])) if inner.any() else float("nan")
        ring["ring_to_centre"] = float(density[k] / centre_density) if centre_density > 0 else None
    t_end = float(max(run["snapshot_times"])) if run["snapshot_times"] else 0.0
    w_edges = np.linspace(0.0, max(t_end, float(t_dep.max()) if t_dep.size else 0.0, 1e-12), windows + 1)
    per_window = []
    for a, b in zip(w_edges[:-1], w_edges[1:], strict=False):
        sel = (t_dep >= a) & ((t_dep < b) | (b == w_edges[-1]) & (t_dep <= b))
        per_window.append(
            {
                "t0": float(a),
                "t1": float(b),
                "deposited": int(sel.sum()),
                "mean_distance": float(r[sel].mean()) if sel.any() else None,
            }
        )
    states = run["final_states"]
    counts_state = {
        "suspended": int(np.sum(states == 0)),
        "deposited": int(np.sum(states == 1)),
        "escaped": int(np.sum(states == 2)),
        "total": int(states.size),
    }
    series = _droplet_series(drop, dim)
    # the drop's measures are NaN where no drop was found: those rows do not count
    radii = np.asarray(series.get("contact_radius", []), float)
    r_max = float(np.nanmax(radii)) if np.isfinite(radii).any() else 0.0
    if ring["peak_radius"] is not None and r_max > 0:
        ring["peak_over_max_contact_radius"] = ring["peak_radius"] / r_max
    if r.size and r_max > 0:
        # a count, not a bin's peak: the share of the deposit within 15 % of the largest contact
        # radius, beside what an even coat of that footprint puts there (the outer 15 % of its
        # length in 2D, of its area in 3D) and the binomial standard error of that share.  With a
        # hundred particles the peak of twenty bins is mostly noise; this is not.
        x = r / r_max
        even = 0.15 if dim == 2 else 1.0 - 0.85**2
        ring["edge_share"] = float(np.mean((x >= 0.85) & (x <= 1.15)))
        ring["edge_share_even_coat"] = even
        ring["edge_share_error"] = float(math.sqrt(even * (1.0 - even) / r.size))
    return {
        "name": run["name"],
        "path": run["path"],
        "dim": dim,
        "centroid": centre.tolist(),
        "initial_contact_radius": r0,
        "max_contact_radius": r_max if r_max > 0 else None,
        "counts": counts_state,
        "total_deposited": int(len(r)),
        "mean_range": float(r.mean()) if r.size else None,
        "histogram": {"edges": edges.tolist(), "counts": counts.tolist(), "density": density.tolist(), "unit": unit},
        "ring": ring,
        "windows": per_window,
        "droplet": series,
        "suspended": _suspended_series(run, centre, series),
    }


def _suspended_series(run: dict, centre: np.ndarray, series: dict) -> dict:
    """Where the particles still suspended are, snapshot by snapshot: their number and their
    median and mean distance from the axis (the initial centroid, in the wall plane), also over
    the contact radius at that time (interpolated from the drop's series; null without one).
    Whether the flow carries them out to the line while it holds (a ring in the making) or the
    receding surface gathers them in shows here before any has deposited."""
    t = np.asarray(run["snapshot_times"], float)
    have_r = len(series.get("time", [])) > 0 and len(series.get("contact_radius", [])) > 0
    R = np.interp(t, series["time"], series["contact_radius"]) if have_r else np.full(t.size, np.nan)
    out = {"time": t.tolist(), "count": [], "median_distance": [], "mean_distance": [], "median_over_R": []}
    for pos, Rt in zip(run["suspended_positions"], R, strict=True):
        d = _planar_distance(np.asarray(pos, float).reshape(-1, run["dim"]), centre, run["box"], run["dim"])
        out["count"].append(int(d.size))
        med = float(np.median(d)) if d.size else None
        out["median_distance"].append(med)
        out["mean_distance"].append(float(d.mean()) if d.size else None)
        out["median_over_R"].append(med / float(Rt) if med is not None and np.isfinite(Rt) and Rt > 0 else None)
    return out


def _droplet_series(drop: dict, dim: int) -> dict:
    """The drop's series, with ``cap_angle``: the angle of the circular cap that has the liquid's
    volume on the measured contact radius (measure.cap_angle; the run's own measure, from the
    liquid's SPH volume), beside the fitted one."""
    from .measure import cap_angle

    keys = ("time", "volume", "contact_radius", "contact_angle", "cap_angle")
    out = {k: np.asarray(drop[k]).tolist() for k in keys if k in drop}
    if "cap_angle" not in out and "volume" in out and "contact_radius" in out:
        # a run file from before the measure: from the volume at the initial liquid density
        out["cap_angle"] = [cap_angle(dim, v, r) for v, r in zip(out["volume"], out["contact_radius"], strict=True)]
    return out


def _morphology(run: dict, times, out: Path, stem: str) -> list[str]:
    """Snapshot figures like the study's morphology figures: the liquid coloured by density (the
    vapour below the phases' mid density hidden), rigid bodies drawn as circles (in 3D those cut by
    the slice, at their chord radius), point particles by state; 3D: a slice through the drop's
    centre, normal to y.  One window for every time: the initial drop's diameter D, 1.5 D wide and
    D high, so the snapshots compare."""
    plt = _plt()
    written = []
    dim = run["dim"]
    info = run["info"]
    thr = 0.5 * (info["rho_l_binodal"] + info["rho_v_binodal"])
    if "diameter" in info:  # a drop: framed about its axis, 1.5 D wide and D tall
        centre = np.asarray(info["centre"], float)
        half, top = 0.75 * float(info["diameter"]), float(info["diameter"])
    else:  # a film (film_on_wall): the whole width, up to 2.5 film thicknesses
        box = np.asarray(info["box"], float)
        centre = 0.5 * box
        half, top = 0.5 * float(box[0]), 2.5 * float(info["film_thickness"])
    with h5py.File(run["path"], "r") as f:
        names = complete_snapshots(f)
        snap_t = np.array([f["snapshots"][n].attrs["time"] for n in names])
        for t in times:
            g = f["snapshots"][names[int(np.argmin(np.abs(snap_t - t)))]]
            pos = g["position"][()]
            rho = g["density"][()]
            kind = g["kind"][()]
            keep = (rho > thr) & (kind == 0)
            if dim == 3:  # a slice through the centre, normal to y
                c = centre
                keep &= np.abs(pos[:, 1] - c[1]) < info["dx"]
                xs, ys = pos[:, 0], pos[:, 2]
            else:
                xs, ys = pos[:, 0], pos[:, 1]
            cx = float(centre[0])
            fig, ax = plt.subplots(figsize=(6.4, 3.4))
            sc = ax.scatter(xs[keep], ys[keep], c=rho[keep], s=6, cmap="Blues", vmin=thr)
            if "bodies" in g:
                bc = g["bodies"]["centre"][()]
                br = g["bodies"]["radius"][()]
                for k in range(len(br)):
                    r = float(br[k])
                    if dim == 3:
                        off = abs(bc[k, 1] - centre[1])
                        if off >= r:
                            continue
                        r = float(np.sqrt(r * r - off * off))
                    bx, by = bc[k, 0], bc[k, dim - 1]
                    ax.add_patch(plt.Circle((bx, by), r, facecolor="0.55", edgecolor="k", lw=0.6, zorder=3))
            if "points" in g:
                pp = g["points"]["position"][()]
                st = g["points"]["state"][()]
                pk = np.ones(len(pp), bool)
                if dim == 3:
                    pk = np.abs(pp[:, 1] - c[1]) < 2 * info["dx"]
                py = pp[:, 2] if dim == 3 else pp[:, 1]
                for code, col, lab in ((0, "orange", "suspended"), (1, "red", "deposited")):
                    s = pk & (st == code)
                    ax.scatter(pp[s, 0], py[s], s=4, c=col, label=lab)
                ax.legend(fontsize=7, loc="upper right")
            fig.colorbar(sc, ax=ax, label="density")
            ax.set_xlim(cx - half, cx + half)
            ax.set_ylim(0.0, top)
            ax.set_aspect("equal")
            ax.set_title(f"{run['name']}, t = {float(g.attrs['time']):.3g}")
            _save(fig, out, f"{stem}_morphology_t{float(g.attrs['time']):.3g}.png", written)
    return written


def _save(fig, out: Path, name: str, files: list) -> None:
    plt = _plt()
    fig.tight_layout()
    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    files.append(name)


def write_figures(run: dict, res: dict, out: Path, stem: str, times) -> list[str]:
    plt = _plt()
    files: list[str] = []
    h = res["histogram"]
    e = np.array(h["edges"])
    fig, ax = plt.subplots(figsize=(5, 3.4))
    ax.step(e[:-1], h["density"], where="post")
    ax.set_xlabel("distance from the drop's centroid")
    ax.set_ylabel(f"deposits {h['unit']}")
    ax.set_title(f"{res['name']}: radial deposit")
    _save(fig, out, f"{stem}_radial.png", files)

    w = res["windows"]
    fig, ax = plt.subplots(figsize=(5, 3.4))
    mid = [0.5 * (x["t0"] + x["t1"]) for x in w]
    ax.bar(mid, [x["deposited"] for x in w], width=0.8 * (w[0]["t1"] - w[0]["t0"]))
    ax.set_xlabel("time")
    ax.set_ylabel("deposited per window")
    ax2 = ax.twinx()
    ax2.plot(mid, [x["mean_distance"] if x["mean_distance"] is not None else np.nan for x in w], "ro-")
    ax2.set_ylabel("mean distance", color="r")
    _save(fig, out, f"{stem}_windows.png", files)

    dep = run["deposits"]
    fig, ax = plt.subplots(figsize=(5, 3.4))
    if dep:
        p = np.asarray(dep["position"])
        y = p[:, 1] if run["dim"] == 3 else np.zeros(len(p))
        sc = ax.scatter(p[:, 0], y, c=dep["time"], s=8, cmap="viridis")
        fig.colorbar(sc, ax=ax, label="deposition time")
    ax.set_xlabel("x")
    ax.set_ylabel("y" if run["dim"] == 3 else "(2D: on the wall)")
    ax.set_title(f"{res['name']}: deposit map")
    _save(fig, out, f"{stem}_deposit_map.png", files)

    d = res["droplet"]
    if d:
        fig, axs = plt.subplots(1, 3, figsize=(10, 3))
        for ax, k in zip(axs, ("volume", "contact_radius", "contact_angle"), strict=True):
            ax.plot(d["time"], d[k], label="fitted" if k == "contact_angle" else None)
            ax.set_xlabel("time")
            ax.set_ylabel(k.replace("_", " "))
        if "cap_angle" in d:
            axs[2].plot(d["time"], d["cap_angle"], label="cap of the volume on R")
            axs[2].legend(fontsize=7)
        for ax, k in zip(axs[1:], ("contact_radius", "contact_angle"), strict=True):
            if not np.isfinite(np.asarray(d[k], float)).any():  # a film (film_on_wall)
                ax.text(0.5, 0.5, "no contact line", ha="center", va="center", transform=ax.transAxes)
        _save(fig, out, f"{stem}_droplet.png", files)
    s = res["suspended"]
    if any(c > 0 for c in s["count"]):
        fig, ax = plt.subplots(figsize=(5, 3.4))
        nan = lambda v: [np.nan if x is None else x for x in v]  # noqa: E731
        ax.plot(s["time"], nan(s["median_distance"]), label="median distance")
        if d and "contact_radius" in d:
            ax.plot(d["time"], d["contact_radius"], "k--", lw=0.8, label="contact radius")
        ax.set_xlabel("time")
        ax.set_ylabel("distance from the axis")
        ax.legend(fontsize=7)
        ax.set_title(f"{res['name']}: suspended particles")
        _save(fig, out, f"{stem}_suspended.png", files)
    files += _morphology(run, times, out, stem)
    return files


def compare(results: list[dict], out: Path) -> list[str]:
    plt = _plt()
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.6))
    for r in results:
        axs[0].scatter(r["mean_range"] if r["mean_range"] is not None else np.nan, r["total_deposited"])
        axs[0].annotate(r["name"], (r["mean_range"] or 0.0, r["total_deposited"]), fontsize=8)
        e = np.array(r["histogram"]["edges"])
        axs[1].step(e[:-1], r["histogram"]["density"], where="post", label=r["name"])
    axs[0].set_xlabel("mean deposition range")
    axs[0].set_ylabel("total deposited")
    axs[1].set_xlabel("distance from the centroid")
    axs[1].set_ylabel("deposit density")
    axs[1].legend(fontsize=7)
    files: list[str] = []
    _save(fig, out, "compare.png", files)
    return files


def analyze(paths, out: Path, bins: int = 20, windows: int = 5, times=None) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = [load_run(p) for p in paths]
    results = []
    stems = set()
    for run in runs:
        res = analyze_run(run, bins, windows)
        stem = run["name"]
        while stem in stems:
            stem += "_"
        stems.add(stem)
        ts = times if times else list(np.linspace(0, max(run["snapshot_times"]), 4))
        res["figures"] = write_figures(run, res, out, stem, ts)
        results.append(res)
    summary = {"runs": results, "bins": bins, "windows": windows}
    if len(results) > 1:
        summary["comparison"] = {
            "figures": compare(results, out),
            "total_deposited": {r["name"]: r["total_deposited"] for r in results},
            "mean_range": {r["name"]: r["mean_range"] for r in results},
        }
    from .jsonio import dumps

    (out / "analysis.json").write_text(dumps(summary))
    return summary
