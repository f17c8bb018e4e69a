"""coords: 2-D generalized barycentric coordinates behind one interface.

The subpackages named in :data:`SUBMODULES` (``coords.p2p``, ``coords.deform``, ...) are
reachable as attributes after ``import coords``; the ones not needed by the schemes are
imported on first access only.

>>> import coords
>>> scheme = coords.make("biharmonic_bem", [[0, 0], [1, 0], [1, 1], [0, 1]])
>>> result = scheme([[0.5, 0.5]])
>>> result.alpha.shape, result.beta.shape
((1, 4), (1, 4))
"""

import importlib as _importlib

from .cage import Cage, Refinement, as_cage
from .io import load_cage
from .registry import ALIASES, Option, Scheme, available, make, register, scheme_class, unavailable
from .result import Coordinates
from . import schemes  # noqa: F401  (registers the built-in schemes)

#: submodules reachable as ``coords.NAME`` after ``import coords`` (imported on first access
#: when the schemes did not already import them; coords.p2p pulls in libigl's ARAP and more)
SUBMODULES = ("bem", "cage", "compare", "deform", "evaluation", "experiments", "fem", "geometry", "io",
              "kernels", "lightning", "p2p", "random_polygons", "result", "schemes", "shapes")


def __getattr__(name: str):
    """Import submodule ``name`` of :data:`SUBMODULES` on first access (PEP 562).

    Raises
    ------
    AttributeError
        For any other name.
    """
    if name in SUBMODULES:
        return _importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    """The module's names, the lazily imported submodules included."""
    return sorted(set(globals()) | set(SUBMODULES))


__all__ = [
    "ALIASES", "Cage", "Refinement", "as_cage", "Coordinates", "Option", "Scheme",
    "available", "make", "register", "scheme_class", "unavailable", "load_cage",
]
