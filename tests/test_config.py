"""Case files: validation, overrides, and one-line errors that name the file and the field."""

import pytest

from coffeering.config import Case, load_case, schema
from coffeering.errors import ConfigError


def write(tmp_path, text, name="case.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_defaults_are_the_study():
    c = Case()
    assert c.fluid.alpha == 74379.1386 and c.fluid.eta_liquid == 101
    assert c.initial.temperature == 0.6 and c.numerics.smoothing_factor == 1.8
    assert c.cv() == pytest.approx(c.fluid.kbar)  # d/2 kbar in 2D
    assert Case(dim=3).cv() == pytest.approx(1.5 * c.fluid.kbar)


def test_every_field_has_a_description_and_unit():
    s = schema()

    def walk(node, path):
        for name, prop in node.get("properties", {}).items():
            if "$ref" in prop or "allOf" in prop or "oneOf" in prop:  # a section, not a value
                continue
            if name == "kind":
                continue
            assert "description" in prop, f"{path}.{name} lacks a description"
            assert "unit" in prop, f"{path}.{name} lacks a unit"

    walk(s, "case")
    for name, d in s.get("$defs", {}).items():
        walk(d, name)


@pytest.mark.parametrize(
    "text,field",
    [
        ("dim: 2\nbogus: 1\n", "bogus: unknown key"),
        ("case:\n  kind: drop\n  dx: -0.1\n", "case.dx"),
        ("dim: two\n", "dim"),
        ("case:\n  kind: drop\n  diameter: big\n", "case.diameter"),
        ("case:\n  dx: -0.1\n", "case.dx"),
        ("initial:\n  rho_liquid: 1.8\n", "close-packing"),
        ("fluid:\n  eta_liquid: 0\n", "fluid.eta_liquid"),
        ("fluid:\n  transport_rho_liquid: 0.5\n  transport_rho_vapour: 0.6\n", "transport_rho_vapour"),
        ("initial:\n  temperature: 1.3\n", "critical temperature"),
        ("fluid:\n  alpha: [1, 2]\n", "fluid.alpha"),
        ("case:\n  kind: teapot\n", "case"),
        ("numerics:\n  long_range:\n    mode: sideways\n", "numerics.long_range.mode"),
        ("numerics:\n  long_range:\n    mode: variational\n    factor: 0.8\n", "factor >= 1"),
        ("fluid:\n  korteweg: 0.5\nnumerics:\n  long_range:\n    mode: variational\n", "fluid.korteweg = 0"),
    ],
)
def test_bad_fields_are_named(tmp_path, text, field):
    p = write(tmp_path, text)
    with pytest.raises(ConfigError) as e:
        load_case(p)
    msg = str(e.value)
    assert str(p) in msg and field in msg
    assert "\n" not in msg


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_case(tmp_path / "nope.yaml")
    p = write(tmp_path, "dim: [2\ncase: {\n")
    with pytest.raises(ConfigError, match=r"malformed YAML \(line"):
        load_case(p)
    p = write(tmp_path, "- 1\n- 2\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_case(p)


def test_overrides(tmp_path):
    p = write(tmp_path, "case:\n  kind: drop\n  dx: 0.5\n")
    c = load_case(p, ["case.dx=0.25", "numerics.cfl=0.2", "initial.vapour_density={ratio: 0.008}"])
    assert c.case.dx == 0.25 and c.numerics.cfl == 0.2 and c.initial.vapour_density.ratio == 0.008
    with pytest.raises(ConfigError, match="no field 'numerics.cflx'"):
        load_case(p, ["numerics.cflx=0.2"])
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        load_case(p, ["numerics.cfl"])
    with pytest.raises(ConfigError, match="numerics.cfl"):
        load_case(p, ["numerics.cfl=-1"])


def test_slab_box_must_match_dimension():
    with pytest.raises(Exception, match="lengths for dim"):
        Case.model_validate({"dim": 3, "case": {"kind": "slab", "box": [10, 20]}})


def test_disorder_moves_each_liquid_particle_within_its_bound_and_repeats_by_seed():
    import numpy as np

    from coffeering.cases import build_case

    base = {"dim": 2, "case": {"kind": "slab", "dx": 0.5, "box": [12.0, 30.0], "thickness": 6.0}}

    def built(**initial):
        b = build_case(Case.model_validate({**base, "initial": initial}))
        return b.state.pos[:2, : b.info["n_liquid"]].copy(), b.state.pos[:2, b.info["n_liquid"] :].copy(), b

    lat, vap, b = built()
    d = 0.2
    dis, vap_d, _ = built(disorder=d)
    L = np.asarray(b.info["box"], float)[:, None]
    step = dis - lat
    step -= L * np.round(step / L)  # a particle wrapped through the periodic boundary
    assert np.all(np.abs(step) <= d * 0.5 + 1e-12)  # +-disorder dx on every axis
    assert np.all((dis >= 0.0) & (dis < L))
    # a uniform offset in +-a has standard deviation a / sqrt(3); 2 x 300 draws: within 10 %
    assert np.std(step) == pytest.approx(d * 0.5 / np.sqrt(3.0), rel=0.1)
    assert np.array_equal(vap_d, vap)  # the vapour stays on its lattice
    assert np.array_equal(built(disorder=d)[0], dis)
    assert not np.array_equal(built(disorder=d, disorder_seed=1)[0], dis)
