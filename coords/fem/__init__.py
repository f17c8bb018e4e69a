"""Finite elements on a triangulated cage: the one place that imports libigl and scikit-fem.

* :mod:`.sizing`: the target triangle areas of graded meshes (grading toward the vertices,
  narrow parts);
* :mod:`.meshing`: :func:`triangulate`, the Triangle driver (``igl.triangle``);
* :mod:`.mesh`: :class:`CageMesh` (boundary data, point location, P1 interpolation);
* :mod:`.linalg`: checked libigl / SuperLU calls and the shared sparse solves;
* :mod:`.solve`: harmonic, mixed biharmonic and bounded biharmonic solves, and libigl's
  point-handle biharmonic coordinates of Wang et al. 2015;
* :mod:`.plate`: the clamped plate with scikit-fem's Morley element (``biharmonic_plate``);
* :mod:`.singular`: the vertex singular functions of biharmonic coordinates
  (:mod:`coords.singular`) subtracted before the biharmonic solves (``singular="subtract"``);
* :mod:`.lagrange`: harmonic coordinates with scikit-fem's P2 element (references);
* :mod:`.scheme`: :class:`FEMScheme`, the base of ``harmonic_fem``, ``biharmonic_fem``, ``bbw``,
  ``biharmonic_plate`` and ``igl_biharmonic``.

Meshes can be graded toward the cage vertices (``grading``): the data of every coordinate are
incompatible at the cage vertices and reflex corners carry singular modes, so ungraded meshes
converge slowly there.

libigl 2.6.3 pitfalls, each seen on that version, and how this package avoids them:

* ``igl.boundary_conditions`` with (n, 2) vertices reads out of bounds and silently drops
  constraints: the boundary conditions are built from the mesh here instead;
* ``igl.triangle.triangulate`` misparses an area bound in scientific notation (``a1e-05``) and
  prints statistics unless the flags contain ``Q``: the bound is written as a plain decimal and
  the flags always contain ``Q``;
* igl wants int64 index arrays and float64 coordinates, C-contiguous: the arrays handed to it
  are made so;
* ``igl.bbw`` ignores ``partition_unity`` (returns unnormalised weights) and hitting its
  iteration limit is silent: the weights are normalised here and the convergence is checked;
* ``igl.mvc`` snaps points within about 7e-6 of an edge onto it (not used by the schemes;
  the tests compare with it away from that band);
* ``igl.biharmonic_coordinates`` is Wang et al. 2015's point-handle construction, not the
  paper's coordinates (``igl_biharmonic``, a baseline).
"""

from .lagrange import P2Harmonic
from .linalg import checked_call, solve_columns, solve_free_rows
from .mesh import CageMesh, hat_values
from .meshing import MIN_ANGLE, triangle_flags, triangulate, triangulate_points
from .sizing import GRADING_LENGTH, GRADING_REACH, MIN_SIZE_RATIO, boundary_chain, grading_radii, local_widths, target_areas
from .plate import MorleyElement, MorleyPlate
from .scheme import (DEFAULT_AREA_FRACTION, MAX_TRIANGLE_AREA, MAX_TRIANGLES, SINGULAR, SINGULAR_CHOICES, FEMScheme,
                     estimated_triangles, grading_option, validate_grading, vertex_singularities)
from .singular import VertexSingularities
from .solve import (BBW_KKT_TOLERANCE, ConvergenceWarning, bbw, bbw_weights, biharmonic, harmonic, laplacian_and_mass,
                    point_handle_biharmonic)

__all__ = [
    "BBW_KKT_TOLERANCE", "CageMesh", "GRADING_LENGTH", "GRADING_REACH", "ConvergenceWarning", "DEFAULT_AREA_FRACTION", "FEMScheme",
    "MAX_TRIANGLE_AREA", "MAX_TRIANGLES", "MIN_ANGLE", "MIN_SIZE_RATIO", "MorleyElement", "MorleyPlate",
    "P2Harmonic", "SINGULAR", "SINGULAR_CHOICES", "VertexSingularities", "vertex_singularities", "bbw", "bbw_weights", "biharmonic", "checked_call", "estimated_triangles", "grading_option",
    "grading_radii", "harmonic", "hat_values", "laplacian_and_mass", "local_widths", "point_handle_biharmonic", "solve_columns",
    "solve_free_rows", "target_areas", "triangulate", "triangulate_points", "triangle_flags", "boundary_chain",
    "validate_grading",
]
