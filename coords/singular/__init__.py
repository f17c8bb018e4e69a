"""The singular functions of the cage vertices, shared by the BEM (:mod:`coords.bem.consistent`)
and the FEM (:mod:`coords.fem.singular`).

* :mod:`.cuts`: branch cuts through the exterior that make every vertex's polar angle φ
  continuous in the cage (:func:`branch_cuts`, :func:`cut_angle`);
* :mod:`.wedge`: the clamped-wedge eigenvalues λ and modes ``r^(1+λ) F_λ(φ)``
  (:func:`clamped_wedge_eigenvalues`);
* :mod:`.functions`: the coefficients of ``Xφ, Yφ`` from the data of the coordinates (the one
  4 x 4 system, :func:`vertex_singular_coefficients`) and the function set
  :class:`CornerFunctions` evaluated by the numba kernels of :mod:`.kernels`;
* :mod:`.policy`: at which vertices σ = c₁Xφ + c₂Yφ is used, the BEM's rule and the FEM's side
  by side (and why they differ).
"""

from .cuts import Cut, branch_cuts, cut_angle
from .functions import CornerFunctions, coordinate_data, vertex_singular_coefficients
from .policy import (BEM_SIGMA_FADE, BEM_SIGMA_MIN_ANGLE, BEM_SIGMA_RAMP, FEM_SIGMA_MIN_ANGLE, WEIGHT_FLOOR,
                     bem_sigma_weight, fem_sigma_vertices, smoothstep)
from .wedge import BIHARMONIC_LAMBDA_MAX, HARMONIC_NU_MAX, clamped_wedge_eigenvalues

__all__ = [
    "BEM_SIGMA_FADE", "BEM_SIGMA_MIN_ANGLE", "BEM_SIGMA_RAMP", "BIHARMONIC_LAMBDA_MAX", "CornerFunctions", "Cut",
    "FEM_SIGMA_MIN_ANGLE", "HARMONIC_NU_MAX", "WEIGHT_FLOOR", "bem_sigma_weight", "branch_cuts",
    "clamped_wedge_eigenvalues", "coordinate_data", "cut_angle", "fem_sigma_vertices", "smoothstep",
    "vertex_singular_coefficients",
]
