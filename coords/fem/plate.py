"""Clamped plate (biharmonic Dirichlet problem) with the Morley element on scikit-fem.

The Morley element is the non-conforming quadratic whose degrees of freedom are the values at
the triangle's vertices and the normal derivatives at its edge midpoints.  On the boundary
these are exactly the data of biharmonic coordinates: piecewise-linear values (``f_j`` at cage
vertex j) and a normal derivative that is constant on each cage edge, even at the cage vertices
where the two edges prescribe different gradients.  The discrete problem is: minimise the
broken Hessian energy ``Σ_T ∫_T D²u : D²u`` with all boundary degrees of freedom prescribed.

:class:`MorleyElement` is ``skfem.ElementTriMorley`` with two changes that leave the element
itself unchanged (``tests/test_plate.py`` compares the stiffness matrices):

* the local polynomial basis is written in monomials of ``(x - centroid) / size`` of each
  triangle instead of global monomials: skfem's global 6 x 6 Vandermonde matrices have
  condition numbers ~ (distance from the origin / triangle size)², which on meshes graded to
  1e-5 near the cage vertices costs digits in every basis function;
* the orientation of the boundary normals is computed per facet: skfem's
  ``ElementGlobal._eval_dofs`` matches them with the outward normals through a dense
  (boundary facets)² matrix, 800 MB at 10 000 boundary facets.

Normal orientation (as in skfem): an interior facet ``(a, b)`` with ``a < b`` carries the
derivative along ``rot90(p_b - p_a)``; a boundary facet along its *outward* unit normal, so an
inward normal derivative ``d`` is the degree of freedom ``-d``.
"""

from __future__ import annotations

import numpy as np
import skfem
from skfem.element import DiscreteField
from skfem.helpers import dd, ddot

from .linalg import checked_call, solve_free_rows
from .mesh import CageMesh
from .singular import remainder_boundary_values, remainder_normal_derivatives
from .solve import _finite


def _monomials(xi, eta):
    """(6, ...) values, (6, 2, ...) gradients and (6, 2, 2) Hessians of 1, ξ, η, ξ², ξη, η²."""
    one, zero = np.ones_like(xi), np.zeros_like(xi)
    values = np.stack([one, xi, eta, xi * xi, xi * eta, eta * eta])
    grads = np.stack([np.stack(g) for g in
                      [(zero, zero), (one, zero), (zero, one), (2 * xi, zero), (eta, xi), (zero, 2 * eta)]])
    hess = np.zeros((6, 2, 2))
    hess[3, 0, 0] = hess[5, 1, 1] = 2.0
    hess[4, 0, 1] = hess[4, 1, 0] = 1.0
    return values, grads, hess


def facet_normals(mesh: skfem.MeshTri) -> np.ndarray:
    """(2, n_facets) unit normals carried by the Morley edge degrees of freedom.

    ``rot90(p_b - p_a)/|p_b - p_a|`` for the facet ``(a, b)``, ``a < b`` (skfem's facets are
    sorted), flipped on boundary facets to point outward, as in ``skfem.ElementTriMorley``.
    """
    a, b = mesh.p[:, mesh.facets[0]], mesh.p[:, mesh.facets[1]]
    d = b - a
    n = np.vstack([-d[1], d[0]]) / np.hypot(d[0], d[1])
    boundary = mesh.boundary_facets()
    element = mesh.f2t[0, boundary]
    outward = 0.5 * (a[:, boundary] + b[:, boundary]) - mesh.p[:, mesh.t[:, element]].mean(axis=1)
    flip = np.einsum("ij,ij->j", n[:, boundary], outward) < 0
    n[:, boundary[flip]] *= -1.0
    return n


class MorleyElement(skfem.ElementTriMorley):
    """``skfem.ElementTriMorley`` with a per-triangle scaled monomial basis (see the module doc).

    The attributes below are set by :meth:`prepare` (called by the first ``gbasis`` call).

    Attributes
    ----------
    coefficients : (f, 6, 6) float
        ``coefficients[t, k, i]``: coefficient of monomial k in local basis function i of
        triangle t, in the variables ``(x - centers[t]) / sizes[t]``.
    centers : (f, 2) float
    sizes : (f,) float
        Square root of twice the triangle area.
    """

    def __init__(self):
        super().__init__()
        self._mesh = None

    def prepare(self, mesh: skfem.MeshTri) -> None:
        """Compute the local bases of every triangle of ``mesh`` (idempotent)."""
        if self._mesh is mesh:
            return
        corners = mesh.p[:, mesh.t].transpose(1, 2, 0)  # (3, f, 2), skfem's vertex order
        centers = corners.mean(axis=0)
        e1, e2 = corners[1] - corners[0], corners[2] - corners[0]
        sizes = np.sqrt(np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]))
        local = (corners - centers) / sizes[:, None]
        normals = facet_normals(mesh)[:, mesh.t2f].transpose(1, 2, 0)  # (3, f, 2)
        dofs = np.empty((len(sizes), 6, 6))  # [t, dof, monomial]
        for k in range(3):
            dofs[:, k, :] = _monomials(local[k, :, 0], local[k, :, 1])[0].T
        # edge k of skfem's reference triangle joins vertices (0, 1), (1, 2), (0, 2); its dof is
        # the normal derivative at the midpoint, scaled by the size (∂/∂x = ∂/∂ξ / size) so that
        # all rows are O(1)
        for k, (i, j) in enumerate([(0, 1), (1, 2), (0, 2)]):
            mid = 0.5 * (local[i] + local[j])
            grads = _monomials(mid[:, 0], mid[:, 1])[1]  # (6, 2, f)
            dofs[:, 3 + k, :] = np.einsum("kdf,fd->fk", grads, normals[k])
        coefficients = np.linalg.inv(dofs)
        coefficients[:, :, 3:] *= sizes[:, None, None]  # undo the row scaling
        self.coefficients, self.centers, self.sizes = coefficients, centers, sizes
        self._mesh = mesh

    def gbasis(self, mapping, X, i, tind=None):
        """Basis function ``i`` of triangles ``tind`` at reference points ``X`` (skfem's API)."""
        mesh = mapping.mesh
        self.prepare(mesh)
        if tind is None:
            tind = np.arange(mesh.t.shape[1])
        x = mapping.F(X, tind=tind)  # (2, len(tind), points)
        size = self.sizes[tind][:, None]
        xi = (x[0] - self.centers[tind, 0][:, None]) / size
        eta = (x[1] - self.centers[tind, 1][:, None]) / size
        values, grads, hess = _monomials(xi, eta)
        c = self.coefficients[tind, :, i]  # (len(tind), 6)
        value = np.einsum("tk,ktp->tp", c, values)
        grad = np.einsum("tk,kdtp->dtp", c, grads) / size
        hessian = np.einsum("tk,kde->det", c, hess)[..., None] / size**2
        return (DiscreteField(value=value, grad=grad,
                              hess=np.broadcast_to(hessian, (2, 2) + value.shape).copy()),)


@skfem.BilinearForm
def _hessian_energy(u, v, w):
    return ddot(dd(u), dd(v))


class MorleyPlate:
    """Clamped-plate solutions on a :class:`~coords.fem.mesh.CageMesh`, and their evaluation.

    Solves, with one factorisation, for the 2m columns of biharmonic coordinates:
    α_j (vertex values = hat function j, normal derivatives 0) and β_j (vertex values 0, inward
    normal derivative 1 on the facets of cage edge j, 0 on the others).  With
    ``singularities`` (a :class:`~coords.fem.singular.VertexSingularities` in the mesh's frame)
    the columns are the remainders ``ū = u - σ`` instead (σ is biharmonic): vertex values
    ``data - σ`` and facet degrees of freedom ``-(d - ∂σ/∂n_in)`` at the facet midpoints.

    Parameters
    ----------
    mesh : CageMesh
    context : str
        Names the scheme and its parameters in error messages.
    singularities : VertexSingularities or None

    Attributes
    ----------
    skfem_mesh : skfem.MeshTri
        The same vertices and triangles (triangle indices are those of ``mesh``).
    basis : skfem.CellBasis
        Morley basis (:class:`MorleyElement`), 1-point quadrature (the Hessians are constant).
    alpha, beta : (n_dofs, m) float
        Degrees of freedom of the coordinates, or of their remainders with ``singularities``
        (vertex values, then facet normal derivatives in skfem's numbering).
    """

    def __init__(self, mesh: CageMesh, context: str, singularities=None):
        self.mesh = mesh
        m = mesh.cage.m
        sk = checked_call(context, "scikit-fem MeshTri", skfem.MeshTri,
                          np.ascontiguousarray(mesh.vertices.T), np.ascontiguousarray(mesh.triangles.T))
        self.skfem_mesh = sk
        self.element = MorleyElement()
        self.basis = checked_call(context, "scikit-fem Morley basis", skfem.Basis, sk, self.element,
                                  intorder=0)
        K = checked_call(context, "scikit-fem assembly", skfem.asm, _hessian_energy, self.basis).tocsr()
        nodes = self.basis.nodal_dofs[0, mesh.boundary]  # skfem keeps the vertex numbering
        facets = sk.boundary_facets()
        midpoints = sk.p[:, sk.facets[:, facets]].mean(axis=1).T
        _, edge, _ = mesh.cage.classify(midpoints)  # on the cage: CageMesh has checked it
        facet_dofs = self.basis.facet_dofs[0, facets]
        u = np.zeros((self.basis.N, 2 * m))
        if singularities is None:
            u[nodes, :m] = mesh.boundary_hats
            u[facet_dofs, m + edge] = -1.0  # outward derivative of a unit inward derivative
        else:
            u[nodes] = remainder_boundary_values(singularities, mesh)
            u[facet_dofs] = -remainder_normal_derivatives(singularities, midpoints, edge)
        solve_free_rows(K, u, np.concatenate([nodes, facet_dofs]), context, "the Morley system")
        u = _finite(u, "the Morley solve", context)
        self.alpha, self.beta = u[:, :m], u[:, m:]

    @property
    def n_dofs(self) -> int:
        return self.basis.N

    def evaluate(self, dofs, points, tri, derivatives: int):
        """Values (and derivatives) of Morley functions at points in known triangles.

        Parameters
        ----------
        dofs : (n_dofs, k) float
            Degrees of freedom of k functions.
        points : (N, 2) float
            In the mesh's frame.
        tri : (N,) int
            Triangle under each point (:meth:`CageMesh.locate`); rows with -1 get zeros.
        derivatives : {0, 1, 2}

        Returns
        -------
        values : (N, k) float
        gradients : (N, k, 2) float or None
        hessians : (N, k, 2, 2) float or None (piecewise constant)
        """
        found = tri >= 0
        t = np.where(found, tri, 0)
        el = self.element
        local = (points - el.centers[t]) / el.sizes[t, None]
        # polynomial coefficients of each point's triangle: (N, 6 monomials, k)
        coeffs = np.einsum("nki,nim->nkm", el.coefficients[t],
                           dofs[self.basis.element_dofs[:, t].T])
        coeffs[~found] = 0.0
        values, grads, hess = _monomials(local[:, 0], local[:, 1])
        out_values = np.einsum("kn,nkm->nm", values, coeffs)
        out_grads = out_hess = None
        if derivatives >= 1:
            out_grads = np.einsum("kdn,nkm->nmd", grads, coeffs) / el.sizes[t, None, None]
        if derivatives >= 2:
            out_hess = np.einsum("kde,nkm->nmde", hess, coeffs) / el.sizes[t, None, None, None] ** 2
        return out_values, out_grads, out_hess
