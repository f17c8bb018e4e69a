"""Finite elements on a triangulated cage: the one place that imports libigl.

* :mod:`.mesh`: :func:`triangulate` (Triangle through ``igl.triangle``), :class:`CageMesh`
  (boundary data, point location, P1 interpolation);
* :mod:`.solve`: harmonic, mixed biharmonic and bounded biharmonic solves;
* :mod:`.scheme`: :class:`FEMScheme`, the base of ``harmonic_fem``, ``biharmonic_fem``, ``bbw``.

libigl 2.6.3 pitfalls handled here (math note Sec. 10): boundary conditions are built from the
mesh (not ``igl.boundary_conditions``); the area flag is a plain decimal; flags contain ``Q``;
index arrays are int64 and C-contiguous; ``igl.bbw`` is normalised and its convergence checked.
"""

from .mesh import MIN_ANGLE, CageMesh, checked_call, hat_values, triangulate
from .scheme import DEFAULT_AREA_FRACTION, MAX_AREA, MAX_TRIANGLES, FEMScheme
from .solve import BBW_KKT_TOLERANCE, ConvergenceWarning, bbw, biharmonic, harmonic, laplacian_and_mass

__all__ = [
    "BBW_KKT_TOLERANCE", "CageMesh", "ConvergenceWarning", "DEFAULT_AREA_FRACTION", "FEMScheme",
    "MAX_AREA", "MAX_TRIANGLES", "MIN_ANGLE", "bbw", "biharmonic", "checked_call", "harmonic",
    "hat_values", "laplacian_and_mass", "triangulate",
]
