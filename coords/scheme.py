"""One interface for every coordinate scheme: the ``Scheme`` base class and the registry of schemes.

A scheme is a small class: it declares its name, its promises (class attributes read by the
contract test) and its options; ``_precompute`` does all the set-up work once, and ``_evaluate``
fills the coordinate arrays for one chunk of points.  The base class validates input,
classifies points against the cage, hands the rows inside to the evaluation engine
(:mod:`coords.evaluation`: chunks on threads, bounded memory) and assembles an immutable
:class:`~coords.result.Coordinates`.  Schemes are looked up by name in :data:`SCHEMES`, a
:class:`~coords.registry.Registry`; :func:`unavailable` names those whose backend is missing.
Their keyword options are :class:`~coords.options.Option` declarations, resolved by
:func:`~coords.options.resolve_options` in :func:`~coords.options.set_up`, the construction the
p2p methods share (the conventions for units, iteration limits and non-convergence are in
:mod:`coords.options`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._validate import choice, integer, points_array
from .cage import ON_VERTEX, OUTSIDE, Cage, as_cage
from .evaluation import evaluate_rows
from .geometry import outside_points_error, vertex_derivatives_error
from .options import Option, set_up
from .registry import class_registry
from .result import Coordinates

_OUTSIDE_POLICIES = ("raise", "nan")


class Scheme:
    """Base class of all coordinate schemes.

    Class attributes (the scheme's promises; the contract test chooses its assertions from them)

    name : str
        Registry name.
    hermite : bool
        Has β coordinates: results carry ``beta`` and a map takes per-edge vectors ``d_j`` besides
        the vertex values, ``f = Σ α_j f_j + β_j d_j`` (paper Eq. 4).  Not a promise that the
        map's inward normal derivative on edge j is ``d_j``: ``biharmonic_bem`` and
        ``hermite_mean_value`` aim at that (paper Eq. 7), ``green`` does not.
    lagrange : bool
        ``α_j(v_i) = δ_ij`` (and ``β_j(v_i) = 0``) at the cage vertices, to rounding.
    edge_interpolating : bool
        α restricted to an edge is exactly the hat functions (and β vanishes there).
    linear_precision : bool
        Reproduces the identity, Eq. (1) or (5).
    nonnegative : bool
        α ≥ 0 everywhere inside.
    max_derivative : int
        Highest derivative order available (0, 1 or 2).
    smooth : bool
        The coordinates are smooth inside, so derivatives can be checked against finite
        differences (False for piecewise-linear finite elements).
    tolerance : float
        Bound, relative to 1 (α) or to the cage diameter (β, identity), to which the scheme's
        exact promises (partition of unity, linear precision, Lagrange, edge interpolation)
        hold in floating point.  A measured promise, not a fudge factor.
    options : dict[str, Option]
        Accepted keyword options.
    renamed_options : dict[str, str]
        Former option names -> the sentence naming their replacement (given, they raise).

    Attributes
    ----------
    params : dict
        Every option that applies, with the value used (defaults resolved for this cage).
    convergence_failure : str or None
        Set by ``_precompute`` when an iterative set-up stopped short of convergence; the
        ``not_converged`` option then decides (:mod:`coords.convergence`).
    """

    name: str = ""
    hermite: bool = False
    lagrange: bool = True
    edge_interpolating: bool = False
    linear_precision: bool = True
    nonnegative: bool = False
    max_derivative: int = 0
    smooth: bool = True
    tolerance: float = 1e-10
    options: dict[str, Option] = {}
    renamed_options: dict[str, str] = {}
    convergence_failure: str | None = None
    params: dict[str, Any]

    def __init__(self, cage, **options):
        self.cage: Cage = as_cage(cage)
        set_up(self, options, f"scheme {self.name!r}")

    def __repr__(self) -> str:
        opts = ", ".join(f"{k}={v!r}" for k, v in self.params.items())
        return f"{type(self).__name__}({self.cage!r}{', ' if opts else ''}{opts})"

    # -------------------------------------------------------------- to implement
    def _precompute(self, **options) -> None:
        """All set-up work (systems, meshes); called once by ``__init__``."""

    def _floats_per_point(self, derivatives: int) -> int:
        """Scratch floats needed per evaluated point (used to size chunks)."""
        return 8 * self.cage.m * (1 + 2 * derivatives + 3 * (derivatives > 1))

    def _evaluation_order(self, points: np.ndarray) -> np.ndarray | None:
        """(N,) permutation in which the evaluation engine should chunk ``points``, or None
        (their own order).  Results come back in the caller's order either way
        (:func:`coords.evaluation.evaluate_rows`)."""
        return None

    def _evaluate(self, points, code, index, t, derivatives: int) -> dict[str, np.ndarray]:
        """Coordinates of one chunk of points inside or on the cage.

        Parameters
        ----------
        points : (n, 2) float
        code, index, t : (n,) arrays from :meth:`Cage.classify` (never ``OUTSIDE``)
        derivatives : int

        Returns
        -------
        dict with ``alpha`` (n, m), ``beta`` (n, m) if hermite, and for ``derivatives >= 1``
        ``grad_alpha`` (n, m, 2) (``grad_beta``), for 2 ``hess_alpha`` (n, m, 2, 2) (``hess_beta``).
        """
        raise NotImplementedError

    # -------------------------------------------------------------- evaluation
    def __call__(self, points, derivatives: int = 0, outside: str = "raise") -> Coordinates:
        """Evaluate the coordinates at ``points``.

        Parameters
        ----------
        points : (N, 2) array_like
        derivatives : {0, 1, 2}
            Also return gradients (1) or gradients and Hessians (2).
        outside : {"raise", "nan"}
            Points outside the cage raise ``ValueError`` (default) or get rows of NaN.

        Returns
        -------
        Coordinates
        """
        p = points_array(points, "points")
        derivatives = integer(derivatives, "derivatives", minimum=0, maximum=2)
        if derivatives > self.max_derivative:
            raise ValueError(
                f"derivatives={derivatives} requested, but scheme {self.name!r} provides "
                f"derivatives up to order {self.max_derivative}"
            )
        choice(outside, "outside", _OUTSIDE_POLICIES)
        code, index, t = self.cage.classify(p)
        inside = code != OUTSIDE
        if outside == "raise" and not inside.all():
            raise outside_points_error(p, ~inside, "pass outside='nan' to get NaN rows for them")
        if derivatives and np.any(code == ON_VERTEX):
            raise vertex_derivatives_error(p, code == ON_VERTEX, "cage vertices",
                                           "evaluate derivatives at points off the vertices")
        m, n = self.cage.m, len(p)
        shapes = {"alpha": (n, m)}
        if derivatives >= 1:
            shapes["grad_alpha"] = (n, m, 2)
        if derivatives >= 2:
            shapes["hess_alpha"] = (n, m, 2, 2)
        if self.hermite:
            shapes.update({k.replace("alpha", "beta"): s for k, s in list(shapes.items())})
        # rows: a slice (views, no copies) or an index array, from the evaluation engine
        arrays = evaluate_rows(
            lambda rows: self._evaluate(p[rows], code[rows], index[rows], t[rows], derivatives),
            inside, shapes, self._floats_per_point(derivatives), order=self._evaluation_order(p))
        return Coordinates(scheme=self.name, points=p, inside=inside, **arrays)


#: The registry of schemes (:mod:`coords.registry`); :mod:`coords.schemes` declares the
#: built-in ones.  ``register`` (a class decorator), ``available``, ``unavailable`` and
#: ``scheme_class`` (the class of a name) are its module-level functions.
SCHEMES, register, available, unavailable, scheme_class = class_registry(
    "scheme", Scheme, "coords.Scheme", __name__, "scheme_class")


#: Names for "the library's best scheme for this equation": the most accurate one whose set-up
#: stays interactive on the cages users edit.  The lightning schemes are the more accurate
#: (boundary residual ~1e-8 against ~1e-3 for the consistent BEM), but their dense fit costs
#: minutes on a 100-vertex cage (the giraffe's biharmonic fit stops at max_columns with a
#: residual of 1e-3, at 25x the BEM's set-up), so the aliases name the consistent BEM;
#: docs/lightning.md gives the measurements.
ALIASES = {"biharmonic": "biharmonic_bem", "harmonic": "harmonic_bem"}


def make(name: str, cage_or_vertices, **options) -> Scheme:
    """Build a scheme by name and do all its precomputation.

    Parameters
    ----------
    name : str
        One of :func:`available`, or an alias of :data:`ALIASES` (``"biharmonic"``,
        ``"harmonic"``).
    cage_or_vertices : Cage or (m, 2) array_like
    **options
        Scheme options; unknown or invalid ones raise ``ValueError``/``TypeError``.

    Raises
    ------
    ValueError
        For an unknown name.
    ImportError
        For a scheme listed by :func:`unavailable` (the message gives the reason).
    """
    return scheme_class(ALIASES.get(name, name))(cage_or_vertices, **options)


__all__ = ["ALIASES", "Scheme", "SCHEMES", "register", "available", "unavailable", "make",
           "scheme_class"]
