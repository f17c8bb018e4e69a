"""Numba kernels shared by the coordinate schemes (per-point loops, no validation), and
:mod:`coords.kernels.warmup`, which compiles them ahead of their first use."""

from .._lazy import submodule_attributes as _submodule_attributes

#: submodules reachable as attributes without importing them eagerly (PEP 562)
SUBMODULES = ("frame", "mean_value", "warmup")
__getattr__, __dir__ = _submodule_attributes(__name__, SUBMODULES, globals())
