"""Coordinate schemes, one per module; importing this package registers them all.

:data:`MODULES` names every built-in scheme and the module that registers it, so a scheme
whose module fails to import (a missing backend: libigl, scikit-fem, numba) is still known by
name: :func:`coords.unavailable` gives the reason, :func:`coords.make` raises ``ImportError``
with it, and every other scheme keeps working.  A new scheme is a module here with a
``@register``-decorated :class:`coords.Scheme` subclass and a line in :data:`MODULES`.
"""

from ..scheme import SCHEMES

#: scheme name -> module that registers it
MODULES = {
    "bbw": "coords.schemes.bbw",  # libigl
    "biharmonic_bem": "coords.schemes.biharmonic_bem",
    "biharmonic_lightning": "coords.schemes.biharmonic_lightning",
    "biharmonic_fem": "coords.schemes.biharmonic_fem",  # libigl (meshes)
    "biharmonic_plate": "coords.schemes.biharmonic_plate",  # libigl (meshes), scikit-fem
    "green": "coords.schemes.green",
    "harmonic_bem": "coords.schemes.harmonic_bem",
    "harmonic_lightning": "coords.schemes.harmonic_lightning",
    "harmonic_fem": "coords.schemes.harmonic_fem",  # libigl
    "hermite_mean_value": "coords.schemes.hermite_mean_value",
    "igl_biharmonic": "coords.schemes.igl_biharmonic",  # libigl
    "mean_value": "coords.schemes.mean_value",
}

for _name, _module in MODULES.items():
    SCHEMES.declare(_name, _module)
SCHEMES.load_all()
