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

from ._lazy import submodule_attributes as _submodule_attributes
from .cage import Cage, Refinement, as_cage
from .convergence import ConvergenceWarning, NotConverged
from .io import load_cage
from .options import Option
from .scheme import ALIASES, Scheme, available, make, register, scheme_class, unavailable
from .result import Coordinates
from . import schemes  # noqa: F401  (registers the built-in schemes)

#: submodules reachable as ``coords.NAME`` after ``import coords`` (imported on first access
#: when the schemes did not already import them; coords.p2p pulls in libigl's ARAP and more)
SUBMODULES = ("bem", "cage", "compare", "convergence", "deform", "evaluation", "experiments", "fem",
              "geometry", "io", "kernels", "lightning", "options", "p2p", "registry", "result",
              "scheme", "schemes",
              "shapes", "singular")

# PEP 562: coords.NAME imports submodule NAME of SUBMODULES on first access; other names raise
# AttributeError
__getattr__, __dir__ = _submodule_attributes(__name__, SUBMODULES, globals())

__all__ = [
    "ALIASES", "Cage", "ConvergenceWarning", "Refinement", "as_cage", "Coordinates", "NotConverged", "Option", "Scheme",
    "available", "make", "register", "scheme_class", "unavailable", "load_cage",
]
