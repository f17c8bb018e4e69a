"""Point-to-point deformation: the common interface of every method (paper Sec. 5.4).

The user picks b control points p_i inside the shape and drags them to targets q_i; a method
returns a map of the whole shape that takes every p_i to q_i.  A :class:`Deformer` is built
once per shape and control-point set (every expensive step, coordinate evaluation or mesh
factorisation, happens then); :meth:`Deformer.solve` is the per-frame step and returns a
:class:`P2PResult` whose :meth:`~P2PResult.map` samples the deformation anywhere in the shape.

Methods register themselves with :func:`register` and are built by name with :func:`make`;
:func:`unavailable` names the built-in ones whose backend is missing.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .._validate import choice, points_array
from ..cage import INSIDE, OUTSIDE, Cage, as_cage
from ..convergence import NotConverged, report
from ..options import Option, set_up
from ..registry import class_registry


@dataclass(frozen=True, eq=False)
class P2PResult:
    """One solve of a point-to-point deformation.

    Attributes
    ----------
    method : str
        Registry name of the method.
    targets : (b, 2) float
        The control points' target positions q_i.
    residual : float
        max_i |f(p_i) - q_i| (in the shape's units).
    energy : float
        The method's own objective at the solution (its definition is the method's docstring).
    iterations : int
        Iterations of the solver (1 for a direct linear solve).
    step_iterations : tuple of int or None
        Iterative methods that solve in continuation steps (``thickness``): the iterations
        of every attempted step, in order, including attempts that failed and were retried
        as shorter steps (their sum is ``iterations``).  None for the other methods.
    seconds : float
        Wall time of the solve.
    converged : bool
    target_cage : Cage or None
        Cage-based methods: the deformed cage f_j (an (m, 2) vertex array wrapped as a Cage
        only when it is a simple polygon; see ``target_vertices``).
    target_vertices : (m, 2) float or None
        Cage-based methods: the target cage vertices f_j.
    d : (m, 2) float or None
        Cage-based Hermite methods: the normal-derivative vectors d_j.
    edge_guard_active : bool or None
        ``thickness``: whether its edge-collapse guard (not in the paper; see
        :class:`~coords.p2p.thickness.ThicknessPreserving`) is active at the returned solution,
        i.e. some target edge is shorter than ``min_edge_ratio`` times its rest length, so the
        result minimises the guarded energy rather than the paper's Eq. (22).  None for the
        other methods.
    min_jacobian : float or None
        ``thickness`` with ``injective=True``: the smallest det J over its interior samples,
        relative to its value at rest (1 for the identity; > ``FOLD_RATIO`` on every iterate it
        accepts, so no sample is folded).  None otherwise.
    state : dict
        What a warm start of the same deformer needs (method-specific).
    """

    method: str
    targets: np.ndarray
    residual: float
    energy: float
    iterations: int
    seconds: float
    converged: bool
    _mapper: Callable[[np.ndarray], np.ndarray] = field(repr=False)
    target_vertices: np.ndarray | None = None
    d: np.ndarray | None = None
    state: dict = field(default_factory=dict, repr=False)
    step_iterations: tuple[int, ...] | None = None
    edge_guard_active: bool | None = None
    min_jacobian: float | None = None
    _shape: Cage | None = field(default=None, repr=False)

    @property
    def target_cage(self) -> Cage | None:
        """The deformed cage as a :class:`~coords.Cage` (raises ValueError if it is not simple)."""
        return None if self.target_vertices is None else Cage(self.target_vertices)

    def map(self, points, outside: str = "raise") -> np.ndarray:
        """Images f(x) of source points x inside the shape.

        Parameters
        ----------
        points : (N, 2) array_like
        outside : {"raise", "nan"}
            What happens to points outside the shape: the method's own behaviour ("raise":
            cage- and mesh-based methods raise ValueError, MLS extends its map), or rows of NaN
            ("nan"; points on the boundary count as inside).

        Returns
        -------
        (N, 2) float
        """
        p = points_array(points, "points")
        choice(outside, "outside", ("raise", "nan"))
        if outside == "raise" or self._shape is None:
            return self._mapper(p)
        code, _, _ = self._shape.classify(p, name="points")
        inside = code != OUTSIDE
        out = np.full((len(p), 2), np.nan)
        if inside.any():
            out[inside] = self._mapper(p[inside])
        return out


class Deformer:
    """Base class of point-to-point deformation methods.

    Subclasses set ``name``, ``cage_based`` and ``options``, and implement ``_precompute``
    (everything that depends only on the shape and the control points) and
    ``_solve(targets, warm_start) -> dict`` with the :class:`P2PResult` fields other than
    ``method``, ``targets`` and ``seconds``.

    Parameters
    ----------
    cage : Cage or (m, 2) array_like
        The shape's outline (for cage-based methods, also the cage).
    control_points : (b, 2) array_like
        Points strictly inside the shape, pairwise distinct; b >= 1.
    **options
        Method options (``type(self).options``; conventions in :mod:`coords.options`).  The
        iterative methods take ``not_converged`` (:mod:`coords.convergence`): a set-up or solve
        that stops at its limit raises :class:`NotConverged` (default) or warns.

    Attributes
    ----------
    params : dict
        Every option that applies, with the value used (defaults resolved for this shape).
    convergence_failure : str or None
        Set by ``_precompute`` when an iterative set-up stopped short of convergence.
    """

    name: str = ""
    #: the map is f = Σ α_j f_j (+ β_j d_j) for a target cage that the solve returns
    cage_based: bool = False
    options: dict[str, Option] = {}
    #: former option names -> the sentence naming their replacement (given, they raise)
    renamed_options: dict[str, str] = {}
    convergence_failure: str | None = None
    params: dict[str, Any]

    def __init__(self, cage, control_points, **options):
        self.cage: Cage = as_cage(cage)
        self.control_points = control_points_array(self.cage, control_points)
        set_up(self, options, f"p2p method {self.name!r}")

    def __repr__(self) -> str:
        opts = "".join(f", {k}={v!r}" for k, v in self.params.items())
        return f"{type(self).__name__}({self.cage!r}, b={len(self.control_points)}{opts})"

    @property
    def b(self) -> int:
        """Number of control points."""
        return len(self.control_points)

    def solve(self, targets, warm_start: P2PResult | None = None) -> P2PResult:
        """Deform so that control point i goes to ``targets[i]``.

        Parameters
        ----------
        targets : (b, 2) array_like
        warm_start : P2PResult, optional
            A previous result of this deformer (e.g. the last frame of a drag); iterative
            methods start from it.

        Returns
        -------
        P2PResult

        Raises
        ------
        NotConverged
            If an iterative method stops at its iteration limit short of convergence (with
            ``not_converged="raise"``, the default; ``"warn"`` returns the result, ``converged``
            False, with a :class:`~coords.convergence.ConvergenceWarning`).
        """
        q = points_array(targets, "targets")
        if q.shape != self.control_points.shape:
            raise ValueError(f"targets must have shape {self.control_points.shape} (one target "
                             f"per control point), got {q.shape}")
        if warm_start is not None:
            if not isinstance(warm_start, P2PResult):
                raise TypeError(f"warm_start must be a P2PResult from a previous solve, got "
                                f"{type(warm_start).__name__}")
            if warm_start.method != self.name or warm_start.state.get("deformer") != id(self):
                raise ValueError("warm_start must come from a previous solve of this deformer")
        start = time.perf_counter()
        fields = self._solve(q, warm_start)
        seconds = time.perf_counter() - start
        state = dict(fields.pop("state", {}))
        state["deformer"] = id(self)
        result = P2PResult(method=self.name, targets=q, seconds=seconds, state=state,
                           _shape=self.cage, **fields)
        if not result.converged:
            report(self.params["not_converged"],
                   f"p2p method {self.name!r} did not converge in {result.iterations} iterations"
                   f"{self._budget_note(result)} (constraint residual {result.residual:.2e}, "
                   f"energy {result.energy:.6g}); the last iterate is in NotConverged.result",
                   result)
        return result

    def _last_evaluation(self, points: np.ndarray, evaluate: Callable):
        """``evaluate(points)``, remembered for the last ``points`` array: a drag maps the same
        sample points at every frame, and the coordinates do not change between frames."""
        key = (points.shape, points.tobytes())
        if getattr(self, "_evaluated_key", None) != key:
            self._evaluated_key, self._evaluated = key, evaluate(points)
        return self._evaluated

    def _budget_note(self, result: P2PResult) -> str:
        """Text after "did not converge in N iterations" in a NotConverged message (e.g. how
        the iteration limit applies); empty by default."""
        return ""

    # -------------------------------------------------------------- to implement
    def _precompute(self, **options) -> None:
        """All work that depends only on the shape and the control points."""

    def _solve(self, targets: np.ndarray, warm_start: P2PResult | None) -> dict:
        raise NotImplementedError


#: Smallest distance between two control points, relative to the shape's diameter.  Closer
#: pairs make the constraints nearly dependent: on the bar (three points, two of them lifted
#: by 0.5), thickness needed 20-24 iterations for gaps of 1e-7 to 1e-3 of the diameter, but 550
#: for 1e-8 and did not converge (691 iterations) for 1e-9.
MIN_SEPARATION = 1e-6


def control_points_array(cage: Cage, control_points) -> np.ndarray:
    """Validate control points: (b, 2), b >= 1, strictly inside ``cage``, pairwise at least
    ``MIN_SEPARATION * cage.diameter`` apart.

    Parameters
    ----------
    cage : Cage
    control_points : (b, 2) array_like

    Returns
    -------
    (b, 2) float

    Raises
    ------
    ValueError
        Naming the first offending row, or the pairs of rows that are too close (the first
        five and how many more).
    """
    p = points_array(control_points, "control_points")
    if len(p) < 1:
        raise ValueError("control_points: at least one control point is needed, got none")
    code, _, _ = cage.classify(p, name="control_points")
    inside = code == INSIDE
    if not inside.all():
        row = int(np.flatnonzero(~inside)[0])
        where = "outside" if code[row] == OUTSIDE else "on the boundary of"
        raise ValueError(f"control_points must lie strictly inside the cage: row {row}, "
                         f"{p[row].tolist()}, is {where} it")
    gaps = np.hypot(*(p[:, None, :] - p[None, :, :]).transpose(2, 0, 1))
    limit = MIN_SEPARATION * cage.diameter
    close = np.argwhere(np.triu(gaps < limit, k=1))
    if close.size:
        pairs = ", ".join(f"rows {int(i)} and {int(j)} ({gaps[i, j]:.3g} apart)"
                          for i, j in close[:5])
        more = f" and {len(close) - 5} more pairs" if len(close) > 5 else ""
        raise ValueError(f"control_points must be distinct, at least {MIN_SEPARATION:g} x the "
                         f"shape's diameter ({limit:.3g}) apart; too close: {pairs}{more}")
    return p


#: The registry of p2p methods (:mod:`coords.registry`); :mod:`coords.p2p` declares the
#: built-in ones.  ``register`` (a class decorator), ``available``, ``unavailable`` and
#: ``method_class`` (the class of a name) are its module-level functions.
METHODS, register, available, unavailable, method_class = class_registry(
    "p2p method", Deformer, "coords.p2p.Deformer", __name__, "method_class")


def make(name: str, cage, control_points, **options) -> Deformer:
    """Build the p2p deformer ``name`` for a shape and control points (all precomputation).

    Raises ``ValueError`` for an unknown name and ``ImportError`` (with the reason) for one
    listed by :func:`unavailable`.
    """
    return method_class(name)(cage, control_points, **options)
