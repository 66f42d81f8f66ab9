"""Runs that survive: SIGKILL keeps every completed snapshot, a resumed run is bit-identical to an
uninterrupted one, Ctrl-C writes a final snapshot and a checkpoint, a blow-up stops with a
one-line message and the last good snapshot, and bad outputs fail before the run.

The kill and interrupt tests run ``coffeering run`` in a subprocess (a signal must reach a real
process); every run here uses the same thread count, so the bit-identity claim is the one the
docs/user-guide.md makes (CPU, same threads)."""

from __future__ import annotations

import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from coffeering.cli import app
from coffeering.io.hdf5 import complete_snapshots

from .helpers import FIXED_RANGE, STEPS, assert_same_groups, tiny_case_file

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def cli(*args, **kw):
    return subprocess.Popen(
        [sys.executable, "-m", "coffeering.cli", *args, "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def start_and_wait(yml, run, step: int):
    """`coffeering run` in a subprocess, returned while it is stepping: once its checkpoint
    (written beside and renamed over the last one, at t = 0 and every 5 of the 60 steps) is at
    ``step`` or later.  Going by the run's own step, not by seconds, puts the signal at that point
    of the run however fast the machine is, and whether or not the run had to compile first (the
    compiled code is cached on disk: the tiny run takes under a second).  Also returns the time
    between the last two checkpoints seen (for a delay into the next steps)."""
    from coffeering.io.checkpoint import checkpoint_path

    p = cli("run", str(yml), "--out", str(run))
    ck = checkpoint_path(run)
    t0, seen, times = time.time(), -1, []
    while seen < step:
        assert p.poll() is None, p.stderr.read() or f"the run ended at checkpoint step {seen}"
        assert time.time() - t0 < 300, "slow"
        try:
            with h5py.File(ck, "r") as f:  # a whole file: each is renamed into place
                now = int(f.attrs["step"])
        except (OSError, KeyError):
            now = seen
        if now != seen:
            seen = now
            times.append(time.time())
        time.sleep(0.002)
    return p, (times[-1] - times[-2]) if len(times) > 1 else 0.01


def snapshots_by_step(f):
    return {int(f["snapshots"][k].attrs["step"]): f["snapshots"][k] for k in complete_snapshots(f)}


def assert_same_run(ref_path, path):
    """Every snapshot both files hold at the same step is bit-identical (all datasets, points and
    bodies included), and so are the totals rows of the same steps and the deposit table."""
    with h5py.File(ref_path, "r") as fa, h5py.File(path, "r") as fb:
        sa, sb = snapshots_by_step(fa), snapshots_by_step(fb)
        assert max(sb) == max(sa) == STEPS
        assert set(sa) <= set(sb)

        for s in sa:
            assert_same_groups(sa[s], sb[s])
        ta, tb = list(fa["totals"]["step"][()]), list(fb["totals"]["step"][()])
        for key in fa["totals"]:
            x = fa["totals"][key][()]
            y = fb["totals"][key][()][[tb.index(s) for s in ta]]
            assert np.array_equal(x, y), key
        for g in ("deposits", "escapes"):
            assert (g in fa) == (g in fb)
            if g in fa:
                for key in fa[g]:
                    assert np.array_equal(fa[g][key][()], fb[g][key][()])


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted run (in this process: the same code and thread count as the CLI's)."""
    d = tmp_path_factory.mktemp("ref")
    yml = tiny_case_file(d / "tiny.yaml")
    r = CliRunner().invoke(app, ["run", str(yml), "--out", str(d / "ref.h5"), "--quiet"])
    assert r.exit_code == 0, r.output
    return yml, d / "ref.h5"


def resume(run):
    r = CliRunner().invoke(app, ["run", "--resume", str(run), "--quiet"])
    assert r.exit_code == 0, r.output


def test_sigkill_keeps_every_completed_snapshot_and_resume_is_bit_identical(reference, tmp_path):
    yml, ref = reference
    run = tmp_path / "killed.h5"
    step = 5 * random.randint(1, 8)  # a checkpoint of the run's 60 steps
    p, interval = start_and_wait(yml, run, step)
    delay = random.uniform(0.0, min(interval, 0.5))  # then a moment inside the next checkpoint's steps
    time.sleep(delay)
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert p.returncode == -signal.SIGKILL, f"the run ended before the kill (step {step}, {delay:.3f} s)"
    with h5py.File(run, "r") as f:  # opens, and every marked snapshot is whole and finite
        snaps = snapshots_by_step(f)
        assert 0 in snaps
        for s, g in snaps.items():
            n = int(g.attrs["n_particles"])
            for key in ("position", "velocity", "density", "temperature", "id"):
                assert g[key].shape[0] == n and np.all(np.isfinite(g[key][()])), (s, key)
    resume(run)
    assert_same_run(ref, run)


def test_ctrl_c_writes_a_final_snapshot_and_checkpoint_and_resumes(reference, tmp_path):
    yml, ref = reference
    run = tmp_path / "int.h5"
    p, _ = start_and_wait(yml, run, 15)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=300)
    assert p.returncode == 130, err
    assert "interrupted at step" in err and "--resume" in err
    from coffeering.io.checkpoint import read_checkpoint

    step = read_checkpoint(run)["meta"]["step"]
    assert 0 < step < STEPS
    with h5py.File(run, "r") as f:
        assert max(snapshots_by_step(f)) == step  # the final snapshot is the checkpoint's state
        assert "summary" not in f.attrs  # not a finished run
    resume(run)
    assert_same_run(ref, run)


def test_injected_nan_stops_with_a_message_and_keeps_the_last_good_snapshot(tmp_path, monkeypatch):
    from coffeering.sim import Simulation

    yml = tiny_case_file(tmp_path / "tiny.yaml")
    orig = Simulation.advance
    victim = {}

    def advance(self):
        info = orig(self)
        if self.step == 23 and not self._relaxing:
            i = int(np.flatnonzero(self.state.kind[: self.state.n] == 0)[7])
            victim["pid"] = int(self.state.pid[i])
            self.state.e[i] = np.nan  # its temperature is NaN in the next step
        return info

    monkeypatch.setattr(Simulation, "advance", advance)
    out = tmp_path / "nan.h5"
    r = CliRunner().invoke(app, ["run", str(yml), "--out", str(out), "--quiet"])
    assert r.exit_code == 3, r.output
    line = [ln for ln in r.output.splitlines() if ln.startswith("error:")]
    assert len(line) == 1
    assert "step 24" in line[0] and "temperature" in line[0] and f"particle id {victim['pid']}" in line[0]
    with h5py.File(out, "r") as f:
        snaps = snapshots_by_step(f)
        assert max(snaps) == 20  # the last good one (every 10 steps); nothing of the bad state
        assert np.all(np.isfinite(snaps[20]["temperature"][()]))
        assert "step 24" in f.attrs["failure"]


def test_unwritable_output_fails_before_the_run(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    t0 = time.time()
    r = CliRunner().invoke(app, ["run", str(CONFIGS / "drop_2d_small.yaml"), "--out", str(blocker / "run.h5")])
    assert r.exit_code == 2 and "cannot create the directory" in r.output
    assert time.time() - t0 < 5  # before anything is built


def test_too_little_disk_fails_before_the_first_step(tmp_path, monkeypatch):
    import shutil

    from coffeering.sim import Simulation

    yml = tiny_case_file(tmp_path / "tiny.yaml")
    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(shutil, "disk_usage", lambda p: usage._replace(free=1000))
    stepped = []
    monkeypatch.setattr(Simulation, "run", lambda self, *a, **k: stepped.append(1))
    r = CliRunner().invoke(app, ["run", str(yml), "--out", str(tmp_path / "r.h5"), "--quiet"])
    assert r.exit_code == 2 and "MB free" in r.output, r.output
    assert not stepped and not (tmp_path / "r.h5").exists()


def test_existing_output_needs_overwrite(tmp_path):
    out = tmp_path / "r.h5"
    out.write_bytes(b"precious")
    r = CliRunner().invoke(app, ["run", str(CONFIGS / "drop_2d_small.yaml"), "--out", str(out)])
    assert r.exit_code == 2 and "--overwrite" in r.output
    assert out.read_bytes() == b"precious"


def test_particle_outside_the_domain_and_step_floor_are_named():
    from coffeering.config import Case
    from coffeering.errors import SimulationError
    from coffeering.sim import Simulation
    from coffeering.validation.wall import sessile_case

    case = sessile_case(
        0.5, 8.0, 0.3, "neutral", vapour={"ratio": 0.008}, height_factor=3.0, relax_steps=0, long_range=FIXED_RANGE
    )
    sim = Simulation(case)
    st = sim.state
    st.pos[1, 5] = np.inf  # flung out (the cell search would clamp it into an edge cell)
    with pytest.raises(SimulationError, match=rf"step 1: particle id {int(st.pid[5])} left the domain \(y = inf"):
        sim._check_bounds()
    st.pos[1, 5] = sim.domain.wall_pos - 0.1
    with pytest.raises(SimulationError, match=rf"step 1: particle id {int(st.pid[5])} crossed the wall"):
        sim._check_bounds()
    data = case.model_dump()
    data["numerics"]["dt_min"] = 1.0  # far above any step this case takes
    with pytest.raises(SimulationError, match=r"step 1: time step .* fell below numerics.dt_min .* set by particle id"):
        Simulation(Case.model_validate(data))


def test_the_end_of_evaporation_stops_the_run_and_dries_the_remnant(tmp_path):
    """run.stop_liquid_fraction (the runner's totals callback): the run stops at the first totals
    row whose liquid volume is below that fraction of the initial one, the point particles the
    remnant still holds deposit there (at that time, on the wall), and the file is a finished run
    whose last snapshot, totals row and checkpoint are of that step."""
    import h5py

    from coffeering.config import load_case
    from coffeering.runner import run_case

    case = load_case(
        CONFIGS / "droplet_2d.yaml",
        [
            "initial.relax_steps=20",
            "run.stop_liquid_fraction=0.9999",
            "particles.points.count=6",
            "output.totals_every=5",
            "output.every_steps=50",
            f"numerics.long_range.mode={FIXED_RANGE['mode']}",
            "case.box_factor=7.5",  # the fixed range's vapour fits the study's box (the config's is the default's)
        ],
    )
    out = tmp_path / "dry.h5"
    summary = run_case(case, out, steps=400, progress=False)
    assert summary["steps"] < 400 and summary["steps"] % 5 == 0
    with h5py.File(out, "r") as f:
        assert "summary" in f.attrs
        tot, drop = f["totals"], f["droplet"]
        assert tot["step"][-1] == summary["steps"]
        v = drop["volume"][()]
        assert v[-1] < 0.9999 * v[0] and np.all(v[:-1] >= 0.9999 * v[0])  # the first row below it
        last = sorted(f["snapshots"])[-1]
        assert f["snapshots"][last].attrs["step"] == summary["steps"]
        dep_t = f["deposits"]["time"][()] if "deposits" in f else np.array([])
    counts = summary["points"]
    assert sum(counts.values()) == 6 and counts["deposited"] == dep_t.size
    # the particles the remnant held (all still suspended so early) deposited at the stop: the dry-out
    assert counts["suspended"] == 0 and np.sum(dep_t == summary["time"]) >= 1


def test_a_checkpoint_from_before_the_parameter_record_resumes_the_same(tmp_path):
    """Checkpoints written before the named parameter record hold a vector /par: it is read by its
    old layout into the same record, and the run it continues is the same bit for bit; a vector
    of another length is a one-line error."""
    from coffeering.config import load_case
    from coffeering.errors import ConfigError
    from coffeering.io.checkpoint import checkpoint_path, read_checkpoint, write_checkpoint
    from coffeering.physics import params as P
    from coffeering.sim import Simulation

    case = load_case(tiny_case_file(tmp_path / "tiny.yaml"))
    sim = Simulation(case, backend_name="cpu")
    sim.run(steps=5)
    run = tmp_path / "r.h5"
    write_checkpoint(sim.checkpoint_data(), run, {})
    new = read_checkpoint(run)
    vec = [float(getattr(sim.par, k)) for k in P.LEGACY_VECTOR]
    with h5py.File(checkpoint_path(run), "a") as f:
        del f["params"]
        f.create_dataset("par", data=vec)
    old = read_checkpoint(run)
    assert P.from_sections(old["params"]) == P.from_sections(new["params"]) == sim.par
    a, b = (Simulation.from_checkpoint(case, d, backend_name="cpu") for d in (new, old))
    for s in (a, b, sim):
        s.run(steps=3)
    n = sim.state.n
    assert a.state.n == b.state.n == n
    for name in ("pos", "vel", "e", "rho"):
        assert np.array_equal(getattr(a.state, name)[..., :n], getattr(b.state, name)[..., :n])
        assert np.array_equal(getattr(a.state, name)[..., :n], getattr(sim.state, name)[..., :n])
    with h5py.File(checkpoint_path(run), "a") as f:
        del f["par"]
        f.create_dataset("par", data=vec[:-1])
    with pytest.raises(ConfigError, match="layout") as err:
        read_checkpoint(run)
    assert "\n" not in str(err.value)
