r"""Hermite mean value coordinates for simple polygons (Dyken and Floater, CAGD 2009).

Transfinite mean value interpolation (Dyken and Floater 2009; paper Sec. 2.2, Figs. 2-3) with
``ρ_j(x, θ)`` the distances of the boundary crossings of the ray from x in direction θ::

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

import numpy as np

from .._validate import as_real_array, integer
from ..kernels.mean_value import KAPPA, edge_J, hermite_mean_value, tabulate_J
from ..options import Option
from ..scheme import Scheme, register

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

    Other Parameters
    ----------------
    quadrature_order : int, default 12
        Gauss-Legendre nodes per panel of the composite quadrature of the integrals K (module
        docstring Eq. 1), 2 to 64.  Only α depends on it (β is in closed form).  Measured
        maximum error of α, and of the gradients times the diameter, against the same
        quadrature with 40 nodes (itself checked against ``scipy.integrate.quad_vec`` to
        1e-13), over 200 interior points and points 1e-2 to 1e-12 (relative to the diameter)
        from edges and vertices of the square, L-shape, star and comb; and the CPU time for 10^4
        interior points of the 10-vertex star, values only, one thread (gradients: ~1.5x), relative
        to the default order's (docs/schemes.md, "Set-up cost", has the times):

        =====  =======  =======  =======  =======  =======  =======
        order  4        6        8        10       12       16
        α      1.3e-06  5.6e-09  2.1e-11  7.3e-14  5.6e-16  5.6e-16
        ∇α     3.8e-04  1.8e-06  5.4e-09  2.8e-11  7.2e-14  9.6e-14
        time   0.44     0.56     0.72     0.89     1        1.4
        =====  =======  =======  =======  =======  =======  =======

        The largest errors are at interior points (near the boundary ψ² ~ distance² damps
        them); the ∇ row is for interior and 1e-2 points, nearer the boundary rounding
        dominates (Notes).  The default 12 is the smallest order whose error is at rounding
        level.  Reproduce the error rows with ``cd tests && python test_hermite_mean_value.py``.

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
        self._node_J = tabulate_J(self._verts, self._tangents, self._lengths, self._sigma,
                                   self._panel_start, self._panel_a, self._panel_b, self._gl_x,
                                   levels)
        self._mid_J = np.empty((cage.m, cage.m))
        work = np.empty((4, cage.m))
        for k in range(cage.m):
            edge_J(k, 0.5, self._verts, self._tangents, self._lengths, self._sigma, work,
                    self._mid_J[k])

    def _floats_per_point(self, derivatives):
        return 2 * self.cage.m * (1 + 2 * derivatives) + 8 * self.cage.m

    def _evaluate(self, points, code, index, t, derivatives):
        alpha, beta, grad_a, grad_b = hermite_mean_value(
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
            edge_J(k, value, self._verts, self._tangents, self._lengths, self._sigma,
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
