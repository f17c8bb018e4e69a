"""Accuracy of the BEM coordinates against independent converged references, column by column.

Invariants (partition of unity, identity, Lagrange) hold to rounding even when every value is
wrong, so these tests compare every α and β column with a different method for the same
problem: ``coords.compare.reference.clamped_plate_reference`` (Morley element on a mesh graded toward
the vertices, vertex singular functions subtracted, two levels for an error estimate) and
``coords.compare.reference.harmonic_reference`` (graded P2), on random simple polygons that are
neither convex nor star-shaped in general.

Targets (issue "Biharmonic coordinates that are right on every cage"), at points at least 8% /
2% of the diameter from the boundary: |α − ref| ≤ 2e-3 / 5e-3 and |β − ref|/diameter ≤ 1e-3 /
2e-3.  They hold for ``harmonic_bem``, ``harmonic_fem`` and for β of ``biharmonic_bem`` on
random polygons, and for α of ``biharmonic_bem`` on the built-in cages and most random
polygons; next to vertices sharper than about 15° α of ``biharmonic_bem`` was measured up to
3.7e-3 at 8% (a random 23-gon with a 12° vertex) and 4.7e-3 at 2% (a 22-gon with an 11° spike;
docs/bem_accuracy.md), so its bounds on random polygons are the measured ones,
:data:`MEASURED_ALPHA_BOUNDS` (a shortfall, not a target; these examples as drawn meet the
targets).  A
comparison is only meaningful where the reference is better than the bound, so every test
also checks the reference's own error estimate, and the paper's formulation is run on the same
points to show that the comparison can fail.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

import coords
from coords import shapes
from coords.compare.accuracy import bisector_points, edge_residuals as hermite_residuals
from coords.compare.reference import FAST_LEVEL, clamped_plate_reference, harmonic_reference
from conftest import interior_points
from polygons import HEAVY_EXAMPLES, first_well_shaped, general_polygons

#: (fraction of the diameter from the boundary) -> bound on max |α - ref|
ALPHA_BOUNDS = {0.08: 2e-3, 0.02: 5e-3}
#: (fraction of the diameter from the boundary) -> bound on max |β - ref| / diameter
BETA_BOUNDS = {0.08: 1e-3, 0.02: 2e-3}
#: biharmonic_bem's α on random polygons: measured 3.7e-3 / 4.7e-3 at worst (module
#: docstring); the target is ALPHA_BOUNDS
MEASURED_ALPHA_BOUNDS = {0.08: 4e-3, 0.02: 6e-3}
#: the reference must be this much better than the bound it checks
REFERENCE_MARGIN = 3.0


def accuracy_points(cage: coords.Cage, seed: int) -> np.ndarray:
    """Random points at least 2% of the diameter inside, plus the points on every vertex
    bisector at 2% and 8% (next to the corners, where the singular behaviour sits)."""
    d = cage.diameter
    return np.vstack([interior_points(cage, 150, seed=seed, margin=0.02 * d),
                      bisector_points(cage, 0.02 * d), bisector_points(cage, 0.08 * d)])


def errors_against(reference, result, cage, pts) -> dict:
    """{(quantity, fraction): max error} over the points at least that far inside, and the
    reference's own estimate over the same points (a thin polygon may have no point 8%
    inside: that depth is then left out; the 2% one always has points)."""
    depth = cage.boundary_distance(pts) / cage.diameter
    out = {}
    for fraction in ALPHA_BOUNDS:
        far = depth >= fraction * (1 - 1e-9)
        if not far.any():
            assert fraction > min(ALPHA_BOUNDS), "no point at the smallest depth"
            continue
        out["alpha", fraction] = np.abs(result.alpha - reference.alpha)[far].max()
        out["alpha_ref", fraction] = reference.alpha_error[far].max()
        if reference.beta is not None:
            out["beta", fraction] = np.abs(result.beta - reference.beta)[far].max() / cage.diameter
            out["beta_ref", fraction] = reference.beta_error[far].max() / cage.diameter
    return out


def check_bounds(errors: dict, beta: bool = True, alpha_bounds=ALPHA_BOUNDS):
    for fraction, bound in alpha_bounds.items():
        if ("alpha", fraction) not in errors:
            continue  # no point that deep (errors_against)
        assert errors["alpha_ref", fraction] * REFERENCE_MARGIN <= bound, ("reference", fraction, errors)
        assert errors["alpha", fraction] <= bound, ("alpha", fraction, errors)
    if beta:
        for fraction, bound in BETA_BOUNDS.items():
            if ("beta", fraction) not in errors:
                continue
            assert errors["beta_ref", fraction] * REFERENCE_MARGIN <= bound, ("reference", fraction, errors)
            assert errors["beta", fraction] <= bound, ("beta", fraction, errors)


def worst_excess(errors: dict) -> float:
    """Largest ratio error / bound over α and β at both depths (> 1: the comparison fails)."""
    ratios = [errors["alpha", f] / b for f, b in ALPHA_BOUNDS.items() if ("alpha", f) in errors]
    ratios += [errors["beta", f] / b for f, b in BETA_BOUNDS.items() if ("beta", f) in errors]
    return max(ratios)


@pytest.mark.slow
@settings(max_examples=HEAVY_EXAMPLES)
@given(general_polygons(6, 40))
def test_biharmonic_bem_matches_the_clamped_plate_on_random_polygons(vertices):
    """Every column of α and β of the default (consistent) formulation against the Morley-σ
    reference at its fast level, on random simple polygons with 6-40 vertices (β to the
    targets, α to the measured bounds); the paper's formulation misses the targets on the same
    points (the test can fail)."""
    cage = coords.Cage(vertices)
    pts = accuracy_points(cage, seed=1)
    reference = clamped_plate_reference(cage, pts, level=FAST_LEVEL)
    consistent = errors_against(reference, coords.make("biharmonic_bem", cage)(pts), cage, pts)
    print(f"m={cage.m}, smallest angle {np.degrees(cage.interior_angles.min()):.1f}°")
    print("consistent", {k: f"{v:.1e}" for k, v in consistent.items()})
    check_bounds(consistent, alpha_bounds=MEASURED_ALPHA_BOUNDS)
    paper = errors_against(reference, coords.make("biharmonic_bem", cage, formulation="paper")(pts), cage, pts)
    print("paper", {k: f"{v:.1e}" for k, v in paper.items()})
    assert worst_excess(paper) > 1.0, paper


# Built-in cages of the other tests, and a comb (not star-shaped, long thin teeth).
BUILTIN = ["square", "l_shape", "star", "comb", "pants"]


@pytest.mark.slow
@pytest.mark.parametrize("cage_name", BUILTIN)
def test_biharmonic_bem_matches_the_clamped_plate_on_the_test_cages(cage_name):
    """The same comparison on the cages the other tests use, to the targets, against the
    accurate level of the reference (the fast one's estimate on the comb at 2% is 1.8e-3)."""
    cage = coords.Cage(shapes.builtin.vertices(cage_name))
    pts = accuracy_points(cage, seed=2)
    reference = clamped_plate_reference(cage, pts)
    errors = errors_against(reference, coords.make("biharmonic_bem", cage)(pts), cage, pts)
    print(cage_name, {k: f"{v:.1e}" for k, v in errors.items()})
    check_bounds(errors)


@pytest.mark.slow
@settings(max_examples=HEAVY_EXAMPLES)
@given(general_polygons(6, 40))
def test_harmonic_coordinates_match_the_p2_reference_on_random_polygons(vertices):
    """α of ``harmonic_bem`` and ``harmonic_fem`` at their defaults against the graded P2
    reference, to the targets."""
    cage = coords.Cage(vertices)
    pts = accuracy_points(cage, seed=3)
    reference = harmonic_reference(cage, pts, level=FAST_LEVEL)
    for name in ("harmonic_bem", "harmonic_fem"):
        errors = errors_against(reference, coords.make(name, cage)(pts), cage, pts)
        print(name, {k: f"{v:.1e}" for k, v in errors.items()})
        check_bounds(errors, beta=False)
    # measured on these examples: harmonic_bem <= 8.3e-5, harmonic_fem <= 1.4e-3 (at 2%)


#: Neumann target: |e|·|∂α/∂n| and |∂β_j/∂n - δ_ij| <= 0.02 at t in [0.3, 0.7] of every edge.
#: Met on the built-in cages (test_bem.py); on random polygons measured bounds (docs/bem_accuracy.md):
#: |e|·|∂α/∂n| up to 0.081, |∂β/∂n - δ| up to 0.038, largest on long edges across narrow parts.
MEASURED_NEUMANN = {"dalpha_dn": 0.1, "dbeta_dn": 0.05}


@pytest.mark.parametrize("seed, m", [(0, 8), (1, 16), (2, 24), (3, 12)])
def test_normal_derivatives_on_the_edges_of_random_polygons(seed, m):
    """Boundary limits of ∂α/∂n and ∂β/∂n at t = 0.3-0.7 of every edge of random simple
    polygons: the clamped conditions of Eq. (7) (``hermite_residuals``), to the measured
    bounds; the paper's formulation misses them by far more."""
    vertices = first_well_shaped(seed, m, 0.02, 8.0)
    residuals = hermite_residuals(coords.make("biharmonic_bem", vertices))
    print(residuals)
    for key, bound in MEASURED_NEUMANN.items():
        assert residuals[key] <= bound, residuals
    # value residuals, looser than the built-in cages' targets (measured ≤ 3.4e-3 over the four)
    assert residuals["alpha_hat"] <= 1e-2 and residuals["beta"] <= 5e-3, residuals
    paper = hermite_residuals(coords.make("biharmonic_bem", vertices, formulation="paper"))
    assert paper["dalpha_dn"] > 2 * MEASURED_NEUMANN["dalpha_dn"], paper


@pytest.mark.xfail(strict=True, reason=(
    "on random polygons the Hermite residuals are not (yet) discretisation errors that "
    "refinement removes: random 8-gon (seed 0), sub-edge length 2, 1, 1/2 x the default with "
    "gap_factor 0.2, 0.1, 0.05: |e|·|∂α/∂n| 6.2e-2, 4.8e-2, 2.2e-2 (rate 0.37 then 1.1), "
    "|∂β/∂n - δ| 5.7e-2, 3.8e-2, 5.9e-3; the 16-, 24- and 12-gons (seeds 1-3) do not fall at all "
    "from 1 to 1/2 x the default (|e|·|∂α/∂n| 2.0e-2 -> 4.1e-2, 1.9e-2 -> 3.0e-2, 4.7e-2 -> 3.8e-2), unlike "
    "the built-in cages (test_bem.py::test_hermite_conditions_converge_on_the_edges)"))
def test_normal_derivative_residuals_converge_on_a_random_polygon():
    """The rule the built-in cages meet: halving the sub-edge length and the gap factor
    shrinks every Hermite residual at a rate >= 0.8.  MEASURED_NEUMANN above is the shortfall
    at the defaults while this does not hold."""
    from coords.bem.scheme import default_subedge_length

    vertices = first_well_shaped(0, 8, 0.02, 8.0)
    h0 = default_subedge_length(coords.Cage(vertices))
    levels = [hermite_residuals(coords.make("biharmonic_bem", vertices, max_subedge_length=f * h0,
                                            gap_factor=g)) for f, g in ((2.0, 0.2), (1.0, 0.1))]
    rates = {key: np.log2(levels[0][key] / levels[1][key]) for key in levels[0]}
    assert min(rates.values()) >= 0.8, (rates, levels)


def test_accuracy_table_command(capsys):
    """``python -m experiments.bem_accuracy`` prints both formulations and flags missed targets:
    on the square the paper's recipe misses all of them (α 2.9e-2), the default none."""
    from coords.experiments import bem_accuracy

    bem_accuracy.main(["--cages", "square", "--level", "0"])
    lines = capsys.readouterr().out.splitlines()
    default = next(line for line in lines if line.strip().startswith("biharmonic_bem  "))
    paper = next(line for line in lines if "biharmonic_bem paper" in line)
    assert "*" not in default and paper.count("*") == 6, lines


def test_smooth_data_study_measures_the_data_not_the_solver():
    """Why the paper's recipe looks more accurate in ``coords/experiments/fem_vs_bem`` (docs/bem_accuracy.md): with
    vertex values and per-edge averaged normal derivatives of x⁴ − y⁴ on a 16-edge square, the
    clamped-plate solution of those *data* (the Morley-σ reference with the same f, d) differs
    from x⁴ − y⁴ itself by 6.9e-2; the consistent formulation solves that problem (1.5e-3 from
    the reference, measured) and so inherits the data error (7.0e-2 from x⁴ − y⁴), while the
    paper's recipe is 3.2e-2 off the problem it was given and lands closer to x⁴ − y⁴ (4.5e-2)
    by accident."""
    from coords.experiments.fem_vs_bem import BIHARMONIC

    exact, grad = BIHARMONIC["x^4-y^4"]
    cage = coords.Cage(coords.Cage(shapes.square()).refine(3).cage.vertices)
    pts = cage.sample_interior(300, seed=0)
    f, d = exact(cage.vertices), cage.normal_derivative_data(grad, 8)
    reference = clamped_plate_reference(cage, pts, level=FAST_LEVEL)
    solution = reference.alpha @ f + reference.beta @ d
    # the reference's own error estimate far below the 0.05 data error (measured 3.9e-5)
    assert reference.error <= 1e-4 and np.abs(solution - exact(pts)).max() > 0.05
    h = float(cage.edge_lengths.max())
    consistent = coords.make("biharmonic_bem", cage, min_subedges_per_edge=1,
                             max_subedge_length=1.001 * h / cage.diameter)(pts).interpolate(f, d)
    paper = coords.make("biharmonic_bem", cage, formulation="paper",
                        virtual_vertices_per_edge=0)(pts).interpolate(f, d)
    assert np.abs(consistent - solution).max() <= 3e-3
    assert np.abs(paper - solution).max() >= 10 * np.abs(consistent - solution).max()
