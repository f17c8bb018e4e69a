r"""Numba kernels evaluating the vertex singular functions of :mod:`coords.singular.functions`.

Per point and vertex i, in the local frame of the vertex's outgoing edge (X along it, Y along
its inward normal, z = X + iY, ``r² = X² + Y²``) and with the continuous angle φ of the
vertex's branch cut (``L = log r + iφ``):

* biharmonic: ``Xφ`` and ``Yφ``, with ∇φ = (-Y, X)/r² and
  ``φ_XX = 2XY/r⁴ = -φ_YY``, ``φ_XY = (Y² - X²)/r⁴``;
* harmonic: ``S_θ = -Im(z L e((ν-1)L))`` with ``e(x) = expm1(x)/x``,
  ``∇S = (-Im Γ, -Re Γ)``, ``Γ = ν L e((ν-1)L) + 1``,
  ``S_XX = -Im(ν z^(ν-2)) = -S_YY``, ``S_XY = -Re(ν z^(ν-2))``;
* clamped modes ``u = r^p (A F_A + B F_B)(φ)``, p = 1 + λ, q = 1 - λ (real and imaginary
  parts), written with ``z^λ = exp(λ L)`` and ``z̄^λ = exp(λ L̄)`` as

      u = w₁ z^p + w₂ z̄^p + w₃ z z̄^λ + w₄ z̄ z^λ,
      w₁,₂ = A/2 ± B/2i,  w₃,₄ = -A/2 ∓ (p/q) B/2i

  (r^p e^(±ipφ) = z^p, z̄^p and r^p e^(±iqφ) = z z̄^λ, z̄ z^λ); derivatives are Wirtinger
  derivatives of the monomials (∂_z z^a z̄^b = a z^(a-1) z̄^b, ∂x = ∂z + ∂z̄,
  ∂y = i(∂z - ∂z̄)).  Within 1e-3 of λ = 1 (p/q large) the polar form ``r^p G(φ)`` is used
  instead (:func:`_mode_near_one`);
* Dirichlet modes ``Im z^ν``.

Local derivatives are rotated to the frame's axes.  The functions of the vertex a point sits on
take their limit there, 0 (derivatives are not defined there).

Evaluation runs in three passes, like the BEM kernels: local coordinates and the arguments of
the angles (numba), then the angles, logarithms and the modes' exponentials by numpy's SIMD
``arctan2``, ``log``, ``exp``, ``cos`` and ``sin`` (numba's scalar libm calls cost 80 ns per mode
and point), then the closed forms (numba).
"""

from __future__ import annotations

import cmath
import math

import numba
import numpy as np

_PI = math.pi
# same contract as the BEM kernels: fused multiply-adds and reciprocals, no NaN/inf assumptions
_FAST = {"contract", "arcp", "nsz"}


def corner_scratch(n_points, m, n_modes):
    """Scratch arrays for :func:`corner_functions`: (4, N, m) and (6, N, n_modes) floats."""
    return {"vertex": np.empty((4, n_points, m)), "mode": np.empty((6, n_points, max(n_modes, 1)))}


def corner_functions(points, at_vertex, origin, tangent, normal, theta, fixed_col, cut_start, cut_pts,
                     cut_dir, cut_turns, mode_vertex, mode_lam, mode_ca, mode_cb, mode_col_re,
                     mode_col_im, n_complex_modes, biharmonic, order, out, scratch):
    """Evaluate all corner functions at points (module docstring).

    Parameters
    ----------
    points : (N, 2) float
    at_vertex : (N,) int64
        Vertex each point coincides with, or -1.
    origin, tangent, normal : (m, 2) float
        Vertex positions, outgoing edge directions and their inward normals.
    theta : (m,) float
    fixed_col : (m,) int64
        Output column of each vertex's data-determined function(s) (biharmonic: ``Xφ`` there,
        ``Yφ`` next to it), -1 for none.
    cut_start : (m + 1,) int64; cut_pts : (P, 2) float; cut_dir, cut_turns : (m,) float
        Branch cuts in local coordinates (``coords.singular.cuts.Cut``), concatenated.
    mode_vertex, mode_col_re, mode_col_im : (q,) int64
    mode_lam, mode_ca, mode_cb : (q,) complex
        One entry per (complex) mode: its vertex, eigenvalue, coefficients and output columns
        of its real and imaginary parts (-1: none).
    n_complex_modes : int
        The entries with a complex eigenvalue, which come first.
    biharmonic : bool
    order : int
    out : (ncomp, >= N, ncols) float
    scratch : dict from :func:`corner_scratch` (for >= N points)

    Returns
    -------
    out[:, :N]
    """
    n = points.shape[0]
    nq = mode_vertex.shape[0]
    X, Y, num, den = (a[:n] for a in scratch["vertex"])
    _local_frames(points, at_vertex, origin, tangent, normal, cut_start, cut_pts, cut_dir, X, Y,
                  num, den)
    np.arctan2(num, den, out=num)  # the final ray's angle
    np.multiply(X, X, out=den)
    den += Y * Y
    den[den == 0.0] = 1.0  # at the vertex itself: log -> 0 (the functions are set to 0 there)
    np.log(den, out=den)
    den *= 0.5  # log r
    phi, logr = num, den
    _add_segments(points, at_vertex, origin, tangent, normal, cut_start, cut_pts, cut_dir,
                  cut_turns, X, Y, phi)
    mode = scratch["mode"]
    if nq:
        ex1, th1, ex2, th2 = mode[0, :n, :nq], mode[1, :n, :nq], mode[2, :n, :nq], mode[3, :n, :nq]
        _mode_arguments(logr, phi, mode_vertex, mode_lam, ex1, th1, ex2, th2)
        c1, s1 = mode[4, :n, :nq], mode[5, :n, :nq]
        np.cos(th1, out=c1)
        np.sin(th1, out=s1)
        np.exp(ex1, out=ex1)
        # z̄^λ: only complex eigenvalues need it (for real λ it is the conjugate of z^λ); the
        # complex ones come first (see CornerFunctions)
        nc = n_complex_modes
        np.exp(ex2[:, :nc], out=ex2[:, :nc])
        np.cos(th2[:, :nc], out=mode[1, :n, :nc])  # th1 no longer needed
        np.sin(th2[:, :nc], out=th2[:, :nc])
        c2, s2 = mode[1, :n, :nq], th2
    else:
        ex1 = c1 = s1 = ex2 = c2 = s2 = mode[0, :n, :0]
    return _assemble(X, Y, phi, logr, at_vertex, tangent, normal, theta, fixed_col, mode_vertex, mode_lam,
                     mode_ca, mode_cb, mode_col_re, mode_col_im, ex1, c1, s1, ex2, c2, s2,
                     biharmonic, order, out)


@numba.njit(nogil=True, cache=True, fastmath=_FAST)
def _local_frames(points, at_vertex, origin, tangent, normal, cut_start, cut_pts, cut_dir, X, Y,
                  num, den):
    """X, Y per vertex frame and the atan2 arguments of the final ray of each cut."""
    m = origin.shape[0]
    for q in range(points.shape[0]):
        px, py = points[q, 0], points[q, 1]
        for i in range(m):
            dx, dy = px - origin[i, 0], py - origin[i, 1]
            x = dx * tangent[i, 0] + dy * tangent[i, 1]
            y = dx * normal[i, 0] + dy * normal[i, 1]
            X[q, i], Y[q, i] = x, y
            last = cut_start[i + 1] - 1
            wx, wy = x - cut_pts[last, 0], y - cut_pts[last, 1]
            c, s = math.cos(cut_dir[i]), math.sin(cut_dir[i])
            # arg of w with its jump on the ray along the cut's direction: ω + π + Arg(-w / u)
            num[q, i] = -(wy * c - wx * s)
            den[q, i] = -(wx * c + wy * s)


@numba.njit(nogil=True, cache=True)
def _add_segments(points, at_vertex, origin, tangent, normal, cut_start, cut_pts, cut_dir,
                  cut_turns, X, Y, phi):
    """φ = ray angle + ω + π + the cut's segment angles - 2π n_v (0 at the point's own vertex)."""
    m = origin.shape[0]
    for q in range(points.shape[0]):
        for i in range(m):
            total = phi[q, i] + cut_dir[i] + _PI - 2.0 * _PI * cut_turns[i]
            x, y = X[q, i], Y[q, i]
            for k in range(cut_start[i], cut_start[i + 1] - 1):
                ax, ay = x - cut_pts[k, 0], y - cut_pts[k, 1]
                bx, by = x - cut_pts[k + 1, 0], y - cut_pts[k + 1, 1]
                total += math.atan2(ay * bx - ax * by, ax * bx + ay * by)
            phi[q, i] = total


@numba.njit(nogil=True, cache=True, fastmath=_FAST)
def _mode_arguments(logr, phi, mode_vertex, mode_lam, ex1, th1, ex2, th2):
    """Real and imaginary parts of λL and λL̄ for every mode (z^λ = e^(λL), z̄^λ = e^(λL̄))."""
    for q in range(logr.shape[0]):
        for mu in range(mode_vertex.shape[0]):
            i = mode_vertex[mu]
            a, b = mode_lam[mu].real, mode_lam[mu].imag
            lr, ph = logr[q, i], phi[q, i]
            ex1[q, mu] = a * lr - b * ph
            th1[q, mu] = a * ph + b * lr
            ex2[q, mu] = a * lr + b * ph
            th2[q, mu] = b * lr - a * ph


@numba.njit(cache=True, inline="always")
def _put(out, q, col, order, v, gX, gY, hXX, hXY, hYY, tx, ty, nx, ny):
    """out[:, q, col] = value and local derivatives rotated to global axes."""
    out[0, q, col] = v
    if order >= 1:
        out[1, q, col] = gX * tx + gY * nx
        out[2, q, col] = gX * ty + gY * ny
    if order >= 2:
        out[3, q, col] = hXX * tx * tx + 2.0 * hXY * tx * nx + hYY * nx * nx
        out[4, q, col] = hXX * tx * ty + hXY * (tx * ny + ty * nx) + hYY * nx * ny
        out[5, q, col] = hXX * ty * ty + 2.0 * hXY * ty * ny + hYY * ny * ny


@numba.njit(cache=True, inline="always")
def _zero(out, q, col, order):
    ncomp = 1 if order == 0 else (3 if order == 1 else 6)
    for comp in range(ncomp):
        out[comp, q, col] = 0.0


@numba.njit(cache=True)
def _expm1_ratio(x):
    """expm1(x)/x for complex x, accurate near 0."""
    if abs(x) < 0.05:
        return 1.0 + x * (0.5 + x * (1.0 / 6.0 + x * (1.0 / 24.0 + x * (1.0 / 120.0 + x * (
            1.0 / 720.0 + x / 5040.0)))))
    return (cmath.exp(x) - 1.0) / x


@numba.njit(cache=True)
def _mode_near_one(X, Y, phi, lam, A, B, order):
    """Clamped mode r^p (A F_A + B F_B)(φ) in polar form, for λ within 1e-3 of 1 (where the
    power form divides by 1 - λ)."""
    p, qq = 1.0 + lam, 1.0 - lam
    cp, sp = cmath.cos(p * phi), cmath.sin(p * phi)
    cq, sq = cmath.cos(qq * phi), cmath.sin(qq * phi)
    x = qq * phi
    sinc = 1.0 - x * x / 6.0 if abs(x) < 1e-6 else cmath.sin(x) / x
    G = A * (cp - cq) + B * (sp - p * phi * sinc)
    G1 = A * (-p * sp + qq * sq) + B * (p * cp - p * cq)
    G2 = A * (-p * p * cp + qq * qq * cq) + B * (-p * p * sp + p * qq * sq)
    r2 = X * X + Y * Y
    r = math.sqrt(r2)
    rp = cmath.exp(p * math.log(r))
    v = rp * G
    gX = gY = hXX = hXY = hYY = 0j
    if order >= 1:
        c, s = X / r, Y / r
        rp1 = rp / r
        gX = rp1 * (p * G * c - G1 * s)
        gY = rp1 * (p * G * s + G1 * c)
        if order >= 2:
            rp2 = rp / r2
            Q1, Q2, Q3 = p * (p - 1.0) * G, p * G + G2, (p - 1.0) * G1
            cc, ss, sc = c * c, s * s, s * c
            hXX = rp2 * (cc * Q1 + ss * Q2 - 2.0 * sc * Q3)
            hXY = rp2 * (sc * (Q1 - Q2) + (cc - ss) * Q3)
            hYY = rp2 * (ss * Q1 + cc * Q2 + 2.0 * sc * Q3)
    return v, gX, gY, hXX, hXY, hYY


@numba.njit(nogil=True, cache=True)
def _assemble(X, Y, phi, logr, at_vertex, tangent, normal, theta, fixed_col, mode_vertex, mode_lam, mode_ca,
              mode_cb, mode_col_re, mode_col_im, ex1, c1, s1, ex2, c2, s2, biharmonic, order, out):
    n_pts, m = X.shape
    nq = mode_vertex.shape[0]
    hit = np.zeros(m, dtype=np.bool_)
    for q in range(n_pts):
        for i in range(m):
            x, y = X[q, i], Y[q, i]
            r2 = x * x + y * y
            hit[i] = at_vertex[q] == i or r2 == 0.0
            col = fixed_col[i]
            if col < 0:
                continue
            if hit[i]:
                _zero(out, q, col, order)
                if biharmonic:
                    _zero(out, q, col + 1, order)
                continue
            tx, ty, nx, ny = tangent[i, 0], tangent[i, 1], normal[i, 0], normal[i, 1]
            ph = phi[q, i]
            if biharmonic:
                if order == 0:  # the hot path: values only
                    out[0, q, col] = x * ph
                    out[0, q, col + 1] = y * ph
                    continue
                px_ = -y / r2
                py_ = x / r2
                r4 = r2 * r2
                pxx, pxy, pyy = 2.0 * x * y / r4, (y * y - x * x) / r4, -2.0 * x * y / r4
                _put(out, q, col, order, x * ph, ph + x * px_, x * py_,
                     2.0 * px_ + x * pxx, py_ + x * pxy, x * pyy, tx, ty, nx, ny)
                _put(out, q, col + 1, order, y * ph, y * px_, ph + y * py_,
                     y * pxx, px_ + y * pxy, 2.0 * py_ + y * pyy, tx, ty, nx, ny)
            else:
                nu = _PI / theta[i]
                L = complex(logr[q, i], ph)
                e = _expm1_ratio((nu - 1.0) * L)
                z = complex(x, y)
                gamma = nu * L * e + 1.0
                w = 0j
                if order >= 2:
                    w = nu * cmath.exp((nu - 2.0) * L)
                _put(out, q, col, order, -(z * L * e).imag, -gamma.imag, -gamma.real, -w.imag,
                     -w.real, w.imag, tx, ty, nx, ny)
        for mu in range(nq):
            i = mode_vertex[mu]
            cre, cim = mode_col_re[mu], mode_col_im[mu]
            if hit[i]:
                _zero(out, q, cre, order)
                if cim >= 0:
                    _zero(out, q, cim, order)
                continue
            x, y = X[q, i], Y[q, i]
            lam = mode_lam[mu]
            z = complex(x, y)
            zb = complex(x, -y)
            Z1 = ex1[q, mu] * complex(c1[q, mu], s1[q, mu])  # z^λ
            gX = gY = hXX = hXY = hYY = 0j
            if biharmonic:
                p = 1.0 + lam
                qq = 1.0 - lam
                if abs(qq) < 1e-3:
                    v, gX, gY, hXX, hXY, hYY = _mode_near_one(x, y, phi[q, i], lam, mode_ca[mu],
                                                              mode_cb[mu], order)
                else:
                    A, B = mode_ca[mu], mode_cb[mu]
                    if lam.imag != 0.0:
                        Z2 = ex2[q, mu] * complex(c2[q, mu], s2[q, mu])  # z̄^λ
                    else:
                        Z2 = Z1.conjugate()
                    half_b = B / 2j
                    ratio = p / qq
                    S1 = (0.5 * A + half_b) * (z * Z1)
                    S2 = (0.5 * A - half_b) * (zb * Z2)
                    S3 = (-0.5 * A - ratio * half_b) * (z * Z2)
                    S4 = (-0.5 * A + ratio * half_b) * (zb * Z1)
                    v = S1 + S2 + S3 + S4
                    if order >= 1:
                        iz, izb = 1.0 / z, 1.0 / zb
                        dz = (p * S1 + S3 + lam * S4) * iz
                        dzb = (p * S2 + lam * S3 + S4) * izb
                        gX = dz + dzb
                        gY = 1j * (dz - dzb)
                        if order >= 2:
                            dzz = (p * lam * S1 + lam * (lam - 1.0) * S4) * iz * iz
                            dzbzb = (p * lam * S2 + lam * (lam - 1.0) * S3) * izb * izb
                            dzzb = (lam * S3 + lam * S4) * iz * izb
                            hXX = dzz + 2.0 * dzzb + dzbzb
                            hYY = -dzz + 2.0 * dzzb - dzbzb
                            hXY = 1j * (dzz - dzbzb)
            else:
                # Im(z^ν) taken as Re(-i z^ν): ∂x = ν z^(ν-1), ∂y = iν z^(ν-1), ∂xx = ν(ν-1)z^(ν-2)
                v = -1j * Z1
                if order >= 1:
                    d1 = -1j * lam * Z1 / z
                    gX, gY = d1, 1j * d1
                    if order >= 2:
                        d2 = -1j * lam * (lam - 1.0) * Z1 / (z * z)
                        hXX, hXY, hYY = d2, 1j * d2, -d2
            if order == 0:
                out[0, q, cre] = v.real
                if cim >= 0:
                    out[0, q, cim] = v.imag
                continue
            tx, ty, nx, ny = tangent[i, 0], tangent[i, 1], normal[i, 0], normal[i, 1]
            _put(out, q, cre, order, v.real, gX.real, gY.real, hXX.real, hXY.real, hYY.real,
                 tx, ty, nx, ny)
            if cim >= 0:
                _put(out, q, cim, order, v.imag, gX.imag, gY.imag, hXX.imag, hXY.imag, hYY.imag,
                     tx, ty, nx, ny)
    return out[:, :n_pts]
