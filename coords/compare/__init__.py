"""Measuring and comparing coordinate schemes: benchmarks, metrics, reports.

The submodules (:data:`SUBMODULES`) are reachable as attributes after ``import coords``
(``coords.compare.metrics.fold_over``), each imported on first access: most of them need the
``experiments`` or ``viewer`` extras (matplotlib, pyvista).
"""

from .._lazy import submodule_attributes as _submodule_attributes

#: submodules reachable as ``coords.compare.NAME``, imported on first access
SUBMODULES = ("bem_accuracy", "benchmark", "igl_biharmonic_flags", "lightning_agreement", "metrics", "plotting",
              "reference", "reference_accuracy", "singular_convergence", "viewer")

__getattr__, __dir__ = _submodule_attributes(__name__, SUBMODULES, globals())
