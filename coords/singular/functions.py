r"""The singular functions attached to the cage vertices and their data-determined coefficients.

Why they are needed
-------------------
The data of a single coordinate are incompatible at every cage vertex: the two edges that meet
at vertex ``v`` (interior angle θ) prescribe two slopes and two normal derivatives, four numbers
that no gradient matches.  In the vertex's local frame (origin ``v``, X along the outgoing edge
``i``, Y along its inward normal, polar angle φ ∈ [0, θ] measured from edge ``i`` toward the
interior, so edge ``i - 1`` lies on the ray φ = θ) the exact solution is, near ``v``,

    u = a + bX + cY + c₁ Xφ + c₂ Yφ + Σ_λ γ_λ r^(1+λ) F_λ(φ),

where ``Xφ`` and ``Yφ`` are exactly biharmonic (``Δ(Xφ) = 2∂φ/∂X`` is harmonic) and have linear
traces and constant normal derivatives on both rays, so ``(b, c, c₁, c₂)`` follow from the four
data by a 4 x 4 system of determinant ``-(θ² - sin²θ)`` (never zero for 0 < θ < 2π).  Their
Laplacian is ~1/r and its normal derivative ~1/r²: a piecewise-linear Δu and a
piecewise-constant ∂Δu/∂n cannot represent them, and a least-squares BEM then spreads the misfit
over the whole boundary (docs/bem_accuracy.md, "What was wrong with the paper's recipe", cause 2).  Their Hessian is ~1/r, so
the coordinates are not even in H²: finite elements converge to them only slowly.

The modes ``r^(1+λ) F_λ(φ)`` are the clamped-wedge eigenmodes of :mod:`coords.singular.wedge`;
φ is the continuous angle of the branch cuts of :mod:`coords.singular.cuts`.

Harmonic coordinates (Laplace equation, hat data) need, at every vertex, the function

    S_θ = (Y - r^ν sin νφ) / (ν - 1),   ν = π/θ,

harmonic, zero on the ray φ = 0 and linear (``s sin θ / (ν - 1)`` at distance s) on φ = θ, so
``u ≈ g X + c' S_θ`` meets both edges' slopes; at θ = π (a straight vertex, where the slopes
still jump) it tends to ``-(Y log r + Xφ)`` and stays regular (evaluated with ``expm1``).  The
Dirichlet wedge modes ``r^(kπ/θ) sin(kπφ/θ)`` are the harmonic eigenmodes.
"""

from __future__ import annotations

import numpy as np

from ..cage import Cage
from ..geometry import N_COMPONENTS
from .cuts import branch_cuts, cut_angle
from .kernels import corner_functions, corner_scratch
from .policy import WEIGHT_FLOOR
from .wedge import BIHARMONIC_LAMBDA_MAX, HARMONIC_NU_MAX, _mode_coefficients, clamped_wedge_eigenvalues


def coordinate_data(cage: Cage):
    """Boundary data of the 2m biharmonic coordinates, per edge.

    Parameters
    ----------
    cage : Cage

    Returns
    -------
    slopes : (m, 2m) float
        ``slopes[e, k]``: derivative of column k's boundary values along edge e (from v_e to
        v_{e+1}): ``(δ_{e+1,j} - δ_{e,j}) / c_e`` for α_j (column j), 0 for β_j (column m + j).
    normal_derivatives : (m, 2m) float
        Inward normal derivative of column k on edge e: 0 for α_j, ``δ_ej`` for β_j.
    """
    m = cage.m
    edges = np.arange(m)
    slopes = np.zeros((m, 2 * m))
    slopes[edges, (edges + 1) % m] += 1.0 / cage.edge_lengths
    slopes[edges, edges] -= 1.0 / cage.edge_lengths
    normal = np.zeros((m, 2 * m))
    normal[edges, m + edges] = 1.0
    return slopes, normal


def vertex_singular_coefficients(theta, slopes, normal_derivatives):
    """c₁, c₂ of ``Xφ, Yφ`` at every vertex from the two edges' data, linear in the data.

    At vertex i, ``a + bX + cY + c₁ Xφ + c₂ Yφ`` must have slope ``g_i`` and inward normal
    derivative ``d_i`` on edge i (the ray φ = 0), and slope ``-g_{i-1}`` (edge i - 1 runs toward
    v_i) and inward normal derivative ``d_{i-1}`` on the ray φ = θ, whose inward normal is
    ``(sin θ, -cos θ)``: a 4 x 4 system in (b, c, c₁, c₂) of determinant ``-(θ² - sin²θ)``,
    never zero for 0 < θ < 2π.

    Parameters
    ----------
    theta : (m,) float
        Interior angles, in (0, 2π).
    slopes : (m, k) float
        ``g_j``: slope of the boundary values along edge j (per unit length), per data column.
    normal_derivatives : (m, k) float
        ``d_j``: inward normal derivative on edge j.

    Returns
    -------
    (m, 2, k) float
        ``[i, 0]`` = c₁ and ``[i, 1]`` = c₂ of vertex i for each data column.
    """
    t = np.asarray(theta, dtype=float)
    g = np.asarray(slopes, dtype=float)
    d = np.asarray(normal_derivatives, dtype=float)
    c, s = np.cos(t), np.sin(t)
    one, zero = np.ones_like(t), np.zeros_like(t)
    system = np.stack([np.stack([one, zero, zero, zero], -1),               # ∂_X on φ = 0
                       np.stack([zero, one, one, zero], -1),                # ∂_Y on φ = 0
                       np.stack([c, s, t * c, t * s], -1),                  # along φ = θ
                       np.stack([s, -c, t * s - c, -t * c - s], -1)], -2)   # inward normal on φ = θ
    rhs = np.stack([g, d, -np.roll(g, 1, axis=0), np.roll(d, 1, axis=0)], axis=1)  # (m, 4, k)
    return np.linalg.solve(system, rhs)[:, 2:]


class CornerFunctions:
    """Singular functions of a cage's vertices: biharmonic ``Xφ, Yφ`` and clamped modes, or the
    harmonic ``S_θ`` and Dirichlet modes (module docstring).  Evaluated by the numba kernel of
    :mod:`coords.singular.kernels`.

    The harmonic set has ``S_θ`` in place of the first Dirichlet mode ``r^ν sin νφ`` at every
    vertex: with the linear function Y it spans the same functions, and it stays regular at
    θ = π, so the set need not switch between the two.

    Parameters
    ----------
    cage : Cage
        The cage in the frame the functions are evaluated in (the BEM's normalised frame).
    biharmonic : bool
        Biharmonic set (``Xφ, Yφ`` per vertex, clamped modes) or harmonic set (``S_θ`` per
        vertex, Dirichlet modes).
    lambda_max : float, optional
        Modes are looked for with eigenvalues of real part below this (λ, or ν = kπ/θ for
        k >= 2); 0 attaches none.  Default :data:`BIHARMONIC_LAMBDA_MAX` or
        :data:`HARMONIC_NU_MAX`.
    mode_weight : callable, optional
        ``mode_weight(theta, lam)`` with theta a float and lam (p,) complex returns (p,) weights
        in [0, 1] of the modes (and of ``S_θ``, with lam = π/θ) of a vertex of interior angle
        theta; modes of weight at most :data:`WEIGHT_FLOOR` are left out, the others' weights
        are :attr:`column_weight`.
        Default: every mode below ``lambda_max`` and every ``S_θ``, weight 1.
    sigma_weight : callable, optional
        Biharmonic set: ``sigma_weight(theta)`` ((m,) angles -> (m,) weights in [0, 1]) scales
        the data-determined coefficients of ``Xφ, Yφ`` (:meth:`fixed_coefficients`); vertices of
        weight 0 get no ``Xφ, Yφ``.  Default: weight 1 at every vertex.

    Attributes
    ----------
    m : int
    fixed_vertices : (k,) int
        Vertices with ``Xφ, Yφ`` (biharmonic) or ``S_θ`` (harmonic).
    n_fixed : int
        Number of those functions, 2k (biharmonic) or k.  Columns ``2r, 2r + 1`` are ``Xφ, Yφ``
        of vertex ``fixed_vertices[r]`` (biharmonic), column r is ``S_θ`` at vertex
        ``fixed_vertices[r]`` (harmonic).
    n_modes : int
        Number of free modes (real functions; a complex eigenvalue gives two).
    mode_vertex : (n_modes,) int
        Vertex of each mode column.
    mode_lambda : (n_modes,) complex
        Its eigenvalue (λ, or ν for the harmonic set).
    column_weight : (n_fixed + n_modes,) float
        Weight in (0, 1] of every column (``sigma_weight`` for ``Xφ, Yφ``, ``mode_weight``
        for the others).
    theta : (m,) float
        Interior angles.
    """

    def __init__(self, cage: Cage, biharmonic: bool, lambda_max=None, mode_weight=None,
                 sigma_weight=None):
        self.cage = cage
        self.biharmonic = biharmonic
        self.m = m = cage.m
        self.theta = cage.interior_angles
        self.origin = np.ascontiguousarray(cage.vertices)
        self.tangent = np.ascontiguousarray(cage.tangents)
        self.normal = np.ascontiguousarray(cage.normals)
        self.cuts = branch_cuts(cage)
        if lambda_max is None:
            lambda_max = BIHARMONIC_LAMBDA_MAX if biharmonic else HARMONIC_NU_MAX
        lambda_max = float(lambda_max)

        def weights(theta, lam):
            lam = np.asarray(lam, dtype=complex)
            if mode_weight is None:
                return np.ones(lam.shape)
            return np.asarray(mode_weight(theta, lam), dtype=float).reshape(lam.shape)

        if biharmonic:
            w_sigma = np.ones(m) if sigma_weight is None else np.asarray(sigma_weight(self.theta), float)
            self.fixed_vertices = np.flatnonzero(w_sigma > 0)
            self._sigma_weight = w_sigma
            fixed_weight = np.repeat(w_sigma[self.fixed_vertices], 2)
        else:
            w_s = np.array([weights(t, [np.pi / t])[0] for t in self.theta])
            self.fixed_vertices = np.flatnonzero(w_s > WEIGHT_FLOOR)
            fixed_weight = w_s[self.fixed_vertices]
        fixed_col = np.full(m, -1)
        step = 2 if biharmonic else 1
        fixed_col[self.fixed_vertices] = step * np.arange(len(self.fixed_vertices))
        self._fixed_col = fixed_col.astype(np.int64)
        self.n_fixed = step * len(self.fixed_vertices)
        # one entry per complex mode: vertex, eigenvalue, coefficients, columns (real, imaginary)
        vertex, lam, ca, cb, col_re, col_im, weight = [], [], [], [], [], [], []
        col = self.n_fixed
        if biharmonic:
            # equal angles share their eigenvalues (combs, regular polygons)
            keys, inverse = np.unique(np.round(self.theta, 12), return_inverse=True)
            roots = clamped_wedge_eigenvalues(keys, lambda_max) if lambda_max > 0 else [[]] * len(keys)
            per_angle = []
            for t, values in zip(keys, roots):
                values = np.asarray(values, dtype=complex)
                w = weights(t, values)
                per_angle.append([(value, _mode_coefficients(value, t), wv)
                                  for value, wv in zip(values, w) if wv > WEIGHT_FLOOR])
            for i in range(m):
                for value, (a, b), wv in per_angle[int(np.ravel(inverse)[i])]:
                    vertex.append(i), lam.append(value), ca.append(a), cb.append(b)
                    weight.append(wv)
                    col_re.append(col)
                    col_im.append(col + 1 if value.imag > 0 else -1)
                    col += 2 if value.imag > 0 else 1
        else:
            for i in range(m):
                # k = 1 is S_θ (a fixed column); the modes r^ν sin νφ start at k = 2
                nus = np.pi / self.theta[i] * np.arange(2, int(lambda_max * self.theta[i] / np.pi) + 2)
                nus = nus[nus < lambda_max]
                for nu, wv in zip(nus, weights(self.theta[i], nus)):
                    if wv > WEIGHT_FLOOR:
                        vertex.append(i), lam.append(complex(nu)), ca.append(1.0), cb.append(0.0)
                        weight.append(wv), col_re.append(col), col_im.append(-1)
                        col += 1
        self.n_modes = col - self.n_fixed
        # complex eigenvalues first: the kernel computes z̄^λ only for those
        lam_arr = np.array(lam, dtype=complex)
        order = np.argsort(lam_arr.imag == 0, kind="stable")
        self._mode_arrays = (
            np.array(vertex, dtype=np.int64)[order], lam_arr[order],
            np.array(ca, dtype=complex)[order], np.array(cb, dtype=complex)[order],
            np.array(col_re, dtype=np.int64)[order], np.array(col_im, dtype=np.int64)[order],
            int(np.count_nonzero(lam_arr.imag != 0)),
        )
        mv = np.zeros(self.n_modes, dtype=np.int64)
        ml = np.zeros(self.n_modes, dtype=complex)
        mw = np.zeros(self.n_modes)
        for v_, l_, w_, cr, ci in zip(vertex, lam, weight, col_re, col_im):
            for c_ in (cr, ci):
                if c_ >= 0:
                    mv[c_ - self.n_fixed], ml[c_ - self.n_fixed], mw[c_ - self.n_fixed] = v_, l_, w_
        self.mode_vertex, self.mode_lambda = mv, ml
        self.column_weight = np.concatenate([fixed_weight, mw])
        starts = np.cumsum([0] + [len(c.points) for c in self.cuts])
        self._cut_arrays = (
            starts.astype(np.int64),
            np.ascontiguousarray(np.vstack([c.points for c in self.cuts]), dtype=float),
            np.array([c.direction for c in self.cuts], dtype=float),
            np.array([c.turns for c in self.cuts], dtype=float),
        )

    # ------------------------------------------------------------------ data -> coefficients
    def fixed_coefficients(self, vertex_slopes, normal_derivatives):
        """Coefficients of ``Xφ, Yφ`` (biharmonic) or ``S_θ`` (harmonic) from the vertex data,
        linear in the data.

        Parameters
        ----------
        vertex_slopes : (m, k) float
            ``g_j``: slope of the boundary values along edge j (per unit length), per data
            column.
        normal_derivatives : (m, k) float or None
            ``d_j``: inward normal derivative on edge j (biharmonic only; ignored otherwise).

        Returns
        -------
        (n_fixed, k) float
            Biharmonic: rows ``2r, 2r+1`` are ``c₁, c₂`` of ``Xφ, Yφ`` at vertex
            ``fixed_vertices[r]`` (:func:`vertex_singular_coefficients`) times the vertex's
            ``sigma_weight``.  Harmonic: row k is ``c'`` of ``S_θ`` at vertex
            ``fixed_vertices[k]``.
        """
        g = np.asarray(vertex_slopes, float)
        if not self.biharmonic:
            # u = g_i X + c' S_θ on both rays: c' = (-g_{i-1} - g_i cos θ)(ν - 1)/sin θ
            th = self.theta[:, None]
            ratio = (np.pi - th) / (th * np.sin(th))  # (ν - 1)/sin θ, regular at θ = π
            return ((-np.roll(g, 1, axis=0) - g * np.cos(th)) * ratio)[self.fixed_vertices]
        coefficients = vertex_singular_coefficients(self.theta, g, normal_derivatives)
        fixed = self.fixed_vertices
        scaled = coefficients[fixed] * self._sigma_weight[fixed, None, None]
        return scaled.reshape(2 * len(fixed), g.shape[1])

    def floats_per_point(self, order: int) -> int:
        """Scratch floats per evaluated point (output block and scratch)."""
        return N_COMPONENTS[order] * (self.n_fixed + self.n_modes) + 4 * self.m + 6 * self.n_modes

    # ------------------------------------------------------------------ evaluation
    def local(self, points):
        """Local coordinates (N, m) X, Y and the continuous angle φ (N, m) (for checks)."""
        d = points[:, None, :] - self.origin[None]
        X = np.einsum("nmk,mk->nm", d, self.tangent)
        Y = np.einsum("nmk,mk->nm", d, self.normal)
        phi = np.empty_like(X)
        for i, cut in enumerate(self.cuts):
            loc = np.column_stack([X[:, i], Y[:, i]])
            phi[:, i] = cut_angle(loc, cut) - 2 * np.pi * cut.turns
        return X, Y, phi

    def scratch(self, n_points):
        """Scratch arrays for :meth:`evaluate` (reuse them across chunks)."""
        return corner_scratch(n_points, self.m, self.n_modes)

    def evaluate(self, points, order: int = 0, at_vertex=None, out=None, scratch=None):
        """Values (and derivatives) of all functions at points.

        Parameters
        ----------
        points : (N, 2) float
        order : {0, 1, 2}
        at_vertex : (N,) int, optional
            Vertex each point coincides with (-1 for none): there the functions of that vertex
            take their limit (0; derivatives are not defined there and must not be asked for).
        out : (ncomp, >= N, n_fixed + n_modes) float, optional
            Buffer, overwritten.
        scratch : dict, optional
            From :meth:`scratch` for at least N points.

        Returns
        -------
        (ncomp, N, n_fixed + n_modes) float
            Components value; ∂x, ∂y; ∂xx, ∂xy, ∂yy (global axes of the given frame).
        """
        points = np.ascontiguousarray(points, dtype=float)
        n = len(points)
        if at_vertex is None:
            at_vertex = np.full(n, -1, dtype=np.int64)
        if out is None:
            out = np.empty((N_COMPONENTS[order], n, self.n_fixed + self.n_modes))
        if scratch is None:
            scratch = self.scratch(n)
        return corner_functions(points, np.asarray(at_vertex, dtype=np.int64), self.origin,
                                self.tangent, self.normal, self.theta, self._fixed_col,
                                *self._cut_arrays, *self._mode_arrays, self.biharmonic, order,
                                out, scratch)

    def subset(self, vertices) -> tuple:
        """The functions of some vertices only, for :meth:`evaluate_subset`.

        Parameters
        ----------
        vertices : (k,) int
            Sorted vertex indices.

        Returns
        -------
        (arguments, columns)
            ``arguments`` for :meth:`evaluate_subset`; ``columns`` ((c,) int) the columns of
            :meth:`evaluate`'s output that its c output columns are, in order.
        """
        vertices = np.asarray(vertices, dtype=np.int64)
        local = np.full(self.m, -1, dtype=np.int64)
        local[vertices] = np.arange(len(vertices))
        step = 2 if self.biharmonic else 1
        columns, fixed_col = [], np.full(len(vertices), -1, dtype=np.int64)
        for k, i in enumerate(vertices):
            if self._fixed_col[i] >= 0:
                fixed_col[k] = len(columns)
                columns += list(range(self._fixed_col[i], self._fixed_col[i] + step))
        mv, lam, ca, cb, col_re, col_im, n_complex = self._mode_arrays
        keep = np.flatnonzero(local[mv] >= 0)  # keeps the complex-first order
        remap = {}
        for c in np.concatenate([col_re[keep], col_im[keep]]):
            if c >= 0 and c not in remap:
                remap[int(c)] = None
        for c in sorted(remap):
            remap[c] = len(columns)
            columns.append(c)
        new_re = np.array([remap[int(c)] for c in col_re[keep]], dtype=np.int64)
        new_im = np.array([remap[int(c)] if c >= 0 else -1 for c in col_im[keep]], dtype=np.int64)
        starts, pts, direction, turns = self._cut_arrays
        new_pts = [pts[starts[i]:starts[i + 1]] for i in vertices]
        new_starts = np.cumsum([0] + [len(p) for p in new_pts]).astype(np.int64)
        arguments = (
            np.ascontiguousarray(self.origin[vertices]), np.ascontiguousarray(self.tangent[vertices]),
            np.ascontiguousarray(self.normal[vertices]), self.theta[vertices], fixed_col,
            new_starts, np.ascontiguousarray(np.vstack(new_pts), dtype=float),
            direction[vertices], turns[vertices],
            local[mv[keep]], lam[keep], ca[keep], cb[keep], new_re, new_im,
            int(np.count_nonzero(keep < n_complex)),
        )
        return arguments, np.array(columns, dtype=np.int64)

    def evaluate_subset(self, arguments, columns: int, points) -> np.ndarray:
        """(N, columns) values of the functions of :meth:`subset` (``arguments``, and the
        length of its ``columns``) at points, none of them at a vertex."""
        points = np.ascontiguousarray(points, dtype=float)
        n = len(points)
        out = np.empty((1, n, columns))
        scratch = corner_scratch(n, len(arguments[0]), len(arguments[10]))
        return corner_functions(points, np.full(n, -1, dtype=np.int64), *arguments,
                                self.biharmonic, 0, out, scratch)[0]

    def column_vertices(self):
        """(n_fixed + n_modes,) vertex each function belongs to."""
        fixed = np.repeat(self.fixed_vertices, 2 if self.biharmonic else 1)
        return np.concatenate([fixed, self.mode_vertex]).astype(int)


__all__ = ["CornerFunctions", "coordinate_data", "vertex_singular_coefficients"]
