"""libigl's ``biharmonic_coordinates`` (Wang, Jacobson et al. 2015) with the cage vertices as point handles."""

from __future__ import annotations

from ..fem import FEMScheme, point_handle_biharmonic
from ..fem.scheme import mesh_options
from ..scheme import register

#: Default grading exponent: none, as for ``bbw`` (no accuracy study of grading was made).
DEFAULT_GRADING = 0.0


@register
class IglBiharmonic(FEMScheme):
    """libigl's "biharmonic coordinates" w_j: Wang, Jacobson et al. 2015, point handles only.

    ``igl.biharmonic_coordinates(V, F, S, k=2)`` (Wang, Jacobson, Deng, Kavan 2015, "Linear
    subspace design for real-time shape deformation") on a Triangle quality mesh of the cage,
    with one *point handle* per cage vertex (``S = [[v_0], ..., [v_{m-1}]]``): each w_j
    minimises libigl's discrete squared Laplacian energy subject only to ``w_j(v_i) = δ_ij``
    at the m handle vertices.  Evaluated by piecewise-linear interpolation like the other
    finite-element schemes.

    This is **not** the biharmonic coordinates of the paper (Weber, Poranne, Gotsman 2012;
    ``biharmonic_fem``, ``biharmonic_bem``, ``biharmonic_plate``), which share the name: there
    are no β (normal-derivative) coordinates (``hermite = False``), and nothing is imposed on
    the boundary between the vertices — the edges are free (natural boundary conditions), so
    α on an edge is *not* the hat function and ``edge_interpolating = False``.  Handles are
    points, not regions.  Provided as a baseline for comparisons.

    Other Parameters
    ----------------
    max_triangle_area, grading
        The mesh options of :class:`coords.fem.FEMScheme`; no grading by default.

    Notes
    -----
    Measured (``tolerance`` = 1e-8) at the mesh vertices and at 300 interior points, over the
    7 built-in cages in both orientations, 20 random star and 10 random simple polygons
    (5-100 vertices): partition of unity and linear precision hold to solver rounding —
    libigl's energy annihilates affine functions, as Wang et al. design it — worst 7.1e-11
    (partition) and 2.7e-11 (identity, relative to the diameter) at the default mesh, growing
    with the conditioning of the bilaplacian to 4.2e-9 and 1.3e-9 on finer or graded meshes
    (25 700 vertices at area/32000, 9 650 with grading 0.75 on the star).  Lagrange at the
    cage vertices holds exactly (libigl fixes the handle rows).  **Not non-negative**: the
    smallest nodal value is -4.1e-3 on the square (-6.4e-4 at area/32000), -0.134 on the star,
    -0.27 on the L, -0.74 on the pants and down to -0.85 on random polygons; values exceed 1
    (up to 1.81).  **Not edge-interpolating** (free boundary): on the edges α differs from the
    hat functions by 3.5e-3 on the square, 0.61 on the L, up to 1.7 on random polygons.
    Gradients are piecewise constant (``derivatives=1``).  Measured by ``python -m experiments.igl_biharmonic_flags``; ``tests/test_igl_biharmonic.py``
    checks each of these flags.
        """

    name = "igl_biharmonic"
    hermite = False
    lagrange = True
    edge_interpolating = False
    linear_precision = True
    nonnegative = False
    tolerance = 1e-8
    options = mesh_options(DEFAULT_GRADING)
    weights = staticmethod(point_handle_biharmonic)
