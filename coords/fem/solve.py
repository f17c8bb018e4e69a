"""Finite-element solves on a :class:`~coords.fem.mesh.CageMesh`: one column per cage vertex/edge.

Every solver returns nodal values (one row per mesh vertex) whose boundary rows are exactly the
prescribed data, and raises ``RuntimeError`` naming ``context`` (the scheme and its parameters)
if libigl or the sparse solver fails or produces non-finite values.
"""

from __future__ import annotations

import warnings

import igl
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .mesh import CageMesh, call_igl


class ConvergenceWarning(UserWarning):
    """An iterative libigl solver stopped at its iteration limit before converging."""


#: Relative KKT residual above which the BBW active-set result is taken as not converged.  At
#: convergence the residuals measured on the built-in cages were <= 1e-11; at an iteration limit
#: they are O(1e-3) or larger.
BBW_KKT_TOLERANCE = 1e-8


def harmonic(mesh: CageMesh, context: str) -> np.ndarray:
    """Discrete harmonic coordinates (Joshi et al. 2007): ``igl.harmonic`` with k = 1.

    Parameters
    ----------
    mesh : CageMesh
    context : str

    Returns
    -------
    (n, m) float
        Column j solves ``(L w)_I = 0`` with ``w_B`` = hat function j (L: cotangent Laplacian).
    """
    w = call_igl(context, "harmonic (k=1)", igl.harmonic, mesh.vertices, mesh.triangles,
                 mesh.boundary, mesh.boundary_hats, 1)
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
    L = call_igl(context, "cotmatrix", igl.cotmatrix, mesh.vertices, mesh.triangles)
    M = call_igl(context, "massmatrix", igl.massmatrix, mesh.vertices, mesh.triangles,
                 igl.MASSMATRIX_TYPE_VORONOI)
    mass = M.diagonal()
    if len(mass) != mesh.n or not (np.isfinite(mass).all() and mass.min() > 0):
        # a vertex in no triangle gets no mass (libigl then also truncates M)
        raise RuntimeError(
            f"{context}: the Voronoi mass matrix is singular: {mesh.n - int((mass > 0).sum())} of "
            f"{mesh.n} mesh vertices have no positive area"
        )
    return sp.csr_matrix(_finite(L, "igl.cotmatrix", context)), mass


def biharmonic(mesh: CageMesh, context: str, normal_derivatives: bool = True):
    """Biharmonic coordinates by the mixed finite-element method (math note Sec. 7).

    With ``M v = L u + N`` (v the weak Laplacian of u, ``N_i = ∫_∂ g2 φ_i``, g2 = ∂u/∂n_out)
    and ``(L v)_I = 0``, ``u_B = g1``::

        [L M⁻¹ L]_II u_I = -[L M⁻¹ L]_IB g1 - [L M⁻¹ N]_I.

    α_j: ``g1`` = hat function j, ``g2 = 0``.  β_j: ``g1 = 0`` and unit *inward* normal
    derivative on edge j, i.e. ``g2 = -1`` there and 0 on the other edges.  The system matrix
    is factorised once and solved for all 2m right-hand sides.

    Parameters
    ----------
    mesh : CageMesh
    context : str
    normal_derivatives : bool
        Also compute β.  Without it α is ``igl.harmonic(V, F, b, bc, k=2)``: that function is
        this system with N = 0, i.e. it imposes ∂u/∂n = 0 weakly.

    Returns
    -------
    alpha : (n, m) float
    beta : (n, m) float, or None without ``normal_derivatives``
    """
    L, mass = laplacian_and_mass(mesh, context)
    L_over_M = L.multiply(1.0 / mass[None, :]).tocsr()  # L M⁻¹
    I, B = mesh.interior, mesh.boundary
    A = (L_over_M[I] @ L).tocsc()
    rhs = [-(A[:, B] @ mesh.boundary_hats)]
    if normal_derivatives:
        rhs.append(L_over_M[I] @ mesh.edge_integrals.toarray())  # -L M⁻¹ N with N = -∫ φ_i
    m = mesh.cage.m
    u = np.zeros((mesh.n, len(rhs) * m))
    u[B, :m] = mesh.boundary_hats
    if I.size:
        try:
            lu = spla.splu(A[:, I], permc_spec="MMD_AT_PLUS_A")  # symmetric positive definite
        except RuntimeError as exc:
            raise RuntimeError(f"{context}: the biharmonic system could not be factorised: {exc}") from exc
        u[I] = _finite(lu.solve(np.hstack(rhs)), "the biharmonic solve", context)
    return u[:, :m], (u[:, m:] if normal_derivatives else None)


def bbw(mesh: CageMesh, context: str, max_iter: int) -> np.ndarray:
    """Bounded biharmonic weights (Jacobson et al. 2011) with the cage vertices as handles.

    ``igl.bbw`` minimises ``w_jᵀ Q w_j`` (``Q = L M⁻¹ L``) for each column with the hat
    functions on the boundary and ``0 ≤ w_j ≤ 1`` (libigl's active-set solver).  libigl neither
    normalises nor reports convergence; this function normalises the rows and checks the KKT
    conditions of each column's bound-constrained problem itself.

    Parameters
    ----------
    mesh : CageMesh
    context : str
    max_iter : int
        libigl's active-set iteration limit (>= 2: libigl counts its first solve as one
        iteration and treats a remaining limit of 0 as "no limit").

    Returns
    -------
    (n, m) float
        Rows sum to one.

    Warns
    -----
    ConvergenceWarning
        If a column violates its optimality conditions by more than
        :data:`BBW_KKT_TOLERANCE`, i.e. the solver stopped at ``max_iter``.
    """
    w = call_igl(context, f"bbw (max_iter={max_iter})", igl.bbw, mesh.vertices, mesh.triangles,
                 mesh.boundary, mesh.boundary_hats, max_iter=max_iter)
    w = _finite(w, "igl.bbw", context)
    residual = _bbw_kkt_residual(mesh, context, w)
    stuck = np.flatnonzero(residual > BBW_KKT_TOLERANCE)
    if stuck.size:
        warnings.warn(
            f"{context}: libigl's active-set solver stopped at its iteration limit "
            f"(max_iter={max_iter} iterations) before converging for {stuck.size} of "
            f"{w.shape[1]} handles (largest relative KKT residual {residual.max():.3g}, "
            f"smallest weight {w.min():.3g}); raise max_iter",
            ConvergenceWarning, stacklevel=2,
        )
    total = w.sum(axis=1, keepdims=True)
    if total.min() <= 0:
        raise RuntimeError(f"{context}: igl.bbw returned weights with a non-positive row sum ({total.min():.3g})")
    return _with_boundary(w / total, mesh, mesh.boundary_hats)


def _bbw_kkt_residual(mesh: CageMesh, context: str, w: np.ndarray) -> np.ndarray:
    """(m,) largest relative violation of the KKT conditions of ``min wᵀQw, w_B = g, 0 ≤ w ≤ 1``.

    On interior rows: ``0 ≤ w_i ≤ 1``; ``(Q w)_i = 0`` where ``0 < w_i < 1``; ``(Q w)_i ≥ 0``
    where ``w_i = 0`` and ``≤ 0`` where ``w_i = 1`` (libigl sets active bounds exactly).
    ``(Q w)_i`` is scaled by ``(|Q| |w|)_i``.
    """
    L, mass = laplacian_and_mass(mesh, context)
    L_over_M = L.multiply(1.0 / mass[None, :]).tocsr()
    I = mesh.interior
    Q = (L_over_M[I] @ L).tocsr()
    wi = w[I]
    gradient = Q @ w
    sign = np.where(wi <= 0, -1.0, np.where(wi >= 1, 1.0, 0.0))  # allowed sign of the multiplier
    dual = np.where(sign == 0, np.abs(gradient), np.maximum(sign * gradient, 0.0))
    dual /= abs(Q) @ np.abs(w) + np.finfo(float).tiny
    primal = np.maximum(np.maximum(-wi, wi - 1.0), 0.0)
    return np.maximum(dual.max(axis=0, initial=0.0), primal.max(axis=0, initial=0.0))


def _finite(array, what: str, context: str):
    """Return ``array`` (dense or sparse), or raise if it holds NaN or inf."""
    values = array.data if sp.issparse(array) else array
    bad = int(np.size(values) - np.isfinite(values).sum())
    if bad:
        raise RuntimeError(f"{context}: {what} returned {bad} non-finite value(s) (NaN or inf)")
    return array


def _with_boundary(w: np.ndarray, mesh: CageMesh, values: np.ndarray) -> np.ndarray:
    """Copy of ``w`` with its boundary rows set to ``values`` exactly (solvers round them)."""
    w = np.array(w, dtype=float)
    w[mesh.boundary] = values
    return w
