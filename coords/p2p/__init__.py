"""Point-to-point deformation methods behind one interface (paper Sec. 5.4 and its baselines).

>>> import coords, coords.p2p
>>> cage = coords.shapes.rectangle()
>>> deformer = coords.p2p.make("mls_rigid", cage, [[0.5, 0.5], [2.0, 0.5], [3.5, 0.5]])
>>> result = deformer.solve([[0.5, 0.5], [2.0, 1.0], [3.5, 0.5]])
>>> result.map([[2.0, 0.5]]).round(6).tolist()
[[2.0, 1.0]]
"""

from .._lazy import submodule_attributes as _submodule_attributes
from .base import (METHODS, Deformer, NotConverged, P2PResult, available, control_points_array, make,
                   method_class, register, unavailable)

__all__ = ["Deformer", "NotConverged", "P2PResult", "available", "make", "method_class", "register",
           "unavailable", "control_points_array"]

#: p2p method name -> module that registers it (the names stay known when a module fails to
#: import: see :func:`unavailable`)
MODULES = {
    "arap": "coords.p2p.arap",  # libigl
    "asap": "coords.p2p.arap",  # libigl
    "bbw_lbs": "coords.p2p.bbw_lbs",  # libigl
    "mls_rigid": "coords.p2p.mls",
    "mls_similarity": "coords.p2p.mls",
    "thickness": "coords.p2p.thickness",
    "vhm": "coords.p2p.vhm",
}

for _name, _module in MODULES.items():
    METHODS.declare(_name, _module)
METHODS.load_all()

#: submodules reachable as ``coords.p2p.NAME`` (the point-to-point shapes, their control points
#: and drags are :mod:`coords.shapes.packaged`)
SUBMODULES = ("arap", "base", "bbw_lbs", "fit", "mesh", "mls", "thickness", "vhm")

__getattr__, __dir__ = _submodule_attributes(__name__, SUBMODULES, globals())
