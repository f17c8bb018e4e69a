"""The least-squares rigid motion (or similarity) of control points onto their targets.

In complex notation (``p = x + i y``) a rotation with scale is a multiplication by
``a = s e^{iθ}``.  With centred points ``p̂_i = p_i - p̄`` and ``q̂_i = q_i - q̄``,
``Σ |a p̂_i - q̂_i|²`` is least for ``a = μ / Σ |p̂_i|²`` with ``μ = Σ conj(p̂_i) q̂_i``; the best
rotation (``|a| = 1``) is ``a = μ / |μ|``, the 2-D case of the Kabsch/Procrustes fit (computed
here by Kabsch's SVD of the cross-covariance matrix).  The shift is then ``q̄ - a p̄``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class SimilarityFit(NamedTuple):
    """A fitted map ``x -> R x + shift`` (``R = matrix``, in complex notation ``a z + shift``).

    Attributes
    ----------
    a : complex
        ``s e^{iθ}`` (``|a| = 1`` without scale).
    matrix : (2, 2) float
        ``[[Re a, -Im a], [Im a, Re a]]``.
    shift : (2,) float
    """

    a: complex
    matrix: np.ndarray
    shift: np.ndarray


def fit_similarity(source, target, scale: bool = False) -> SimilarityFit:
    """Least-squares rotation (with ``scale``: rotation and uniform scale) and shift.

    Minimises ``Σ_i |R p_i + t - q_i|²`` over rotations R (times a scale factor if ``scale``)
    and shifts t, in the closed form of the module docstring.

    Parameters
    ----------
    source : (b, 2) float
        Control points ``p_i``.
    target : (b, 2) float
        Their targets ``q_i``.
    scale : bool
        Also fit a uniform scale (a similarity) instead of a rigid motion.

    Returns
    -------
    SimilarityFit
        The identity linear part (``a = 1``) when it is undetermined: for one point (then the
        fit is the translation ``q - p``) or when ``μ = 0`` (e.g. all targets at one point, or
        the mirror image of a symmetric cross: every rotation then fits equally well).
    """
    source = np.asarray(source, dtype=float)
    target = np.asarray(target, dtype=float)
    p = source[:, 0] + 1j * source[:, 1]
    q = target[:, 0] + 1j * target[:, 1]
    ps, qs = source.mean(axis=0), target.mean(axis=0)
    a, matrix = 1.0 + 0.0j, np.eye(2)
    if len(p) >= 2:
        ph, qh = p - p.mean(), q - q.mean()
        mu = np.vdot(ph, qh)  # Σ conj(p̂) q̂
        if abs(mu) > 0 and scale:
            a = complex(mu / np.vdot(ph, ph).real)
            matrix = np.array([[a.real, -a.imag], [a.imag, a.real]])
        elif abs(mu) > 0:
            # the same rotation as μ/|μ| (up to rounding), by the SVD of the cross-covariance,
            # which thickness's results were measured with
            u, _, vt = np.linalg.svd((target - qs).T @ (source - ps))
            matrix = u @ np.diag([1.0, np.linalg.det(u @ vt)]) @ vt
            a = complex(matrix[0, 0], matrix[1, 0])
    return SimilarityFit(a, matrix, qs - ps @ matrix.T)


__all__ = ["SimilarityFit", "fit_similarity"]
