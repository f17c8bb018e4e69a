r"""Hermite mean value coordinates for simple polygons (Dyken and Floater, CAGD 2009).

Transfinite mean value interpolation (math note Sec. 5) with ``ρ_j(x, θ)`` the distances of the
boundary crossings of the ray from x in direction θ::

    φ(x) = ∫ Σ_j (-1)^(j-1) / ρ_j dθ,      ψ = 1 / φ,
    g0[u](x) = ψ K[u](x),                   K[u](x) = ∫ Σ_j (-1)^(j-1) u(p_j) / ρ_j dθ,
    g = g0[f] + ψ g0[h],                    h = (∂f/∂n - ∂g0[f]/∂n) / (∂ψ/∂n),

and ``∂ψ/∂n = 1/2`` on open edges (n the inward normal).  For a polygon, with ``s_i = v_i - x``,
``r_i = |s_i|``, ``τ_i = σ tan(θ_i/2)`` (θ_i the signed angle of edge i seen from x, σ = +1
for counter-clockwise cages and -1 for clockwise ones, so that every τ is the value the
counter-clockwise relabelling would give)::

    φ = Σ_i (τ_{i-1} + τ_i) / r_i,          λ_i = (τ_{i-1} + τ_i) / (r_i φ)      (mean value)
    K[u] = Σ_k σ cross(s_k, s_{k+1}) ∫_0^1 u(v_k + s e_k) |v_k + s e_k - x|^-3 ds       (1)
    K[χ_k] = τ_k (1/r_k + 1/r_{k+1})                                                 (2)
    α_i = λ_i - ψ² K[J_i],    β_k = 2 ψ² K[χ_k] = 2 ψ² τ_k (1/r_k + 1/r_{k+1})         (3)

with ``χ_k`` the indicator of edge k and ``J_i = 2 ∂λ_i/∂n`` on the boundary: for y on edge k at
parameter s, ``ℓ`` the boundary hat functions and τ, r evaluated at y,

    J_i(y) = Σ_{j≠k} τ_j [(δ_ij - ℓ_i)/r_j + (δ_i,j+1 - ℓ_i)/r_{j+1}]                      (4)
           = a_i - ℓ_i Σ_l a_l + (τ_{k-1} - τ_{k+1})(δ_ik - δ_i,k+1) / c_k,

``a_j = (τ_{j-1} + τ_j)/r_j`` for ``j ∉ {k, k+1}`` (0 otherwise).  The second form cancels the
``1/r_k`` and ``1/r_{k+1}`` singularities analytically (``(1 - ℓ_k)/r_k = 1/c_k``); ``τ_{k-1}``
and ``τ_{k+1}`` are computed from the direction of the edge, so (4) is exact up to and
including the end points.  Every formula here was checked numerically
(``tests/test_hermite_mean_value.py``): (4) against the exact on-edge gradient of
``mean_value``, (1)-(3) against ``scipy.integrate.quad_vec``, and the Hermite conditions
``g → f``, ``∂g/∂n → d`` on convex, non-convex (three ray crossings) and clockwise cages.

Quadrature of (1).  ``J`` is analytic on every closed edge; its complex singularities lie near
the other vertices and where other edges cross the edge's line.  The kernel is nearly singular
when x is close to the edge.  Each edge is first bisected into base panels no longer than
their distance to J's singularities, with ``quadrature_order`` Gauss-Legendre nodes each.  For
each x, every panel longer than ``KAPPA`` times its distance to x is bisected, recursively: the
panels are graded geometrically towards the projection of x, their number grows like
``log(edge / distance)`` near the boundary, and the relative accuracy of (1) does not degrade
there.  ``J`` is tabulated once on the nodes of the base panels and of their first bisections
(within a fixed memory budget); only deeper panels, needed close to the boundary, evaluate it
on the fly.

Exact identities.  ``Σ_i J_i = 0`` and ``Σ_i J_i v_i = 2 n_k`` hold pointwise on edge k (the
mean value coordinates reproduce affine functions).  The quadrature is applied to
``J_i - J_i(y_k)`` (``y_k`` the midpoint of edge k) and ``J_i(y_k) K[χ_k]`` is added in closed
form (2), so partition of unity and linear precision hold to rounding, independently of the
quadrature error, which only enters the values of the individual α, β.

Boundary.  On an edge the limits are the hat functions and β = 0; at a vertex α = e_i, β = 0;
both are set exactly (no offset).  The gradient on an open edge is the Hermite limit: the
tangential derivative of the hats, zero normal derivative of α, and ``∂β_j/∂n = δ_jk`` on edge k.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .._validate import as_real_array, integer
from ..cage import ON_EDGE, ON_VERTEX
from ..registry import Option, Scheme, register
from .mean_value import _half_tan

#: A panel is integrated as it is when its length is at most KAPPA times its distance to x (and,
#: for base panels, to the singularities of J).  The n-point Gauss-Legendre error then falls
#: like ρ^(-2n), ρ ≈ 4.6 for the Bernstein ellipse through the nearest pole; measured: about
#: 250x smaller per two more nodes (accuracy table of HermiteMeanValue).
KAPPA = 1.0
#: Panels shorter than this fraction of the edge are never split further.
_MIN_PANEL = 1e-15
_STACK = 256
#: J is tabulated on bisections of the base panels down to this depth, within _TABLE_FLOATS.
_MAX_LEVELS = 10
_TABLE_FLOATS = 2**20  # 8 MB


def _order(value, name):
    return integer(value, name, minimum=2, maximum=64)


@register
class HermiteMeanValue(Scheme):
    r"""Hermite mean value coordinates α, β (Dyken and Floater 2009; module docstring Eq. 3).

    ``g(x) = Σ_i α_i(x) f_i + Σ_k β_k(x) d_k`` interpolates piecewise-linear values ``f`` (hat
    functions, ``f_i`` at vertex i) and the inward normal derivative ``d_k`` on edge k.

    Options
    -------
    quadrature_order : int, default 12
        Gauss-Legendre nodes per panel of the composite quadrature of the integrals K (module
        docstring Eq. 1), 2 to 64.  Only α depends on it (β is in closed form).  Measured
        maximum error of α, and of the gradients times the diameter, against the same
        quadrature with 40 nodes (itself checked against ``scipy.integrate.quad_vec`` to
        1e-13), over 200 interior points and points 1e-2 to 1e-12 (relative to the diameter)
        from edges and vertices of the square, L-shape, star and comb; and CPU time for 10^4
        interior points of the 10-vertex star, values only, one thread (gradients: ~1.5x):

        =====  =======  =======  =======  =======  =======  =======
        order  4        6        8        10       12       16
        α      1.3e-06  5.6e-09  2.1e-11  7.3e-14  5.6e-16  5.6e-16
        ∇α     3.8e-04  1.8e-06  5.4e-09  2.8e-11  7.2e-14  9.6e-14
        time   40 ms    50 ms    65 ms    80 ms    90 ms    125 ms
        =====  =======  =======  =======  =======  =======  =======

        The largest errors are at interior points (near the boundary ψ² ~ distance² damps
        them); the ∇ row is for interior and 1e-2 points, nearer the boundary rounding
        dominates (Notes).  The default 12 is the smallest order whose error is at rounding
        level.  Reproduce the table with ``cd tests && python test_hermite_mean_value.py``.

    Notes
    -----
    Exact to rounding (``tolerance`` = 5e-14; measured worst 5e-15 over the built-in cages
    and 300 random simple polygons, at interior points, points 1e-12 from the edges, on edges
    and at vertices): partition of unity Σα = 1, linear precision
    ``Σ α_i v_i + Σ β_k n_k = x``, α = hat functions and β = 0 on the boundary (Lagrange and
    edge interpolation).  These do not depend on the quadrature.  The Hermite condition
    ``∂g/∂n → d`` is a limit: measured in the tests, it converges like O(distance).

    Gradients (``derivatives=1``) are analytic (the integrand of Eq. 1 differentiated under
    the integral) and checked against finite differences; on open edges they are the Hermite
    limits, which the interior gradients approach like O(distance).  Within a distance δ of
    the boundary, rounding limits the gradient's accuracy to about 1e-16 diameter / δ
    (measured 4e-5 at δ = 1e-12 diameter), as for ``mean_value``: its O(1/δ) terms cancel.
    Not non-negative: α and β change sign, notably on non-convex cages (paper Fig. 3).
    """

    name = "hermite_mean_value"
    hermite = True
    lagrange = True
    edge_interpolating = True
    linear_precision = True
    nonnegative = False
    max_derivative = 1
    smooth = True
    tolerance = 5e-14
    options = {
        "quadrature_order": Option(12, _order, "Gauss-Legendre nodes per quadrature panel (2-64)"),
    }

    def _precompute(self, quadrature_order):
        cage = self.cage
        self._sigma = 1.0 if cage.is_ccw else -1.0
        self._verts = np.ascontiguousarray(cage.vertices)
        self._tangents = np.ascontiguousarray(cage.tangents)
        self._normals = np.ascontiguousarray(cage.normals)
        self._lengths = np.ascontiguousarray(cage.edge_lengths)
        x, w = np.polynomial.legendre.leggauss(quadrature_order)
        self._gl_x = (x + 1.0) / 2.0  # nodes and weights on [0, 1]
        self._gl_w = w / 2.0
        panels = _base_panels(self._verts, self._lengths)
        self._panel_start = np.concatenate([[0], np.cumsum([len(p) for p in panels])]).astype(np.int64)
        self._panel_a = np.ascontiguousarray(np.concatenate([p[:, 0] for p in panels]))
        self._panel_b = np.ascontiguousarray(np.concatenate([p[:, 1] for p in panels]))
        # J on the nodes of every base panel and of its bisections down to `levels` (heap
        # order), within a fixed memory budget; deeper panels evaluate J on the fly
        per_tree = len(self._panel_a) * quadrature_order * cage.m
        levels = 0
        while levels < _MAX_LEVELS and per_tree * (2 ** (levels + 2) - 1) <= _TABLE_FLOATS:
            levels += 1
        self._levels = levels
        self._node_J = _tabulate_J(self._verts, self._tangents, self._lengths, self._sigma,
                                   self._panel_start, self._panel_a, self._panel_b, self._gl_x,
                                   levels)
        self._mid_J = np.empty((cage.m, cage.m))
        work = np.empty((4, cage.m))
        for k in range(cage.m):
            _edge_J(k, 0.5, self._verts, self._tangents, self._lengths, self._sigma, work,
                    self._mid_J[k])

    def _floats_per_point(self, derivatives):
        return 2 * self.cage.m * (1 + 2 * derivatives) + 8 * self.cage.m

    def _evaluate(self, points, code, index, t, derivatives):
        alpha, beta, grad_a, grad_b = _hermite_mean_value(
            np.ascontiguousarray(points), code.astype(np.int64), index.astype(np.int64),
            self._verts, self._tangents, self._normals, self._lengths, self._sigma,
            self._gl_x, self._gl_w, self._panel_start, self._panel_a, self._panel_b,
            self._levels, self._node_J, self._mid_J, derivatives >= 1,
        )
        out = {"alpha": alpha, "beta": beta}
        if derivatives >= 1:
            out["grad_alpha"] = grad_a
            out["grad_beta"] = grad_b
        return out

    def boundary_J(self, edge: int, s) -> np.ndarray:
        """``J_i = 2 ∂λ_i/∂n`` (module docstring Eq. 4) at points of one edge.

        Parameters
        ----------
        edge : int
            Edge index k, ``0 <= k < m``.
        s : (K,) array_like of float
            Parameters along the edge in [0, 1] (end points included: one-sided limits).

        Returns
        -------
        (K, m) float
        """
        k = integer(edge, "edge", minimum=0, maximum=self.cage.m - 1)
        s = as_real_array(s, "s")
        if s.ndim != 1:
            raise ValueError(f"s must have shape (K,), got shape {s.shape}")
        if not (np.isfinite(s).all() and (s >= 0).all() and (s <= 1).all()):
            raise ValueError("s must hold finite edge parameters in [0, 1]")
        m = self.cage.m
        out = np.empty((len(s), m))
        work = np.empty((4, m))
        for row, value in enumerate(s):
            _edge_J(k, value, self._verts, self._tangents, self._lengths, self._sigma,
                    work, out[row])
        return out


# ---------------------------------------------------------------------- set-up
def _singular_points(verts, k):
    """Points near which J on edge k (Eq. 4), continued to complex parameters, is singular.

    Branch points of ``r_j = |v_j - y|`` lie at about the distance of ``v_j`` from the edge,
    for every vertex ``j ∉ {k, k+1}``; ``τ_j`` is singular where y crosses edge j, i.e. where a
    non-adjacent edge crosses the line of edge k.  Everything else in (4) is analytic, including
    the end points of the edge (the ``1/r_k``, ``1/r_{k+1}`` terms cancel analytically).
    """
    m = len(verts)
    a, b = verts[k], verts[(k + 1) % m]
    u = b - a
    points = [verts[j] for j in range(m) if j not in (k, (k + 1) % m)]
    for j in range(m):
        if j in (k, (k - 1) % m, (k + 1) % m):
            continue
        c, d = verts[j], verts[(j + 1) % m]
        side_c = u[0] * (c - a)[1] - u[1] * (c - a)[0]
        side_d = u[0] * (d - a)[1] - u[1] * (d - a)[0]
        if side_c * side_d < 0:  # edge j crosses the line of edge k
            points.append(c + side_c / (side_c - side_d) * (d - c))
    return np.array(points)


def _base_panels(verts, lengths):
    """Base panels of every edge: bisections of [0, 1] until each is at most KAPPA times its
    distance to the singular points of J (:func:`_singular_points`) long.

    Returns a list of (P_k, 2) arrays of panel end parameters.
    """
    m = len(verts)
    panels = []
    for k in range(m):
        a, e = verts[k], verts[(k + 1) % m] - verts[k]
        sing = _singular_points(verts, k)
        done, todo = [], [(0.0, 1.0, 0)]
        while todo:
            lo, hi, depth = todo.pop()
            p0, p1 = a + lo * e, a + hi * e
            seg = p1 - p0
            t = np.clip((sing - p0) @ seg / (seg @ seg), 0.0, 1.0)
            dist = np.hypot(*(sing - p0 - t[:, None] * seg).T).min()
            if (hi - lo) * lengths[k] <= KAPPA * dist or depth >= 40:
                done.append((lo, hi))
            else:
                mid = 0.5 * (lo + hi)
                todo += [(mid, hi, depth + 1), (lo, mid, depth + 1)]
        panels.append(np.array(sorted(done)))
    return panels


@numba.njit(cache=True)
def _tabulate_J(verts, tangents, lengths, sigma, panel_start, panel_a, panel_b, gl_x, levels):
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
                    _edge_J(k, lo + h * gl_x[g], verts, tangents, lengths, sigma, work,
                            node_J[(p * T + t) * n + g])
    return node_J


# ---------------------------------------------------------------------- kernels
@numba.njit(nogil=True, cache=True)
def _edge_J(k, s, verts, tangents, lengths, sigma, work, out):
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
            tau[j] = sigma * _half_tan(sx[j], sy[j], -ux, -uy, r[j], 1.0)
        elif j == k1:  # from v_{k+1} - y, along +u, to v_{k+2} - y
            tau[j] = sigma * _half_tan(ux, uy, sx[k2], sy[k2], 1.0, r[k2])
        else:
            tau[j] = sigma * _half_tan(sx[j], sy[j], sx[jn], sy[jn], r[j], r[jn])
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
def _hermite_mean_value(points, code, index, verts, tangents, normals, lengths, sigma, gl_x, gl_w,
                        panel_start, panel_a, panel_b, levels, node_J, mid_J, with_grad):
    """α, β (N, m) and, if ``with_grad``, their gradients (N, m, 2) (module docstring Eq. 3)."""
    n_pts, m = points.shape[0], verts.shape[0]
    n_gl = gl_x.shape[0]
    alpha = np.zeros((n_pts, m))
    beta = np.zeros((n_pts, m))
    gshape = n_pts if with_grad else 1
    grad_a = np.zeros((gshape, m, 2))
    grad_b = np.zeros((gshape, m, 2))
    sx = np.empty(m)
    sy = np.empty(m)
    r = np.empty(m)
    tau = np.empty(m)
    gtx = np.empty(m)
    gty = np.empty(m)
    w = np.empty(m)
    gwx = np.empty(m)
    gwy = np.empty(m)
    kex = np.empty(m)
    gkx = np.empty(m)
    gky = np.empty(m)
    K = np.empty(m)
    gK = np.empty((m, 2))
    Jrow = np.empty(m)
    work = np.empty((4, m))
    stack_a = np.empty(_STACK)
    stack_b = np.empty(_STACK)
    stack_t = np.empty(_STACK, np.int64)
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
            tau[i] = sigma * _half_tan(sx[i], sy[i], sx[j], sy[j], r[i], r[j])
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
            # ∇τ_i = σ (1 + t_i²)/2 ∇θ_i,  ∇θ_i = rot(s_{i+1})/r_{i+1}² - rot(s_i)/r_i²
            for i in range(m):
                j = i + 1 if i + 1 < m else 0
                ax = sy[j] / (r[j] * r[j]) - sy[i] / (r[i] * r[i])
                ay = -sx[j] / (r[j] * r[j]) + sx[i] / (r[i] * r[i])
                f = 0.5 * sigma * (1.0 + tau[i] * tau[i])
                gtx[i], gty[i] = f * ax, f * ay
            gphix = 0.0
            gphiy = 0.0
            for i in range(m):
                tt = tau[i - 1] + tau[i]
                r3 = r[i] * r[i] * r[i]
                gwx[i] = (gtx[i - 1] + gtx[i]) / r[i] + tt * sx[i] / r3
                gwy[i] = (gty[i - 1] + gty[i]) / r[i] + tt * sy[i] / r3
                gphix += gwx[i]
                gphiy += gwy[i]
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
                            or length <= _MIN_PANEL or top + 2 > _STACK):
                        for g in range(n_gl):
                            s = a + length * gl_x[g]
                            if t >= 0:
                                row = node_J[(p * n_tree + t) * n_gl + g]
                            else:
                                _edge_J(k, s, verts, tangents, lengths, sigma, work, Jrow)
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
