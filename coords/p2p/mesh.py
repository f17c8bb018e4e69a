"""Triangle meshes of the shape with the control points as vertices, for the mesh-based p2p methods.

ARAP, ASAP and BBW+LBS (:mod:`.arap`, :mod:`.bbw_lbs`) work on a triangulation of the shape in
which every control point p_i is a mesh vertex, so that it can be a fixed handle of the solve.
:func:`handle_mesh` builds it (Triangle through libigl, as :func:`coords.fem.triangulate`, with
the control points added as input vertices); :meth:`HandleMesh.interpolate` evaluates nodal
fields (deformed positions, skinning weights) piecewise-linearly at arbitrary points of the
shape: the ``_mapper`` of those methods.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .._validate import integer, points_array
from ..cage import ON_VERTEX, OUTSIDE, Cage
from ..fem.mesh import CageMesh
from ..fem.meshing import triangulate_points
from ..options import Option

#: Mesh vertices per unit of ``cage.area / max_area``.  Triangle's 30° meshes have triangles of
#: about 0.6 of the area bound on average; measured 1681 vertices for area/2000 and 4124 for
#: area/5000 on ``shapes.rectangle`` (ratio 0.83), so the bound is scaled by this to hit ``vertices``.
VERTEX_RATIO = 0.83
#: Points interpolated per chunk: point location holds (chunk, 8, 3, 2) floats (~25 MB here).
CHUNK = 1 << 16


def vertices_option(default: int) -> Option:
    """The ``vertices`` option of the mesh methods: the approximate number of mesh vertices."""
    return Option(default, lambda v, n: integer(v, n, minimum=10, maximum=2_000_000),
                  "approximate number of mesh vertices (Triangle area bound "
                  "VERTEX_RATIO * cage.area / vertices, 30° minimum angle)")


class HandleMesh:
    """A quality triangulation of a cage whose vertices include the control points.

    Parameters
    ----------
    cage : Cage
    control_points : (b, 2) float
        Strictly inside the cage and pairwise distinct (as validated by
        :func:`coords.p2p.control_points_array`).
    vertices : int
        Approximate number of mesh vertices wanted.
    context : str
        Names the method and its options in error messages.

    Attributes
    ----------
    mesh : coords.fem.CageMesh
        The triangulation (vertices (n, 2) float64, triangles (f, 3) int64, counter-clockwise).
    handles : (b,) int64
        ``mesh.vertices[handles[i]] == control_points[i]`` exactly.
    corner_vertices : (m,) int64
        The mesh vertex at each cage vertex.

    Raises
    ------
    RuntimeError
        If Triangle fails, the mesh does not tile the cage, or a control point did not become a
        mesh vertex.
    """

    def __init__(self, cage: Cage, control_points: np.ndarray, vertices: int, context: str):
        max_area = float(f"{VERTEX_RATIO * cage.area / vertices:.12g}")
        # counter-clockwise input, as coords.fem.triangulate: both orientations mesh the same
        ccw = cage if cage.is_ccw else Cage(cage.vertices[::-1])
        # The control points enter as isolated input vertices: Triangle keeps every input
        # vertex, so each becomes a mesh vertex (refinement only adds Steiner points).
        V, F = triangulate_points(ccw, np.vstack([ccw.vertices, control_points]), max_area, context)
        self.mesh = CageMesh(cage, V, F, context)
        tree = cKDTree(self.mesh.vertices)
        gap, handles = tree.query(control_points)
        if gap.max() > 0:
            i = int(np.argmax(gap))
            raise RuntimeError(f"{context}: meshing failed: control point {i} "
                               f"{control_points[i].tolist()} is not a mesh vertex (nearest at "
                               f"{gap[i]:.3g})")
        self.handles = handles.astype(np.int64)
        _, corners = tree.query(cage.vertices)
        self.corner_vertices = corners.astype(np.int64)

    @property
    def vertices(self) -> np.ndarray:
        """(n, 2) float64 mesh vertices."""
        return self.mesh.vertices

    @property
    def triangles(self) -> np.ndarray:
        """(f, 3) int64 counter-clockwise triangles."""
        return self.mesh.triangles

    @property
    def n(self) -> int:
        return self.mesh.n

    def interpolate(self, nodal: np.ndarray, points) -> np.ndarray:
        """Piecewise-linear interpolant of nodal values at points of the shape.

        Parameters
        ----------
        nodal : (n, k) float
            Values at the mesh vertices (deformed positions: k = 2; weights: k = b).
        points : (N, 2) array_like
            Inside the cage or on its boundary.

        Returns
        -------
        (N, k) float
            Exactly ``nodal[i]`` at mesh vertex i's position when it is a cage vertex; elsewhere
            the barycentric combination in a triangle containing the point.

        Raises
        ------
        ValueError
            If a point lies outside the cage (the map is only defined on the shape).
        """
        p = points_array(points, "points")
        nodal = np.asarray(nodal, dtype=float)
        out = np.empty((len(p), nodal.shape[1]))
        for start in range(0, len(p), CHUNK):
            q = p[start:start + CHUNK]
            code, index, t = self.mesh.cage.classify(q, name="points")
            if (code == OUTSIDE).any():
                row = start + int(np.flatnonzero(code == OUTSIDE)[0])
                raise ValueError(f"points must lie inside the shape: row {row}, {p[row].tolist()}, "
                                 f"is outside it (P2PResult.map(points, outside='nan') gives "
                                 f"NaN rows for them)")
            tri = self.mesh.locate(q, code, index, t)
            values, _ = self.mesh.interpolate(nodal, q, tri, 0)
            at_corner = np.flatnonzero(code == ON_VERTEX)  # locate gives no triangle there
            values[at_corner] = nodal[self.corner_vertices[index[at_corner]]]
            out[start:start + CHUNK] = values
        return out


def rotation_angles(J: np.ndarray) -> np.ndarray:
    """(f,) angle of the rotation nearest to each 2x2 matrix of ``J`` (f, 2, 2) (polar factor)."""
    return np.arctan2(J[:, 1, 0] - J[:, 0, 1], J[:, 0, 0] + J[:, 1, 1])


def jacobians(mesh: CageMesh, U: np.ndarray) -> np.ndarray:
    """(f, 2, 2) Jacobians of the piecewise-linear map taking ``mesh.vertices`` to ``U`` (n, 2)."""
    # mesh._grads[t] (3, 2): gradients of the three hat functions on triangle t
    return np.einsum("tkd,tke->ted", mesh._grads, U[mesh.triangles])


def triangle_areas(mesh: CageMesh) -> np.ndarray:
    """(f,) rest areas of the mesh triangles."""
    c = mesh.vertices[mesh.triangles]
    e1, e2 = c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]
    return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


__all__ = ["CHUNK", "HandleMesh", "VERTEX_RATIO", "jacobians", "rotation_angles", "triangle_areas",
           "vertices_option"]
