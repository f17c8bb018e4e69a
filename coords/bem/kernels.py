r"""Closed-form edge integrals of the boundary element method (paper Appendix A) and their
analytic first and second derivatives.

For one straight edge of length ``c`` in edge-local coordinates (the edge is ``[0, c] x {0}``,
the inward normal is ``+y``), with ``r1² = x² + y²``, ``r2² = (x - c)² + y²``,
``L1 = log r1²``, ``L2 = log r2²`` and the signed angle ``A = atan2(y c, x² - c x + y²)``
subtended by the edge, the six per-edge integrals are (``G_H = -log(r)/2π``,
``G_BH = -r²(log r - 1)/8π``, ``t = s/c`` the edge parameter, ``n`` the inward normal)::

    aH = ∫ ∂G_H/∂n ds      = A / 2π
    tH = ∫ t ∂G_H/∂n ds    = (2xA - y(L1 - L2)) / 4πc                       (φ̃_H)
    sH = -∫ G_H ds         = ((c - x)L2 + x L1 - 2c + 2yA) / 4π             (ψ_H)
    aB = ∫ ∂G_BH/∂n ds     = y (2Ay + x L1 - 3c + (c - x)L2) / 8π
    tB = ∫ t ∂G_BH/∂n ds   = (4Axy² - L2 y(x² - y² - c²) + L1 y(x² - y²) - 2yc(c + x)) / 16πc   (φ̃_BH)
    sB = -∫ G_BH ds        = (3 L1 x(3y² + x²) + 3 L2 (c - x)(c² - 2cx + 3y² + x²)
                              + 12 A y³ + 24(c²x - c x²) - 8c³ - 30 c y²) / 144π            (ψ_BH)

``ψ_H`` and ``ψ_BH`` carry a plus sign: with the inward normal the extracted paper text's minus
sign is wrong (identity reproduction, Eq. 5, pins it in the tests).

The first derivatives follow from integrating ∂/∂x by parts along the edge and from
``∂G/∂n = -∂G/∂y``; they are short::

    ∂x sH = (L1 - L2)/4π                 ∂y sH = aH
    ∂x tH = A/2πc - y/2πr2²              ∂y tH = (x - c)/2πr2² + (L2 - L1)/4πc
    ∂x aB = y(L1 - L2)/8π                ∂y aB = (4Ay + x L1 - 3c + (c - x)L2)/8π
    ∂x sB = (r1²(L1 - 2) - r2²(L2 - 2))/16π   ∂y sB = aB
    ∂x tB = aB/c - y(L2 - 1)/8π          ∂y tB = (8Axy - L2(x² - 3y² - c²) + L1(x² - 3y²) - 2c(c + x))/16πc

and ``Δ tB = tH``, ``Δ aB = aH``, ``Δ sB = sH`` (``ΔG_BH = G_H``), which the tests check.

Vertex functions (hat function of vertex i = t on edge i-1 and 1 - t on edge i)::

    φ_H,i  = tH_{i-1} + aH_i - tH_i        φ_BH,i = tB_{i-1} + aB_i - tB_i

Boundary limits are exact, not offsets: on the open edge j itself ``y = 0`` and ``A = π``
(the inner limit); at a vertex k, edges k-1 and k enter only through ``A_{k-1} + A_k``, whose
inner limit is ``2π - θ_k`` (θ_k the interior angle), split evenly; ``x log x → 0``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from ..geometry import ON_EDGE, ON_VERTEX

# The kernels below compare classification codes with the literals 1 (ON_EDGE) and 2
# (ON_VERTEX): with the named globals numba's fastmath code generation fuses differently and
# the BEM matrices moved by 3e-11 (relative).  Keep them in step with coords.geometry:
if (ON_EDGE, ON_VERTEX) != (1, 2):
    raise ImportError("coords.bem.kernels assumes ON_EDGE == 1 and ON_VERTEX == 2")

_PI = math.pi
_2PI = 2.0 * math.pi
_4PI = 4.0 * math.pi
_8PI = 8.0 * math.pi
_16PI = 16.0 * math.pi
_144PI = 144.0 * math.pi


# LLVM may fuse multiply-adds and use reciprocal multiplication; no assumption about NaN/inf.
_FAST = {"contract", "arcp", "nsz"}


@numba.njit(cache=True, inline="always")
def edge_values(x, y, c, ic, A, L1, L2):
    """The six per-edge integrals (aH, tH, sH, aB, tB, sB) in the edge frame (module docstring)."""
    x2, y2 = x * x, y * y
    aH = A / _2PI
    tH = (2.0 * x * A - y * (L1 - L2)) * ic / _4PI
    sH = ((c - x) * L2 + x * L1 - 2.0 * c + 2.0 * y * A) / _4PI
    aB = y * (2.0 * A * y + x * L1 - 3.0 * c + (c - x) * L2) / _8PI
    tB = (4.0 * A * x * y2 - L2 * y * (x2 - y2 - c * c) + L1 * y * (x2 - y2)
          - 2.0 * y * c * (c + x)) * ic / _16PI
    sB = (3.0 * L1 * x * (3.0 * y2 + x2)
          + 3.0 * L2 * (c - x) * (c * c - 2.0 * c * x + 3.0 * y2 + x2)
          + 12.0 * A * y2 * y + 24.0 * (c * c * x - c * x2) - 8.0 * c * c * c
          - 30.0 * c * y2) / _144PI
    return aH, tH, sH, aB, tB, sB


@numba.njit(cache=True, inline="always")
def bubble_value(x, y, c, ic, A, L1, L2):
    """Double layer of the bubble 4t(1 - t) on the edge: 4(tH - t2H) (module docstring)."""
    tH = (2.0 * x * A - y * (L1 - L2)) * ic / _4PI
    t2H = ((x * x - y * y) * A + x * y * (L2 - L1) + c * y) * ic * ic / _2PI
    return 4.0 * (tH - t2H)


@numba.njit(cache=True, inline="always")
def slope_value(x, y, c, ic, A, L1, L2):
    """Single layer of the density t - 1/2 on the edge: sT - sH/2 with
    sT = -∫ t G_H ds = Re K_1 / 2πc,
    Re K_1 = c²L2/4 - c²/4 - cx/2 - (x² - y²)(L2 - L1)/4 + xyA."""
    reK1 = (c * c * L2 - c * c - 2.0 * c * x - (x * x - y * y) * (L2 - L1)) / 4.0 + x * y * A
    sH = ((c - x) * L2 + x * L1 - 2.0 * c + 2.0 * y * A) / _4PI
    return reK1 * ic / _2PI - 0.5 * sH


class KernelGeometry(NamedTuple):
    """The cage data every kernel call takes, in the kernels' positional order.

    Attributes
    ----------
    verts, tangents, normals : (n, 2) float, C-contiguous
        Cage vertices (in the frame the kernels work in), unit edge tangents and inward unit
        normals.
    lengths : (n,) float
        Edge lengths in that frame.
    half_ext : (n,) float
        ``(2π - θ_k) / 2`` per vertex, the inner limit of each adjacent edge's angle.
    """

    verts: np.ndarray
    tangents: np.ndarray
    normals: np.ndarray
    lengths: np.ndarray
    half_ext: np.ndarray

    @classmethod
    def of(cls, *, verts, tangents, normals, lengths, half_ext) -> "KernelGeometry":
        """The geometry with every array made C-contiguous (numba's fast layout)."""
        return cls(*(np.ascontiguousarray(a) for a in (verts, tangents, normals, lengths, half_ext)))


def evaluate_basis(points, code, index, geometry: KernelGeometry, *, order: int, biharmonic: bool,
                   sub: int, out, scratch=None, bubbles: bool = False):
    """The basis functions at ``points`` up to derivative ``order``: the one entry point of
    the BEM schemes into the kernels (:func:`basis_values` for values, else
    :func:`basis_functions`; both document the arguments and the output layout).

    Parameters
    ----------
    points : (N, 2) float
    code, index : (N,) int64
        Classification against the cage of ``geometry``.
    geometry : KernelGeometry
    order : {0, 1, 2}
    biharmonic : bool
    sub : int
    out : (ncomp, >= N, ncols) float
        Overwritten and returned.
    scratch : (5, >= N, n) float, optional
        For ``order == 0`` (:func:`value_scratch`; a fresh one if not given).
    bubbles : bool

    Returns
    -------
    (ncomp, N, ncols) float
    """
    if order == 0:
        if scratch is None:
            scratch = value_scratch(len(points), len(geometry.verts))
        return basis_values(points, code, index, *geometry, biharmonic, sub, out, scratch, bubbles)
    return basis_functions(points, code, index, *geometry, order, biharmonic, sub, out, bubbles)


def value_scratch(n_points, n):
    """Scratch arrays for :func:`basis_values`: five (n_points, n) float arrays."""
    return np.empty((5, n_points, n))


def basis_values(points, code, index, verts, tangents, normals, lengths, half_ext, biharmonic,
                 sub, out, scratch, bubbles=False):
    """Values only (derivative order 0) of :func:`basis_functions`, in the same layout.

    The hot path of evaluation, in three passes: edge-local coordinates (numba), the angles
    and logarithms by numpy's SIMD ``arctan2`` and ``log`` (5x faster here than the scalar
    libm calls numba makes), then the closed forms and the assembly (numba).

    Parameters
    ----------
    scratch : (5, >= N, n) float
        From :func:`value_scratch`; overwritten.
    """
    n_pts = points.shape[0]
    x, y, num, den, rsq = (a[:n_pts] for a in scratch)
    _local_coordinates(points, code, index, verts, tangents, normals, lengths, x, y, num, den, rsq)
    angle = np.arctan2(num, den, out=num)
    logr = np.log(rsq, out=rsq)
    return _assemble_values(x, y, angle, logr, code, index, lengths, half_ext, biharmonic, sub,
                            bubbles, out)


@numba.njit(cache=True, inline="always")
def _on_edge_neighbours(q, iq, vx, vy, ux, uy, wx, wy, lengths, points, x, y, num, den, rsq):
    """For a point on edge iq: its coordinates in the frames of the two neighbouring edges,
    taken from its position s along edge iq (the point is on that line by classification).

    Computed from the point's own coordinates, a point 1e-13 (relative) from the shared vertex
    would sit ~1e-17 off the line, i.e. at an angle ~1e-4 from it as seen from the vertex, and
    the neighbour's angle A would not match the inner limit A = π on edge iq: partition of
    unity lost 7e-5 on the 100-vertex flower (measured).
    """
    n = vx.shape[0]
    jp = iq - 1 if iq > 0 else n - 1
    jn = iq + 1 if iq + 1 < n else 0
    jnn = jn + 1 if jn + 1 < n else 0
    px, py = points[q, 0], points[q, 1]
    s = (px - vx[iq]) * ux[iq] + (py - vy[iq]) * uy[iq]  # along edge iq from its start
    se = (px - vx[jn]) * ux[iq] + (py - vy[jn]) * uy[iq]  # the same from its end (<= 0)
    # previous edge: the point is at s t_iq from its end vertex v_iq
    c = lengths[jp]
    xc = s * (ux[iq] * ux[jp] + uy[iq] * uy[jp])
    yy = s * (ux[iq] * wx[jp] + uy[iq] * wy[jp])
    x[q, jp], y[q, jp] = c + xc, yy
    num[q, jp] = yy * c
    den[q, jp] = (c + xc) * xc + yy * yy
    rsq[q, iq] = s * s
    # next edge: the point is at se t_iq from its start vertex v_jn
    c = lengths[jn]
    xx = se * (ux[iq] * ux[jn] + uy[iq] * uy[jn])
    yy = se * (ux[iq] * wx[jn] + uy[iq] * wy[jn])
    x[q, jn], y[q, jn] = xx, yy
    num[q, jn] = yy * c
    den[q, jn] = xx * (xx - c) + yy * yy
    rsq[q, jn] = se * se


@numba.njit(nogil=True, cache=True, fastmath=_FAST)
def _local_coordinates(points, code, index, verts, tangents, normals, lengths, x, y, num, den, rsq):
    """x, y of every point in every edge frame, the atan2 arguments of A, and |p - v_k|².

    Near the end of an edge, x - c and y are measured from the end vertex: from the start
    vertex they would cancel (x ≈ c), and a point 1e-13 from the end would lose ~1e-3 of its
    angle A, and partition of unity 1e-7 (measured).
    """
    n = verts.shape[0]
    vx, vy = verts[:, 0].copy(), verts[:, 1].copy()
    ux, uy = tangents[:, 0].copy(), tangents[:, 1].copy()
    wx, wy = normals[:, 0].copy(), normals[:, 1].copy()
    for q in range(points.shape[0]):
        px, py = points[q, 0], points[q, 1]
        for j in range(n):
            rsq[q, j] = (px - vx[j]) ** 2 + (py - vy[j]) ** 2
        for j in range(n):
            jn = j + 1 if j + 1 < n else 0
            c = lengths[j]
            dx, dy = px - vx[j], py - vy[j]
            ex, ey = px - vx[jn], py - vy[jn]
            xj = dx * ux[j] + dy * uy[j]
            xc = ex * ux[j] + ey * uy[j]  # x - c, from the end vertex
            if rsq[q, jn] < rsq[q, j]:
                yj = ex * wx[j] + ey * wy[j]
            else:
                yj = dx * wx[j] + dy * wy[j]
            x[q, j] = xj
            y[q, j] = yj
            num[q, j] = yj * c
            den[q, j] = xj * xc + yj * yj
        if code[q] == 1:
            _on_edge_neighbours(q, index[q], vx, vy, ux, uy, wx, wy, lengths, points, x, y, num,
                                den, rsq)
        if code[q] == 2:
            rsq[q, index[q]] = 1.0  # log -> 0: the x log x -> 0 limit at the vertex


@numba.njit(nogil=True, cache=True, fastmath=_FAST)
def _assemble_values(x, y, angle, logr, code, index, lengths, half_ext, biharmonic, sub, bubbles,
                     out):
    n_pts, n = x.shape
    m = n // sub
    nd = 2 * n if biharmonic else n
    col_bub = nd + 2 * m
    col_slope = col_bub + n
    vals = np.empty((6, n))
    bub = np.empty(n)
    slope = np.empty(n)
    a_h, t_h, s_h = vals[0], vals[1], vals[2]
    a_b, t_b, s_b = vals[3], vals[4], vals[5]
    phi = np.empty(n)
    inv_len = 1.0 / lengths
    for q in range(n_pts):
        for j in range(n):
            jn = j + 1 if j + 1 < n else 0
            r0, r1, r2, r3, r4, r5 = edge_values(x[q, j], y[q, j], lengths[j], inv_len[j],
                                                 angle[q, j], logr[q, j], logr[q, jn])
            a_h[j] = r0
            t_h[j] = r1
            s_h[j] = r2
            a_b[j] = r3
            t_b[j] = r4
            s_b[j] = r5
            if bubbles:
                bub[j] = bubble_value(x[q, j], y[q, j], lengths[j], inv_len[j], angle[q, j],
                                      logr[q, j], logr[q, jn])
                slope[j] = slope_value(x[q, j], y[q, j], lengths[j], inv_len[j], angle[q, j],
                                       logr[q, j], logr[q, jn])
        # exact inner limits on the boundary (module docstring)
        cq, iq = code[q], index[q]
        if cq == 1:
            jn = iq + 1 if iq + 1 < n else 0
            r = edge_values(x[q, iq], 0.0, lengths[iq], inv_len[iq], _PI, logr[q, iq], logr[q, jn])
            for k in range(6):
                vals[k, iq] = r[k]
            if bubbles:
                bub[iq] = bubble_value(x[q, iq], 0.0, lengths[iq], inv_len[iq], _PI, logr[q, iq],
                                       logr[q, jn])
                slope[iq] = slope_value(x[q, iq], 0.0, lengths[iq], inv_len[iq], _PI, logr[q, iq],
                                        logr[q, jn])
        elif cq == 2:
            jp = iq - 1 if iq > 0 else n - 1
            jn = iq + 1 if iq + 1 < n else 0
            c = lengths[iq]
            r = edge_values(0.0, 0.0, c, inv_len[iq], half_ext[iq], 0.0, logr[q, jn])
            for k in range(6):
                vals[k, iq] = r[k]
            if bubbles:
                bub[iq] = bubble_value(0.0, 0.0, c, inv_len[iq], half_ext[iq], 0.0, logr[q, jn])
                slope[iq] = slope_value(0.0, 0.0, c, inv_len[iq], half_ext[iq], 0.0, logr[q, jn])
            c = lengths[jp]
            r = edge_values(c, 0.0, c, inv_len[jp], half_ext[iq], logr[q, jp], 0.0)
            for k in range(6):
                vals[k, jp] = r[k]
            if bubbles:
                bub[jp] = bubble_value(c, 0.0, c, inv_len[jp], half_ext[iq], logr[q, jp], 0.0)
                slope[jp] = slope_value(c, 0.0, c, inv_len[jp], half_ext[iq], logr[q, jp], 0.0)
        if bubbles:
            for j in range(n):
                out[0, q, col_bub + j] = bub[j]
                out[0, q, col_slope + j] = slope[j]
        # vertex functions φ_i = t_{i-1} + a_i - t_i; dense block, then collapsed Φ_H W, Ψ_H E
        if biharmonic:
            for j in range(n):
                out[0, q, j] = a_b[j] - t_b[j] + t_b[j - 1]
                out[0, q, n + j] = s_b[j]
        else:
            for j in range(n):
                out[0, q, j] = s_h[j]
        for j in range(n):
            phi[j] = a_h[j] - t_h[j] + t_h[j - 1]
        for J in range(m):
            acc_phi = 0.0
            acc_psi = 0.0
            for p in range(sub):
                acc_phi += (1.0 - p / sub) * phi[J * sub + p]
                acc_psi += s_h[J * sub + p]
            for p in range(1, sub):
                acc_phi += (p / sub) * phi[(J - 1) * sub + p]  # J - 1 = -1 wraps to edge m-1
            out[0, q, nd + J] = acc_phi
            out[0, q, nd + m + J] = acc_psi
    return out[:, :n_pts]


@numba.njit(cache=True, inline="always")
def _add(out, q, col, sign, v, qx, qy, qxx, qxy, qyy, tx, ty, nx, ny, order):
    """out[:, q, col] += sign * (value, local derivatives rotated to global axes)."""
    out[0, q, col] += sign * v
    if order >= 1:
        out[1, q, col] += sign * (qx * tx + qy * nx)
        out[2, q, col] += sign * (qx * ty + qy * ny)
    if order >= 2:
        out[3, q, col] += sign * (qxx * tx * tx + 2.0 * qxy * tx * nx + qyy * nx * nx)
        out[4, q, col] += sign * (qxx * tx * ty + qxy * (tx * ny + ty * nx) + qyy * nx * ny)
        out[5, q, col] += sign * (qxx * ty * ty + 2.0 * qxy * ty * ny + qyy * ny * ny)


@numba.njit(nogil=True, cache=True)
def basis_functions(points, code, index, verts, tangents, normals, lengths, half_ext, order,
                    biharmonic, sub, out, bubbles=False):
    """Evaluate the BEM basis functions at many points.

    Parameters
    ----------
    points : (N, 2) float
    code, index : (N,) int64
        Classification of each point against this (refined) cage, as in ``Cage.classify``.
    verts, tangents, normals : (n, 2) float
        Refined cage vertices, unit edge tangents and inward unit normals.
    lengths : (n,) float
    half_ext : (n,) float
        ``(2π - θ_k) / 2`` per vertex, the inner limit of each adjacent edge's angle.
    order : int
        0, 1 or 2: highest derivative order computed.
    biharmonic : bool
        Whether the dense block holds ``[Φ_BH | Ψ_BH]`` (else ``Ψ_H``).
    sub : int
        Refined edges per original edge (``k + 1``); the harmonic parts are also returned
        collapsed to the ``m = n / sub`` original vertices and edges (``Φ_H W`` and ``Ψ_H E``).
    out : (ncomp, >= N, nd + 2m [+ n]) float
        Buffer, overwritten (reused across chunks: a fresh array per chunk costs page faults).
    bubbles : bool
        Also return the double layers of the bubbles 4t(1 - t) of every refined edge.

    Returns
    -------
    out : (ncomp, N, nd + 2m [+ n]) float
        Columns ``[0, nd)``: the dense block, ``[Φ_BH | Ψ_BH]`` (nd = 2n) or ``Ψ_H`` (nd = n);
        then ``Φ_H W`` (m columns), ``Ψ_H E`` (m columns) and, with ``bubbles``, the n bubble
        double layers and the n single layers of the density t - 1/2 on each refined edge.
        Components as in :data:`coords.geometry.N_COMPONENTS` (value; ∂x, ∂y; ∂xx, ∂xy, ∂yy,
        global axes).
    """
    n_pts, n = points.shape[0], verts.shape[0]
    m = n // sub
    ncomp = 1 if order == 0 else (3 if order == 1 else 6)  # coords.geometry.N_COMPONENTS[order]
    nd = 2 * n if biharmonic else n
    col_phi, col_psi = nd, nd + m
    col_bub = nd + 2 * m
    col_slope = col_bub + n
    for q in range(n_pts):
        for comp in range(ncomp):
            out[comp, q, :] = 0.0
        px, py = points[q, 0], points[q, 1]
        cq, iq = code[q], index[q]
        iq_next = iq + 1 if iq + 1 < n else 0
        # squared distance and its log to every vertex, shared by the two edges meeting there
        logr = np.empty(n)
        rsq = np.empty(n)
        for k in range(n):
            dx, dy = px - verts[k, 0], py - verts[k, 1]
            r = dx * dx + dy * dy
            if cq == 2 and iq == k:
                r = 0.0
            if cq == 1 and (k == iq or k == iq_next):
                # distance along the point's own edge (see _on_edge_neighbours)
                r_ = dx * tangents[iq, 0] + dy * tangents[iq, 1]
                r = r_ * r_
            rsq[k] = r
            logr[k] = math.log(r) if r > 0.0 else 0.0  # x log x -> 0 where r = 0
        for j in range(n):
            jn = j + 1 if j + 1 < n else 0
            c = lengths[j]
            ic = 1.0 / c
            tx, ty, nx, ny = tangents[j, 0], tangents[j, 1], normals[j, 0], normals[j, 1]
            dx, dy = px - verts[j, 0], py - verts[j, 1]
            ex, ey = px - verts[jn, 0], py - verts[jn, 1]
            x = dx * tx + dy * ty
            xc = ex * tx + ey * ty  # x - c from the end vertex (see _local_coordinates)
            y = (ex * nx + ey * ny) if rsq[jn] < rsq[j] else (dx * nx + dy * ny)
            if cq == 1 and (jn == iq or j == iq_next):
                # neighbours of the point's own edge: from its position along that edge
                # (see _on_edge_neighbours)
                ux_, uy_ = tangents[iq, 0], tangents[iq, 1]
                if jn == iq:
                    s_ = (px - verts[iq, 0]) * ux_ + (py - verts[iq, 1]) * uy_
                    xc = s_ * (ux_ * tx + uy_ * ty)
                    y = s_ * (ux_ * nx + uy_ * ny)
                    x = c + xc
                else:
                    s_ = (px - verts[iq_next, 0]) * ux_ + (py - verts[iq_next, 1]) * uy_
                    x = s_ * (ux_ * tx + uy_ * ty)
                    y = s_ * (ux_ * nx + uy_ * ny)
                    xc = x - c
            r1s, r2s = rsq[j], rsq[jn]
            L1, L2 = logr[j], logr[jn]
            if cq == 1 and iq == j:
                y = 0.0
                A = _PI
                r1s, r2s = x * x, xc * xc
            elif cq == 2 and iq == j:
                x, y, xc = 0.0, 0.0, -c
                A = half_ext[j]
            elif cq == 2 and iq == jn:
                x, y, xc = c, 0.0, 0.0
                A = half_ext[jn]
            else:
                A = math.atan2(y * c, x * xc + y * y)
            # collapsed columns: refined vertex j -> original vertices J, J+1 with hat weights
            J, pj = j // sub, j % sub
            Jn = J + 1 if J + 1 < m else 0
            wj = pj / sub
            Kn, pk = jn // sub, jn % sub
            Kn1 = Kn + 1 if Kn + 1 < m else 0
            wk = pk / sub
            # ---- values (the same closed forms as the value-only path)
            aH, tH, sH, aB, tB, sB = edge_values(x, y, c, ic, A, L1, L2)
            # ---- derivatives (local frame), harmonic
            aHx = aHy = tHx = tHy = sHx = sHy = 0.0
            aHxx = aHxy = aHyy = tHxx = tHxy = tHyy = sHxx = sHxy = sHyy = 0.0
            i1 = i2 = Ax = Ay = 0.0
            if order >= 1:
                i1, i2 = 1.0 / r1s, 1.0 / r2s
                Ax = y * i1 - y * i2
                Ay = xc * i2 - x * i1
                aHx, aHy = Ax / _2PI, Ay / _2PI
                tHx = A * ic / _2PI - y * i2 / _2PI
                tHy = xc * i2 / _2PI + (L2 - L1) * ic / _4PI
                sHx = (L1 - L2) / _4PI
                sHy = aH
            if order >= 2:
                i1s, i2s = i1 * i1, i2 * i2
                Axx = 2.0 * xc * y * i2s - 2.0 * x * y * i1s
                Axy = (y * y - xc * xc) * i2s - (y * y - x * x) * i1s
                aHxx, aHxy, aHyy = Axx / _2PI, Axy / _2PI, -Axx / _2PI
                tHxx = Ax * ic / _2PI + y * xc * i2s / _PI
                tHxy = Ay * ic / _2PI - (xc * xc - y * y) * i2s / _2PI
                tHyy = -tHxx
                sHxx = (x * i1 - xc * i2) / _2PI
                sHxy = Ax / _2PI
                sHyy = Ay / _2PI
            # φ_H: (aH - tH) belongs to vertex j, tH to vertex j+1; ψ_H to edge j
            _add(out, q, col_phi + J, 1.0 - wj, aH - tH, aHx - tHx, aHy - tHy, aHxx - tHxx,
                 aHxy - tHxy, aHyy - tHyy, tx, ty, nx, ny, order)
            if wj != 0.0:
                _add(out, q, col_phi + Jn, wj, aH - tH, aHx - tHx, aHy - tHy, aHxx - tHxx,
                     aHxy - tHxy, aHyy - tHyy, tx, ty, nx, ny, order)
            _add(out, q, col_phi + Kn, 1.0 - wk, tH, tHx, tHy, tHxx, tHxy, tHyy, tx, ty, nx, ny, order)
            if wk != 0.0:
                _add(out, q, col_phi + Kn1, wk, tH, tHx, tHy, tHxx, tHxy, tHyy, tx, ty, nx, ny, order)
            _add(out, q, col_psi + J, 1.0, sH, sHx, sHy, sHxx, sHxy, sHyy, tx, ty, nx, ny, order)
            if bubbles:
                # bubble 4t(1 - t): 4(tH - t2H), t2H = Im J_2 / 2πc² (module docstring)
                ic2 = ic * ic / _2PI
                t2 = ((x * x - y * y) * A + x * y * (L2 - L1) + c * y) * ic2
                t2x = t2y = t2xx = t2xy = t2yy = 0.0
                if order >= 1:
                    t2x = (2.0 * x * A + y * (L2 - L1) - c * c * y * i2) * ic2
                    t2y = (2.0 * c + x * (L2 - L1) - 2.0 * y * A + c * c * xc * i2) * ic2
                if order >= 2:
                    t2xx = (2.0 * A - 2.0 * c * y * i2 + 2.0 * c * c * xc * y * i2s) * ic2
                    t2xy = ((L2 - L1) + 2.0 * c * xc * i2 - c * c * (xc * xc - y * y) * i2s) * ic2
                    t2yy = -t2xx
                _add(out, q, col_bub + j, 4.0, tH - t2, tHx - t2x, tHy - t2y, tHxx - t2xx,
                     tHxy - t2xy, tHyy - t2yy, tx, ty, nx, ny, order)
                # single layer of t - 1/2: sT - sH/2, sT = Re K_1 / 2πc, ∂x Re K_1 = -Re J_1,
                # ∂y Re K_1 = Im J_1, second derivatives -Re J_1', Im J_1', Re J_1' with
                # J_1' = J_0 + c/(z - c)
                reK1 = (c * c * L2 - c * c - 2.0 * c * x - (x * x - y * y) * (L2 - L1)) / 4.0 + x * y * A
                sT = reK1 * ic / _2PI
                sTx = sTy = sTxx = sTxy = sTyy = 0.0
                if order >= 1:
                    reJ1 = c + x * (L2 - L1) / 2.0 - y * A
                    imJ1 = x * A + y * (L2 - L1) / 2.0
                    sTx = -reJ1 * ic / _2PI
                    sTy = imJ1 * ic / _2PI
                if order >= 2:
                    reJ1p = (L2 - L1) / 2.0 + c * xc * i2
                    imJ1p = A - c * y * i2
                    sTxx = -reJ1p * ic / _2PI
                    sTxy = imJ1p * ic / _2PI
                    sTyy = reJ1p * ic / _2PI
                _add(out, q, col_slope + j, 1.0, sT - 0.5 * sH, sTx - 0.5 * sHx, sTy - 0.5 * sHy,
                     sTxx - 0.5 * sHxx, sTxy - 0.5 * sHxy, sTyy - 0.5 * sHyy, tx, ty, nx, ny, order)
            if not biharmonic:
                _add(out, q, j, 1.0, sH, sHx, sHy, sHxx, sHxy, sHyy, tx, ty, nx, ny, order)
                continue
            # ---- biharmonic quantities
            x2, y2 = x * x, y * y
            aBx = aBy = tBx = tBy = sBx = sBy = 0.0
            aBxx = aBxy = aByy = tBxx = tBxy = tByy = sBxx = sBxy = sByy = 0.0
            if order >= 1:
                aBx = y * (L1 - L2) / _8PI
                aBy = (4.0 * A * y + x * L1 - 3.0 * c + (c - x) * L2) / _8PI
                tBx = aB * ic - y * (L2 - 1.0) / _8PI
                tBy = (8.0 * A * x * y - L2 * (x2 - 3.0 * y2 - c * c) + L1 * (x2 - 3.0 * y2)
                       - 2.0 * c * (c + x)) * ic / _16PI
                sBx = (r1s * (L1 - 2.0) - r2s * (L2 - 2.0)) / _16PI
                sBy = aB
            if order >= 2:
                aBxx = y * (x * i1 - xc * i2) / _4PI
                aBxy = (L1 - L2 + 2.0 * y2 * i1 - 2.0 * y2 * i2) / _8PI
                aByy = (2.0 * A + y * xc * i2 - x * y * i1) / _4PI
                tBxx = -y * xc * i2 / _4PI + aBx * ic
                tBxy = -(L2 - 1.0) / _8PI - y2 * i2 / _4PI + aBy * ic
                tByy = (8.0 * A * x + 4.0 * c * y * xc * i2 + 6.0 * y * (L2 - L1)) * ic / _16PI
                sBxx = (x * (L1 - 1.0) - xc * (L2 - 1.0)) / _8PI
                sBxy = aBx
                sByy = aBy
            _add(out, q, j, 1.0, aB - tB, aBx - tBx, aBy - tBy, aBxx - tBxx, aBxy - tBxy,
                 aByy - tByy, tx, ty, nx, ny, order)
            _add(out, q, jn, 1.0, tB, tBx, tBy, tBxx, tBxy, tByy, tx, ty, nx, ny, order)
            _add(out, q, n + j, 1.0, sB, sBx, sBy, sBxx, sBxy, sByy, tx, ty, nx, ny, order)
    return out[:, :n_pts]


@numba.njit(cache=True)
def edge_integrals(x, y, c):
    """The six closed-form edge integrals at edge-local points, for checks and plots.

    Parameters
    ----------
    x, y : (N,) float
        Edge-local coordinates (y > 0 on the inner side); points on the segment itself are
        not allowed (y = 0 with 0 <= x <= c).
    c : float
        Edge length.

    Returns
    -------
    (N, 6) float
        Columns aH, tH, sH, aB, tB, sB (module docstring).
    """
    out = np.empty((x.shape[0], 6))
    for i in range(x.shape[0]):
        A = math.atan2(y[i] * c, x[i] * x[i] - c * x[i] + y[i] * y[i])
        L1 = math.log(x[i] * x[i] + y[i] * y[i])
        L2 = math.log((x[i] - c) * (x[i] - c) + y[i] * y[i])
        r = edge_values(x[i], y[i], c, 1.0 / c, A, L1, L2)
        for k in range(6):
            out[i, k] = r[k]
    return out
