"""Cage-based maps, the paper's choices of normal derivatives, and the map-quality metrics."""

from __future__ import annotations

import numpy as np
import pytest

import coords
from coords import shapes
from coords.deform import (ahap_derivatives, cage_map, complex_coordinates, orthogonal_derivatives,
                           similarity_derivatives, target_normals, target_vertices,
                           turned_target_edges)
from compare import metrics
from conftest import interior_points

AFFINE = np.array([[1.3, 0.4], [-0.2, 0.8]]), np.array([0.5, -1.0])


@pytest.mark.parametrize("name", ["biharmonic_bem", "harmonic_bem", "mean_value"])
@pytest.mark.parametrize("cage_name", ["l_shape", "star"])
def test_affine_targets_give_affine_maps(name, cage_name):
    A, b = AFFINE
    cage = coords.Cage(shapes.builtin(cage_name))
    scheme = coords.make(name, cage)
    pts = interior_points(cage, 50)
    target = cage.vertices @ A.T + b
    d = cage.normals @ A.T if scheme.hermite else None  # J n = A n for the affine map
    m = cage_map(scheme, pts, target, d)
    assert np.abs(m.image - (pts @ A.T + b)).max() < 1e-10
    assert np.abs(m.jacobian - A).max() < 1e-8


def test_orthogonal_and_similarity_derivatives():
    cage = coords.Cage(shapes.square())
    target = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], float)  # stretched 2x along x
    d1 = orthogonal_derivatives(cage, target)
    assert np.allclose(np.linalg.norm(d1, axis=1), 1) and np.allclose(d1, cage.normals)
    ds = similarity_derivatives(cage, target)
    assert np.allclose(np.linalg.norm(ds, axis=1), [2, 1, 2, 1])
    # clockwise source: target normals still point inward
    cw = coords.Cage(shapes.square()[::-1])
    assert np.allclose(target_normals(cw, target[::-1]), cw.normals)


def test_complex_coordinates_equal_similarity_map():
    cage = coords.Cage(shapes.star())
    scheme = coords.make("biharmonic_bem", cage)
    pts = interior_points(cage, 40)
    rng = np.random.default_rng(0)
    target = cage.vertices * 1.2 + rng.normal(scale=0.05, size=cage.vertices.shape)
    real = cage_map(scheme, pts, target, similarity_derivatives(cage, target), derivatives=0).image
    C = complex_coordinates(scheme(pts), cage)
    z = C @ (target[:, 0] + 1j * target[:, 1])
    assert np.abs(z.real - real[:, 0]).max() < 1e-12 and np.abs(z.imag - real[:, 1]).max() < 1e-12
    with pytest.raises(ValueError, match="assumes a counter-clockwise cage"):
        complex_coordinates(coords.make("biharmonic_bem", cage.vertices[::-1])(pts), cage.vertices[::-1])
    with pytest.raises(ValueError, match="complex coordinates need β"):
        complex_coordinates(coords.make("mean_value", cage)(pts), cage)


def test_ahap_recovers_the_stretch_of_affine_targets():
    cage = coords.Cage(shapes.l_shape())
    scheme = coords.make("biharmonic_bem", cage)
    for A, want in ((2 * np.eye(2), np.full(cage.m, 2.0)), (np.diag([3.0, 1.0]), None)):
        target = cage.vertices @ A.T
        d, s, energy = ahap_derivatives(scheme, target)
        expected = np.linalg.norm(cage.normals @ A.T, axis=1) if want is None else want
        assert np.allclose(s, expected, atol=1e-8) and energy < 1e-16
        assert np.allclose(d, cage.normals @ A.T, atol=1e-8)


def test_laplacian_operator_matches_hessians():
    """Paper formulation: Δ of the interpolant inside is the harmonic extension of the BEM's
    boundary Laplacian l (the unknowns of its Eq. 18)."""
    cage = coords.Cage(shapes.square())
    scheme = coords.make("biharmonic_bem", cage, formulation="paper")
    system = scheme.system
    pts = interior_points(cage, 40, margin=0.05)
    rng = np.random.default_rng(1)
    f, d = rng.normal(size=(cage.m, 2)), rng.normal(size=(cage.m, 2))
    res = scheme(pts, derivatives=2)
    lap = np.einsum("nmaa->nm", res.hess_alpha) @ f + np.einsum("nmaa->nm", res.hess_beta) @ d
    LB, LC = scheme.laplacian_operator()
    l_unit = (LB @ f + LC @ d) * system.scale**2  # Laplacian in the normalised frame
    n = system.refinement.cage.m
    unit = (pts - system.shift) / system.scale
    out = system._basis(unit, np.zeros(len(pts), np.int64), -np.ones(len(pts), np.int64), 0, sub=1)[0]
    phi_h, psi_h = out[:, 2 * n:3 * n], out[:, 3 * n:4 * n]
    predicted = (phi_h @ l_unit + psi_h @ (system.A @ l_unit)) / system.scale**2
    assert np.abs(predicted - lap).max() < 1e-10 * (1 + np.abs(lap).max())


def test_consistent_laplacian_operator_samples_the_boundary_laplacian():
    """Consistent formulation: the operator's rows are Δu at the sub-edge midpoints (boundary
    limits of the analytic Hessian) times the square root of each sub-edge's perimeter share."""
    cage = coords.Cage(shapes.l_shape())
    scheme = coords.make("biharmonic_bem", cage)
    system = scheme.system
    LB, LC = scheme.laplacian_operator()
    mids, edge, t = system._subedge_midpoints()
    inside = mids + 1e-7 * cage.diameter * cage.normals[edge]
    res = scheme(inside, derivatives=2)
    w = np.sqrt(system.refined.edge_lengths / system.refined.edge_lengths.sum())[:, None]
    lap_a = np.einsum("nmaa->nm", res.hess_alpha) * w
    lap_b = np.einsum("nmaa->nm", res.hess_beta) * w
    assert LB.shape == LC.shape == (system.n, cage.m)
    assert np.abs(lap_a - LB).max() < 1e-4 * np.abs(LB).max()
    assert np.abs(lap_b - LC).max() < 1e-4 * np.abs(LC).max()


def test_ahap_domain_variant_and_errors():
    cage = coords.Cage(shapes.square())
    scheme = coords.make("biharmonic_bem", cage)
    target = cage.vertices * 1.5
    d, s, _ = ahap_derivatives(scheme, target, "domain", interior_points(cage, 100))
    assert np.allclose(s, 1.5, atol=1e-6)
    with pytest.raises(ValueError, match="energy must be 'boundary' or 'domain'"):
        ahap_derivatives(scheme, target, "area")
    with pytest.raises(ValueError, match="energy='domain' needs interior sample points"):
        ahap_derivatives(scheme, target, "domain")
    with pytest.raises(ValueError, match="AHAP needs the BEM Laplacian operator.*'mean_value'"):
        ahap_derivatives(coords.make("mean_value", cage), target)
    with pytest.raises(ValueError, match="AHAP needs the BEM Laplacian operator.*'harmonic_bem'"):
        ahap_derivatives(coords.make("harmonic_bem", cage), target)
    with pytest.raises(ValueError, match="exists only for the biharmonic system"):
        coords.make("harmonic_bem", cage).laplacian_operator()


@pytest.mark.parametrize("orientation", [1, -1])
def test_turned_target_edges_are_the_source_normals_times_the_edge_length(orientation):
    cage = coords.Cage(shapes.l_shape()[::orientation])
    turned = turned_target_edges(cage, cage.vertices)
    assert np.allclose(turned, cage.normals * cage.edge_lengths[:, None], rtol=0, atol=1e-15)
    # a collapsed target edge: a zero row (no normal needed), other rows rotate with the target
    target = cage.vertices.copy()
    target[1] = target[0]
    turned = turned_target_edges(cage, target)
    assert not turned[0].any()
    assert np.allclose(np.linalg.norm(turned, axis=1)[2:], cage.edge_lengths[2:], rtol=1e-15)


def test_target_vertices_validates_shape_values_and_type():
    cage = coords.Cage(shapes.square())
    assert np.array_equal(target_vertices(cage, cage.vertices.tolist()), cage.vertices)
    with pytest.raises(ValueError, match=r"target must have shape \(4, 2\), one target vertex per "
                                         r"cage vertex, got shape \(4, 3\)"):
        target_vertices(cage, np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"target must be finite \(it contains NaN or inf\)"):
        target_vertices(cage, np.full((4, 2), np.inf))
    with pytest.raises(TypeError, match="target must be an array of real numbers"):
        target_vertices(cage, np.zeros((4, 2), dtype=complex))


def test_cage_map_errors():
    cage = coords.Cage(shapes.square())
    bih, mv = coords.make("biharmonic_bem", cage), coords.make("mean_value", cage)
    pts = [[0.5, 0.5]]
    with pytest.raises(ValueError, match=r"target must have shape \(4, 2\)"):
        cage_map(mv, pts, np.zeros((3, 2)))
    with pytest.raises(ValueError, match="target must be finite"):
        cage_map(mv, pts, [[0, 0], [1, 0], [1, np.nan], [0, 1]])
    with pytest.raises(ValueError, match="has β coordinates: pass d"):
        cage_map(bih, pts, cage.vertices)
    with pytest.raises(ValueError, match="d was given, but scheme 'mean_value' has no β"):
        cage_map(mv, pts, cage.vertices, cage.normals)
    with pytest.raises(ValueError, match=r"d must have shape \(4, 2\)"):
        cage_map(bih, pts, cage.vertices, np.zeros(4))
    with pytest.raises(ValueError, match="target: edge 0 has zero length"):
        orthogonal_derivatives(cage, [[0, 0], [0, 0], [1, 1], [0, 1]])


@pytest.mark.parametrize("name", ["biharmonic_bem", "mean_value"])
def test_cage_map_outside_nan(name):
    """outside="nan": NaN image and Jacobian rows exactly for the points outside the L, and on
    the inside points the same map as outside="raise" gives for them alone."""
    cage = coords.Cage(shapes.l_shape())
    scheme = coords.make(name, cage)
    rng = np.random.default_rng(3)
    lo, hi = cage.vertices.min(axis=0), cage.vertices.max(axis=0)
    pts = rng.uniform(lo - 0.2, hi + 0.2, size=(200, 2))
    pts = pts[cage.boundary_distance(pts) > 1e-3]  # clearly inside or clearly outside
    inside = cage.contains(pts)
    assert 0 < inside.sum() < len(pts)
    target = cage.vertices @ np.array([[1.1, 0.3], [-0.2, 0.9]]) + [0.1, 0.0]
    target[2] += [0.3, -0.2]  # not affine, so that the map depends on the scheme
    d = orthogonal_derivatives(cage, target) if scheme.hermite else None
    whole = cage_map(scheme, pts, target, d, outside="nan")
    alone = cage_map(scheme, pts[inside], target, d)
    assert np.isnan(whole.image[~inside]).all() and np.isnan(whole.jacobian[~inside]).all()
    assert not np.isnan(whole.image[inside]).any() and not np.isnan(whole.jacobian[inside]).any()
    # the same per-point arithmetic; only BLAS blocking may differ with the number of rows
    assert np.abs(whole.image[inside] - alone.image).max() <= 1e-12 * cage.diameter
    assert np.abs(whole.jacobian[inside] - alone.jacobian).max() <= 1e-12 * (1 + np.abs(alone.jacobian).max())
    with pytest.raises(ValueError, match="lie outside the cage"):
        cage_map(scheme, pts, target, d)


def test_metrics_on_known_maps():
    eye = np.repeat(np.eye(2)[None], 3, axis=0)
    flip = eye.copy()
    flip[1] = np.diag([1.0, -1.0])
    assert metrics.fold_over(eye) == {"min_det": 1.0, "fold_fraction": 0.0}
    assert metrics.fold_over(flip)["fold_fraction"] == pytest.approx(1 / 3)
    stretch = np.repeat(np.diag([2.0, 1.0])[None], 2, axis=0)
    assert metrics.conformal_distortion(stretch)["max"] == pytest.approx(2.0)
    assert metrics.jacobian_jump(eye, eye)["max_relative"] == 0.0
    circle = np.column_stack([np.cos(np.linspace(0, 1, 5)), np.sin(np.linspace(0, 1, 5))]) * 2.1
    assert metrics.circle_offset(circle, [0, 0], 2.0)["mean"] == pytest.approx(0.1)
    assert metrics.spill_fraction(np.array([[0.5, 0.5], [2.0, 2.0]]), shapes.square()) == 0.5
    tris = np.array([[0, 1, 2]])
    assert metrics.self_overlap(np.array([[0, 0], [1, 0], [0, 1.0]]), tris) == 0.0
    assert metrics.self_overlap(np.array([[0, 0], [0, 1], [1, 0.0]]), tris) == 1.0
