"""The ``coffeering`` command.  Thin: each command builds a library object and runs it; heavy
imports happen inside the commands.  A user error prints one line and exits with code 2."""

from __future__ import annotations

import functools
import json
import shlex
import sys
from pathlib import Path
from typing import List, Optional

import typer

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="SPH simulation of evaporating van der Waals droplets and the deposits they leave.",
)


def _print_version(value: bool) -> None:
    if value:
        from . import __version__

        typer.echo(f"coffeering {__version__}")
        raise typer.Exit()


@app.callback()
def _options(
    version: bool = typer.Option(
        False, "--version", callback=_print_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    pass


def _console(**kw):
    """A rich console on stderr that does not wrap lines when stderr is not a terminal (a log
    file keeps each message on one line)."""
    from rich.console import Console

    return Console(stderr=True, soft_wrap=not sys.stderr.isatty(), **kw)


def _fail(msg: str) -> None:
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(code=2)


def user_errors(fn):
    """Turn CoffeeringError, and OSError from the file system (an output that cannot be
    written), into one line and exit code 2 (RunFailed, a run that failed in its loop, exits 3);
    Ctrl-C exits 130."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        from .errors import CoffeeringError, RunFailed

        try:
            return fn(*args, **kwargs)
        except RunFailed as exc:  # the run started and failed: exit 3
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(code=3) from None
        except CoffeeringError as exc:
            _fail(str(exc))
        except OSError as exc:
            _fail(f"{exc.filename or ''}: {exc.strerror or exc}" if exc.filename else str(exc))
        except KeyboardInterrupt:
            typer.echo("error: interrupted", err=True)
            raise typer.Exit(code=130) from None

    return wrapper


@app.command()
@user_errors
def run(
    case_file: Optional[Path] = typer.Argument(None, help="case YAML file (not with --resume)", metavar="CASE.yaml"),
    out: Optional[Path] = typer.Option(None, "--out", help="output HDF5 path (default runs/<name>.h5)"),
    steps: Optional[int] = typer.Option(
        None,
        "--steps",
        min=0,
        help="number of steps from the start of the run; replaces the case's "
        "run.steps and run.t_end (give --t-end too to keep both limits)",
    ),
    t_end: Optional[float] = typer.Option(
        None,
        "--t-end",
        min=0.0,
        help="physical end time; replaces the case's run.t_end and run.steps (give --steps too to keep both limits)",
    ),
    set_: List[str] = typer.Option([], "--set", help="override a case field: a.b=VALUE (repeatable)"),
    threads: Optional[int] = typer.Option(None, "--threads", min=1, help="CPU threads (default: all)"),
    quiet: bool = typer.Option(False, "--quiet", help="no progress bar"),
    resume: Optional[Path] = typer.Option(
        None, "--resume", metavar="RUN.h5", help="continue RUN.h5 from its last checkpoint (RUN.ckpt.h5)"
    ),
    overwrite: bool = typer.Option(False, "--overwrite", help="replace an existing output file"),
    backend: Optional[str] = typer.Option(None, "--backend", help="auto | cpu | cuda (default numerics.backend)"),
    precision: Optional[str] = typer.Option(None, "--precision", help="float64 | float32 (default numerics.precision)"),
):
    """Run a case into an HDF5 file, with its XDMF and checkpoint beside it.

    The run writes RUN.h5, RUN.xdmf (for ParaView) and RUN.ckpt.h5 (to resume from); it refuses to
    replace any of them that exists unless --overwrite is given.  Ctrl-C stops after a final
    snapshot and checkpoint (exit 130); a run that fails (non-finite values, a particle out of the
    domain, a step below its floor) keeps its last good snapshot and exits 3."""
    from .config import case_from_yaml, load_case
    from .errors import ConfigError
    from .io.paths import claim_run, run_paths

    if resume is not None:
        if case_file is not None or set_:
            raise ConfigError("--resume continues a run with its own case: give no CASE.yaml and no --set")
        if out is not None and out != resume:
            raise ConfigError("--resume writes into the run it continues: --out is not allowed with it")
        from .io.checkpoint import read_checkpoint

        run_paths(resume, "--resume")
        from .io.hdf5 import run_header

        head = run_header(resume, flag="--resume")
        if head["finished"] and steps is None and t_end is None:
            s = head["summary"]
            typer.echo(
                f"{resume}: already finished ({s['steps']} steps to t = {s['time']:.6g}); nothing to resume "
                f"(--steps or --t-end beyond that continues it)",
                err=True,
            )
            return
        case = case_from_yaml(read_checkpoint(resume, arrays=False)["case_yaml"], str(resume))
        out = resume
    else:
        if case_file is None:
            raise ConfigError("give a CASE.yaml to run (or --resume RUN.h5)")
        case = load_case(case_file, set_)
        if steps is not None or t_end is not None:
            case.run.steps, case.run.t_end = steps, t_end
        out = out or Path("runs") / f"{case.name}.h5"
    from .cases.size import preflight

    label = str(resume if resume is not None else case_file)
    size = _in_file(label, preflight, case)  # first (before numba's import) and before the summary: the only line
    from .backends import check_backend, check_threads

    if backend is not None:
        if backend not in ("auto", "cpu", "cuda"):
            raise ConfigError(f"--backend {backend}: not one of auto, cpu, cuda")
        case.numerics.backend = backend
    if precision is not None:
        if precision not in ("float64", "float32"):
            raise ConfigError(f"--precision {precision}: not one of float64, float32")
        case.numerics.precision = precision
    check_backend(case.numerics.backend, case.numerics.precision)
    check_threads(threads, "--threads")
    check_threads(case.numerics.threads, "numerics.threads")
    paths = run_paths(out)
    if resume is None:
        claim_run(paths, xdmf=case.output.xdmf, overwrite=overwrite)
    _check_writable(out)
    console = _console()
    # a resumed run with new limits goes to those (run_case), not to the checkpoint's case's
    targets = (steps, t_end) if resume is not None and (steps is not None or t_end is not None) else None
    _print_summary(console, case, out, size, targets)
    from .runner import Interrupted, run_case

    try:
        summary = _in_file(
            label,
            run_case,
            case,
            out,
            steps=steps if resume is not None else None,
            t_end=t_end if resume is not None else None,
            threads=threads,
            progress=not quiet,
            console=console,
            resume=resume is not None,
            command_line=" ".join(shlex.quote(a) for a in ["coffeering", *sys.argv[1:]]),
        )
    except Interrupted as exc:
        typer.echo(str(exc), err=True)
        raise typer.Exit(code=130) from None
    console.print(
        f"[bold]done[/]: {summary['steps']} steps to t = {summary['time']:.6g} in {summary['wall_seconds']:.1f} s; "
        f"mass change {summary['mass_change']:.3g}, relative energy change {summary['energy_change_relative']:.3g}, "
        f"momentum change {max(abs(x) for x in summary['momentum_change']):.3g}"
    )
    b = summary.get("budget")
    if b is not None:
        rel = b["energy_closure_relative_to_wall_heat"]
        console.print(
            f"budget: mass out {b['mass_out']:.6g} ({b['n_out']} particles), in {b['mass_in']:.6g} ({b['n_in']}); "
            f"mass closure {b['mass_closure_relative']:.2e} (relative); heat through the wall {b['wall_heat']:.6g}, "
            f"energy out {b['energy_out']:.6g}, in {b['energy_in']:.6g}, top work {b['top_work']:.6g}, "
            f"wall work {b['wall_work']:.3g}; energy closure error {b['energy_closure_error']:.4g}"
            + (f" ({rel:.2%} of the wall heat)" if rel is not None else "")
        )
    console.print(
        f"wrote {out}" + (f" and {paths.xdmf}" if case.output.xdmf else "") + f" (checkpoint {paths.checkpoint})"
    )


def _in_file(label: str, fn, *args, **kwargs):
    """fn(*args, **kwargs), with a ConfigError about the case (a field found wrong while building
    it) prefixed with the case file it came from, unless it already names a file."""
    from .errors import ConfigError, RunFailed

    try:
        return fn(*args, **kwargs)
    except RunFailed:
        raise
    except ConfigError as exc:
        msg = str(exc)
        first = msg.split(":", 1)[0]  # what the message is about: a field, a flag or a file
        if msg.startswith(label) or first.startswith("--") or "/" in first or first.endswith((".h5", ".yaml")):
            raise
        raise ConfigError(f"{label}: {msg}") from None


def _check_writable(out: Path) -> None:
    """Before the run: the output's directory can be made and written to (a probe file is
    created and removed: os.access says yes to root on a read-only mount).  What exists there
    is io.paths.claim_run's to judge."""
    import os
    import tempfile

    from .errors import ConfigError

    parent = out.parent if str(out.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out {out}: cannot create the directory: {exc.strerror}") from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".coffeering-probe-", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ConfigError(f"--out {out}: the directory is not writable ({exc.strerror})") from None


def _print_summary(console, case, out: Path, est: dict, targets: tuple | None = None) -> None:
    """The case, its backend and ``est``, its size (cases.size.preflight's estimate); ``targets``:
    the (steps, t_end) the run goes to where they are not the case's (a resume with new limits)."""
    from .thermo import VdWFluid

    run_steps, run_t_end = targets if targets is not None else (case.run.steps, case.run.t_end)

    f: VdWFluid = case.vdw()
    g = case.case
    lr = case.numerics.long_range
    console.print(
        f"[bold]coffeering[/] case [cyan]{case.name}[/]: {g.kind}, {case.dim}D, dx = {g.dx:g}, "
        f"T = {case.initial.temperature:g} (T/T_c = {case.initial.temperature / f.T_c:.3f})"
        + (", isothermal" if case.thermal.isothermal else "")
    )
    console.print(
        f"  long range {lr.mode} (factor {lr.factor:g}), eps_k = {case.numerics.smoothing_factor:g}, "
        f"run: steps = {run_steps}, t_end = {run_t_end}; output -> {out}"
    )
    from .backends import resolve_backend

    chosen, why = resolve_backend(case.numerics.backend)
    console.print(f"  backend: {chosen} ({why}), {case.numerics.precision}")
    from .cases.size import available_memory, human

    avail = available_memory()
    console.print(
        f"  size: about {est['particles']:,} particles, {human(est['bytes'])} of memory"
        + (f" ({human(avail)} available)" if avail is not None else "")
    )


@app.command()
@user_errors
def eos(
    case_file: Optional[Path] = typer.Argument(
        None, help="case YAML (default: the study's fluid)", metavar="[CASE.yaml]"
    ),
    T: float = typer.Option(0.6, "--T", help="temperature"),
    as_json: bool = typer.Option(False, "--json", help="print JSON"),
    set_: List[str] = typer.Option([], "--set", help="override a case field: a.b=VALUE"),
):
    """Thermodynamics of the case's fluid: critical point, binodal, saturation pressure, latent heat."""
    from .config import load_case
    from .errors import ConfigError

    case = load_case(case_file, set_)
    f = case.vdw()
    import math

    if not math.isfinite(T) or T <= 0:
        raise ConfigError(f"--T {T:g}: the temperature must be a positive finite number")
    data = f.summary(T)
    if as_json:
        typer.echo(json.dumps(data, indent=2, allow_nan=False))
        return
    from rich.console import Console
    from rich.table import Table

    tab = Table(title=f"van der Waals fluid at T = {T:g}")
    tab.add_column("quantity")
    tab.add_column("value", justify="right")
    for group in ("fluid", "critical", "binodal"):
        for k, v in data.get(group, {}).items():
            tab.add_row(f"{group}.{k}", f"{v:.8g}")
    tab.add_row("T/T_c", f"{data['T_over_Tc']:.6g}")
    Console().print(tab)
    if "binodal" not in data:
        typer.echo("supercritical: no liquid-vapour coexistence at this temperature")


@app.command()
@user_errors
def analyze(
    runs: List[Path] = typer.Argument(..., help="run files (HDF5) to analyse; several are compared"),
    out: Path = typer.Option(Path("analysis"), "--out", help="output directory"),
    bins: int = typer.Option(20, "--bins", min=1, help="radial histogram bins"),
    windows: int = typer.Option(5, "--windows", min=1, help="time windows of the deposition record"),
    times: Optional[List[float]] = typer.Option(
        None, "--time", help="snapshot times of the morphology figures (repeat the option; default: 4 over the run)"
    ),
):
    """Analyse run files: deposition histograms, ring measures, deposit maps, droplet series.

    Writes radial deposition histograms, deposits per time window, deposit maps, ring measures,
    droplet series and morphology figures, and DIR/analysis.json (keys in docs/user-guide.md)."""
    from .analyze import analyze as _analyze

    res = _analyze(runs, out, bins=bins, windows=windows, times=times)
    for r in res["runs"]:
        c = r["counts"]
        ring = r["ring"]
        peak = f"{ring['peak_radius']:.3g}" if ring["peak_radius"] is not None else "-"
        typer.echo(
            f"{r['name']}: deposited {c['deposited']}, suspended {c['suspended']}, escaped {c['escaped']}; "
            f"ring peak radius {peak}, mean range "
            f"{r['mean_range']:.3g}"
            if r["mean_range"] is not None
            else f"{r['name']}: no deposit"
        )
    typer.echo(f"wrote {out}/analysis.json and {sum(len(r['figures']) for r in res['runs'])} figures")


@app.command()
@user_errors
def sweep(
    sweep_file: Path = typer.Argument(
        ..., help="sweep YAML: a base case and a grid or list of overrides", metavar="SWEEP.yaml"
    ),
    scheduler: Optional[str] = typer.Option(
        None, "--scheduler", help="address of a running Dask scheduler (default: a local cluster)"
    ),
    workers: int = typer.Option(2, "--workers", min=1, help="local cluster: worker processes"),
    out: Optional[Path] = typer.Option(None, "--out", help="output directory (default sweeps/<name>)"),
    no_analysis: bool = typer.Option(False, "--no-analysis", help="skip the analyze comparison at the end"),
):
    """Run every case of a sweep on Dask, one directory per case.

    Needs Dask: pip install 'coffeering\\[sweep]'.  Finished cases are skipped on a rerun and
    stopped ones resumed; a summary table and the analyze comparison come at the end."""
    from rich.console import Console
    from rich.table import Table

    from .sweep import sweep as _sweep

    console = _console()
    res = _sweep(sweep_file, out=out, scheduler=scheduler, workers=workers, console=console, analysis=not no_analysis)
    tab = Table(title=f"coffeering sweep -> {res['out']}")
    for col in ("case", "status", "steps", "t", "wall s", "deposited", "mean range"):
        tab.add_column(col)
    fmt = lambda v, f: "-" if v is None else format(v, f)  # noqa: E731
    for r in res["cases"]:
        tab.add_row(
            r["name"],
            r["status"] if r["status"] != "failed" else f"[red]failed[/]: {r.get('error', '')}",
            fmt(r.get("steps"), "d"),
            fmt(r.get("time"), ".4g"),
            fmt(r.get("wall_seconds"), ".1f"),
            fmt(r.get("deposited"), "d"),
            fmt(r.get("mean_range"), ".3g"),
        )
    Console().print(tab)
    typer.echo(f"wrote {res['out']}/summary.json" + (f" and {res['analysis']}" if res.get("analysis") else ""))
    if any(r["status"] == "failed" for r in res["cases"]):
        raise typer.Exit(code=3)


@app.command()
def schema():
    """Print the JSON schema of case files (for editors)."""
    from .config import schema as _schema

    typer.echo(json.dumps(_schema(), indent=2))


@app.command()
@user_errors
def validate(
    names: List[str] = typer.Argument(None, help="validation cases (default: all)"),
    all_: bool = typer.Option(False, "--all", help="every registered case (the default when no NAME is given)"),
    quick: bool = typer.Option(False, "--quick", help="CI-sized runs"),
    out: Path = typer.Option(Path("validation_out"), "--out", help="output directory"),
    threads: Optional[int] = typer.Option(None, "--threads", min=1, help="CPU threads (default: all)"),
):
    """Run validation cases against their references; exit 1 if any fails.

    Writes NAME.json and NAME.png per case and DIR/report.md (a table of every case: measured
    value, reference, tolerance, verdict; figures, run times, machine and version)."""
    from rich.console import Console
    from rich.table import Table

    from .errors import ConfigError
    from .validation import REGISTRY, fmt_value, row_verdict, run_validation, write_report

    if threads is not None:
        import numba

        from .backends import check_threads

        check_threads(threads, "--threads")
        numba.set_num_threads(threads)
    if all_ and names:
        raise ConfigError("give validation case names or --all, not both")
    names = list(names or REGISTRY)
    unknown = [n for n in names if n not in REGISTRY]
    if unknown:
        raise ConfigError(f"unknown validation case(s): {', '.join(unknown)} (known: {', '.join(REGISTRY)})")
    console = Console()
    results = []
    for name in names:
        console.print(f"[bold]validate[/] {name} ({'quick' if quick else 'full'}) ...")
        results.append(run_validation(name, quick=quick, out=out))
    tab = Table(title="coffeering validate")
    for col in ("case", "verdict", "metric", "value", "reference", "tolerance"):
        tab.add_column(col)
    shade = {"pass": "[green]pass[/]", "FAIL": "[red]FAIL[/]", "-": "-"}
    for r in results:
        first = True
        for key, row in r.get("table", {}).items():
            case = f"{r['name']} ({'pass' if r['passed'] else 'FAIL'})"
            tab.add_row(
                case if first else "",
                shade[row_verdict(row)],
                key,
                fmt_value(row["value"]),
                fmt_value(row["reference"]),
                str(row["tolerance"]),
            )
            first = False
    console.print(tab)
    report = write_report(results, out, quick=quick)
    console.print(f"wrote {out}/<name>.json and .png, and {report}")
    if not all(r["passed"] for r in results):
        raise typer.Exit(code=1)


def main() -> None:  # console-script entry point
    app()


if __name__ == "__main__":
    main()
