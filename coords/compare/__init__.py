"""Tools that measure and compare coordinate schemes: independent references, the points and
residuals of the accuracy comparisons, map metrics, the benchmark, plotting and the viewers.
The studies that use them are experiments (:data:`coords.experiments.STUDIES`).

The submodules (:data:`SUBMODULES`) are reachable as attributes after ``import coords``
(``coords.compare.metrics.fold_over``), each imported on first access: most of them need the
``experiments`` or ``viewer`` extras (matplotlib, pyvista).
"""

from .._lazy import submodule_attributes as _submodule_attributes

#: submodules reachable as ``coords.compare.NAME``, imported on first access
SUBMODULES = ("accuracy", "benchmark", "metrics", "plotting", "reference", "viewer")

__getattr__, __dir__ = _submodule_attributes(__name__, SUBMODULES, globals())
