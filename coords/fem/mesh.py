"""Triangle meshes of a cage, and piecewise-linear fields on them.

:func:`triangulate` meshes a cage with Triangle (through libigl) so that every cage vertex is a
mesh vertex and every cage edge is a chain of mesh edges.  :class:`CageMesh` checks that the
mesh really tiles the cage, records the boundary data the solvers need (hat functions at the
boundary vertices, integrals of the hat basis along the cage edges) and evaluates nodal fields
at points: point location, barycentric interpolation, piecewise-constant gradients.
"""

from __future__ import annotations

import igl.triangle
import matplotlib.tri as mtri
import numpy as np
import scipy.sparse as sp

from ..cage import INSIDE, ON_EDGE, ON_VERTEX, Cage

#: Minimum angle (degrees) asked of Triangle.  Refinement is guaranteed to terminate up to
#: 20.7° and "often succeeds up to 33°" (Triangle's -q documentation); small angles between
#: cage edges cannot be removed and are left alone, so sharp cages still mesh.
MIN_ANGLE = 30
#: Graded meshes stop refining at this fraction of the global mesh size (the floor keeps the
#: smallest triangles far above rounding for every grading exponent).
MIN_SIZE_RATIO = 1e-3
#: Graded meshes put at least this many triangles across narrow parts of the cage (channels,
#: thin wedges): measured on a random 10-gon with a channel 0.05 diameters wide, ...
CELLS_ACROSS = 8
# Rounds of centroid insertion allowed for a graded mesh (measured: 2-6 on the built-in cages).
_MAX_GRADING_ROUNDS = 40
# Scratch floats for the brute-force location fallback.
_FALLBACK_FLOATS = 1 << 22


def hat_values(m: int, code: np.ndarray, index: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Piecewise-linear boundary hat functions at classified boundary points.

    Parameters
    ----------
    m : int
        Number of cage vertices.
    code, index, t : (N,) arrays from :meth:`Cage.classify`; rows that are neither ``ON_EDGE``
        nor ``ON_VERTEX`` get zero rows.

    Returns
    -------
    (N, m) float
        ``1 - t`` and ``t`` at the two ends of edge ``index`` (``ON_EDGE``), ``e_index``
        (``ON_VERTEX``), exactly.
    """
    hats = np.zeros((len(code), m))
    rows = np.flatnonzero(code == ON_EDGE)
    hats[rows, index[rows]] = 1.0 - t[rows]
    hats[rows, (index[rows] + 1) % m] = t[rows]
    rows = np.flatnonzero(code == ON_VERTEX)
    hats[rows, index[rows]] = 1.0
    return hats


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

    ``A(x) = min(max_area · min(1, max(r_v, ρ_v) / R_v)^(2 μ), A_w(x))`` minimised over the
    cage vertices v, with r_v = |x - v|, R_v from :func:`grading_radii`, μ = ``grading``, so the
    mesh size (∝ √A) is ``h·(r/R)^μ`` near a vertex.  The floor ρ_v = R_v·MIN_SIZE_RATIO^(1/μ)
    stops the refinement at sizes ``MIN_SIZE_RATIO·h``.  ``A_w`` is the area of an equilateral
    triangle of side ``w(x) / CELLS_ACROSS``, w(x) the local width (:func:`local_widths`), so
    that narrow parts of the cage get CELLS_ACROSS triangles across whatever ``max_area`` is.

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
    radii = grading_radii(cage)
    floor = MIN_SIZE_RATIO ** (1.0 / grading)
    for v, radius in zip(cage.vertices, radii):
        r = np.hypot(points[:, 0] - v[0], points[:, 1] - v[1]) / radius
        np.minimum(ratio, np.clip(r, floor, 1.0), out=ratio)
    width_area = np.sqrt(3.0) / 4.0 * (local_widths(cage, points) / CELLS_ACROSS) ** 2
    return np.minimum(max_area * ratio ** (2.0 * grading), width_area)


def local_widths(cage: Cage, points) -> np.ndarray:
    """(N,) width of the cage across each point: distance to the nearest edge plus distance to
    the nearest edge facing it (inward normals more than 120° apart).

    In a channel between two nearly parallel edges this is the channel's width, in a wedge of
    angle < 60° the wedge's width at the point; where no edge faces the nearest one it is
    infinite (the vertex grading takes care of corners).
    """
    p = np.asarray(points, dtype=float)
    v, e, c = cage.vertices, cage.edges, cage.edge_lengths
    dist = np.empty((len(p), cage.m))
    for j in range(cage.m):  # m x N work, no (N, m, 2) temporaries
        t = np.clip(((p - v[j]) @ e[j]) / c[j] ** 2, 0.0, 1.0)
        dist[:, j] = np.hypot(*(p - v[j] - t[:, None] * e[j]).T)
    nearest = dist.argmin(axis=1)
    facing = (cage.normals @ cage.normals.T) < -0.5  # (m, m)
    other = np.where(facing[nearest], dist, np.inf).min(axis=1)
    return dist[np.arange(len(p)), nearest] + other


def _boundary_chain(cage: Cage, max_area: float, grading: float) -> np.ndarray:
    """(nb, 2) points along the boundary, in order from vertex 0, spaced like the target size.

    The spacing follows the edge length ``√(4A/√3)`` of an equilateral triangle of the target
    area A: the number of points on an edge is the integral of 1/size along it (trapezoidal
    rule on a grid that is geometric towards both ends, where the size varies fastest).
    """
    pieces = []
    for j in range(cage.m):
        a, e, c = cage.vertices[j], cage.edges[j], cage.edge_lengths[j]
        ends = np.geomspace(1e-9, 0.5, 200)
        s = np.unique(np.concatenate([[0.0, 1.0], ends, 1.0 - ends, np.linspace(0.0, 1.0, 201)]))
        size = np.sqrt(4.0 / np.sqrt(3.0) * target_areas(cage, a + s[:, None] * e, max_area, grading))
        density = c / size
        cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(s))])
        n = max(1, int(np.ceil(cumulative[-1])))
        t = np.interp(np.arange(n) * (cumulative[-1] / n), cumulative, s)
        pieces.append(a + t[:, None] * e)
    return np.vstack(pieces)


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
    # p: triangulate the polygon (segments), q: minimum angle, a: area bound written as a plain
    # decimal (Triangle misreads "1e-05"), Q: quiet.
    flags = f"pq{MIN_ANGLE}a{np.format_float_positional(max_area, trim='-')}Q"
    points = cage.vertices if grading == 0 else _boundary_chain(cage, max_area, grading)
    for _ in range(_MAX_GRADING_ROUNDS):
        vertices, triangles = _triangle(cage, points, flags, context)
        if grading == 0:
            return CageMesh(cage, vertices, triangles, context)
        corners = vertices[triangles]
        e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
        areas = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
        centroids = corners.mean(axis=1)
        large = areas > target_areas(cage, centroids, max_area, grading)
        if not large.any():
            return CageMesh(cage, vertices, triangles, context)
        points = np.vstack([vertices, centroids[large]])
    raise RuntimeError(
        f"{context}: graded meshing did not finish in {_MAX_GRADING_ROUNDS} rounds "
        f"({large.sum()} of {len(triangles)} triangles still above their target area)"
    )


def _triangle(cage: Cage, points: np.ndarray, flags: str, context: str):
    """Triangle on ``points``: those on the boundary, in boundary order, are joined as segments.

    Returns ``(vertices (n, 2), triangles (f, 3))``.  The boundary points of a previous round
    (Triangle splits encroached segments) are recovered by classifying all points against the
    cage and sorting them by edge index + parameter along the edge.
    """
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


def checked_call(context: str, what: str, function, *args, **kwargs):
    """Call a libigl or solver function; re-raise its failure as a RuntimeError naming ``context``."""
    try:
        return function(*args, **kwargs)
    except Exception as exc:  # libigl raises RuntimeError/ValueError/TypeError, SuperLU RuntimeError
        raise RuntimeError(f"{context}: {what} failed: {exc}") from exc


class CageMesh:
    """A triangle mesh tiling a cage, with its boundary data.

    Parameters
    ----------
    cage : Cage
    vertices : (n, 2) array_like of float
    triangles : (f, 3) array_like of int
        Counter-clockwise vertex indices.
    context : str
        Names the scheme and its parameters in error messages.

    Attributes
    ----------
    cage : Cage
    vertices : (n, 2) float
    triangles : (f, 3) int64
    boundary : (nb,) int64
        Mesh vertices on the cage boundary.
    interior : (n - nb,) int64
        The other mesh vertices.
    boundary_hats : (nb, m) float
        Hat functions of the cage at the boundary vertices (exact: from :meth:`Cage.classify`).
    edge_integrals : (n, m) scipy.sparse.csr_matrix
        ``∫_{edge j} φ_i ds`` for the piecewise-linear basis function φ_i of mesh vertex i.

    Raises
    ------
    ValueError
        If ``triangles`` is not an (f, 3) array of vertex indices.
    RuntimeError
        If the mesh does not tile the cage: a triangle with non-positive area, areas not adding
        up to the cage area, a mesh boundary edge off the cage boundary, or a cage vertex that
        is not exactly one mesh vertex.
    """

    def __init__(self, cage: Cage, vertices, triangles, context: str):
        V = np.ascontiguousarray(vertices, dtype=np.float64)
        F = np.ascontiguousarray(triangles, dtype=np.int64)
        if V.ndim != 2 or V.shape[1] != 2:
            raise ValueError(f"{context}: mesh vertices must have shape (n, 2), got {V.shape}")
        if F.ndim != 2 or F.shape[1] != 3 or len(F) == 0 or F.min() < 0 or F.max() >= len(V):
            raise ValueError(
                f"{context}: mesh triangles must be a non-empty (f, 3) array of indices into the "
                f"{len(V)} vertices, got shape {F.shape}"
            )
        m = cage.m
        e1, e2 = V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]
        det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]  # twice the signed areas
        if det.min() <= 0 or abs(0.5 * det.sum() - cage.area) > 1e-9 * cage.area:
            raise RuntimeError(
                f"{context}: meshing failed: the triangles do not tile the cage (smallest "
                f"signed area {0.5 * det.min():.3g}, total {0.5 * det.sum():.12g}, cage area "
                f"{cage.area:.12g})"
            )
        segments, segment_triangles = _boundary_edges(F)
        mid_code, edge, _ = cage.classify(0.5 * (V[segments[:, 0]] + V[segments[:, 1]]))
        code, index, t = cage.classify(V)
        bad = np.flatnonzero(mid_code != ON_EDGE)
        if bad.size:
            raise RuntimeError(
                f"{context}: meshing failed: {bad.size} mesh boundary edge(s) are not on the cage "
                f"boundary (first: vertices {segments[bad[0]].tolist()})"
            )
        at_vertex = np.bincount(index[code == ON_VERTEX], minlength=m)
        if not (at_vertex == 1).all():
            k = int(np.flatnonzero(at_vertex != 1)[0])
            raise RuntimeError(
                f"{context}: meshing failed: cage vertex {k} is {at_vertex[k]} mesh vertices "
                f"(expected exactly 1)"
            )
        self.cage = cage
        self.vertices = V
        self.triangles = F
        on_boundary = code != INSIDE
        self.boundary = np.flatnonzero(on_boundary)
        self.interior = np.flatnonzero(~on_boundary)
        self.boundary_hats = hat_values(m, code[on_boundary], index[on_boundary], t[on_boundary])
        lengths = np.linalg.norm(V[segments[:, 1]] - V[segments[:, 0]], axis=1)
        self.edge_integrals = sp.csr_matrix(
            (np.repeat(0.5 * lengths, 2), (segments.ravel(), np.repeat(edge, 2))), shape=(len(V), m)
        )
        # Boundary segments sorted along the boundary by edge + parameter of their first end, to
        # find the triangle under an ON_EDGE point by bisection.
        ends = np.einsum("skd,sd->sk", V[segments] - cage.vertices[edge][:, None],
                         cage.edges[edge]) / cage.edge_lengths[edge, None] ** 2
        keys = edge + ends.min(axis=1)
        order = np.argsort(keys)
        self._segment_keys = keys[order]
        self._segment_edges = edge[order]
        self._segment_triangles = segment_triangles[order]
        # Barycentric coordinates are λ = (1, 0, 0) + G (p - a) in triangle (a, b, c); the rows of
        # G (f, 3, 2) are the constant gradients of the three basis functions.
        inv_det = 1.0 / det
        g1 = np.column_stack([e2[:, 1], -e2[:, 0]]) * inv_det[:, None]
        g2 = np.column_stack([-e1[:, 1], e1[:, 0]]) * inv_det[:, None]
        self._grads = np.stack([-g1 - g2, g1, g2], axis=1)
        self._finder = mtri.TrapezoidMapTriFinder(mtri.Triangulation(V[:, 0], V[:, 1], F))

    @property
    def n(self) -> int:
        """Number of mesh vertices."""
        return len(self.vertices)

    def __repr__(self) -> str:
        return f"CageMesh({self.n} vertices, {len(self.triangles)} triangles, {len(self.boundary)} on the boundary)"

    # ------------------------------------------------------------------ point location
    def locate(self, points, code, index, t) -> np.ndarray:
        """Triangle under each classified point.

        Parameters
        ----------
        points : (N, 2) float
        code, index, t : (N,) arrays from :meth:`Cage.classify` (never ``OUTSIDE``)

        Returns
        -------
        (N,) int64
            A triangle containing the point (one of them for points on mesh edges or vertices),
            for ``ON_EDGE`` points the triangle on that stretch of the edge, -1 for ``ON_VERTEX``.
        """
        tri = np.full(len(points), -1, dtype=np.int64)
        inside = np.flatnonzero(code == INSIDE)
        if inside.size:
            tri[inside] = self._finder(points[inside, 0], points[inside, 1])
            missed = inside[tri[inside] < 0]
            if missed.size:  # within rounding of the mesh boundary: not seen in practice
                tri[missed] = self._best_triangle(points[missed])
        on_edge = np.flatnonzero(code == ON_EDGE)
        if on_edge.size:  # the last segment of the edge starting at or before the parameter
            j = index[on_edge]
            k = np.searchsorted(self._segment_keys, j + t[on_edge], side="right") - 1
            # j + t rounds for large j: keep k among the segments of edge j
            k = np.clip(k, np.searchsorted(self._segment_edges, j, side="left"),
                        np.searchsorted(self._segment_edges, j, side="right") - 1)
            tri[on_edge] = self._segment_triangles[k]
        return tri

    def _best_triangle(self, points) -> np.ndarray:
        """Triangle maximising the smallest barycentric coordinate (brute force, chunked)."""
        out = np.empty(len(points), dtype=np.int64)
        f = len(self.triangles)
        step = max(1, _FALLBACK_FLOATS // (3 * f))
        for start in range(0, len(points), step):
            p = points[start:start + step]
            d = p[:, None, :] - self.vertices[self.triangles[:, 0]][None]
            lam = np.einsum("fkd,nfd->nfk", self._grads, d)
            lam[..., 0] += 1.0
            out[start:start + step] = np.argmax(lam.min(axis=2), axis=1)
        return out

    # ------------------------------------------------------------------ interpolation
    def barycentric(self, points, tri) -> np.ndarray:
        """(N, 3) barycentric coordinates of ``points`` (N, 2) in triangles ``tri`` (N,)."""
        lam = np.einsum("nkd,nd->nk", self._grads[tri], points - self.vertices[self.triangles[tri, 0]])
        lam[:, 0] += 1.0
        return lam

    def interpolate(self, nodal, points, tri, derivatives: int):
        """Piecewise-linear interpolant of nodal values, and its piecewise-constant gradient.

        Parameters
        ----------
        nodal : (n, m) float
            Values at the mesh vertices.
        points : (N, 2) float
        tri : (N,) int
            From :meth:`locate`; rows with -1 get zeros (the caller fills them).
        derivatives : {0, 1}

        Returns
        -------
        values : (N, m) float
        gradients : (N, m, 2) float, or None for ``derivatives=0``
        """
        found = tri >= 0
        safe = np.where(found, tri, 0)
        corners = nodal[self.triangles[safe]]  # (N, 3, m)
        values = np.einsum("nk,nkm->nm", self.barycentric(points, safe), corners)
        values[~found] = 0.0
        if derivatives < 1:
            return values, None
        grads = np.einsum("nkd,nkm->nmd", self._grads[safe], corners)
        grads[~found] = 0.0
        return values, grads


def _boundary_edges(F: np.ndarray):
    """Edges used by exactly one triangle, as (k, 2) vertex pairs, and those triangles (k,)."""
    edges = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    owner = np.tile(np.arange(len(F)), 3)
    lo, hi = edges.min(axis=1), edges.max(axis=1)
    _, first, counts = np.unique(lo * (F.max() + 1) + hi, return_index=True, return_counts=True)
    once = first[counts == 1]
    return edges[once], owner[once]
