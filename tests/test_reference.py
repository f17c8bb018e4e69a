"""Reference solutions (``coords.compare.reference``): their exact properties, error estimates that
shrink with refinement, agreement of the independent methods, and input errors.

Levels 0 and 1 (FAST_LEVEL) run here; the accurate level (the default) is a slow test.
"""

from __future__ import annotations

import numpy as np
import pytest

import coords
from coords import shapes
from coords.compare import reference
from coords.compare.accuracy import bisector_points
from coords.shapes.random import first_well_shaped
from conftest import interior_points


@pytest.fixture(scope="module")
def l_points():
    cage = coords.Cage(shapes.l_shape())
    pts = np.vstack([interior_points(cage, 200, seed=31, margin=0.02 * cage.diameter),
                     bisector_points(cage, 0.02 * cage.diameter)])
    return cage, pts


@pytest.fixture(scope="module")
def l_references(l_points):
    cage, pts = l_points
    return {level: (reference.clamped_plate_reference(cage, pts, level=level),
                    reference.harmonic_reference(cage, pts, level=level)) for level in (0, 1)}


def test_references_keep_the_exact_properties(l_points, l_references):
    cage, pts = l_points
    plate, harmonic = l_references[reference.FAST_LEVEL]
    assert plate.alpha.shape == plate.beta.shape == plate.alpha_error.shape == (len(pts), cage.m)
    assert harmonic.beta is None and harmonic.alpha.shape == (len(pts), cage.m)
    # Morley/mixed solves with σ: conditioning-amplified rounding (measured 2.8e-12, 1.8e-12·diameter)
    assert np.abs(plate.alpha.sum(axis=1) - 1).max() <= 1e-11
    assert np.abs(plate.alpha @ cage.vertices + plate.beta @ cage.normals - pts).max() <= 1e-11 * cage.diameter
    # graded P2 solve: rounding (measured 1.2e-14, 1.4e-14·diameter)
    assert np.abs(harmonic.alpha.sum(axis=1) - 1).max() <= 1e-12
    assert np.abs(harmonic.alpha @ cage.vertices - pts).max() <= 1e-12 * cage.diameter
    assert harmonic.alpha.min() >= 0.0  # measured min 1.5e-4 at these points


def test_error_estimates_shrink_with_the_level(l_references):
    """Measured on the L at >= 2% of the diameter: plate (Morley, σ subtracted) 6.7e-4 (level
    0), 1.6e-4 (level 1); harmonic (P2) 5.2e-5, 8.5e-6."""
    (plate0, harmonic0), (plate1, harmonic1) = l_references[0], l_references[1]
    # the error must fall by the O(h²) factor 1/4 with margin, and stay under its measured size with margin
    assert plate1.error <= 0.35 * plate0.error and plate1.error <= 2.5e-4
    assert harmonic1.error <= 0.35 * harmonic0.error and harmonic1.error <= 3e-5


def test_independent_methods_agree_within_their_errors(l_references):
    """Morley vs mixed (both level k, σ subtracted), P2 vs P1 (level k): measured on the L at
    level 1, max 3.1e-4 (α), 5.7e-5 (β/diameter) and 3.9e-4 (harmonic); the second methods' own
    errors dominate (the mixed method is less accurate per level, P1 of lower order)."""
    plate, harmonic = l_references[1]
    diameter = coords.Cage(shapes.l_shape()).diameter
    assert plate.info["methods"] == ("biharmonic_plate", "biharmonic_fem") and plate.info["singular"] == "subtract"
    # agreement bounds ~2.5x the measured 3.1e-4, 5.7e-5, 2.7e-4 (the methods' own errors)
    assert plate.alpha_agreement.max() <= 8e-4
    assert plate.beta_agreement.max() / diameter <= 1.5e-4
    assert harmonic.alpha_agreement.max() <= 6e-4
    # the second method is farther from the primary than the primary's own estimate
    assert plate.error <= plate.alpha_agreement.max()


def test_boundary_points_get_the_exact_data():
    cage = coords.Cage(shapes.l_shape())
    pts, edge, t = cage.edge_points([0.3, 0.75])
    plate = reference.clamped_plate_reference(cage, np.vstack([pts, cage.vertices]), level=0)
    hats = np.vstack([cage.hat_functions(edge, t), np.eye(cage.m)])
    # exact hats of the classified parameter (rounds differently from t by 1e-16)
    assert np.abs(plate.alpha - hats).max() <= 4e-15 and not plate.beta.any()
    harmonic = reference.harmonic_reference(cage, np.vstack([pts, cage.vertices]), level=0)
    assert np.abs(harmonic.alpha - hats).max() <= 4e-15


@pytest.mark.slow  # about 12 s
def test_coarse_reference_on_a_random_40_gon():
    """A random simple 40-gon with a 348° vertex at level 0: the plate reference's own error
    estimate stays below 1e-2 at >= 2% of the diameter, and its columns sum to 1."""
    cage = coords.Cage(first_well_shaped(0, 40))
    pts = interior_points(cage, 100, seed=3, margin=0.02 * cage.diameter)
    plate = reference.clamped_plate_reference(cage, pts, level=0)
    # Σα = 1 to the plate solve's amplified rounding; the 1e-2 estimate is the docstring's claim
    assert plate.error <= 1e-2 and np.abs(plate.alpha.sum(axis=1) - 1).max() <= 1e-10


@pytest.mark.parametrize("kwargs, error, match", [
    ({"level": -1}, ValueError, "level must be >= 0"),
    ({"level": 5}, ValueError, "level must be <= 4"),
    ({"level": 1.5}, TypeError, "level must be an integer"),
    ({"grading": 1.0}, ValueError, "grading must satisfy 0 <= grading < 1"),
    ({"grading": "x"}, TypeError, "grading must be a real number"),
])
@pytest.mark.parametrize("function", [reference.clamped_plate_reference, reference.harmonic_reference])
def test_bad_arguments(function, kwargs, error, match):
    with pytest.raises(error, match=match):
        function(shapes.square(), [[0.5, 0.5]], **kwargs)


@pytest.mark.parametrize("function", [reference.clamped_plate_reference, reference.harmonic_reference])
def test_points_outside_are_rejected(function):
    with pytest.raises(ValueError, match=r"^1 of 2 points lie outside the cage \(first: row 1, \[2\.0, 0\.5\]\); the reference"):
        function(shapes.square(), [[0.5, 0.5], [2.0, 0.5]], level=0)
    with pytest.raises(ValueError, match=r"points must have shape \(N, 2\)"):
        function(shapes.square(), [0.5, 0.5], level=0)


@pytest.mark.slow
def test_accurate_reference_on_the_l_reaches_2e_4():
    """The default (accurate) level on the L: measured estimates 3.6e-5 (plate, 9 s; see the
    module docstring of coords.compare.reference) and 9e-7 (harmonic, 4.8 s) at >= 2% of the
    diameter, including the bisector points at exactly 2%."""
    cage = coords.Cage(shapes.l_shape())
    pts = np.vstack([interior_points(cage, 100, seed=32, margin=0.02 * cage.diameter),
                     bisector_points(cage, 0.02 * cage.diameter)])
    plate = reference.clamped_plate_reference(cage, pts)
    harmonic = reference.harmonic_reference(cage, pts)
    assert plate.error <= 1e-4 and harmonic.error <= 2e-5


def test_cage_named_gives_built_in_and_random_polygons_and_refuses_bad_names():
    from coords.compare.accuracy import cage_named

    np.testing.assert_array_equal(cage_named("l_shape").vertices, shapes.l_shape())
    np.testing.assert_array_equal(cage_named("rand4_10").vertices, first_well_shaped(4, 10))
    np.testing.assert_array_equal(cage_named("flower32").vertices, shapes.flower(32))
    np.testing.assert_array_equal(cage_named("flower").vertices, shapes.builtin.vertices("flower"))
    with pytest.raises(ValueError, match=r"cage name 'rand4': expected rand<seed>_<m>, e.g. rand0_8"):
        cage_named("rand4")
    with pytest.raises(ValueError, match=r"cage name 'rand-1_5': expected seed >= 0 and m >= 3"):
        cage_named("rand-1_5")
    with pytest.raises(ValueError, match=r"unknown built-in cage 'bar'; available: comb, flower"):
        cage_named("bar")  # the paper's bar is a packaged shape, not a built-in polygon
