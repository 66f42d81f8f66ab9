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

from .helpers import tiny_case_file  # noqa: E402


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
                        assert np.array_equal(fa["snapshots"][k]["points"][key][()],
                                              fb["snapshots"][k]["points"][key][()])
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
    from pathlib import Path

    from coffeering.sweep import load_sweep

    spec, cases = load_sweep(Path(__file__).resolve().parents[1] / "configs" / "sweep_study_2d.yaml")
    got = {name: (c.wall.superheat, c.wall.wettability) for name, c in cases}
    assert got == {"superheat_0.1": (0.1, "hydrophilic"), "superheat_0.2": (0.2, "hydrophilic"),
                   "superheat_0.3": (0.3, "hydrophilic"), "hydrophobic_0.1": (0.1, "hydrophobic")}


def test_sweep_without_dask_says_how_to_install_it(tmp_path, monkeypatch):
    import sys

    base = tiny_case_file(tmp_path / "base.yaml")
    (tmp_path / "sw.yaml").write_text(f"base: {base.name}\ngrid: {{wall.superheat: [0.1]}}\n")
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails as if not installed
    r = CliRunner().invoke(app, ["sweep", str(tmp_path / "sw.yaml"), "--out", str(tmp_path / "out")])
    assert r.exit_code == 2 and "pip install 'coffeering[sweep]'" in r.output
    assert not (tmp_path / "out").exists()  # nothing written before the check
