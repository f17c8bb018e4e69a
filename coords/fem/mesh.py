"""Triangle meshes of a cage, and piecewise-linear fields on them.

:func:`triangulate` meshes a cage with Triangle (through libigl) so that every cage vertex is a
mesh vertex and every cage edge is a chain of mesh edges.  :class:`CageMesh` checks that the
mesh really tiles the cage, records the boundary data the solvers need (hat functions at the
boundary vertices, integrals of the hat basis along the cage edges) and evaluates nodal fields
at points: point location, barycentric interpolation, piecewise-constant gradients.
"""

from __future__ import annotations

import igl.triangle
import numba
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.spatial import cKDTree

from ..cage import INSIDE, ON_EDGE, ON_VERTEX, Cage
from ..geometry import hat_functions

#: Minimum angle (degrees) asked of Triangle.  Refinement is guaranteed to terminate up to
#: 20.7° and "often succeeds up to 33°" (Triangle's -q documentation); small angles between
#: cage edges cannot be removed and are left alone, so sharp cages still mesh.
MIN_ANGLE = 30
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
# Rounds of centroid insertion allowed for a graded mesh (measured: 2-5 Triangle calls on the
# built-in cages and random 10- and 40-gons at area/2000 and area/8000).
_MAX_GRADING_ROUNDS = 40
# Candidate triangles tried per point before the brute-force fallback (with a 30° minimum angle
# the containing triangle's centroid is among the nearest few).
_CANDIDATES = 8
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
    rows = np.flatnonzero((code == ON_EDGE) | (code == ON_VERTEX))
    # a point on vertex j is the start of edge j (t = 0)
    hats[rows] = hat_functions(m, index[rows], np.where(code[rows] == ON_VERTEX, 0.0, t[rows]))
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


def _boundary_chain(cage: Cage, max_area: float, grading: float) -> np.ndarray:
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
    # p: triangulate the polygon (segments), q: minimum angle, a: area bound written as a plain
    # decimal (Triangle misreads "1e-05"), Q: quiet.
    flags = f"pq{MIN_ANGLE}a{np.format_float_positional(max_area, trim='-')}Q"
    # mesh the counter-clockwise vertex order whatever the caller's, so that both orientations
    # get the same mesh (Triangle's output depends on the order of its input points); graded
    # meshes also start from the lexicographically smallest vertex, so that relabelling the
    # vertices cyclically does not change them (the rounds amplify any difference)
    ccw = cage if cage.is_ccw else Cage(cage.vertices[::-1])
    if grading > 0:
        first = int(np.lexsort((ccw.vertices[:, 1], ccw.vertices[:, 0]))[0])
        ccw = Cage(np.roll(ccw.vertices, -first, axis=0))
    points = ccw.vertices if grading == 0 else _boundary_chain(ccw, max_area, grading)
    for _ in range(_MAX_GRADING_ROUNDS):
        vertices, triangles = _triangle(ccw, points, flags, context)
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


def solve_columns(lu, rhs: np.ndarray) -> np.ndarray:
    """``lu.solve`` (a SuperLU factorisation) applied one column of ``rhs`` (n, k) at a time.

    SuperLU's own multi-column solve was 10x slower: 1.8 s against 0.19 s for 200 columns of
    a 6 000-unknown Morley system (shapes.flower, scipy 1.17).
    """
    out = np.empty(rhs.shape)
    for j in range(rhs.shape[1]):
        out[:, j] = lu.solve(np.ascontiguousarray(rhs[:, j]))
    return out


def solve_free_rows(K, u: np.ndarray, fixed: np.ndarray, context: str, what: str) -> np.ndarray:
    """Minimise the energy ``uᵀ K u`` (per column) over the rows of ``u`` not in ``fixed``.

    Solves ``K_FF u_F = -K_FX u_X`` (F the free rows, X the fixed ones) with one SuperLU
    factorisation of ``K_FF`` for all columns, in symmetric mode: ``K`` is a symmetric
    stiffness matrix whose energy is a norm on the free rows, so no pivoting is needed.

    Parameters
    ----------
    K : (N, N) scipy.sparse matrix (CSR)
    u : (N, k) float
        Prescribed values in the rows ``fixed``; the other rows are overwritten.
    fixed : (F,) int
    context, what : str
        For the ``RuntimeError`` if the factorisation fails ("scipy splu of ``what``").

    Returns
    -------
    u : (N, k) float
        The same array.
    """
    free = np.setdiff1d(np.arange(K.shape[0]), fixed)
    if free.size:
        lu = checked_call(context, f"scipy splu of {what}", spla.splu, K[free][:, free].tocsc(),
                          permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                          options={"SymmetricMode": True})
        u[free] = solve_columns(lu, np.asarray(-(K[free][:, fixed] @ u[fixed])))
    return u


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
    segments : (nb, 2) int64
        The mesh edges on the boundary (vertex pairs, in no particular order or direction).
    segment_edges : (nb,) int64
        The cage edge each of them lies on.
    cage_vertex_rows : (m,) int64
        The mesh vertex at each cage vertex.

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
        at = np.flatnonzero(code == ON_VERTEX)
        self.cage_vertex_rows = np.empty(m, dtype=np.int64)
        self.cage_vertex_rows[index[at]] = at
        on_boundary = code != INSIDE
        self.boundary = np.flatnonzero(on_boundary)
        self.interior = np.flatnonzero(~on_boundary)
        self.boundary_hats = hat_values(m, code[on_boundary], index[on_boundary], t[on_boundary])
        self.segments, self.segment_edges = segments, edge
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
        # Point location: candidate triangles by their centroids (k-d tree).  matplotlib's
        # trapezoid map took 14 s to build for 400 000 triangles; this takes 0.2 s.
        self._centroid_tree = cKDTree(V[F].mean(axis=1))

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
            tri[inside] = self._nearby_triangle(points[inside])
            missed = inside[tri[inside] < 0]
            if missed.size:  # none of the nearest candidates: slivers at sharp cage angles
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

    def _nearby_triangle(self, points) -> np.ndarray:
        """Triangle containing each point among the 8 whose centroids are nearest, else -1.

        A point on a mesh edge or vertex, whose barycentric coordinates round to -1e-17 in every
        adjacent triangle, is accepted in the best candidate (smallest coordinate >= -1e-12).
        """
        k = min(_CANDIDATES, len(self.triangles))
        _, candidates = self._centroid_tree.query(points, k)
        candidates = candidates.reshape(len(points), k)
        origin = self.vertices[self.triangles[candidates, 0]]  # (N, k, 2)
        lam = np.einsum("nkid,nkd->nki", self._grads[candidates], points[:, None, :] - origin)
        lam[..., 0] += 1.0
        score = lam.min(axis=2)
        best = np.argmax(score, axis=1)
        rows = np.arange(len(points))
        return np.where(score[rows, best] >= -1e-12, candidates[rows, best], -1)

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
