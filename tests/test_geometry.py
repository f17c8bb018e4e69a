"""The polygon helpers of coords.geometry against independent computations."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.path import Path

import coords
from coords import geometry, shapes
from coords.fem import hat_values
from coords.shapes.random import random_simple_polygon, random_star_polygon

RNG_SEEDS = range(6)


def random_polygons():
    """Seeded general and star-shaped simple polygons of 5-30 vertices."""
    out = []
    for seed in RNG_SEEDS:
        rng = np.random.default_rng(seed)
        out.append(random_simple_polygon(rng, 5 + 5 * seed))
        out.append(random_star_polygon(rng, 5 + 5 * seed))
    return out


# ---------------------------------------------------------------------- signed area
def test_signed_area_of_known_polygons():
    rectangle = np.array([[1.0, 2.0], [4.0, 2.0], [4.0, 7.0], [1.0, 7.0]])  # 3 x 5, ccw
    assert geometry.signed_area(rectangle) == 15.0
    assert geometry.signed_area(rectangle[::-1]) == -15.0
    triangle = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 3.0]])
    assert geometry.signed_area(triangle) == 3.0
    # the unit L shape (three unit squares)
    # shoelace sum of small integers: exact but for one rounding (measured 0)
    assert geometry.signed_area(shapes.l_shape()) == pytest.approx(3.0, rel=1e-15)


def test_signed_area_of_star_polygons_equals_its_fan_triangulation_in_polar_form():
    """A polygon star-shaped around the origin is the union of the triangles (0, v_j, v_{j+1}),
    of areas ½ r_j r_{j+1} sin(θ_{j+1} - θ_j)."""
    for seed in RNG_SEEDS:
        v = random_star_polygon(np.random.default_rng(seed), 7 + 3 * seed)
        r, theta = np.hypot(v[:, 0], v[:, 1]), np.arctan2(v[:, 1], v[:, 0])
        step = np.mod(np.roll(theta, -1) - theta, 2 * np.pi)  # counter-clockwise construction
        fan = 0.5 * np.sum(r * np.roll(r, -1) * np.sin(step))
        assert fan > 0
        # shoelace vs the fan formula, two direct sums: rounding ~1e-16·n (measured rel 4.3e-16)
        assert geometry.signed_area(v) == pytest.approx(fan, rel=1e-13)
        # the shift by (3, -7) cancels digits in the shoelace products (measured rel 3.2e-15)
        assert geometry.signed_area(v[::-1] + [3.0, -7.0]) == pytest.approx(-fan, rel=1e-12)


def test_cage_area_is_the_helper():
    for v in random_polygons():
        cage = coords.Cage(v)
        assert cage.signed_area == geometry.signed_area(v)
        assert coords.Cage(v[::-1]).signed_area == geometry.signed_area(v[::-1])


# ---------------------------------------------------------------------- canonical order
def test_canonical_order_is_ccw_from_the_lowest_vertex_whatever_the_start_and_direction():
    for v in random_polygons():
        reference = geometry.canonical_order(v)
        assert geometry.signed_area(reference) > 0
        first = np.lexsort((v[:, 1], v[:, 0]))[0]
        assert np.array_equal(reference[0], v[first])
        for start in (1, len(v) // 2):
            for candidate in (np.roll(v, start, axis=0), np.roll(v[::-1], start, axis=0)):
                assert np.array_equal(geometry.canonical_order(candidate), reference)


# ---------------------------------------------------------------------- point in polygon
def test_points_in_polygon_agrees_with_matplotlib():
    rng = np.random.default_rng(11)
    for v in random_polygons():
        lo, hi = v.min(axis=0), v.max(axis=0)
        pts = rng.uniform(lo - 0.1, hi + 0.1, size=(400, 2))
        # boundary cases are arbitrary in both: keep points clearly off the boundary
        pts = pts[coords.Cage(v).boundary_distance(pts) > 1e-9]
        ours = geometry.points_in_polygon(pts, v)
        theirs = Path(v).contains_points(pts)
        assert ours.any() and not ours.all()
        assert np.array_equal(ours, theirs)
        # and with the cage's tolerance-aware classification
        code, _, _ = coords.Cage(v).classify(pts)
        assert np.array_equal(ours, code == geometry.INSIDE)


def test_points_in_polygon_is_even_odd_for_self_intersecting_polygons():
    """The centre of a pentagram is covered twice: outside by the even-odd rule."""
    k = np.arange(5)
    angles = np.pi / 2 + 4 * np.pi * k / 5
    star = np.column_stack([np.cos(angles), np.sin(angles)])
    tip_region = 0.8 * star[0]  # inside one tip, covered once
    inside = geometry.points_in_polygon(np.array([[0.0, 0.0], tip_region, [2.0, 0.0]]), star)
    assert inside.tolist() == [False, True, False]


# ---------------------------------------------------------------------- sampling
def test_edge_points_and_hat_functions_on_a_cage():
    cage = coords.Cage(shapes.star())
    ts = np.array([0.0, 0.25, 0.6])
    pts, edge, t = geometry.edge_points(cage.vertices, cage.edges, ts)
    v, w = cage.vertices[edge], cage.vertices[(edge + 1) % cage.m]
    # rounding of the same convex combination (measured 1.1e-16; the default rtol=1e-5 dominates atol)
    assert np.allclose(pts, (1 - t)[:, None] * v + t[:, None] * w, rtol=0, atol=1e-15)
    hats = geometry.hat_functions(cage.m, edge, t)
    # partition of unity and linear reproduction: Σ ℓ_j = 1, Σ ℓ_j v_j = p
    # two hats summing to one: one rounding (measured 0)
    assert np.allclose(hats.sum(axis=1), 1.0, rtol=0, atol=1e-15)
    # one rounding per product (measured 1.1e-16; the default rtol=1e-5 dominates atol here)
    assert np.allclose(hats @ cage.vertices, pts, rtol=0, atol=1e-14)
    # at most two non-zero hats per point, one at a vertex (t = 0)
    assert np.all(np.count_nonzero(hats, axis=1) == np.where(t == 0, 1, 2))
    assert np.array_equal(cage.hat_functions(edge, t), hats)


def test_fem_hat_values_are_the_helper_at_classified_points():
    cage = coords.Cage(shapes.l_shape())
    pts, edge, t = cage.boundary_points(2)
    pts = np.vstack([pts, [[0.5, 0.5]]])  # and one interior point: a zero row
    code, index, tt = cage.classify(pts)
    assert set(code[:-1].tolist()) == {geometry.ON_EDGE, geometry.ON_VERTEX}
    hats = hat_values(cage.m, code, index, tt)
    # the same hat formula at classified points: one rounding (measured 1.1e-16)
    assert np.allclose(hats[:-1], geometry.hat_functions(cage.m, edge, t), rtol=0, atol=1e-15)
    assert not hats[-1].any()


# ---------------------------------------------------------------------- classification codes
def test_classification_codes_are_the_named_constants():
    cage = coords.Cage(shapes.square())
    code, index, t = cage.classify(np.array([[0.5, 0.5], [2.0, 0.5], [0.5, 0.0], [1.0, 1.0]]))
    assert code.tolist() == [geometry.INSIDE, geometry.OUTSIDE, geometry.ON_EDGE, geometry.ON_VERTEX]
    assert index.tolist() == [-1, -1, 0, 2]
    assert t.tolist() == [0.0, 0.0, 0.5, 0.0]
    assert len(set((geometry.OUTSIDE, geometry.INSIDE, geometry.ON_EDGE, geometry.ON_VERTEX))) == 4


def test_component_counts_match_the_evaluated_derivatives():
    """N_COMPONENTS[k]: 1 value, +2 gradient, +3 distinct Hessian entries."""
    cage = coords.Cage(shapes.square())
    result = coords.make("green", cage)([[0.4, 0.3]], derivatives=2)
    counts = (1, 1 + result.grad_alpha.shape[-1],
              1 + result.grad_alpha.shape[-1] + len(np.triu_indices(2)[0]))
    assert geometry.N_COMPONENTS == counts


# ---------------------------------------------------------------------- errors
def test_outside_points_error_names_the_count_the_first_row_and_the_advice():
    pts = np.array([[0.5, 0.5], [3.0, 4.0], [5.0, 5.0]])
    error = geometry.outside_points_error(pts, np.array([False, True, True]), "do something else")
    assert isinstance(error, ValueError)
    with pytest.raises(ValueError, match=r"^2 of 3 points lie outside the cage \(first: row 1, "
                                         r"\[3\.0, 4\.0\]\); do something else$"):
        raise error


def test_area_centroid_of_known_polygons_and_under_motions():
    rectangle = np.array([[1.0, 2.0], [4.0, 2.0], [4.0, 7.0], [1.0, 7.0]])
    # mean of four exact coordinates: exact in binary (measured 0)
    assert np.allclose(geometry.area_centroid(rectangle), [2.5, 4.5], rtol=0, atol=1e-15)
    assert np.allclose(geometry.area_centroid(rectangle[::-1]), [2.5, 4.5], rtol=0, atol=1e-15)
    # the L shape: three unit squares with centres (0.5, 0.5), (1.5, 0.5), (0.5, 1.5)
    # sums of small integers and thirds: one rounding (measured 0)
    assert np.allclose(geometry.area_centroid(shapes.l_shape()), [2.5 / 3, 2.5 / 3], rtol=0, atol=1e-15)
    rot = np.array([[0.6, -0.8], [0.8, 0.6]])
    for v in random_polygons()[:4]:
        moved = 2.0 * v @ rot.T + [1.0, -3.0]
        # rotation and scaling of the centroid formula: rounding ~1e-16·scale (measured 6.7e-16)
        assert np.allclose(geometry.area_centroid(moved), 2.0 * geometry.area_centroid(v) @ rot.T
                           + [1.0, -3.0], rtol=0, atol=1e-12)


def _brute_close_pairs(v, tol):
    """All non-adjacent edge pairs i < j at segment distance <= tol, by checking every pair."""
    m = len(v)
    pairs = []
    for i in range(m):
        for j in range(i + 2, m):
            if i == 0 and j == m - 1:
                continue
            d = geometry.segment_distance(v[i], v[(i + 1) % m], v[j], v[(j + 1) % m])
            if d <= tol:
                pairs.append((i, j))
    return pairs


def test_segment_predicates_on_known_configurations():
    a, b = np.array([0.0, 0.0]), np.array([2.0, 0.0])
    cases = [  # (c, d, crosses properly, distance)
        ([1.0, -1.0], [1.0, 1.0], True, 0.0),     # an X
        ([1.0, 0.0], [1.0, 1.0], False, 0.0),     # a T: touching is not a proper crossing
        ([3.0, 0.0], [4.0, 0.0], False, 1.0),     # collinear, disjoint
        ([0.5, 0.5], [1.5, 0.5], False, 0.5),     # parallel
        ([3.0, 1.0], [4.0, 5.0], False, np.hypot(1.0, 1.0)),  # end point to end point
    ]
    for c, d, crosses, distance in cases:
        c, d = np.array(c), np.array(d)
        assert geometry.segments_cross(a, b, c, d) == crosses
        # distances of hand-picked segments on a grid: one sqrt rounding (measured 0)
        assert geometry.segment_distance(a, b, c, d) == pytest.approx(distance, abs=1e-15)
        # symmetric in the two segments
        assert geometry.segment_distance(c, d, a, b) == pytest.approx(distance, abs=1e-15)
    # a segment of length zero is its point
    # sqrt(2) from one hypot: rounding (measured 0), pytest.approx's default rel 1e-6
    assert geometry.point_segment_distance(np.array([1.0, 1.0]), a, a) == pytest.approx(np.sqrt(2))


def test_segment_distance_broadcasts_over_leading_axes():
    """(S, 1, 2) against (1, E, 2) gives the (S, E) table of pairwise distances."""
    rng = np.random.default_rng(3)
    p, q, a, b = (rng.uniform(size=(n, 2)) for n in (4, 4, 5, 5))
    table = geometry.segment_distance(p[:, None], q[:, None], a[None], b[None])
    assert table.shape == (4, 5)
    for s in range(4):
        for e in range(5):
            assert table[s, e] == geometry.segment_distance(p[s], q[s], a[e], b[e])


@pytest.mark.parametrize("seed", range(6))
def test_close_edge_pairs_are_all_pairs_within_the_tolerance(seed):
    """The R-tree search finds exactly the pairs a check of every pair finds, in (i, j) order:
    on random point sequences (usually self-intersecting) and at a tolerance that catches
    near-misses."""
    rng = np.random.default_rng(seed)
    v = rng.uniform(size=(12 + 3 * seed, 2))
    for tol in (0.0, 0.05):
        i, j = geometry.close_edge_pairs(v, tol)
        assert list(zip(i.tolist(), j.tolist())) == _brute_close_pairs(v, tol)
    # a simple polygon has none at tolerance 0
    simple = random_star_polygon(rng, 30)
    assert geometry.close_edge_pairs(simple, 0.0)[0].size == 0
