"""Finite-difference check shared by the p2p tests of the thickness deformer's penalty rows
(the edge guard and the fold barrier)."""

from __future__ import annotations

from typing import Callable

import numpy as np

#: Central-difference step for unknowns of order one (cage vertex coordinates).
STEP = 1e-6
#: Bounds relative to the largest entry: a central difference at STEP errs by O(h²) plus
#: rounding ε/h ≈ 2e-10 of the differenced values, well inside both.
GRADIENT_BOUND = 1e-7
HESSIAN_BOUND = 1e-6


def assert_half_square_derivatives(state: Callable[[np.ndarray], dict], x: np.ndarray, rows: str,
                                   hessian: np.ndarray) -> None:
    """Check the derivatives of ½ Σ r² for the residual rows ``r = state(x)[rows]``.

    The gradient ``Jᵀ r`` (``J = state(x)[rows + "_jac"]``) is compared with central differences
    of ½ Σ r², and ``hessian`` (the Gauss-Newton term ``JᵀJ`` plus the rows' curvature, which the
    caller assembles) with central differences of the gradient.

    Parameters
    ----------
    state : callable
        ``(n,) float -> dict`` with the rows ``(k,)`` and their Jacobian ``(k, n)``.
    x : (n,) float
        Where to check.
    rows : str
        The key of the rows in ``state``'s dict (``"guard"``, ``"barrier"``).
    hessian : (n, n) float
        The claimed Hessian of ½ Σ r² at ``x``.
    """
    def half_square(y):
        return 0.5 * np.sum(state(y)[rows] ** 2)

    def gradient(y):
        s = state(y)
        return s[rows + "_jac"].T @ s[rows]

    h, unit = STEP, np.eye(x.size)
    fd_gradient = np.array([(half_square(x + h * u) - half_square(x - h * u)) / (2 * h) for u in unit])
    fd_hessian = np.array([(gradient(x + h * u) - gradient(x - h * u)) / (2 * h) for u in unit]).T
    g = gradient(x)
    assert np.abs(fd_gradient - g).max() < GRADIENT_BOUND * np.abs(g).max()
    assert np.abs(fd_hessian - hessian).max() < HESSIAN_BOUND * np.abs(hessian).max()
