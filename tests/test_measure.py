"""The experiments' shared measurement helpers (coords/experiments/_measure.py) and the registry-driven
scheme lists of hermite_properties and fem_vs_bem."""

from __future__ import annotations

import numpy as np
import pytest

import coords
from coords import shapes
from coords.compare import metrics
from coords.experiments import _measure, fem_vs_bem, hermite_properties
from coords.experiments._common import FORMULATIONS


def test_fitted_rate_recovers_a_power_law_and_needs_two_positive_values():
    h = np.array([0.4, 0.2, 0.1, 0.05])
    # least-squares slope of exact powers: rounding (measured 0); default rel 1e-6
    assert _measure.fitted_rate(h, 3.0 * h**1.5) == pytest.approx(1.5)
    assert _measure.fitted_rate(h, [0.0, 0.0, 0.0, 1e-3]) is None


def test_measurement_sample_is_inside_and_apart_from_the_plotting_mesh():
    from coords.compare.plotting import render_mesh

    cage = coords.Cage(shapes.l_shape())
    a, b = _measure.measurement_sample(cage, 20), _measure.measurement_sample(cage, 20)
    np.testing.assert_array_equal(a.points, b.points)
    inner = a.inner
    assert np.all(cage.contains(inner, boundary=False))
    # margin comparison up to rounding of the step
    assert cage.boundary_distance(inner).min() >= _measure.MARGIN_STEPS * a.step * (1 - 1e-9)
    # no interior sample is a vertex of the plotting mesh of the same resolution
    tri = render_mesh(cage, 20)
    plot = np.column_stack([tri.x, tri.y])
    assert np.linalg.norm(inner[:, None] - plot[None], axis=2).min() > 0.1 * a.step
    # every triangle lies inside the cage and is counter-clockwise in the source
    assert metrics.self_overlap(a.points, a.triangles) == 0.0
    assert np.all(cage.contains(a.points[a.triangles].mean(axis=1), boundary=False))


def test_measurement_sample_counts_on_the_unit_square():
    # 20 cells per side, centres (i + 1/2) / 20; one step (0.05) inside keeps i = 1..18: 18²;
    # boundary: 20 samples per edge (vertices included once)
    sample = _measure.measurement_sample(coords.Cage(shapes.square()), 20)
    assert sample.describe()["interior"] == 18**2
    assert sample.describe()["boundary"] == 4 * 20


def test_edge_shear_of_identity_and_of_an_affine_shear():
    # the identity keeps every normal; an affine shear A = [[1, k], [0, 1]] of the unit square,
    # reproduced by harmonic coordinates (linear precision), turns J n = A n away from the
    # target normal by atan(k) on every edge (by hand, edge by edge); the identity on the
    # non-convex L too (f = Σ α v + β n reproduces it: linear precision, Eq. 4)
    l_shape = coords.Cage(shapes.l_shape())
    biharmonic = coords.make("biharmonic_bem", l_shape)
    # linear precision keeps every normal: rounding, 140x the measured 7.0e-12 degrees
    assert _measure.edge_shear(biharmonic, l_shape.vertices, l_shape.normals).max() < 1e-9
    cage = coords.Cage(shapes.square())
    k = 0.4
    sheared = cage.vertices @ np.array([[1.0, k], [0.0, 1.0]]).T
    shear = _measure.edge_shear(coords.make("harmonic_bem", cage), sheared)
    # harmonic coordinates reproduce the affine shear: rounding (measured 7.8e-14 degrees)
    np.testing.assert_allclose(shear, np.degrees(np.arctan(k)), atol=0.05)


def test_variants_follow_the_formulation_option():
    keys = [key for key, _, _ in _measure.variants(coords.available())]
    for name in coords.available():
        if "formulation" in coords.scheme_class(name).options:
            assert [k for k in keys if k.partition("/")[0] == name] == [f"{name}/{f}" for f in FORMULATIONS]
        else:
            assert name in keys
    assert _measure.variant_label("biharmonic_bem/paper") == "biharmonic_bem (paper's recipe)"


def test_hermite_properties_ladders_are_chosen_by_declared_options():
    cage = coords.Cage(shapes.square())
    for name in coords.available():
        options = coords.scheme_class(name).options
        steps = hermite_properties.ladder(cage, name, None, quick=False)
        if "max_triangle_area" in options and name not in hermite_properties.DEFAULTS_ONLY:
            assert all(s["grading"] == 0.0 and "max_triangle_area" in s for s in steps)
            assert len(steps) == hermite_properties.LADDER_LEVELS.get(name, 4)
        elif "quadrature_order" in options:
            assert [s["quadrature_order"] for s in steps] == list(hermite_properties.QUADRATURE_ORDERS)
        elif "formulation" not in options:
            assert steps == [{}]


def test_fem_vs_bem_checks_its_pairs_against_the_registry(monkeypatch):
    assert fem_vs_bem.methods("biharmonic") == (*[f"biharmonic_bem/{f}" for f in FORMULATIONS],
                                                "biharmonic_fem")
    monkeypatch.setitem(fem_vs_bem.PAIRS, "harmonic", ("no_such_scheme", "harmonic_fem"))
    with pytest.raises(ValueError, match="fem_vs_bem needs the schemes no_such_scheme"):
        fem_vs_bem.methods("harmonic")
    monkeypatch.setitem(fem_vs_bem.PAIRS, "harmonic", ("biharmonic_bem", "harmonic_fem"))
    with pytest.raises(ValueError, match=r"scheme 'biharmonic_bem' does not fit the harmonic problem \(hermite=True\)"):
        fem_vs_bem.methods("harmonic")
    monkeypatch.setitem(fem_vs_bem.PAIRS, "biharmonic", ("green", "biharmonic_fem"))
    with pytest.raises(ValueError, match="scheme 'green' has no formulation option"):
        fem_vs_bem.methods("biharmonic")


@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_public_laplacian_operator_gives_the_ahap_boundary_energy(formulation):
    # square_to_diamond's energy sweep reads the operator through the scheme; at the optimum s
    # of ahap_derivatives it must give the energy that function reports
    from coords.deform import ahap_derivatives

    cage = coords.Cage(shapes.l_shape())
    scheme = coords.make("biharmonic_bem", cage, formulation=formulation)
    # a target that is not affine, so that the energy is not ~0 and the relative check bites
    target = cage.vertices * [1.3, 0.8] + 0.1 * cage.vertices[:, ::-1] ** 2
    d, _, energy = ahap_derivatives(scheme, target)
    LB, LC = scheme.laplacian_operator()
    assert LB.shape == LC.shape and LB.shape[1] == cage.m
    lap = LB @ target + LC @ d
    assert energy > 1e-3
    # the energy is this sum of squares by definition: rounding only
    assert float((lap**2).sum()) == pytest.approx(energy, rel=1e-10, abs=0)
    with pytest.raises(ValueError, match="the Laplacian operator exists only for the biharmonic system"):
        coords.make("harmonic_bem", cage, formulation=formulation).laplacian_operator()
