"""The command line: every command through typer's CliRunner, and bad input -> exit code 2."""

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from coffeering.cli import app

runner = CliRunner()
CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def test_eos_json():
    r = runner.invoke(app, ["eos", "--T", "0.6", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert abs(d["binodal"]["rho_l"] - 1.3875) < 1e-4
    assert abs(d["critical"]["T_c"] - 1.1501) < 1e-4
    assert abs(d["critical"]["rho_c"] - 0.5714) < 1e-4


def test_eos_table_and_case(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("fluid:\n  alpha: 80000\n")
    r = runner.invoke(app, ["eos", str(p), "--T", "0.7"])
    assert r.exit_code == 0 and "rho_l" in r.output


def test_schema():
    r = runner.invoke(app, ["schema"])
    assert r.exit_code == 0
    assert "properties" in json.loads(r.output)


@pytest.mark.parametrize("args,needle", [
    (["run", "missing.yaml"], "no such file"),
    (["run", "BAD", "--set", "case.nothing=1"], "no field"),
    (["eos", "--T", "-1"], "positive"),
    (["run", "BAD", "--threads", "999", "--steps", "1"], "threads"),
    (["validate", "conservation", "--threads", "999"], "threads"),
    (["run", "BAD", "--out", "/proc/no/such/dir/x.h5", "--steps", "1"], "--out"),
    (["run", "BAD", "--backend", "cuda", "--steps", "1"], "backend cuda"),  # no GPU here, or backend incomplete
    (["run", "BAD", "--backend", "gpu", "--steps", "1"], "--backend gpu"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, args, needle):
    args = [str(CONFIGS / "drop_2d_small.yaml") if a == "BAD" else a for a in args]
    r = runner.invoke(app, args)
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in r.output


def test_run_writes_hdf5_and_xdmf(tmp_path):
    out = tmp_path / "drop.h5"
    r = runner.invoke(app, ["run", str(CONFIGS / "drop_2d_small.yaml"), "--out", str(out), "--steps", "12",
                            "--set", "output.every_steps=5", "--threads", "1", "--quiet"])
    assert r.exit_code == 0, r.output
    with h5py.File(out) as f:
        for k in ("coffeering_version", "backend", "precision", "numba_version", "command_line", "case"):
            assert k in f.attrs
        assert "every_steps: 5" in f.attrs["case"]
        snaps = sorted(f["snapshots"])
        assert len(snaps) == 4  # steps 0, 5, 10 and the final 12
        g = f["snapshots"][snaps[-1]]
        assert g.attrs["step"] == 12 and g.attrs["time"] > 0
        for k in ("position", "velocity", "density", "temperature", "internal_energy", "smoothing_length",
                  "mass", "kind", "id"):
            assert k in g
        assert np.array_equal(g["id"][()], np.arange(g["id"].shape[0]))
        assert g["position"].shape[1] == 2
        tot = f["totals"]
        assert tot["time"].shape[0] >= 2 and tot["momentum"].shape[1] == 2
        assert np.all(tot["mass"][()] == tot["mass"][0])
    x = out.with_suffix(".xdmf").read_text()
    assert x.count("<Grid Name=\"step_") == 4 and "drop.h5:/snapshots/000003/position" in x


def test_validate_unknown_case_exits_2():
    r = runner.invoke(app, ["validate", "no_such_case"])
    assert r.exit_code == 2 and "unknown validation case" in r.output


def test_validate_all_quick_writes_the_report(tmp_path):
    """`validate --all --quick` (CI-sized, every case: the README gives its run time): every case
    writes its JSON and figure, report.md has a row per case with its verdict, run time, machine
    and version; the cases that pass on this code do (conservation to its formula-free limits:
    momentum 1e-10, energy 0.5 %, mass exact; the T = 0.6 film at the binodal), and the exit code
    says whether all passed."""
    from coffeering import __version__
    from coffeering.validation import REGISTRY

    r = runner.invoke(app, ["validate", "--all", "--quick", "--out", str(tmp_path)])
    report = (tmp_path / "report.md").read_text()
    results = {name: json.loads((tmp_path / f"{name}.json").read_text()) for name in REGISTRY}
    for name, data in results.items():
        assert set(data) >= {"name", "passed", "metrics", "reference", "tolerance", "wall_seconds"}
        assert (tmp_path / data["figure"]).stat().st_size > 1000, name
        verdict = "pass" if data["passed"] else "FAIL"
        assert f"| {name} ({'pass' if data['passed'] else '**FAIL**'}) |" in report
        assert f"## {name}: {verdict}" in report
    assert f"coffeering {__version__}" in report and "cores" in report
    cons = results["conservation"]["metrics"]
    assert cons["steps"] >= 2000
    assert cons["momentum_change_relative"] < 1e-10
    assert cons["energy_drift_relative_max"] < 5e-3
    assert cons["mass_change"] == 0.0
    for name in ("conservation", "drop_stability", "contact_angle", "droplet_flow", "brownian"):
        assert results[name]["passed"], name
    # deposition_pattern: every particle in one state in both runs (its ring criterion fails at CI
    # size: README, "Validation")
    for run in results["deposition_pattern"]["metrics"]["runs"].values():
        assert run["one_state"]
    # coexistence: at T = 0.6, the study's temperature, the default (fixed-range) film reaches the
    # Maxwell binodal within the targets, 2 % for the liquid and 10 % for the vapour; at 0.7 and 0.8
    # the vapour does not yet (the sparse vapour lacks its own mean-field cohesion: README)
    # contact_angle: w = 1 is a symmetry plane (90 degrees); above 1 the drop spreads, below it beads up
    angles = dict(zip(results["contact_angle"]["metrics"]["factors"], results["contact_angle"]["metrics"]["angles"]))
    assert angles[0.75] > 100.0 and angles[1.5] < 80.0 and abs(angles[1.0] - 90.0) < 5.0
    (film,) = [p for p in results["coexistence"]["points"] if p["T"] == 0.6 and p["dim"] == 2]
    assert film["mode"] == "fixed" and film["steps"] == 3000
    assert abs(film["err_l"]) < 0.02 and abs(film["err_v"]) < 0.10
    assert r.exit_code == (0 if all(d["passed"] for d in results.values()) else 1), r.output


def test_validate_all_with_names_exits_2():
    r = runner.invoke(app, ["validate", "--all", "conservation"])
    assert r.exit_code == 2 and "not both" in r.output


def test_run_droplet_on_wall_writes_budget_and_droplet_series(tmp_path):
    out = tmp_path / "d.h5"
    r = runner.invoke(app, ["run", str(CONFIGS / "droplet_2d.yaml"), "--steps", "40", "--out", str(out), "--quiet",
                            "--set", "initial.relax_steps=50"])
    assert r.exit_code == 0, r.output
    assert "mass closure" in r.output and "heat through the wall" in r.output
    with h5py.File(out, "r") as f:
        tot = f["totals"]
        for k in ("mass_out", "mass_in", "energy_out", "energy_in", "wall_heat", "top_work", "n_particles"):
            assert k in tot
        assert tot["wall_heat"][-1] > 0  # the wall is hotter than the drop
        d = f["droplet"]
        assert d["volume"].shape == tot["time"].shape
        assert np.all(np.isfinite(d["contact_angle"][()]))
        summary = json.loads(f.attrs["summary"])
        assert abs(summary["budget"]["mass_closure_relative"]) <= 1e-12
        snap = f["snapshots"][sorted(f["snapshots"])[-1]]
        assert 2 in snap["kind"][()]  # the buffer particles are written, labelled by kind


@pytest.mark.parametrize("setting,needle", [
    ("wall.wettability=-1", "wettability"),
    ("wall.wettability=sticky", "wettability"),
    ("case.height_factor=0.4", "height_factor"),
])
def test_wall_case_bad_input(setting, needle):
    r = runner.invoke(app, ["run", str(CONFIGS / "droplet_2d.yaml"), "--set", setting])
    assert r.exit_code == 2
    assert needle in r.output
    assert "Traceback" not in r.output
