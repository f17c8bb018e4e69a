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
sign is wrong (see ``shared/notes/math.md`` Sec. 2; identity reproduction pins it in the tests).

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

import numba
import numpy as np

_PI = math.pi
_2PI = 2.0 * math.pi
_4PI = 4.0 * math.pi
_8PI = 8.0 * math.pi
_16PI = 16.0 * math.pi
_144PI = 144.0 * math.pi

#: Number of derivative components stored per quantity for derivative order 0, 1, 2:
#: value; value, ∂x, ∂y; value, ∂x, ∂y, ∂xx, ∂xy, ∂yy (global axes).
N_COMPONENTS = (1, 3, 6)

# indices of the vertex-form outputs
PHI_H, PSI_H, PHI_BH, PSI_BH = 0, 1, 2, 3


@numba.njit(cache=True, inline="always")
def _rotate(out, k, q, j, qx, qy, qxx, qxy, qyy, tx, ty, nx, ny, order, sign, jv):
    """Add sign * (local derivatives rotated to global axes) to out[k, :, q, jv]."""
    out[k, 1, q, jv] += sign * (qx * tx + qy * nx)
    out[k, 2, q, jv] += sign * (qx * ty + qy * ny)
    if order >= 2:
        out[k, 3, q, jv] += sign * (qxx * tx * tx + 2.0 * qxy * tx * nx + qyy * nx * nx)
        out[k, 4, q, jv] += sign * (qxx * tx * ty + qxy * (tx * ny + ty * nx) + qyy * nx * ny)
        out[k, 5, q, jv] += sign * (qxx * ty * ty + 2.0 * qxy * ty * ny + qyy * ny * ny)


@numba.njit(parallel=True, cache=True)
def vertex_functions(points, code, index, verts, tangents, normals, lengths, half_ext, order, biharmonic):
    """Evaluate the vertex-form BEM basis functions at many points.

    Parameters
    ----------
    points : (N, 2) float
    code, index : (N,) int
        Classification of each point against this (refined) cage, as in ``Cage.classify``.
    verts, tangents, normals : (n, 2) float
        Cage vertices, unit edge tangents and inward unit normals.
    lengths : (n,) float
    half_ext : (n,) float
        ``(2π - θ_k) / 2`` per vertex, the inner limit of each adjacent edge's angle.
    order : int
        0, 1 or 2: highest derivative order computed.
    biharmonic : bool
        Also compute ``Φ_BH`` and ``Ψ_BH``.

    Returns
    -------
    out : (4, ncomp, N, n) float
        ``out[PHI_H]`` = φ_H (per vertex), ``out[PSI_H]`` = ψ_H (per edge), ``out[PHI_BH]``,
        ``out[PSI_BH]`` (zeros unless ``biharmonic``); components as in ``N_COMPONENTS``.
    """
    n_pts, n = points.shape[0], verts.shape[0]
    ncomp = 1 if order == 0 else (3 if order == 1 else 6)
    nq = 4 if biharmonic else 2
    out = np.zeros((4, ncomp, n_pts, n))
    for q in numba.prange(n_pts):
        px, py = points[q, 0], points[q, 1]
        cq, iq = code[q], index[q]
        # log of squared distance to every vertex, shared by the two edges meeting there
        logr = np.empty(n)
        rsq = np.empty(n)
        for k in range(n):
            dx, dy = px - verts[k, 0], py - verts[k, 1]
            r = dx * dx + dy * dy
            if cq == 2 and iq == k:
                r = 0.0
            rsq[k] = r
            logr[k] = math.log(r) if r > 0.0 else 0.0  # x log x -> 0 where r = 0
        for j in range(n):
            jn = j + 1 if j + 1 < n else 0
            c = lengths[j]
            tx, ty, nx, ny = tangents[j, 0], tangents[j, 1], normals[j, 0], normals[j, 1]
            dx, dy = px - verts[j, 0], py - verts[j, 1]
            x = dx * tx + dy * ty
            y = dx * nx + dy * ny
            r1s, r2s = rsq[j], rsq[jn]
            L1, L2 = logr[j], logr[jn]
            if cq == 1 and iq == j:
                y = 0.0
                A = _PI
                r1s, r2s = x * x, (x - c) * (x - c)
            elif cq == 2 and iq == j:
                x, y = 0.0, 0.0
                A = half_ext[j]
            elif cq == 2 and iq == jn:
                x, y = c, 0.0
                A = half_ext[jn]
            else:
                A = math.atan2(y * c, x * x - c * x + y * y)
            xc = x - c
            # ---- values
            aH = A / _2PI
            tH = (2.0 * x * A - y * (L1 - L2)) / (_4PI * c)
            sH = ((c - x) * L2 + x * L1 - 2.0 * c + 2.0 * y * A) / _4PI
            out[PHI_H, 0, q, j] += aH - tH
            out[PHI_H, 0, q, jn] += tH
            out[PSI_H, 0, q, j] = sH
            if biharmonic:
                x2, y2 = x * x, y * y
                aB = y * (2.0 * A * y + x * L1 - 3.0 * c + (c - x) * L2) / _8PI
                tB = (4.0 * A * x * y2 - L2 * y * (x2 - y2 - c * c) + L1 * y * (x2 - y2)
                      - 2.0 * y * c * (c + x)) / (_16PI * c)
                sB = (3.0 * L1 * x * (3.0 * y2 + x2)
                      + 3.0 * L2 * (c - x) * (c * c - 2.0 * c * x + 3.0 * y2 + x2)
                      + 12.0 * A * y2 * y + 24.0 * (c * c * x - c * x2) - 8.0 * c * c * c
                      - 30.0 * c * y2) / _144PI
                out[PHI_BH, 0, q, j] += aB - tB
                out[PHI_BH, 0, q, jn] += tB
                out[PSI_BH, 0, q, j] = sB
            if order == 0:
                continue
            # ---- first derivatives (local frame)
            i1, i2 = 1.0 / r1s, 1.0 / r2s
            Ax = y * i1 - y * i2
            Ay = xc * i2 - x * i1
            aHx, aHy = Ax / _2PI, Ay / _2PI
            tHx = A / (_2PI * c) - y * i2 / _2PI
            tHy = xc * i2 / _2PI + (L2 - L1) / (_4PI * c)
            sHx = (L1 - L2) / _4PI
            sHy = aH
            # ---- second derivatives (local frame)
            aHxx = aHxy = aHyy = tHxx = tHxy = tHyy = sHxx = sHxy = sHyy = 0.0
            if order >= 2:
                i1s, i2s = i1 * i1, i2 * i2
                Axx = 2.0 * xc * y * i2s - 2.0 * x * y * i1s
                Axy = (y * y - xc * xc) * i2s - (y * y - x * x) * i1s
                aHxx, aHxy, aHyy = Axx / _2PI, Axy / _2PI, -Axx / _2PI
                tHxx = Ax / (_2PI * c) + y * xc * i2s / _PI
                tHxy = Ay / (_2PI * c) - (xc * xc - y * y) * i2s / _2PI
                tHyy = -tHxx
                sHxx = (x * i1 - xc * i2) / _2PI
                sHxy = Ax / _2PI
                sHyy = Ay / _2PI
            _rotate(out, PHI_H, q, j, aHx - tHx, aHy - tHy, aHxx - tHxx, aHxy - tHxy, aHyy - tHyy,
                    tx, ty, nx, ny, order, 1.0, j)
            _rotate(out, PHI_H, q, j, tHx, tHy, tHxx, tHxy, tHyy, tx, ty, nx, ny, order, 1.0, jn)
            _rotate(out, PSI_H, q, j, sHx, sHy, sHxx, sHxy, sHyy, tx, ty, nx, ny, order, 1.0, j)
            if not biharmonic:
                continue
            x2, y2 = x * x, y * y
            aBx = y * (L1 - L2) / _8PI
            aBy = (4.0 * A * y + x * L1 - 3.0 * c + (c - x) * L2) / _8PI
            tBx = aB / c - y * (L2 - 1.0) / _8PI
            tBy = (8.0 * A * x * y - L2 * (x2 - 3.0 * y2 - c * c) + L1 * (x2 - 3.0 * y2)
                   - 2.0 * c * (c + x)) / (_16PI * c)
            sBx = (r1s * (L1 - 2.0) - r2s * (L2 - 2.0)) / _16PI
            sBy = aB
            aBxx = aBxy = aByy = tBxx = tBxy = tByy = sBxx = sBxy = sByy = 0.0
            if order >= 2:
                aBxx = y * (x * i1 - xc * i2) / _4PI
                aBxy = (L1 - L2 + 2.0 * y2 * i1 - 2.0 * y2 * i2) / _8PI
                aByy = (2.0 * A + y * xc * i2 - x * y * i1) / _4PI
                tBxx = -y * xc * i2 / _4PI + aBx / c
                tBxy = -(L2 - 1.0) / _8PI - y2 * i2 / _4PI + aBy / c
                tByy = (8.0 * A * x + 4.0 * c * y * xc * i2 + 6.0 * y * (L2 - L1)) / (_16PI * c)
                sBxx = (x * (L1 - 1.0) - xc * (L2 - 1.0)) / _8PI
                sBxy = aBx
                sByy = aBy
            _rotate(out, PHI_BH, q, j, aBx - tBx, aBy - tBy, aBxx - tBxx, aBxy - tBxy, aByy - tByy,
                    tx, ty, nx, ny, order, 1.0, j)
            _rotate(out, PHI_BH, q, j, tBx, tBy, tBxx, tBxy, tByy, tx, ty, nx, ny, order, 1.0, jn)
            _rotate(out, PSI_BH, q, j, sBx, sBy, sBxx, sBxy, sByy, tx, ty, nx, ny, order, 1.0, j)
    return out
