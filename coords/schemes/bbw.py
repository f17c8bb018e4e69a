"""Bounded biharmonic weights (Jacobson, Baran, Popović, Sorkine 2011) with the cage vertices as handles."""

from __future__ import annotations

from .._validate import integer
from ..fem import FEMScheme, bbw_weights
from ..fem.scheme import mesh_options
from ..options import NOT_CONVERGED, Option
from ..scheme import register

#: Default grading exponent: none (see the class notes for why, measured).
DEFAULT_GRADING = 0.0


@register
class BoundedBiharmonic(FEMScheme):
    """Bounded biharmonic weights w_j (Jacobson, Baran, Popović, Sorkine 2011), normalised.

    Each w_j minimises the discrete Laplacian energy ``½ ∫ (Δw_j)²`` (``Q = L M⁻¹ L`` on a
    Triangle quality mesh) subject to w_j = hat function j on every boundary mesh vertex and
    ``0 ≤ w_j ≤ 1``, by libigl's active-set solver (``igl.bbw``), one handle per cage vertex.
    libigl ignores its ``partition_unity`` flag, so the rows are normalised afterwards; libigl
    does not report convergence either, so the KKT conditions of each column are checked: if the
    solver stopped at ``max_iterations`` short of the optimum, ``not_converged`` decides
    (:class:`coords.NotConverged`, carrying the built scheme, or a warning).

    Other Parameters
    ----------------
    max_triangle_area, grading
        The mesh options of :class:`coords.fem.FEMScheme`; no grading by default.  Grading makes BBW
        more accurate but not cheap enough to be the default: next to the L's reflex corner (97
        points 0.1-0.35 from it) the difference to a fine graded BBW (grading 0.75, area/16000) is
        1.2e-2 ungraded, 2.4e-3 with 0.5, 8.8e-4 with 0.75, but the active set with one handle per
        cage vertex then takes 3-5x longer on ``comb``, ``rectangle`` and ``flower`` (seconds;
        docs/schemes.md, "Set-up cost"), and on the pants it stops at max_iterations = 100
        (``NotConverged``).
    max_iterations : int, default 100
        Active-set iteration limit (libigl's default); at least 2 (libigl treats 1 as "no
        limit").
    not_converged : {"raise", "warn"}, default "raise"
        What a stop at ``max_iterations`` short of the optimum does (:mod:`coords.convergence`).

    Notes
    -----
    Exact: partition of unity (by the normalisation), Lagrange and the hat functions on the
    edges.  Non-negative to the accuracy of libigl's active set (``tolerance`` = 1e-9: it
    stops with weights down to -4e-10, measured over 150 random star polygons).  Not linearly
    precise: BBW do not reproduce the identity (the paper's Sec. 2; Jacobson et al. blend
    affine transformations instead of positions for that reason).  Gradients are piecewise
    constant (``derivatives=1``).
    """

    name = "bbw"
    hermite = False
    linear_precision = False
    nonnegative = True
    tolerance = 1e-9
    options = mesh_options(DEFAULT_GRADING, max_iterations=Option(
        100, lambda v, n: integer(v, n, minimum=2, maximum=100_000),
        "active-set iteration limit of igl.bbw"), not_converged=NOT_CONVERGED)
    renamed_options = {**FEMScheme.renamed_options,
                       "max_iter": "use max_iterations (the same active-set iteration limit)"}

    def weights(self, mesh, context, max_iterations, not_converged):
        w, self.convergence_failure = bbw_weights(mesh, context, max_iterations)
        return w
