"""The Triangle driver: quality triangulations of a cage (through libigl's ``igl.triangle``),
graded toward its vertices when asked (:func:`triangulate`)."""

from __future__ import annotations

import igl.triangle
import numpy as np

from ..cage import INSIDE, ON_EDGE, Cage
from .linalg import checked_call
from .mesh import CageMesh
from .sizing import boundary_chain, target_areas

#: Minimum angle (degrees) asked of Triangle.  Refinement is guaranteed to terminate up to
#: 20.7° and "often succeeds up to 33°" (Triangle's -q documentation); small angles between
#: cage edges cannot be removed and are left alone, so sharp cages still mesh.
MIN_ANGLE = 30
# Rounds of centroid insertion allowed for a graded mesh (measured: 2-5 Triangle calls on the
# built-in cages and random 10- and 40-gons at area/2000 and area/8000).
_MAX_GRADING_ROUNDS = 40


def triangle_flags(max_area: float) -> str:
    """Triangle's switches: p (the polygon's segments), q (``MIN_ANGLE``), a (the area bound,
    written as a plain decimal: Triangle misreads "1e-05"), Q (quiet)."""
    return f"pq{MIN_ANGLE}a{np.format_float_positional(max_area, trim='-')}Q"


def triangulate(cage: Cage, max_area: float, context: str, grading: float = 0.0) -> "CageMesh":
    """Quality triangulation of a cage, optionally graded toward its vertices.

    Cage edges are constrained segments; Triangle (``igl.triangle.triangulate``, 30° minimum
    angle, area bound ``max_area``) meshes the polygon.  With ``grading`` μ > 0 the mesh size
    follows ``h·(r/R)^μ`` near every cage vertex (:func:`target_areas`): libigl's Triangle
    wrapper takes no per-triangle area bounds, so the boundary is first subdivided to the target
    size, then rounds of "insert the centroid of every triangle larger than its target and
    re-triangulate all points" run until no triangle is too large (Triangle keeps the quality
    bound in every round, and the constrained Delaunay property that makes the harmonic
    coordinates non-negative).

    Parameters
    ----------
    cage : Cage
    max_area : float
        Absolute bound on the triangle areas (Triangle's ``a`` switch).
    context : str
        Names the scheme and its parameters in error messages.
    grading : float
        Grading exponent μ in [0, 1); 0: no grading (one Triangle call on the cage itself).

    Returns
    -------
    CageMesh

    Raises
    ------
    RuntimeError
        If Triangle fails, the grading rounds do not finish, or the mesh does not tile the cage.
    """
    # 12 significant digits: the shoelace area of a relabelled cage differs in the last bit,
    # and a different bound makes a different mesh
    max_area = float(f"{max_area:.12g}")
    # mesh the counter-clockwise vertex order whatever the caller's, so that both orientations
    # get the same mesh (Triangle's output depends on the order of its input points); graded
    # meshes also start from the lexicographically smallest vertex, so that relabelling the
    # vertices cyclically does not change them (the rounds amplify any difference)
    ccw = cage if cage.is_ccw else Cage(cage.vertices[::-1])
    if grading > 0:
        first = int(np.lexsort((ccw.vertices[:, 1], ccw.vertices[:, 0]))[0])
        ccw = Cage(np.roll(ccw.vertices, -first, axis=0))
    points = ccw.vertices if grading == 0 else boundary_chain(ccw, max_area, grading)
    for _ in range(_MAX_GRADING_ROUNDS):
        vertices, triangles = triangulate_points(ccw, points, max_area, context)
        if grading == 0:
            return CageMesh(cage, vertices, triangles, context)
        corners = vertices[triangles]
        e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
        areas = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
        centroids = corners.mean(axis=1)
        large = areas > target_areas(ccw, centroids, max_area, grading)
        if not large.any():
            return CageMesh(cage, vertices, triangles, context)
        points = np.vstack([vertices, centroids[large]])
    raise RuntimeError(
        f"{context}: graded meshing did not finish in {_MAX_GRADING_ROUNDS} rounds "
        f"({large.sum()} of {len(triangles)} triangles still above their target area)"
    )


def triangulate_points(cage: Cage, points: np.ndarray, max_area: float, context: str):
    """Triangle on ``points`` inside or on ``cage``: those on the boundary, in boundary order,
    are joined as segments; the others are input vertices that every mesh keeps.

    Parameters
    ----------
    cage : Cage
        Counter-clockwise (Triangle's output depends on the order of its input points).
    points : (k, 2) float
        The cage vertices among them; points on the boundary are recovered in order by
        classifying all points against the cage and sorting them by edge index + parameter
        along the edge (Triangle splits encroached segments, so a previous round's mesh
        vertices are valid input).
    max_area : float
        Absolute area bound (:func:`triangle_flags`).
    context : str
        Names the caller in error messages.

    Returns
    -------
    vertices : (n, 2) float
    triangles : (f, 3) int
        Counter-clockwise.

    Raises
    ------
    RuntimeError
        If Triangle fails.
    """
    flags = triangle_flags(max_area)
    code, index, t = cage.classify(points)
    on_boundary = code != INSIDE
    key = index[on_boundary] + np.where(code[on_boundary] == ON_EDGE, t[on_boundary], 0.0)
    boundary = points[on_boundary][np.argsort(key, kind="stable")]
    interior = points[code == INSIDE]
    nb = len(boundary)
    segments = np.column_stack([np.arange(nb), (np.arange(nb) + 1) % nb]).astype(np.int64)
    vertices, triangles, *_ = checked_call(
        context, f"libigl triangle.triangulate (flags {flags!r})", igl.triangle.triangulate,
        np.ascontiguousarray(np.vstack([boundary, interior])), segments, flags=flags,
    )
    return vertices, triangles
