"""`coffeering validate NAME --quick` for every registered case (CI-sized runs), one test per
case: each case writes its JSON, figure and report row with its verdict; the cases that pass on
this code do (conservation to its formula-free limits: momentum 1e-10, energy 0.5 %, mass exact;
the default range's T = 0.8 film at the binodal by its vapour's mass), and the exit code says
whether all that ran passed.  `--all` itself, and the report's assembly, are tested on two
stand-in cases (the physics is tested here, case by case)."""

import json

import pytest
from typer.testing import CliRunner

from coffeering.cli import app
from coffeering.config import Case
from coffeering.validation import REGISTRY

runner = CliRunner()

#: the cases run together because they read the same runs (wall.pinned_run, fluid.free_drop_run)
GROUPS = [("pinned_evaporation", "evaporation_flux", "deposition_pattern"), ("conservation", "drop_stability")]
#: the cases that pass on this code, quick
MUST_PASS = {"coexistence", "conservation", "drop_stability", "contact_angle", "droplet_flow", "brownian"}


def _batches() -> list[tuple[str, ...]]:
    grouped = {n for g in GROUPS for n in g}
    return list(GROUPS) + [(n,) for n in REGISTRY if n not in grouped]


def _check(name: str, data: dict) -> None:
    if name == "conservation":
        cons = data["metrics"]
        assert cons["steps"] >= 2000
        assert cons["momentum_change_relative"] < 1e-10
        assert cons["energy_drift_relative_max"] < 5e-3
        assert cons["mass_change"] == 0.0
    elif name == "deposition_pattern":
        # every particle in one state in both runs (the ring criterion itself fails at CI size:
        # docs/validation.md)
        for run in data["metrics"]["runs"].values():
            assert run["one_state"]
    elif name == "contact_angle":
        # w = 1 is a symmetry plane (90 degrees); above 1 the drop spreads, below it beads up
        angles = dict(zip(data["metrics"]["factors"], data["metrics"]["angles"], strict=True))
        assert angles[0.75] > 100.0 and angles[1.5] < 80.0 and abs(angles[1.0] - 90.0) < 5.0
    elif name == "coexistence":
        # the quick film (T = 0.8, the default range) exchanged mass with its vapour, so what it
        # reads is the coexistence its range gives, not the density the vapour started at
        # (docs/validation.md, "What the coexistence films measure"); judged by the vapour's mass
        (film,) = data["points"]
        assert film["T"] == 0.8 and film["dim"] == 2 and film["steps"] == 2000
        assert film["mode"] == Case().numerics.long_range.mode
        assert abs(film["liquid_mass_change"]) > 0.01
        assert data["metrics"]["max_abs_err_v"] == abs(film["err_v_mass"])
    elif name == "latent_heat":
        # the film evaporated over its window with the wall covered, and the books closed (the
        # ratio itself is the fluid's: 0.84 quick, docs/validation.md)
        w = data["metrics"]["window"]
        assert w["mass_evaporated"] > 0 and w["wall_layer_liquid_fraction"] == 1.0
        assert 0.5 < w["ratio"] < 1.5
        assert abs(data["metrics"]["energy_closure_relative_to_wall_heat"]) < 0.01
    if name in MUST_PASS:
        assert data["passed"], name


@pytest.mark.parametrize("batch", _batches(), ids=lambda b: "+".join(b))
def test_quick_validation(tmp_path, batch):
    r = runner.invoke(app, ["validate", *batch, "--quick", "--out", str(tmp_path)])
    report = (tmp_path / "report.md").read_text()
    assert "validation report (quick)" in report
    results = {}
    for name in batch:
        data = json.loads((tmp_path / f"{name}.json").read_text())
        results[name] = data
        assert set(data) >= {"name", "passed", "metrics", "reference", "tolerance", "wall_seconds"}
        assert data["name"] == name and data["quick"] is True
        assert (tmp_path / data["figure"]).stat().st_size > 1000, name
        assert f"| {name} ({'pass' if data['passed'] else '**FAIL**'}) |" in report
        assert f"## {name}: {'pass' if data['passed'] else 'FAIL'}" in report
        _check(name, data)
    assert r.exit_code == (0 if all(d["passed"] for d in results.values()) else 1), r.output


def _stand_in(passed: bool):
    def case(quick: bool, out):
        """A stand-in case: one metric against its reference."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots()
        ax.plot([0, 1], [0, 1 if passed else 2])
        fig.savefig(out / f"{'good' if passed else 'bad'}.png")
        plt.close(fig)
        return {
            "passed": passed,
            "metrics": {"x": 1.0 if passed else 2.0},
            "reference": "x = 1",
            "tolerance": "1 %",
            "figure": f"{'good' if passed else 'bad'}.png",
            "table": {"x": {"value": 1.0 if passed else 2.0, "reference": 1.0, "tolerance": "1 %"}},
        }

    return case


@pytest.mark.parametrize("cases,code", [({"good": True}, 0), ({"good": True, "bad": False}, 1)])
def test_validate_all_runs_every_case_and_writes_the_report(tmp_path, monkeypatch, cases, code):
    """`--all` runs every registered case in order, writes report.md with a row per case (its
    verdict beside its name, each metric's own verdict), its run time, machine and version, and
    exits 1 when any case fails."""
    from coffeering import __version__

    monkeypatch.setattr("coffeering.validation.REGISTRY", {n: _stand_in(p) for n, p in cases.items()})
    r = runner.invoke(app, ["validate", "--all", "--quick", "--out", str(tmp_path)])
    assert r.exit_code == code, r.output
    report = (tmp_path / "report.md").read_text()
    for name, passed in cases.items():
        data = json.loads((tmp_path / f"{name}.json").read_text())
        assert data["passed"] is passed and data["wall_seconds"] >= 0.0
        assert (
            f"| {name} ({'pass' if passed else '**FAIL**'}) | x | {1 if passed else 2} | 1 | 1 % | "
            f"{'pass' if passed else '**FAIL**'} |" in report
        )
        assert f"## {name}: {'pass' if passed else 'FAIL'}" in report and f"![{name}]" in report
        assert "A stand-in case" in report
    assert f"**{sum(cases.values())} of {len(cases)} cases pass**" in report
    assert f"coffeering {__version__}" in report and "cores" in report


def test_the_heat_balance_of_a_film_that_loses_bulk_liquid_is_its_latent_heat():
    """heat_balance on two made-up records: liquid particles at the bulk liquid's specific energy
    u_l(T), of which k become vapour, and a wall heat of k m L(T): the liquid's own change is then
    only the mass it lost, and Q_net = m_e L to round-off."""
    import numpy as np

    from coffeering.validation.evaporation import film_case, heat_balance

    fluid = film_case(True).vdw()
    T, n, k, m = 0.78, 40, 7, 0.3
    b = fluid.binodal(T)
    u_l = fluid.internal_energy(b.rho_l, T)
    mid = 0.5 * (b.rho_l + b.rho_v)
    one = {
        "t": 0.0,
        "pid": np.arange(n),
        "rho": np.full(n, b.rho_l),
        "m": np.full(n, m),
        "T": np.full(n, T),
        "kind": np.zeros(n, np.int8),
        "y": np.linspace(0.1, 3.0, n),
        "e": np.full(n, u_l),
        "wall_heat": 10.0,
    }
    two = {key: (v.copy() if isinstance(v, np.ndarray) else v) for key, v in one.items()}
    two["t"] = 1.0
    two["rho"][-k:] = b.rho_v  # the top k are vapour now, at whatever energy
    two["e"][-k:] = 1.23e4
    two["wall_heat"] = 10.0 + k * m * b.latent_heat
    hb = heat_balance(one, two, fluid, mid, dx=0.25)
    assert hb["mass_evaporated"] == pytest.approx(k * m, rel=1e-14)
    assert hb["T_surface"] == pytest.approx(T, rel=1e-14)
    assert hb["ratio"] == pytest.approx(1.0, abs=1e-12)
    assert hb["wall_layer_liquid_fraction"] == 1.0


def test_coexistence_figure_draws_every_mode(tmp_path):
    # the full run measures every cohesive-range mode; its figure keyed markers by mode and
    # lacked the variational one, so `validate coexistence` (full) ended in a KeyError.  The modes
    # are the schema's, so a mode added later without a marker fails here too.
    from typing import get_args

    from coffeering.config import LongRange
    from coffeering.thermo import STUDY_FLUID
    from coffeering.validation.fluid import _coexistence_figure

    modes = get_args(LongRange.model_fields["mode"].annotation)
    assert "variational" in modes
    b = STUDY_FLUID.binodal(0.7)
    points = [
        {"T": 0.7, "dim": 2, "mode": m, "rho_l": b.rho_l, "rho_v_mass": b.rho_v, "vapour_start_factor": 1.0}
        for m in modes
    ]
    path = tmp_path / "coexistence.png"
    _coexistence_figure(path, points, {})
    assert path.stat().st_size > 1000


def test_each_validation_json_names_the_cohesive_range_it_ran(tmp_path, monkeypatch):
    """run_validation writes the range a case ran in: QUICK_RANGE's where the case's quick run took
    it (validation.quick_range), else the schema's default; the full run always the default."""
    from coffeering.validation import QUICK_RANGE, quick_range, run_validation

    def takes(quick, out):
        return {**_stand_in(True)(quick, out), "lr": quick_range(quick)}

    monkeypatch.setattr("coffeering.validation.REGISTRY", {"takes": takes, "plain": _stand_in(True)})
    default = Case().numerics.long_range.mode
    assert run_validation("takes", True, tmp_path)["long_range_mode"] == QUICK_RANGE["mode"]
    assert run_validation("plain", True, tmp_path)["long_range_mode"] == default
    full = run_validation("takes", False, tmp_path)
    assert full["long_range_mode"] == default and full["lr"] is None
    assert json.loads((tmp_path / "takes.json").read_text())["long_range_mode"] == default
