"""A whole run: simulation, output schedule, progress and the end-of-run summary."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .io import RunWriter
from .sim import Simulation


def pressure_of(sim: Simulation) -> np.ndarray:
    """Full vdW pressure p_r(rho, T) - alpha rho^2 of every particle (for output)."""
    from .physics.eos import vdw_pressure

    st = sim.state
    f = sim.case.fluid
    return vdw_pressure(st.rho[: st.n], st.T[: st.n], f.alpha, f.beta, f.kbar)


class Schedule:
    """When to write snapshots: every N steps, every dt of physical time, or (neither set)
    20 snapshots over the run.  ``next_time`` is the schedule's state (a checkpoint keeps it)."""

    def __init__(
        self,
        every_steps: int | None,
        every_time: float | None,
        steps: int | None,
        t_end: float | None,
        default: bool = True,
    ):
        self.every_steps = every_steps
        self.every_time = every_time
        if default and self.every_steps is None and self.every_time is None:
            if t_end is not None and (steps is None):
                self.every_time = t_end / 20 if t_end > 0 else None
            if self.every_time is None:
                self.every_steps = max(1, (steps or 20) // 20)
        self.next_time = self.every_time

    @classmethod
    def snapshots(cls, output, steps, t_end) -> "Schedule":
        return cls(output.every_steps, output.every_time, steps, t_end)

    @property
    def active(self) -> bool:
        return self.every_steps is not None or self.every_time is not None

    def due(self, step: int, t: float) -> bool:
        if self.every_steps is not None and step % self.every_steps == 0:
            return True
        if self.every_time is not None and t >= self.next_time * (1 - 1e-12):
            while self.next_time <= t * (1 + 1e-12):
                self.next_time += self.every_time
            return True
        return False


#: bytes per particle of a snapshot (positions, velocities, 8 scalars, kind, id) and the margin
#: a run wants free before it starts (the first snapshot, its XDMF, a checkpoint of the same size)
_SNAPSHOT_BYTES = lambda dim: 8 * (2 * dim + 8)  # noqa: E731


def check_free_disk(out: Path, n_particles: int, dim: int, snapshots: int = 3) -> None:
    """Fail before the run when the disk holding ``out`` cannot take its first snapshot and a
    checkpoint (with a factor of 1.5 for the HDF5 metadata)."""
    import shutil

    from .errors import ConfigError

    need = int(1.5 * snapshots * n_particles * _SNAPSHOT_BYTES(dim)) + (1 << 20)
    parent = out.parent if str(out.parent) else Path(".")
    free = shutil.disk_usage(parent).free
    if free < need:
        raise ConfigError(
            f"{out}: only {free / 1e6:.1f} MB free on its disk; the run needs about {need / 1e6:.1f} MB "
            f"for its first snapshot and checkpoint ({n_particles} particles)"
        )


class Interrupted(Exception):
    """Ctrl-C (SIGINT) or SIGTERM during a run: it stopped after a final snapshot and checkpoint."""

    def __init__(self, step: int, t: float, out: Path):
        self.step, self.t, self.out = step, t, out
        super().__init__(
            f"interrupted at step {step} (t = {t:.6g}): wrote a final snapshot and a checkpoint; "
            f"continue with: coffeering run --resume {out}"
        )


def run_case(
    case,
    out: Path,
    steps: int | None = None,
    t_end: float | None = None,
    threads: int | None = None,
    backend: str | None = None,
    progress: bool = True,
    console=None,
    command_line: str | None = None,
    resume: bool = False,
    progress_file: Path | None = None,
) -> dict:
    """Run a validated case to ``steps`` / ``t_end`` (default: the case's ``run`` section) and
    write ``out`` (HDF5), its XDMF and checkpoints (``RUN.ckpt.h5``).  With ``resume`` the run
    continues from the checkpoint beside ``out`` (same targets unless given).  Returns the
    end-of-run summary.  ``progress_file``: a small JSON (step, time, fraction done) replaced every
    10 steps, for a watcher in another process (coffeering sweep).

    Robustness: SIGINT / SIGTERM stop the run after the step in progress, with a final snapshot
    and a checkpoint (then :class:`Interrupted`); a SimulationError (non-finite values, a particle
    out of the domain, a step below its floor) stops it with the last good snapshot as the last
    one and the message in the file's ``failure`` attribute."""
    import signal

    from .errors import SimulationError
    from .io.checkpoint import read_checkpoint, write_checkpoint

    out = Path(out)
    t_wall = time.perf_counter()
    if resume:
        from .io.hdf5 import run_header

        head = run_header(out, flag="--resume")
        if head["finished"] and steps is None and t_end is None:
            # nothing to continue: the file stays as it is
            return {**head["summary"], "already_finished": True}
    saved = read_checkpoint(out) if resume else None
    runner_saved = saved["meta"]["runner"] if saved else {}
    if steps is None and t_end is None:
        if saved:
            steps, t_end = runner_saved["steps_target"], runner_saved["t_end_target"]
        else:
            steps, t_end = case.run.steps, case.run.t_end
    if saved:
        sim = Simulation.from_checkpoint(case, saved, backend_name=backend, threads=threads)
    else:
        sim = Simulation(case, backend_name=backend, threads=threads)
    if not resume:
        check_free_disk(out, sim.state.n, case.dim)
    writer = RunWriter(
        out,
        case,
        sim.backend,
        sim.info,
        case.dim,
        command_line=command_line,
        xdmf=case.output.xdmf,
        resume=runner_saved.get("rows") if saved else None,
    )
    sched = Schedule.snapshots(case.output, steps, t_end)
    ck = case.output
    ckpt = Schedule(ck.checkpoint_every_steps, ck.checkpoint_every_time, steps, t_end, default=False)
    every_tot = case.output.totals_every

    def snapshot():
        nonlocal last_snap
        writer.snapshot(sim.state, sim.t, sim.step, pressure_of(sim), sim.points, sim.bodies)
        last_snap = sim.step

    last_snap = 0
    if saved:
        sched.next_time = runner_saved["snapshot_next_time"]
        ckpt.next_time = runner_saved["checkpoint_next_time"]
        last_snap = runner_saved["last_snapshot_step"]
        v0 = runner_saved["v0"]
    else:
        snapshot()
        writer.totals(sim.t, sim.step, sim.record(), sim.droplet())
        v0 = None
    stop_frac = case.run.stop_liquid_fraction if sim.domain.wall else None
    if stop_frac is not None and v0 is None:
        v0 = sim.droplet()["volume"]

    def checkpoint():
        write_checkpoint(
            sim.checkpoint_data(),
            out,
            {
                "steps_target": steps,
                "t_end_target": t_end,
                "snapshot_next_time": sched.next_time,
                "checkpoint_next_time": ckpt.next_time,
                "last_snapshot_step": last_snap,
                "v0": v0,
                "rows": writer.counts(sim.step),
            },
        )

    if not saved:
        checkpoint()

    bar = None
    task = None
    if progress:
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

        bar = Progress(
            TextColumn("step {task.fields[step]}"),
            BarColumn(),
            TextColumn("t = {task.fields[t]:.4g}"),
            TextColumn("dt = {task.fields[dt]:.3g}"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=console,
            transient=False,
        )
        total = t_end if t_end is not None else steps
        task = bar.add_task("run", total=total, step=sim.step, t=sim.t, dt=sim.dt)
        bar.start()

    stop_signal = []

    def on_signal(signum, frame):
        stop_signal.append(signum)

    def callback(s, info):
        if s.new_events:
            writer.point_events(s.points, s.new_events)
        if s.step % every_tot == 0:
            drop = s.droplet()
            writer.totals(s.t, s.step, s.record(), drop)
            if stop_frac is not None and drop["volume"] < stop_frac * v0:
                raise _Evaporated
        snap = sched.due(s.step, s.t)
        if snap:
            snapshot()
        if ckpt.due(s.step, s.t) if ckpt.active else snap:
            checkpoint()
        if bar is not None and (s.step % 10 == 0):
            done = s.t if t_end is not None else s.step
            bar.update(task, completed=done, step=s.step, t=s.t, dt=info.dt)
        if progress_file is not None and s.step % 10 == 0:
            _write_progress(progress_file, s, steps, t_end)
        if stop_signal:
            raise _Stop

    handlers = {}
    import threading

    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            handlers[sig] = signal.signal(sig, on_signal)
    failed = None
    interrupted = False
    try:
        # steps count from the start of the run: a resumed run goes on to the same total
        remaining = None if steps is None else max(0, steps - sim.step)
        sim.run(steps=remaining, t_end=t_end, callback=callback)
    except _Evaporated:
        dried = sim.dry_out()  # the liquid's remnant dries where it is: its particles deposit
        if dried:
            writer.point_events(sim.points, dried)
    except _Stop:
        interrupted = True
    except SimulationError as exc:
        failed = exc
    finally:
        for sig, h in handlers.items():
            signal.signal(sig, h)
        if bar is not None:
            bar.stop()
        if failed is not None:
            # the state is bad: no snapshot or checkpoint of it; the last good ones stay the last
            writer.fail(str(failed))
            writer.close(summarize(sim, time.perf_counter() - t_wall, failed=str(failed)))
        else:
            if last_snap != sim.step:
                snapshot()
            if sim.step % every_tot != 0:
                writer.totals(sim.t, sim.step, sim.record(), sim.droplet())
            checkpoint()
            summary = summarize(sim, time.perf_counter() - t_wall)
            writer.close(None if interrupted else summary)
    if failed is not None:
        from .errors import RunFailed

        raise RunFailed(str(failed)) from None
    if interrupted:
        raise Interrupted(sim.step, sim.t, out)
    return summary


def _write_progress(path: Path, sim: Simulation, steps: int | None, t_end: float | None) -> None:
    import json
    import os

    frac = [sim.step / steps] if steps else []
    if t_end:
        frac.append(sim.t / t_end)
    tmp = Path(str(path) + ".tmp")
    tmp.write_text(json.dumps({"step": sim.step, "time": sim.t, "fraction": min(1.0, max(frac)) if frac else 0.0}))
    os.replace(tmp, path)


class _Evaporated(Exception):
    """The drop's liquid fell below run.stop_liquid_fraction: the run is complete."""


class _Stop(Exception):
    """A signal asked the run to stop after this step."""


def summarize(sim: Simulation, wall: float, failed: str | None = None) -> dict:
    e0 = sim.e0
    e1 = sim.totals()
    p_scale = sim.state.momentum_scale()
    return {
        "steps": sim.step,
        "time": sim.t,
        "wall_seconds": wall,
        "n_particles": sim.state.n,
        "mass_change": e1["mass"] - e0["mass"],
        "momentum_change": (e1["momentum"] - e0["momentum"]).tolist(),
        "momentum_scale": p_scale,
        "energy_change_relative": (e1["total_energy"] - e0["total_energy"]) / abs(e0["total_energy"]),
        "pair_interactions": sim.pair_interactions(),
        **({"budget": sim.closure()} if (sim.domain.wall or sim.domain.top) else {}),
        **({"points": sim.points.counts()} if sim.points is not None else {}),
        "stage_seconds": sim.wall_seconds(),
        **({"failed": failed} if failed else {}),
    }
