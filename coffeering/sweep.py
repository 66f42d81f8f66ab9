"""``coffeering sweep``: many cases of one base case, on Dask distributed.

A sweep file::

    base: superheat_0.1_2d.yaml        # a case file (relative to the sweep file)
    name: superheat_x_wettability      # optional (default: the sweep file's stem)
    set: {run.stop_liquid_fraction: 0.05}   # overrides of every case (optional)
    grid:                              # every combination of these (optional)
      wall.superheat: [0.1, 0.2, 0.3]
      wall.wettability: [hydrophilic, hydrophobic]
    cases:                             # and/or an explicit list (optional)
      - {name: small_points, set: {particles.points.diameter: 0.1}}

Each case runs in ``OUT/<case>/`` (``case.yaml``, the resolved case; ``run.h5`` and its
checkpoint; ``progress.json`` while it runs).  A case whose ``run.h5`` is finished (it holds a
summary and no failure) is skipped on a rerun; one with a checkpoint but no summary (a sweep that
was stopped) resumes from its checkpoint.  At the end: ``OUT/summary.json`` (one row per case) and
``OUT/analysis/`` (``coffeering analyze`` over every finished case).

Dask is optional (``pip install 'coffeering[sweep]'``).  Without ``--scheduler`` a local cluster
of ``--workers`` processes (one thread each for Dask; each run gets cores / workers numba
threads) is started; with it the cases go to that scheduler's workers, which must have coffeering
installed (an HPC cluster: dask-jobqueue, see docs/user-guide.md).
"""

from __future__ import annotations

import asyncio
import itertools
import json
import os
import re
import time
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from .errors import ConfigError


class SweepCase(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(..., description="the case's directory name", min_length=1)
    set: dict[str, Any] = Field(default_factory=dict, description="overrides of the base case: a.b -> value")


class SweepSpec(BaseModel):
    model_config = ConfigDict(extra="forbid")
    base: str = Field(..., description="the base case file, relative to the sweep file")
    name: str | None = Field(None, description="the sweep's name (default: the file's stem)")
    set: dict[str, Any] = Field(default_factory=dict, description="overrides applied to every case")
    grid: dict[str, list[Any]] = Field(default_factory=dict, description="field -> values; every combination")
    cases: list[SweepCase] = Field(default_factory=list, description="explicit cases")


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", text).strip("_")


def _assignment(key: str, value) -> str:
    return f"{key}={yaml.safe_dump(value, default_flow_style=True).strip().removesuffix('...').strip()}"


def load_sweep(path) -> tuple[SweepSpec, list[tuple[str, object]]]:
    """The sweep file and its cases as (name, validated Case), in order; every problem (the file,
    the base case, an override that does not validate) is a one-line ConfigError."""
    from .config import load_case, read_yaml_file

    path = Path(path)
    data = read_yaml_file(path, "sweep file")
    try:
        spec = SweepSpec.model_validate(data)
    except ValidationError as exc:
        e = exc.errors()[0]
        loc = ".".join(str(x) for x in e["loc"])
        msg = "unknown key" if e["type"] == "extra_forbidden" else e["msg"]
        raise ConfigError(f"{path}: {loc + ': ' if loc else ''}{msg}") from None
    from .io.paths import check_slug

    if spec.name is not None:
        check_slug(spec.name, f"{path}: name")
    base = (path.parent / spec.base).resolve()
    runs: list[tuple[str, list[str]]] = []
    empty = [k for k, v in spec.grid.items() if not v]
    if empty:
        raise ConfigError(f"{path}: grid.{empty[0]}: no values (an empty axis makes an empty grid)")
    if spec.grid:
        keys = list(spec.grid)
        for combo in itertools.product(*(spec.grid[k] for k in keys)):
            name = "-".join(f"{k.split('.')[-1]}_{v}" for k, v in zip(keys, combo, strict=True))
            runs.append(
                (
                    check_slug(_slug(name), f"{path}: the grid's case name"),
                    [_assignment(k, v) for k, v in zip(keys, combo, strict=True)],
                )
            )
    for i, c in enumerate(spec.cases):
        runs.append((check_slug(c.name, f"{path}: cases[{i}].name"), [_assignment(k, v) for k, v in c.set.items()]))
    if not runs:
        raise ConfigError(f"{path}: no cases (give a grid or a list of cases)")
    names = [n for n, _ in runs]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ConfigError(f"{path}: case names repeat: {', '.join(sorted(dup))}")
    common = [_assignment(k, v) for k, v in spec.set.items()]
    cases = []
    for name, sets in runs:
        case = load_case(base, common + sets)
        case.name = name
        cases.append((name, case))
    return spec, cases


def run_status(run: Path) -> str:
    """finished | failed | resumable | new, from what the case's directory holds (a failed case is
    run again from the start: its inputs may have been fixed)."""
    import h5py

    from .io.checkpoint import checkpoint_path

    if not run.exists():
        return "new"
    try:
        with h5py.File(run, "r") as f:
            if "failure" in f.attrs:
                return "failed"
            if "summary" in f.attrs:
                try:
                    json.loads(f.attrs["summary"])
                    return "finished"
                except (ValueError, TypeError):
                    pass  # a damaged summary: not a finished run (resumed or run again below)
    except OSError:
        return "new"  # unreadable (killed before its first flush): start again
    return "resumable" if checkpoint_path(run).exists() else "new"


def _stored_summary(run: Path) -> dict:
    """steps, time, wall seconds of a finished run file (its summary attribute)."""
    import h5py

    with h5py.File(run, "r") as f:
        s = json.loads(f.attrs["summary"])
    return {k: s.get(k) for k in ("steps", "time", "wall_seconds", "n_particles", "points")}


def run_one(case_yaml: str, directory: str, threads: int | None) -> dict:
    """One case, in a worker: run it into DIRECTORY/run.h5, resume it from its checkpoint, or
    (finished) return what its file says; a small result dict.  Idempotent: what it does is
    decided from the case's files when it starts, not when it was submitted, so a task Dask runs
    again (its worker died holding the result, or died while running it) never starts a finished
    case over or a stopped one from scratch."""
    from .config import case_from_yaml
    from .errors import CoffeeringError
    from .runner import run_case

    d = Path(directory)
    case = case_from_yaml(case_yaml, str(d / "case.yaml"))
    status = run_status(d / "run.h5")
    if status == "finished":
        return {"name": case.name, "status": "finished", **_stored_summary(d / "run.h5")}
    resume = status == "resumable"
    t0 = time.perf_counter()
    try:
        s = run_case(
            case,
            d / "run.h5",
            threads=threads,
            progress=False,
            resume=resume,
            progress_file=d / "progress.json",
            command_line=f"coffeering sweep (case {case.name})",
        )
    except CoffeeringError as exc:
        return {"name": case.name, "status": "failed", "error": str(exc), "wall_seconds": time.perf_counter() - t0}
    return {
        "name": case.name,
        "status": "finished",
        "steps": s["steps"],
        "time": s["time"],
        "wall_seconds": s["wall_seconds"],
        "n_particles": s["n_particles"],
        "points": s.get("points"),
    }


def _client(scheduler: str | None, workers: int):
    from dask.distributed import Client, LocalCluster  # present: sweep() checked before writing anything

    if scheduler:
        try:
            return Client(scheduler, timeout="20s"), None
        except (OSError, TimeoutError) as exc:
            raise ConfigError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster), cluster


def sweep(
    path, out: Path | None = None, scheduler: str | None = None, workers: int = 2, console=None, analysis: bool = True
) -> dict:
    """Run every case of a sweep file (see the module doc); returns the summary."""
    spec, cases = load_sweep(path)
    try:  # before anything is written
        import dask.distributed  # noqa: F401
    except ImportError:
        raise ConfigError("coffeering sweep needs Dask distributed: pip install 'coffeering[sweep]'") from None
    out = Path(out or Path("sweeps") / (spec.name or Path(path).stem))
    out.mkdir(parents=True, exist_ok=True)
    from .config import case_to_yaml

    todo, rows = [], {}
    for name, case in cases:
        d = out / name
        d.mkdir(exist_ok=True)
        text = case_to_yaml(case)
        old = d / "case.yaml"
        status = run_status(d / "run.h5")
        if status != "new" and old.exists() and old.read_text() != text:
            raise ConfigError(
                f"{d}: holds a run of a different case (its case.yaml differs); remove it or use another --out"
            )
        old.write_text(text)
        if status == "finished":
            rows[name] = {"name": name, "status": "skipped", **_stored_summary(d / "run.h5")}
        else:
            todo.append((name, text, d))
    say = console.print if console is not None else (lambda *a, **k: None)
    say(
        f"sweep {spec.name or Path(path).stem}: {len(cases)} cases, {len(todo)} to run, "
        f"{len(cases) - len(todo)} finished before -> {out}"
    )
    if todo:
        client, cluster = _client(scheduler, workers)
        try:
            nw = max(1, len(client.scheduler_info()["workers"]))
            threads = max(1, (os.cpu_count() or 1) // nw) if cluster is not None else None
            futures = {
                client.submit(
                    run_one, text, str(d), threads, key=f"coffeering-{name}-{time.time_ns()}", pure=False
                ): name
                for name, text, d in todo
            }
            _follow(client, futures, {name: d for name, _, d in todo}, rows, console)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    for name, _ in cases:  # a case is finished when its file says so, whatever its task returned
        st = run_status(out / name / "run.h5")
        if rows[name]["status"] in ("finished", "skipped") and st != "finished":
            rows[name] = {
                **rows[name],
                "status": "failed",
                "error": f"its run file is not complete ({st}); a rerun of the sweep resumes it",
            }
    table = [rows[name] for name, _ in cases]
    summary = {"sweep": str(path), "out": str(out), "cases": table}
    finished = [out / name / "run.h5" for name, _ in cases if run_status(out / name / "run.h5") == "finished"]
    if analysis and finished:
        from .analyze import analyze

        try:
            res = analyze(finished, out / "analysis")
            by_name = {r["name"]: r for r in res["runs"]}
            for row in table:
                r = by_name.get(row["name"])
                if r is not None:
                    row["deposited"] = r["counts"]["deposited"]
                    row["mean_range"] = r["mean_range"]
            summary["analysis"] = str(out / "analysis" / "analysis.json")
        except ConfigError as exc:
            summary["analysis_error"] = str(exc)
    from .jsonio import dumps

    (out / "summary.json").write_text(dumps(summary))
    return summary


def _follow(client, futures: dict, dirs: dict, rows: dict, console) -> None:
    """Wait for the cases, showing each one's progress (its progress.json) until it ends."""
    from dask.distributed import wait

    bar = None
    tasks = {}
    if console is not None:
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        bar = Progress(
            TextColumn("{task.description:<40}"),
            BarColumn(),
            TextColumn("{task.fields[info]}"),
            TimeElapsedColumn(),
            console=console,
        )
        for name in futures.values():
            tasks[name] = bar.add_task(name, total=1.0, info="queued")
        bar.start()
    pending = set(futures)
    try:
        while pending:
            try:
                done, pending = wait(list(pending), timeout=1.0, return_when="FIRST_COMPLETED")
            except (TimeoutError, asyncio.TimeoutError):  # nothing ended within the second
                done = set()
            for fut in done:
                name = futures[fut]
                try:
                    rows[name] = fut.result()
                except Exception as exc:  # a worker died or the task raised: the sweep goes on
                    rows[name] = {"name": name, "status": "failed", "error": f"{type(exc).__name__}: {exc}"}
                fut.release()  # the result is here: Dask need not keep it (nor recompute it if its worker dies)
                if bar is not None:
                    r = rows[name]
                    info = (
                        f"done: {r['steps']} steps, t = {r['time']:.4g}, {r['wall_seconds']:.0f} s"
                        if r["status"] == "finished"
                        else f"FAILED: {r.get('error', '')}"
                    )
                    bar.update(tasks[name], completed=1.0, info=info)
            if bar is not None:
                for fut in pending:
                    name = futures[fut]
                    p = dirs[name] / "progress.json"
                    try:
                        prog = json.loads(p.read_text())
                    except (OSError, ValueError):
                        continue
                    bar.update(
                        tasks[name],
                        completed=prog.get("fraction", 0.0),
                        info=f"step {prog['step']}, t = {prog['time']:.4g}",
                    )
    finally:
        if bar is not None:
            bar.stop()
