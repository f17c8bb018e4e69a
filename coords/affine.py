r"""The exact promises of a coordinate row, restored after evaluation.

Every scheme here reproduces constant and linear functions: Σ αⱼ = 1 and
Σ αⱼ vⱼ + βⱼ nⱼ = x (paper Eqs. 5–6; without the β terms for harmonic coordinates), and their
derivatives (∇Σα = 0, ∇(Σ αv + βn) = I, second derivatives 0).  A fitted or solved scheme meets
them in its coefficients to rounding, but evaluating a row sums terms of the size of its largest
coefficients, so the evaluated row meets them only to ε × that size (1e-9 for the BEM at a
small filter cut-off).  :class:`AffineProjection` moves each evaluated row by the least-norm
correction that restores them: a change of the size of the violation, so it cannot move a value
by more than the rounding it removes.
"""

from __future__ import annotations

import numpy as np

from .cage import Cage


class AffineProjection:
    """Least-norm projection of coordinate rows onto the affine constraints of Eqs. 5–6.

    Parameters
    ----------
    cage : Cage
        m vertices; its inward unit normals ``cage.normals`` are the β directions.
    with_normals : bool
        Rows are (α, β), 2m columns (biharmonic); otherwise α only, m columns.
    """

    def __init__(self, cage: Cage, with_normals: bool):
        m = cage.m
        Q = np.column_stack([np.ones(m), cage.vertices])
        if with_normals:
            Q = np.vstack([Q, np.column_stack([np.zeros(m), cage.normals])])
        #: (C, 3) the constraints: ``rows @ Q`` is (Σα, Σαv + βn) for rows of C = m or 2m columns
        self.constraints = Q
        self._projector = np.linalg.solve(Q.T @ Q, Q.T)

    def project(self, rows: np.ndarray, target: np.ndarray) -> np.ndarray:
        """(n, C) rows moved least-norm so that ``rows @ constraints = target`` ((n, 3))."""
        return rows + (target - rows @ self.constraints) @ self._projector

    def project_in_place(self, alpha: np.ndarray, beta: np.ndarray | None, target: np.ndarray) -> None:
        """:meth:`project` on the rows ``[alpha | beta]`` ((n, m) and (n, m), or beta None for
        α-only rows), updating both arrays in place without forming the stacked rows."""
        m = alpha.shape[1]
        violation = target - alpha @ self.constraints[:m]
        if beta is not None:
            violation -= beta @ self.constraints[m:]
            beta += violation @ self._projector[:, m:]
        alpha += violation @ self._projector[:, :m]

    @staticmethod
    def targets(points: np.ndarray, derivatives: int) -> list[np.ndarray]:
        """The (n, 3) targets of each component in the order value, ∂x, ∂y, ∂xx, ∂xy, ∂yy
        (as many as ``derivatives`` asks for): (1, x, y), (0, 1, 0), (0, 0, 1), then zeros."""
        n = len(points)
        out = [np.column_stack([np.ones(n), points])]
        if derivatives >= 1:
            out += [np.tile([0.0, 1.0, 0.0], (n, 1)), np.tile([0.0, 0.0, 1.0], (n, 1))]
        if derivatives >= 2:
            out += [np.zeros((n, 3))] * 3
        return out


__all__ = ["AffineProjection"]
