r"""Numba kernel of the cached deformation frame (:class:`coords.deform.CachedCageMap`).

One frame is the product of a stored coordinate matrix W (rows: points, columns: the α_j and
β_j, paper Eq. 4) with a (k, 2) matrix F of target vertices and normal-derivative vectors.
BLAS's general product is slow for two columns (``W @ F`` with OpenBLAS took 2-3x the time of
this loop on a 132,854 × 200 matrix, float64 and float32, one thread), so the loop is written
out: it reads W once, row by row, and accumulates in float64 whatever the storage precision.
"""

from __future__ import annotations

import numba


# reassociation and contraction only: no "nnan"/"ninf", so that the loop stays exact IEEE
# arithmetic apart from the order of the sums
@numba.njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def rows_times_two_columns(W, Fx, Fy, out, start, stop):
    """``out[i] = (W[i] · Fx, W[i] · Fy)`` for rows ``start <= i < stop``.

    Parameters
    ----------
    W : (N, k) float32 or float64, C-contiguous
    Fx, Fy : (k,) float64
    out : (N, 2) float64
        Written in the rows ``start:stop`` only.
    start, stop : int
    """
    k = W.shape[1]
    for i in range(start, stop):
        x = 0.0
        y = 0.0
        for j in range(k):
            w = numba.float64(W[i, j])
            x += w * Fx[j]
            y += w * Fy[j]
        out[i, 0] = x
        out[i, 1] = y
