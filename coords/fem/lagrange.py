"""Harmonic coordinates with quadratic Lagrange elements (scikit-fem ``ElementTriP2``).

Used for reference solutions (``coords.compare.reference``): independent of libigl's P1 solve
(``harmonic_fem``) except for the mesh, and one order higher.
"""

from __future__ import annotations

import numpy as np
import skfem
from skfem.helpers import dot, grad

from .linalg import checked_call, solve_free_rows
from .mesh import CageMesh
from .solve import _finite


@skfem.BilinearForm
def _dirichlet_energy(u, v, w):
    return dot(grad(u), grad(v))


class P2Harmonic:
    """Harmonic coordinates on a :class:`~coords.fem.mesh.CageMesh` with P2 elements.

    Column j solves Laplace's equation with the hat function j prescribed at every boundary
    degree of freedom (boundary mesh vertices and boundary edge midpoints, where the hat
    function is linear, so the boundary data are represented exactly).  One factorisation for
    all m columns.

    Parameters
    ----------
    mesh : CageMesh
    context : str

    Attributes
    ----------
    basis : skfem.CellBasis
        P2 basis on ``skfem.MeshTri(mesh.vertices.T, mesh.triangles.T)`` (triangle indices are
        those of ``mesh``; skfem sorts the vertices within each triangle).
    alpha : (n_dofs, m) float
        Degrees of freedom (vertex values, then edge-midpoint values in skfem's numbering).
    """

    def __init__(self, mesh: CageMesh, context: str):
        self.mesh = mesh
        sk = checked_call(context, "scikit-fem MeshTri", skfem.MeshTri,
                          np.ascontiguousarray(mesh.vertices.T), np.ascontiguousarray(mesh.triangles.T))
        self.skfem_mesh = sk
        self.basis = checked_call(context, "scikit-fem P2 basis", skfem.Basis, sk, skfem.ElementTriP2(),
                                  intorder=2)
        K = checked_call(context, "scikit-fem assembly", skfem.asm, _dirichlet_energy, self.basis).tocsr()
        m = mesh.cage.m
        nodes = self.basis.nodal_dofs[0, mesh.boundary]
        facets = sk.boundary_facets()
        ends = sk.facets[:, facets]
        # hat functions are linear on every boundary facet: midpoint value = mean of the ends
        hats = np.zeros((mesh.n, m))
        hats[mesh.boundary] = mesh.boundary_hats
        u = np.zeros((self.basis.N, m))
        u[nodes] = mesh.boundary_hats
        u[self.basis.facet_dofs[0, facets]] = 0.5 * (hats[ends[0]] + hats[ends[1]])
        fixed = np.concatenate([nodes, self.basis.facet_dofs[0, facets]])
        solve_free_rows(K, u, fixed, context, "the P2 Laplace system")
        self.alpha = _finite(u, "the P2 solve", context)
        # barycentric gradients in skfem's vertex order, for evaluation
        corners = sk.p[:, sk.t].transpose(2, 1, 0)  # (f, 3, 2)
        e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
        det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        g1 = np.column_stack([e2[:, 1], -e2[:, 0]]) / det[:, None]
        g2 = np.column_stack([-e1[:, 1], e1[:, 0]]) / det[:, None]
        self._origin = corners[:, 0]
        self._grads = np.stack([-g1 - g2, g1, g2], axis=1)

    def evaluate(self, dofs, points, tri):
        """(N, k) values of P2 functions with degrees of freedom ``dofs`` (n_dofs, k) at points in
        known triangles ``tri`` (N,) (:meth:`CageMesh.locate`; rows with -1 get zeros)."""
        found = tri >= 0
        t = np.where(found, tri, 0)
        lam = np.einsum("nkd,nd->nk", self._grads[t], points - self._origin[t])
        lam[:, 0] += 1.0
        # skfem's P2 dofs per triangle: vertices 0, 1, 2, then edges (0, 1), (1, 2), (0, 2)
        shape = np.column_stack([lam * (2 * lam - 1), 4 * lam[:, 0] * lam[:, 1],
                                 4 * lam[:, 1] * lam[:, 2], 4 * lam[:, 0] * lam[:, 2]])
        values = np.einsum("nk,nkm->nm", shape, dofs[self.basis.element_dofs[:, t].T])
        values[~found] = 0.0
        return values
