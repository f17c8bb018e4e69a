"""Calls into libigl and the sparse solvers, with their failures named, and the sparse solves
every finite-element module shares."""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla


def checked_call(context: str, what: str, function, *args, **kwargs):
    """Call a libigl or solver function; re-raise its failure as a RuntimeError naming ``context``."""
    try:
        return function(*args, **kwargs)
    except Exception as exc:  # libigl raises RuntimeError/ValueError/TypeError, SuperLU RuntimeError
        raise RuntimeError(f"{context}: {what} failed: {exc}") from exc


def solve_columns(lu, rhs: np.ndarray) -> np.ndarray:
    """``lu.solve`` (a SuperLU factorisation) applied one column of ``rhs`` (n, k) at a time.

    SuperLU's own multi-column solve was 10x slower on 200 columns of a 6 000-unknown Morley
    system (shapes.flower, scipy 1.17).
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
