"""Cage validation, geometry and point classification."""

from __future__ import annotations

import numpy as np
import pytest

import coords
from coords import shapes
from coords.cage import INSIDE, ON_EDGE, ON_VERTEX, OUTSIDE


@pytest.mark.parametrize("vertices,error,match", [
    ([[0, 0], [1, 0]], ValueError, "at least 3 distinct vertices, got 2"),
    ([[0, 0], [1, 0], [0, 1], [0, 0]], ValueError, None),  # closing vertex dropped: valid
    ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], ValueError, r"shape \(m, 2\), got shape \(3, 3\)"),
    ([0, 1, 2], ValueError, r"shape \(m, 2\), got shape \(3,\)"),
    ([[0, 0], [1, np.nan], [0, 1]], ValueError, "must be finite; vertex 1"),
    ([[0, 0], [1, np.inf], [0, 1]], ValueError, "must be finite; vertex 1"),
    ([[0, 0], [1, 0], [1, 0], [0, 1]], ValueError, "edge 1 .* zero length"),
    ([[0, 0], [1, 1], [1, 0], [0, 1]], ValueError, "not simple: edges 0 and 2 intersect"),
    ([[0, 0], [2, 0], [2, 2], [1, 0], [0, 2]], ValueError, r"not simple: edges 0 and 2 .*touch \(distance 0\)"),
    ([[0, 0], [3, 0], [3, 2], [1.5, 1e-13], [0, 2]], ValueError, "not simple: edges 0 and 2 .*touch"),
    ([[0, 0], [2, 0], [1, 0], [1, 1]], ValueError, "folds back on itself at vertex 1"),
    ([[0, 0], [1, 1], [2, 2]], ValueError, "folds back on itself"),
    ([[0, 0], [1, 0], [0.5, 1e-14]], ValueError, "folds back on itself at vertex 0"),
    ([["a", "b"], ["c", "d"], ["e", "f"]], TypeError, "array of real numbers"),
    ([[0, 0], [1j, 0], [0, 1]], TypeError, "array of real numbers"),
    (None, TypeError, "array of real numbers"),
])
def test_validation(vertices, error, match):
    if match is None:
        assert coords.Cage(vertices).m == 3
        return
    with pytest.raises(error, match=match):
        coords.Cage(vertices)


def test_as_cage_rejects_none():
    with pytest.raises(TypeError, match="must be a Cage or an \\(m, 2\\) array"):
        coords.as_cage(None)


def test_orientation_and_normals():
    ccw = coords.Cage(shapes.square())
    cw = coords.Cage(shapes.square()[::-1])
    assert ccw.is_ccw and not cw.is_ccw
    assert ccw.area == cw.area == 1.0
    # inward normals: the square's bottom edge (ccw edge 0) points up
    # unit-square normals and angles: exact (measured 0); bound 1e-14, ~50 ulp of the unit values
    assert np.allclose(ccw.normals[0], [0, 1], rtol=0, atol=1e-14)
    # for the cw cage, edge 0 runs from (0,1) to (1,1) (top edge): inward is down
    assert np.allclose(cw.vertices[0], [0, 1], rtol=0, atol=1e-14)
    assert np.allclose(cw.normals[0], [0, -1], rtol=0, atol=1e-14)
    assert np.allclose(ccw.interior_angles, np.pi / 2, rtol=0, atol=1e-14)
    assert np.allclose(cw.interior_angles, np.pi / 2, rtol=0, atol=1e-14)
    lshape = coords.Cage(shapes.l_shape())
    assert np.isclose(lshape.interior_angles[3], 1.5 * np.pi, rtol=0, atol=1e-14)  # the re-entrant corner
    assert np.isclose(lshape.interior_angles.sum(), (lshape.m - 2) * np.pi, rtol=0, atol=1e-14)


def test_vertices_are_read_only_and_in_caller_order():
    v = shapes.star()
    cage = coords.Cage(v)
    assert np.array_equal(cage.vertices, v)
    with pytest.raises(ValueError):
        cage.vertices[0, 0] = 3.0


def test_classify_codes():
    cage = coords.Cage(shapes.l_shape())
    pts = np.array([
        [0.5, 0.5],        # inside
        [1.5, 1.5],        # outside (the notch)
        [1.0, 0.0],        # on edge 0 at t = 0.5
        [2.0, 1.0],        # vertex 2
        [1.0, 1.0],        # the re-entrant vertex 3
        [0.3, 1e-17],      # on edge 0 up to rounding
        [0.3, -1e-17],
        [0.3, 1e-12],      # inside, close to the edge
        [0.3, -1e-12],     # outside, close to the edge
    ])
    code, index, t = cage.classify(pts)
    assert code.tolist() == [INSIDE, OUTSIDE, ON_EDGE, ON_VERTEX, ON_VERTEX, ON_EDGE, ON_EDGE, INSIDE, OUTSIDE]
    # t of an edge midpoint: exact (measured 0); bound 1e-14, ~50 ulp of the unit values
    assert index[2] == 0 and np.isclose(t[2], 0.5, rtol=0, atol=1e-14)
    assert index[3] == 2 and index[4] == 3
    assert cage.contains(pts).tolist() == [c >= 0 for c in code]


def test_classify_rejects_bad_points():
    cage = coords.Cage(shapes.square())
    with pytest.raises(ValueError, match=r"points must have shape \(N, 2\)"):
        cage.classify([0.5, 0.5])
    with pytest.raises(ValueError, match="points must be finite: 1 row"):
        cage.classify([[0.5, np.nan]])


def test_refinement_maps():
    cage = coords.Cage(shapes.l_shape())
    ref = cage.refine(3)
    assert ref.cage.m == 4 * cage.m
    # refinement keeps the vertices and reproduces linear data: rounding (measured 0); bound 1e-14,
    # ~50 ulp of the unit values
    assert np.allclose(ref.cage.vertices[::4], cage.vertices, rtol=0, atol=1e-14)
    # the vertex map interpolates linear functions exactly, the edge map copies per-edge data
    f = cage.vertices @ [1.5, -2.0]
    assert np.allclose(ref.vertex_map @ f, ref.cage.vertices @ [1.5, -2.0], rtol=0, atol=1e-14)
    assert np.allclose(ref.edge_map @ cage.normals, ref.cage.normals, rtol=0, atol=1e-14)
    assert ref.parent_edge.tolist() == np.repeat(np.arange(cage.m), 4).tolist()
    with pytest.raises(ValueError, match="per_edge must be >= 0"):
        cage.refine(-1)


def test_boundary_points_and_centroid():
    cage = coords.Cage(shapes.square())
    pts, edge, t = cage.boundary_points(1)
    # midpoints and centroid of the unit square: exact (measured 0); bound 1e-14, ~50 ulp of the unit values
    assert len(pts) == 8 and edge[1] == 0 and t[1] == 0.5
    assert np.allclose(pts[1], [0.5, 0.0], rtol=0, atol=1e-14)
    assert np.allclose(cage.centroid, [0.5, 0.5], rtol=0, atol=1e-14)
    assert np.isclose(cage.radius, np.sqrt(0.5), rtol=0, atol=1e-14)


def test_sampling_helpers():
    cage = coords.Cage(shapes.l_shape())
    pts, edge, t = cage.edge_points([0.25, 0.5])
    # hats of binary edge parameters on the unit L: exact (measured 0); bound 1e-14, ~50 ulp of
    # the unit values
    assert pts.shape == (12, 2) and np.allclose(cage.boundary_distance(pts), 0.0, rtol=0, atol=1e-14)
    hats = cage.hat_functions(edge, t)
    assert np.allclose(hats.sum(axis=1), 1.0, rtol=0, atol=1e-14)
    assert np.allclose(hats @ cage.vertices, pts, rtol=0, atol=1e-14)
    inside = cage.sample_interior(50, seed=3)
    assert len(inside) == 50 and cage.contains(inside, boundary=False).all()
    # distance to an axis-aligned edge: exact (measured 0); bound 1e-14, ~50 ulp of the unit values
    assert np.isclose(cage.boundary_distance([[0.5, 0.25]])[0], 0.25, rtol=0, atol=1e-14)
    # the edge average of ∇(x² + y²)·n is exact for this quadratic with 2 nodes
    d = cage.normal_derivative_data(lambda p: 2 * p, nodes=2)
    mid = cage.vertices + 0.5 * cage.edges
    # 2-node Gauss rule is exact for this quadratic: rounding (measured 0); bound 1e-14, ~50 ulp
    # of the unit values
    assert np.allclose(d, 2 * np.einsum("ij,ij->i", mid, cage.normals), rtol=0, atol=1e-14)
    with pytest.raises(ValueError, match="nodes must be >= 1"):
        cage.normal_derivative_data(lambda p: p, nodes=0)


def test_subdivision_keeps_the_polygon_and_checks_its_input():
    """Cage.subdivision (the refinement behind refine and the consistent BEM's sub-edges): the
    same polygon with extra vertices on its edges; malformed edge/parameter arrays are refused."""
    cage = coords.Cage(shapes.l_shape())
    edge = np.repeat(np.arange(cage.m), 2)
    t = np.tile([0.0, 0.25], cage.m)
    fine = cage.subdivision(edge, t)
    assert fine.m == 2 * cage.m and fine.area == cage.area and fine.diameter == cage.diameter
    np.testing.assert_array_equal(fine.vertices[::2], cage.vertices)
    # quarter points of integer edges: exact in binary (measured 0)
    np.testing.assert_allclose(fine.vertices[1::2], cage.vertices + 0.25 * cage.edges)
    np.testing.assert_array_equal(cage.refine(1).cage.vertices, cage.subdivision(edge, np.tile([0.0, 0.5], cage.m)).vertices)
    with pytest.raises(ValueError, match=r"edge and t must be 1-D of the same length"):
        cage.subdivision(edge, t[:-1])
    with pytest.raises(ValueError, match=r"edge must be non-decreasing and contain every edge 0..5"):
        cage.subdivision(edge[2:], t[2:])
    with pytest.raises(ValueError, match=r"t must be in \[0, 1\), 0 at the first point of each edge"):
        cage.subdivision(edge, np.tile([0.0, 1.0], cage.m))
    with pytest.raises(ValueError, match=r"t must be in \[0, 1\), 0 at the first point"):
        cage.subdivision(edge, np.tile([0.1, 0.5], cage.m))
