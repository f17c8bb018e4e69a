"""Harmonic coordinates by piecewise-linear finite elements (Joshi et al. 2007)."""

from __future__ import annotations

from ..fem import FEMScheme, harmonic
from ..registry import register


@register
class HarmonicFEM(FEMScheme):
    """Harmonic coordinates h_j: ``Δh_j = 0`` inside, ``h_j`` = hat function j on the boundary.

    Joshi, Meyer, DeRose, Green, Sanocki 2007, "Harmonic coordinates for character
    articulation" (their Eq. 1 and Sec. 3), discretised with P1 elements on a Triangle
    quality mesh (``max_area``, 30° minimum angle) and solved by ``igl.harmonic`` (k = 1), with
    the hat functions prescribed at every boundary mesh vertex.

    Options
    -------
    max_area : float or None, default None
        Upper bound on the triangle areas in the cage's units; None means cage area / 2000
        (about 3000 triangles; see ``coords.fem.scheme.DEFAULT_AREA_FRACTION``).

    Notes
    -----
    Exact (to solver rounding): partition of unity and linear precision (the cotangent
    Laplacian annihilates linear functions), Lagrange and hat functions on the edges.
    Non-negative by the discrete maximum principle: Triangle's refined mesh has no encroached
    boundary segments and is Delaunay, so all cotangent weights are ≥ 0.  Values are
    piecewise linear and gradients piecewise constant (``derivatives=1``); the discretisation
    error against the true harmonic coordinates is O(h²) in values away from reflex corners.
    """

    name = "harmonic_fem"
    hermite = False
    linear_precision = True
    nonnegative = True
    tolerance = 1e-12

    def _solve(self, mesh):
        return {"alpha": harmonic(mesh, self.context)}
