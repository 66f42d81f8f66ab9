"""A whole run: simulation, output schedule, progress and the end-of-run summary."""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .io import RunWriter
from .sim import Simulation

if TYPE_CHECKING:
    from .config import Case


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
    case: Case,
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
    from .errors import SimulationError
    from .io.checkpoint import read_checkpoint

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
    snaps = Snapshots(writer, Schedule.snapshots(case.output, steps, t_end))
    ck = case.output
    ckpt = Checkpoints(
        out,
        writer,
        snaps,
        Schedule(ck.checkpoint_every_steps, ck.checkpoint_every_time, steps, t_end, default=False),
        steps,
        t_end,
    )
    every_tot = case.output.totals_every
    if saved:
        snaps.schedule.next_time = runner_saved["snapshot_next_time"]
        ckpt.schedule.next_time = runner_saved["checkpoint_next_time"]
        snaps.last_step = runner_saved["last_snapshot_step"]
        v0 = runner_saved["v0"]
    else:
        snaps(sim)
        writer.totals(sim.t, sim.step, sim.record(), sim.droplet())
        v0 = None
    stop_frac = case.run.stop_liquid_fraction if sim.domain.wall else None
    if stop_frac is not None and v0 is None:
        v0 = sim.droplet()["volume"]
    ckpt.v0 = v0
    if not saved:
        ckpt(sim)

    signals = SignalStop()
    # after every step, in this order; the first that returns a reason stops the run there
    totals = Totals(writer, every_tot, stop_frac, v0)
    callbacks = [PointEvents(writer), totals, snaps, ckpt]
    bar = ProgressBar(console, sim, steps, t_end, totals) if progress else None
    if bar is not None:
        callbacks.append(bar)
    if progress_file is not None:
        callbacks.append(ProgressFile(progress_file, steps, t_end, totals))
    callbacks.append(signals)
    stopped: list[str] = []

    def after_step(s, info) -> bool:
        for cb in callbacks:
            if cb.due(s):
                reason = cb(s)
                if reason:
                    stopped.append(reason)
                    return True
        return False

    failed = None
    signals.install()
    try:
        # steps count from the start of the run: a resumed run goes on to the same total
        remaining = None if steps is None else max(0, steps - sim.step)
        sim.run(steps=remaining, t_end=t_end, callback=after_step)
    except SimulationError as exc:
        failed = exc
    except BaseException:
        # not the physics: the file is left as an unfinished run (no summary), resumable from its
        # last checkpoint
        writer.close(None)
        raise
    finally:
        signals.restore()
        if bar is not None:
            bar.stop()
    interrupted = stopped == [SignalStop.reason]
    if failed is not None:
        # the state is bad: no snapshot or checkpoint of it; the last good ones stay the last
        writer.fail(str(failed))
        writer.close(summarize(sim, time.perf_counter() - t_wall, failed=str(failed)))
        from .errors import RunFailed

        raise RunFailed(str(failed)) from None
    if stopped == [Totals.reason]:
        dried = sim.dry_out()  # the liquid's remnant dries where it is: its particles deposit
        if dried:
            writer.point_events(sim.points, dried)
    if snaps.last_step != sim.step:
        snaps(sim)
    if sim.step % every_tot != 0:
        writer.totals(sim.t, sim.step, sim.record(), sim.droplet())
    ckpt(sim)
    summary = summarize(sim, time.perf_counter() - t_wall)
    writer.close(None if interrupted else summary)
    if interrupted:
        raise Interrupted(sim.step, sim.t, out)
    return summary


# ---- what the run does after a step: each has due(sim) and __call__(sim) -> a stop reason or None


class PointEvents:
    """The point particles' new events (deposits, escapes) appended to the run file."""

    def __init__(self, writer):
        self.writer = writer

    def due(self, sim: Simulation) -> bool:
        return bool(sim.new_events)

    def __call__(self, sim: Simulation):
        self.writer.point_events(sim.points, sim.new_events)


class Totals:
    """A row of /totals and /droplet every ``every`` steps; with ``stop_fraction`` the run is
    complete (reason "evaporated") once the drop's liquid volume falls below that fraction of
    ``v0``."""

    reason = "evaporated"

    def __init__(self, writer, every: int, stop_fraction: float | None, v0: float | None):
        self.writer, self.every, self.stop_fraction, self.v0 = writer, every, stop_fraction, v0
        #: how far the drop is toward its stop, (1 - V/V0) / (1 - stop_fraction) in [0, 1] (0
        #: without a stop fraction): the progress bar's and progress file's other measure
        self.progress = 0.0

    def due(self, sim: Simulation) -> bool:
        return sim.step % self.every == 0

    def __call__(self, sim: Simulation):
        drop = sim.droplet()
        self.writer.totals(sim.t, sim.step, sim.record(), drop)
        if self.stop_fraction is not None and self.v0:
            gone = (1.0 - drop["volume"] / self.v0) / (1.0 - self.stop_fraction)
            self.progress = min(1.0, max(self.progress, gone))
            if drop["volume"] < self.stop_fraction * self.v0:
                return self.reason
        return None


class Snapshots:
    """A snapshot when its schedule says (``last_step``: the step of the last one written)."""

    def __init__(self, writer, schedule: Schedule):
        self.writer, self.schedule = writer, schedule
        self.last_step = 0

    def due(self, sim: Simulation) -> bool:
        return self.schedule.due(sim.step, sim.t)

    def __call__(self, sim: Simulation):
        self.writer.snapshot(sim.state, sim.t, sim.step, pressure_of(sim), sim.points, sim.bodies)
        self.last_step = sim.step


class Checkpoints:
    """A checkpoint when its own schedule says, or (no schedule of its own) with every snapshot;
    it keeps the runner's state too (targets, both schedules, the last snapshot, v0, the run
    file's row counts), so a resumed run goes on as this one would have."""

    def __init__(self, out: Path, writer, snapshots: Snapshots, schedule: Schedule, steps, t_end):
        self.out, self.writer, self.snapshots, self.schedule = out, writer, snapshots, schedule
        self.steps, self.t_end = steps, t_end
        self.v0 = None

    def due(self, sim: Simulation) -> bool:
        if self.schedule.active:
            return self.schedule.due(sim.step, sim.t)
        return self.snapshots.last_step == sim.step

    def __call__(self, sim: Simulation):
        from .io.checkpoint import write_checkpoint

        runner = {
            "steps_target": self.steps,
            "t_end_target": self.t_end,
            "snapshot_next_time": self.snapshots.schedule.next_time,
            "checkpoint_next_time": self.schedule.next_time,
            "last_snapshot_step": self.snapshots.last_step,
            "v0": self.v0,
            "rows": self.writer.counts(sim.step),
        }
        write_checkpoint(sim.checkpoint_data(), self.out, runner)


class ProgressBar:
    """The console's progress bar (step, t, dt, ETA), updated every 10 steps.  Its fraction is
    run_fraction's: the nearest of the run's stops (steps, t_end, the drop's stop fraction), so the
    ETA of a drop that evaporates before t_end counts to its evaporation."""

    def __init__(self, console, sim, steps, t_end, totals=None):
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

        self.steps, self.t_end, self.totals = steps, t_end, totals
        self.bar = Progress(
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
        self.task = self.bar.add_task("run", total=1.0, step=sim.step, t=sim.t, dt=sim.dt)
        self.bar.start()

    def due(self, sim: Simulation) -> bool:
        return sim.step % 10 == 0

    def __call__(self, sim: Simulation):
        done = run_fraction(sim, self.steps, self.t_end, self.totals)
        self.bar.update(self.task, completed=done, step=sim.step, t=sim.t, dt=sim.dt)

    def stop(self) -> None:
        self.bar.stop()


class ProgressFile:
    """A small JSON (step, time, fraction done) replaced every 10 steps, for a watcher in another
    process (coffeering sweep)."""

    def __init__(self, path: Path, steps, t_end, totals=None):
        self.path, self.steps, self.t_end, self.totals = path, steps, t_end, totals

    def due(self, sim: Simulation) -> bool:
        return sim.step % 10 == 0

    def __call__(self, sim: Simulation):
        _write_progress(self.path, sim, self.steps, self.t_end, self.totals)


class SignalStop:
    """SIGINT / SIGTERM ask the run to stop after the step in progress (reason "signal")."""

    reason = "signal"

    def __init__(self):
        self.received: list[int] = []
        self.handlers: dict = {}

    def install(self) -> None:
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():  # signals reach the main thread only
            for sig in (signal.SIGINT, signal.SIGTERM):
                self.handlers[sig] = signal.signal(sig, lambda signum, frame: self.received.append(signum))

    def restore(self) -> None:
        import signal

        for sig, h in self.handlers.items():
            signal.signal(sig, h)
        self.handlers = {}

    def due(self, sim: Simulation) -> bool:
        return bool(self.received)

    def __call__(self, sim: Simulation):
        return self.reason


def run_fraction(sim: Simulation, steps: int | None, t_end: float | None, totals: Totals | None = None) -> float:
    """How much of the run is done, in [0, 1]: the largest of step / steps, t / t_end and the
    drop's progress toward its stop fraction (Totals.progress), since the run ends at the first
    of them."""
    frac = [sim.step / steps] if steps else []
    if t_end:
        frac.append(sim.t / t_end)
    if totals is not None:
        frac.append(totals.progress)
    return min(1.0, max(frac)) if frac else 0.0


def _write_progress(path: Path, sim: Simulation, steps: int | None, t_end: float | None, totals=None) -> None:
    import json
    import os

    tmp = Path(str(path) + ".tmp")
    tmp.write_text(json.dumps({"step": sim.step, "time": sim.t, "fraction": run_fraction(sim, steps, t_end, totals)}))
    os.replace(tmp, path)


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
