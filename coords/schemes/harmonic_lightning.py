"""Harmonic coordinates by a rational least-squares (lightning) fit."""

from __future__ import annotations

from ..lightning.scheme import LightningScheme
from ..scheme import register


@register
class HarmonicLightning(LightningScheme):
    r"""Harmonic coordinates α (Joshi et al. 2007; paper Eqs. 1-2) as lightning functions.

    Each column is the harmonic function with the hat data of its vertex, ``u = Re G`` with G
    from :mod:`coords.lightning.basis` fitted on clustered boundary samples (Gopal & Trefethen,
    PNAS 2019).

    Notes
    -----
    Exact (to rounding): partition of unity and linear precision (1, z lie in the span; the
    coefficients are corrected onto them).  To the boundary residual ``residual["value"]``
    (target ``tol``): Lagrange at the vertices and the hats on the edges; by the maximum
    principle that residual bounds the error everywhere inside.
    """

    name = "harmonic_lightning"
    hermite = False
    biharmonic = False
