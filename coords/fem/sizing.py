"""Mesh sizes of the graded meshes: the target triangle area at every point of a cage.

The size is ``h·(r/R)^μ`` near each cage vertex (``grading`` μ, the vertex's graded radius R),
grows back to h beyond it, and shrinks across narrow parts of the cage (:func:`target_areas`);
:func:`boundary_chain` spaces the boundary points to match.  :func:`coords.fem.triangulate`
refines a Triangle mesh until every triangle is below its target.
"""

from __future__ import annotations

import numba
import numpy as np

from ..cage import Cage

#: Graded meshes stop refining at this fraction of the global mesh size (keeps the smallest
#: triangles far above rounding for every grading exponent).
MIN_SIZE_RATIO = 1e-3
#: Beyond the graded zone of a vertex (r > R_v) the size grows linearly, h·r/L, up to h at
#: r = L = GRADING_LENGTH · diameter; across a part of the cage narrower than L (width w) the
#: size is h·w/L.
GRADING_LENGTH = 0.1
#: The geometric growth around a vertex ends at GRADING_REACH times its graded radius (or L):
#: with L alone, the 100 short edges of ``shapes.flower`` made 73 000 triangles instead of 9 000.
GRADING_REACH = 2.5


def grading_radii(cage: Cage) -> np.ndarray:
    """(m,) radius of the graded zone around each cage vertex: half its shorter adjacent edge.

    Tied to the adjacent edges rather than to the diameter so that the zones of neighbouring
    vertices overlap little and a cage with many short edges (``shapes.flower``) is not refined
    along its whole boundary.
    """
    c = cage.edge_lengths
    return 0.5 * np.minimum(c, np.roll(c, 1))


def target_areas(cage: Cage, points, max_area: float, grading: float) -> np.ndarray:
    """Triangle area the graded mesh aims at near ``points``.

    ``A(x) = max_area · s(x)²`` with the relative size s(x) = min(1, w(x)/L, min_v s_v(r_v)),
    r_v = |x - v|, L = GRADING_LENGTH · diameter, R_v = min(L, :func:`grading_radii`),
    L_v = min(L, GRADING_REACH · R_v), μ = ``grading``::

        s_v(r) = (R_v/L_v) · (r/R_v)^μ   for r < R_v   (mesh size h·(r/R)^μ near a vertex)
               = r/L_v                   for R_v <= r   (geometric growth back to h at r = L_v)

    and w(x) the local width (:func:`local_widths`), so that a channel narrower than L gets as
    many triangles across as a part of width L.  s is floored at MIN_SIZE_RATIO.

    Parameters
    ----------
    cage : Cage
    points : (N, 2) float
    max_area : float
    grading : float
        μ in [0, 1); 0 gives ``max_area`` everywhere (no width bound either).

    Returns
    -------
    (N,) float
    """
    points = np.asarray(points, dtype=float)
    ratio = np.ones(len(points))
    if grading == 0:
        return max_area * ratio
    length = GRADING_LENGTH * cage.diameter
    radii = np.minimum(grading_radii(cage), length)
    reaches = np.minimum(GRADING_REACH * radii, length)
    for v, radius, reach in zip(cage.vertices, radii, reaches):
        r = np.hypot(points[:, 0] - v[0], points[:, 1] - v[1])
        inner = (radius / reach) * (r / radius) ** grading
        np.minimum(ratio, np.where(r < radius, inner, np.minimum(r / reach, 1.0)), out=ratio)
    # narrow parts: size h·w/L, so that every channel gets as many triangles across as the
    # mesh is refined (w vanishes at the tip of a sharp wedge: the floor stops it there)
    np.minimum(ratio, local_widths(cage, points) / length, out=ratio)
    return max_area * np.maximum(ratio, MIN_SIZE_RATIO) ** 2


def local_widths(cage: Cage, points) -> np.ndarray:
    """(N,) width of the cage across each point: distance to the nearest edge plus distance to
    the nearest edge facing it (inward normals more than 120° apart).

    In a channel between two nearly parallel edges this is the channel's width, in a wedge of
    angle < 60° the wedge's width at the point; where no edge faces the nearest one it is
    infinite (the vertex grading takes care of corners).
    """
    p = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
    facing = np.ascontiguousarray((cage.normals @ cage.normals.T) < -0.5)  # (m, m)
    return _widths(p, np.ascontiguousarray(cage.vertices), np.ascontiguousarray(cage.edges), facing)


@numba.njit(parallel=True, cache=True)
def _widths(p, v, e, facing):
    # compiled: the m x N distances were 70% of the meshing time on the 100-edge flower
    n, m = p.shape[0], v.shape[0]
    out = np.empty(n)
    for q in numba.prange(n):
        dist = np.empty(m)
        best = 0
        for j in range(m):
            dx, dy = p[q, 0] - v[j, 0], p[q, 1] - v[j, 1]
            t = (dx * e[j, 0] + dy * e[j, 1]) / (e[j, 0] ** 2 + e[j, 1] ** 2)
            t = min(max(t, 0.0), 1.0)
            dist[j] = np.hypot(dx - t * e[j, 0], dy - t * e[j, 1])
            if dist[j] < dist[best]:
                best = j
        other = np.inf
        for j in range(m):
            if facing[best, j] and dist[j] < other:
                other = dist[j]
        out[q] = dist[best] + other
    return out


def boundary_chain(cage: Cage, max_area: float, grading: float) -> np.ndarray:
    """(nb, 2) points along the boundary, in order from vertex 0, spaced like the target size.

    The spacing follows the edge length ``√(4A/√3)`` of an equilateral triangle of the target
    area A: the number of points on an edge is the integral of 1/size along it (trapezoidal
    rule on a grid that is geometric towards both ends, where the size varies fastest).
    """
    ends = np.geomspace(1e-9, 0.5, 200)
    s = np.unique(np.concatenate([[0.0, 1.0], ends, 1.0 - ends, np.linspace(0.0, 1.0, 201)]))
    samples = cage.vertices[:, None, :] + s[None, :, None] * cage.edges[:, None, :]  # (m, k, 2)
    areas = target_areas(cage, samples.reshape(-1, 2), max_area, grading).reshape(cage.m, len(s))
    density = cage.edge_lengths[:, None] / np.sqrt(4.0 / np.sqrt(3.0) * areas)
    cumulative = np.concatenate([np.zeros((cage.m, 1)), np.cumsum(
        0.5 * (density[:, 1:] + density[:, :-1]) * np.diff(s), axis=1)], axis=1)
    pieces = []
    for j in range(cage.m):
        n = max(1, int(np.ceil(cumulative[j, -1])))
        t = np.interp(np.arange(n) * (cumulative[j, -1] / n), cumulative[j], s)
        pieces.append(cage.vertices[j] + t[:, None] * cage.edges[j])
    return np.vstack(pieces)
