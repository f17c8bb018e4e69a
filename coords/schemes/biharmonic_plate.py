"""Biharmonic coordinates by the Morley plate element: an FEM independent of the mixed method."""

from __future__ import annotations

import numpy as np

from ..cage import INSIDE
from ..fem import MAX_AREA, FEMScheme, MorleyPlate, grading_option, hat_values
from ..registry import register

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

    Options
    -------
    max_area : float or None, default None
        Upper bound on the triangle areas in the cage's units; None means cage area / 2000.
    grading : float, default 0.75
        Mesh size ``h·(r/R)^grading`` within R (half the shorter adjacent edge) of every cage
        vertex (``coords.fem.triangulate``); 0 turns grading off.  At 97 points 0.1-0.35 from
        the L's reflex corner the error (against ``compare.reference`` level 1, itself within
        ~4e-4) is 2.4e-2 ungraded, 7.5e-3 with 0.5, 1.1e-3 with 0.75.  Set-up 0.1-0.75 s on
        the built-in cages, 1.5 s on ``bar`` and 2-3 s on ``flower`` (100 vertices: 200
        right-hand sides).

    Notes
    -----
    Exact to solver rounding: partition of unity and identity reproduction (linear functions
    are Morley functions with zero energy whose degrees of freedom are the data);
    ``tolerance`` = 1e-11 (measured worst 4.4e-12 over the 7 built-in cages and 30 random
    simple and star polygons at the defaults).  Lagrange, the hat functions and β = 0 on the edges hold exactly
    (boundary points get the exact data).  The normal-derivative condition holds in the
    degrees of freedom, i.e. on average over every boundary mesh edge.  Values are piecewise
    quadratic (discontinuous across mesh edges except at their midpoints and ends), gradients
    piecewise linear, Hessians piecewise constant (``derivatives=2``).
    """

    name = "biharmonic_plate"
    hermite = True
    linear_precision = True
    nonnegative = False
    max_derivative = 2
    tolerance = 1e-11
    options = {"max_area": MAX_AREA, "grading": grading_option(DEFAULT_GRADING)}

    def _solve(self, mesh):
        self.plate = MorleyPlate(mesh, self.context)
        return {"alpha": self.plate.alpha, "beta": self.plate.beta}

    def _floats_per_point(self, derivatives):
        # per point: the 6 x 6 local basis, 6 x 2m dofs and coefficients, outputs with derivatives
        return 36 + 2 * self.cage.m * (12 + 1 + 2 * derivatives + 4 * (derivatives > 1)) + 16

    def _evaluate(self, points, code, index, t, derivatives):
        m = self.cage.m
        local = (points - self.center) / self.scale
        tri = self.mesh.locate(local, code, index, t)
        dofs = np.hstack([self.nodal["alpha"], self.nodal["beta"]])
        values, grads, hess = self.plate.evaluate(dofs, local, tri, derivatives)
        boundary = np.flatnonzero(code != INSIDE)
        values[boundary, :m] = hat_values(m, code[boundary], index[boundary], t[boundary])
        values[boundary, m:] = 0.0
        out = {"alpha": values[:, :m], "beta": values[:, m:]}
        if derivatives >= 1:
            out["grad_alpha"], out["grad_beta"] = grads[:, :m] / self.scale, grads[:, m:] / self.scale
        if derivatives >= 2:
            out["hess_alpha"] = hess[:, :m] / self.scale**2
            out["hess_beta"] = hess[:, m:] / self.scale**2
        return out
