"""Common base of the lightning schemes (``harmonic_lightning``, ``biharmonic_lightning``)."""

from __future__ import annotations

import numpy as np

from .._validate import integer, positive_real
from ..affine import AffineProjection
from ..options import NOT_CONVERGED, Option
from ..scheme import Scheme
from . import expansion
from .fit import evaluate, fit

#: Default target of the boundary residual (values, and c·∂u/∂n for the biharmonic columns).
DEFAULT_TOL = 1e-8
#: Default upper bound of the real basis size (memory and time of the dense least squares grow
#: with it: rows ≈ 3 × columns, time ∝ rows × columns²).
DEFAULT_MAX_COLUMNS = 8000


def _tolerance(value, name):
    value = positive_real(value, name)
    if value >= 1.0:
        raise ValueError(f"{name} must be < 1 (a boundary residual relative to the data), got {value!r}")
    return value


class LightningScheme(Scheme):
    """Coordinates from a rational least-squares (lightning) fit of every column.

    Subclasses set ``biharmonic``.  All work happens in the constructor
    (:func:`coords.lightning.fit.fit`); evaluation is the basis at the points times the
    coefficient matrix, or inside the cage Taylor expansions of that product on boxes
    (:mod:`coords.lightning.expansion`).

    Other Parameters
    ----------------
    tol : float
        Target of the largest boundary residual on the check set (default 1e-8): values of every
        column and, biharmonic, ``c_e |∂α/∂n|`` and ``|∂β/∂n - δ|``.
    max_columns : int
        Largest real basis the adaptive fit may use (default 8000).
    not_converged : {"raise", "warn"}, default "raise"
        What a fit that stops at ``max_columns`` with its residual above ``tol`` does
        (:mod:`coords.convergence`; :class:`coords.NotConverged` carries the built scheme).

    Attributes
    ----------
    residual : dict
        The achieved residual: ``{"value": ..., "normal": ...}`` (``normal`` None if harmonic).
    history : list of dict
        One entry per adaptive step (poles, degree, columns, rows, residuals, worst location).
    """

    biharmonic: bool = True
    linear_precision = True
    lagrange = False  # α_j(v_i) = δ_ij holds to the boundary residual, not to rounding
    edge_interpolating = False
    nonnegative = False
    max_derivative = 2
    smooth = True
    tolerance = 1e-12
    options = {
        "tol": Option(DEFAULT_TOL, _tolerance, "target boundary residual"),
        "max_columns": Option(DEFAULT_MAX_COLUMNS,
                              lambda v, n: integer(v, n, minimum=50, maximum=100_000),
                              "largest real basis of the adaptive fit"),
        "not_converged": NOT_CONVERGED,
    }

    #: Evaluated rows are projected onto Eqs. 5-6 (:mod:`coords.affine`); False gives the rows
    #: as fitted, to measure how well the fit itself keeps the exact promises.
    project_rows = True

    def _precompute(self, tol, max_columns, not_converged):
        self._fit = fit(self.cage, self.biharmonic, tol, max_columns)
        # the coefficients meet Eqs. 5-6 exactly, the evaluation to rounding times their size:
        # _evaluate projects the rows back (coords.affine)
        self._affine = AffineProjection(self.cage, self.biharmonic)
        self.residual = dict(self._fit.residual)
        self.history = self._fit.history
        achieved = max(v for v in self.residual.values() if v is not None)
        if not achieved <= tol:
            self.convergence_failure = (
                f"{self.name}: boundary residual {achieved:.2e} did not reach tol={tol:g} "
                f"within max_columns={max_columns} (basis of {self._fit.basis.n_columns} columns "
                f"after {len(self.history)} steps); raise max_columns or tol")

    @property
    def n_columns(self) -> int:
        """Size of the fitted real basis."""
        return self._fit.basis.n_columns

    def _floats_per_point(self, derivatives):
        # term-by-term evaluation, the boxes' circles and their series work in sub-chunks of
        # bounded size of their own (coords.lightning.fit.CHUNK_FLOATS); per point of a chunk:
        # its columns, their projection and the output arrays
        parts = 1 + 2 * (derivatives >= 1) + 3 * (derivatives >= 2)
        return 3 * parts * self._fit.coefficients.shape[1] + 8 * self.cage.m

    def _evaluation_order(self, points):
        """Z-order of the points (:func:`coords.lightning.expansion.morton_order`), so that
        the evaluation engine's chunks hold whole boxes of the Taylor expansions; the rows come
        back in the caller's order."""
        if len(points) < expansion.MIN_POINTS:
            return None
        z = ((points[:, 0] + 1j * points[:, 1]) - self._fit.centre) / self._fit.scale
        return expansion.morton_order(z)

    def _evaluate(self, points, code, index, t, derivatives):
        cols = evaluate(self._fit, points, code, index, derivatives)
        targets = AffineProjection.targets(points, derivatives)
        # β columns in caller units before projecting (Q holds the caller's normals)
        scale = self._fit.scale
        m = self.cage.m
        if self.biharmonic:
            for c in cols:
                c[:, m:] *= scale
        if self.project_rows:
            cols = [self._affine.project(c, tgt) for c, tgt in zip(cols, targets)]
        a, b = slice(0, m), slice(m, 2 * m)
        out = {"alpha": cols[0][:, a]}
        if self.biharmonic:
            out["beta"] = cols[0][:, b]
        if derivatives >= 1:
            grad = np.stack([cols[1], cols[2]], axis=2)
            out["grad_alpha"] = grad[:, a]
            if self.biharmonic:
                out["grad_beta"] = grad[:, b]
        if derivatives >= 2:
            hxx, hxy, hyy = cols[3], cols[4], cols[5]
            hess = np.stack([np.stack([hxx, hxy], axis=2), np.stack([hxy, hyy], axis=2)], axis=3)
            out["hess_alpha"] = hess[:, a]
            if self.biharmonic:
                out["hess_beta"] = hess[:, b]
        return out
