"""Common base of the boundary element schemes (``biharmonic_bem``, ``harmonic_bem``)."""

from __future__ import annotations

import functools
import threading
from dataclasses import dataclass
from typing import Any

from threadpoolctl import ThreadpoolController

from .. import evaluation
from .._validate import choice, integer, positive_real
from ..geometry import N_COMPONENTS
from ..options import Option
from ..scheme import Scheme
from .consistent import ConsistentSystem
from .system import PaperSystem, stack_components

#: Defaults of the consistent formulation (docs/bem_accuracy.md, "Choosing the BEM defaults").
DEFAULT_SUBEDGE_LENGTH = 0.06
#: Sub-edges across narrow parts and next to sharp vertices: at most this fraction of the gap.
#: Measured with ``python -m experiments.bem_accuracy`` (13 cages, 8 random polygons): 0.2 left α
#: errors up to 3.0e-3 / 7.5e-3 (8% / 2%) on 7 of the random polygons and |e|·|∂α/∂n| 0.12 on
#: the comb; 0.1 brings every cage but a notched one within 2e-3 / 5e-3 (worst 1.6e-3 /
#: 4.5e-3) and the comb to 0.0057, for 1.5-5x the precompute time on cages with narrow parts
#: (13 s on a random 40-gon).  0.05 helps further next to very sharp vertices (a random 22-gon
#: with an 11° spike: 3.2e-3 -> 1.2e-3 at 8%) for another 3-5x (43 s on the 40-gon).
DEFAULT_GAP_FACTOR = 0.1
#: At least one virtual vertex per edge: a single coordinate varies on the scale of its own
#: edges (one sub-edge per edge left 5.9e-3 on the 100-vertex flower, two 5e-4).
DEFAULT_VIRTUAL_VERTICES = 1
#: The paper's formulation: virtual vertices per edge (the paper used 2-3).
PAPER_VIRTUAL_VERTICES = 3

# numpy's and scipy's BLAS (both loaded by now: consistent imports scipy.linalg); a controller
# made once, since finding the libraries costs milliseconds per call
_BLAS = ThreadpoolController()


def setup_threads() -> int:
    """BLAS threads of the set-up's dense algebra: coords.evaluation.NUM_THREADS (the
    COORDS_NUM_THREADS environment variable, default all cores), but never more than BLAS has
    now, so that a set-up inside the evaluation pool (BLAS on one thread) or under a user's
    threadpoolctl limit does not oversubscribe the cores."""
    current = [lib["num_threads"] for lib in _BLAS.select(user_api="blas").info()]
    return max(1, min([evaluation.NUM_THREADS] + current))


def _on_setup_threads(precompute):
    """``precompute`` with BLAS limited to :func:`setup_threads` while it runs."""
    @functools.wraps(precompute)
    def pinned(*args, **kwargs):
        with _BLAS.limit(limits=setup_threads(), user_api="blas"):
            return precompute(*args, **kwargs)
    return pinned


@dataclass(frozen=True)
class Formulation:
    """One BEM formulation: its system class and which scheme options it takes.

    ``system(cage, biharmonic, **options)`` is called with the options in ``takes`` as keyword
    arguments, a None replaced by ``defaults[key]``; any other option must be None (else the
    ``ValueError`` ends with ``hint``).  A new formulation is one more :data:`FORMULATIONS`
    entry (and its system class).
    """

    system: type
    takes: tuple[str, ...]
    defaults: dict[str, Any]
    hint: str = ""


#: formulation name -> Formulation (the ``formulation`` option's choices, first the default)
FORMULATIONS = {
    "consistent": Formulation(
        ConsistentSystem, ("virtual_vertices", "subedge_length", "gap_factor", "collocation"),
        {"virtual_vertices": DEFAULT_VIRTUAL_VERTICES, "subedge_length": DEFAULT_SUBEDGE_LENGTH,
         "gap_factor": DEFAULT_GAP_FACTOR}),
    "paper": Formulation(
        PaperSystem, ("virtual_vertices", "collocation"),
        {"virtual_vertices": PAPER_VIRTUAL_VERTICES},
        "the paper's formulation refines with virtual_vertices (equally spaced per edge)"),
}


def _optional_count(value, name):
    return None if value is None else integer(value, name, minimum=0, maximum=200)


def _optional_positive(value, name):
    return None if value is None else positive_real(value, name)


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
    virtual_vertices : int or None, default None
        ``"paper"``: virtual vertices per edge (None: 3).  ``"consistent"``: at least this many
        on every edge (None: 1), besides those the sub-edge length asks for.
    subedge_length : float or None, default None
        ``"consistent"`` only: largest sub-edge length relative to the cage radius (None: 0.06).
    gap_factor : float or None, default None
        ``"consistent"`` only: sub-edges near narrow parts are at most this fraction of the gap
        (None: 0.1).
    collocation : int, default 1
        Collocation points inside every sub-edge (least squares).
    """

    biharmonic = True
    options = {
        "formulation": Option("consistent", lambda v, n: choice(v, n, tuple(FORMULATIONS)),
                              "'consistent' (accurate) or 'paper' (Sec. 4.3, for comparison)"),
        "virtual_vertices": Option(None, _optional_count, "virtual vertices per edge"),
        "subedge_length": Option(None, _optional_positive,
                                 "largest sub-edge length / cage radius (consistent)"),
        "gap_factor": Option(None, _optional_positive,
                             "sub-edge length / width of narrow parts (consistent)"),
        "collocation": Option(1, lambda v, n: integer(v, n, minimum=1, maximum=50),
                              "collocation points inside every sub-edge (least squares)"),
    }

    @_on_setup_threads
    def _precompute(self, formulation, **options):
        entry = FORMULATIONS[formulation]
        for key, value in options.items():
            if key not in entry.takes and value is not None:
                takes = " or ".join(f"formulation={name!r}" for name, other in FORMULATIONS.items()
                                    if key in other.takes)
                raise ValueError(f"{key} applies only to {takes}; {entry.hint}")
        self.system = entry.system(self.cage, self.biharmonic, **{
            key: entry.defaults.get(key) if options[key] is None else options[key]
            for key in entry.takes})
        self._scratch = threading.local()

    def _floats_per_point(self, derivatives):
        return self.system.floats_per_point(derivatives)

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
        out = {}
        out["alpha"], out["grad_alpha"], out["hess_alpha"] = stack_components(alphas, derivatives)
        if self.hermite:
            out["beta"], out["grad_beta"], out["hess_beta"] = stack_components(betas, derivatives)
        return out
