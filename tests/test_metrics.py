"""coords.compare.metrics against hand-computable cases (affine maps, a fold, a shear, a circle)."""

from __future__ import annotations

import numpy as np
import pytest

from coords import shapes
from coords.compare import metrics


def rotation(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def repeat(matrix, n):
    return np.repeat(np.asarray(matrix, float)[None], n, axis=0)


# ---------------------------------------------------------------- Jacobian metrics
def test_determinants_of_known_affine_maps():
    mats = np.array([[[2.0, 1.0], [0.5, 3.0]], [[0.0, -1.0], [1.0, 0.0]], [[1.0, 2.0], [2.0, 4.0]]])
    # ad - bc by hand: 6 - 0.5, 0 + 1, 4 - 4
    # 2x2 determinants of small binary fractions are exact (measured 0)
    np.testing.assert_array_equal(metrics.jacobian_determinants(mats), [5.5, 1.0, 0.0])


def test_fold_over_of_a_folding_map():
    # f(x, y) = (x², y) folds the line x = 0 onto itself: J = diag(2x, 1), det J = 2x, so on 11
    # equally spaced x in [-1, 1] the samples with x <= 0 (6 of 11) are folded, min det = -2
    x = np.linspace(-1.0, 1.0, 11)
    jac = np.zeros((len(x), 2, 2))
    jac[:, 0, 0], jac[:, 1, 1] = 2 * x, 1.0
    out = metrics.fold_over(jac)
    # a count ratio and a product of exact numbers: rounding only (measured 0); default rel 1e-6
    assert out["fold_fraction"] == pytest.approx(6 / 11)
    assert out["min_det"] == pytest.approx(-2.0)


def test_fold_over_of_orientation_preserving_and_reversing_affine_maps():
    keep = repeat(2.0 * rotation(0.7), 4)
    # det of a scaled rotation, cos² + sin² rounding (measured 0); default rel 1e-6
    assert metrics.fold_over(keep) == {"min_det": pytest.approx(4.0), "fold_fraction": 0.0}
    mirror = repeat(np.diag([1.0, -3.0]), 4)
    assert metrics.fold_over(mirror) == {"min_det": pytest.approx(-3.0), "fold_fraction": 1.0}


def test_conformal_distortion_of_similarities_and_stretches():
    similarity = repeat(1.7 * rotation(0.4), 3)
    out = metrics.conformal_distortion(similarity)
    # singular-value ratio of a similarity: rounding (measured 0); default rel 1e-6
    assert out["max"] == pytest.approx(1.0) and out["mean"] == pytest.approx(1.0)
    # a stretch by 3 along a rotated axis: singular values 3 and 1 whatever the rotation
    r = rotation(0.9)
    stretch = r @ np.diag([3.0, 1.0]) @ r.T
    out = metrics.conformal_distortion(np.stack([stretch, np.eye(2)]))
    # singular values of r diag(3, 1) rᵀ: rounding (measured 8.9e-16); default rel 1e-6
    assert out["max"] == pytest.approx(3.0)
    assert out["mean"] == pytest.approx(2.0)


def test_conformal_distortion_counts_folded_samples_as_infinite():
    jac = np.stack([np.eye(2), np.diag([2.0, 1.0]), np.diag([1.0, -1.0])])
    out = metrics.conformal_distortion(jac)
    assert out["max"] == np.inf
    # ratios of exact singular values: rounding only (measured 0); default rel 1e-6
    assert out["mean"] == pytest.approx(1.5)  # the unfolded ones: (1 + 2) / 2
    assert metrics.conformal_distortion(repeat(np.diag([1.0, -1.0]), 2))["mean"] == np.inf


def test_jacobian_jump_of_two_known_jacobians():
    # ‖I - 2I‖ = √2, mean norm (√2 + 2√2) / 2: jump 2/3; no jump where they agree
    j1 = np.stack([np.eye(2), np.eye(2)])
    j2 = np.stack([2 * np.eye(2), np.eye(2)])
    out = metrics.jacobian_jump(j1, j2)
    # relative norms of 2I vs I: exact in binary (measured 0); default rel 1e-6
    assert out["max_relative"] == pytest.approx(2 / 3)
    assert out["mean_relative"] == pytest.approx(1 / 3)


# ---------------------------------------------------------------- boundary shear
def test_boundary_shear_of_a_simple_shear():
    # J = [[1, k], [0, 1]] on the bottom edge (normal (0, 1)): J n = (k, 1), angle atan(k)
    k = np.array([0.0, 0.5, 1.0, 3.0])
    jac = np.zeros((len(k), 2, 2))
    jac[:, 0, 0] = jac[:, 1, 1] = 1.0
    jac[:, 0, 1] = k
    n = np.tile([0.0, 1.0], (len(k), 1))
    # atan of the shear k, direct formula: rounding (measured 0)
    np.testing.assert_allclose(metrics.boundary_shear(jac, n, n), np.degrees(np.arctan(k)), atol=1e-12)


def test_boundary_shear_of_a_rotation_against_rotated_and_fixed_normals():
    theta = 0.3
    normals = np.array([[0.0, 1.0], [-1.0, 0.0], [0.6, -0.8]])
    jac = repeat(2.5 * rotation(theta), 3)  # the scale must not matter
    rotated = normals @ rotation(theta).T
    # atan2 of |cross| and dot is accurate near 0°: rounding ~1e-14° (measured 0), 100x that
    np.testing.assert_allclose(metrics.boundary_shear(jac, normals, rotated), 0.0, atol=1e-12)
    # atan2 of a rotation: rounding (measured 0); 1e-12° as above
    np.testing.assert_allclose(metrics.boundary_shear(jac, normals, normals), np.degrees(theta),
                               rtol=0, atol=1e-12)
    # a reversed normal is the largest possible angle
    np.testing.assert_allclose(metrics.boundary_shear(jac, normals, -rotated), 180.0, rtol=0, atol=1e-12)


# ---------------------------------------------------------------- point metrics
def test_circle_offset_of_points_on_known_radii():
    angle = np.linspace(0.0, 2.0, 6)
    unit = np.column_stack([np.cos(angle), np.sin(angle)])
    centre = np.array([1.0, -2.0])
    radii = np.array([2.1, 2.1, 1.7, 2.0, 2.0, 2.3])  # offsets 0.1, 0.1, -0.3, 0, 0, 0.3
    out = metrics.circle_offset(centre + radii[:, None] * unit, centre, 2.0)
    # differences of radii chosen in binary-friendly steps: rounding (measured 4.2e-17); default rel 1e-6
    assert out["mean"] == pytest.approx(0.2 / 6)
    assert out["max_abs"] == pytest.approx(0.3)


def test_spill_fraction_counts_points_outside_the_target():
    square = shapes.square()
    lo, hi = square.min(axis=0), square.max(axis=0)
    mid = (lo + hi) / 2
    pts = np.array([mid, lo, [mid[0], lo[1]], hi + 1.0, lo - [0.0, 0.1]])
    # inside, a vertex, an edge point (boundary counts as inside), two outside
    # a count ratio: exact (measured 0); default rel 1e-6
    assert metrics.spill_fraction(pts, square) == pytest.approx(2 / 5)


def test_self_overlap_of_affine_images_of_a_mesh():
    # the unit square split into four counter-clockwise triangles around its centre
    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]])
    tris = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    assert metrics.self_overlap(pts, tris) == 0.0
    assert metrics.self_overlap(pts @ (1.5 * rotation(1.0)).T + 3.0, tris) == 0.0
    assert metrics.self_overlap(pts * [-1.0, 1.0], tris) == 1.0


def test_self_overlap_of_a_fold():
    # f(x, y) = (min(x, 1 - x), y) folds the right half of the unit square back onto the left:
    # the two triangles of the left half keep their orientation, the two of the right half invert
    pts = np.array([[0, 0], [0.5, 0], [1, 0], [0, 1], [0.5, 1], [1, 1]], float)
    tris = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    image = np.column_stack([np.minimum(pts[:, 0], 1 - pts[:, 0]), pts[:, 1]])
    assert metrics.self_overlap(image, tris[:2]) == 0.0
    assert metrics.self_overlap(image, tris[2:]) == 1.0
    assert metrics.self_overlap(image, tris) == 0.5


# ---------------------------------------------------------------- input errors
@pytest.mark.parametrize("func", [metrics.jacobian_determinants, metrics.fold_over,
                                  metrics.conformal_distortion])
def test_jacobian_metrics_reject_bad_shapes(func):
    with pytest.raises(ValueError, match=r"jacobian must have shape \(N, 2, 2\) with N >= 1, got shape \(3, 2\)"):
        func(np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"got shape \(0, 2, 2\)"):
        func(np.zeros((0, 2, 2)))


def test_metrics_reject_mismatched_or_malformed_arrays():
    eye = repeat(np.eye(2), 3)
    with pytest.raises(ValueError, match="must have the same length N, got 3, 2 and 3"):
        metrics.boundary_shear(eye, np.ones((2, 2)), np.ones((3, 2)))
    with pytest.raises(ValueError, match=r"target_normals must have shape \(N, 2\)"):
        metrics.boundary_shear(eye, np.ones((3, 2)), np.ones(3))
    with pytest.raises(ValueError, match=r"j1 and j2 must have the same shape, got \(3, 2, 2\) and \(2, 2, 2\)"):
        metrics.jacobian_jump(eye, eye[:2])
    with pytest.raises(ValueError, match=r"centre must have shape \(2,\), got shape \(3,\)"):
        metrics.circle_offset(np.ones((2, 2)), [0, 0, 0], 1.0)
    with pytest.raises(ValueError, match=r"image must have shape \(N, 2\)"):
        metrics.spill_fraction(np.ones(4), shapes.square())
    with pytest.raises(ValueError, match=r"triangles must be a \(T, 3\) integer array"):
        metrics.self_overlap(np.ones((3, 2)), np.array([[0.0, 1.0, 2.0]]))
