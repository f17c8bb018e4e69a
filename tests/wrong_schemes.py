"""Deliberately wrong schemes that keep every generic invariant (tests of the tests).

Each poses as a registered scheme (``poses_as``: the promise flags are that scheme's) and keeps
partition of unity, linear precision, Lagrange, edge interpolation and similarity invariance,
so the contract tests (``tests/test_contract.py``) cannot tell it from the real one; only a
comparison with an independent solution of the problem (``tests/test_reference_properties.py``)
can.  ``FivePercentBiharmonic`` checks that an error of 5% is caught.  They are registered only when ``COORDS_TEST_WRONG_SCHEMES=1`` (``tests/conftest.py``).
"""

from __future__ import annotations

import numpy as np

import coords

#: Names of the wrong schemes (each also has a ``poses_as`` attribute).
NAMES = ("wrong_biharmonic", "wrong_harmonic", "five_percent_biharmonic")


#: The promise flags a wrong scheme takes from the scheme it poses as (unless it sets its own).
POSED_FLAGS = ("hermite", "lagrange", "edge_interpolating", "linear_precision", "nonnegative", "smooth",
               "tolerance")


class _Posing(coords.Scheme):
    """A scheme with the promise flags of the registered scheme ``poses_as`` (:data:`POSED_FLAGS`),
    so the contract tests hold it to that scheme's promises, except the flags it sets itself;
    ``max_derivative`` is always its own (what it can deliver)."""

    poses_as: str

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        real = coords.scheme_class(cls.poses_as)
        for flag in POSED_FLAGS:
            if flag not in vars(cls):
                setattr(cls, flag, getattr(real, flag))


def _mean_value(cage, points, derivatives):
    res = coords.make("mean_value", cage)(points, derivatives=min(derivatives, 1))
    return np.array(res.alpha), None if res.grad_alpha is None else np.array(res.grad_alpha)


class WrongBiharmonic(_Posing):
    """Mean value α and β = 0, posing as ``biharmonic_bem``: Σα = 1 and Σ α v = x hold
    (mean value coordinates are linearly precise), α = hat functions on the edges, β = 0."""

    name = "wrong_biharmonic"
    poses_as = "biharmonic_bem"
    max_derivative = 1  # biharmonic_bem has 2; mean value coordinates have analytic gradients only

    def _evaluate(self, points, code, index, t, derivatives):
        alpha, grad = _mean_value(self.cage, points, derivatives)
        out = {"alpha": alpha, "beta": np.zeros_like(alpha)}
        if derivatives:
            out["grad_alpha"], out["grad_beta"] = grad, np.zeros_like(grad)
        return out


class WrongHarmonic(_Posing):
    """Mean value α plus ``c · b(x) · q``, posing as ``harmonic_bem``.

    ``b(x) = Σ λ_i λ_j`` over the pairs of non-adjacent vertices (λ the mean value coordinates)
    vanishes on the boundary, where at most two adjacent λ are non-zero, and is smooth inside;
    ``q`` (max |q| = 1) is orthogonal to the constants and to both vertex coordinates, so the
    term adds nothing to Σα or to Σ α_i v_i: partition of unity, linear precision, Lagrange
    and edge interpolation hold exactly, and everything is similarity invariant.  Needs at
    least 4 vertices (a non-trivial q and non-adjacent pairs).
    """

    name = "wrong_harmonic"
    poses_as = "harmonic_bem"
    edge_interpolating = True  # more than harmonic_bem promises: it holds exactly, so it is checked too
    max_derivative = 1  # harmonic_bem has 2
    #: amplitude of the added term
    strength = 4.0

    def _precompute(self):
        m = self.cage.m
        if m < 4:
            raise ValueError(f"cage: wrong_harmonic needs at least 4 vertices, got {m}")
        constraints = np.vstack([np.ones(m), self.cage.vertices.T])  # (3, m)
        _, _, vt = np.linalg.svd(constraints)
        q = vt[3]  # a unit vector of the null space, deterministic for the cage
        self._q = q / np.abs(q).max()
        i, j = np.triu_indices(m, 1)
        far = ((j - i) % m > 1) & ((i - j) % m > 1)
        self._pairs = i[far], j[far]

    def bump(self, lam) -> np.ndarray:
        """(N,) ``b(x)`` from the (N, m) mean value coordinates ``lam`` at the points."""
        i, j = self._pairs
        return (lam[:, i] * lam[:, j]).sum(axis=1)

    def _evaluate(self, points, code, index, t, derivatives):
        lam, grad = _mean_value(self.cage, points, derivatives)
        i, j = self._pairs
        b = self.bump(lam)
        out = {"alpha": lam + self.strength * b[:, None] * self._q[None]}
        if derivatives:
            grad_b = (grad[:, i] * lam[:, j, None] + lam[:, i, None] * grad[:, j]).sum(axis=1)
            out["grad_alpha"] = grad + self.strength * grad_b[:, None, :] * self._q[None, :, None]
        return out


class FivePercentBiharmonic(_Posing):
    """``biharmonic_bem`` with α off by 5%: α + s · b(x) · q with b, q of :class:`WrongHarmonic`
    (the invariants stay exact) and s such that the largest change over 400 random interior
    points of the cage is 0.05; β unchanged.  Values only."""

    name = "five_percent_biharmonic"
    poses_as = "biharmonic_bem"
    max_derivative = 0
    #: largest change of α
    error = 0.05

    def _precompute(self):
        self._term = WrongHarmonic(self.cage)  # its b and q; strength rescaled below
        self._bem = coords.make("biharmonic_bem", self.cage)
        sample = self.cage.sample_interior(400, seed=7)
        self._scale = self.error / np.abs(self._perturbation(sample)).max()

    def _perturbation(self, points):
        lam, _ = _mean_value(self.cage, points, 0)
        return self._term.bump(lam)[:, None] * self._term._q[None]

    def _evaluate(self, points, code, index, t, derivatives):
        res = self._bem(points)
        return {"alpha": res.alpha + self._scale * self._perturbation(points), "beta": np.array(res.beta)}


CLASSES = (WrongBiharmonic, WrongHarmonic, FivePercentBiharmonic)


def register_all() -> None:
    """Register the wrong schemes (idempotent)."""
    for cls in CLASSES:
        if cls.name not in coords.available():
            coords.register(cls)
