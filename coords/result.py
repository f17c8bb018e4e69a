"""The result of evaluating a coordinate scheme at points."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validate import data_array

#: the coordinate arrays, in the order :meth:`Coordinates.__repr__` lists them
_ARRAYS = ("alpha", "beta", "grad_alpha", "grad_beta", "hess_alpha", "hess_beta")


@dataclass(frozen=True, eq=False, repr=False)
class Coordinates:
    """Coordinates of N points with respect to an m-vertex cage (immutable).

    Attributes
    ----------
    scheme : str
        Registry name of the scheme that produced them.
    points : (N, 2) float
    alpha : (N, m) float
        Vertex coordinates α_j(x).
    beta : (N, m) float or None
        Edge (normal-derivative) coordinates β_j(x); None for schemes that interpolate values
        only.
    grad_alpha, grad_beta : (N, m, 2) float or None
        Gradients, present when evaluated with ``derivatives >= 1``.
    hess_alpha, hess_beta : (N, m, 2, 2) float or None
        Hessians, present when evaluated with ``derivatives == 2``.
    inside : (N,) bool
        False for points outside the cage (rows filled with NaN, only with ``outside="nan"``).

    All arrays are read-only.
    """

    scheme: str
    points: np.ndarray
    inside: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray | None = None
    grad_alpha: np.ndarray | None = None
    grad_beta: np.ndarray | None = None
    hess_alpha: np.ndarray | None = None
    hess_beta: np.ndarray | None = None

    def __post_init__(self):
        for name in ("points", "inside", *_ARRAYS):
            value = getattr(self, name)
            if value is not None:
                value.setflags(write=False)

    def __repr__(self) -> str:
        """Scheme, sizes and which arrays are present (the arrays themselves can be large)."""
        present = tuple(name for name in _ARRAYS if getattr(self, name) is not None)
        outside = int(np.count_nonzero(~self.inside))
        return (f"Coordinates(scheme={self.scheme!r}, N={len(self)}, m={self.m}, "
                f"arrays={present}, outside={outside})")

    @property
    def m(self) -> int:
        """Number of cage vertices."""
        return self.alpha.shape[1]

    def __len__(self) -> int:
        return self.alpha.shape[0]

    def _combine(self, a, b, f, d):
        """Σ_j a_j f_j + b_j d_j with a, b of shape (N, m, ...) and data (m, k)."""
        fm, squeeze = data_array(f, "f", self.m)
        out = np.einsum("nm...,mk->nk...", a, fm)
        if self.beta is None:
            if d is not None:
                raise ValueError(
                    f"d (normal derivatives) was given, but scheme {self.scheme!r} has no beta "
                    f"coordinates; pass only f"
                )
        else:
            if d is None:
                raise ValueError(
                    f"scheme {self.scheme!r} interpolates normal derivatives too: pass d, one value "
                    f"(or row) per edge, of the same shape as f (use zeros for zero normal derivatives)"
                )
            dm, _ = data_array(d, "d", self.m)
            if dm.shape != fm.shape:
                raise ValueError(f"d must have the same shape as f: f has {np.shape(f)}, d has {np.shape(d)}")
            out = out + np.einsum("nm...,mk->nk...", b, dm)
        return out[:, 0] if squeeze else out

    def interpolate(self, f, d=None) -> np.ndarray:
        """Interpolate vertex values ``f`` (and per-edge normal derivatives ``d``), paper Eq. (4).

        Parameters
        ----------
        f : (m,) or (m, k) array_like
            Values at the cage vertices.
        d : (m,) or (m, k) array_like, optional
            Inward normal derivatives, constant per edge; required exactly when ``beta`` is
            present.

        Returns
        -------
        (N,) or (N, k) float
        """
        return self._combine(self.alpha, self.beta, f, d)

    def gradient(self, f, d=None) -> np.ndarray:
        """Gradient of the interpolant: (N, 2) for 1-D data, (N, k, 2) for (m, k) data."""
        if self.grad_alpha is None:
            raise ValueError("gradients were not evaluated: call the scheme with derivatives=1 or 2")
        return self._combine(self.grad_alpha, self.grad_beta, f, d)

    def hessian(self, f, d=None) -> np.ndarray:
        """Hessian of the interpolant: (N, 2, 2) for 1-D data, (N, k, 2, 2) for (m, k) data."""
        if self.hess_alpha is None:
            raise ValueError("Hessians were not evaluated: call the scheme with derivatives=2")
        return self._combine(self.hess_alpha, self.hess_beta, f, d)
