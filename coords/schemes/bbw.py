"""Bounded biharmonic weights (Jacobson, Baran, Popović, Sorkine 2011) with the cage vertices as handles."""

from __future__ import annotations

from .._validate import integer
from ..fem import MAX_AREA, FEMScheme, bbw
from ..registry import Option, register


@register
class BoundedBiharmonic(FEMScheme):
    """Bounded biharmonic weights w_j (Jacobson et al. 2011, Eq. 3), normalised to sum to one.

    Each w_j minimises the discrete Laplacian energy ``½ ∫ (Δw_j)²`` (``Q = L M⁻¹ L`` on a
    Triangle quality mesh) subject to w_j = hat function j on every boundary mesh vertex and
    ``0 ≤ w_j``, by libigl's active-set solver (``igl.bbw``).  libigl does not enforce
    partition of unity, so the rows are normalised afterwards (as the paper's code does); if
    the solver stops at ``max_iter`` a :class:`coords.fem.ConvergenceWarning` says so.

    Options
    -------
    max_area : float or None, default None
        Upper bound on the triangle areas in the cage's units; None means cage area / 2000.
    max_iter : int, default 100
        Active-set iteration limit (libigl's default); at least 2.

    Notes
    -----
    Exact: partition of unity (by the normalisation), non-negativity, Lagrange and hat
    functions on the edges.  Not linearly precise: BBW do not reproduce the identity (the
    paper's Sec. 2 and Jacobson et al. blend affine transformations for that reason).
    Gradients are piecewise constant (``derivatives=1``).
    """

    name = "bbw"
    hermite = False
    linear_precision = False
    nonnegative = True
    tolerance = 1e-12
    options = {
        "max_area": MAX_AREA,
        "max_iter": Option(100, lambda v, n: integer(v, n, minimum=2, maximum=100_000),
                           "active-set iteration limit of igl.bbw"),
    }

    def _solve(self, mesh, max_iter):
        return {"alpha": bbw(mesh, self.context, max_iter)}
