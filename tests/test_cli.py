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


@pytest.mark.parametrize(
    "args,needle",
    [
        (["run", "missing.yaml"], "no such file"),
        (["run", "BAD", "--set", "case.nothing=1"], "no field"),
        (["eos", "--T", "-1"], "positive"),
        (["run", "BAD", "--threads", "999", "--steps", "1"], "threads"),
        (["validate", "conservation", "--threads", "999"], "threads"),
        (["run", "BAD", "--out", "/proc/no/such/dir/x.h5", "--steps", "1"], "--out"),
        (["run", "BAD", "--backend", "cuda", "--steps", "1"], "backend cuda"),  # no GPU here, or backend incomplete
        (["run", "BAD", "--backend", "gpu", "--steps", "1"], "--backend gpu"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, args, needle):
    args = [str(CONFIGS / "drop_2d_small.yaml") if a == "BAD" else a for a in args]
    r = runner.invoke(app, args)
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in r.output


def test_run_writes_hdf5_and_xdmf(tmp_path):
    out = tmp_path / "drop.h5"
    r = runner.invoke(
        app,
        [
            "run",
            str(CONFIGS / "drop_2d_small.yaml"),
            "--out",
            str(out),
            "--steps",
            "12",
            "--set",
            "output.every_steps=5",
            "--set",
            "numerics.long_range.mode=fixed",  # tests/helpers.py, FIXED_RANGE: the files, not the range
            "--threads",
            "1",
            "--quiet",
        ],
    )
    assert r.exit_code == 0, r.output
    with h5py.File(out) as f:
        for k in ("coffeering_version", "backend", "precision", "numba_version", "command_line", "case"):
            assert k in f.attrs
        assert "every_steps: 5" in f.attrs["case"]
        snaps = sorted(f["snapshots"])
        assert len(snaps) == 4  # steps 0, 5, 10 and the final 12
        g = f["snapshots"][snaps[-1]]
        assert g.attrs["step"] == 12 and g.attrs["time"] > 0
        for k in (
            "position",
            "velocity",
            "density",
            "temperature",
            "internal_energy",
            "smoothing_length",
            "mass",
            "kind",
            "id",
        ):
            assert k in g
        assert np.array_equal(g["id"][()], np.arange(g["id"].shape[0]))
        assert g["position"].shape[1] == 2
        tot = f["totals"]
        assert tot["time"].shape[0] >= 2 and tot["momentum"].shape[1] == 2
        assert np.all(tot["mass"][()] == tot["mass"][0])
    x = out.with_suffix(".xdmf").read_text()
    assert x.count('<Grid Name="step_') == 4 and "drop.h5:/snapshots/000003/position" in x


def test_validate_unknown_case_exits_2():
    r = runner.invoke(app, ["validate", "no_such_case"])
    assert r.exit_code == 2 and "unknown validation case" in r.output


def test_validate_all_with_names_exits_2():
    r = runner.invoke(app, ["validate", "--all", "conservation"])
    assert r.exit_code == 2 and "not both" in r.output


def test_run_droplet_on_wall_writes_budget_and_droplet_series(tmp_path):
    out = tmp_path / "d.h5"
    r = runner.invoke(
        app,
        [
            "run",
            str(CONFIGS / "droplet_2d.yaml"),
            "--steps",
            "40",
            "--out",
            str(out),
            "--quiet",
            "--set",
            "initial.relax_steps=50",
            "--set",
            "numerics.long_range.mode=fixed",  # tests/helpers.py, FIXED_RANGE: the run's plumbing, not the range
            "--set",
            "case.box_factor=7.5",  # the fixed range's vapour fits the study's box (the config's is the default's)
        ],
    )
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


@pytest.mark.parametrize(
    "setting,needle",
    [
        ("wall.wettability=-1", "wettability"),
        ("wall.wettability=sticky", "wettability"),
        ("case.height_factor=0.4", "height_factor"),
        ("particles.rigid=[{count: 1, diameter: 1.0, wall_friction: -0.2}]", "wall_friction"),
    ],
)
def test_wall_case_bad_input(setting, needle):
    r = runner.invoke(app, ["run", str(CONFIGS / "droplet_2d.yaml"), "--set", setting])
    assert r.exit_code == 2
    assert needle in r.output
    assert "Traceback" not in r.output
