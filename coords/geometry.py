"""Polygon predicates and sampling helpers shared by the cage, the file readers and the schemes.

Plain functions of vertex arrays (no :class:`~coords.cage.Cage` needed), so that they also apply
to polygons that are not (yet) validated cages, e.g. the loops of a drawing.  The conventions
are those of :mod:`coords.cage`: edge ``j`` runs from ``v_j`` to ``v_{j+1}`` (indices mod m).
"""

from __future__ import annotations

import numba
import numpy as np
import shapely

#: Classification codes returned by :meth:`coords.cage.Cage.classify` and :func:`classify`.
OUTSIDE, INSIDE, ON_EDGE, ON_VERTEX = -1, 0, 1, 2

#: Number of components of a value, its gradient and Hessian together, by derivative order:
#: 1 (value), 3 (+ ∂x, ∂y), 6 (+ ∂xx, ∂xy, ∂yy).  Kernels store the components in this order.
N_COMPONENTS = (1, 3, 6)

# Two non-adjacent edges closer than this (relative to the diameter) make the polygon
# self-touching.
TOUCH_REL = 1e-12


# ---------------------------------------------------------------------- measures
def signed_area(vertices) -> float:
    """Shoelace area ``½ Σ_j (x_j y_{j+1} - x_{j+1} y_j)`` of a closed polygon.

    Parameters
    ----------
    vertices : (m, 2) array_like of float
        Polygon vertices in order, without a closing vertex.

    Returns
    -------
    float
        Positive for counter-clockwise vertex order, negative for clockwise.
    """
    v = np.asarray(vertices, dtype=float)
    w = np.roll(v, -1, axis=0)
    return 0.5 * float(np.sum(v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]))


def area_centroid(vertices, area: float | None = None) -> np.ndarray:
    """(2,) float: area centroid ``Σ_j (v_j + v_{j+1}) c_j / (6 A)`` of a closed polygon, with
    ``c_j = x_j y_{j+1} - x_{j+1} y_j`` and A its :func:`signed_area` (either orientation).

    ``area`` may pass A when it is known (a refined cage keeps its parent's, which differs
    from its own shoelace sum in the last bits).
    """
    v = np.asarray(vertices, dtype=float)
    w = np.roll(v, -1, axis=0)
    cross = v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]
    return (v + w).T @ cross / (6.0 * (signed_area(v) if area is None else area))


def triangle_doubled_areas(points, triangles) -> np.ndarray:
    """Twice the signed area of every triangle of a mesh.

    Parameters
    ----------
    points : (n, 2) float
        Mesh vertices.
    triangles : (T, 3) int
        Vertex indices of each triangle.

    Returns
    -------
    (T,) float
        ``cross(b - a, c - a)`` for the corners a, b, c: positive for counter-clockwise
        triangles, negative for clockwise (e.g. turned over by a map) ones.
    """
    a, b, c = (points[triangles[:, k]] for k in range(3))
    return (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]


def canonical_order(vertices) -> np.ndarray:
    """(m, 2) the polygon counter-clockwise, starting at the vertex with the smallest x (then y).

    The vertex numbers then depend only on the outline, not on where a traversal started or
    which way it ran.
    """
    v = np.asarray(vertices, dtype=float)
    if signed_area(v) < 0:
        v = v[::-1]
    start = int(np.lexsort((v[:, 1], v[:, 0]))[0])
    return np.ascontiguousarray(np.roll(v, -start, axis=0))


# ---------------------------------------------------------------------- sampling
def edge_points(vertices, edges, ts):
    """Points at the parameters ``ts`` along every edge.

    Parameters
    ----------
    vertices, edges : (m, 2) float
        Vertices ``v_j`` and edge vectors ``e_j = v_{j+1} - v_j``.
    ts : (K,) array_like of float
        Parameters along an edge (0 at its start vertex, 1 at its end).

    Returns
    -------
    points : (m K, 2) float
        ``v_j + t e_j``, edge by edge.
    edge : (m K,) int
    t : (m K,) float
    """
    ts = np.asarray(ts, dtype=float).ravel()
    m = len(vertices)
    t = np.tile(ts, m)
    edge = np.repeat(np.arange(m), len(ts))
    return vertices[edge] + t[:, None] * edges[edge], edge, t


def hat_functions(m: int, edge, t) -> np.ndarray:
    """Piecewise-linear boundary hat functions at boundary points.

    Parameters
    ----------
    m : int
        Number of polygon vertices.
    edge : (K,) array_like of int
        Edge of each point (a point on vertex j: edge j, ``t = 0``).
    t : (K,) array_like of float
        Parameter along the edge, in [0, 1).

    Returns
    -------
    (K, m) float
        ``ℓ_j = 1 - t`` at the start vertex of the edge, ``t`` at its end, 0 elsewhere.
    """
    edge = np.asarray(edge)
    t = np.asarray(t, dtype=float)
    hats = np.zeros((len(edge), m))
    rows = np.arange(len(edge))
    hats[rows, edge] += 1.0 - t
    hats[rows, (edge + 1) % m] += t
    return hats


# ---------------------------------------------------------------------- predicates
def points_in_polygon(points, vertices) -> np.ndarray:
    """(N,) bool: even-odd test of points against a polygon.

    Parameters
    ----------
    points : (N, 2) float
    vertices : (m, 2) float
        Any closed polygon (it need not be simple or validated).

    Returns
    -------
    (N,) bool
        True inside.  Points on the boundary get either answer (use
        :meth:`coords.cage.Cage.classify` for a tolerance-aware boundary test).
    """
    p = np.ascontiguousarray(points, dtype=float)
    v = np.ascontiguousarray(vertices, dtype=float)
    return _even_odd(p, v)


@numba.njit(cache=True, inline="always")
def _ray_crosses(px, py, ax, ay, bx, by):
    """Whether the ray from (px, py) towards +x crosses the segment a-b (half-open in y)."""
    if (ay > py) != (by > py):
        return px < ax + (py - ay) * (bx - ax) / (by - ay)
    return False


@numba.njit(parallel=True, cache=True)
def _even_odd(p, v):
    n_pts, m = p.shape[0], v.shape[0]
    inside = np.zeros(n_pts, np.bool_)
    for q in numba.prange(n_pts):
        odd = False
        for j in range(m):
            k = (j + 1) % m
            if _ray_crosses(p[q, 0], p[q, 1], v[j, 0], v[j, 1], v[k, 0], v[k, 1]):
                odd = not odd
        inside[q] = odd
    return inside


@numba.njit(parallel=True, cache=True)
def classify(p, v, tangents, normals, lengths, tol):
    """Locate points relative to a polygon (the kernel of :meth:`coords.cage.Cage.classify`).

    Parameters
    ----------
    p : (N, 2) float
    v, tangents, normals : (m, 2) float
        Vertices, unit edge tangents and inward unit normals.
    lengths : (m,) float
        Edge lengths.
    tol : float
        Distance below which a point lies on the boundary.

    Returns
    -------
    code : (N,) int8
        ``OUTSIDE``, ``INSIDE``, ``ON_EDGE`` or ``ON_VERTEX``.
    index : (N,) int64
        Edge (``ON_EDGE``) or vertex (``ON_VERTEX``) index, -1 otherwise.
    t : (N,) float
        Parameter along the edge for ``ON_EDGE`` points, 0 otherwise.
    """
    n_pts, m = p.shape[0], v.shape[0]
    code = np.empty(n_pts, np.int8)
    index = np.full(n_pts, -1, np.int64)
    tpar = np.zeros(n_pts)
    for q in numba.prange(n_pts):
        px, py = p[q, 0], p[q, 1]
        inside = False
        found = False
        for j in range(m):
            ax, ay = v[j, 0], v[j, 1]
            bx, by = v[(j + 1) % m, 0], v[(j + 1) % m, 1]
            dx, dy = px - ax, py - ay
            x = dx * tangents[j, 0] + dy * tangents[j, 1]
            y = dx * normals[j, 0] + dy * normals[j, 1]
            c = lengths[j]
            if abs(y) <= tol and x >= -tol and x <= c + tol:
                found = True
                if x <= tol:
                    code[q], index[q] = ON_VERTEX, j
                elif x >= c - tol:
                    code[q], index[q] = ON_VERTEX, (j + 1) % m
                else:
                    code[q], index[q], tpar[q] = ON_EDGE, j, x / c
                break
            if _ray_crosses(px, py, ax, ay, bx, by):
                inside = not inside
        if not found:
            code[q] = INSIDE if inside else OUTSIDE
    return code, index, tpar


def _first_row_error(points, selected, head: str, advice: str, rows: str = "row") -> ValueError:
    """``head`` (formatted with ``n``, how many points are selected), the first selected point
    (its row and value) and ``advice``."""
    hits = np.flatnonzero(selected)
    first = int(hits[0])
    return ValueError(f"{head.format(n=len(hits))} (first: {rows} {first}, "
                      f"{np.asarray(points)[first].tolist()}); {advice}")


def outside_points_error(points, outside, advice: str) -> ValueError:
    """The error for points outside the cage, naming how many, the first one and what to do.

    Parameters
    ----------
    points : (N, 2) float
    outside : (N,) bool
        Which points lie outside (at least one).
    advice : str
        What the caller can do instead (ends the message).

    Returns
    -------
    ValueError
        To be raised by the caller.
    """
    return _first_row_error(points, outside, f"{{n}} of {len(points)} points lie outside the cage",
                            advice)


def vertex_derivatives_error(points, on_vertex, vertices: str, advice: str, *, note: str = "",
                             rows: str = "row") -> ValueError:
    """The error for derivatives requested at points on a vertex, where their limits depend on
    the direction of approach, naming how many, the first one and what to do.

    Parameters
    ----------
    points, on_vertex, advice
        As ``points``, ``outside`` and ``advice`` of :func:`outside_points_error`.
    vertices : str
        Which vertices ("cage vertices").
    note : str
        Appended inside the parenthesis (where to find the vertices).
    rows : str
        What the row numbers index ("row", "chunk row").

    Returns
    -------
    ValueError
    """
    return _first_row_error(points, on_vertex, f"derivatives are not defined at {vertices} (their "
                            f"limits depend on the direction of approach{note}); {{n}} point(s) "
                            f"lie on one", advice, rows)


def _cross(u, w):
    return u[..., 0] * w[..., 1] - u[..., 1] * w[..., 0]


def segments_cross(a, b, c, d):
    """(...) bool: segments [a, b] and [c, d] (end points (..., 2), broadcast) cross properly,
    at one point interior to both; False for touching, collinear or disjoint segments."""
    o1, o2 = _cross(b - a, c - a), _cross(b - a, d - a)
    o3, o4 = _cross(d - c, a - c), _cross(d - c, b - c)
    return (o1 * o2 < 0) & (o3 * o4 < 0)


def point_segment_distance(p, s0, s1):
    """(...) distance from points p to segments [s0, s1] (all (..., 2), broadcast); a segment
    of length 0 is its end point."""
    e = s1 - s0
    t = np.clip(np.sum((p - s0) * e, axis=-1) / np.maximum(np.sum(e * e, axis=-1), 1e-300),
                0.0, 1.0)
    return np.linalg.norm(p - (s0 + t[..., None] * e), axis=-1)


def segment_distance(a, b, c, d):
    """Distance between segments [a, b] and [c, d]: 0 where they cross, else attained at an
    end point of one of them.

    Parameters
    ----------
    a, b, c, d : (..., 2) float
        End points; the leading axes broadcast.

    Returns
    -------
    (...) float
    """
    dist = np.minimum.reduce([point_segment_distance(c, a, b), point_segment_distance(d, a, b),
                              point_segment_distance(a, c, d), point_segment_distance(b, c, d)])
    return np.where(segments_cross(a, b, c, d), 0.0, dist)


def check_simple(v, edges, lengths, diameter) -> None:
    """Raise ValueError if the polygon folds back on itself, self-intersects or self-touches.

    Parameters
    ----------
    v, edges : (m, 2) float
        Vertices and edge vectors.
    lengths : (m,) float
        Edge lengths.
    diameter : float
        Size of the polygon; edges closer than ``TOUCH_REL * diameter`` touch.
    """
    m = len(v)
    e_prev = np.roll(edges, 1, axis=0)
    cross = e_prev[:, 0] * edges[:, 1] - e_prev[:, 1] * edges[:, 0]
    dot = np.einsum("ij,ij->i", e_prev, edges)
    fold = np.flatnonzero((np.abs(cross) <= TOUCH_REL * np.roll(lengths, 1) * lengths) & (dot < 0))
    if fold.size:
        k = int(fold[0])
        raise ValueError(
            f"vertices: the polygon folds back on itself at vertex {k} "
            f"(edges {(k - 1) % m} and {k} overlap)"
        )
    if m < 4:
        return
    i, j = close_edge_pairs(v, TOUCH_REL * diameter)
    if i.size:
        a, b = int(i[0]), int(j[0])
        dist = segment_distance(v[a], v[(a + 1) % m], v[b], v[(b + 1) % m])
        raise ValueError(
            f"vertices: the polygon is not simple: edges {a} and {b} intersect or touch "
            f"(distance {dist:.3g})"
        )


def close_edge_pairs(v, tol):
    """Non-adjacent edge pairs (i < j) of the closed polygon v (m, 2) at distance <= tol,
    sorted by i then j, as two (k,) int arrays.

    Candidates come from shapely's R-tree (O(m log m) instead of all m²/2 pairs); each is then
    confirmed by :func:`segment_distance`, so the
    verdict does not depend on GEOS's own distance rounding.
    """
    m = len(v)
    ends = np.roll(v, -1, axis=0)
    edges = shapely.linestrings(np.stack([v, ends], axis=1))
    # a margin on the query so that GEOS's rounding cannot drop a pair at distance ~tol
    margin = tol + 1e-9 * max(float(np.ptp(v, axis=0).max()), 1e-300)
    i, j = shapely.STRtree(edges).query(edges, predicate="dwithin", distance=margin)
    keep = (j >= i + 2) & ~((i == 0) & (j == m - 1))  # each pair once, adjacent edges out
    i, j = i[keep], j[keep]
    close = segment_distance(v[i], ends[i], v[j], ends[j]) <= tol
    i, j = i[close], j[close]
    order = np.lexsort((j, i))
    return i[order], j[order]


__all__ = [
    "OUTSIDE", "INSIDE", "ON_EDGE", "ON_VERTEX", "N_COMPONENTS", "signed_area", "area_centroid",
    "triangle_doubled_areas", "canonical_order",
    "edge_points", "hat_functions", "points_in_polygon", "classify", "outside_points_error",
    "vertex_derivatives_error",
    "segments_cross", "point_segment_distance", "close_edge_pairs", "segment_distance", "check_simple",
]
