"""Moving least squares deformation with point handles (Schaefer, McPhail, Warren 2006).

"Image deformation using moving least squares", SIGGRAPH 2006, Sec. 2.2 (similarity) and 2.3
(rigid), in complex notation: points are complex numbers, a 2D similarity is z ↦ z M + T with
M complex.  At every point v the method fits the best transformation l_v of the control points
onto their targets,

    l_v = argmin Σ_i w_i(v) |l(p_i) − q_i|²,     w_i(v) = |p_i − v|^(−2a)      (Eq. 1-2)

(the paper's α, here a = ``weight_exponent``: α names the coordinates everywhere else)

and maps v to l_v(v).  With p* = Σ w_i p_i / Σ w_i, q* likewise, p̂_i = p_i − p*, q̂_i = q_i − q*
and μ = Σ_i w_i conj(p̂_i) q̂_i:

    similarity (Eq. 5):  f(v) = q* + (v − p*) μ / Σ_i w_i |p̂_i|²
    rigid (Eq. 6-7):     f(v) = q* + (v − p*) μ / |μ|

No mesh: the map is closed-form at any point (and extends outside the shape).
"""

from __future__ import annotations

import numpy as np

from .._validate import positive_real
from ..options import Option
from .base import Deformer, register

#: Complex scratch values per chunk of evaluation (chunk · b of them, a few arrays at a time).
_CHUNK_VALUES = 1 << 21


def mls_map(points: np.ndarray, p: np.ndarray, q: np.ndarray, weight_exponent: float, rigid: bool,
            tolerance: float, residuals: bool = False):
    """Evaluate the MLS deformation (and optionally its fitting residual) at points.

    Parameters
    ----------
    points : (N, 2) float
    p, q : (b, 2) float
        Control points and targets.
    weight_exponent : float
        a in w_i = |p_i − v|^(−2a) (the paper's α).
    rigid : bool
        Rigid (M = μ/|μ|) instead of similarity (M = μ/Σ w|p̂|²) fits.
    tolerance : float
        A point within this distance of a control point p_i maps to q_i exactly (the weight
        w_i is infinite there; the formula's limit is q_i).
    residuals : bool
        Also return the MLS objective Σ_i w_i(v) |l_v(p_i) − q_i|² at each point (with the
        unnormalised weights |p_i − v|^(−2a); infinite-weight points get 0).

    Returns
    -------
    images : (N, 2) float
    objective : (N,) float, only with ``residuals``

    Notes
    -----
    One control point: p̂ = 0, and every fit is a translation, f(v) = v + q_1 − p_1.  Rigid fits
    with μ = 0 (degenerate targets, e.g. all equal) take M = 1, a translation, at those points.
    """
    pc = p[:, 0] + 1j * p[:, 1]
    qc = q[:, 0] + 1j * q[:, 1]
    n, b = len(points), len(p)
    images = np.empty((n, 2))
    objective = np.zeros(n)
    step = max(1, _CHUNK_VALUES // b)
    for start in range(0, n, step):
        v = points[start:start + step, 0] + 1j * points[start:start + step, 1]
        d2 = np.abs(pc[None, :] - v[:, None]) ** 2  # (k, b)
        nearest = d2.min(axis=1)
        hit = nearest <= tolerance ** 2
        # Weights divided by the largest one (of the nearest control point): the fits are
        # homogeneous in w, and this keeps them finite arbitrarily close to a control point.
        scale = np.where(hit, 1.0, nearest)
        w = (scale[:, None] / np.where(d2 > 0, d2, 1.0)) ** weight_exponent
        rows = np.flatnonzero(hit)
        closest = np.argmin(d2[rows], axis=1)
        w[rows] = 0.0
        w[rows, closest] = 1.0
        total = w.sum(axis=1)
        p_star = (w @ pc) / total
        q_star = (w @ qc) / total
        p_hat = pc[None, :] - p_star[:, None]
        q_hat = qc[None, :] - q_star[:, None]
        mu = (w * np.conj(p_hat) * q_hat).sum(axis=1)
        if rigid:
            size = np.abs(mu)
            M = np.where(size > 0, mu / np.where(size > 0, size, 1.0), 1.0)
        else:
            denom = (w * np.abs(p_hat) ** 2).sum(axis=1)
            M = np.where(denom > 0, mu / np.where(denom > 0, denom, 1.0), 1.0)
        f = (v - p_star) * M + q_star
        # at a control point: q_i exactly (the weighted formula gives it only up to rounding)
        f[rows] = qc[closest]
        images[start:start + step, 0] = f.real
        images[start:start + step, 1] = f.imag
        if residuals:
            fit = np.abs(p_hat * M[:, None] - q_hat) ** 2  # |l_v(p_i) − q_i|², (k, b)
            # back to the unnormalised weights |p_i − v|^(−2a) = w / scale^a
            objective[start:start + step] = np.where(
                hit, 0.0, (w * fit).sum(axis=1) / np.where(hit, 1.0, scale) ** weight_exponent)
    return (images, objective) if residuals else images


class _MLS(Deformer):
    """Shared by the rigid and similarity variants (``rigid`` class attribute)."""

    rigid = False
    options = {"weight_exponent": Option(1.0, positive_real,
                                         "a in the weights w_i = |p_i - v|^(-2a) (the paper's alpha)")}
    renamed_options = {"alpha": "use weight_exponent (the paper's alpha in w_i = |p_i - v|^(-2 alpha); "
                                "alpha names the coordinates elsewhere)"}

    def _precompute(self, weight_exponent):
        # nothing mesh-like to prepare: the map is closed-form; the exact-hit radius only
        self.tolerance = self.cage.tolerance

    def _solve(self, targets, warm_start):
        p, exponent = self.control_points, self.params["weight_exponent"]
        rigid, tol = self.rigid, self.tolerance

        def mapper(points):
            return mls_map(points, p, targets, exponent, rigid, tol)

        _, objective = mls_map(self.cage.vertices, p, targets, exponent, rigid, tol, residuals=True)
        residual = float(np.abs(mapper(p) - targets).max())
        return {"residual": residual, "energy": float(objective.sum()), "iterations": 1,
                "converged": True, "_mapper": mapper}


@register
class MLSRigid(_MLS):
    """Rigid moving least squares (Schaefer et al. 2006, Sec. 2.3, Eq. 6-7), point handles.

    f(v) = q* + (v − p*) μ/|μ| (module docstring); f(p_i) = q_i exactly; a rigid motion of all
    targets is reproduced exactly (μ/|μ| is then its rotation at every v).

    Other Parameters
    ----------------
    weight_exponent : float, default 1
        a in w_i(v) = |p_i − v|^(−2a) (Eq. 2's α).

    Notes
    -----
    What the result reports:

    * ``energy``: Σ_{v ∈ cage vertices} Σ_i w_i(v) |l_v(p_i) − q_i|², the MLS objective (Eq. 1) of
      the fits at the cage's vertices, summed: a closed-form method has no global energy, and
      at the control points themselves the objective is degenerate (infinite weight, zero
      residual).  0 exactly when every fit is exact (e.g. a rigid motion of the targets).
    * ``residual``: max_i |f(p_i) − q_i| (0: the control points are handled exactly).
    * ``iterations``: 1.
    """

    name = "mls_rigid"
    rigid = True


@register
class MLSSimilarity(_MLS):
    """Similarity moving least squares (Schaefer et al. 2006, Sec. 2.2, Eq. 5), point handles.

    f(v) = q* + (v − p*) μ / Σ w_i |p̂_i|² (module docstring); f(p_i) = q_i exactly; a
    similarity of all targets is reproduced exactly.

    Other Parameters
    ----------------
    weight_exponent : float, default 1
        As for :class:`MLSRigid`.

    Notes
    -----
    The result reports what :class:`MLSRigid`'s does, with the similarity fits in ``energy``
    (Σ_{v ∈ cage vertices} Σ_i w_i(v) |l_v(p_i) − q_i|²).
    """

    name = "mls_similarity"
    rigid = False


__all__ = ["MLSRigid", "MLSSimilarity", "mls_map"]
