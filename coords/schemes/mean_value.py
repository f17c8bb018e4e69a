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

import math

import numba
import numpy as np

from ..cage import ON_EDGE, ON_VERTEX
from ..registry import Scheme, register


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
        alpha, grad = _mean_value(
            np.ascontiguousarray(points), code.astype(np.int64), index.astype(np.int64),
            self.cage.vertices, derivatives >= 1,
        )
        out = {"alpha": alpha}
        if derivatives >= 1:
            out["grad_alpha"] = grad
        return out


@numba.njit(cache=True, inline="always")
def _half_tan(sx, sy, tx, ty, ri, rj):
    """tan(α/2) of the signed angle from s to t, in the cancellation-free form."""
    area2 = sx * ty - sy * tx
    dot = sx * tx + sy * ty
    if dot > 0.0:
        return area2 / (ri * rj + dot)
    return (ri * rj - dot) / area2


@numba.njit(cache=True, inline="always")
def _quotient_rule(grad, lam, gWx, gWy, total):
    """∇λ_i = (∇w_i - λ_i ∇W) / W, in place: grad (m, 2) holds ∇w_i on entry."""
    for i in range(lam.shape[0]):
        grad[i, 0] = (grad[i, 0] - lam[i] * gWx) / total
        grad[i, 1] = (grad[i, 1] - lam[i] * gWy) / total


@numba.njit(nogil=True, cache=True)
def _mean_value(points, code, index, verts, with_grad):
    n_pts, m = points.shape[0], verts.shape[0]
    alpha = np.zeros((n_pts, m))
    grad = np.zeros((n_pts, m, 2)) if with_grad else np.zeros((1, 1, 2))
    for q in range(n_pts):
        px, py = points[q, 0], points[q, 1]
        if code[q] == ON_VERTEX:
            alpha[q, index[q]] = 1.0
            continue
        sx = np.empty(m)
        sy = np.empty(m)
        r = np.empty(m)
        for i in range(m):
            sx[i] = verts[i, 0] - px
            sy[i] = verts[i, 1] - py
            r[i] = math.hypot(sx[i], sy[i])
        on_edge = code[q] == ON_EDGE
        k = index[q]
        tk = np.empty(m)  # tan(α_i / 2), or its product with u = cot(α_k / 2) on edge k
        for i in range(m):
            j = i + 1 if i + 1 < m else 0
            if on_edge and i == k:
                tk[i] = 0.0  # placeholder: t_k u = 1 is handled below
            else:
                tk[i] = _half_tan(sx[i], sy[i], sx[j], sy[j], r[i], r[j])
        if not on_edge:
            total = 0.0
            for i in range(m):
                w = (tk[i - 1] + tk[i]) / r[i]
                alpha[q, i] = w
                total += w
            for i in range(m):
                alpha[q, i] /= total
            if with_grad:
                # ∇t_i, then ∇w_i = (∇t_{i-1} + ∇t_i)/r_i + (t_{i-1} + t_i) s_i / r_i³
                gtx = np.empty(m)
                gty = np.empty(m)
                for i in range(m):
                    j = i + 1 if i + 1 < m else 0
                    ax = sy[j] / (r[j] * r[j]) - sy[i] / (r[i] * r[i])
                    ay = -sx[j] / (r[j] * r[j]) + sx[i] / (r[i] * r[i])
                    f = 0.5 * (1.0 + tk[i] * tk[i])
                    gtx[i], gty[i] = f * ax, f * ay
                gWx = 0.0
                gWy = 0.0
                for i in range(m):
                    tt = tk[i - 1] + tk[i]
                    gx = (gtx[i - 1] + gtx[i]) / r[i] + tt * sx[i] / r[i] ** 3
                    gy = (gty[i - 1] + gty[i]) / r[i] + tt * sy[i] / r[i] ** 3
                    grad[q, i, 0], grad[q, i, 1] = gx, gy
                    gWx += gx
                    gWy += gy
                _quotient_rule(grad[q], alpha[q], gWx, gWy, total)
            continue
        # ---- on the open edge k: limits with u = cot(α_k/2) = 0
        kn = k + 1 if k + 1 < m else 0
        total = 1.0 / r[k] + 1.0 / r[kn]
        alpha[q, k] = (1.0 / r[k]) / total
        alpha[q, kn] = (1.0 / r[kn]) / total
        if with_grad:
            # ∇u = -∇α_k / 2
            gux = -0.5 * (sy[kn] / (r[kn] * r[kn]) - sy[k] / (r[k] * r[k]))
            guy = -0.5 * (-sx[kn] / (r[kn] * r[kn]) + sx[k] / (r[k] * r[k]))
            gWx = 0.0
            gWy = 0.0
            for i in range(m):
                # N_i = (t_{i-1} u + t_i u) / r_i with t_k u = 1: at u = 0 only t_j ∇u survives
                prev = i - 1 if i > 0 else m - 1
                coef = 0.0
                if prev != k:
                    coef += tk[prev]
                if i != k:
                    coef += tk[i]
                gx = coef * gux / r[i]
                gy = coef * guy / r[i]
                if i == k or i == kn:  # the constant 1 in N_k, N_{k+1}: gradient of 1 / r_i
                    gx += sx[i] / r[i] ** 3
                    gy += sy[i] / r[i] ** 3
                grad[q, i, 0], grad[q, i, 1] = gx, gy
                gWx += gx
                gWy += gy
            _quotient_rule(grad[q], alpha[q], gWx, gWy, total)
    return alpha, grad
