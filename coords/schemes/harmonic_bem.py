"""Harmonic coordinates by the boundary element method (paper Eq. 16 used for f itself)."""

from __future__ import annotations

from ..bem.scheme import BEMScheme
from ..scheme import register


@register
class HarmonicBEM(BEMScheme):
    """Harmonic coordinates: ``Δw_j = 0`` inside, ``w_j`` = hat function j on the boundary.

    Green's identity ``w = φ_H·f + ψ_H·k`` with the unknown Neumann data k solved by
    collocation.  ``formulation="consistent"`` (default) takes out the vertex singularities
    (``S_θ``, exact at straight vertices) and attaches the Dirichlet corner modes r^(kπ/θ)
    sin(kπφ/θ) (:mod:`coords.bem.consistent`); ``"paper"`` is ``k = A f``,
    ``A = pinv(Ψ_H)(S - Φ_H)`` from the same matrices as the paper's biharmonic system.  Both
    reproduce constants and linear functions exactly and meet ``w_j(v_i) = δ_ij`` exactly (the
    Lagrange recombination); the values on the edges and inside are measured against a graded
    P2 finite-element reference (docs/bem_accuracy.md).
    """

    name = "harmonic_bem"
    hermite = False
    lagrange = True
    edge_interpolating = False
    linear_precision = True
    nonnegative = False
    max_derivative = 2
    biharmonic = False
