r"""Numba kernels of the mean value schemes (``mean_value`` and ``hermite_mean_value``).

The formulas are stated in the docstrings of :mod:`coords.schemes.mean_value` and
:mod:`coords.schemes.hermite_mean_value` (equation numbers refer to the latter); the scheme
modules hold the classes, their options and the set-up, this module the per-point loops.  The
mean value weights and their gradients (:func:`half_tan`, :func:`weight_gradients`) are shared.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..geometry import ON_EDGE, ON_VERTEX

#: A panel is integrated as it is when its length is at most KAPPA times its distance to x (and,
#: for base panels, to the singularities of J).  The n-point Gauss-Legendre error then falls
#: like ρ^(-2n), ρ ≈ 4.6 for the Bernstein ellipse through the nearest pole; measured: about
#: 250x smaller per two more nodes (accuracy table of HermiteMeanValue).
KAPPA = 1.0
#: Panels shorter than this fraction of the edge are never split further.
MIN_PANEL = 1e-15
#: Depth of the bisection stack of one base panel.
STACK = 256


# ---------------------------------------------------------------------- mean value
@numba.njit(cache=True, inline="always")
def half_tan(sx, sy, tx, ty, ri, rj):
    """tan(α/2) of the signed angle from s to t, in the cancellation-free form."""
    area2 = sx * ty - sy * tx
    dot = sx * tx + sy * ty
    if dot > 0.0:
        return area2 / (ri * rj + dot)
    return (ri * rj - dot) / area2


@numba.njit(cache=True, inline="always")
def quotient_rule(grad, lam, gWx, gWy, total):
    """∇λ_i = (∇w_i - λ_i ∇W) / W, in place: grad (m, 2) holds ∇w_i on entry."""
    for i in range(lam.shape[0]):
        grad[i, 0] = (grad[i, 0] - lam[i] * gWx) / total
        grad[i, 1] = (grad[i, 1] - lam[i] * gWy) / total


@numba.njit(nogil=True, cache=True)
def mean_value(points, code, index, verts, with_grad):
    """Mean value coordinates α (N, m) and, if ``with_grad``, their gradients (N, m, 2)
    (:mod:`coords.schemes.mean_value`); rows of ``ON_VERTEX`` and ``ON_EDGE`` points are the
    exact boundary values and inner limits."""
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
                tk[i] = half_tan(sx[i], sy[i], sx[j], sy[j], r[i], r[j])
        if not on_edge:
            total = 0.0
            for i in range(m):
                w = (tk[i - 1] + tk[i]) / r[i]
                alpha[q, i] = w
                total += w
            for i in range(m):
                alpha[q, i] /= total
            if with_grad:
                gtx = np.empty(m)
                gty = np.empty(m)
                gWx, gWy = weight_gradients(sx, sy, r, tk, 1.0, gtx, gty, grad[q, :, 0], grad[q, :, 1])
                quotient_rule(grad[q], alpha[q], gWx, gWy, total)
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
            quotient_rule(grad[q], alpha[q], gWx, gWy, total)
    return alpha, grad


@numba.njit(cache=True, inline="always")
def weight_gradients(sx, sy, r, t, sigma, gtx, gty, gwx, gwy):
    """Gradients of the half-angle tangents and of the mean value weights, in place.

    With ``s_i = v_i - x``, ``r_i = |s_i|``, ``t_i = σ tan(θ_i/2)`` (θ_i the signed angle of edge
    i seen from x) and ``w_i = (t_{i-1} + t_i) / r_i``::

        ∇t_i = σ (1 + t_i²)/2 ∇θ_i,   ∇θ_i = rot(s_{i+1})/r_{i+1}² - rot(s_i)/r_i²,
        ∇w_i = (∇t_{i-1} + ∇t_i)/r_i + (t_{i-1} + t_i) s_i / r_i³,

    ``rot(s) = (s_y, -s_x)`` (Hormann and Floater 2006).

    Parameters
    ----------
    sx, sy, r, t : (m,) float
        ``s_i``, ``r_i`` and ``t_i``.
    sigma : float
        σ = ±1, the factor in ``t_i`` (1 for plain ``tan(θ_i/2)``).
    gtx, gty, gwx, gwy : (m,) float
        Outputs: ``∇t_i`` and ``∇w_i`` (x and y components).

    Returns
    -------
    (float, float)
        ``∇Σ_i w_i``.
    """
    m = r.shape[0]
    for i in range(m):
        j = i + 1 if i + 1 < m else 0
        ax = sy[j] / (r[j] * r[j]) - sy[i] / (r[i] * r[i])
        ay = -sx[j] / (r[j] * r[j]) + sx[i] / (r[i] * r[i])
        f = 0.5 * sigma * (1.0 + t[i] * t[i])
        gtx[i], gty[i] = f * ax, f * ay
    gWx = 0.0
    gWy = 0.0
    for i in range(m):
        tt = t[i - 1] + t[i]
        r3 = r[i] * r[i] * r[i]
        gx = (gtx[i - 1] + gtx[i]) / r[i] + tt * sx[i] / r3
        gy = (gty[i - 1] + gty[i]) / r[i] + tt * sy[i] / r3
        gwx[i] = gx
        gwy[i] = gy
        gWx += gx
        gWy += gy
    return gWx, gWy


# ---------------------------------------------------------------------- Hermite mean value
@numba.njit(cache=True)
def tabulate_J(verts, tangents, lengths, sigma, panel_start, panel_a, panel_b, gl_x, levels):
    """J at the nodes of every base panel's bisection tree, (P T n, m), T = 2^(levels+1) - 1.

    Tree node t of base panel p (heap order: children of t are 2t + 1, 2t + 2) covers the
    ``t - (2^l - 1)``-th of the ``2^l`` equal parts of the panel, l its level.
    """
    m, n = verts.shape[0], gl_x.shape[0]
    T = 2 ** (levels + 1) - 1
    node_J = np.empty((panel_a.shape[0] * T * n, m))
    work = np.empty((4, m))
    for k in range(m):
        for p in range(panel_start[k], panel_start[k + 1]):
            a, b = panel_a[p], panel_b[p]
            for t in range(T):
                level = 0
                while 2 ** (level + 1) - 1 <= t:
                    level += 1
                part = t - (2 ** level - 1)
                h = (b - a) / 2 ** level
                lo = a + part * h
                for g in range(n):
                    edge_J(k, lo + h * gl_x[g], verts, tangents, lengths, sigma, work,
                            node_J[(p * T + t) * n + g])
    return node_J


@numba.njit(nogil=True, cache=True)
def edge_J(k, s, verts, tangents, lengths, sigma, work, out):
    """J_i(y), y = v_k + s e_k, for all i into ``out`` (m,) (module docstring Eq. 4).

    ``work`` is (4, m) scratch.  τ_{k-1} and τ_{k+1} use the unit edge direction in place of
    ``v_k - y`` and ``v_{k+1} - y`` (parallel to it), so s = 0 and s = 1 are exact.
    """
    m = verts.shape[0]
    k1 = k + 1 if k + 1 < m else 0
    k2 = k1 + 1 if k1 + 1 < m else 0
    km = k - 1 if k > 0 else m - 1
    c = lengths[k]
    ux, uy = tangents[k, 0], tangents[k, 1]
    yx = verts[k, 0] + s * c * ux
    yy = verts[k, 1] + s * c * uy
    sx, sy, r, tau = work[0], work[1], work[2], work[3]
    for j in range(m):
        sx[j] = verts[j, 0] - yx
        sy[j] = verts[j, 1] - yy
        r[j] = math.hypot(sx[j], sy[j])
    for j in range(m):
        jn = j + 1 if j + 1 < m else 0
        if j == k:
            tau[j] = 0.0
        elif j == km:  # from v_{k-1} - y to v_k - y, which points along -u
            tau[j] = sigma * half_tan(sx[j], sy[j], -ux, -uy, r[j], 1.0)
        elif j == k1:  # from v_{k+1} - y, along +u, to v_{k+2} - y
            tau[j] = sigma * half_tan(ux, uy, sx[k2], sy[k2], 1.0, r[k2])
        else:
            tau[j] = sigma * half_tan(sx[j], sy[j], sx[jn], sy[jn], r[j], r[jn])
    total = 0.0
    for j in range(m):
        if j == k or j == k1:
            out[j] = 0.0
        else:
            a = (tau[j - 1] + tau[j]) / r[j]
            out[j] = a
            total += a
    d = (tau[km] - tau[k1]) / c
    out[k] = -(1.0 - s) * total + d
    out[k1] = -s * total - d


@numba.njit(nogil=True, cache=True, inline="always")
def _panel_distance(X, Y, a, b, c):
    """Distance from the edge-local point (X, Y) to the panel [a c, b c] x {0}."""
    lo, hi = a * c, b * c
    dx = lo - X if X < lo else (X - hi if X > hi else 0.0)
    return math.sqrt(dx * dx + Y * Y)


@numba.njit(nogil=True, cache=True, inline="always")
def _accumulate(px, py, vkx, vky, ex, ey, s, wgt, C, gCx, gCy, Jrow, c0, acc, gacc, with_grad):
    """Add the node's share of Eq. (1), ``w C R^-3 (J - c0)``, and of its gradient."""
    m = Jrow.shape[0]
    dx = vkx + s * ex - px  # p(s) - x
    dy = vky + s * ey - py
    R2 = dx * dx + dy * dy
    iR = 1.0 / math.sqrt(R2)
    iR3 = iR * iR * iR
    kval = wgt * C * iR3
    for i in range(m):
        acc[i] += kval * (Jrow[i] - c0[i])
    if with_grad:
        # ∇_x (C R^-3) = ∇C R^-3 + 3 C (p - x) R^-5
        f = 3.0 * C * iR3 * iR * iR
        kgx = wgt * (gCx * iR3 + f * dx)
        kgy = wgt * (gCy * iR3 + f * dy)
        for i in range(m):
            dJ = Jrow[i] - c0[i]
            gacc[i, 0] += kgx * dJ
            gacc[i, 1] += kgy * dJ


@numba.njit(nogil=True, cache=True)
def hermite_mean_value(points, code, index, verts, tangents, normals, lengths, sigma, gl_x, gl_w,
                        panel_start, panel_a, panel_b, levels, node_J, mid_J, with_grad):
    """α, β (N, m) and, if ``with_grad``, their gradients (N, m, 2) (module docstring Eq. 3)."""
    n_pts, m = points.shape[0], verts.shape[0]
    n_gl = gl_x.shape[0]
    alpha = np.zeros((n_pts, m))
    beta = np.zeros((n_pts, m))
    gshape = n_pts if with_grad else 1
    grad_a = np.zeros((gshape, m, 2))
    grad_b = np.zeros((gshape, m, 2))
    # per-vertex scratch of one point: the rows of one allocation
    sx, sy, r, tau, gtx, gty, w, gwx, gwy, kex, gkx, gky, K, Jrow = np.empty((14, m))
    gK = np.empty((m, 2))
    work = np.empty((4, m))
    stack_a = np.empty(STACK)
    stack_b = np.empty(STACK)
    stack_t = np.empty(STACK, np.int64)
    n_tree = 2 ** (levels + 1) - 1
    for q in range(n_pts):
        px, py = points[q, 0], points[q, 1]
        cq, iq = code[q], index[q]
        if cq == ON_VERTEX:
            alpha[q, iq] = 1.0
            continue
        for i in range(m):
            sx[i] = verts[i, 0] - px
            sy[i] = verts[i, 1] - py
            r[i] = math.hypot(sx[i], sy[i])
        if cq == ON_EDGE:
            # the hats (as the mean value limit) and β = 0; gradients: the Hermite limits
            kn = iq + 1 if iq + 1 < m else 0
            alpha[q, iq] = r[kn] / (r[iq] + r[kn])
            alpha[q, kn] = r[iq] / (r[iq] + r[kn])
            if with_grad:
                c = lengths[iq]
                grad_a[q, iq, 0] = -tangents[iq, 0] / c
                grad_a[q, iq, 1] = -tangents[iq, 1] / c
                grad_a[q, kn, 0] = tangents[iq, 0] / c
                grad_a[q, kn, 1] = tangents[iq, 1] / c
                grad_b[q, iq, 0] = normals[iq, 0]
                grad_b[q, iq, 1] = normals[iq, 1]
            continue
        # ---- mean value part: τ_i, w_i = (τ_{i-1} + τ_i)/r_i, φ = Σ w > 0 inside
        for i in range(m):
            j = i + 1 if i + 1 < m else 0
            tau[i] = sigma * half_tan(sx[i], sy[i], sx[j], sy[j], r[i], r[j])
        phi = 0.0
        for i in range(m):
            w[i] = (tau[i - 1] + tau[i]) / r[i]
            phi += w[i]
        psi = 1.0 / phi
        psi2 = psi * psi
        for i in range(m):
            j = i + 1 if i + 1 < m else 0
            kex[i] = tau[i] * (1.0 / r[i] + 1.0 / r[j])  # Eq. (2)
        if with_grad:
            gphix, gphiy = weight_gradients(sx, sy, r, tau, sigma, gtx, gty, gwx, gwy)
            for i in range(m):
                j = i + 1 if i + 1 < m else 0
                inv = 1.0 / r[i] + 1.0 / r[j]
                ri3 = r[i] * r[i] * r[i]
                rj3 = r[j] * r[j] * r[j]
                gkx[i] = gtx[i] * inv + tau[i] * (sx[i] / ri3 + sx[j] / rj3)
                gky[i] = gty[i] * inv + tau[i] * (sy[i] / ri3 + sy[j] / rj3)
        # ---- K[J_i] (Eq. 1): closed-form constant part plus composite Gauss-Legendre
        for i in range(m):
            K[i] = 0.0
            gK[i, 0] = 0.0
            gK[i, 1] = 0.0
        for k in range(m):
            k1 = k + 1 if k + 1 < m else 0
            c = lengths[k]
            ux, uy = tangents[k, 0], tangents[k, 1]
            ex, ey = c * ux, c * uy
            C = sigma * (sx[k] * sy[k1] - sy[k] * sx[k1])
            gCx, gCy = -sigma * ey, sigma * ex
            X = -(sx[k] * ux + sy[k] * uy)  # (x - v_k)·u
            Y = -(sx[k] * normals[k, 0] + sy[k] * normals[k, 1])
            c0 = mid_J[k]
            for i in range(m):
                K[i] += c0[i] * kex[k]
                if with_grad:
                    gK[i, 0] += c0[i] * gkx[k]
                    gK[i, 1] += c0[i] * gky[k]
            vkx, vky = verts[k, 0], verts[k, 1]
            for p in range(panel_start[k], panel_start[k + 1]):
                # bisect until every panel is no longer than KAPPA times its distance to x
                stack_a[0], stack_b[0], stack_t[0] = panel_a[p], panel_b[p], 0
                top = 1
                while top > 0:
                    top -= 1
                    a, b, t = stack_a[top], stack_b[top], stack_t[top]
                    length = b - a
                    if (length * c <= KAPPA * _panel_distance(X, Y, a, b, c)
                            or length <= MIN_PANEL or top + 2 > STACK):
                        for g in range(n_gl):
                            s = a + length * gl_x[g]
                            if t >= 0:
                                row = node_J[(p * n_tree + t) * n_gl + g]
                            else:
                                edge_J(k, s, verts, tangents, lengths, sigma, work, Jrow)
                                row = Jrow
                            _accumulate(px, py, vkx, vky, ex, ey, s, length * gl_w[g], C, gCx,
                                        gCy, row, c0, K, gK, with_grad)
                        continue
                    half = 0.5 * (a + b)
                    t1 = 2 * t + 1 if 0 <= t and 2 * t + 2 < n_tree else -1
                    stack_a[top], stack_b[top], stack_t[top] = a, half, t1
                    stack_a[top + 1], stack_b[top + 1] = half, b
                    stack_t[top + 1] = t1 + 1 if t1 >= 0 else -1
                    top += 2
        for i in range(m):
            alpha[q, i] = w[i] * psi - psi2 * K[i]
            beta[q, i] = 2.0 * psi2 * kex[i]
        if with_grad:
            # ∇λ_i = (∇w_i - λ_i ∇φ)/φ,  ∇ψ² = -2 ψ³ ∇φ
            gp2x = -2.0 * psi2 * psi * gphix
            gp2y = -2.0 * psi2 * psi * gphiy
            for i in range(m):
                lam = w[i] * psi
                grad_a[q, i, 0] = (gwx[i] - lam * gphix) * psi - gp2x * K[i] - psi2 * gK[i, 0]
                grad_a[q, i, 1] = (gwy[i] - lam * gphiy) * psi - gp2y * K[i] - psi2 * gK[i, 1]
                grad_b[q, i, 0] = 2.0 * (gp2x * kex[i] + psi2 * gkx[i])
                grad_b[q, i, 1] = 2.0 * (gp2y * kex[i] + psi2 * gky[i])
    return alpha, beta, grad_a, grad_b


__all__ = ["KAPPA", "MIN_PANEL", "STACK", "edge_J", "half_tan", "hermite_mean_value", "mean_value",
           "quotient_rule", "tabulate_J", "weight_gradients"]
