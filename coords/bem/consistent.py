r"""The consistent BEM: one least-squares problem for the Laplacian data, with the vertex
singularities taken out analytically.

Why (docs/bem_accuracy.md): the paper's two-stage solve (:class:`~coords.bem.system.
PaperSystem`) lets the Laplacian data (l, k) stop being a consistent pair, and the data of a
single coordinate are incompatible at every cage vertex, which a piecewise-linear Δu cannot
represent.  Here the coordinates are

    u = σ + Σ_μ γ_μ w_μ + ū,

* σ = Σ_i c₁ᵢ Xφᵢ + c₂ᵢ Yφᵢ: the singular functions of the vertices, with coefficients that
  follow from the data (:mod:`coords.singular.functions`), at the vertices of at least 30°,
  faded out over the degree below (:func:`coords.singular.policy.bem_sigma_weight`), so that
  ū's data are compatible there;
* w_μ: clamped-wedge eigenmodes r^(1+λ)F(φ) at the vertices, with unknown coefficients γ, for
  the eigenvalues λ that make Δu non-smooth at a corner, weighted by a continuous function of
  the angle and λ (:func:`mode_weight`): the solution blends those with and without a column
  of weight w < 1 in proportion to w (:func:`_solve`), so the coordinates depend continuously
  on the cage (no angle switches the function set);
* ū = φ_H·f̄ + ψ_H·d̄ + φ_BH·l + ψ_BH·k by Green's identity on a refined boundary, f̄ and d̄
  the data minus the traces of σ and the modes (sampled at the refined vertices, and averaged
  per sub-edge by Gauss-Legendre), l piecewise linear and k piecewise constant.

The unknowns (l, k, γ) solve one weighted least-squares problem over collocation points q
(the refined vertices and ``collocation`` points inside each sub-edge)::

    Eq. (16):  S l - Φ_H l - Ψ_H k = 0                          (Δū is harmonic: its Cauchy data
                                                                 are consistent)   weight (h_q/h)²
    Eq. (15):  S f̄ - Φ_H f̄ - Ψ_H d̄ - Φ_BH l - Ψ_BH k = 0      (value)           weight W_VALUE
    ∂/∂n (15): ∂ₙ(φ_H f̄ + ψ_H d̄ + φ_BH l + ψ_BH k) = d̄       (normal derivative, at two points
                                                                 inside each sub-edge)  W_NORMAL·h

so both boundary conditions of the clamped plate are imposed directly (the paper imposes only
the value and relies on Eq. 16 for the normal derivative, which least squares does not
preserve).  The weights make each residual comparable in units of u (h_q the local sub-edge
length, h the largest); measured choices are in the constants below.

Harmonic coordinates use the same construction with the harmonic singular functions S_θ and
the Dirichlet modes r^ν sin νφ, and the single equation (S - Φ_H) f̄ = Ψ_H k.
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack
from scipy.sparse.linalg import svds

from .. import _blas, evaluation
from ..cage import ON_EDGE, ON_VERTEX, Cage
from ..singular import CornerFunctions, bem_sigma_weight, coordinate_data, smoothstep
from .subdivision import subedge_parameters
from .system import BoundarySystem

#: Weight of the value equation (15) relative to the consistency equation (16), and of the
#: normal-derivative rows (times the largest sub-edge length), in the radius-1/2 frame.
#: Measured over the square, L, comb, pants, a notched square, a perturbed 24-gon and five
#: random polygons: 30-300 (value) and 30-300 (normal) give interior errors within a factor 2
#: of each other; without normal rows the Neumann residual on the comb stayed at 0.1.
W_VALUE = 100.0
W_NORMAL = 100.0
#: Rows of the consistency equation (16) are weighted by (local sub-edge length / largest)^this:
#: an error in Δu matters for u in proportion to the square of the length it extends over.
CONSISTENCY_POWER = 2.0
#: Gauss-Legendre nodes per sub-edge for the edge-averaged normal derivatives of σ and modes.
GAUSS_NODES = 8
#: Collocation parameters of the normal-derivative rows inside each sub-edge.
NORMAL_POINTS = (1.0 / 3.0, 2.0 / 3.0)


#: Biharmonic modes: (bend, bound) steps of the rule measured with hard cut-offs: at a vertex bent
#: (|θ - π|) by more than ``bend`` every mode with Re λ < ``bound``, so Re λ < 2 from a bend of
#: 20°, < 4 from 30°, < 8 from 60°, none below 20°.  Measured (scratch study against Morley
#: references with the vertex singularities subtracted, 12 cages): the modes of sharp corners
#: with Re λ between 2 and 8 lower interior errors 2-20x at the same sub-edges (L 5.3e-4 ->
#: 1.6e-5 at points 8% inside, comb 1.1e-2 -> 3.8e-3 at 2%); at vertices bent by less than 20°
#: the modes changed the errors by less than 2x and cost evaluation time (the 100-vertex flower,
#: bent by 20°-33°, gave 5.5e-4 with Re λ < 2 and 5.8e-4 with Re λ < 4 there, at 3x the mode
#: columns).  The coefficients of such a rich set grow large (6e6 on the comb), which the
#: filtered solve (:data:`TSVD_CUTOFF`) keeps in check.
MODE_STEPS = ((np.radians(20.0), 2.0), (np.radians(30.0), 4.0), (np.radians(60.0), 8.0))
#: Each step fades out over this much less bend and this much more Re λ, only on the side where
#: the rule attaches nothing: every vertex outside these narrow bands gets exactly the measured
#: rule's modes.  FADE_LAMBDA is about FADE_BEND's width in θ for Re λ near 8 (dλ/dθ ≈ -λ/θ),
#: and stays below the 0.018 by which the real root near 2 exceeds 2 at a reflex vertex bent by
#: 20°, which a wider fade would partly attach.
FADE_BEND = np.radians(0.25)
FADE_LAMBDA = 0.005
#: Harmonic modes r^ν sin νφ (ν = kπ/θ): ν < 2 everywhere, 2 <= ν < 3 where the vertex is bent
#: by more than HARMONIC_BEND (faded out over FADE_BEND less bend), none from 3.  Near an
#: integer n >= 2 a mode is a near-polynomial, already well represented, that would make the
#: system nearly rank deficient: it is left out where |ν - n| <= INTEGER_TOL - INTEGER_FADE and
#: faded in up to INTEGER_TOL (which also makes the steps at ν = 2 and 3 continuous).  As for
#: the biharmonic modes, the fades lie where the stepped rule attached nothing.  Measured with
#: that rule against the graded P2 reference (``coords.compare.reference.harmonic_reference``, level
#: 2) on 11 cages: worst error 1.5e-4 (8% inside) and 3.7e-4 (2%); ν < 4 at bent vertices
#: gained < 2x and made the 100-vertex flower's coefficients 1.8e5, which cost partition of
#: unity 3.5e-10.
HARMONIC_BEND = np.radians(60.0)
HARMONIC_NU_LIMIT = 3.0
INTEGER_TOL = 0.03
INTEGER_FADE = 0.005

#: The ``corner_modes`` rules.  ``"stepped"``: :data:`MODE_STEPS` and the harmonic rule above,
#: chosen against Morley / P2 references that are themselves only good to ~1e-3.  ``"rich"``:
#: modes at every vertex, biharmonic Re λ < 8 (bent by less than 20°) or < 24, harmonic ν < 10,
#: and the biharmonic σ at every vertex (not only from 30°: with the rich modes to cancel its far
#: field it helps 2-17x at vertices of 8.6-29.6° on four random polygons; docs/bem_accuracy.md,
#: "σ at every vertex").
#: Measured against the lightning coordinates (boundary residual ~1e-8; docs/bem_accuracy.md,
#: "Corner modes at every vertex"), "rich" is 9-175x more accurate at the default sub-edges
#: (biharmonic α on a random 8-gon 1.9e-3 -> 1.1e-5, the star 1.6e-4 -> 1.0e-6; harmonic α on
#: the star 1.9e-5 -> 1.9e-8), for 3-10x the mode columns (the 100-vertex flower's set-up 9x
#: longer; docs/schemes.md, "Set-up cost"): not yet the default, which has to stay fast on large cages.
CORNER_MODES = ("stepped", "rich")
RICH_MODE_STEPS = ((0.0, 8.0), (np.radians(20.0), 24.0))
RICH_HARMONIC_BEND = 0.0
RICH_HARMONIC_NU_LIMIT = 10.0
#: The "rich" harmonic rule keeps the modes at (and near) integer ν, and fades the last ones out
#: over INTEGER_FADE below RICH_HARMONIC_NU_LIMIT instead.  Leaving them out, as the stepped rule
#: does, was what limited the harmonic coordinates at right angles and straight vertices, where
#: every ν is an integer and the modes are the polynomials Im (z - v)^ν: their Neumann data are
#: linear and higher, which the piecewise-constant k follows only to O(h²) (measured against
#: the lightning coordinates, ``python -m experiments.bem_lightning --kind harmonic``, at the
#: default sub-edges: square 7.7e-5 -> 3.5e-16, rectangle 8.1e-4 -> 9.4e-7).  The modes of
#: different vertices then differ by linear functions, which the boundary densities represent
#: exactly, so the system is exactly rank deficient and needs the filtered solve
#: (:data:`RICH_HARMONIC_CUTOFF`); every solution it could pick gives the same coordinates.
RICH_HARMONIC_CUTOFF = 1e-12


def mode_weight(theta: float, lam, steps=MODE_STEPS) -> np.ndarray:
    """Weights of the clamped-wedge modes of eigenvalues ``lam`` at a vertex of angle θ.

    A continuous function of θ and λ: 1 where the steps of :data:`MODE_STEPS` attach the mode,
    0 beyond :data:`FADE_BEND` less bend and :data:`FADE_LAMBDA` more Re λ, so that no angle
    switches the function set.

    Parameters
    ----------
    theta : float
        Interior angle (radians).
    lam : (p,) complex
        Eigenvalues.
    steps : tuple of (bend, bound)
        The rule (:data:`MODE_STEPS` or :data:`RICH_MODE_STEPS`).

    Returns
    -------
    (p,) float in [0, 1]
    """
    re = np.real(np.asarray(lam, dtype=complex))
    bend = abs(theta - np.pi)
    weight = np.zeros(re.shape)
    for step_bend, bound in steps:
        inside = (smoothstep((bend - step_bend) / FADE_BEND + 1.0)
                  * smoothstep((bound - re) / FADE_LAMBDA + 1.0))
        weight = np.maximum(weight, inside)
    return weight


def harmonic_mode_weight(theta: float, nu, bend_from=HARMONIC_BEND,
                         nu_limit=HARMONIC_NU_LIMIT, integers=False) -> np.ndarray:
    """Weights of the Dirichlet modes (and of ``S_θ``, ν = π/θ) at a vertex of angle θ.

    Parameters
    ----------
    theta : float
        Interior angle (radians).
    nu : (p,) complex
        Exponents kπ/θ (real).
    bend_from, nu_limit : float
        Modes with ν >= 2 only at vertices bent by more than ``bend_from``; none from
        ``nu_limit`` (:data:`HARMONIC_BEND`, :data:`HARMONIC_NU_LIMIT` or the "rich" rule's).
    integers : bool
        Keep the modes near integer ν (the "rich" rule); they then fade out over
        :data:`INTEGER_FADE` below ``nu_limit``.  Default: left out (:data:`INTEGER_TOL`).

    Returns
    -------
    (p,) float in [0, 1]
    """
    nu = np.real(np.asarray(nu, dtype=complex))
    bend = abs(theta - np.pi)
    # distance to the nearest integer n >= 2 (ν = 1 is S_θ, regular there)
    near = np.abs(nu - np.maximum(np.round(nu), 2.0))
    if integers:
        weight = smoothstep((nu_limit - nu) / INTEGER_FADE)
    else:
        weight = smoothstep((near - INTEGER_TOL) / INTEGER_FADE + 1.0)
    sharp = smoothstep((bend - bend_from) / FADE_BEND + 1.0)
    weight = np.where(nu < 2.0, weight, weight * sharp)
    return np.where(nu < nu_limit, weight, 0.0)


class ConsistentSystem(BoundarySystem):
    """The consistent, singularity-aware BEM system for one cage (module docstring).

    Parameters
    ----------
    cage : Cage
        The user's cage (m vertices).
    biharmonic : bool
    max_subedge_length : float
        Largest sub-edge length, relative to the cage diameter (``cage.diameter``).
    gap_factor : float
        Sub-edges near a narrow part are at most this fraction of the gap
        (:mod:`coords.bem.subdivision`).
    min_subedges_per_edge : int
        At least this many sub-edges on every edge.
    collocation : int
        Collocation points inside each sub-edge (besides its start vertex).
    corner_modes : {"stepped", "rich"}
        Which corner modes to attach (:data:`CORNER_MODES`).
    filter_cutoff : float
        μ / σ_max of the Tikhonov filter of the biharmonic solve (:data:`TSVD_CUTOFF`,
        :class:`_Tikhonov`); unused by the harmonic system, which is solved unfiltered.
    """

    def __init__(self, cage: Cage, biharmonic: bool, *, max_subedge_length: float, gap_factor: float,
                 min_subedges_per_edge: int, collocation: int, corner_modes: str = "stepped",
                 filter_cutoff: float = None):
        filter_cutoff = TSVD_CUTOFF if filter_cutoff is None else float(filter_cutoff)
        if not 0.0 < filter_cutoff < 1.0:
            raise ValueError(f"filter_cutoff must be in (0, 1), got {filter_cutoff!r}")
        super().__init__(cage, biharmonic)
        unit = self.unit
        m = cage.m
        h = max_subedge_length * cage.diameter / self.scale  # in the normalised frame
        params = subedge_parameters(unit, h, gap_factor, min_subedges_per_edge)
        counts = np.array([len(p) for p in params])
        parent = np.repeat(np.arange(m), counts)
        tpar = np.concatenate(params)
        refined = unit.subdivision(parent, tpar)
        self._set_refined(refined, np.concatenate([[0], np.cumsum(counts)]), tpar, 1)
        self.parent = parent
        self.bubbles = True
        n = refined.m
        rows = np.arange(n)
        W = np.zeros((n, m))
        W[rows, parent] = 1.0 - tpar
        W[rows, (parent + 1) % m] += tpar
        E = np.zeros((n, m))
        E[rows, parent] = 1.0

        if corner_modes not in CORNER_MODES:
            raise ValueError(f"corner_modes must be one of {CORNER_MODES}, got {corner_modes!r}")
        rich = corner_modes == "rich"
        if biharmonic:
            steps = RICH_MODE_STEPS if rich else MODE_STEPS
            # eigenvalues are looked for up to the rule's last bound plus its fade (beyond it
            # every weight is 0)
            # "rich": σ at every vertex (weight 1; see CORNER_MODES); "stepped": from 30° up
            corners = CornerFunctions(unit, True, steps[-1][1] + FADE_LAMBDA,
                                      functools.partial(mode_weight, steps=steps),
                                      None if rich else bem_sigma_weight)
        else:
            bend_from, nu_limit = ((RICH_HARMONIC_BEND, RICH_HARMONIC_NU_LIMIT) if rich
                                   else (HARMONIC_BEND, HARMONIC_NU_LIMIT))
            corners = CornerFunctions(unit, False, nu_limit, functools.partial(
                harmonic_mode_weight, bend_from=bend_from, nu_limit=nu_limit, integers=rich))
        self.corners = corners
        nf = corners.n_fixed
        # corner functions at the refined vertices (exact limits at the original ones)
        at_vertex = np.full(n, -1)
        at_vertex[self.edge_first[:-1]] = np.arange(m)
        chi_v = corners.evaluate(refined.vertices, 0, at_vertex=at_vertex)[0]
        # bubble coefficients: f̄(midpoint) - mean of its ends, per sub-edge (the hats are linear)
        chi_mid = corners.evaluate(refined.vertices + 0.5 * refined.edges, 0)[0]
        bubble = chi_mid - 0.5 * (chi_v + np.roll(chi_v, -1, axis=0))
        # data -> fixed coefficients: slopes per original edge (f columns) and d (d columns)
        ncols = 2 * m if biharmonic else m
        if biharmonic:
            C = corners.fixed_coefficients(*coordinate_data(unit))  # (nf, ncols)
        else:
            # harmonic: S_θ at nearly straight vertices is a free function like the modes (its
            # coefficient from the local data would not vanish for linear data away from θ = π,
            # and would break linear precision); with it free, linear data are reproduced exactly
            C = np.zeros((0, ncols))
            nf = 0
        F0 = np.zeros((n, ncols))
        F0[:, :m] = W
        F0 -= chi_v[:, :nf] @ C
        Mv = chi_v[:, nf:]
        Q0 = -bubble[:, :nf] @ C      # bubble coefficients of the data part
        Mq = bubble[:, nf:]           # and of the modes (times -γ)

        # collocation: refined vertices and q points inside every sub-edge
        q = collocation
        ts = np.arange(1, q + 1) / (q + 1)
        pts = np.vstack([refined.vertices] + [refined.vertices + t * refined.edges for t in ts])
        code = np.concatenate([np.full(n, ON_VERTEX)] + [np.full(n, ON_EDGE)] * q)
        index = np.tile(rows, q + 1)
        tt = np.concatenate([np.zeros(n)] + [np.full(n, t) for t in ts])
        K = len(pts)
        # S (the hats of each point's sub-edge) and S_b (its bubble 4t(1 - t)) have one or two
        # entries per row: applied by gathering rows, never formed
        ends = (index + 1) % n
        bubble_at = 4.0 * tt * (1.0 - tt)

        def hats(X):
            return (1.0 - tt)[:, None] * X[index] + tt[:, None] * X[ends]

        def bubbles(X):
            return bubble_at[:, None] * X[index]

        if not biharmonic:
            B = self._basis(pts, code, index, 0)[0]
            phiH, psiH, bubH = B[:, n:2 * n], B[:, 2 * n:3 * n], B[:, 3 * n:4 * n]
            # (S - Φ_H) f̄ + (S_b - B_H) q = Ψ_H k with f̄ = F0 - Mv γ, q = Q0 - Mq γ
            A = np.hstack([psiH, hats(Mv) + bubbles(Mq) - phiH @ Mv - bubH @ Mq])
            if rich and A.shape[0] < A.shape[1]:
                raise _wide_system(A)
            sol = _solve(A, hats(F0) + bubbles(Q0) - phiH @ F0 - bubH @ Q0, regularise=rich,
                         cutoff=RICH_HARMONIC_CUTOFF,
                         weight=np.concatenate([np.ones(n), corners.column_weight]))
            k_, gamma = sol[:n], sol[n:]
            fbar = F0 - Mv @ gamma
            qbar = Q0 - Mq @ gamma
            # kernel block (harmonic, sub=1, bubbles) is [Ψ_H | Φ_H | Ψ_H | B_H]: use the last three
            self.kernel_columns = slice(n, 4 * n)
            self.K_kernel = np.vstack([fbar, k_, qbar])
            self.K_corner = gamma
            self._recombine()
            return

        chi_d, chi_s = self._normal_averages(corners)
        D0 = np.zeros((n, ncols))
        D0[:, m:] = E
        D0 -= chi_d[:, :nf] @ C
        Md = chi_d[:, nf:]
        G0 = -chi_s[:, :nf] @ C  # the data d are constant per edge: no slope of their own
        Mg = chi_s[:, nf:]
        p = corners.n_modes
        # the kernel block is [Φ_BH | Ψ_BH | Φ_H | Ψ_H | B_H | S_H]; its last four act on
        # (f̄, d̄, q, d̄'s slope), each "fixed part - modes γ": one product for the modes' columns
        # and the data's right-hand sides together
        harmonic_sides = np.vstack([np.hstack([Mv, F0]), np.hstack([Md, D0]),
                                    np.hstack([Mq, Q0]), np.hstack([Mg, G0])])

        lengths = refined.edge_lengths
        h_local = np.where(code == ON_VERTEX, np.minimum(lengths[index], lengths[index - 1]),
                           lengths[index])
        w16 = (np.minimum(h_local / h, 1.0) ** CONSISTENCY_POWER)[:, None]
        # the least-squares matrix filled block by block (rows of Eq. 16, Eq. 15 and its normal
        # derivative): no stacked copies, and each kernel output freed after its last use
        Kn = len(NORMAL_POINTS) * n
        A = np.empty((2 * K + Kn, 2 * n + p), order="F")  # factorised in place (_solve)
        top, bottom, normal = A[:K], A[K:2 * K], A[2 * K:]
        # Eq. 16 (w (S - Φ_H) l - w Ψ_H k = 0) and Eq. 15 rows from the kernel block at the
        # collocation points, chunk by chunk (the block for every point at once would be the
        # set-up's largest temporary); S's entries are added after
        chunk = max(64, evaluation.WORKING_SET_BYTES // (8 * 2 * self._kernel_columns_total()))
        harmonic = np.empty((K, harmonic_sides.shape[1]))

        def value_rows(start):
            rows = slice(start, min(K, start + chunk))
            Bc = self._basis(pts[rows], code[rows], index[rows], 0)[0]
            np.multiply(-w16[rows], Bc[:, 2 * n:3 * n], out=top[rows, :n])
            np.multiply(-w16[rows], Bc[:, 3 * n:4 * n], out=top[rows, n:2 * n])
            np.multiply(W_VALUE, Bc[:, :n], out=bottom[rows, :n])
            np.multiply(W_VALUE, Bc[:, n:2 * n], out=bottom[rows, n:2 * n])
            np.matmul(Bc[:, 2 * n:], harmonic_sides, out=harmonic[rows])

        evaluation.run_chunks(value_rows, range(0, K, chunk))
        points_k = np.arange(K)
        top_l = top[:, :n]
        top_l[points_k, index] += w16[:, 0] * (1.0 - tt)
        top_l[points_k, ends] += w16[:, 0] * tt
        top[:, 2 * n:] = 0.0
        np.multiply(W_VALUE, hats(Mv) + bubbles(Mq) - harmonic[:, :p], out=bottom[:, 2 * n:])
        rhs_bottom = W_VALUE * (hats(F0) + bubbles(Q0) - harmonic[:, p:])
        # normal-derivative rows at points inside each sub-edge (chunked the same way); d̄
        # there is its sub-edge's mean plus slope times (t - 1/2)
        npts = np.vstack([refined.vertices + t * refined.edges for t in NORMAL_POINTS])
        nidx = np.tile(rows, len(NORMAL_POINTS))
        offset = np.repeat(np.asarray(NORMAL_POINTS) - 0.5, n)[:, None]
        wn = W_NORMAL * h
        harmonic = np.empty((Kn, harmonic_sides.shape[1]))

        def normal_rows(part, G):
            np.multiply(wn, G[:, :n], out=normal[part, :n])
            np.multiply(wn, G[:, n:2 * n], out=normal[part, n:2 * n])
            np.matmul(G[:, 2 * n:], harmonic_sides, out=harmonic[part])

        self._normal_basis(npts, nidx, normal_rows)
        np.multiply(wn, -(harmonic[:, :p] - Md[nidx] - offset * Mg[nidx]), out=normal[:, 2 * n:])
        rhs_normal = -wn * (harmonic[:, p:] - D0[nidx] - offset * G0[nidx])
        del harmonic
        rhs = np.vstack([np.zeros((K, ncols)), rhs_bottom, rhs_normal])
        # regularised: constant and linear data have the exact solution 0 here, which the
        # filter leaves alone (the harmonic system's linear-data solution is not 0: no filter);
        # the data of 1, x and y (f = value at the vertices, d = inward normal derivative per
        # edge) are passed as ``exact``, so their solution is set to that 0
        linear = np.vstack([np.column_stack([np.ones(m), unit.vertices]),
                            np.column_stack([np.zeros(m), unit.normals])])
        sol = _solve(A, rhs, regularise=True, cutoff=filter_cutoff,
                     weight=np.concatenate([np.ones(2 * n), corners.column_weight[nf:]]),
                     exact=linear)
        l_, k_, gamma = sol[:n], sol[n:2 * n], sol[2 * n:]
        self.laplacian_data = (l_, k_)
        fbar = F0 - Mv @ gamma
        dbar = D0 - Md @ gamma
        qbar = Q0 - Mq @ gamma
        gbar = G0 - Mg @ gamma
        # kernel block (biharmonic, sub=1, bubbles) is [Φ_BH | Ψ_BH | Φ_H | Ψ_H | B_H | S_H]
        self.kernel_columns = slice(0, 6 * n)
        self.K_kernel = np.vstack([l_, k_, fbar, dbar, qbar, gbar])
        self.K_corner = np.vstack([C, gamma])
        self._recombine()


    def _normal_averages(self, corners):
        """Inward normal derivatives of σ and the modes over each sub-edge: their mean and the
        slope of their linear part (``d̄ = mean + slope (t - 1/2)``, ``slope = 12 ∫ g (t - 1/2)
        dt``), by Gauss-Legendre quadrature, sub-edges in chunks (the gradients at every node
        at once would be the set-up's largest temporary).

        Returns
        -------
        mean, slope : (n, F) float
            F = ``corners.n_fixed + corners.n_modes`` columns.
        """
        refined = self.refined
        n = refined.m
        xg, wg = np.polynomial.legendre.leggauss(GAUSS_NODES)
        width = corners.n_fixed + corners.n_modes
        mean, slope = np.empty((n, width)), np.empty((n, width))
        chunk = max(1, evaluation.WORKING_SET_BYTES // (8 * 4 * GAUSS_NODES * width))
        for start in range(0, n, chunk):
            rows = slice(start, min(n, start + chunk))
            gp = (refined.vertices[rows, None, :]
                  + ((xg + 1) / 2)[None, :, None] * refined.edges[rows, None, :]).reshape(-1, 2)
            grad = corners.evaluate(gp, 1)
            nrm = np.repeat(refined.normals[rows], GAUSS_NODES, axis=0)
            dn = (grad[1] * nrm[:, :1] + grad[2] * nrm[:, 1:]).reshape(-1, GAUSS_NODES, width)
            mean[rows] = np.einsum("ngf,g->nf", dn, wg / 2)
            slope[rows] = 12.0 * np.einsum("ngf,g->nf", dn, wg / 2 * (xg / 2))
        return mean, slope

    def _normal_basis(self, points, index, consume):
        """Inward normal derivatives of the kernel block at points inside the sub-edges
        ``index``, handed to ``consume(rows, G)`` chunk by chunk ((r, 6n) G for the slice
        ``rows`` of the points) on the evaluation threads (the kernels release the GIL): neither
        the (3, N, 6n) gradients nor the (N, 6n) derivatives exist whole."""
        normals = self.refined.normals[index]
        columns = self._kernel_columns_total()
        code = np.full(len(points), ON_EDGE)
        chunk = max(64, evaluation.WORKING_SET_BYTES // (8 * 4 * columns))

        def work(start):
            rows = slice(start, start + chunk)
            G = self._basis(points[rows], code[rows], index[rows], 1)
            derivative = G[1] * normals[rows, :1]
            derivative += G[2] * normals[rows, 1:]
            consume(rows, derivative)

        evaluation.run_chunks(work, range(0, len(points), chunk))

    def laplacian_operator(self):
        """Rows whose squared sum is the boundary energy ∫ (Δu)² ds / |∂Ω| (paper Eq. 20).

        Δu is sampled at the midpoints of the sub-edges (boundary limits, analytic second
        derivatives) and weighted by the square root of each sub-edge's share of the
        perimeter.  For data whose normal derivatives jump at a vertex the exact Laplacian
        grows like 1/r there (the singular functions Xφ, Yφ), so this energy grows like
        1/h under refinement (∫ r⁻² ds; the domain integral grows like log(1/h)): the
        paper's AHAP energy is not finite for the exact coordinates unless the data are
        compatible at every vertex (``coords.deform.ahap_derivatives``, energy="regular").

        Returns
        -------
        LB, LC : (n, m) float
            ``LB @ f + LC @ d`` are the weighted Laplacian samples for vertex data f and
            inward normal derivatives d, in the user's units.
        """
        if not self.biharmonic:
            raise ValueError("the Laplacian operator exists only for the biharmonic system")
        mids, edge, t = self._subedge_midpoints()
        code = np.full(len(mids), ON_EDGE)
        alphas, betas = self.evaluate(mids, code, edge, t, 2)
        weights = np.sqrt(self.refined.edge_lengths / self.refined.edge_lengths.sum())[:, None]
        return weights * (alphas[3] + alphas[5]), weights * (betas[3] + betas[5])

    def _subedge_midpoints(self):
        """Sub-edge midpoints in the user's frame, with their original edge and parameter."""
        ends = np.append(self.tpar[1:], 1.0)
        last = self.edge_first[1:] - 1  # the last sub-edge of every edge ends at t = 1
        ends[last] = 1.0
        t = 0.5 * (self.tpar + ends)
        edge = self.parent
        pts = self.cage.vertices[edge] + t[:, None] * self.cage.edges[edge]
        return pts, edge, t

def _solve(A, rhs, regularise=False, weight=None, cutoff=None, exact=None):
    """Least squares in which columns of weight w in (0, 1) take part in proportion to w.

    The solution is the blend ``∫₀¹ x_t dt`` of the least-squares solutions ``x_t`` that use only
    the columns of weight at least t (the others' coefficients 0): a sum over the distinct
    weights below 1, one solve each.  It is the plain solution when every weight is 1, leaves a
    column out as its weight reaches 0, and depends continuously on the weights in between;
    being a convex combination of least-squares solutions, it keeps their exact reproduction of
    constant and linear data.

    With ``regularise`` the column sets are nested, so with the columns ordered by decreasing
    weight each is a leading block, and one QR factorisation serves all of them
    (:class:`_Tikhonov`); without, each set is solved by :func:`_least_squares`.

    Parameters
    ----------
    A : (K, N) float
    rhs : (K, k) float
    regularise : bool
        The Tikhonov filter (:class:`_Tikhonov`), else column-pivoted QR with a rank check
        (:func:`_least_squares`).
    weight : (N,) float in (0, 1], optional
        Column weights; default 1.
    cutoff : float, optional
        The filter's μ / σ_max; default :data:`TSVD_CUTOFF`.
    exact : (k, r) float, optional
        With ``regularise``: combinations of the columns whose right-hand side ``rhs @ exact``
        is 0 up to rounding, and so their solution 0 (:meth:`_Tikhonov.solve`).  A is then
        overwritten when it is in Fortran order.

    Returns
    -------
    (N, k) float

    Raises
    ------
    ValueError
        If a system solved is numerically rank deficient (without ``regularise``).
    """
    weight = np.ones(A.shape[1]) if weight is None else np.asarray(weight, dtype=float)
    tops = np.concatenate([[1.0], np.unique(weight[weight < 1.0])[::-1]])
    bottoms = np.append(tops[1:], 0.0)
    x = np.zeros((A.shape[1], rhs.shape[1]))
    cutoff = TSVD_CUTOFF if cutoff is None else cutoff
    if regularise and cutoff > 0:
        order = np.argsort(-weight, kind="stable")
        # a matrix of its own (the caller's when the columns are in order and exact is given)
        # is factorised in place
        ordered = np.all(np.diff(order) > 0)
        solver = _Tikhonov(A if ordered else np.asfortranarray(A[:, order]), cutoff,
                           overwrite=exact is not None)
        blocks = [(top - bottom, np.count_nonzero(weight >= top))
                  for top, bottom in zip(tops, bottoms) if top > bottom]
        solutions = solver.solve(rhs, [c for _, c in blocks], exact=exact)
        for share, c in blocks:
            x[order[:c]] += share * solutions[c]
        return x
    for top, bottom in zip(tops, bottoms):
        if top > bottom:
            cols = np.flatnonzero(weight >= top)
            x[cols] += (top - bottom) * _least_squares(A[:, cols], rhs)
    return x


def _column_norms(A):
    """(N,) Euclidean norms of A's columns, zero columns counted as 1 (they stay zero)."""
    norms = np.linalg.norm(A, axis=0)
    norms[norms == 0] = 1.0
    return norms


class _Tikhonov:
    r"""The Tikhonov-filtered least-squares solutions of A's leading column blocks.

    For the equilibrated columns ``Â = A D⁻¹`` (``D`` the column norms) and ``μ`` =
    :data:`TSVD_CUTOFF` x σ_max(Â), the operator ``T b = argmin ‖Â x - b‖² + μ²‖x‖²`` is the
    filter ``V diag(σ / (σ² + μ²)) Uᵀ b`` of the SVD ``Â = U Σ Vᵀ``: like a truncated SVD, but
    continuous in the matrix, so that relabelling the vertices (which permutes rows and columns
    and changes the rounding) cannot flip a singular value across the cut.  It is computed
    without the SVD, as the least-squares solution of the stacked system ``[μI; Â] x ≈ [0; b]``:

    * ``Â = Q R`` (Householder QR, LAPACK geqrf; Q is kept as its reflectors), so that
      ``‖Â x - b‖ = ‖R x - Qᵀb‖`` up to a constant;
    * ``[μI; R] = Q̃ R̃`` (LAPACK tpqrt, which uses that both blocks are triangular), and
      ``T b = R̃⁻¹ (Q̃ᵀ [0; (Qᵀb)₁:N])``;
    * σ_max(Â) = σ_max(R), by Lanczos on R (ARPACK).

    The leading c columns of Â have the factor ``Q[:, :c] R[:c, :c]``, so the solution restricted
    to them needs only a new (c x c) tpqrt.  :meth:`solve` takes one step of iterative
    refinement.

    Parameters
    ----------
    A : (K, N) float
        K < N is padded with zero rows.
    cutoff : float, optional
        μ / σ_max(Â); default :data:`TSVD_CUTOFF`.
    overwrite : bool
        Factorise A in place when it allows (Fortran order, K ≥ N): no copy of a matrix that
        can be hundreds of megabytes.  A is then not kept, and :meth:`solve` needs ``exact``.
    """

    #: Block size of LAPACK tpqrt (the rows of its T factors).
    BLOCK = 64

    def __init__(self, A, cutoff=None, overwrite=False):
        self.cutoff = TSVD_CUTOFF if cutoff is None else cutoff
        self.norms = norms = _column_norms(A)
        K, N = A.shape
        # a wide system (more columns than rows, e.g. many corner modes on few sub-edges) gets
        # zero rows: the same least-squares problem, and R square as tpqrt needs
        rows = max(K, N)
        lwork, _ = lapack.dgeqrf_lwork(rows, N)
        # the equilibrated matrix, in the column order LAPACK wants, overwritten by its factor
        if overwrite and K >= N and A.flags.f_contiguous:
            self.A = None
            scaled = A
            scaled /= norms
        else:
            self.A = A
            scaled = np.zeros((rows, N), order="F")
            np.divide(A, norms, out=scaled[:K])
        with _blas.large_factorisation(N):
            self.qr, self.tau, _, _ = lapack.dgeqrf(scaled, lwork=int(lwork), overwrite_a=True)
        self._blocks = {}

    def _block(self, c):
        """The factors of [μI; R[:c, :c]] for the leading c columns: (μ, R̃, reflectors, T)."""
        if c not in self._blocks:
            # R in Fortran order (one copy; fresh pages are slow to fault in, so no temporaries)
            R = np.array(self.qr[:c, :c], order="F")
            for j in range(c - 1):
                R[j + 1:, j] = 0.0
            mu = self.cutoff * _largest_singular_value(R)
            diagonal = np.zeros((c, c), order="F")
            diagonal.flat[::c + 1] = mu
            top, V, T, _ = lapack.dtpqrt(c, min(self.BLOCK, c), diagonal, R,
                                         overwrite_a=True, overwrite_b=True)
            self._blocks[c] = (mu, top, V, T)
        return self._blocks[c]

    def _reflect(self, b, sizes):
        """``(Qᵀb)[:c]`` with Q made of the leading c reflectors, for every c in ``sizes``.

        The reflectors are applied in order, so the result for a smaller c is a stage of the
        one for a larger: one pass over ``b`` serves every block.

        Returns
        -------
        dict c -> (c, k) float, Fortran order
        """
        k = b.shape[1]
        qb = np.zeros((len(self.qr), k), order="F")
        qb[:len(b)] = b
        lwork = max(1, k) * self.BLOCK + self.BLOCK * (self.BLOCK + 1)
        out, done = {}, 0
        for c in sorted(set(sizes)):
            if c > done:
                # reflectors done..c-1 leave the rows above done alone
                qb[done:], _, _ = lapack.dormqr("L", "T", self.qr[done:, done:c], self.tau[done:c],
                                                qb[done:], lwork=lwork, overwrite_c=True)
                done = c
            out[c] = np.asfortranarray(qb[:c])
        return out

    def _filter(self, qb, c, previous=None):
        """T b for the leading c columns from ``(Qᵀb)[:c]`` (:meth:`_reflect`; overwritten):
        the least-squares solution of ``[μI; R] x ≈ [0; Qᵀb]``, or with ``previous`` (c, k) of
        ``[μI; R] x ≈ [μ previous; Qᵀb]``, which is the refinement step from ``previous``
        (``argmin ‖Â x - b‖² + μ²‖x - previous‖²``)."""
        mu, top, V, T = self._block(c)
        k = qb.shape[1]
        upper = np.zeros((c, k), order="F") if previous is None else np.asfortranarray(mu * previous)
        y, _, _ = lapack.dtpmqrt(c, V, T, upper, qb, trans="T", overwrite_a=True, overwrite_b=True)
        return sla.solve_triangular(top, y, check_finite=False)

    def _apply(self, b, sizes):
        """T b for the leading c columns, every c in ``sizes`` (the coefficients of the
        equilibrated columns): dict c -> (c, k)."""
        return {c: self._filter(qb, c) for c, qb in self._reflect(b, sizes).items()}

    def solve(self, rhs, sizes=None, exact=None):
        """The filtered solutions using the leading c columns of A, every c in ``sizes``
        (default all columns), after one step of iterative refinement.

        The step ``x ← x + T(b - Â x)`` sharpens the filter (two steps of iterated Tikhonov:
        σ/(σ² + μ²) becomes (1 - (μ²/(σ² + μ²))²)/σ, which moves α by up to 4e-4 on the test
        cages) and, with the residual computed with A itself, brings the solution of a
        right-hand side that is 0 up to rounding (constant and linear data) from ~cond·ε to
        ~1e-14.  With ``exact`` (the combinations of the columns whose right-hand side is 0:
        ``rhs @ exact`` is rounding) the step is taken from the factors alone, as the stacked
        system ``[μI; R] x ≈ [μ x₀; Qᵀb]`` (``argmin ‖Â x - b‖² + μ²‖x - x₀‖²``; no second
        pass of the reflectors over the k right-hand sides, and A is not needed), and those
        combinations of the solution are then set to their exact value 0 (``x ← x - (x
        exact) P``, P the least-norm right inverse of ``exact``), which changes the solution
        by rounding.

        Parameters
        ----------
        rhs : (K, k) float
        sizes : sequence of int, optional
        exact : (k, r) float, optional
            Default: the step with A's residual for every column.

        Returns
        -------
        dict c -> (c, k) float

        Raises
        ------
        ValueError
            Without ``exact`` if A was factorised in place.
        """
        if exact is None and self.A is None:
            raise ValueError("a filter factorised in place (overwrite=True) solves only with exact")
        sizes = [len(self.norms)] if sizes is None else [int(c) for c in sizes]
        x = {}
        for c, qb in self._reflect(rhs, sizes).items():
            if exact is None:
                xc = self._filter(qb, c)
                xc += self._apply(rhs - self.A[:, :c] @ (xc / self.norms[:c, None]), [c])[c]
            else:
                xc = self._filter(qb, c, previous=self._filter(qb.copy(order="F"), c))
            x[c] = xc / self.norms[:c, None]
        if exact is not None:
            spread = np.linalg.pinv(np.asarray(exact, dtype=float))
            for xc in x.values():
                xc -= (xc @ exact) @ spread
        return x


def _largest_singular_value(R):
    """σ_max of a square matrix by Lanczos (ARPACK, from a fixed start: reproducible)."""
    if len(R) <= LANCZOS_MIN_SIZE:
        return float(np.linalg.svd(R, compute_uv=False)[0])
    start = np.random.default_rng(0).standard_normal(len(R))
    return float(svds(R, k=1, v0=start, tol=0, return_singular_vectors=False)[0])


def _wide_system(A) -> ValueError:
    return ValueError(
        f"the consistent BEM system ({A.shape[0]} x {A.shape[1]}) has more unknowns than "
        f"equations: use shorter sub-edges (max_subedge_length) or corner_modes='stepped'")


def _least_squares(A, rhs):
    """Least squares by column-pivoted QR with one step of iterative refinement.

    The refinement step matters for the exact promises: for constant and linear data the
    least-squares problem has an exact solution, and one step brings its rounding from
    ~cond·ε to ~1e-14.

    Parameters
    ----------
    A : (K, N) float, K ≥ N
    rhs : (K, k) float

    Returns
    -------
    x : (N, k) float
        The solution after the refinement step.

    Raises
    ------
    ValueError
        If the system has more unknowns than equations (K < N) or is numerically rank deficient.
    """
    if A.shape[0] < A.shape[1]:
        raise _wide_system(A)
    norms = _column_norms(A)
    scaled = A / norms  # equilibrated columns
    Q, R, perm = sla.qr(scaled, mode="economic", pivoting=True)
    diag = np.abs(np.diag(R))
    if diag[-1] <= diag[0] * RANK_TOLERANCE:
        raise ValueError(
            f"the consistent BEM system ({A.shape[0]} x {A.shape[1]}) is numerically rank "
            f"deficient (pivot ratio {diag[-1] / diag[0]:.3g}); the cage may be degenerate"
        )

    def apply(b):
        y = sla.solve_triangular(R, Q.T @ b)
        x = np.empty_like(y)
        x[perm] = y
        return x

    x = apply(rhs)
    x += apply(rhs - scaled @ x)
    return x / norms[:, None]


#: Cut-off μ / σ_max of the Tikhonov filter σ / (σ² + μ²) (singular values after equilibrating
#: the columns) of the biharmonic least-squares solve (:class:`_Tikhonov`); 0: pivoted QR.
#: The corner modes and the boundary densities are nearly dependent, and the exact least-squares solution used that with coefficients up to 6e6,
#: whose cancellation cost partition of unity and the Lagrange property 2e-9-7e-10 (flower,
#: comb); cutting singular values below 1e-8 keeps those at <= 4e-11 and changes the errors
#: against the references by less than 2x (1e-6 costs accuracy: comb 3.8e-3 -> 1e-2 at 2%).
#: Constant and linear data have an exact solution inside the kept subspace (all zero), so
#: the exact promises are not affected.
TSVD_CUTOFF = 1e-8
#: Relative pivot below which the least-squares system counts as rank deficient.
RANK_TOLERANCE = 1e-13
#: Up to this size σ_max comes from a dense SVD, beyond it from Lanczos (ARPACK; it agrees
#: with the SVD's to 0-7.4e-16 relative on the comb, the 100-vertex flower, a random 30-gon and
#: the giraffe).
LANCZOS_MIN_SIZE = 200
