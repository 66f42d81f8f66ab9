"""coffeering sweep on a local Dask cluster: the same outputs as the cases run one after the
other, and a rerun skips the finished cases."""

from __future__ import annotations

import json

import h5py
import numba
import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

pytest.importorskip("dask.distributed")

from coffeering.cli import app  # noqa: E402
from coffeering.io.hdf5 import complete_snapshots  # noqa: E402

from .helpers import assert_same_groups, tiny_case_file  # noqa: E402


def test_sweep_of_two_cases_matches_sequential_runs_and_skips_on_rerun(tmp_path):
    from coffeering.config import load_case
    from coffeering.runner import run_case

    base = tiny_case_file(tmp_path / "base.yaml")
    data = yaml.safe_load(base.read_text())
    data["run"]["steps"] = 30
    base.write_text(yaml.safe_dump(data))
    (tmp_path / "sw.yaml").write_text(yaml.safe_dump({"base": "base.yaml", "grid": {"wall.superheat": [0.2, 0.3]}}))
    out = tmp_path / "out"
    r = CliRunner().invoke(app, ["sweep", str(tmp_path / "sw.yaml"), "--workers", "2", "--out", str(out)])
    assert r.exit_code == 0, r.output
    summary = json.loads((out / "summary.json").read_text())
    assert [c["name"] for c in summary["cases"]] == ["superheat_0.2", "superheat_0.3"]
    assert all(c["status"] == "finished" for c in summary["cases"])
    assert (out / "analysis" / "analysis.json").exists()

    # the same cases one after the other, in this process, with the workers' thread count (1)
    try:
        for dT in (0.2, 0.3):
            name = f"superheat_{dT}"
            case = load_case(base, [f"wall.superheat={dT}"])
            case.name = name
            seq = tmp_path / f"seq_{dT}.h5"
            run_case(case, seq, threads=1, progress=False)
            with h5py.File(seq, "r") as fa, h5py.File(out / name / "run.h5", "r") as fb:
                na, nb = complete_snapshots(fa), complete_snapshots(fb)
                assert na == nb and len(na) >= 3
                for k in na:
                    for key in ("position", "velocity", "density", "temperature", "id"):
                        assert np.array_equal(fa["snapshots"][k][key][()], fb["snapshots"][k][key][()]), (name, k)
                    for key in ("position", "state"):
                        assert np.array_equal(
                            fa["snapshots"][k]["points"][key][()], fb["snapshots"][k]["points"][key][()]
                        )
                for key in fa["totals"]:
                    assert np.array_equal(fa["totals"][key][()], fb["totals"][key][()]), key
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)

    mtimes = {c: (out / c / "run.h5").stat().st_mtime_ns for c in ("superheat_0.2", "superheat_0.3")}
    r = CliRunner().invoke(app, ["sweep", str(tmp_path / "sw.yaml"), "--out", str(out), "--no-analysis"])
    assert r.exit_code == 0, r.output
    summary = json.loads((out / "summary.json").read_text())
    assert all(c["status"] == "skipped" for c in summary["cases"])
    assert all(c["steps"] == 30 for c in summary["cases"])
    assert mtimes == {c: (out / c / "run.h5").stat().st_mtime_ns for c in mtimes}


def test_sweep_file_errors_are_one_line(tmp_path):
    (tmp_path / "bad.yaml").write_text("base: nothere.yaml\ngrid: {wall.superheat: [0.1]}\n")
    r = CliRunner().invoke(app, ["sweep", str(tmp_path / "bad.yaml")])
    assert r.exit_code == 2 and "no such file" in r.output
    base = tiny_case_file(tmp_path / "base.yaml")
    (tmp_path / "typo.yaml").write_text(f"base: {base.name}\ngrid: {{wall.superhat: [0.1]}}\n")
    r = CliRunner().invoke(app, ["sweep", str(tmp_path / "typo.yaml")])
    assert r.exit_code == 2 and "superhat" in r.output
    (tmp_path / "empty.yaml").write_text(f"base: {base.name}\n")
    r = CliRunner().invoke(app, ["sweep", str(tmp_path / "empty.yaml")])
    assert r.exit_code == 2 and "no cases" in r.output


def test_the_study_sweep_file_holds_the_four_2d_cases():
    """Each of the sweep's cases is the study's 2D config of that name, field by field (the sweep
    once ran the hydrophobic case with the hydrophilic wall's receding angle)."""
    from pathlib import Path

    from coffeering.config import load_case
    from coffeering.sweep import load_sweep

    configs = Path(__file__).resolve().parents[1] / "configs"
    spec, cases = load_sweep(configs / "sweep_study_2d.yaml")
    assert [name for name, _ in cases] == ["superheat_0.1", "superheat_0.2", "superheat_0.3", "hydrophobic_0.1"]
    for name, case in cases:
        ref = load_case(configs / f"{name}_2d.yaml").model_dump()
        got = case.model_dump()
        ref.pop("name"), got.pop("name")
        assert got == ref, name


def test_sweep_without_dask_says_how_to_install_it(tmp_path, monkeypatch):
    import sys

    base = tiny_case_file(tmp_path / "base.yaml")
    (tmp_path / "sw.yaml").write_text(f"base: {base.name}\ngrid: {{wall.superheat: [0.1]}}\n")
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails as if not installed
    r = CliRunner().invoke(app, ["sweep", str(tmp_path / "sw.yaml"), "--out", str(tmp_path / "out")])
    assert r.exit_code == 2 and "pip install 'coffeering[sweep]'" in r.output
    assert not (tmp_path / "out").exists()  # nothing written before the check


def test_a_task_run_again_never_starts_its_finished_case_over(tmp_path):
    """What Dask does when a worker dies holding a finished case's result: it runs the task again.
    The task reads its case's files first, so the second run returns the finished case as its file
    says and leaves the file byte for byte as it was."""
    import hashlib

    from coffeering.config import case_to_yaml, load_case
    from coffeering.sweep import run_one

    case = load_case(tiny_case_file(tmp_path / "base.yaml"))
    case.name = "c"
    d = tmp_path / "c"
    d.mkdir()
    text = case_to_yaml(case)
    (d / "case.yaml").write_text(text)
    try:
        first = run_one(text, str(d), 1)
        assert first["status"] == "finished" and first["steps"] == 60
        before = hashlib.sha256((d / "run.h5").read_bytes()).hexdigest()
        again = run_one(text, str(d), 1)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert again["status"] == "finished" and again["steps"] == first["steps"] and again["time"] == first["time"]
    assert hashlib.sha256((d / "run.h5").read_bytes()).hexdigest() == before


def same_run(a_path, b_path) -> None:
    """Every complete snapshot (all datasets, points and bodies), the totals, the droplet series
    and the deposit and escape tables of two run files are bit-identical."""
    with h5py.File(a_path, "r") as fa, h5py.File(b_path, "r") as fb:
        na, nb = complete_snapshots(fa), complete_snapshots(fb)
        assert na == nb and len(na) >= 3
        for k in na:
            assert_same_groups(fa["snapshots"][k], fb["snapshots"][k], same_keys=True)
        for g in ("totals", "droplet", "deposits", "escapes"):
            assert (g in fa) == (g in fb), g
            if g in fa:
                assert_same_groups(fa[g], fb[g], same_keys=True)


@pytest.mark.parametrize("victim", ["idle", "busy"])
def test_a_sweep_survives_a_killed_worker_with_bit_identical_files(tmp_path, victim):
    """A short and a long case on two worker processes.  When the short one has finished and the
    long one is part-way (at a random moment), a worker is killed with SIGKILL: the idle one that
    ran the short case ("idle": before, Dask recomputed its lost result from scratch over the
    finished file) or the one running the long case ("busy": its task must resume from the
    checkpoint wherever Dask puts it).  Every case's file is then bit-identical to the same case
    run alone, and the sweep calls both finished."""
    import random
    import subprocess
    import sys
    import time

    psutil = pytest.importorskip("psutil")
    from coffeering.config import load_case
    from coffeering.runner import run_case

    base = tiny_case_file(tmp_path / "base.yaml", every=40, ckpt=20)
    steps = {"short": 80, "long": 480}
    (tmp_path / "sw.yaml").write_text(
        yaml.safe_dump({"base": "base.yaml", "cases": [{"name": n, "set": {"run.steps": k}} for n, k in steps.items()]})
    )
    out = tmp_path / "out"
    p = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "coffeering.cli",
            "sweep",
            str(tmp_path / "sw.yaml"),
            "--workers",
            "2",
            "--out",
            str(out),
            "--no-analysis",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    # the long case this far through its steps: for the idle worker late, so that a recompute of
    # the short case (a restarted worker, then its whole run) could not end before the sweep does
    at = random.uniform(0.75, 0.9) if victim == "idle" else random.uniform(0.3, 0.7)

    def fraction(n):
        try:
            return json.loads((out / n / "progress.json").read_text())["fraction"]
        except (OSError, ValueError, KeyError):
            return 0.0

    # Which worker is busy is read from their CPU use as soon as the short case is done (the long
    # one is then about a sixth through), not at the kill's moment: a 0.3 s sample taken that
    # late let the long case finish before the kill on a fast machine.
    deadline = time.time() + 300
    while time.time() < deadline and fraction("short") < 0.99:
        time.sleep(0.02)
    workers = [c for c in psutil.Process(p.pid).children(recursive=True) if "spawn_main" in " ".join(c.cmdline())]
    assert len(workers) == 2, workers
    for w in workers:
        w.cpu_percent(None)
    time.sleep(0.3)
    busy = sorted(workers, key=lambda w: w.cpu_percent(None))
    while time.time() < deadline and fraction("long") < at:
        time.sleep(0.02)
    assert fraction("long") < 1.0, "the long case ended before the kill"
    (busy[-1] if victim == "busy" else busy[0]).kill()
    _, err = p.communicate(timeout=600)
    assert p.returncode == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert [c["status"] for c in summary["cases"]] == ["finished", "finished"], summary
    try:
        for n, k in steps.items():
            case = load_case(base, [f"run.steps={k}"])
            case.name = n
            ref = tmp_path / f"ref_{n}.h5"
            run_case(case, ref, threads=1, progress=False)
            same_run(ref, out / n / "run.h5")
            with h5py.File(out / n / "run.h5", "r") as f:
                assert "summary" in f.attrs and "failure" not in f.attrs
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


def test_the_skip_logic_does_not_trust_a_damaged_file(tmp_path):
    """A run file whose summary attribute is damaged, or that is not HDF5, is not a finished case."""
    from coffeering.sweep import run_status

    run = tmp_path / "run.h5"
    with h5py.File(run, "w") as f:
        f.attrs["summary"] = "{not json"
    assert run_status(run) == "new"
    (tmp_path / "run.ckpt.h5").write_bytes(b"")
    assert run_status(run) == "resumable"
    run.write_bytes(b"garbage")
    assert run_status(run) == "new"
    with h5py.File(run, "w") as f:
        f.attrs["summary"] = json.dumps({"steps": 3})
    assert run_status(run) == "finished"
