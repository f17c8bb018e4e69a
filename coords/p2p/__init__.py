"""Point-to-point deformation methods behind one interface (paper Sec. 5.4 and its baselines).

>>> import coords, coords.p2p
>>> cage = coords.shapes.bar()
>>> deformer = coords.p2p.make("mls_rigid", cage, [[0.5, 0.5], [2.0, 0.5], [3.5, 0.5]])
>>> result = deformer.solve([[0.5, 0.5], [2.0, 1.0], [3.5, 0.5]])
>>> result.map([[2.0, 0.5]]).round(6).tolist()
[[2.0, 1.0]]
"""

from .base import Deformer, NotConverged, P2PResult, available, control_points_array, make, register

__all__ = ["Deformer", "NotConverged", "P2PResult", "available", "make", "register",
           "control_points_array"]

# importing the method modules registers them
from . import arap  # noqa: E402,F401  (arap, asap)
from . import bbw_lbs  # noqa: E402,F401  (bbw_lbs)
from . import mls  # noqa: E402,F401  (mls_rigid, mls_similarity)
from . import thickness  # noqa: E402,F401  (thickness)
from . import vhm  # noqa: E402,F401  (vhm)
