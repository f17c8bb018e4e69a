"""Accuracy of the BEM coordinates against independent converged references, column by column.

Invariants (partition of unity, identity, Lagrange) hold to rounding even when every value is
wrong, so these tests compare every α and β column with a different method for the same
problem, at points at least 8% / 2% of the diameter from the boundary, to the targets of the
issue "Biharmonic coordinates that are right on every cage": |α − ref| ≤ 2e-3 / 5e-3 and
|β − ref|/diameter ≤ 1e-3 / 2e-3 (:data:`ALPHA_BOUNDS`, :data:`BETA_BOUNDS`); on the boundary,
paper Eq. (7) at t = 0.3–0.7 of every edge, |e|·|∂α/∂n| and |∂β_j/∂n − δ_ij| ≤ 0.02, |α − hat|
≤ 5e-3 and |β|/|e| ≤ 2e-3 (:data:`HERMITE_TARGETS`, as in ``test_bem.py``).

The references:

* ``biharmonic_lightning`` (rational least squares, ``coords/lightning/``, docs/lightning.md) on
  six seeded random simple polygons of 5–8 vertices (:data:`LIGHTNING_POLYGONS`: reflex corners
  to 294°, two with vertices of 8.6° and 13.8°), fitted to a boundary residual of
  :data:`LIGHTNING_TOL` = 1e-7, four orders below the smallest bound; the fit raises if it
  misses it, and the residual is asserted as well.  On the three polygons without a vertex
  below 50° ``corner_modes="rich"`` agrees with these fits to 7.7e-7, 7.7e-6 and 8.5e-5 at 2%
  (docs/bem_accuracy.md): two independent methods agree far below the bounds.  Lightning takes
  minutes on random polygons of 12 or more vertices (docs/lightning.md), which is why the
  polygons are small; the same comparison runs on the square, L, star and pants.
* on the comb (a lightning fit takes minutes there), ``coords.compare.reference.clamped_plate_reference``
  at its accurate level, a third method: Morley element graded toward the vertices, singular
  functions subtracted, two levels for an error estimate;
* for the harmonic schemes on random polygons of 6-40 vertices, ``harmonic_reference`` (graded
  P2).

A comparison is only meaningful where the reference is better than the bound, so every test
also checks the reference's own error estimate (:data:`REFERENCE_MARGIN`).

Where a configuration misses a target the case is a strict ``xfail`` whose reason states the
measured shortfall (docs/bem_accuracy.md, "Against the lightning coordinates"): the default
``corner_modes="stepped"`` misses α at 8% on the pentagon with the 13.8° vertex and the Neumann
target on four of the six polygons; ``"rich"`` meets every α/β target and misses the Neumann
target on two.  The paper's formulation is run on the same points to show that the comparison
can fail.
"""

from __future__ import annotations

import functools
import types

import numpy as np
import pytest
from hypothesis import given, settings

import coords
from coords import shapes
from coords.compare.accuracy import EDGE_PARAMETERS, bisector_points, cage_named
from coords.compare.accuracy import edge_residuals as hermite_residuals
from coords.compare.reference import FAST_LEVEL, clamped_plate_reference, harmonic_reference
from conftest import interior_points
from polygons import HEAVY_EXAMPLES, first_well_shaped, general_polygons

#: (fraction of the diameter from the boundary) -> bound on max |α - ref|
ALPHA_BOUNDS = {0.08: 2e-3, 0.02: 5e-3}
#: (fraction of the diameter from the boundary) -> bound on max |β - ref| / diameter
BETA_BOUNDS = {0.08: 1e-3, 0.02: 2e-3}
#: Eq. (7) at t = 0.3-0.7 of every edge: |α - hat|, |β|/|e|, |e|·|∂α/∂n|, |∂β_j/∂n - δ_ij|
#: (the targets of test_bem.py::HERMITE_TARGETS, requirements, not measurements)
HERMITE_TARGETS = {"alpha_hat": 5e-3, "beta": 2e-3, "dalpha_dn": 0.02, "dbeta_dn": 0.02}
#: the reference must be this much better than the bound it checks
REFERENCE_MARGIN = 3.0
#: boundary residual the lightning references are fitted to: 10x below the 1e-6 at which the
#: issue accepts them as a reference, 1e4x below the smallest bound above (at the default 1e-8
#: the fit of rand35_5 stalls at 3e-8 for three more steps and then stops short of it)
LIGHTNING_TOL = 1e-7
#: Random simple polygons for the lightning comparisons: ``cage_named(name)``, i.e.
#: ``first_well_shaped(seed, m)``, which here are also the first to pass the stricter
#: thresholds of the hypothesis strategies (edges 2% of the diameter, angles 8°).  Angle range
#: and whether the case is among the costlier ones (lightning fit 1-2.5 s and BEM together
#: 2-5 s per polygon): those are marked ``slow`` so that ``-m "not slow"`` stays short.
LIGHTNING_POLYGONS = {
    "rand2_6": ("58-207°", False),
    "rand3_7": ("83-225°", False),
    "rand4_6": ("51-241°", False),
    "rand0_8": ("38-294°", True),
    "rand2_5": ("an 8.6° spike, 274°", True),
    "rand35_5": ("13.8° and 29.6° vertices", True),
}


#: Built-in cages of the other tests for the same comparison (the comb: Morley, below).
LIGHTNING_BUILTIN = {"square": ("90°", False), "l_shape": ("90-270°", False),
                     "star": ("52.5-235.5°", True), "pants": ("90-265°", True)}


def _polygon_param(name, *more, marks=()):
    slow = (pytest.mark.slow,) if {**LIGHTNING_POLYGONS, **LIGHTNING_BUILTIN}[name][1] else ()
    return pytest.param(name, *more, marks=(*slow, *marks), id="-".join((name, *more)))


def _shortfall(reason):
    """A measured shortfall: the case must fail, and by its assertion, not by an error."""
    return pytest.mark.xfail(strict=True, raises=AssertionError, reason=reason)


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


def check_bounds(errors: dict, beta: bool = True):
    for fraction, bound in ALPHA_BOUNDS.items():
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


@pytest.mark.parametrize("name", [_polygon_param(name) for name in LIGHTNING_BUILTIN])
def test_biharmonic_bem_matches_lightning_on_the_test_cages(name):
    """The default against ``biharmonic_lightning`` on the built-in cages the other tests use
    (the comb, where a lightning fit takes minutes, against the Morley plate below)."""
    check_against_lightning(name, seed=2)


@pytest.mark.slow
def test_biharmonic_bem_matches_the_clamped_plate_on_the_comb():
    """The comb (16 vertices, not star-shaped, long thin teeth) against the accurate level of
    the Morley reference, a third method (the fast level's estimate at 2% is 1.8e-3, too
    coarse for the target), to the targets."""
    cage = coords.Cage(shapes.builtin.vertices("comb"))
    pts = accuracy_points(cage, seed=2)
    reference = clamped_plate_reference(cage, pts)
    errors = errors_against(reference, coords.make("biharmonic_bem", cage)(pts), cage, pts)
    print("comb", {k: f"{v:.1e}" for k, v in errors.items()})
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


def lightning_reference(name: str, tol: float = LIGHTNING_TOL):
    """(cage, ``biharmonic_lightning`` fitted to ``tol``), once per session (the cache is keyed
    on both arguments given positionally, so ``f(name)`` and ``f(name, LIGHTNING_TOL)`` share it)."""
    return _lightning_fit(name, tol)


@functools.lru_cache(maxsize=None)
def _lightning_fit(name: str, tol: float):
    cage = cage_named(name)
    scheme = coords.make("biharmonic_lightning", cage, tol=tol)  # raises if missed
    assert max(scheme.residual.values()) <= tol, scheme.residual
    return cage, scheme


def lightning_values(cage, scheme, pts):
    """The lightning values at ``pts`` with their error estimate (the boundary residual) in the
    form :func:`errors_against` reads."""
    res = scheme(pts)
    residual = max(scheme.residual.values())
    return types.SimpleNamespace(alpha=res.alpha, beta=res.beta,
                                 alpha_error=np.full(len(pts), residual),
                                 beta_error=np.full(len(pts), residual * cage.diameter))


def check_against_lightning(name: str, seed: int, tol: float = LIGHTNING_TOL, **options):
    """``biharmonic_bem`` with ``options`` against ``biharmonic_lightning`` fitted to ``tol`` on
    the cage ``name``, at ``accuracy_points(cage, seed)``, to the targets (:func:`check_bounds`)."""
    cage, light = lightning_reference(name, tol)
    pts = accuracy_points(cage, seed=seed)
    errors = errors_against(lightning_values(cage, light, pts),
                            coords.make("biharmonic_bem", cage, **options)(pts), cage, pts)
    print(name, options, {k: f"{v:.1e}" for k, v in errors.items()})
    check_bounds(errors)


@pytest.mark.parametrize("name, corner_modes", [
    _polygon_param("rand2_6", "stepped"), _polygon_param("rand2_6", "rich"),
    _polygon_param("rand3_7", "stepped"), _polygon_param("rand3_7", "rich"),
    _polygon_param("rand4_6", "stepped"), _polygon_param("rand4_6", "rich"),
    _polygon_param("rand0_8", "stepped"), _polygon_param("rand0_8", "rich"),
    _polygon_param("rand2_5", "stepped"), _polygon_param("rand2_5", "rich"),
    _polygon_param("rand35_5", "stepped", marks=(_shortfall(
        "default corner modes next to a 13.8° vertex: α 2.12e-3 off at 8% of the diameter (target "
        "2e-3), 2.9e-3 at 2%; 'rich' meets it (1.8e-4, docs/bem_accuracy.md)"),)),
    _polygon_param("rand35_5", "rich"),
])
def test_biharmonic_bem_matches_lightning_on_random_polygons(name, corner_modes):
    """Every column of α and β of the consistent formulation (either corner-mode rule) against
    ``biharmonic_lightning`` at random points and on the vertex bisectors, to the targets."""
    check_against_lightning(name, seed=1, corner_modes=corner_modes)


#: Larger random polygons, against lightning fits to 1e-5 (a 1e-7 fit takes minutes there; 1e-5
#: is 200x below the smallest bound, and the REFERENCE_MARGIN check still applies): the
#: 10-gon with 18.8°, 288° and 348° vertices on which the default does not converge under
#: refinement (docs/bem_accuracy.md, "σ at every vertex"; measured here 6.7e-4 / 8.7e-4 at
#: 8% / 2%, so it meets the targets at the defaults) and a 24-gon (1.2e-3 / 2.1e-3, β/diam
#: 9.4e-5 / 3.7e-4).  The cases take 4 s and 32 s (fit included) on an idle machine.
LARGER_POLYGONS = ("rand5_10", "rand2_24")
LARGER_TOL = 1e-5


@pytest.mark.slow
@pytest.mark.parametrize("name", LARGER_POLYGONS)
def test_biharmonic_bem_matches_lightning_on_larger_random_polygons(name):
    """The default against ``biharmonic_lightning`` (fitted to :data:`LARGER_TOL`) on random
    polygons of 10 and 24 vertices, to the targets."""
    check_against_lightning(name, seed=1, tol=LARGER_TOL)


@pytest.mark.slow
@_shortfall("the default does not converge on rand5_10 (18.8°, 288°, 348° vertices; no σ at the "
            "18.8° one): α 8.7e-4, 6.8e-4, 7.0e-4 at 1, 1/2, 1/4 of the default sub-edges (points "
            "of accuracy_points(cage, 1)); corner_modes='rich' 1.4e-4 (docs/bem_accuracy.md, "
            "'σ at every vertex')")
def test_the_default_converges_on_a_random_polygon_with_a_sharp_vertex():
    """Halving the sub-edges twice shrinks the default's α error against lightning (fitted to
    :data:`LARGER_TOL`, 1e-5: 70x below the errors compared) by at least 2x each time, as it
    does on the built-in cages (``test_bem.py::test_error_falls_with_the_sub_edge_length``)."""
    from coords.bem.scheme import default_subedge_length

    cage, light = lightning_reference("rand5_10", LARGER_TOL)
    pts = accuracy_points(cage, seed=1)
    ref = light(pts).alpha
    h0 = default_subedge_length(cage)
    errors = [np.abs(coords.make("biharmonic_bem", cage, max_subedge_length=f * h0)(pts).alpha - ref).max()
              for f in (1.0, 0.5, 0.25)]
    print("rand5_10", [f"{e:.1e}" for e in errors])
    assert errors[1] <= errors[0] / 2 and errors[2] <= errors[1] / 2, errors


@pytest.mark.parametrize("name", [_polygon_param(name) for name in LIGHTNING_POLYGONS])
def test_the_paper_formulation_misses_the_lightning_comparison(name):
    """The same comparisons fail for the paper's recipe on every one of these polygons (the
    tests above and below can fail; measured α 4.6e-2 … 0.89 off at 8%, |e|·|∂α/∂n| 0.6 … 16 on
    the edges)."""
    cage, light = lightning_reference(name)
    pts = accuracy_points(cage, seed=1)
    reference = lightning_values(cage, light, pts)
    scheme = coords.make("biharmonic_bem", cage, formulation="paper")
    paper = errors_against(reference, scheme(pts), cage, pts)
    hermite = hermite_differences(scheme, light, 0.0)
    print(name, "paper", {k: f"{v:.1e}" for k, v in paper.items()}, {k: f"{v:.1e}" for k, v in hermite.items()})
    assert worst_excess(paper) > 1.0, paper
    assert hermite["dalpha_dn"] > HERMITE_TARGETS["dalpha_dn"], hermite


def hermite_differences(scheme, reference, depth: float) -> dict:
    """Eq. (7) quantities of ``scheme`` minus those of ``reference`` at t = EDGE_PARAMETERS of
    every edge, ``depth``·|e| inside along the inner normal, max over all columns: ``dalpha_dn``
    |e|·|Δ∂α/∂n|, ``dbeta_dn`` |Δ∂β/∂n| and, on the boundary (depth 0), ``alpha_hat`` |Δα| and
    ``beta`` |Δβ|/|e|."""
    cage = scheme.cage
    pts, edge, _ = cage.edge_points(EDGE_PARAMETERS)
    normal, length = cage.normals[edge], cage.edge_lengths[edge]
    pts = pts + (depth * length)[:, None] * normal
    a, b = scheme(pts, derivatives=1), reference(pts, derivatives=1)
    out = {"dalpha_dn": np.abs(np.einsum("nmk,nk->nm", a.grad_alpha - b.grad_alpha, normal)
                               * length[:, None]).max(),
           "dbeta_dn": np.abs(np.einsum("nmk,nk->nm", a.grad_beta - b.grad_beta, normal)).max()}
    if depth == 0:
        out["alpha_hat"] = np.abs(a.alpha - b.alpha).max()
        out["beta"] = (np.abs(a.beta - b.beta) / cage.edge_lengths).max()
    return {k: float(v) for k, v in out.items()}


@pytest.mark.parametrize("name, corner_modes", [
    _polygon_param("rand2_6", "stepped"), _polygon_param("rand2_6", "rich"),
    _polygon_param("rand3_7", "stepped"), _polygon_param("rand3_7", "rich"),
    _polygon_param("rand4_6", "stepped", marks=(_shortfall(
        "|e|·|∂α/∂n| 5.4e-2 on the boundary (target 0.02); 'rich' 2.4e-3"),)),
    _polygon_param("rand4_6", "rich"),
    _polygon_param("rand0_8", "stepped", marks=(_shortfall(
        "|e|·|∂α/∂n| 4.8e-2, |∂β/∂n - δ| 3.8e-2, |β|/|e| 3.3e-3 on the boundary (targets 0.02, "
        "0.02, 2e-3)"),)),
    _polygon_param("rand0_8", "rich", marks=(_shortfall(
        "|e|·|∂α/∂n| 2.4e-2, |∂β/∂n - δ| 2.05e-2, |β|/|e| 2.9e-3 on the boundary "
        "(targets 0.02, 0.02, 2e-3)"),)),
    _polygon_param("rand2_5", "stepped", marks=(_shortfall(
        "|e|·|∂α/∂n| 8.0e-2 on the boundary (target 0.02); 'rich' 1.5e-2"),)),
    _polygon_param("rand2_5", "rich"),
    _polygon_param("rand35_5", "stepped", marks=(_shortfall(
        "|e|·|∂α/∂n| 5.9e-2, |β|/|e| 2.4e-3 on the boundary (targets 0.02, 2e-3)"),)),
    _polygon_param("rand35_5", "rich"),
])
def test_hermite_conditions_against_lightning_on_random_polygons(name, corner_modes):
    """Paper Eq. (7) at t = 0.3-0.7 of every edge, the BEM against ``biharmonic_lightning`` at
    the same points: on the boundary, where the lightning fit meets the data (0, δ, hat, 0) to
    its residual (checked), so the difference is the BEM's Eq. (7) residual, and 1e-3·|e|
    inside, where the exact normal derivatives are not known (lightning's |e|·|∂α/∂n| there is
    already 5e-2-1e-1, larger than the target) and only the reference can judge the BEM's
    gradient; both to :data:`HERMITE_TARGETS`."""
    cage, light = lightning_reference(name)
    own = hermite_residuals(light)
    assert max(own.values()) * REFERENCE_MARGIN <= min(HERMITE_TARGETS.values()), own
    bem = coords.make("biharmonic_bem", cage, corner_modes=corner_modes)
    for depth in (0.0, 1e-3):
        errors = hermite_differences(bem, light, depth)
        print(name, corner_modes, depth, {k: f"{v:.1e}" for k, v in errors.items()})
        for key, value in errors.items():
            assert value <= HERMITE_TARGETS[key], (key, depth, errors)


@pytest.mark.parametrize("corner_modes", [
    pytest.param("stepped", marks=_shortfall(
        "on random polygons the Hermite residuals are not (yet) discretisation errors that "
        "refinement removes: random 8-gon (seed 0), sub-edge length 2, 1, 1/2 x the default with "
        "gap_factor 0.2, 0.1, 0.05: |e|·|∂α/∂n| 6.2e-2, 4.8e-2, 2.2e-2 (rate 0.37 then 1.1), "
        "|∂β/∂n - δ| 5.7e-2, 3.8e-2, 5.9e-3; the 16-, 24- and 12-gons (seeds 1-3) do not fall at "
        "all from 1 to 1/2 x the default (|e|·|∂α/∂n| 2.0e-2 -> 4.1e-2, 1.9e-2 -> 3.0e-2, "
        "4.7e-2 -> 3.8e-2), unlike the built-in cages "
        "(test_bem.py::test_hermite_conditions_converge_on_the_edges)")),
    pytest.param("rich", marks=_shortfall(
        "corner modes at every vertex do not make them converge either (measured with σ from 30°, before the rich rule attached σ everywhere; rand0_8 has no vertex below 30°): |e|·|∂α/∂n| on the "
        "seed-0 8-gon 2.25e-2, 2.44e-2, 1.0e-2 (rate -0.12 then 1.3), on the 12-, 16-, 24-gons "
        "(seeds 3, 1, 2) 7.9e-2, 3.9e-2, 3.2e-2 / 2.7e-1, 3.7e-2, 4.2e-2 / 2.8e-2, 2.35e-2, "
        "4.2e-2 (docs/bem_accuracy.md)")),
])
def test_normal_derivative_residuals_converge_on_a_random_polygon(corner_modes):
    """The rule the built-in cages meet: halving the sub-edge length and the gap factor
    shrinks every Hermite residual at a rate >= 0.8 (the seed-0 random 8-gon)."""
    from coords.bem.scheme import default_subedge_length

    vertices = first_well_shaped(0, 8, 0.02, 8.0)
    h0 = default_subedge_length(coords.Cage(vertices))
    levels = [hermite_residuals(coords.make("biharmonic_bem", vertices, max_subedge_length=f * h0,
                                            gap_factor=g, corner_modes=corner_modes))
              for f, g in ((2.0, 0.2), (1.0, 0.1))]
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


# slow: ~4 s (the study's solves); keeps -m "not slow" under 2 min
@pytest.mark.slow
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
