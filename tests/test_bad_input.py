"""Hostile input: every command, fed what a careless or hostile user would give it, answers with
one line naming the field or file and exit code 2 (never a traceback), and never changes a file
it was not told to.  Classes: data loss (outputs that would overwrite or escape), values that
slip through (non-finite, coerced, physically impossible, ignored), files that are broken."""

import hashlib
import json
from pathlib import Path

import h5py
import pytest
from typer.testing import CliRunner

from coffeering.cli import app

runner = CliRunner()
CONFIGS = Path(__file__).resolve().parents[1] / "configs"
SMALL = str(CONFIGS / "drop_2d_small.yaml")


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a run that slips through writes runs/ here, not into the checkout


def one_line_error(r, needle: str, code: int = 2) -> str:
    """The command exited ``code`` with a single non-empty line containing ``needle``."""
    assert r.exit_code == code, r.output
    assert "Traceback" not in r.output, r.output
    lines = [ln for ln in r.output.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, r.output
    assert needle in lines[0], lines[0]
    return lines[0]


def digest(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def small_run(out: Path, *extra: str):
    # the fixed range: the files a run writes, not the range, are tested here (tests/helpers.py, FIXED_RANGE)
    fixed = ["--set", "numerics.long_range.mode=fixed"]
    return runner.invoke(
        app, ["run", SMALL, "--out", str(out), "--steps", "3", "--threads", "1", "--quiet", *fixed, *extra]
    )


# ---- data loss -------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["col.xdmf", "col", "col.ckpt.h5", "col.hdf5"])
def test_a_run_file_must_be_h5_and_not_a_checkpoint(tmp_path, name):
    r = small_run(tmp_path / name)
    one_line_error(r, "must end in .h5")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("companion", ["run.xdmf", "run.ckpt.h5"])
def test_an_existing_companion_is_not_replaced(tmp_path, companion):
    (tmp_path / companion).write_text("the user's file")
    before = digest(tmp_path / companion)
    r = small_run(tmp_path / "run.h5")
    one_line_error(r, companion)
    assert digest(tmp_path / companion) == before and not (tmp_path / "run.h5").exists()


def test_overwrite_replaces_all_and_only_its_own_files(tmp_path):
    assert small_run(tmp_path / "run.h5").exit_code == 0
    other = tmp_path / "other.txt"
    other.write_text("keep")
    r = small_run(tmp_path / "run.h5", "--overwrite")
    assert r.exit_code == 0, r.output
    assert other.read_text() == "keep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.txt", "run.ckpt.h5", "run.h5", "run.xdmf"]


@pytest.mark.parametrize("name", ["../x", "/tmp/x", ".hidden", "..", "a/b", ""])
def test_a_case_name_that_is_not_a_file_name_is_refused(tmp_path, name):
    r = runner.invoke(app, ["run", SMALL, "--set", f"name={json.dumps(name)}", "--steps", "1", "--quiet"])
    one_line_error(r, "name")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("case_name", ["..", ".", "../up", ".x"])
def test_a_sweep_case_cannot_leave_its_directory(tmp_path, case_name):
    (tmp_path / "case.yaml").write_text("the user's file")
    before = digest(tmp_path / "case.yaml")
    sw = tmp_path / "s.yaml"
    sw.write_text(f"base: {SMALL}\ncases:\n  - {{name: {json.dumps(case_name)}, set: {{run.steps: 2}}}}\n")
    r = runner.invoke(app, ["sweep", str(sw), "--out", str(tmp_path / "out"), "--no-analysis"])
    one_line_error(r, "cases[0].name")
    assert digest(tmp_path / "case.yaml") == before and not (tmp_path / "out").exists()


# ---- values that must not slip through -------------------------------------------------
@pytest.mark.parametrize(
    "assignment,field",
    [
        ("case.dx=.inf", "case.dx"),
        ("case.diameter=.inf", "case.diameter"),
        ("fluid.alpha=.inf", "fluid.alpha"),
        ("wall.superheat=.nan", "wall.superheat"),
        ("wall.wettability=.inf", "wall.wettability"),
        ("body.gravity=.nan", "body.gravity"),
        ("initial.rho_liquid=.nan", "initial.rho_liquid"),
        ("case.dx=true", "case.dx"),
        ("run.steps='10'", "run.steps"),
        ("name=3", "name"),
        ("numerics.cfl=-.inf", "numerics.cfl"),
        ("initial.disorder=0.3", "initial.disorder"),
        ("initial.disorder=-0.1", "initial.disorder"),
    ],
)
def test_non_finite_and_coerced_values_are_refused_by_name(assignment, field):
    r = runner.invoke(app, ["run", SMALL, "--set", assignment, "--steps", "1", "--quiet"])
    one_line_error(r, field)


def test_a_wall_below_absolute_zero_is_refused():
    r = runner.invoke(
        app, ["run", str(CONFIGS / "superheat_0.1_2d.yaml"), "--set", "wall.superheat=-0.7", "--steps", "1", "--quiet"]
    )
    one_line_error(r, "wall.superheat")


@pytest.mark.parametrize(
    "config,assignment,field",
    [
        ("superheat_0.1_2d.yaml", "initial.velocity=[1, 0]", "initial.velocity"),
        ("drop_2d_small.yaml", "wall.superheat=0.3", "wall.superheat"),
        ("slab_2d_small.yaml", "top.pressure=fixed", "top.pressure"),
        ("drop_2d_small.yaml", "particles.points.count=3", "particles.points"),
    ],
)
def test_a_field_the_case_kind_does_not_use_is_refused(config, assignment, field):
    r = runner.invoke(app, ["run", str(CONFIGS / config), "--set", assignment, "--steps", "1", "--quiet"])
    one_line_error(r, field)


def test_duplicate_keys_and_empty_files_are_errors(tmp_path):
    dup = tmp_path / "dup.yaml"
    dup.write_text("case:\n  dx: 0.5\n  dx: 0.25\n")
    one_line_error(runner.invoke(app, ["run", str(dup), "--steps", "1"]), "given twice")
    empty = tmp_path / "empty.yaml"
    empty.write_text("# nothing\n")
    one_line_error(runner.invoke(app, ["run", str(empty), "--steps", "1"]), "empty")
    one_line_error(runner.invoke(app, ["run", str(tmp_path), "--steps", "1"]), "is a directory")


def test_an_empty_sweep_axis_is_an_error(tmp_path):
    sw = tmp_path / "s.yaml"
    sw.write_text(f"base: {SMALL}\ngrid:\n  wall.superheat: [0.1, 0.2]\n  wall.wettability: []\n")
    one_line_error(runner.invoke(app, ["sweep", str(sw), "--out", str(tmp_path / "o")]), "grid.wall.wettability")
    sw.write_text("- a\n- b\n")
    line = one_line_error(runner.invoke(app, ["sweep", str(sw), "--out", str(tmp_path / "o")]), "mapping")
    assert "SweepSpec" not in line and "::" not in line


@pytest.mark.parametrize("T", ["nan", "inf", "-inf"])
def test_eos_refuses_a_non_finite_temperature(T):
    one_line_error(runner.invoke(app, ["eos", "--T", T, "--json"]), "--T")


def test_version():
    from coffeering import __version__

    r = runner.invoke(app, ["--version"])
    assert r.exit_code == 0 and r.output.strip() == f"coffeering {__version__}"


def test_help_reads_as_sentences():
    wide = {"COLUMNS": "200"}
    r = runner.invoke(app, ["--help"], env=wide)
    assert r.exit_code == 0
    assert "coffeering[sweep]" in runner.invoke(app, ["sweep", "--help"], env=wide).output
    for cmd in ("run", "analyze", "sweep", "validate", "eos", "schema"):
        (line,) = [ln for ln in r.output.splitlines() if ln.strip(" │").startswith(f"{cmd} ")]
        assert line.rstrip(" │").endswith("."), line


# ---- broken files ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    d = tmp_path_factory.mktemp("finished")
    r = small_run(d / "run.h5")
    assert r.exit_code == 0, r.output
    return d / "run.h5"


def copy_run(src: Path, dst: Path) -> Path:
    import shutil

    for a, b in ((src, dst), (src.with_name(src.stem + ".ckpt.h5"), dst.with_name(dst.stem + ".ckpt.h5"))):
        shutil.copyfile(a, b)
    return dst


def test_resume_with_new_limits_says_where_it_goes(tmp_path, finished):
    """The run's header names the limits the resumed run goes to, not the checkpoint's case's."""
    run = copy_run(finished, tmp_path / "r.h5")
    r = runner.invoke(app, ["run", "--resume", str(run), "--steps", "5", "--threads", "1"])
    assert r.exit_code == 0, r.output
    assert "steps = 5, t_end = None" in r.output, r.output


def test_resume_of_a_finished_run_does_nothing_and_says_so(tmp_path, finished):
    run = copy_run(finished, tmp_path / "r.h5")
    before = digest(run)
    r = runner.invoke(app, ["run", "--resume", str(run), "--quiet"])
    assert r.exit_code == 0, r.output
    assert "finished" in r.output and digest(run) == before


@pytest.mark.parametrize(
    "damage,needle",
    [
        ("checkpoint_json", "checkpoint"),
        ("checkpoint_group", "checkpoint"),
        ("empty_run", "run file"),
        ("garbage_checkpoint", "checkpoint"),
    ],
)
def test_resume_from_broken_files_names_the_file(tmp_path, finished, damage, needle):
    run = copy_run(finished, tmp_path / "r.h5")
    ck = tmp_path / "r.ckpt.h5"
    with h5py.File(run, "a") as f:  # make it resumable: not finished
        del f.attrs["summary"]
    if damage == "checkpoint_json":
        with h5py.File(ck, "a") as f:
            f.attrs["json"] = "{not json"
    elif damage == "checkpoint_group":
        with h5py.File(ck, "a") as f:
            del f["state"]
    elif damage == "empty_run":
        run.write_bytes(b"")
    elif damage == "garbage_checkpoint":
        ck.write_bytes(b"garbage" * 100)
    line = one_line_error(runner.invoke(app, ["run", "--resume", str(run), "--quiet"]), needle)
    assert "r." in line


@pytest.mark.parametrize("damage", ["no_info", "no_snapshot", "empty", "foreign"])
def test_analyze_of_broken_files_names_the_file(tmp_path, finished, damage):
    import shutil

    run = tmp_path / "r.h5"
    shutil.copyfile(finished, run)
    if damage == "no_info":
        with h5py.File(run, "a") as f:
            del f.attrs["info"]
    elif damage == "no_snapshot":
        with h5py.File(run, "a") as f:
            for k in list(f["snapshots"]):
                del f["snapshots"][k]
    elif damage == "empty":
        run.write_bytes(b"")
    elif damage == "foreign":
        run.unlink()
        with h5py.File(run, "w") as f:
            f["x"] = [1, 2, 3]
    r = runner.invoke(app, ["analyze", str(run), "--out", str(tmp_path / "a")])
    one_line_error(r, str(run))


# ---- size before allocation ------------------------------------------------------------
def test_a_case_too_large_for_memory_is_refused_at_once():
    import time

    t0 = time.perf_counter()
    r = runner.invoke(
        app, ["run", str(CONFIGS / "superheat_0.1.yaml"), "--set", "case.dx=0.01", "--steps", "1", "--quiet"]
    )
    line = one_line_error(r, "available")
    assert time.perf_counter() - t0 < 2.0 and "case.dx" in line and "particles" in line


def test_an_impossible_point_count_is_refused_at_once():
    import time

    t0 = time.perf_counter()
    r = runner.invoke(
        app,
        [
            "run",
            str(CONFIGS / "superheat_0.1_2d.yaml"),
            "--set",
            "particles.points.count=200000",
            "--steps",
            "1",
            "--quiet",
        ],
    )
    one_line_error(r, "particles.points.count")
    assert time.perf_counter() - t0 < 1.0  # refused before anything is built


@pytest.mark.parametrize(
    "config", ["drop_2d_small.yaml", "superheat_0.1_2d.yaml", "slab_2d_small.yaml", "droplet_3d.yaml", "film_2d.yaml"]
)
def test_the_size_estimate_is_the_built_case_s_to_a_few_percent(config):
    """The estimate from the geometry against the particles the builder makes (the droplet's is an
    upper bound: its cap's whole ball), and the State's bytes per particle against its arrays."""
    import numpy as np

    from coffeering.cases.base import build_case
    from coffeering.cases.size import STATE_BYTES, estimate
    from coffeering.config import load_case

    path = CONFIGS / config
    if not path.exists():
        pytest.skip(f"no {config}")
    case = load_case(path)
    est = estimate(case)
    built = build_case(case)
    n = built.state.n
    assert 0.9 * n <= est["particles"] <= 1.6 * n, (est, n)
    st = built.state
    per = sum(v.nbytes for v in vars(st).values() if isinstance(v, np.ndarray)) / st.capacity
    assert abs(per - STATE_BYTES) <= 0.1 * STATE_BYTES


def test_the_report_gives_each_metric_its_own_verdict():
    from coffeering.validation import row_verdict

    assert row_verdict({"value": 0.3, "reference": 0.5, "tolerance": "< 0.5"}) == "pass"
    assert row_verdict({"value": 0.6, "reference": 0.5, "tolerance": "< 0.5"}) == "FAIL"
    assert row_verdict({"value": 0.3, "reference": 0.0, "tolerance": "<= 0.25"}) == "FAIL"
    assert row_verdict({"value": 1.04, "reference": 1.0, "tolerance": "5 %"}) == "pass"
    assert row_verdict({"value": 1.06, "reference": 1.0, "tolerance": "within 5 %"}) == "FAIL"
    assert row_verdict({"value": 3.0, "reference": 2.0, "tolerance": "hotter faster"}) == "-"
    assert row_verdict({"value": 3.0, "reference": 2.0, "tolerance": "reported"}) == "-"
    assert row_verdict({"value": 3.0, "reference": 2.0, "tolerance": "< 0.5", "passed": True}) == "pass"
    assert row_verdict({"value": float("nan"), "reference": 2.0, "tolerance": "< 0.5"}) == "FAIL"
    assert row_verdict({"value": 0.012, "reference": 0, "tolerance": "3 %"}) == "pass"  # a relative error
    assert row_verdict({"value": -0.04, "reference": 0, "tolerance": "3 %"}) == "FAIL"
    assert row_verdict({"value": 0.7, "reference": 0, "tolerance": "4"}) == "pass"
    assert row_verdict({"value": 4.5, "reference": 0, "tolerance": "4"}) == "FAIL"


def _leaf_fields(model, prefix=""):
    """Dotted paths of every leaf field of the case schema (through sections and unions of them)."""
    import typing

    from pydantic import BaseModel

    def models_of(ann):
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            return [ann]
        return [m for a in typing.get_args(ann) for m in models_of(a)]

    out = []
    for name, f in model.model_fields.items():
        subs = models_of(f.annotation)
        if subs and not any(a in (float, int, str, bool) for a in typing.get_args(f.annotation)):
            for m in subs:
                out += _leaf_fields(m, f"{prefix}{name}.")
        else:
            out.append(f"{prefix}{name}")
    return sorted(set(out))


HOSTILE = [".nan", ".inf", "-.inf", "1e300", "-1e300", "1e-300", "0", "-1", "true", "'x'", "[1, 2]", "{}", "null"]


@pytest.mark.parametrize("base", ["superheat_0.1_2d.yaml", "drop_2d_small.yaml"])
def test_every_field_with_every_hostile_value_validates_or_fails_in_a_line(base):
    """Each leaf field of the schema, set to each of a battery of hostile values, gives a valid
    case that passes the pre-build checks or a one-line ConfigError naming a field: never another
    exception."""
    from coffeering.cases.size import preflight
    from coffeering.config import Case, load_case
    from coffeering.errors import ConfigError

    fields = _leaf_fields(Case)
    assert len(fields) > 60
    bad = []
    for field in fields:
        for v in HOSTILE:
            try:
                preflight(load_case(CONFIGS / base, [f"{field}={v}"]))
            except ConfigError as exc:
                if "\n" in str(exc) or not str(exc).strip():
                    bad.append((field, v, str(exc)))
            except Exception as exc:  # noqa: BLE001 - the point of the test
                bad.append((field, v, f"{type(exc).__name__}: {exc}"))
    assert not bad, bad[:10]


def test_json_outputs_hold_no_nan(tmp_path, finished):
    """analysis.json of a run without deposits (its ring measures are undefined) and eos --json
    parse as strict JSON: undefined numbers are null, never NaN."""

    def strict(text):
        return json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))

    r = runner.invoke(app, ["analyze", str(finished), "--out", str(tmp_path / "a")])
    assert r.exit_code == 0, r.output
    strict((tmp_path / "a" / "analysis.json").read_text())
    strict(runner.invoke(app, ["eos", "--T", "1.2", "--json"]).output)  # supercritical: no binodal
    from coffeering.jsonio import dumps

    assert strict(dumps({"a": float("nan"), "b": [float("inf"), 1.5]})) == {"a": None, "b": [None, 1.5]}


def test_the_summary_is_not_wrapped_off_a_terminal(tmp_path):
    deep = tmp_path / ("a_rather_long_directory_name_" * 3) / "run.h5"
    r = small_run(deep)
    assert r.exit_code == 0, r.output
    (line,) = [ln for ln in r.output.splitlines() if "output ->" in ln]
    assert line.rstrip().endswith(str(deep)) and len(line) > 100
