"""Common base of the boundary element schemes (``biharmonic_bem``, ``harmonic_bem``)."""

from __future__ import annotations

import functools
import threading

import numpy as np

from .. import _blas, evaluation, expansion
from ..affine import AffineProjection
from .._validate import choice, integer, points_array, positive_real
from ..geometry import INSIDE, N_COMPONENTS, OUTSIDE
from ..result import Coordinates
from ..options import Derived, Option
from ..scheme import Scheme
from . import farfield
from .consistent import CORNER_MODES, TSVD_CUTOFF, ConsistentSystem
from .system import PaperSystem, stack_components

#: Default largest sub-edge of the consistent formulation, as a fraction of the cage *radius*
#: (largest centroid-vertex distance; docs/bem_accuracy.md, "Choosing the BEM defaults").  The
#: option ``max_subedge_length`` is relative to the diameter like every resolution length; its
#: default is this times radius / diameter, so that the default sub-edges are similarity
#: covariant (the bounding-box diameter changes under rotation, the radius does not).
DEFAULT_SUBEDGE_RADII = 0.06
#: Sub-edges across narrow parts and next to sharp vertices: at most this fraction of the gap.
#: Measured with ``python -m experiments.bem_accuracy`` (13 cages, 8 random polygons): 0.2 left α
#: errors up to 3.0e-3 / 7.5e-3 (8% / 2%) on 7 of the random polygons and |e|·|∂α/∂n| 0.12 on
#: the comb; 0.1 brings every cage but a notched one within 2e-3 / 5e-3 (worst 1.6e-3 /
#: 4.5e-3) and the comb to 0.0057, for 1.5-5x the precompute time on cages with narrow parts.
#: 0.05 helps further next to very sharp vertices (a random 22-gon with an 11° spike: 3.2e-3 ->
#: 1.2e-3 at 8%) for another 3-5x.
DEFAULT_GAP_FACTOR = 0.1
#: At least two sub-edges (one virtual vertex) per edge: a single coordinate varies on the
#: scale of its own edges (one sub-edge per edge left 5.9e-3 on the 100-vertex flower, two 5e-4).
DEFAULT_MIN_SUBEDGES = 2
#: The paper's formulation: virtual vertices per edge (the paper used 2-3).
PAPER_VIRTUAL_VERTICES = 3

def _on_setup_threads(precompute):
    """``precompute`` with BLAS on one thread while it runs, its large factorisation on
    :func:`coords._blas.setup_threads` (:func:`coords._blas.serial_setup`)."""
    @functools.wraps(precompute)
    def pinned(*args, **kwargs):
        with _blas.serial_setup():
            return precompute(*args, **kwargs)
    return pinned


#: formulation name -> its boundary system class (the ``formulation`` option's choices, first
#: the default).  ``system(cage, biharmonic, **options)`` gets the options that apply to the
#: formulation (``Option.applies`` in :attr:`BEMScheme.options`); a new formulation is one more
#: entry, its system class and its options.
FORMULATIONS = {"consistent": ConsistentSystem, "paper": PaperSystem}
_CONSISTENT, _PAPER = ("formulation", ("consistent",)), ("formulation", ("paper",))


def default_subedge_length(cage) -> float:
    """The default ``max_subedge_length`` of ``cage``: :data:`DEFAULT_SUBEDGE_RADII` × radius /
    diameter."""
    return DEFAULT_SUBEDGE_RADII * cage.radius / cage.diameter


def _renamed_subedge_length(scheme) -> str:
    ratio = scheme.cage.radius / scheme.cage.diameter
    return (f"use max_subedge_length, relative to the cage diameter instead of the radius "
            f"(subedge_length=s is max_subedge_length=s*{ratio:.6g} for this cage: radius / diameter)")


class BEMScheme(Scheme):
    """A scheme computed by the boundary element method.

    The two registered subclasses differ only in the equation they solve, the public class
    attribute ``biharmonic``: ``True`` for ``biharmonic_bem`` (``Δ²w = 0``, α and β, paper
    Sec. 4), ``False`` for ``harmonic_bem`` (``Δw = 0``, α only; the paper's Eq. 16 used for
    the function itself).  Everything else (options, refinement, evaluation) is shared.

    Attributes
    ----------
    biharmonic : bool
        The equation: biharmonic (True) or harmonic (False).
    system : PaperSystem or ConsistentSystem
        The solved boundary system of the chosen ``formulation`` (an implementation detail;
        use :meth:`laplacian_operator` for the AHAP energy).

    Other Parameters
    ----------------
    formulation : {"consistent", "paper"}, default "consistent"
        ``"consistent"``: :class:`coords.bem.consistent.ConsistentSystem` (one least-squares
        problem for the Laplacian data, vertex singularities taken out analytically, both
        boundary conditions imposed).  ``"paper"``: the two-stage solve of the paper's Sec. 4.3
        (:class:`coords.bem.system.PaperSystem`), kept for comparison.
    max_subedge_length : float, default 0.06 × radius / diameter
        ``"consistent"`` only: largest sub-edge length relative to the cage diameter (0.03 for
        the square, whose radius is half its diameter).
    gap_factor : float, default 0.1
        ``"consistent"`` only: sub-edges near narrow parts are at most this fraction of the gap.
    min_subedges_per_edge : int, default 2
        ``"consistent"`` only: every edge gets at least this many sub-edges, besides those the
        two lengths above ask for.
    virtual_vertices_per_edge : int, default 3
        ``"paper"`` only: exactly this many equally spaced virtual vertices on every edge.
    corner_modes : {"stepped", "rich"}, default "stepped"
        ``"consistent"`` only: which clamped-wedge (harmonic: Dirichlet) corner modes to attach
        (:data:`coords.bem.consistent.CORNER_MODES`).  ``"rich"`` attaches them at every vertex
        up to higher exponents: 9-175x closer to the lightning coordinates on the cages of
        docs/bem_accuracy.md ("Corner modes at every vertex"), for 3-10x the mode columns.
    filter_cutoff : float, default 1e-8
        ``biharmonic_bem`` with ``"consistent"`` only: μ / σ_max of the Tikhonov filter of its
        least-squares solve (:data:`coords.bem.consistent.TSVD_CUTOFF`).  With
        ``corner_modes="rich"`` and shorter sub-edges the default filter, not the sub-edges,
        limits the accuracy; 1e-12 lets it converge (docs/bem_accuracy.md, "Converging to the
        lightning coordinates"), at the price of partition of unity and identity at ~1e-9
        instead of ~1e-12 on coarse sub-edges.
    collocation : int, default 1
        Collocation points inside every sub-edge (least squares).
    """

    biharmonic = True
    options = {
        "formulation": Option("consistent", lambda v, n: choice(v, n, tuple(FORMULATIONS)),
                              "'consistent' (accurate) or 'paper' (Sec. 4.3, for comparison)"),
        "max_subedge_length": Option(
            Derived(lambda scheme, params: default_subedge_length(scheme.cage), "0.06 x radius / diameter"),
            positive_real,
            "largest sub-edge length / cage diameter", _CONSISTENT),
        "gap_factor": Option(DEFAULT_GAP_FACTOR, positive_real,
                             "sub-edge length / width of narrow parts", _CONSISTENT),
        "min_subedges_per_edge": Option(DEFAULT_MIN_SUBEDGES,
                                        lambda v, n: integer(v, n, minimum=1, maximum=201),
                                        "at least this many sub-edges on every edge", _CONSISTENT),
        "virtual_vertices_per_edge": Option(PAPER_VIRTUAL_VERTICES,
                                            lambda v, n: integer(v, n, minimum=0, maximum=200),
                                            "exactly this many virtual vertices on every edge", _PAPER),
        "corner_modes": Option("stepped", lambda v, n: choice(v, n, CORNER_MODES),
                               "'stepped' (measured rule, fast) or 'rich' (modes at every vertex)",
                               _CONSISTENT),
        "collocation": Option(1, lambda v, n: integer(v, n, minimum=1, maximum=50),
                              "collocation points inside every sub-edge (least squares)"),
    }
    renamed_options = {
        "virtual_vertices": "formulation='paper' takes virtual_vertices_per_edge (exactly that many "
                            "per edge), formulation='consistent' min_subedges_per_edge (at least "
                            "that many sub-edges per edge: virtual_vertices + 1)",
        "subedge_length": _renamed_subedge_length,
    }

    #: Evaluated rows are projected onto Eqs. 5-6 (:mod:`coords.affine`); False gives the rows
    #: as solved, to measure how well the solve itself keeps the exact promises.
    project_rows = True

    @_on_setup_threads
    def _precompute(self, formulation, **options):
        self.system = FORMULATIONS[formulation](self.cage, self.biharmonic, **options)
        self._scratch = threading.local()
        # the solved coefficients meet Eqs. 5-6 to rounding, an evaluated row only to rounding
        # times their size (1e-9 at small filter cut-offs): _evaluate projects it back
        self._affine = AffineProjection(self.cage, self.hermite)
        self._farfield = (farfield.FarField(self.system, self.cage, self._affine)
                          if formulation == "consistent" else None)

    def _floats_per_point(self, derivatives):
        return self.system.floats_per_point(derivatives)

    #: Values at interior points are taken from local expansions on dyadic boxes where those
    #: are accurate (:meth:`__call__`, :mod:`coords.bem.farfield`); False evaluates every point
    #: term by term (the reference the expansions are tested against).
    expand_interior = True
    #: Largest block of a box's points evaluated at once (its series and near field).
    SERIES_ROWS = 4096

    def __call__(self, points, derivatives: int = 0, outside: str = "raise") -> Coordinates:
        """As :meth:`coords.Scheme.__call__`.  With the consistent formulation, values
        (``derivatives=0``) at points strictly inside are served, box by box, from a local
        expansion of the far boundary plus the near boundary term by term
        (:mod:`coords.bem.farfield`), where the expansion's coefficients decay to the rounding
        noise of the term-by-term values; every other point, and every derivative, is
        evaluated term by term."""
        p = points_array(points, "points")
        derivatives = integer(derivatives, "derivatives", minimum=0, maximum=2)
        choice(outside, "outside", ("raise", "nan"))
        if (derivatives != 0 or not self.expand_interior or not self.project_rows
                or self._farfield is None or len(p) < expansion.MIN_POINTS):
            return super().__call__(p, derivatives, outside)
        code = self.cage.classify(p)[0]
        if outside == "raise" and np.any(code == OUTSIDE):
            return super().__call__(p, derivatives, outside)  # it names the rows
        inner = np.flatnonzero(code == INSIDE)
        m = self.cage.m
        alpha = np.empty((len(p), m))
        beta = np.empty((len(p), m)) if self.hermite else None
        done = np.zeros(len(p), dtype=bool)
        if inner.size >= expansion.MIN_POINTS:
            far = self._farfield
            centre = complex(*self.cage.centroid)
            z = ((p[inner, 0] + 1j * p[inner, 1]) - centre) / self.cage.radius
            boxes = far.boxes(z)

            def work(b):
                rows_b, c, r, fitted = boxes[b]
                for first in range(0, len(rows_b), self.SERIES_ROWS):  # bounded memory
                    rows = rows_b[first:first + self.SERIES_ROWS]
                    a_, b_ = far.values(fitted, c, r, z[rows], p[inner[rows]])
                    alpha[inner[rows]] = a_
                    if self.hermite:
                        beta[inner[rows]] = b_

            evaluation.run_chunks(work, range(len(boxes)))
            for rows, *_ in boxes:
                done[inner[rows]] = True
        rest = np.flatnonzero(~done)
        if rest.size:
            res = super().__call__(p[rest], derivatives, outside)
            alpha[rest] = res.alpha
            if self.hermite:
                beta[rest] = res.beta
        return Coordinates(scheme=self.name, points=p, inside=code != OUTSIDE, alpha=alpha,
                           beta=beta)

    def laplacian_operator(self):
        """Rows of the boundary Laplacian energy of the map (paper Eq. 20), biharmonic only.

        Returns
        -------
        LB, LC : (n, m) float
            ``LB @ f + LC @ d`` are the (weighted) Laplacian samples of the map with vertex data
            f (m,) or (m, k) and inward normal derivatives d, in the user's units; n depends on
            the formulation (refined vertices for ``"paper"``, sub-edge midpoints for
            ``"consistent"``).  ``Σ (LB f + LC d)²`` is the As-Harmonic-As-Possible energy.

        Raises
        ------
        ValueError
            For a harmonic scheme (``biharmonic = False``): its Laplacian vanishes.
        """
        return self.system.laplacian_operator()

    def _evaluate(self, points, code, index, t, derivatives):
        # one scratch buffer per thread, reused across chunks (fresh ones cost page faults)
        local = self._scratch
        buffer = getattr(local, "buffer", None)
        if (buffer is None or buffer["basis"].shape[0] != N_COMPONENTS[derivatives]
                or buffer["basis"].shape[1] < len(points)):
            buffer = local.buffer = self.system.basis_buffer(len(points), derivatives)
        alphas, betas = self.system.evaluate(points, code, index, t, derivatives, buffer)
        targets = AffineProjection.targets(points, derivatives) if self.project_rows else []
        for k, target in enumerate(targets):
            self._affine.project_in_place(alphas[k], betas[k] if self.hermite else None, target)
        out = {}
        out["alpha"], out["grad_alpha"], out["hess_alpha"] = stack_components(alphas, derivatives)
        if self.hermite:
            out["beta"], out["grad_beta"], out["hess_beta"] = stack_components(betas, derivatives)
        return out


def _cutoff(value, name):
    value = positive_real(value, name)
    if value >= 1.0:
        raise ValueError(f"{name} must be < 1 (relative to the largest singular value), got {value!r}")
    return value


def biharmonic_options(options: dict) -> dict:
    """``options`` (:attr:`BEMScheme.options`) with ``filter_cutoff`` before ``collocation``:
    only the biharmonic consistent system has a filtered solve."""
    out = {}
    for key, option in options.items():
        if key == "collocation":
            out["filter_cutoff"] = Option(TSVD_CUTOFF, _cutoff,
                                          "Tikhonov filter cut-off / largest singular value",
                                          _CONSISTENT)
        out[key] = option
    return out
