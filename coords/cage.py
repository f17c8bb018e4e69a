"""The cage: a validated simple polygon.

Conventions (pinned here, used everywhere):

* vertices are kept in the caller's order, either orientation is accepted;
* edge ``j`` runs from ``v_j`` to ``v_{j+1}`` (indices mod m), ``e_j = v_{j+1} - v_j``;
* ``normals[j]`` is the *inward* unit normal of edge ``j`` (the paper's ``n_j``);
* edge-local coordinates of a point p for edge j are ``X = (p - v_j)·t_j`` along the unit
  tangent and ``Y = (p - v_j)·n_j`` along the inward normal, so ``Y > 0`` on the inner side.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ._validate import as_real_array, integer, points_array
from .geometry import (INSIDE, ON_EDGE, ON_VERTEX, OUTSIDE, area_centroid, check_simple, classify,
                       edge_points, hat_functions, signed_area)

__all__ = ["Cage", "Refinement", "as_cage", "OUTSIDE", "INSIDE", "ON_EDGE", "ON_VERTEX"]

# Points closer than this many machine epsilons (times the cage's extent) to the boundary are
# treated as lying on it.  This absorbs the rounding of points computed on an edge (for example
# (1 - t) v_j + t v_{j+1}), nothing more: it is ~1e-14 of the cage size, not an offset.
_SNAP_EPS = 64.0 * np.finfo(float).eps


@dataclass(frozen=True)
class Refinement:
    """A cage with virtual vertices and the maps back to the original cage.

    Attributes
    ----------
    cage : Cage
        The refined cage, ``n = m (k + 1)`` vertices; vertex ``j (k + 1)`` is original vertex j.
    parent_edge : (n,) int
        Original edge that each refined edge lies on.
    vertex_map : (n, m) scipy.sparse.csr_matrix
        Linear interpolation of original vertex values to refined vertices (``W``).
    edge_map : (n, m) scipy.sparse.csr_matrix
        0/1 matrix copying a per-edge constant of the original cage to its sub-edges (``E``).
    per_edge : int
        Number of virtual vertices inserted on each original edge (``k``).
    """

    cage: "Cage"
    parent_edge: np.ndarray
    vertex_map: sp.csr_matrix
    edge_map: sp.csr_matrix
    per_edge: int


class Cage:
    """A simple polygon with validated geometry.

    Parameters
    ----------
    vertices : (m, 2) array_like of float
        Polygon vertices in order, either orientation.  A closing vertex equal to the first is
        dropped.

    Raises
    ------
    TypeError
        If ``vertices`` is not an array of real numbers.
    ValueError
        For a wrong shape, fewer than 3 vertices, non-finite values, zero-length edges, or a
        polygon that folds back on itself, self-intersects or self-touches; the message says
        where.
    """

    def __init__(self, vertices):
        v = as_real_array(vertices, "vertices")
        if v.ndim != 2 or v.shape[1] != 2:
            raise ValueError(f"vertices must have shape (m, 2), got shape {v.shape}")
        if not np.isfinite(v).all():
            row = int(np.flatnonzero(~np.isfinite(v).all(axis=1))[0])
            raise ValueError(f"vertices must be finite; vertex {row} is {v[row].tolist()}")
        if len(v) >= 2 and np.array_equal(v[0], v[-1]):
            v = v[:-1]  # closing vertex repeated by the caller
        if len(v) < 3:
            raise ValueError(f"a cage needs at least 3 distinct vertices, got {len(v)}")
        v = np.ascontiguousarray(v)
        edges = np.roll(v, -1, axis=0) - v
        lengths = np.hypot(edges[:, 0], edges[:, 1])
        extent = float(np.abs(v).max() + np.ptp(v, axis=0).max())
        zero = np.flatnonzero(lengths <= _SNAP_EPS * extent)
        if zero.size:
            j = int(zero[0])
            raise ValueError(
                f"vertices: edge {j} (vertex {j} to vertex {(j + 1) % len(v)}) has zero length; "
                f"remove repeated vertices"
            )
        self._v = v
        self._edges = edges
        self._lengths = lengths
        self._signed_area = signed_area(v)
        self._diameter = float(np.hypot(*np.ptp(v, axis=0)))
        self._tolerance = _SNAP_EPS * extent
        # a polygon that passes these checks has positive area (degenerate ones fold back)
        check_simple(v, edges, lengths, self._diameter)
        for array in (self._v, self._edges, self._lengths):
            array.setflags(write=False)

    # ------------------------------------------------------------------ geometry
    @property
    def vertices(self) -> np.ndarray:
        """(m, 2) float: vertices in the caller's order (read-only)."""
        return self._v

    @property
    def m(self) -> int:
        """Number of vertices (= number of edges)."""
        return len(self._v)

    def __len__(self) -> int:
        return len(self._v)

    def __repr__(self) -> str:
        orient = "ccw" if self.is_ccw else "cw"
        return f"Cage(m={self.m}, {orient}, area={self.area:.6g})"

    @property
    def edges(self) -> np.ndarray:
        """(m, 2) float: edge vectors ``e_j = v_{j+1} - v_j``."""
        return self._edges

    @property
    def edge_lengths(self) -> np.ndarray:
        """(m,) float: ``c_j = |e_j|``."""
        return self._lengths

    @property
    def tangents(self) -> np.ndarray:
        """(m, 2) float: unit edge directions ``e_j / c_j``."""
        return self._edges / self._lengths[:, None]

    @property
    def normals(self) -> np.ndarray:
        """(m, 2) float: inward unit normals of the edges (the paper's ``n_j``)."""
        t = self.tangents
        left = np.column_stack([-t[:, 1], t[:, 0]])
        return left if self.is_ccw else -left

    @property
    def is_ccw(self) -> bool:
        """True if the vertices run counter-clockwise."""
        return self._signed_area > 0

    @property
    def signed_area(self) -> float:
        """Shoelace area, positive for counter-clockwise vertex order."""
        return self._signed_area

    @property
    def area(self) -> float:
        return abs(self._signed_area)

    @property
    def diameter(self) -> float:
        """Length of the bounding-box diagonal (an upper bound of the true diameter)."""
        return self._diameter

    @property
    def center(self) -> np.ndarray:
        """(2,) float: centre of the bounding box."""
        return 0.5 * (self._v.min(axis=0) + self._v.max(axis=0))

    @property
    def centroid(self) -> np.ndarray:
        """(2,) float: area centroid (moves with the cage under any similarity transform)."""
        return area_centroid(self._v, self._signed_area)

    @property
    def radius(self) -> float:
        """Largest distance from the centroid to a vertex (similarity-covariant size)."""
        return float(np.linalg.norm(self._v - self.centroid, axis=1).max())

    @property
    def tolerance(self) -> float:
        """Distance below which a point is taken to lie on the boundary (~1e-14 of the extent)."""
        return self._tolerance

    @property
    def interior_angles(self) -> np.ndarray:
        """(m,) float: interior angle at each vertex, in (0, 2π)."""
        e_prev = np.roll(self._edges, 1, axis=0)
        e_next = self._edges
        turn = np.arctan2(
            e_prev[:, 0] * e_next[:, 1] - e_prev[:, 1] * e_next[:, 0],
            np.einsum("ij,ij->i", e_prev, e_next),
        )
        return np.pi - turn if self.is_ccw else np.pi + turn

    # ------------------------------------------------------------------ point queries
    def classify(self, points, name: str = "points"):
        """Locate points relative to the cage.

        Parameters
        ----------
        points : (N, 2) array_like

        Returns
        -------
        code : (N,) int8
            ``OUTSIDE`` (strictly outside), ``INSIDE`` (strictly inside), ``ON_EDGE`` (on the
            open edge ``index``) or ``ON_VERTEX`` (on vertex ``index``); "on" means within
            :attr:`tolerance`.
        index : (N,) int64
            Edge or vertex index for boundary points, -1 otherwise.
        t : (N,) float
            Parameter along the edge in (0, 1) for ``ON_EDGE`` points, 0 otherwise.
        """
        p = points_array(points, name)
        return classify(p, self._v, self.tangents, self.normals, self._lengths, self._tolerance)

    def contains(self, points, boundary: bool = True) -> np.ndarray:
        """(N,) bool: points inside the cage (boundary points count if ``boundary``)."""
        code, _, _ = self.classify(points)
        return code != OUTSIDE if boundary else code == INSIDE

    def boundary_points(self, per_edge: int, include_vertices: bool = True):
        """Sample the boundary.

        Parameters
        ----------
        per_edge : int
            Number of equally spaced points strictly inside each edge.
        include_vertices : bool
            Whether each edge's start vertex is included.

        Returns
        -------
        points : (K, 2) float
        edge : (K,) int
            Edge each point belongs to (vertex j belongs to edge j).
        t : (K,) float
            Parameter along the edge, 0 for vertices.
        """
        per_edge = integer(per_edge, "per_edge", minimum=0)
        ts = np.arange(1, per_edge + 1) / (per_edge + 1)
        if include_vertices:
            ts = np.concatenate([[0.0], ts])
        return self.edge_points(ts)

    def edge_points(self, ts):
        """Points at the parameters ``ts`` (K,) along every edge.

        Returns
        -------
        points : (m K, 2) float
        edge : (m K,) int
        t : (m K,) float
        """
        return edge_points(self._v, self._edges, ts)

    def hat_functions(self, edge, t) -> np.ndarray:
        """(K, m) piecewise-linear boundary hat functions at the boundary points (edge, t)
        (:func:`coords.geometry.hat_functions`)."""
        return hat_functions(self.m, edge, t)

    def boundary_distance(self, points) -> np.ndarray:
        """(N,) distance of each point to the boundary (vectorised over points and edges)."""
        p = points_array(points, "points")
        v, e = self._v, self._edges
        t = np.clip(np.einsum("nmk,mk->nm", p[:, None] - v[None], e) / self._lengths**2, 0.0, 1.0)
        closest = v[None] + t[..., None] * e[None]
        return np.linalg.norm(p[:, None] - closest, axis=2).min(axis=1)

    def sample_interior(self, n: int, seed: int = 0, oversample: int = 6) -> np.ndarray:
        """Up to n points uniformly distributed strictly inside (seeded rejection sampling of
        ``oversample * n`` points in the bounding box)."""
        rng = np.random.default_rng(seed)
        lo, hi = self._v.min(axis=0), self._v.max(axis=0)
        pts = rng.uniform(lo, hi, size=(oversample * n, 2))
        return pts[self.contains(pts, boundary=False)][:n]

    def normal_derivative_data(self, gradient, nodes: int = 8) -> np.ndarray:
        """(m,) inward normal derivative of a function averaged over each edge (Gauss–Legendre).

        Parameters
        ----------
        gradient : callable
            (N, 2) points -> (N, 2) gradient of the function.
        nodes : int
            Gauss–Legendre nodes per edge.

        This is the per-edge constant ``d_j`` that represents the function's normal derivative
        in the coordinates (paper Eq. 4), used to build exact-solution tests.
        """
        x, w = np.polynomial.legendre.leggauss(integer(nodes, "nodes", minimum=1))
        pts, edge, _ = self.edge_points((x + 1) / 2)
        grad = np.asarray(gradient(pts)).reshape(self.m, len(x), 2)
        return np.einsum("jtk,jk,t->j", grad, self.normals, w / 2)

    # ------------------------------------------------------------------ refinement
    def refine(self, per_edge: int) -> Refinement:
        """Insert ``per_edge`` equally spaced virtual vertices on every edge.

        Returns
        -------
        Refinement
            The refined cage and the sparse maps between original and refined data.
        """
        k = integer(per_edge, "per_edge", minimum=0)
        m, s = self.m, k + 1
        n = m * s
        t = np.arange(s) / s
        edge = np.repeat(np.arange(m), s)
        tt = np.tile(t, m)
        rows = np.concatenate([np.arange(n), np.arange(n)])
        cols = np.concatenate([edge, (edge + 1) % m])
        vals = np.concatenate([1.0 - tt, tt])
        keep = vals != 0
        vertex_map = sp.csr_matrix((vals[keep], (rows[keep], cols[keep])), shape=(n, m))
        edge_map = sp.csr_matrix((np.ones(n), (np.arange(n), edge)), shape=(n, m))
        return Refinement(self.subdivision(edge, tt), edge, vertex_map, edge_map, k)

    def subdivision(self, edge, t) -> "Cage":
        """The cage through the points at parameters ``t`` of edges ``edge``: the same polygon
        with extra (virtual) vertices on its edges, so no simplicity check is needed.

        Parameters
        ----------
        edge : (n,) array_like of int
            Non-decreasing; every edge 0..m-1 appears.
        t : (n,) array_like of float
            In [0, 1), strictly increasing along each edge and 0 at its first point (every
            original vertex is kept).

        Returns
        -------
        Cage
            n vertices ``v[edge] + t e[edge]``, with this cage's area, diameter and tolerance.

        Raises
        ------
        ValueError
            If ``edge`` and ``t`` do not describe such a subdivision (the message says which
            condition fails).
        """
        edge = np.asarray(edge)
        t = as_real_array(t, "t")
        if edge.ndim != 1 or t.shape != edge.shape or not np.issubdtype(edge.dtype, np.integer):
            raise ValueError(f"edge and t must be 1-D of the same length, edge integers; got shapes "
                             f"{edge.shape} ({edge.dtype}) and {t.shape}")
        first = np.flatnonzero(np.r_[True, np.diff(edge) != 0]) if len(edge) else np.array([], dtype=int)
        if len(edge) == 0 or not np.array_equal(edge[first], np.arange(self.m)) or np.any(np.diff(edge) < 0):
            raise ValueError(f"edge must be non-decreasing and contain every edge 0..{self.m - 1}")
        same = np.diff(edge) == 0
        if np.any(t[first] != 0) or np.any((t < 0) | (t >= 1)) or np.any(np.diff(t)[same] <= 0):
            raise ValueError("t must be in [0, 1), 0 at the first point of each edge and strictly "
                             "increasing along it")
        cage = Cage.__new__(Cage)
        cage._init_trusted(self._v[edge] + t[:, None] * self._edges[edge], self)
        return cage

    def _init_trusted(self, v: np.ndarray, parent: "Cage") -> None:
        """Initialise from vertices known to form a simple polygon (refinement of ``parent``)."""
        v = np.ascontiguousarray(v, dtype=float)
        self._v = v
        self._edges = np.roll(v, -1, axis=0) - v
        self._lengths = np.hypot(self._edges[:, 0], self._edges[:, 1])
        self._signed_area = parent._signed_area
        self._diameter = parent._diameter
        self._tolerance = parent._tolerance
        for array in (self._v, self._edges, self._lengths):
            array.setflags(write=False)


def as_cage(cage_or_vertices, name: str = "cage") -> Cage:
    """Return ``cage_or_vertices`` if it is a :class:`Cage`, else build one from it."""
    if isinstance(cage_or_vertices, Cage):
        return cage_or_vertices
    if cage_or_vertices is None:
        raise TypeError(f"{name} must be a Cage or an (m, 2) array of vertices, got None")
    return Cage(cage_or_vertices)
