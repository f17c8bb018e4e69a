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
The box iteration, the Morton order and the series are shared with the BEM schemes'
expansions (:mod:`coords.expansion`).
"""

from __future__ import annotations

import numpy as np

from ..expansion import FINEST_LEVEL, boundary_distances, dyadic_boxes, morton_order, series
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
#: A box is expanded only if it holds at least this many points (its circle costs about
#: 2 · CIRCLE_POINTS evaluations of the basis).
MIN_POINTS = 2 * CIRCLE_POINTS


def expanded_boxes(basis: Basis, c: np.ndarray, z: np.ndarray, batch_floats: int):
    """Dyadic boxes of interior points with their accepted expansions, coarsest first
    (:func:`coords.expansion.dyadic_boxes` with :func:`expansions` as the fit).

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
    per_batch = max(1, batch_floats // (CIRCLE_POINTS * 4 * c.shape[0]))

    def fit(centres, radius):
        out = []
        for first in range(0, len(centres), per_batch):
            out += expansions(basis, c, centres[first:first + per_batch], radius)
        return out

    yield from dyadic_boxes(basis.geometry.vertices, z, fit, ratio=BOX_RATIO,
                            min_points=MIN_POINTS, finest_level=FINEST_LEVEL)


def complex_coefficients(X: np.ndarray) -> np.ndarray:
    """(T, C) complex coefficients c with ``u = Re Σ_t c_t h_t`` from the (2T, C) real ones of
    the interleaved columns ``[Re h_t, Im h_t]``: ``a Re h + b Im h = Re((a - i b) h)``."""
    return X[0::2] - 1j * X[1::2]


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


__all__ = ["CIRCLE_POINTS", "BOX_RATIO", "TAIL", "FINEST_LEVEL", "MIN_POINTS", "morton_order",
           "complex_coefficients", "boundary_distances", "expanded_boxes", "expansions", "series"]
