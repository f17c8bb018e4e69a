r"""Fast evaluation of a lightning fit at many interior points: Taylor expansions on boxes.

A fitted column is ``u = Re(z̄ 𝔽(z) + 𝔾(z))`` (harmonic: ``u = Re 𝔾``) with 𝔽, 𝔾 the
coefficient combinations of the basis terms' Goursat parts (:meth:`Basis.goursat`).  Both are
analytic in the open cage: the poles lie outside, the branch cuts of the vertex logs run along
the edges and outside.  So on a disk ``|z - c| < d``, d the distance from c to the boundary,
they are Taylor series converging like ``(|z - c| / d)^n``.  Points inside are binned into
dyadic boxes (coarsest first, :func:`expanded_boxes`); a box of half-diagonal r with ``r <= BOX_RATIO · d`` gets the
scaled Taylor coefficients ``s_n = a_n r^n`` of 𝔽 and 𝔾 for all columns from
:data:`CIRCLE_POINTS` values on the circle ``|z - c| = r`` (the trapezoid rule, one FFT:
``s_n = (1/P) Σ_k f(c + r e^{2πik/P}) e^{-2πikn/P}``).  The box is used only if the computed
coefficients have decayed to rounding noise (:data:`TAIL`, or the rounding bound of the
term-by-term sum) over the last quarter of them (an a-posteriori check of the truncation and
of the aliasing of the trapezoid rule); then every
point of it costs one Horner-like product with the leading coefficients instead of the whole
basis.  A box whose check fails passes its points
on to its children.  Points on the boundary, or left in boxes too close to it or with too few
points to repay the circle, are evaluated term by term.  Derivatives are those of the series.
"""

from __future__ import annotations

import numpy as np

from .basis import Basis

#: Values on each box's circle (the trapezoid rule's points; the series is cut below this).
CIRCLE_POINTS = 64
#: A box of half-diagonal r is tried if r <= BOX_RATIO · (distance from its centre to the
#: boundary): the series then converge at least like BOX_RATIO^n.
BOX_RATIO = 0.7
#: The expansion is accepted if its (scaled) coefficients from 3/4 of CIRCLE_POINTS on are below
#: this, on the scale of the data (hats, 0 … 1), or below the rounding bound of term-by-term
#: evaluation on the circle (``eps Σ_t |c_t| |h_t|``): there they are the rounding noise of
#: the circle values.  The series is cut where the coefficients fall to twice that noise.
TAIL = 1e-13
#: Finest box level (box side 2 / 2^level in the normalised cage, which lies in |z| <= 1).
FINEST_LEVEL = 9
#: A box is expanded only if it holds at least this many points (its circle costs about
#: 2 · CIRCLE_POINTS evaluations of the basis).
MIN_POINTS = 2 * CIRCLE_POINTS


def morton_order(z: np.ndarray) -> np.ndarray:
    """(N,) permutation that sorts normalised points z along the Z-order (Morton) curve of the
    dyadic boxes of :func:`expanded_boxes`: every box at every level is then a run of
    consecutive points, so that chunks of consecutive points hold whole boxes."""
    bits = 16
    q = [np.clip(np.floor((a + 1.0) / 2.0 * 2**bits), 0, 2**bits - 1).astype(np.uint64)
         for a in (z.real, z.imag)]
    key = np.zeros(len(z), dtype=np.uint64)
    for b in range(bits):
        for k, a in enumerate(q):  # x bits below y bits, as the box keys count (ix, iy)
            key |= ((a >> np.uint64(b)) & np.uint64(1)) << np.uint64(2 * b + 1 - k)
    return np.argsort(key, kind="stable")


def complex_coefficients(X: np.ndarray) -> np.ndarray:
    """(T, C) complex coefficients c with ``u = Re Σ_t c_t h_t`` from the (2T, C) real ones of
    the interleaved columns ``[Re h_t, Im h_t]``: ``a Re h + b Im h = Re((a - i b) h)``."""
    return X[0::2] - 1j * X[1::2]


def boundary_distances(vertices: np.ndarray, z: np.ndarray) -> np.ndarray:
    """(N,) distance from each point z to the polygon's edges (normalised coordinates)."""
    a = vertices[None, :]
    e = np.roll(vertices, -1)[None, :] - a
    w = z[:, None] - a
    t = np.clip((w * np.conj(e)).real / np.abs(e) ** 2, 0.0, 1.0)
    return np.abs(w - t * e).min(axis=1)


def expanded_boxes(basis: Basis, c: np.ndarray, z: np.ndarray, batch_floats: int):
    """Dyadic boxes of interior points with their accepted expansions, coarsest first.

    At each level (box side 2 / 2^level; the normalised cage lies in |z| <= 1) the boxes that
    hold :data:`MIN_POINTS` of the remaining points and whose half-diagonal is at most
    :data:`BOX_RATIO` times their centre's distance to the boundary are expanded
    (:func:`expansions`); the points of the boxes whose check passes are done, the others go
    on to the next level.

    Parameters
    ----------
    basis : Basis
    c : (T, C) complex
        :func:`complex_coefficients`.
    z : (N,) complex
        Normalised points strictly inside the cage.
    batch_floats : int
        Memory bound of one batch of circles (floats).

    Yields
    ------
    rows, centre, radius, (sF, sG)
        (n_b,) indices into z, the box's centre and half-diagonal, and its scaled coefficients.
    """
    vertices = basis.geometry.vertices
    per_batch = max(1, batch_floats // (CIRCLE_POINTS * 4 * c.shape[0]))
    rest = np.arange(len(z))
    for level in range(1, FINEST_LEVEL + 1):
        if rest.size < MIN_POINTS:
            return
        side = 2.0 / 2**level
        ix = np.floor((z[rest].real + 1.0) / side).astype(np.int64)
        iy = np.floor((z[rest].imag + 1.0) / side).astype(np.int64)
        keys, inverse, counts = np.unique(ix * (2**level + 1) + iy, return_inverse=True,
                                          return_counts=True)
        full = np.flatnonzero(counts >= MIN_POINTS)
        if full.size == 0:
            continue
        kx, ky = keys[full] // (2**level + 1), keys[full] % (2**level + 1)
        centres = -1.0 + side * (kx + 0.5) + 1j * (-1.0 + side * (ky + 0.5))
        radius = side / np.sqrt(2.0)
        # the box holds an inside point, so r < d puts its centre (and the disk) inside
        near = radius <= BOX_RATIO * boundary_distances(vertices, centres)
        full, centres = full[near], centres[near]
        order = np.argsort(inverse, kind="stable")
        starts = np.concatenate([[0], np.cumsum(counts)])
        done = np.zeros(len(keys), dtype=bool)
        for first in range(0, len(full), per_batch):
            ks, cs = full[first:first + per_batch], centres[first:first + per_batch]
            for k, centre, e in zip(ks, cs, expansions(basis, c, cs, radius)):
                if e is not None:
                    done[k] = True
                    yield rest[order[starts[k]:starts[k + 1]]], complex(centre), radius, e
        rest = rest[~done[inverse]]


def expansions(basis: Basis, c: np.ndarray, centres: np.ndarray, radius: float):
    """Scaled Taylor coefficients of 𝔽 and 𝔾 on boxes, or None where the check fails.

    Returns
    -------
    list of ``(sF, sG)`` or None per box: (k, C) complex arrays (sF None if harmonic),
    ``𝔽(centre + r t) = Σ_n sF[n] t^n`` for |t| <= 1.
    """
    P = CIRCLE_POINTS
    unit = np.exp(2j * np.pi * np.arange(P) / P)
    z = (centres[:, None] + radius * unit[None, :]).ravel()
    code = np.zeros(len(z), dtype=int)  # strictly inside: INSIDE
    Fc, Gc = basis.goursat_sums(z, code, code, c)
    sG = np.fft.fft(Gc.reshape(len(centres), P, -1), axis=1) / P
    parts = [sG] if Fc is None else [np.fft.fft(Fc.reshape(len(centres), P, -1), axis=1) / P, sG]
    # the last quarter of the coefficients: rounding noise once the series has converged.  It
    # has to be below the rounding bound of term-by-term evaluation, eps Σ_t |c_t| |G_t|
    # (+ |F_t|), taken on every 8th circle point, or below TAIL.
    mags = np.max([np.abs(s).max(axis=2) for s in parts], axis=0)  # (B, P)
    noise = mags[:, P - P // 4:].max(axis=1)
    few = z.reshape(len(centres), P)[:, ::8].ravel()
    sizes = [np.abs(a) @ np.abs(c) for a in basis.goursat(few, code[:len(few)], code[:len(few)])
             if a is not None]
    bound = np.finfo(float).eps * sum(sizes).reshape(len(centres), -1).max(axis=1)
    out = []
    for b in range(len(centres)):
        if noise[b] > max(TAIL, bound[b]):
            out.append(None)
            continue
        # cut where the coefficients have fallen to the noise
        k = int(np.flatnonzero(mags[b] > 2.0 * noise[b])[-1]) + 1
        out.append((None if Fc is None else parts[0][b, :k], sG[b, :k]))
    return out


def series(s: np.ndarray, t: np.ndarray, radius: float, order: int):
    """A scaled series and its complex derivatives at t (|t| <= 1): list of (n, C)."""
    k = s.shape[0]
    powers = np.empty((len(t), k), dtype=complex)
    powers[:, 0] = 1.0
    if k > 1:
        powers[:, 1:] = t[:, None]
        np.cumprod(powers[:, 1:], axis=1, out=powers[:, 1:])
    out = [powers @ s]
    n = np.arange(k)
    for d in range(1, order + 1):
        # d-th derivative: Σ n(n-1)..(n-d+1) s_n t^(n-d) / r^d
        falling = np.ones(k)
        for j in range(d):
            falling = falling * (n - j)
        out.append((powers[:, : max(k - d, 0)] @ (falling[d:, None] * s[d:])) / radius**d)
    return out
