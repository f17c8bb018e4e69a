"""Biharmonic coordinates by a rational least-squares (lightning) fit in Goursat form."""

from __future__ import annotations

from ..lightning.scheme import LightningScheme
from ..scheme import register


@register
class BiharmonicLightning(LightningScheme):
    r"""Biharmonic coordinates α, β (paper Eq. 19) as lightning Goursat functions.

    Each column is the clamped-plate solution with the coordinate's data (α_j: u = hat_j,
    ∂u/∂n = 0; β_j: u = 0, ∂u/∂n = δ on edge j), written ``u = Re(z̄ F + G)`` with F, G from
    :mod:`coords.lightning.basis` and fitted on clustered boundary samples
    (:mod:`coords.lightning.fit`), after Brubeck & Trefethen (SIAM J. Sci. Comput. 2022).

    Notes
    -----
    Exact (to rounding): partition of unity (6) and identity reproduction (5) — 1, x, y lie in
    the span and the coefficients are corrected onto them.  To the boundary residual (reported
    in ``residual``, target ``tol``): α_j(v_i) = δ_ij, the hats and β = 0 on the edges, and the
    normal-derivative conditions of Eq. (7).  The interior error is bounded by the boundary
    residuals of u and ∂u/∂n (Agmon–Miranda).  Derivatives are analytic (complex derivatives
    of the Goursat terms); on the edges they are the inner limits.
    """

    name = "biharmonic_lightning"
    hermite = True
    biharmonic = True
