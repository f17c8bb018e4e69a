r"""Mean value coordinates for arbitrary simple polygons (Hormann and Floater 2006).

With ``s_i = v_i - x``, ``r_i = |s_i|``, ``A_i = cross(s_i, s_{i+1}) / 2``, ``D_i = s_i·s_{i+1}``
and ``α_i`` the signed angle at x between ``s_i`` and ``s_{i+1}``::

    t_i = tan(α_i / 2) = 2 A_i / (r_i r_{i+1} + D_i)   (used where D_i > 0)
                       = (r_i r_{i+1} - D_i) / (2 A_i) (used elsewhere: no cancellation)
    w_i = (t_{i-1} + t_i) / r_i,      λ_i = w_i / Σ_k w_k.

The gradient is analytic: ``∇t_i = (1 + t_i²)/2 ∇α_i`` with
``∇α_i = rot(s_{i+1}) / r_{i+1}² - rot(s_i) / r_i²``, ``rot(s) = (s_y, -s_x)``.

On the boundary the values are exact (λ = e_k on vertex k; on edge k the linear interpolant
of its end points).  The gradient on an open edge k is the exact inner limit, obtained by
multiplying every w_i by ``u = cot(α_k / 2) → 0`` before taking the limit (``∇u = -∇α_k / 2``
there).  At vertices derivatives are undefined and the base class refuses them.
"""

from __future__ import annotations

import numpy as np

from ..kernels.mean_value import mean_value
from ..scheme import Scheme, register


@register
class MeanValue(Scheme):
    """Mean value coordinates λ_j(x) (Floater 2003; Hormann and Floater 2006, Eq. 6).

    Promises: partition of unity and linear precision (Eqs. 1-2) everywhere inside, Lagrange
    at vertices, linear along edges; smooth inside; not non-negative on non-convex cages.
    Gradients are analytic (``derivatives=1``).
    """

    name = "mean_value"
    hermite = False
    lagrange = True
    edge_interpolating = True
    linear_precision = True
    nonnegative = False
    max_derivative = 1
    options = {}

    def _floats_per_point(self, derivatives):
        return 8 * self.cage.m * (1 + 2 * derivatives)

    def _evaluate(self, points, code, index, t, derivatives):
        alpha, grad = mean_value(
            np.ascontiguousarray(points), code.astype(np.int64), index.astype(np.int64),
            self.cage.vertices, derivatives >= 1,
        )
        out = {"alpha": alpha}
        if derivatives >= 1:
            out["grad_alpha"] = grad
        return out
