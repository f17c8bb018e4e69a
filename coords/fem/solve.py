"""Finite-element solves on a :class:`~coords.fem.mesh.CageMesh`: one column per cage vertex/edge.

Every solver takes ``mesh`` (a :class:`~coords.fem.mesh.CageMesh` with n vertices of an
m-vertex cage) and ``context`` (a string naming the scheme and its parameters), returns (n, m)
nodal values (one row per mesh vertex) whose boundary rows are exactly the prescribed data, and
raises ``RuntimeError`` naming ``context`` if libigl or the sparse solver fails or produces
non-finite values.  The docstrings below list only the other parameters.
"""

from __future__ import annotations

import igl
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..convergence import ConvergenceWarning, report
from .linalg import checked_call, solve_columns
from .mesh import CageMesh
from .singular import p1_neumann_loads, remainder_boundary_values


#: Relative KKT residual above which a BBW column is taken as not converged.  Measured: at most
#: 5.6e-10 for libigl's converged results (no iteration limit; built-in cages, 40 random star
#: polygons, meshes of 250-16000 triangles per unit area), at least 1.4e-8 when stopped at
#: max_iterations = 3, 5 or 10 short of that result.
BBW_KKT_TOLERANCE = 3e-9


def harmonic(mesh: CageMesh, context: str) -> np.ndarray:
    """Discrete harmonic coordinates (Joshi et al. 2007): ``igl.harmonic`` with k = 1.

    Returns
    -------
    (n, m) float
        Column j solves ``(L w)_I = 0`` with ``w_B`` = hat function j (L: cotangent Laplacian).
    """
    w = checked_call(context, "libigl harmonic (k=1)", igl.harmonic, mesh.vertices,
                     mesh.triangles, mesh.boundary, mesh.boundary_hats, 1)
    return _with_boundary(_finite(w, "igl.harmonic (k=1)", context), mesh, mesh.boundary_hats)


def laplacian_and_mass(mesh: CageMesh, context: str):
    """Cotangent Laplacian and lumped Voronoi masses.

    Returns
    -------
    L : (n, n) scipy.sparse.csr_matrix
        ``igl.cotmatrix``: negative semidefinite, ``(L u)_i = -∫ ∇u·∇φ_i``.
    mass : (n,) float
        Diagonal of ``igl.massmatrix(..., MASSMATRIX_TYPE_VORONOI)``, all > 0.
    """
    L = checked_call(context, "libigl cotmatrix", igl.cotmatrix, mesh.vertices, mesh.triangles)
    L = _finite(L, "igl.cotmatrix", context)
    M = checked_call(context, "libigl massmatrix", igl.massmatrix, mesh.vertices, mesh.triangles,
                     igl.MASSMATRIX_TYPE_VORONOI)
    mass = M.diagonal()
    if len(mass) != mesh.n or not (np.isfinite(mass).all() and mass.min() > 0):
        # a vertex in no triangle gets no mass (libigl then also truncates M)
        raise RuntimeError(
            f"{context}: the Voronoi mass matrix is singular: {mesh.n - int((mass > 0).sum())} of "
            f"{mesh.n} mesh vertices have no positive area"
        )
    return sp.csr_matrix(L), mass


def _interior_bilaplacian(mesh: CageMesh, context: str):
    """Interior rows of ``L M⁻¹`` (csr) and of the bilaplacian ``L M⁻¹ L`` (csc), (n_I, n)."""
    L, mass = laplacian_and_mass(mesh, context)
    L_over_M = L.multiply(1.0 / mass[None, :]).tocsr()[mesh.interior]
    return L_over_M, (L_over_M @ L).tocsc()


def biharmonic(mesh: CageMesh, context: str, normal_derivatives: bool = True, singularities=None):
    """Biharmonic coordinates by the mixed finite-element method (Jacobson, Tosun, Sorkine and
    Zorin 2010): u and its weak Laplacian v as P1 fields, the system below.

    With ``M v = L u + N`` (v the weak Laplacian of u, ``N_i = ∫_∂ g2 φ_i``, g2 = ∂u/∂n_out)
    and ``(L v)_I = 0``, ``u_B = g1``::

        [L M⁻¹ L]_II u_I = -[L M⁻¹ L]_IB g1 - [L M⁻¹ N]_I.

    α_j: ``g1`` = hat function j, ``g2 = 0``.  β_j: ``g1 = 0`` and unit *inward* normal
    derivative on edge j, i.e. ``g2 = -1`` there and 0 on the other edges.  With
    ``singularities`` (a :class:`~coords.fem.singular.VertexSingularities` in the mesh's frame)
    the columns are instead the remainders ``ū = u - σ`` (σ is biharmonic): ``g1`` = data - σ
    at the boundary vertices and ``g2 = -(d - ∂σ/∂n_in)``, integrated against the hat
    functions by Gauss-Legendre on every boundary mesh edge.  The system matrix is factorised
    once and solved for all 2m right-hand sides.

    Parameters
    ----------
    normal_derivatives : bool
        Also compute β.  Without it α is ``igl.harmonic(V, F, b, bc, k=2)``: that function is
        this system with N = 0, i.e. it imposes ∂u/∂n = 0 weakly.
    singularities : VertexSingularities or None
        Solve for the remainders (requires ``normal_derivatives``).

    Returns
    -------
    alpha : (n, m) float
    beta : (n, m) float, or None without ``normal_derivatives``
        Nodal values of the coordinates, or of their remainders with ``singularities``.
    """
    L_over_M, A = _interior_bilaplacian(mesh, context)
    I, B = mesh.interior, mesh.boundary
    m = mesh.cage.m
    if singularities is not None:
        if not normal_derivatives:
            raise ValueError(f"{context}: the singular parts need both α and β (normal_derivatives=True)")
        g1 = remainder_boundary_values(singularities, mesh)
        rhs = [-(A[:, B] @ g1) - L_over_M @ p1_neumann_loads(singularities, mesh)]
    else:
        g1 = mesh.boundary_hats
        rhs = [-(A[:, B] @ g1)]
        if normal_derivatives:
            rhs.append(L_over_M @ mesh.edge_integrals.toarray())  # -L M⁻¹ N with N = -∫ φ_i
            g1 = np.hstack([g1, np.zeros((len(B), m))])
    rhs = np.hstack(rhs)
    u = np.zeros((mesh.n, rhs.shape[1]))
    u[B] = g1
    if I.size:
        # A_II is symmetric positive definite: symmetric ordering, no pivoting (30x faster
        # than SuperLU's default at 13k vertices, same accuracy)
        lu = checked_call(context, "scipy splu of the biharmonic system", spla.splu, A[:, I],
                          permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                          options={"SymmetricMode": True})
        u[I] = _finite(solve_columns(lu, rhs), "the biharmonic solve", context)
    return u[:, :m], (u[:, m:] if normal_derivatives else None)


def bbw_weights(mesh: CageMesh, context: str, max_iterations: int) -> tuple[np.ndarray, str | None]:
    """Bounded biharmonic weights (Jacobson et al. 2011) with the cage vertices as handles.

    ``igl.bbw`` minimises ``w_jᵀ Q w_j`` (``Q = L M⁻¹ L``) for each column with the hat
    functions on the boundary and ``0 ≤ w_j ≤ 1`` (libigl's active-set solver).  libigl neither
    normalises nor reports convergence; this function normalises the rows and checks the KKT
    conditions of each column's bound-constrained problem itself.

    Parameters
    ----------
    max_iterations : int
        libigl's active-set iteration limit (>= 2: libigl counts its first solve as one
        iteration and treats a remaining limit of 0 as "no limit").

    Returns
    -------
    weights : (n, m) float
        Rows sum to one.
    failure : str or None
        If a column violates its optimality conditions by more than
        :data:`BBW_KKT_TOLERANCE` (the solver stopped at ``max_iterations``), the message
        saying so; the caller applies its ``not_converged`` policy (:func:`bbw` does).
    """
    w = checked_call(context, f"libigl bbw (max_iterations={max_iterations})", igl.bbw,
                     mesh.vertices, mesh.triangles, mesh.boundary, mesh.boundary_hats,
                     max_iter=max_iterations)
    w = _finite(w, "igl.bbw", context)
    residual = _bbw_kkt_residual(mesh, context, w)
    stuck = np.flatnonzero(residual > BBW_KKT_TOLERANCE)
    failure = None
    if stuck.size:
        failure = (f"{context}: libigl's active-set solver stopped at its iteration limit "
                   f"(max_iterations={max_iterations}) before converging for {stuck.size} of "
                   f"{w.shape[1]} handles (largest relative KKT residual {residual.max():.3g}, "
                   f"smallest weight {w.min():.3g}); raise max_iterations")
    w = _finite(w / w.sum(axis=1, keepdims=True), "normalising igl.bbw's weights", context)
    return _with_boundary(w, mesh, mesh.boundary_hats), failure


def bbw(mesh: CageMesh, context: str, max_iterations: int, not_converged: str = "raise") -> np.ndarray:
    """:func:`bbw_weights` with the ``not_converged`` policy applied (:mod:`coords.convergence`).

    Returns
    -------
    (n, m) float
        Rows sum to one.

    Raises
    ------
    NotConverged
        ``not_converged="raise"``, if libigl stopped at ``max_iterations`` short of the
        optimum (``.result``: the weights).

    Warns
    -----
    ConvergenceWarning
        The same, with ``not_converged="warn"``.
    """
    w, failure = bbw_weights(mesh, context, max_iterations)
    if failure is not None:
        report(not_converged, failure, w)
    return w


def point_handle_biharmonic(mesh: CageMesh, context: str) -> np.ndarray:
    """libigl's "biharmonic coordinates" of Wang et al. 2015 with the cage vertices as point handles.

    ``igl.biharmonic_coordinates(V, F, S, k=2)`` with ``S = [[v_0], ..., [v_{m-1}]]``, the mesh
    vertices at the cage vertices: each column minimises libigl's discrete squared Laplacian
    energy with ``w_j(v_i) = δ_ij`` at the handles and no other constraint (the rest of the
    boundary is free).  Not the biharmonic coordinates of Weber et al. 2012 (``biharmonic_fem``).

    Returns
    -------
    (n, m) float
        Rows at the handle vertices are exactly the unit vectors (libigl fixes them).
    """
    handles = mesh.cage_vertex_rows
    w = checked_call(context, "libigl biharmonic_coordinates (k=2)", igl.biharmonic_coordinates,
                     mesh.vertices, mesh.triangles, [[int(i)] for i in handles], 2)
    w = _finite(np.asarray(w, dtype=float), "igl.biharmonic_coordinates", context)
    if w.shape != (mesh.n, mesh.cage.m):
        raise RuntimeError(f"{context}: igl.biharmonic_coordinates returned shape {w.shape}, "
                           f"expected {(mesh.n, mesh.cage.m)}")
    w[handles] = np.eye(mesh.cage.m)
    return w


def _bbw_kkt_residual(mesh: CageMesh, context: str, w: np.ndarray) -> np.ndarray:
    """(m,) largest relative violation of the KKT conditions of ``min wᵀQw, w_B = g, 0 ≤ w ≤ 1``.

    On interior rows: ``0 ≤ w_i ≤ 1``; ``(Q w)_i = 0`` where ``0 < w_i < 1``; ``(Q w)_i ≥ 0``
    where ``w_i = 0`` and ``≤ 0`` where ``w_i = 1`` (libigl sets active bounds exactly).
    ``(Q w)_i`` is scaled by ``(|Q| 1)_i max|w|``, the size a change of the weights would give
    it: scaling by ``(|Q| |w|)_i`` instead flagged converged results, at rows whose neighbours'
    weights are ~1e-10 (libigl stops when successive iterates differ by < 1e-7).
    """
    _, Q = _interior_bilaplacian(mesh, context)
    wi = w[mesh.interior]
    gradient = Q @ w
    sign = np.where(wi <= 0, -1.0, np.where(wi >= 1, 1.0, 0.0))  # allowed sign of the multiplier
    dual = np.where(sign == 0, np.abs(gradient), np.maximum(sign * gradient, 0.0))
    dual /= np.outer(abs(Q) @ np.ones(mesh.n), np.abs(w).max(axis=0))
    primal = np.maximum(np.maximum(-wi, wi - 1.0), 0.0)
    return np.maximum(dual.max(axis=0, initial=0.0), primal.max(axis=0, initial=0.0))


def _finite(array, what: str, context: str):
    """Return ``array`` (dense or sparse), or raise if it holds NaN or inf."""
    values = array.data if sp.issparse(array) else array
    bad = int(np.size(values) - np.isfinite(values).sum())
    if bad:
        raise RuntimeError(f"{context}: {what} gave {bad} non-finite value(s) (NaN or inf)")
    return array


def _with_boundary(w: np.ndarray, mesh: CageMesh, values: np.ndarray) -> np.ndarray:
    """Copy of ``w`` with its boundary rows set to ``values`` exactly (solvers round them)."""
    w = np.array(w, dtype=float)
    w[mesh.boundary] = values
    return w
