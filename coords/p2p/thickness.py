r"""Thickness-preserving point-to-point deformation (paper Sec. 5.4, Eqs. 21-22).

The map is a Hermite cage map ``f(x) = Σ_j α_j(x) f_j + β_j(x) d_j`` (Eq. 4) whose normal
derivatives are the target cage's inward unit normals, ``d_j = n̂'_j(f) = ±(f_{j+1} - f_j)^⊥ /
|f_{j+1} - f_j|`` (unit local thickness σ_j = n̂'_jᵀ d_j = 1 on every edge, Eq. 21, and an
orthogonal boundary Jacobian).  The unknowns are the target cage vertices f_j alone; they
minimise the boundary energy of Eq. (22),

    E(f) = ∫_∂Ω ‖∂²f/∂n²‖² ds ≈ Σ_k w_k ‖n_kᵀ H_f(x_k) n_k‖²,

over boundary samples x_k spaced uniformly along every edge (weights w_k their share of arc
length), subject to f(p_i) = q_i at the control points.

Solver.  ``r(f) = A f + B d(f)`` (A, B: (K, m), the second normal derivatives of α and β at
the samples) and the constraints ``c(f) = Cα f + Cβ d(f) - q`` are linear in (f, d), and d is
the only non-linearity, so each iteration linearises d(f) and solves the equality-constrained
linear least-squares problem for the step exactly (Gauss-Newton SQP, one small dense KKT
system of size 2m + 2b) with a backtracking line search on ``E + ν ‖c‖₁``.  A light
Levenberg-Marquardt damping handles the directions the energy does not see (a rotation about a
single control point).  The identity (f_j = v_j, d_j = n_j) has E = 0 by linear precision,
so a cold solve starts from the rigid motion that best fits the control points; a warm
start begins at a previous solution.  ``injective=True`` (not in the paper) adds a barrier on
det J at interior samples and refuses trial steps that fold one (class notes).
"""

from __future__ import annotations

import numba
import numpy as np
import scipy.linalg as sla

from .._blas import CONTROLLER as _BLAS
from .._validate import integer
from ..options import NOT_CONVERGED, Derived, Option
from ..scheme import Scheme, make as make_scheme
from .base import Deformer, register
from .fit import fit_similarity

#: Boundary samples per unit of the average edge length (Eq. 22's quadrature): the energy is
#: sampled about 4 times per edge on average.
SAMPLES_PER_EDGE = 4
#: Position of a sample inside its share of the edge: about the middle (the golden ratio's
#: fractional part minus 1/8, irrational).
SAMPLE_OFFSET = (np.sqrt(5.0) - 1.0) / 2.0 - 0.125
#: Constraint tolerance relative to the cage diameter (the targets are met to 1e-9 of the cage size).
CONSTRAINT_TOLERANCE = 1e-9
#: Largest control-point move per continuation step of a cold solve, relative to the diameter.
CONTINUATION_STEP = 0.025
#: Weight of the edge-collapse guard (class notes).  With 1, edges of the snake drag still
#: shrank to 2% of their rest length and the 10-frame drag stalled at frame 9; with 100 the
#: 4- and 10-frame drags both converge (8 iterations per frame) to the same energy, 42.9, with
#: every edge above 7.6% of its rest length.
GUARD_WEIGHT = 100.0
#: How often a failed step toward the targets may be halved before the solve gives up.
MAX_HALVINGS = 4
#: Levenberg-Marquardt damping relative to the mean diagonal of the Gauss-Newton matrix: small
#: enough to leave the step unchanged where the energy has curvature (checked in the tests
#: against the undamped optimum), large enough to make the KKT matrix non-singular.
DAMPING = 1e-10
#: ``injective=True``: interior samples of det J, about this many (centroids of a triangulation
#: of the shape with about as many triangles).
INJECTIVE_SAMPLES = 3000
#: ``injective=True``: a trial step is refused where any sample's det J falls to this fraction
#: of its rest value or below (a margin above 0, for the map between the samples).
FOLD_RATIO = 0.01
#: ``injective=True``: the fold barrier acts on samples whose det J is below this fraction of
#: its rest value (zero above it, so a map compressed less than this is untouched).
BARRIER_RATIO = 0.1
#: ``injective=True``: weight of the fold barrier, per active sample, times 1/diameter (the
#: units of E).  On 8 random bar drags of the robustness protocol (seed 0), 1, 10 and 100 gave
#: 18, 10 and 10 NotConverged frames of 80 and, where the barrier was active, final smallest
#: det J ratios 0.012-0.085, 0.018-0.092 and 0.071-0.099: with 1 the optimum presses against
#: the refusal margin.
BARRIER_WEIGHT = 10.0

# The solve's dense algebra is on (2m, 2m) matrices (m ~ 100): OpenBLAS's threads only add
# synchronisation there, which costs most on a loaded machine, so a solve runs single-threaded
# (through the package's one ThreadpoolController, coords._blas.CONTROLLER).


def _scheme_option(value, name):
    if isinstance(value, Scheme):
        return value
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a scheme name or a coords.Scheme, got {type(value).__name__}")
    return value


def _ratio(value, name):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    if not 0.0 <= float(value) < 1.0:
        raise ValueError(f"{name} must be in [0, 1), got {value!r}")
    return float(value)


def _boolean(value, name):
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {type(value).__name__} {value!r}")
    return bool(value)


def _iterations(value, name):
    return integer(value, name, minimum=1, maximum=10_000)


#: The ``samples`` option of the methods that sample the boundary (``thickness``, ``vhm``).
SAMPLES = Option(Derived(lambda deformer, params: SAMPLES_PER_EDGE * deformer.cage.m,
                         f"{SAMPLES_PER_EDGE} x the number of edges"),
                 lambda v, n: integer(v, n, minimum=1), "boundary samples (at least one per edge)")


@register
class ThicknessPreserving(Deformer):
    """Thickness-preserving deformation (paper Sec. 5.4): module docstring for the energy
    and the solver.

    Other Parameters
    ----------------
    scheme : str or Scheme, default "biharmonic_bem"
        A Hermite scheme (with β) that provides second derivatives, by name (built on the
        cage with its defaults) or already built on the same cage.
    samples : int, default ``SAMPLES_PER_EDGE`` × m
        Number of boundary samples of Eq. (22), at least one per cage edge (the count per edge
        is rounded, so the total can differ slightly).
    max_iterations : int, default 100
        SQP iterations allowed to each continuation step (a warm start is one step); a step
        that does not converge within them is retried as a shorter step, and the
        ``not_converged`` policy applies once the step cannot be shortened.
    not_converged : {"raise", "warn"}, default "raise"
        :class:`~coords.p2p.NotConverged` (carrying the last iterate) or a warning
        (:mod:`coords.convergence`).
    min_edge_ratio : float in [0, 1), default 0.1
        The edge-collapse guard (below); 0 switches it off.
    injective : bool, default False
        Keep det J > 0 at interior samples (the fold barrier, below; not in the paper).
    injective_samples : int, default ``INJECTIVE_SAMPLES``
        ``injective=True`` only: about how many interior samples of det J (at least 10).

    Attributes
    ----------
    scheme : Scheme
    sample_points : (K, 2) float
        Boundary samples x_k (never at a vertex, nor at the BEM's sub-edge nodes: the
        Hessians are singular there).
    sample_weights : (K,) float
        Their arc-length weights (Σ = perimeter).
    injectivity_points : (S, 2) float or None
        ``injective=True``: the interior samples y_s of det J; None otherwise.

    Notes
    -----
    ``energy`` of a result is E(f) of Eq. (22) (units 1/length: it is scale-dependent, like
    the paper's); ``residual`` is max_i |f(p_i) - q_i|, at most ``CONSTRAINT_TOLERANCE`` ×
    diameter on return; the solve stops when the full SQP step is below 1e-9 × diameter.
    ``step_iterations`` lists the iterations of every continuation step attempted and
    ``edge_guard_active`` says whether the guard below is active at the solution.  At most
    ``m`` control points: 2b constraints on the 2m unknowns f_j.

    Edge-collapse guard (not in the paper).  E sees only second normal derivatives, so it does
    not resist tangential compression, and the optimum can shrink a target edge to nothing:
    dragging the giraffe's head up and forward (set-up ``"fig7"``) drove a back edge to 6e-8
    of its rest length, where d_j is undefined and the solver stalled.  Where an edge is
    shorter than ``min_edge_ratio`` times its rest length the objective gains
    ``GUARD_WEIGHT Σ_j (|e⁰_j| / diameter²) log²(|e_j| / (ρ |e⁰_j|))`` (same units as E; zero
    above the floor, so any configuration that keeps every edge above it is untouched).
    ``result.edge_guard_active`` says whether it is active at the solution (then the result
    minimises the guarded energy, not Eq. (22)), ``result.state["edge_guard"]`` its value
    (0 when inactive).

    Sampling.  On a polygonal cage d jumps at every vertex, so ∂²f/∂n² grows like 1/r toward the
    vertices and the integral of Eq. (22) diverges; the sum over uniform samples (the paper's
    discretisation) grows with their number and the optimum depends on it: on the bar drag of
    the Fig. 1 experiment E = 2.28, 5.59, 11.56, 21.79 for 2, 4, 8, 16 samples per edge, and
    the map moves by 7.8% of the diameter between 4 and 16 per edge (docs/deformation.md, "Findings").

    Fold barrier (``injective=True``; not in the paper).  Eq. (22) does not see folds: on the
    random drags of ``python -m compare.benchmark p2p-robustness`` most final frames have an
    inverted triangle.  The map f(x) = Σ α_j(x) f_j + β_j(x) d_j is linear in (f, d), so its
    Jacobian J(y_s) = Σ_j f_j ∇α_j(y_s)ᵀ + d_j ∇β_j(y_s)ᵀ at fixed interior samples y_s (the
    centroids of a triangulation and a layer inside the edges, ``injectivity_points``) costs
    one (2S, 2m) product per iterate, and det J is quadratic in (f, d).  With t_s = det J(y_s) / det J⁰(y_s) (its rest
    value, 1 by linear precision): (a) the line searches refuse every trial point with some
    t_s <= ``FOLD_RATIO``, and every iterate accepted starts from the rigid fit (t = 1) or a
    previous unfolded solve, so no accepted iterate folds a sample; (b) the objective gains
    ``BARRIER_WEIGHT / diameter Σ_s log²(t_s / BARRIER_RATIO)`` over the samples with t_s <
    ``BARRIER_RATIO`` (zero above, so a map compressed less than that is untouched; unbounded
    as t_s → 0, so the optimum stays inside), with its exact Gauss-Newton and Newton terms.
    ``result.min_jacobian`` is min_s t_s, ``result.state["fold_barrier"]`` the barrier's
    value and ``result.state["fold_refusals"]`` the trial points refused in the solve.  When
    the targets cannot be reached without folding a sample (say a control point dragged past a
    fixed neighbour), the continuation step toward them is halved ``MAX_HALVINGS`` times and
    :class:`~coords.p2p.NotConverged` is raised; its ``.result`` is the last unfolded iterate,
    with ``residual`` the distance still to go.  det J > 0 at the samples is local
    injectivity at them only: the map can still fold between them (on the random drags of the
    robustness protocol, at 0.01% of random interior points in 2 of 10 giraffe and snake
    drags), and nothing stops the target cage from overlapping itself.
    The cost: one barrier evaluation per trial point, and shorter continuation steps where
    folding trials are refused (measured: docs/deformation.md, "Keeping ours injective").

    Robustness.  A cold solve starts from the best rigid fit of the control points and walks
    to the targets in steps of at most ``CONTINUATION_STEP`` × diameter, each with its own
    ``max_iterations``; a step whose SQP iteration fails is halved, up to ``MAX_HALVINGS``
    times.  The energy is non-convex:
    different drag paths can end in different local minima (measured: the bending giraffe
    drag reaches E = 93.44 in 4, 10 and 20 frames).
    """

    name = "thickness"
    cage_based = True
    options = {
        "scheme": Option("biharmonic_bem", _scheme_option, "Hermite scheme (name or built)"),
        "samples": SAMPLES,
        "max_iterations": Option(100, _iterations, "Gauss-Newton iteration limit per continuation step"),
        "min_edge_ratio": Option(0.1, _ratio, "edges shorter than this fraction of their rest "
                                 "length are penalised (0: never)"),
        "not_converged": NOT_CONVERGED,
        "injective": Option(False, _boolean, "keep det J > 0 at interior samples (a fold "
                            "barrier and a line search that refuses folding steps)"),
        "injective_samples": Option(INJECTIVE_SAMPLES, lambda v, n: integer(v, n, minimum=10),
                                    "interior samples of det J", ("injective", (True,))),
    }

    def _precompute(self, scheme, samples, max_iterations, min_edge_ratio, not_converged,
                    injective, injective_samples=None):
        cage = self.cage
        if self.b > cage.m:
            raise ValueError(f"control_points: thickness takes at most one control point per "
                             f"cage vertex ({cage.m}), got {self.b}: more than m would "
                             f"over-determine the 2m unknowns f_j with 2b constraints")
        if isinstance(scheme, str):
            scheme = make_scheme(scheme, cage)
        elif not np.array_equal(scheme.cage.vertices, cage.vertices):
            raise ValueError("scheme was built on a different cage than the deformer's")
        if not scheme.hermite or scheme.max_derivative < 2:
            raise ValueError(f"scheme must have β coordinates and second derivatives "
                             f"(hermite, max_derivative 2); {scheme.name!r} has "
                             f"hermite={scheme.hermite}, max_derivative={scheme.max_derivative}")
        self.scheme = scheme
        total = sample_count(cage, samples)
        self.sample_points, edge, self.sample_weights = _uniform_samples(cage, total)
        hess = scheme(self.sample_points, derivatives=2)
        n = cage.normals[edge]
        self._A = np.einsum("kmab,ka,kb->km", hess.hess_alpha, n, n)  # ∂²α_j/∂n² (K, m)
        self._B = np.einsum("kmab,ka,kb->km", hess.hess_beta, n, n)
        root = np.sqrt(self.sample_weights)[:, None]
        self._A *= root
        self._B *= root
        at_points = scheme(self.control_points)
        self._Ca, self._Cb = at_points.alpha, at_points.beta  # (b, m)
        self.max_iterations = max_iterations
        self.min_edge_ratio = min_edge_ratio
        self._samples2 = 2 * len(self.sample_points)
        # guard weight² = GUARD_WEIGHT |e⁰_j| / diameter²: the same units as E (1/length)
        self._guard_weights = np.sqrt(GUARD_WEIGHT * cage.edge_lengths) / cage.diameter
        self._sign = 1.0 if cage.is_ccw else -1.0  # inward = left of the edge for ccw cages
        eye = np.eye(2)
        self._AtA2 = np.kron(self._A.T @ self._A, eye)
        self._AtB2 = np.kron(self._A.T @ self._B, eye)
        self._BtB2 = np.kron(self._B.T @ self._B, eye)
        self._Ca2, self._Cb2 = np.kron(self._Ca, eye), np.kron(self._Cb, eye)
        self.injective = injective
        self.injectivity_points = None
        if injective:
            self._injectivity_precompute(injective_samples)

    def _injectivity_precompute(self, count):
        """Interior samples y_s of det J for ``injective=True``, the gradients of α and β there,
        and det J at rest (≈ 1 by linear precision, Eq. 5).

        The samples are the centroids of a quality triangulation of the shape with about
        ``count`` triangles (edge length h), which cover it evenly up to a third of a triangle
        from the boundary, plus a layer h/6 inside every edge, h/3 apart along it (on the bar,
        folds 0.5-1% of the diameter from the boundary escaped the centroids alone)."""
        from ..fem.meshing import triangulate

        cage = self.cage
        # Triangle gives about 1.6 area / max_area triangles at its 30° quality bound
        max_area = 1.6 * cage.area / count
        mesh = triangulate(cage, max_area, "thickness injectivity samples")
        h = np.sqrt(4.0 * max_area / np.sqrt(3.0))  # edge of an equilateral triangle that size
        per_edge = np.ceil(cage.edge_lengths / (h / 3.0)).astype(int)
        edge = np.repeat(np.arange(cage.m), per_edge)
        first = np.concatenate([[0], np.cumsum(per_edge)[:-1]])
        t = (np.arange(len(edge)) - first[edge] + 0.5) / per_edge[edge]
        layer = cage.vertices[edge] + t[:, None] * cage.edges[edge] + (h / 6.0) * cage.normals[edge]
        # near a reflex vertex a layer point can fall outside or next to the other edge
        layer = layer[cage.contains(layer, boundary=False) & (cage.boundary_distance(layer) > h / 12.0)]
        self.injectivity_points = np.concatenate([mesh.vertices[mesh.triangles].mean(axis=1), layer])
        grad = self.scheme(self.injectivity_points, derivatives=1)
        # (S, m, 2) -> (2S, m): row 2s + b holds ∂_b α_j(y_s), so (G f)[2s + b, a] = Σ_j f_ja ∂_b α_j
        m = cage.m
        self._Ga = np.ascontiguousarray(grad.grad_alpha.transpose(0, 2, 1).reshape(-1, m))
        self._Gb = np.ascontiguousarray(grad.grad_beta.transpose(0, 2, 1).reshape(-1, m))
        self._G = np.hstack([self._Ga, self._Gb])
        self._rest_det = _determinants(self._G @ np.concatenate([cage.vertices, cage.normals]))
        self._barrier_root = np.sqrt(BARRIER_WEIGHT / cage.diameter)

    # -------------------------------------------------------------- the map
    def normals(self, f):
        """Inward unit normals d_j of the target cage f (m, 2) and their derivatives
        ``M_j = ∂d_j/∂f_{j+1} = -∂d_j/∂f_j`` (m, 2, 2)."""
        e = np.roll(f, -1, axis=0) - f
        length = np.hypot(e[:, 0], e[:, 1])
        if np.any(length <= self.cage.tolerance):
            j = int(np.argmin(length))
            raise FloatingPointError(f"target cage edge {j} collapsed to length {length[j]:.3g}")
        t = e / length[:, None]
        d = self._sign * np.column_stack([-t[:, 1], t[:, 0]])
        rot = self._sign * np.array([[0.0, -1.0], [1.0, 0.0]])
        projector = np.eye(2)[None] - t[:, :, None] * t[:, None, :]
        return d, np.einsum("ab,jbc->jac", rot, projector) / length[:, None, None]

    def _linearised(self, f, targets, barrier=True):
        """Everything one iterate needs: d, the residuals r = [√w (A f + B d), guard, fold
        barrier] (flat), the constraint values c = Cα f + Cβ d - q (b, 2) and their Jacobian K
        (2b, 2m).  The Gauss-Newton matrix and gradient come from :meth:`_gram` when a step is
        taken.  ``barrier=False`` leaves out the fold barrier (:meth:`_with_barrier` adds it).

        Raises FloatingPointError if a target edge has collapsed."""
        d, M = self.normals(f)
        m = self.cage.m
        r = (self._A @ f + self._B @ d).ravel()
        c = self._Ca @ f + self._Cb @ d - targets
        K = self._Ca2 + _times_normal_jacobian(self._Cb2, M)
        # the edge-collapse guard (class notes): rows √w_j log(|e_j| / (ρ |e⁰_j|)) where an
        # edge is shorter than ρ times its rest length, zero rows elsewhere
        e = np.roll(f, -1, axis=0) - f
        length = np.hypot(e[:, 0], e[:, 1])
        floor = self.min_edge_ratio * self.cage.edge_lengths
        short = np.flatnonzero(length < floor)
        guard = np.zeros(m)
        guard_jac = np.zeros((len(short), m, 2))
        if short.size:
            guard[short] = self._guard_weights[short] * np.log(length[short] / floor[short])
            # ∂ log|e_j| / ∂f_{j+1} = e_j / |e_j|², and the opposite for f_j
            g = self._guard_weights[short, None] * e[short] / length[short, None] ** 2
            rows = np.arange(len(short))
            guard_jac[rows, (short + 1) % m] += g
            guard_jac[rows, short] -= g
        guard_curvature = None
        if short.size:
            # Σ g_j ∇²g_j with ∇²_e log|e| = (I - 2 u uᵀ) / |e|², on the blocks of edge j
            u = e[short] / length[short, None]
            T = ((self._guard_weights[short] * guard[short] / length[short] ** 2)[:, None, None]
                 * (np.eye(2)[None] - 2 * u[:, :, None] * u[:, None, :]))
            guard_curvature = _edge_blocks(short, T, m)
        state = {"f": f, "d": d, "M": M, "r": np.concatenate([r, guard]), "c": c, "K": K,
                 "guard_jac": guard_jac.reshape(len(short), 2 * m), "guard": guard[short],
                 "guard_curvature": guard_curvature, "folded": False,
                 "barrier": np.zeros(0), "barrier_jac": np.zeros((0, 2 * m))}
        return self._with_barrier(state) if barrier else state

    def _with_barrier(self, state):
        """The state with the fold barrier's rows (``injective=True``; unchanged otherwise)."""
        if self.injective:
            state.update(self._fold_barrier(state["f"], state["d"], state["M"]))
            state["r"] = np.concatenate([state["r"], state["barrier"]])
        return state

    def _fold_barrier(self, f, d, M):
        """The fold barrier of ``injective=True`` at the target cage (f, d), D = ∂d/∂f from M.

        With t_s = det J(y_s) / det J⁰(y_s) (J = Σ_j f_j ∇α_jᵀ + d_j ∇β_jᵀ, the Jacobian of
        Eq. 4 at the interior samples), the residual rows are ``g_s = √(W / diameter)
        log(t_s / BARRIER_RATIO)`` where ``t_s < BARRIER_RATIO`` (none elsewhere): zero at the
        threshold, unbounded as t_s → 0.  ∂det J/∂J is the cofactor matrix, so ∂det J/∂f_j =
        cof(J) ∇α_j and ∂det J/∂d_j = cof(J) ∇β_j, then D maps the latter to f.

        Returns
        -------
        dict
            ``jacobian_ratio`` min_s t_s; ``folded`` whether it is <= ``FOLD_RATIO`` (then no
            rows: a folded iterate is never accepted); ``barrier`` (A,) and ``barrier_jac``
            (A, 2m) for the A active samples, and what :meth:`_barrier_curvature` needs.
        """
        m = self.cage.m
        t = _determinants(self._G @ np.concatenate([f, d])) / self._rest_det
        low = float(t.min())
        out = {"jacobian_ratio": low, "folded": low <= FOLD_RATIO}
        active = np.flatnonzero(t < BARRIER_RATIO)
        if out["folded"] or not active.size:
            return out
        rows = np.column_stack([2 * active, 2 * active + 1]).ravel()
        Ga = self._Ga[rows].reshape(-1, 2, m)  # (A, 2, m): [s, b, j] = ∂_b α_j(y_s)
        Gb = self._Gb[rows].reshape(-1, 2, m)
        Jt = np.einsum("sbj,ja->sba", Ga, f) + np.einsum("sbj,ja->sba", Gb, d)  # J_ab at [s, b, a]
        # cofactors cof[s, c, b] = ∂det J / ∂J_cb
        cof = np.stack([np.stack([Jt[:, 1, 1], -Jt[:, 0, 1]], -1),
                        np.stack([-Jt[:, 1, 0], Jt[:, 0, 0]], -1)], 1)
        by_f = np.einsum("scb,sbj->sjc", cof, Ga).reshape(len(active), 2 * m)
        by_d = np.einsum("scb,sbj->sjc", cof, Gb)
        gradient = by_f + _times_normal_jacobian(by_d.reshape(len(active), 2 * m), M)
        ta, rest = t[active], self._rest_det[active]
        g = self._barrier_root * np.log(ta / BARRIER_RATIO)
        out.update(barrier=g, barrier_jac=(self._barrier_root / (ta * rest))[:, None] * gradient,
                   barrier_data=(Ga, Gb, by_d, g * self._barrier_root / (ta * rest)))
        return out

    def _barrier_curvature(self, state):
        """The fold barrier's second-order terms of the Lagrangian's Hessian, Σ_s g_s ∇²g_s
        without its ∇²d part: ``(2m, 2m)`` matrix and the (m, 2) weights of ∇²d (for
        :meth:`_curvature`).

        ∇²g = √w (∇²t / t - ∇t ∇tᵀ / t²), and det J is quadratic in (f, d) with ∂²det J /
        ∂u_ja ∂u'_lc = ε_ac (∇u_j × ∇u'_l) for u, u' ∈ {α, β} (ε the 2-D Levi-Civita symbol, ×
        the 2-D cross product), so with c_s = g_s √w / (t_s det J⁰_s) the terms are
        Σ_s c_s ∇²det J_s and -Σ_s (g_s / √w) ∇g_s ∇g_sᵀ; D maps the (f, d) blocks to f.
        """
        Ga, Gb, by_d, c1 = state["barrier_data"]
        M = state["M"]

        def cross_sum(U, V):  # Σ_s c1_s (∇U_j × ∇V_l), (m, m)
            return (U[:, 0].T * c1) @ V[:, 1] - (U[:, 1].T * c1) @ V[:, 0]

        eps = np.array([[0.0, 1.0], [-1.0, 0.0]])
        ff = np.kron(cross_sum(Ga, Ga), eps)
        fd = _times_normal_jacobian(np.kron(cross_sum(Ga, Gb), eps), M)
        dd = _times_normal_jacobian(_times_normal_jacobian(np.kron(cross_sum(Gb, Gb), eps), M).T, M)
        jac = state["barrier_jac"]
        curvature = ff + fd + fd.T + dd - (jac.T * (state["barrier"] / self._barrier_root)) @ jac
        return curvature, np.einsum("s,sjc->jc", c1, by_d)

    def _gram(self, state):
        """Gauss-Newton matrix GᵀG and gradient Gᵀr of the residuals, G = ∂r/∂f, from the
        precomputed Gram matrices: G = (A ⊗ I) + (B ⊗ I) D with D = ∂d/∂f, which has two 2×2
        blocks per edge, so every product with D costs O(m²) (no (K, 2m) Jacobian is formed)."""
        M = state["M"]
        r = state["r"][:self._samples2].reshape(-1, 2)
        cross = _times_normal_jacobian(self._AtB2, M)
        gram = self._AtA2 + cross + cross.T
        gram += _times_normal_jacobian(_times_normal_jacobian(self._BtB2, M).T, M)
        gradient = (self._A.T @ r).ravel() + _normal_jacobian_transpose_times(M, (self._B.T @ r).ravel())
        if len(state["guard"]):
            gram = gram + state["guard_jac"].T @ state["guard_jac"]
            gradient = gradient + state["guard_jac"].T @ state["guard"]
        if len(state["barrier"]):
            gram = gram + state["barrier_jac"].T @ state["barrier_jac"]
            gradient = gradient + state["barrier_jac"].T @ state["barrier"]
        return gram, gradient

    def _curvature(self, f, weights):
        """Σ_ja w_ja ∇²d_ja(f): the second-order term of the Lagrangian's Hessian, (2m, 2m).

        With u = e/ρ the unit edge vector and v = s Rᵀ w_j, ``Σ_a w_a ∇²_e d_a = -[v uᵀ + u vᵀ +
        (v·u) (I - 3 u uᵀ)] / ρ²``; e_j = f_{j+1} - f_j maps it to the four blocks of edge j.
        """
        m = self.cage.m
        e = np.roll(f, -1, axis=0) - f
        rho = np.hypot(e[:, 0], e[:, 1])
        u = e / rho[:, None]
        rot = self._sign * np.array([[0.0, -1.0], [1.0, 0.0]])
        v = weights @ rot  # rows: (Rᵀ w_j)ᵀ = w_jᵀ R, times s
        vu = np.einsum("ja,ja->j", v, u)
        T = -(v[:, :, None] * u[:, None, :] + u[:, :, None] * v[:, None, :]
              + vu[:, None, None] * (np.eye(2)[None] - 3 * u[:, :, None] * u[:, None, :])) / rho[:, None, None] ** 2
        return _edge_blocks(np.arange(m), T, m)

    def _project(self, f, targets, tolerance):
        """Back onto the constraints c(f) = 0 by minimum-norm Newton corrections (c is
        nearly linear: d enters only through the small β at the control points).

        Returns the state (:meth:`_linearised`) at the projected point, or None if 8
        corrections do not bring max |c| below ``tolerance`` or an edge collapses."""
        for _ in range(8):
            try:
                state = self._linearised(f, targets, barrier=False)
            except FloatingPointError:
                return None
            if np.abs(state["c"]).max() <= tolerance:
                return self._with_barrier(state)
            f = f - np.linalg.lstsq(state["K"], state["c"].ravel(), rcond=None)[0].reshape(-1, 2)
        return None

    def _step(self, state, multipliers):
        """The SQP step (null-space method) and the new multipliers.

        K δ = -c is met by the range part; the tangent part minimises the quadratic model with
        the Newton matrix GᵀG + Σ (r, λ)·∇²d when that is positive definite on the tangent
        space, else with the Gauss-Newton matrix GᵀG (Newton converges quadratically: 5
        iterations per bar drag step instead of 10-25).
        """
        gauss_newton, gradient = self._gram(state)
        K, c = state["K"], state["c"]
        n = gauss_newton.shape[0]
        Y, R = np.linalg.qr(K.T)  # (n, k) orthonormal basis of the constraint normals
        range_step = -Y @ np.linalg.solve(R.T, c.ravel())
        gauss_newton[np.diag_indices(n)] += DAMPING * np.trace(gauss_newton) / n + 1e-300
        candidates = [gauss_newton]
        if multipliers is not None:
            r = state["r"][:self._samples2].reshape(-1, 2)
            weights = self._B.T @ r + self._Cb.T @ multipliers.reshape(-1, 2)
            barrier_curvature = 0.0
            if len(state["barrier"]):
                barrier_curvature, barrier_weights = self._barrier_curvature(state)
                weights = weights + barrier_weights
            newton = gauss_newton + self._curvature(state["f"], weights) + barrier_curvature
            if len(state["guard"]):
                # and the active guard rows' curvature (without it a bending giraffe drag took
                # 50+ iterations per frame once edges reached the guard)
                newton = newton + state["guard_curvature"]
            candidates.insert(0, newton)
        scale = np.trace(gauss_newton) / n
        for H in candidates:
            # P H P + s Y Yᵀ (P = I - Y Yᵀ) is positive definite iff H is on the tangent space
            # null(K), and maps null(K) to itself: one n × n Cholesky instead of forming a
            # null-space basis Z and Zᵀ H Z
            HY = H @ Y
            YHY = Y.T @ HY
            projected = H - Y @ HY.T - HY @ Y.T + Y @ (YHY + scale * np.eye(len(YHY))) @ Y.T
            try:
                factor = np.linalg.cholesky(projected)
            except np.linalg.LinAlgError:
                continue
            rhs = gradient + H @ range_step
            rhs = rhs - Y @ (Y.T @ rhs)
            tangent = -sla.cho_solve((factor, True), rhs)
            tangent -= Y @ (Y.T @ tangent)  # (exact in exact arithmetic; removes rounding)
            step = range_step + tangent
            new_multipliers = -np.linalg.solve(R, Y.T @ (gradient + H @ step))
            return step.reshape(-1, 2), new_multipliers, float(gradient @ step)
        raise np.linalg.LinAlgError("the Gauss-Newton matrix is not positive definite on the tangent space")


    def _budget_note(self, result):
        steps = len(result.step_iterations)
        note = (f" over {steps} continuation step attempt{'s' * (steps != 1)} (max_iterations="
                f"{self.max_iterations} per step; most used in one: {max(result.step_iterations)})")
        if self.injective:
            note += (f"; injective=True refused {result.state['fold_refusals']} trial step"
                     f"{'s' * (result.state['fold_refusals'] != 1)} that took det J to <= "
                     f"{FOLD_RATIO:g} x its rest value at a sample; the last iterate does not "
                     f"fold (smallest det J ratio {result.min_jacobian:.3g})")
        return note

    def _solve(self, targets, warm_start):
        with _BLAS.limit(limits=1, user_api="blas"):
            return self._solve_single_threaded(targets, warm_start)

    def _solve_single_threaded(self, targets, warm_start):
        cage = self.cage
        if warm_start is not None:
            f = warm_start.target_vertices.copy()
            multipliers = warm_start.state.get("multipliers")
            start, count = warm_start.targets, 1
        else:
            # the energy is invariant under rigid motions, so a cold solve starts from the
            # rigid motion that best fits the control points (a translation for one point),
            # then follows the rest of the way in steps of at most CONTINUATION_STEP of the
            # diameter: in one step, a rotated set of targets or a drag of 1/4 of the bar's
            # length ended in a local minimum 2-3x higher than the warm-started drag's
            _, rotation, shift = fit_similarity(self.control_points, targets)
            f = cage.vertices @ rotation.T + shift
            start = self.control_points @ rotation.T + shift
            count = max(1, int(np.ceil(np.abs(targets - start).max() / (CONTINUATION_STEP * cage.diameter))))
            multipliers = None
        # walk from `start` to `targets`; a step that fails is halved (up to MAX_HALVINGS
        # times): a giraffe drag step that bends the neck once landed at 2.4x the energy of
        # the same configuration reached in two half steps, and stalled there.  Every attempt
        # gets the whole budget, so that the many steps toward a far target cannot use it up
        done, step = 0.0, 1.0 / count
        state, attempts, refusals = None, [], 0
        while done < 1.0:
            goal = min(1.0, done + step)
            trial, trial_multipliers, iterations, ok, refused = self._iterate(
                f, multipliers, start + goal * (targets - start), self.max_iterations)
            attempts.append(iterations)
            refusals += refused
            if ok:
                state, f, multipliers, done = trial, trial["f"], trial_multipliers, goal
                continue
            if step <= 0.5**MAX_HALVINGS / count:
                state = trial
                break
            step *= 0.5
        f, d, c = state["f"].copy(), state["d"].copy(), state["c"]
        guard = float(np.sum(state["guard"] ** 2))
        return {
            "residual": float(np.hypot(c[:, 0], c[:, 1]).max()),
            "energy": float(np.sum(state["r"][:self._samples2] ** 2)),
            "iterations": sum(attempts),
            "step_iterations": tuple(attempts),
            "converged": done >= 1.0,
            "edge_guard_active": bool(len(state["guard"])),
            "min_jacobian": state["jacobian_ratio"] if self.injective else None,
            "_mapper": lambda points: self._coordinates(points).interpolate(f, d),
            "target_vertices": f,
            "d": d,
            "state": {"multipliers": multipliers, "edge_guard": guard,
                      "fold_barrier": float(np.sum(state["barrier"] ** 2)),
                      "fold_refusals": refusals},
        }

    def _iterate(self, f, multipliers, targets, budget):
        """SQP iterations from f toward the optimum for ``targets``, at most ``budget``.

        Returns the last accepted state, the multipliers, the iterations, whether it converged
        and how many trial points the line searches refused because they fold
        (``injective=True``)."""
        cage = self.cage
        tolerance = CONSTRAINT_TOLERANCE * cage.diameter
        converged = False
        iterations = refused = 0

        def merit(trial):
            # a trial that folds a sample (injective=True) is refused like one that fails
            nonlocal refused
            if trial is None:
                return np.inf
            if trial["folded"]:
                refused += 1
                return np.inf
            return float(np.sum(trial["r"] ** 2))
        state = self._linearised(f, targets)
        for iterations in range(1, budget + 1):
            feasible = np.abs(state["c"]).max() <= tolerance
            # toward a new target, the Gauss-Newton matrix (positive semi-definite): the
            # Newton matrix with the previous target's multipliers can be indefinite there (on
            # a giraffe drag it sent the step into a basin 100x higher in energy)
            step, new_multipliers, slope = self._step(state, multipliers if feasible else None)
            slope *= 2.0  # of Σ r², twice the model's ½ Σ r²
            if feasible and np.abs(step).max() <= 1e-9 * cage.diameter:
                # the full SQP step, not the line search's fraction of it: a short accepted
                # step can be small far from the optimum (it stopped a cold solve 2e-9 above
                # its minimum)
                converged = True
                break
            f = state["f"]
            energy = float(np.sum(state["r"] ** 2))
            accepted, size = None, 1.0
            if not feasible:
                # a new target: every projected trial meets the constraints, so take the one
                # of lowest energy along the step
                best = np.inf
                while size >= 1.0 / 64:
                    trial = self._project(f + size * step, targets, 1e-3 * tolerance)
                    value = merit(trial)
                    if value < best:
                        accepted, best = trial, value
                    elif accepted is not None:
                        break
                    size *= 0.5
            else:
                while size >= 1e-8:
                    trial = self._project(f + size * step, targets, 1e-3 * tolerance)
                    if merit(trial) <= energy + 1e-4 * size * min(slope, 0.0) + 1e-14 * energy:
                        accepted = trial
                        break
                    size *= 0.5
            if accepted is None:
                if feasible and multipliers is not None:
                    # the Newton step found no decrease: retry with Gauss-Newton's
                    multipliers = None
                    continue
                # no decrease left to find: stationary if the model predicts none either
                converged = feasible and -slope <= 1e-12 * max(energy, 1e-300)
                break
            state = accepted
            multipliers = new_multipliers
            if (self.injective and feasible and float(np.sum(accepted["r"] ** 2)) >= energy
                    and -slope <= 1e-12 * max(energy, 1e-300)):
                # accepted within the rounding slack only, and the model predicts no decrease
                # either: stationary to rounding (a bar drag with the fold barrier active crept
                # by 1.5% of a 3e-8 step per iteration for 100 iterations, the energy flat to
                # 1e-14 and the constraints' rounding, 1e-11 x the multipliers, swamping it).
                # Only with injective=True: at the defaults it would end the far cold solve of
                # the tests in 74 iterations instead of 166 (the same cage to 1.4e-14), and
                # change the committed figures' results
                converged = True
                break
        return state, multipliers, iterations, converged, refused

    def _coordinates(self, points):
        """The scheme's coordinates at ``points`` (cached for the last array)."""
        return self._last_evaluation(points, self.scheme)


def sample_count(cage, samples: int) -> int:
    """Total boundary samples for the ``samples`` option, checked against the cage.

    Raises
    ------
    ValueError
        If ``samples`` is below ``cage.m``: every edge gets at least one sample.
    """
    if samples < cage.m:
        raise ValueError(f"samples must be >= {cage.m} (one per edge of this {cage.m}-edge cage), "
                         f"got {samples}")
    return samples


def _uniform_samples(cage, total: int):
    """About ``total`` boundary points spaced uniformly by arc length, edge by edge: edge j gets
    ``n_j = max(1, round(total |e_j| / perimeter))`` points at ``t = (i + SAMPLE_OFFSET) / n_j``
    (never a vertex), each weighted by ``|e_j| / n_j``.

    Returns
    -------
    points : (K, 2) float
    edge : (K,) int
    weights : (K,) float
    """
    lengths = cage.edge_lengths
    counts = np.maximum(1, np.rint(total * lengths / lengths.sum()).astype(int))
    edge = np.repeat(np.arange(cage.m), counts)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    i = np.arange(len(edge)) - first[edge]
    # off-centre by an irrational fraction, so that no sample lands on a scheme's own sub-edge
    # node (the BEM's virtual vertices sit at rational parameters like 1/2 and 1/3, where its
    # derivatives are not defined)
    t = (i + SAMPLE_OFFSET) / counts[edge]
    points = cage.vertices[edge] + t[:, None] * cage.edges[edge]
    return points, edge, (lengths / counts)[edge]


def _determinants(G):
    """det J at every sample from the stacked (2S, 2) rows of :meth:`_fold_barrier`'s products
    (rows 2s and 2s + 1 are J(y_s)ᵀ)."""
    J = G.reshape(-1, 2, 2)
    return J[:, 0, 0] * J[:, 1, 1] - J[:, 0, 1] * J[:, 1, 0]


def _times_normal_jacobian(X, M):
    """X @ D for X (p, 2m) and D = ∂d/∂f (2m, 2m), whose block (j, j+1) is M_j and block
    (j, j) is -M_j (M: (m, 2, 2)), in O(p m)."""
    out = np.empty((len(X), X.shape[1]))
    _times_normal_jacobian_kernel(np.ascontiguousarray(X), np.ascontiguousarray(M), out)
    return out


@numba.njit(cache=True)
def _times_normal_jacobian_kernel(X, M, out):
    """``out = X D``: column block i of X D is X_{i-1} M_{i-1} - X_i M_i, with X_j M_j
    computed as ``X_j0 M_j[0, :] + X_j1 M_j[1, :]`` (the numpy form's order of operations,
    so that the result is the same to the last bit; a loop, because the numpy form's
    temporaries dominate the solve's cost on matrices the size of the giraffe's, 202 x 202)."""
    p, m = X.shape[0], M.shape[0]
    for r in range(p):
        # Y_{m-1}, the block that wraps round to column block 0
        j = m - 1
        prev0 = X[r, 2 * j] * M[j, 0, 0] + X[r, 2 * j + 1] * M[j, 1, 0]
        prev1 = X[r, 2 * j] * M[j, 0, 1] + X[r, 2 * j + 1] * M[j, 1, 1]
        for i in range(m):
            y0 = X[r, 2 * i] * M[i, 0, 0] + X[r, 2 * i + 1] * M[i, 1, 0]
            y1 = X[r, 2 * i] * M[i, 0, 1] + X[r, 2 * i + 1] * M[i, 1, 1]
            out[r, 2 * i] = prev0 - y0
            out[r, 2 * i + 1] = prev1 - y1
            prev0, prev1 = y0, y1


def _times_normal_jacobian_numpy(X, M):
    """The numpy form of :func:`_times_normal_jacobian` (the tests compare the two)."""
    Xb = X.reshape(len(X), -1, 2)  # (p, m, 2): column block j
    Y = Xb[:, :, 0, None] * M[None, :, 0, :] + Xb[:, :, 1, None] * M[None, :, 1, :]
    # column block i of X D: X_{i-1} M_{i-1} - X_i M_i
    return (np.roll(Y, 1, axis=1) - Y).reshape(len(X), -1)


def _normal_jacobian_transpose_times(M, v):
    """Dᵀ v for a flat (2m,) vector v."""
    vb = v.reshape(-1, 2)
    Y = vb[:, 0, None] * M[:, 0, :] + vb[:, 1, None] * M[:, 1, :]  # M_jᵀ v_j
    return (np.roll(Y, 1, axis=0) - Y).ravel()


def _edge_blocks(edges, T, m: int) -> np.ndarray:
    """(2m, 2m) matrix of the edge terms ``T[i]`` (2 × 2, a function of e_j = f_{j+1} - f_j for
    j = ``edges[i]``) mapped to f: +T on the blocks (j, j) and (j+1, j+1), -T on (j, j+1) and
    (j+1, j)."""
    out = np.zeros((m, 2, m, 2))
    k = (edges + 1) % m
    np.add.at(out, (edges, slice(None), edges, slice(None)), T)
    np.add.at(out, (k, slice(None), k, slice(None)), T)
    np.add.at(out, (edges, slice(None), k, slice(None)), -T)
    np.add.at(out, (k, slice(None), edges, slice(None)), -T)
    return out.reshape(2 * m, 2 * m)
