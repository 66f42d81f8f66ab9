"""The film_on_wall case: a flat film covering the heated wall under an open top."""

import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from coffeering.cli import app
from coffeering.config import load_case

runner = CliRunner()
CONFIGS = Path(__file__).resolve().parents[1] / "configs"
FILM = CONFIGS / "film_2d.yaml"


def test_the_film_is_its_lattice_rows_on_the_wall_and_the_vapour_stays_clear_of_it():
    from coffeering.cases.base import build_case

    case = load_case(FILM, ["case.thickness=2.9"])  # snapped to the lattice: 12 rows of 0.25
    b = build_case(case)
    st, info = b.state, b.info
    dx = case.case.dx
    n_l = info["n_liquid"]
    y = st.pos[1, : st.n]
    assert math.isclose(info["film_thickness"], 12 * dx)
    assert n_l == round(case.case.width / dx) * 12
    assert np.allclose(np.unique(np.round(y[:n_l] / dx - 0.5, 9)), np.arange(12))  # rows at dx/2, 3dx/2, ...
    s_v = info["vapour_spacing"]
    assert y[n_l : st.n].min() >= info["film_thickness"] + 0.5 * s_v - 1e-12
    assert math.isclose(info["film_volume"], case.case.width * 12 * dx)
    # the wall and the open top are the droplet_on_wall's
    assert b.domain.wall and b.domain.top and info["top"] == pytest.approx(case.case.height)


@pytest.mark.parametrize(
    "setting,needle",
    [
        ("case.thickness=12", "thickness (12) must be below half the height"),
        ("case.width=0", "case.width"),
        ("case.height=-1", "case.height"),
        ("wall.contact_line.model=hysteresis", "contact_line"),
        ("particles.points.count=10", "particles.points"),
    ],
)
def test_bad_film_values_are_refused_in_one_line(setting, needle, tmp_path):
    r = runner.invoke(app, ["run", str(FILM), "--set", setting, "--out", str(tmp_path / "r.h5")])
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    lines = [ln for ln in r.output.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0], r.output
    assert not (tmp_path / "r.h5").exists()


def test_a_film_run_records_its_liquid_and_no_contact_line(tmp_path):
    import h5py

    out = tmp_path / "film.h5"
    # the fixed range: the film's records, not the range, are tested here (tests/helpers.py, FIXED_RANGE)
    # and the width the fixed range's vapour needs (the config's is the default range's)
    fixed = ["--set", "numerics.long_range.mode=fixed", "--set", "case.width=24"]
    args = [*fixed, "--steps", "20", "--out", str(out), "--quiet", "--threads", "1"]
    r = runner.invoke(app, ["run", str(FILM), *args])
    assert r.exit_code == 0, r.output
    with h5py.File(out, "r") as f:
        d = f["droplet"]
        assert np.all(np.isfinite(d["volume"][()])) and d["volume"][0] > 0
        for k in ("contact_radius", "contact_angle", "cap_angle"):
            assert np.all(np.isnan(d[k][()])), k  # a film has no contact line
        assert f["totals"]["wall_heat"][-1] > 0
    # analyze frames a film by its box, not by a drop it does not have
    r = runner.invoke(app, ["analyze", str(out), "--out", str(tmp_path / "an")])
    assert r.exit_code == 0, r.output
    assert list((tmp_path / "an").glob("film_2d_morphology_t*.png"))
