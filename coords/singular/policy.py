r"""When the vertex singular functions σ = c₁Xφ + c₂Yφ are used: the BEM's rule and the FEM's.

σ's coefficients follow from a 4 x 4 system of determinant θ² - sin²θ ≈ θ⁴/3
(:func:`coords.singular.functions.vertex_singular_coefficients`), so at sharp vertices they
reach 1e3-1e4 (unit frame) and σ is large on the far boundary, where the rest of the solution
must cancel it: below some interior angle σ costs more accuracy away from the vertex than it
gains next to it.  Where that angle lies was measured separately for the two solvers, and the
answers differ, so there are two rules:

* the consistent BEM (:mod:`coords.bem.consistent`) with its default ``corner_modes="stepped"``
  attaches σ from :data:`BEM_SIGMA_MIN_ANGLE` (30°) up, faded out continuously over
  :data:`BEM_SIGMA_FADE` below it (:func:`bem_sigma_weight`), so that the coordinates depend
  continuously on the cage; with ``corner_modes="rich"``, whose modes cancel σ's far field, at
  every vertex;
* the FEM schemes (:mod:`coords.fem.singular`, ``singular="subtract"``) subtract σ at the
  vertices of at least :data:`FEM_SIGMA_MIN_ANGLE` (60°), a step.

One shared rule would change one solver's output on every cage with a vertex between 29° and
60° (the star's tips, for one), and each threshold was the better one for its own solver in
its own measurement: the BEM was worse with σ only from 60° up, the FEM worse with σ from 45°
(numbers beside each constant).
"""

from __future__ import annotations

import numpy as np

#: The BEM's σ is attached at vertices of at least this interior angle (radians).  Measured on
#: 9 random simple polygons against the Morley-σ reference (fast level, points 8% / 2% inside),
#: with a hard cut-off: σ at every vertex gave up to 0.21 / 0.63 (a 20° vertex next to a
#: notch), 6.6e-3 / 9.2e-3 (a 9° vertex) and 1.9e-3 / 1.1e-2 (a 23° vertex); from 30° up the
#: worst were 2.8e-3 / 4.8e-3 (and 1.9e-2 / 3.4e-2 on the notched polygon), at the price of one
#: polygon where its 12° vertex had helped (1.1e-3 -> 2.8e-3 at 8%).  From 60° up was worse
#: again (up to 6.2e-3 / 7.2e-3).
BEM_SIGMA_MIN_ANGLE = np.radians(30.0)
#: Below the cut-off the BEM's σ fades out over this many radians (:func:`bem_sigma_weight`): a
#: step would make the coordinates jump when an angle crosses it, and a fade on the side where σ
#: is off leaves every vertex outside the band exactly as the measured rule has it.  Wide
#: enough that the coordinates change no faster inside it than beside it (over 0.25° they
#: changed 2.4-3.6x faster, on the pentagon of ``tests/test_bem_continuity.py``).
BEM_SIGMA_FADE = np.radians(1.0)
#: Angles (radians) where the BEM's σ weight leaves 0 and reaches 1.
BEM_SIGMA_RAMP = (BEM_SIGMA_MIN_ANGLE - BEM_SIGMA_FADE, BEM_SIGMA_MIN_ANGLE)
#: The FEM subtracts σ at vertices of at least this interior angle (degrees; read at call time
#: by :func:`fem_sigma_vertices`).  Measured in the module docstring of
#: :mod:`coords.fem.singular` (random 10- and 20-gons, levels 1 to 2: 60° and 90° as good as
#: no subtraction at the sharp vertices, 45° and below worse).
FEM_SIGMA_MIN_ANGLE = 60.0
#: Modes of weight at most this are left out: a faded column's share of the solution is its
#: weight (``coords.bem.consistent._solve``), below rounding here.
WEIGHT_FLOOR = 1e-8


def smoothstep(x):
    """C¹ step: 0 for x <= 0, 1 for x >= 1, ``3x² - 2x³`` between (same shape as x)."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def bem_sigma_weight(theta, ramp=BEM_SIGMA_RAMP):
    """Weight of a vertex's σ in the BEM: a smooth step in the interior angle (:data:`BEM_SIGMA_RAMP`).

    Parameters
    ----------
    theta : float or (m,) float
        Interior angles (radians).
    ramp : (2,) float
        Angles where the weight leaves 0 and reaches 1.

    Returns
    -------
    float or (m,) float in [0, 1]
    """
    lo, hi = ramp
    return smoothstep((np.asarray(theta, dtype=float) - lo) / (hi - lo))


def fem_sigma_vertices(theta, min_angle: float | None = None) -> np.ndarray:
    """The vertices whose σ the FEM subtracts: interior angle at least ``min_angle``.

    Parameters
    ----------
    theta : (m,) float
        Interior angles (radians).
    min_angle : float, optional
        In degrees; default :data:`FEM_SIGMA_MIN_ANGLE` (read at call time).

    Returns
    -------
    (s,) int
        The vertices, increasing.
    """
    if min_angle is None:
        min_angle = FEM_SIGMA_MIN_ANGLE
    return np.flatnonzero(np.asarray(theta, dtype=float) >= np.radians(min_angle))


__all__ = ["BEM_SIGMA_FADE", "BEM_SIGMA_MIN_ANGLE", "BEM_SIGMA_RAMP", "FEM_SIGMA_MIN_ANGLE", "WEIGHT_FLOOR",
           "bem_sigma_weight", "fem_sigma_vertices", "smoothstep"]
