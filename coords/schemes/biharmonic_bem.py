"""Biharmonic coordinates by the boundary element method (Weber, Poranne, Gotsman 2012)."""

from __future__ import annotations

from ..bem.scheme import BEMScheme, biharmonic_options
from ..scheme import register


@register
class BiharmonicBEM(BEMScheme):
    """Biharmonic coordinates α, β (paper Sec. 4, Eq. 19; closed forms of Appendix A).

    ``f(x) = Σ α_j(x) f_j + β_j(x) d_j`` is the biharmonic function whose boundary values are
    piecewise linear (``f_j`` at the vertices) and whose inward normal derivative is ``d_j`` on
    edge j (the clamped plate with these data).  Options: see :class:`coords.bem.scheme.BEMScheme`
    (``formulation="consistent"`` by default, ``"paper"`` for the paper's recipe).

    Notes
    -----
    Exact in both formulations: partition of unity (6), identity reproduction (5),
    α_j(v_i) = δ_ij and β(v_i) = 0 (the Lagrange recombination of :mod:`coords.bem.system`).
    The rest of the Hermite property (7) and the values inside are discretisation errors,
    measured against independent clamped-plate solutions (docs/bem_accuracy.md): the
    consistent formulation meets them to the accuracy stated there, the paper's
    formulation misses them by up to 0.1-1 on ordinary cages.  Derivatives (``derivatives=1,
    2``) are analytic; on the open edges they are the exact inner limits.
    """

    name = "biharmonic_bem"
    hermite = True
    lagrange = True
    edge_interpolating = False
    linear_precision = True
    nonnegative = False
    max_derivative = 2
    biharmonic = True
    options = biharmonic_options(BEMScheme.options)
