"""Biharmonic coordinates by mixed finite elements: the FEM counterpart of ``biharmonic_bem``."""

from __future__ import annotations

from .._validate import choice
from ..fem import MAX_AREA, FEMScheme, biharmonic, grading_option
from ..registry import Option, register

_BOUNDARY = ("clamped", "natural")
#: Default grading exponent (see the class notes).
DEFAULT_GRADING = 0.75


@register
class BiharmonicFEM(FEMScheme):
    """Biharmonic coordinates α, β (paper Sec. 4, Eqs. 5-7) by the mixed FEM of math note Sec. 7.

    ``f = Σ α_j f_j + β_j d_j`` is the discrete biharmonic function with piecewise-linear
    boundary values (``f_j`` at the vertices) and inward normal derivative ``d_j`` on edge j:
    α_j has boundary values = hat function j and zero normal derivative, β_j zero boundary
    values and unit inward normal derivative on edge j (zero on the others).  Both are solved
    with the cotangent Laplacian and Voronoi masses on a Triangle quality mesh (Jacobson,
    Tosun, Sorkine, Zorin 2010), one factorisation for all 2m right-hand sides.

    Options
    -------
    max_area : float or None, default None
        Upper bound on the triangle areas in the cage's units; None means cage area / 2000.
    grading : float, default 0.75
        Mesh size ``h·(r/R)^grading`` near every cage vertex (``coords.fem.triangulate``); 0:
        ungraded.  At 97 points 0.1-0.35 from the L's reflex corner the error (α and
        β/diameter, against ``compare.reference`` at level 1, itself within ~4e-4) is 2.6e-2
        ungraded, 7.3e-3 with 0.5, 1.2e-3 with 0.75; set-up 0.05-0.65 s on the built-in cages.
    boundary : {"clamped", "natural"}, default "clamped"
        ``"clamped"``: α and β as above (Hermite, linearly precise).  ``"natural"``: α only,
        which is exactly ``igl.harmonic(V, F, b, bc, k=2)`` (libigl's k-harmonic weights
        impose ∂u/∂n = 0 weakly); without β the identity is not reproduced, so such an instance
        reports ``hermite = linear_precision = False``.

    Notes
    -----
    Exact to solver rounding: partition of unity and identity reproduction
    ``Σ α_j v_j + β_j n_j = x`` (the mixed system reproduces linear functions: for u linear,
    ``L u + N = 0`` holds exactly, so v = 0).  ``tolerance`` = 1e-11 holds at the default
    mesh (measured worst 6.6e-12 over the 7 built-in cages and 30 random simple and star
    polygons, graded; 1.4e-12 over 150 random star polygons ungraded); the rounding grows with the condition number of
    ``L M⁻¹ L``: 6e-12 at area/16000, 1e-10 at area/64000 (ungraded).  Lagrange, the hat functions and β = 0 on the edges hold exactly.  The
    normal-derivative conditions hold only weakly.  Against ``biharmonic_bem`` the difference
    shrinks as both are refined (``tests/test_fem.py::test_refinement_brings_fem_closer_to_bem``).
    Gradients are piecewise constant (``derivatives=1``).
    """

    name = "biharmonic_fem"
    hermite = True
    linear_precision = True
    nonnegative = False
    tolerance = 1e-11
    options = {
        "max_area": MAX_AREA,
        "grading": grading_option(DEFAULT_GRADING),
        "boundary": Option("clamped", lambda v, n: choice(v, n, _BOUNDARY),
                           "'clamped' (α, β) or 'natural' (α only, = igl.harmonic k=2)"),
    }

    def _solve(self, mesh, boundary):
        clamped = boundary == "clamped"
        # promises of this instance (the class attributes describe the default, clamped one)
        self.hermite = self.linear_precision = clamped
        alpha, beta = biharmonic(mesh, self.context, normal_derivatives=clamped)
        return {"alpha": alpha, "beta": beta} if clamped else {"alpha": alpha}
