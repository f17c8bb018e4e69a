"""Biharmonic coordinates by the Morley plate element: an FEM independent of the mixed method."""

from __future__ import annotations

import numpy as np

from ..cage import INSIDE
from ..fem import SINGULAR, FEMScheme, MorleyPlate, hat_values, vertex_singularities
from ..fem.scheme import mesh_options
from ..scheme import register

#: Default grading exponent (see the class notes for the measurements behind it).
DEFAULT_GRADING = 0.75


@register
class BiharmonicPlate(FEMScheme):
    """Biharmonic coordinates α, β from the clamped plate, discretised with Morley elements.

    ``f = Σ α_j f_j + β_j d_j`` minimises the broken Hessian energy ``Σ_T ∫ D²f : D²f`` over
    the Morley space (piecewise quadratics, continuous at the mesh vertices, normal derivatives
    continuous at the edge midpoints) with the boundary degrees of freedom prescribed: values
    ``f_j``-interpolating at the boundary mesh vertices and the inward normal derivative ``d_j``
    at the midpoints of the mesh edges on cage edge j.  These are exactly the data of the
    coordinates, including at the cage vertices, where the two edges prescribe incompatible
    gradients.  Assembled with scikit-fem (``coords.fem.plate.MorleyElement``: skfem's Morley
    element in per-triangle scaled monomials) on a Triangle mesh graded toward the cage
    vertices, one factorisation for all 2m right-hand sides.  Independent of
    ``biharmonic_fem`` (mixed P1 method with libigl's cotangent Laplacian) except for the mesh.

    Other Parameters
    ----------------
    max_triangle_area, grading
        The mesh options of :class:`coords.fem.FEMScheme`, grading 0.75 by default.  The subtracted
        σ removes the vertex singularities of the data, not the wedge modes of reflex corners, so
        the default stays: at 97 points 0.1-0.35 from the L's reflex corner the error (against
        ``coords.compare.reference`` level 2, estimated 3e-5) is 1.0e-2 ungraded, 1.8e-3 with 0.5, 3.0e-4
        with 0.75 (unsubtracted 2.4e-2, 7.6e-3, 1.5e-3; ``python -m experiments.singular_convergence
        --reflex-corner --grading 0 0.5 0.75``), and on the ladders of
        ``coords.experiments.singular_convergence`` 0.9 was no better than 0.75 for 1.5-1.8x the triangles (L
        1.2e-4 against 1.1e-4 at level 2).
    singular : {"subtract", "none"}, default "subtract"
        ``"subtract"``: solve for ``u - σ``, σ the vertex singular functions ``c₁Xφ + c₂Yφ``
        of every vertex of at least 60° (:mod:`coords.fem.singular`), with data ``f - σ`` at
        the boundary vertices and ``-(d - ∂σ/∂n)`` as facet degrees of freedom, and add σ and
        its analytic derivatives back when evaluating; ``"none"``: solve for u.  Max
        difference between levels 1 and 2 of ``coords.compare.reference`` (area / 8000 and / 32000,
        default grading) at >= 2% of the diameter, α and β/diameter, none -> subtract
        (``python -m experiments.singular_convergence``): unit square 6.7e-5 -> 1.5e-5, L 3.9e-4
        -> 1.1e-4, pants 7.0e-4 -> 2.3e-4, comb 1.3e-3 -> 1.4e-3, random 6-, 10- and 20-gons
        with reflex corners of 318°-337° 5.7e-4, 7.4e-4, 8.6e-4 -> 5.8e-4, 7.5e-4, 8.7e-4:
        where a reflex corner is within a few percent of the diameter of the points, its
        wedge modes dominate and subtracting σ does not help.  Ungraded, the L's rate goes
        from 0.5 to 0.8 and the square's (at >= 8%) from 1.5 to 2.2.

    Notes
    -----
    Exact to solver rounding: partition of unity and identity reproduction (linear functions
    are Morley functions with zero energy whose degrees of freedom are the data, and σ is zero
    for linear data); ``tolerance`` = 1e-11 (measured worst 3.3e-12 over the 7 built-in cages
    and 30 random simple and star polygons at the defaults, with and without σ:
    ``python -m experiments.singular_convergence --promises``).  Lagrange, the hat functions and
    β = 0 on the edges hold exactly (boundary points get the exact data).  The
    normal-derivative condition holds in the degrees of freedom, i.e. at the midpoint of every
    boundary mesh edge (σ's part exactly, the remainder's through its degree of freedom).
    Values are piecewise quadratic plus σ (without σ discontinuous across mesh edges except at
    their midpoints and ends), gradients piecewise linear plus ∇σ, Hessians piecewise constant
    plus D²σ (``derivatives=2``).  ``nodal`` holds the Morley degrees of freedom of the
    remainders ``u - σ`` (of u with ``singular="none"``).
    """

    name = "biharmonic_plate"
    hermite = True
    linear_precision = True
    nonnegative = False
    max_derivative = 2
    tolerance = 1e-11
    options = mesh_options(DEFAULT_GRADING, singular=SINGULAR)

    def _solve(self, mesh, singular):
        if singular == "subtract":
            self.singularities = vertex_singularities(mesh, self.context)
        self.plate = MorleyPlate(mesh, self.context, self.singularities)
        return {"alpha": self.plate.alpha, "beta": self.plate.beta}

    def _floats_per_point(self, derivatives):
        # per point: the 6 x 6 local basis, 6 x 2m dofs and coefficients, outputs with derivatives
        out = 36 + 2 * self.cage.m * (12 + 1 + 2 * derivatives + 4 * (derivatives > 1)) + 16
        if self.singularities is not None:
            out += self.singularities.floats_per_point(derivatives)
        return out

    def _evaluate(self, points, code, index, t, derivatives):
        m = self.cage.m
        local = (points - self.center) / self.scale
        tri = self.mesh.locate(local, code, index, t)
        dofs = np.hstack([self.nodal["alpha"], self.nodal["beta"]])
        values, grads, hess = self.plate.evaluate(dofs, local, tri, derivatives)
        out = {"alpha": values[:, :m], "beta": values[:, m:]}
        if derivatives >= 1:
            out["grad_alpha"], out["grad_beta"] = grads[:, :m] / self.scale, grads[:, m:] / self.scale
        if derivatives >= 2:
            out["hess_alpha"] = hess[:, :m] / self.scale**2
            out["hess_beta"] = hess[:, m:] / self.scale**2
        for key, part in self._singular_parts(local, derivatives).items():
            out[key] = out[key] + part
        boundary = np.flatnonzero(code != INSIDE)
        out["alpha"][boundary] = hat_values(m, code[boundary], index[boundary], t[boundary])
        out["beta"][boundary] = 0.0
        return out
