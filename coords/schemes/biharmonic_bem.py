"""Biharmonic coordinates by the boundary element method (Weber, Poranne, Gotsman 2012)."""

from __future__ import annotations

import threading

from .._validate import integer
from ..bem.system import CollocationSystem, stack_components
from ..registry import Option, Scheme, register


@register
class BiharmonicBEM(Scheme):
    """Biharmonic coordinates α, β (paper Sec. 4, Eq. 19; closed forms of Appendix A).

    ``f(x) = Σ α_j(x) f_j + β_j(x) d_j`` is the biharmonic function whose boundary values are
    piecewise linear (``f_j`` at the vertices) and whose inward normal derivative is ``d_j`` on
    edge j, computed by collocation of the boundary integral equations (15)-(16).

    Options
    -------
    virtual_vertices : int, default 3
        Virtual vertices per edge (the paper used 2-3).  Interior error falls about as
        O(h²) in the refined edge length; see README "Choosing the BEM defaults".
    collocation : int, default 1
        Extra collocation points per refined edge, solved in least squares.  At least 1 is
        required: collocation at the vertices alone is unstable.  More points did not improve
        accuracy in our measurements (README, "Choosing the BEM defaults").

    Notes
    -----
    Exact: partition of unity (6), identity reproduction (5), α_j(v_i) = δ_ij and β(v_i) = 0
    (enforced by the recombination described in :mod:`coords.bem.system`).  Approximate and
    measured, not assumed: α on edges against the hat functions, β on edges, and the normal
    derivative conditions of Eq. (7), which fail in a boundary layer about one refined edge
    wide (see the Hermite tests and ``experiments/hermite_properties``).
    Derivatives (``derivatives=1, 2``) are analytic; on the open edges they are the exact
    inner limits.
    """

    name = "biharmonic_bem"
    hermite = True
    lagrange = True
    edge_interpolating = False
    linear_precision = True
    nonnegative = False
    max_derivative = 2
    options = {
        "virtual_vertices": Option(3, lambda v, n: integer(v, n, minimum=0, maximum=200),
                                   "virtual vertices per edge"),
        "collocation": Option(1, lambda v, n: integer(v, n, minimum=1, maximum=50),
                              "extra collocation points per refined edge (least squares)"),
    }
    _biharmonic = True

    def _precompute(self, virtual_vertices, collocation):
        self.system = CollocationSystem(self.cage, virtual_vertices, collocation, self._biharmonic)
        self._scratch = threading.local()

    def _floats_per_point(self, derivatives):
        return self.system.floats_per_point(derivatives)

    def _evaluate(self, points, code, index, t, derivatives):
        # one scratch buffer per thread, reused across chunks (fresh ones cost page faults)
        local = self._scratch
        buffer = getattr(local, "buffer", None)
        if (buffer is None or buffer["basis"].shape[0] != (1, 3, 6)[derivatives]
                or buffer["basis"].shape[1] < len(points)):
            buffer = local.buffer = self.system.basis_buffer(len(points), derivatives)
        alphas, betas = self.system.evaluate(points, code, index, t, derivatives, buffer)
        out = {}
        out["alpha"], out["grad_alpha"], out["hess_alpha"] = stack_components(alphas, derivatives)
        if self.hermite:
            out["beta"], out["grad_beta"], out["hess_beta"] = stack_components(betas, derivatives)
        return out
