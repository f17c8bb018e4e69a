"""Harmonic coordinates by piecewise-linear finite elements (Joshi et al. 2007)."""

from __future__ import annotations

from ..fem import FEMScheme, harmonic
from ..fem.scheme import mesh_options
from ..scheme import register

#: Default grading exponent (see the class notes).
DEFAULT_GRADING = 0.75


@register
class HarmonicFEM(FEMScheme):
    """Harmonic coordinates h_j: ``Δh_j = 0`` inside, ``h_j`` = hat function j on the boundary.

    Joshi, Meyer, DeRose, Green, Sanocki 2007, "Harmonic coordinates for character
    articulation", discretised with P1 elements on a Triangle quality mesh (``max_triangle_area``, 30°
    minimum angle, graded toward the cage vertices) and solved by ``igl.harmonic`` (k = 1),
    with the hat functions prescribed at every boundary mesh vertex.

    Other Parameters
    ----------------
    max_triangle_area, grading
        The mesh options of :class:`coords.fem.FEMScheme`, grading 0.75 by default.  Against a
        converged P2 reference at 97 points 0.1-0.35 from the L's reflex corner the error is 1.5e-2
        ungraded (3196 triangles), 3.5e-3 with 0.5 (3982), 1.3e-3 with 0.75 (5798)
        (``tests/test_fem.py::test_grading_reduces_the_error_next_to_a_reflex_corner``).

    Notes
    -----
    Exact to solver rounding (``tolerance`` = 1e-13; measured worst 1.1e-14 over the built-in
    cages and 150 random star polygons, 4e-14 at area/64000, ungraded; 9.3e-15 graded over
    the built-in cages and 30 random simple and star polygons): partition of unity and linear
    precision (the cotangent Laplacian annihilates linear functions); Lagrange and the hat
    functions on the edges hold exactly.  Non-negative by the discrete maximum principle: in
    the rows of interior vertices all cotangent weights are ≥ 0 on Triangle's quality meshes
    (measured on 314 ungraded meshes, most negative -3e-16, and on the graded default meshes
    of the 7 built-in cages and 30 random polygons, none negative; edges joining two boundary vertices can
    have negative weights, but those are not in the equations), so ``-L_II`` is an M-matrix.
    Values are piecewise linear and gradients piecewise constant (``derivatives=1``).  The
    FEM converges at O(h²) away from reflex corners (error 1.7e-4 at the ungraded default
    mesh on the unit square, 0.1 diameters inside, against area/64000), and ``harmonic_bem`` converges to
    the same values (8e-6 from the area/64000 result with 63 virtual vertices).
    """

    name = "harmonic_fem"
    hermite = False
    linear_precision = True
    nonnegative = True
    tolerance = 1e-13
    options = mesh_options(DEFAULT_GRADING)
    weights = staticmethod(harmonic)
