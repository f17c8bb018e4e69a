"""Harmonic coordinates from the same boundary element matrices (math note Sec. 3)."""

from __future__ import annotations

from .biharmonic_bem import BiharmonicBEM
from ..registry import register


@register
class HarmonicBEM(BiharmonicBEM):
    """Harmonic coordinates ``w(x) = φ_H(x) + ψ_H(x) A`` (paper Eq. 16 used for f itself).

    ``A = pinv(Ψ_H)(S - Φ_H)`` is the collocated Dirichlet-to-Neumann map of the Laplace
    equation; the same options and the same vertex recombination as ``biharmonic_bem`` apply,
    so ``w_j(v_i) = δ_ij`` exactly, and partition of unity and linear precision hold exactly.
    Only the values on the edges (against the hat functions) are approximate.
    """

    name = "harmonic_bem"
    hermite = False
    _biharmonic = False
