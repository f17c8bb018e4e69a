"""coords: 2-D generalized barycentric coordinates behind one interface.

>>> import coords
>>> scheme = coords.make("biharmonic_bem", [[0, 0], [1, 0], [1, 1], [0, 1]])
>>> result = scheme([[0.5, 0.5]])
>>> result.alpha.shape, result.beta.shape
((1, 4), (1, 4))
"""

from .cage import Cage, Refinement, as_cage
from .io import load_cage
from .registry import ALIASES, Option, Scheme, available, make, register, scheme_class, unavailable
from .result import Coordinates
from . import schemes  # noqa: F401  (registers the built-in schemes)

__all__ = [
    "ALIASES", "Cage", "Refinement", "as_cage", "Coordinates", "Option", "Scheme",
    "available", "make", "register", "scheme_class", "unavailable", "load_cage",
]
