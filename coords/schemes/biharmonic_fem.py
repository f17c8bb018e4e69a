"""Biharmonic coordinates by mixed finite elements: the FEM counterpart of ``biharmonic_bem``."""

from __future__ import annotations

from .._validate import choice
from ..fem import SINGULAR, FEMScheme, biharmonic, vertex_singularities
from ..fem.scheme import mesh_options
from ..options import Option
from ..scheme import register

_BOUNDARY = ("clamped", "natural")
#: Default grading exponent (see the class notes).
DEFAULT_GRADING = 0.75


@register
class BiharmonicFEM(FEMScheme):
    """Biharmonic coordinates α, β (paper Sec. 4, Eqs. 5-7) by the mixed FEM
    (:func:`coords.fem.solve.biharmonic` states the system).

    ``f = Σ α_j f_j + β_j d_j`` is the discrete biharmonic function with piecewise-linear
    boundary values (``f_j`` at the vertices) and inward normal derivative ``d_j`` on edge j:
    α_j has boundary values = hat function j and zero normal derivative, β_j zero boundary
    values and unit inward normal derivative on edge j (zero on the others).  Both are solved
    with the cotangent Laplacian and Voronoi masses on a Triangle quality mesh (Jacobson,
    Tosun, Sorkine, Zorin 2010), one factorisation for all 2m right-hand sides.

    Other Parameters
    ----------------
    max_triangle_area, grading
        The mesh options of :class:`coords.fem.FEMScheme`, grading 0.75 by default.  The subtracted
        σ removes the vertex singularities of the data, not the wedge modes of reflex corners, so
        the default stays: at 97 points 0.1-0.35 from the L's reflex corner the error (α and
        β/diameter, against ``coords.compare.reference`` level 2, estimated 3e-5) is 7.5e-3 ungraded,
        1.2e-3 with 0.5, 7.9e-4 with 0.75 (unsubtracted 2.6e-2, 6.6e-3, 1.7e-3; ``python -m
        experiments.singular_convergence --reflex-corner --grading 0 0.5 0.75``).  On the ladders of
        ``coords.experiments.singular_convergence`` (level 1-2 differences at >= 2%) 0.5 was within 25% of
        0.75 (L 4.1e-4 against 4.8e-4, pants 6.3e-4 against 6.4e-4, comb 2.4e-3 against 1.9e-3,
        random 6-gon 1.8e-3 against 1.9e-3) for 8-40% fewer triangles, and 0.9 was no
        better.
    boundary : {"clamped", "natural"}, default "clamped"
        ``"clamped"``: α and β as above (Hermite, linearly precise).  ``"natural"``: α only,
        which is exactly ``igl.harmonic(V, F, b, bc, k=2)`` (libigl's k-harmonic weights
        impose ∂u/∂n = 0 weakly); without β the identity is not reproduced, so such an instance
        reports ``hermite = linear_precision = False``.  It is never subtracted (below): its
        ``params["singular"]`` reads ``"none"``.
    singular : {"subtract", "none"}, default "subtract"
        ``"subtract"``: solve for ``u - σ``, σ the vertex singular functions ``c₁Xφ + c₂Yφ``
        of every vertex of at least 60° (:mod:`coords.fem.singular`), with boundary values
        ``f - σ`` and the weak Neumann term of ``d - ∂σ/∂n`` (3-point Gauss-Legendre per
        boundary mesh edge), and add σ and ∇σ back when evaluating; ``"none"``: solve for u.
        Max difference between levels 1 and 2 of ``coords.compare.reference`` (area / 8000 and
        / 32000, default grading) at >= 2% of the diameter, α and β/diameter, none -> subtract
        (``python -m experiments.singular_convergence``): unit square 1.9e-4 -> 9.6e-5, L 4.6e-4
        -> 4.8e-4, pants 1.0e-3 -> 6.4e-4, comb 1.8e-3 -> 1.9e-3, random 6-, 10-, 20-gons
        1.9e-3, 8.7e-4, 1.4e-3 -> 1.9e-3, 9.1e-4, 1.5e-3.  The mixed method gains less than the
        Morley element (``biharmonic_plate``): its own boundary treatment (lumped masses, weak
        Neumann term) limits it before the vertex singularities do.

    Notes
    -----
    Exact to solver rounding: partition of unity and identity reproduction
    ``Σ α_j v_j + β_j n_j = x`` (the mixed system reproduces linear functions: for u linear,
    ``L u + N = 0`` holds exactly, so v = 0; σ is zero for linear data).  With σ subtracted
    the worst residuals over the 7 built-in cages and 30 random polygons at the defaults were
    3.6e-12 (3.4e-12 without; ``python -m experiments.singular_convergence --promises``).  ``tolerance`` = 1e-11 holds at the default
    mesh (measured worst 6.6e-12 over the 7 built-in cages and 30 random simple and star
    polygons, graded; 1.4e-12 over 150 random star polygons ungraded); the rounding grows with the condition number of
    ``L M⁻¹ L``: 6e-12 at area/16000, 1e-10 at area/64000 (ungraded).  Lagrange, the hat functions and β = 0 on the edges hold exactly.  The
    normal-derivative conditions hold only weakly.  Against ``biharmonic_bem`` the difference
    shrinks as both are refined (``tests/test_fem.py::test_refinement_brings_fem_closer_to_bem``).
    Gradients are piecewise constant plus ∇σ (``derivatives=1``).  ``nodal`` holds the
    remainders ``u - σ`` at the mesh vertices (u itself with ``singular="none"``).
    """

    name = "biharmonic_fem"
    hermite = True
    linear_precision = True
    nonnegative = False
    tolerance = 1e-11
    options = mesh_options(
        DEFAULT_GRADING,
        boundary=Option("clamped", lambda v, n: choice(v, n, _BOUNDARY),
                        "'clamped' (α, β) or 'natural' (α only, = igl.harmonic k=2)"),
        singular=SINGULAR)

    def _precompute(self, max_triangle_area, grading, boundary, singular):
        if boundary == "natural":  # libigl's weights: never subtracted
            singular = self.params["singular"] = "none"
        super()._precompute(max_triangle_area, grading, boundary=boundary, singular=singular)

    def _solve(self, mesh, boundary, singular):
        clamped = boundary == "clamped"
        # promises of this instance (the class attributes describe the default, clamped one)
        self.hermite = self.linear_precision = clamped
        if singular == "subtract":
            self.singularities = vertex_singularities(mesh, self.context)
        alpha, beta = biharmonic(mesh, self.context, normal_derivatives=clamped,
                                 singularities=self.singularities)
        return {"alpha": alpha, "beta": beta} if clamped else {"alpha": alpha}
