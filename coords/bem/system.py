r"""Boundary element systems: what both BEM formulations share, and the paper's two-stage one.

Every system represents the coordinates in the normalised frame (centroid at the origin,
largest centroid-vertex distance 1/2) by Green's identity (paper Eq. 13) on a refined cage,

    u(x) = φ_H(x)·f + ψ_H(x)·d + φ_BH(x)·l + ψ_BH(x)·k  [+ corner functions],

with the basis functions in closed form (:mod:`coords.bem.kernels`, Appendix A), so that one
evaluation is a kernel call followed by a product with a coefficient matrix ``K`` that maps the
basis row of a point to its 2m (or m) coordinates.  The formulations differ only in how they
find ``K``: :class:`PaperSystem` (here) follows Sec. 4.3, :class:`~coords.bem.consistent.
ConsistentSystem` solves for the Laplacian data in one consistent least-squares problem and
takes the vertex singularities out analytically.

Lagrange recombination.  Least squares does not meet the equations at the vertices exactly, so
α_j(v_i) = δ_ij fails slightly.  With ``T = α(V)`` and ``P = β(V)`` (m x m) of the
least-squares coordinates at the original vertices,

    α_L = α T⁻¹,     β_L = β - α_L P.

Because ``T 1 = 1`` and ``T V = V - P N`` (partition of unity and identity reproduction at the
vertices), ``α_L`` and ``β_L`` still satisfy Eqs. (5) and (6) exactly and are still biharmonic,
and now ``α_L(v_i) = e_i`` and ``β_L(v_i) = 0``.  Equivalently, the vertex data are adjusted
(by ``T⁻¹ - I``) so that the interpolant passes through them.

Frame.  The discrete systems are not exactly scale invariant (the logarithm in the kernels adds
terms proportional to log(scale) that least squares does not cancel), so a frame that moves
with the cage under every similarity makes the coordinates invariant under translation,
rotation, reflection and scale.  It also keeps the 2-D single-layer operator invertible: it is
singular for a boundary of logarithmic capacity 1, and here the capacity is at most 1/2.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..cage import INSIDE, ON_EDGE, ON_VERTEX, Cage
from ..geometry import N_COMPONENTS, vertex_derivatives_error
from .kernels import KernelGeometry, evaluate_basis, value_scratch

#: Power of the length scale carried by each derivative component (value; ∂x, ∂y; second).
_DERIVATIVE_POWERS = (0, 1, 1, 2, 2, 2)


class BoundarySystem:
    """Shared machinery of the BEM formulations (subclasses build the refined cage and ``K``).

    Subclasses set, in their constructor:

    ``refined`` (Cage, n vertices), ``edge_first`` ((m + 1,) int: the sub-edges of original edge
    j are ``edge_first[j]:edge_first[j + 1]``), ``tpar`` ((n,) float: edge parameter of each
    refined vertex on its original edge), ``sub`` (the kernels' collapse factor: refined edges
    per original edge when all are equal and the kernel output is collapsed to the original
    vertices, else 1), ``kernel_columns`` (slice of the kernel output used), ``corners``
    (:class:`~coords.singular.functions.CornerFunctions` or None), ``K_kernel`` and ``K_corner``
    (coefficients of the kernel and corner blocks), and then call :meth:`_recombine`.

    Parameters
    ----------
    cage : Cage
        The user's cage (m vertices).
    biharmonic : bool
        Biharmonic coordinates (α, β) or harmonic ones (α only).
    """

    def __init__(self, cage: Cage, biharmonic: bool):
        self.cage = cage
        self.biharmonic = biharmonic
        self.shift = cage.centroid
        self.scale = 2.0 * cage.radius
        self.unit = Cage((cage.vertices - self.shift) / self.scale)
        self.corners = None
        self.K_corner = None
        self.bubbles = False  # kernels also return the bubbles' double layers (consistent system)

    # ------------------------------------------------------------------ set-up helpers
    def _set_refined(self, refined: Cage, edge_first: np.ndarray, tpar: np.ndarray, sub: int):
        self.refined = refined
        self.edge_first = np.asarray(edge_first, dtype=np.int64)
        self.tpar = np.asarray(tpar, dtype=float)
        self.sub = sub
        self._kernel_args = KernelGeometry.of(
            verts=refined.vertices, tangents=refined.tangents, normals=refined.normals,
            lengths=refined.edge_lengths, half_ext=(2.0 * np.pi - self._refined_angles()) / 2.0)

    def _refined_angles(self) -> np.ndarray:
        """Interior angles at the refined vertices: original angles, π at virtual vertices."""
        angles = np.full(self.refined.m, np.pi)
        angles[self.edge_first[:-1]] = self.cage.interior_angles
        return angles

    @property
    def n(self) -> int:
        """Number of refined vertices (= sub-edges)."""
        return self.refined.m

    @property
    def virtual_vertex_parameters(self) -> list:
        """For each original edge, the edge parameters (0, 1) of its virtual vertices."""
        return [self.tpar[a + 1:b] for a, b in zip(self.edge_first[:-1], self.edge_first[1:])]

    def _basis(self, points, code, index, order, out=None, sub=None):
        """Kernel output (ncomp, N, ncols) in the normalised frame, refined classification."""
        sub = self.sub if sub is None else sub
        if out is None:
            out = self._kernel_buffer(len(points), order, sub)
        return evaluate_basis(np.ascontiguousarray(points, dtype=float), code.astype(np.int64),
                              index.astype(np.int64), self._kernel_args, order=order,
                              biharmonic=self.biharmonic, sub=sub, out=out["basis"],
                              scratch=out.get("scratch"), bubbles=self.bubbles)

    def _kernel_columns_total(self, sub=None):
        n = self.refined.m
        m = n // (self.sub if sub is None else sub)
        nd = 2 * n if self.biharmonic else n
        return nd + 2 * m + (2 * n if self.bubbles else 0)

    def _kernel_buffer(self, n_points, order, sub=None):
        buffers = {"basis": np.empty((N_COMPONENTS[order], n_points, self._kernel_columns_total(sub)))}
        if order == 0:
            buffers["scratch"] = value_scratch(n_points, self.refined.m)
        return buffers

    def basis_buffer(self, n_points, order):
        """Scratch arrays for the kernels and the corner functions (reuse them across chunks:
        fresh ones cost page faults)."""
        buffers = self._kernel_buffer(n_points, order)
        if self.corners is not None:
            buffers["corner"] = np.empty((N_COMPONENTS[order], n_points,
                                          self.corners.n_fixed + self.corners.n_modes))
            buffers["corner_scratch"] = self.corners.scratch(n_points)
        return buffers

    def floats_per_point(self, order):
        """Scratch floats per evaluated point (kernel buffers, corner functions and results)."""
        ncomp = N_COMPONENTS[order]
        kernel = ncomp * self._kernel_columns_total() + (5 * self.refined.m if order == 0 else 0)
        corner = 0 if self.corners is None else self.corners.floats_per_point(order)
        return kernel + corner + 2 * ncomp * self.cage.m

    # ------------------------------------------------------------------ point classification
    def refined_classification(self, code, index, t):
        """Map a classification against the user's cage to one against the refined cage.

        Returns
        -------
        code, index : (N,) arrays against the refined cage (points within the cage's
        tolerance of a virtual vertex become ``ON_VERTEX`` there)
        at_vertex : (N,) int
            Original vertex each point coincides with, -1 otherwise.
        """
        code = code.copy()
        rindex = np.full(len(code), -1, dtype=np.int64)
        at_vertex = np.full(len(code), -1, dtype=np.int64)
        on_v = np.flatnonzero(code == ON_VERTEX)
        rindex[on_v] = self.edge_first[index[on_v]]
        at_vertex[on_v] = index[on_v]
        on_e = np.flatnonzero(code == ON_EDGE)
        if on_e.size:
            edge, tt = index[on_e], t[on_e]
            first, last = self.edge_first[edge], self.edge_first[edge + 1]
            # sub-edge containing each point: last refined vertex with parameter <= t
            k = first.copy()
            for j in np.unique(edge):
                rows = np.flatnonzero(edge == j)
                params = self.tpar[self.edge_first[j]:self.edge_first[j + 1]]
                k[rows] = self.edge_first[j] + np.searchsorted(params, tt[rows], side="right") - 1
            start = self.tpar[k]
            end = np.where(k + 1 < last, self.tpar[np.minimum(k + 1, self.n - 1)], 1.0)
            lengths = self.cage.edge_lengths[edge]
            tol = self.cage.tolerance
            at_start = (tt - start) * lengths <= tol
            at_end = (end - tt) * lengths <= tol
            rindex[on_e] = k
            code[on_e[at_start | at_end]] = ON_VERTEX
            nxt = np.where(k + 1 < last, k + 1, self.edge_first[(edge + 1) % self.cage.m])
            rindex[on_e[at_end]] = nxt[at_end]
            # a point at the end of the last sub-edge is the next original vertex
            ends_edge = at_end & (k + 1 >= last)
            at_vertex[on_e[ends_edge]] = (edge[ends_edge] + 1) % self.cage.m
        rindex[code == INSIDE] = -1
        return code, rindex, at_vertex

    # ------------------------------------------------------------------ evaluation
    def _raw(self, points, code, index, at_vertex, order, buffer=None):
        """Coordinates per derivative component in the normalised frame.

        Returns lists over components of α (N, m) and β (N, m) (β None if harmonic).
        """
        out = self._basis(points, code, index, order, out=buffer)
        block = self.kernel_columns
        m = self.cage.m
        corner = None
        if self.corners is not None:
            if buffer is None:
                corner = self.corners.evaluate(points, order, at_vertex=at_vertex)
            else:
                corner = self.corners.evaluate(points, order, at_vertex=at_vertex,
                                               out=buffer["corner"], scratch=buffer["corner_scratch"])
        alphas, betas = [], []
        for comp in range(N_COMPONENTS[order]):
            combined = out[comp, :, block] @ self.K_kernel
            if corner is not None:
                combined += corner[comp] @ self.K_corner
            if self.biharmonic:
                alphas.append(combined[:, :m])
                betas.append(combined[:, m:])
            else:
                alphas.append(combined)
                betas.append(None)
        return alphas, betas

    def _recombine(self):
        """Lagrange recombination (module docstring), folded into ``K``."""
        m = self.cage.m
        verts = self.unit.vertices
        code = np.full(m, ON_VERTEX)
        alphas, betas = self._raw(verts, code, self.edge_first[:-1], np.arange(m), 0)
        self.T = alphas[0]
        self.P = betas[0] if self.biharmonic else np.zeros((m, m))
        self.T_inv = np.linalg.inv(self.T)
        if self.biharmonic:
            R = np.block([[self.T_inv, -self.T_inv @ self.P], [np.zeros((m, m)), np.eye(m)]])
        else:
            R = self.T_inv
        self.K_kernel = self.K_kernel @ R
        if self.K_corner is not None:
            self.K_corner = self.K_corner @ R

    def evaluate(self, points, code, index, t, order, buffer=None):
        """Coordinates and derivatives in the user's frame.

        Returns
        -------
        alpha : list of (N, m) per component (value; ∂x, ∂y; ∂xx, ∂xy, ∂yy)
        beta : same, or None for the harmonic system
        """
        rcode, rindex, at_vertex = self.refined_classification(code, index, t)
        if order and np.any(rcode == ON_VERTEX):
            raise vertex_derivatives_error(
                points, rcode == ON_VERTEX, "the virtual vertices of the refined cage",
                "evaluate derivatives at other boundary points", rows="chunk row",
                note="; the parameters are in scheme.system.virtual_vertex_parameters")
        unit_points = (points - self.shift) / self.scale
        alphas, betas = self._raw(unit_points, rcode, rindex, at_vertex, order, buffer)
        s = self.scale
        # derivative components scale with 1/s per derivative; β carries one length unit
        powers = _DERIVATIVE_POWERS[: N_COMPONENTS[order]]
        out_a = [a / s**p if p else a for a, p in zip(alphas, powers)]
        if not self.biharmonic:
            return out_a, None
        return out_a, [b * s ** (1 - p) for b, p in zip(betas, powers)]


class PaperSystem(BoundarySystem):
    r"""The paper's two-stage collocation (Sec. 4.3), with the least-squares refinements.

    Notation (K collocation points q on the refined cage, n refined vertices/edges; ``S``
    (K x n) interpolates vertex values piecewise-linearly to the q's)::

        Eq. (16) at the q's:  S l = Φ_H l + Ψ_H k        ->  k = A l,   A = pinv(Ψ_H)(S - Φ_H)
        Eq. (15) at the q's:  S f = Φ_H f + Ψ_H d + Φ_BH l + Ψ_BH k
                                                         ->  l = B f + C d,
                              M = Φ_BH + Ψ_BH A,  B = pinv(M)(S - Φ_H),  C = -pinv(M) Ψ_H
        Eq. (19):  α(x) = φ_H(x) + ζ(x) B,  β(x) = ψ_H(x) + ζ(x) C,  ζ(x) = φ_BH(x) + ψ_BH(x) A

    The collocation points are the refined vertices plus ``collocation`` equally spaced points
    inside every refined edge, solved in least squares (the paper's first refinement;
    collocating at the vertices only is unstable).  Virtual vertices (the second refinement,
    ``virtual_vertices_per_edge`` equally spaced on every edge) are solved for on the refined cage and
    collapsed: ``α = α_ref W``, ``β = β_ref E`` with ``W`` interpolating original vertex values
    to refined vertices and ``E`` copying per-edge constants to sub-edges.

    Kept for comparison: stage 1 lets (l, k) stop being a consistent pair, and nothing treats
    the vertex singularities, which makes this formulation inaccurate on ordinary cages
    (docs/bem_accuracy.md).

    Parameters
    ----------
    cage : Cage
    biharmonic : bool
    virtual_vertices_per_edge : int
        Exactly this many virtual vertices on every edge.
    collocation : int
        Collocation points inside each refined edge (besides its start vertex).
    """

    def __init__(self, cage: Cage, biharmonic: bool, *, virtual_vertices_per_edge: int,
                 collocation: int):
        super().__init__(cage, biharmonic)
        self.refinement = self.unit.refine(virtual_vertices_per_edge)
        sub = virtual_vertices_per_edge + 1
        m = cage.m
        self._set_refined(self.refinement.cage, np.arange(m + 1) * sub, np.tile(np.arange(sub) / sub, m), sub)
        rc = self.refined
        n = rc.m
        q = collocation
        ts = np.arange(1, q + 1) / (q + 1)
        pts = [rc.vertices] + [rc.vertices + t * rc.edges for t in ts]
        code = np.concatenate([np.full(n, ON_VERTEX)] + [np.full(n, ON_EDGE)] * q)
        index = np.tile(np.arange(n), q + 1)
        S = np.zeros(((q + 1) * n, n))
        rows = np.arange((q + 1) * n)
        tt = np.concatenate([np.zeros(n)] + [np.full(n, t) for t in ts])
        np.add.at(S, (rows, index), 1.0 - tt)
        np.add.at(S, (rows, (index + 1) % n), tt)
        values = self._basis(np.vstack(pts), code, index, 0, sub=1)[0]
        nd = 2 * n if biharmonic else n
        phiH, psiH = values[:, nd:nd + n], values[:, nd + n:]
        rhs = S - phiH
        self.A = lstsq(psiH, rhs)
        W = self.refinement.vertex_map
        E = self.refinement.edge_map
        eye, zero = np.eye(m), np.zeros((m, m))
        if biharmonic:
            phiB, psiB = values[:, :n], values[:, n:2 * n]
            M = phiB + psiB @ self.A
            # l = B f + C d, in original-cage data (one factorisation for both)
            Bmat, Cmat = np.hsplit(lstsq(M, np.hstack([rhs @ W, -(psiH @ E)])), 2)
            self._laplacian_ls = (Bmat, Cmat)
            # rows: [Φ_BH | Ψ_BH | Φ_H W | Ψ_H E] ; columns: [α | β]
            self.K_kernel = np.vstack([
                np.hstack([Bmat, Cmat]), np.hstack([self.A @ Bmat, self.A @ Cmat]),
                np.hstack([eye, zero]), np.hstack([zero, eye]),
            ])
        else:
            # rows: [Ψ_H | Φ_H W | Ψ_H E]
            self.K_kernel = np.vstack([np.asarray(self.A @ W), eye, zero])
        self.kernel_columns = slice(None)
        self._recombine()

    def laplacian_operator(self):
        """Matrices giving the BEM's Laplacian values at the refined vertices (paper's l).

        For vertex data f (m,) or (m, k) and inward normal derivatives d, in the user's units,
        ``l = LB @ f + LC @ d`` (n,) or (n, k) is Δ of the interpolant at the n refined
        vertices as represented by the BEM (the unknowns of Eq. 18, after the Lagrange
        recombination).  Used by the As-Harmonic-As-Possible energy Σ l² (paper Eq. 20).

        Returns
        -------
        LB, LC : (n, m) float
        """
        if not self.biharmonic:
            raise ValueError("the Laplacian operator exists only for the biharmonic system")
        Bmat, Cmat = self._laplacian_ls
        s = self.scale
        # normalised frame: l' = B T⁻¹ f + (C - B T⁻¹ P) d', with d' = s d and l = l' / s²
        LB = Bmat @ self.T_inv / s**2
        LC = (Cmat - Bmat @ self.T_inv @ self.P) / s
        return LB, LC


def lstsq(matrix, rhs, name: str = "collocation"):
    """Least-squares solve by column-pivoted QR (LAPACK gelsy).

    Raises ValueError if the matrix is numerically rank deficient: then the coordinates would
    not be unique, and a minimum-norm answer would hide it.
    """
    solution, _, rank, _ = sla.lstsq(matrix, np.asarray(rhs), lapack_driver="gelsy")
    if rank < matrix.shape[1]:
        raise ValueError(
            f"the BEM {name} matrix ({matrix.shape[0]} x {matrix.shape[1]}) is rank deficient "
            f"(numerical rank {rank}); use more collocation points or virtual vertices"
        )
    return solution


def stack_components(components, derivatives):
    """Arrange per-component lists into value, gradient (N, m, 2) and Hessian (N, m, 2, 2)."""
    value = components[0]
    grad = hess = None
    if derivatives >= 1:
        grad = np.stack(components[1:3], axis=-1)
    if derivatives >= 2:
        hxx, hxy, hyy = components[3:6]
        hess = np.stack([np.stack([hxx, hxy], -1), np.stack([hxy, hyy], -1)], -2)
    return value, grad, hess

