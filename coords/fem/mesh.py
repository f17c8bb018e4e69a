"""Triangle meshes tiling a cage, and piecewise-linear fields on them.

:class:`CageMesh` checks that a mesh really tiles the cage, records the boundary data the
solvers need (hat functions at the boundary vertices, integrals of the hat basis along the cage
edges) and evaluates nodal fields at points: point location, barycentric interpolation,
piecewise-constant gradients.  The meshes come from :func:`coords.fem.triangulate`.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from ..cage import INSIDE, ON_EDGE, ON_VERTEX, Cage
from ..geometry import hat_functions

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
        # Point location: candidate triangles by their centroids (k-d tree), ~70x faster to
        # build than matplotlib's trapezoid map on 400 000 triangles.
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
