r"""The collocation system of the boundary element method (paper Sec. 4.3).

Notation (K collocation points q on the refined cage, n refined vertices/edges; matrices of
basis-function boundary limits ``Φ_H, Ψ_H, Φ_BH, Ψ_BH`` are K x n, ``S`` (K x n) interpolates
vertex values piecewise-linearly to the q's)::

    Eq. (16) at the q's:  S l = Φ_H l + Ψ_H k        ->  k = A l,   A = pinv(Ψ_H)(S - Φ_H)
    Eq. (15) at the q's:  S f = Φ_H f + Ψ_H d + Φ_BH l + Ψ_BH k
                                                     ->  l = B f + C d,
                          M = Φ_BH + Ψ_BH A,  B = pinv(M)(S - Φ_H),  C = -pinv(M) Ψ_H
    Eq. (19):  α(x) = φ_H(x) + ζ(x) B,  β(x) = ψ_H(x) + ζ(x) C,  ζ(x) = φ_BH(x) + ψ_BH(x) A

The collocation points are the refined vertices plus ``collocation`` equally spaced points
inside every refined edge, solved in least squares (the paper's first refinement).  Collocating
at the vertices only is unstable (piecewise-constant k collocated at its own break points).

Virtual vertices (the paper's second refinement) are solved for on the refined cage and
collapsed: ``α = α_ref W``, ``β = β_ref E`` with ``W`` interpolating original vertex values to
refined vertices and ``E`` copying per-edge constants to sub-edges.

Least squares does not meet the vertex equations exactly, so α_j(v_i) = δ_ij fails by ~1e-2.
We restore it by a recombination that keeps every exact property: with ``T = α(V)`` and
``P = β(V)`` the m x m matrices of the least-squares coordinates at the original vertices,

    α_L = α T⁻¹,     β_L = β - α_L P.

Because ``T 1 = 1`` and ``T V = V - P N`` (partition of unity and identity reproduction at the
vertices), ``α_L`` and ``β_L`` still satisfy Eqs. (5) and (6) exactly and are still biharmonic,
and now ``α_L(v_i) = e_i`` and ``β_L(v_i) = 0``.  Equivalently, the vertex data are adjusted
(by the small amount ``T⁻¹ - I``) so that the least-squares interpolant passes through them.

Everything is computed in a normalised frame: centroid at the origin, largest centroid-vertex
distance 1/2.  The discrete system is not exactly scale invariant (the logarithm in the kernels
adds terms proportional to log(scale) that least squares does not cancel), so a frame that
moves with the cage under every similarity makes the coordinates invariant under translation,
rotation, reflection and scale.  It also keeps the 2-D single-layer operator invertible: it is
singular for a boundary of logarithmic capacity 1, and here the capacity is at most 1/2.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..cage import INSIDE, ON_EDGE, ON_VERTEX, Cage
from .kernels import N_COMPONENTS, basis_functions, basis_values, value_scratch


class CollocationSystem:
    """Solved BEM system for one cage.

    Parameters
    ----------
    cage : Cage
        The user's cage (m vertices).
    virtual_vertices : int
        Virtual vertices inserted per original edge (k); the refined cage has n = m (k + 1).
    collocation : int
        Extra collocation points per refined edge (q); K = n (q + 1) collocation points.
    biharmonic : bool
        Solve the biharmonic system (α, β) or only the harmonic one (w_H = φ_H + ψ_H A).
    """

    def __init__(self, cage: Cage, virtual_vertices: int, collocation: int, biharmonic: bool):
        self.cage = cage
        self.biharmonic = biharmonic
        self.shift = cage.centroid
        self.scale = 2.0 * cage.radius
        unit = Cage((cage.vertices - self.shift) / self.scale)
        self.refinement = unit.refine(virtual_vertices)
        self.sub = virtual_vertices + 1
        rc = self.refinement.cage
        n = rc.m
        self._kernel_args = (
            rc.vertices,
            np.ascontiguousarray(rc.tangents),
            np.ascontiguousarray(rc.normals),
            np.ascontiguousarray(rc.edge_lengths),
            np.ascontiguousarray((2.0 * np.pi - _refined_angles(cage, self.sub)) / 2.0),
        )
        # collocation points: refined vertices, then q points inside each refined edge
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
        self.A = _lstsq(psiH, rhs)
        W = self.refinement.vertex_map
        E = self.refinement.edge_map
        m = cage.m
        if biharmonic:
            phiB, psiB = values[:, :n], values[:, n:2 * n]
            M = phiB + psiB @ self.A
            # l = B f + C d, in original-cage data (one factorisation for both)
            Bmat, Cmat = np.hsplit(_lstsq(M, np.hstack([rhs @ W, -(psiH @ E)])), 2)
            self._laplacian_ls = (Bmat, Cmat)
            # [Φ_BH | Ψ_BH] @ [D_α | D_β] = [ζ B | ζ C] with ζ = Φ_BH + Ψ_BH A
            d_alpha = np.vstack([Bmat, self.A @ Bmat])
            d_beta = np.vstack([Cmat, self.A @ Cmat])
        else:
            d_alpha = np.asarray(self.A @ W)  # Ψ_H @ D_α = ψ_H A W
            d_beta = None
        # Least-squares coordinates at the original vertices, then the Lagrange recombination
        # (module docstring), folded into one matrix K applied to [dense block | Φ_H W].
        self.K = self._combination(d_alpha, d_beta, np.eye(m), np.zeros((m, m)))
        vertex_alpha, vertex_beta = self._raw(unit.vertices, np.full(m, ON_VERTEX),
                                              np.arange(m) * self.sub, 0)
        self.T = vertex_alpha[0]
        self.P = vertex_beta[0] if biharmonic else np.zeros((m, m))
        self.T_inv = np.linalg.inv(self.T)
        self.K = self._combination(d_alpha, d_beta, self.T_inv, self.P)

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

    def _combination(self, d_alpha, d_beta, T_inv, P):
        """K with [dense | Φ_H W] @ K = [α_L | β_L - Ψ_H E] (biharmonic) or α_L (harmonic)."""
        a_block = np.vstack([d_alpha @ T_inv, T_inv])
        if d_beta is None:
            return a_block
        b_block = np.vstack([d_beta, np.zeros_like(T_inv)]) - a_block @ P
        return np.hstack([a_block, b_block])

    # ------------------------------------------------------------------
    def _basis(self, points, code, index, order, sub=None, out=None):
        sub = self.sub if sub is None else sub
        if out is None:
            out = self.basis_buffer(len(points), order, sub)
        args = (np.ascontiguousarray(points, dtype=float), code.astype(np.int64), index.astype(np.int64),
                *self._kernel_args)
        if order == 0:
            return basis_values(*args, self.biharmonic, sub, out["basis"], out["scratch"])
        return basis_functions(*args, order, self.biharmonic, sub, out["basis"])

    def basis_buffer(self, n_points, order, sub=None):
        """Scratch arrays for the kernels (reuse them across chunks: fresh ones cost page faults)."""
        n = self.refinement.cage.m
        m = n // (self.sub if sub is None else sub)
        nd = 2 * n if self.biharmonic else n
        buffers = {"basis": np.empty((N_COMPONENTS[order], n_points, nd + 2 * m))}
        if order == 0:
            buffers["scratch"] = value_scratch(n_points, n)
        return buffers

    def floats_per_point(self, order):
        """Scratch floats per evaluated point (kernel buffers and results)."""
        n, m = self.refinement.cage.m, self.cage.m
        nd = 2 * n if self.biharmonic else n
        ncomp = N_COMPONENTS[order]
        return ncomp * (nd + 2 * m) + (5 * n if order == 0 else 0) + 2 * ncomp * m

    def _raw(self, points, code, index, order, buffer=None):
        """Coordinates per derivative component in the normalised frame, through ``self.K``.

        Returns lists over components of α (N, m) and β (N, m) (β None if harmonic).
        """
        out = self._basis(points, code, index, order, out=buffer)
        m = self.cage.m
        nd = out.shape[2] - 2 * m
        alphas, betas = [], []
        for comp in range(N_COMPONENTS[order]):
            combined = out[comp, :, :nd + m] @ self.K
            if self.biharmonic:
                alphas.append(combined[:, :m])
                betas.append(combined[:, m:] + out[comp, :, nd + m:])
            else:
                alphas.append(combined)
                betas.append(None)
        return alphas, betas

    def refined_classification(self, code, index, t):
        """Map a classification against the user's cage to one against the refined cage."""
        code = code.copy()
        rindex = index.copy()
        s = self.sub
        on_v = code == ON_VERTEX
        rindex[on_v] = index[on_v] * s
        on_e = np.flatnonzero(code == ON_EDGE)
        if on_e.size:
            u = t[on_e] * s
            sub = np.clip(np.floor(u).astype(np.int64), 0, s - 1)
            frac = u - sub
            lengths = self.cage.edge_lengths[index[on_e]] / s
            tol = self.cage.tolerance
            rindex[on_e] = index[on_e] * s + sub
            at_start = frac * lengths <= tol
            at_end = (1.0 - frac) * lengths <= tol
            code[on_e[at_start | at_end]] = ON_VERTEX
            rindex[on_e[at_end]] = (index[on_e[at_end]] * s + sub[at_end] + 1) % (self.cage.m * s)
        rindex[code == INSIDE] = -1
        return code, rindex

    def evaluate(self, points, code, index, t, order, buffer=None):
        """Coordinates and derivatives in the user's frame.

        Returns
        -------
        alpha : list of (N, m) per component (value; ∂x, ∂y; ∂xx, ∂xy, ∂yy)
        beta : same, or None for the harmonic system
        """
        rcode, rindex = self.refined_classification(code, index, t)
        if order and np.any(rcode == ON_VERTEX):
            rows = np.flatnonzero(rcode == ON_VERTEX)
            raise ValueError(
                f"derivatives are not defined at the virtual vertices of the refined cage (edge "
                f"parameters j/{self.sub}, their limits depend on the direction of approach); "
                f"{len(rows)} point(s) lie on one (first: chunk row {int(rows[0])}, "
                f"{points[rows[0]].tolist()}); evaluate derivatives at other boundary points"
            )
        unit_points = (points - self.shift) / self.scale
        alphas, betas = self._raw(unit_points, rcode, rindex, order, buffer)
        s = self.scale
        # derivative components scale with 1/s per derivative; β carries one length unit
        powers = [0, 1, 1, 2, 2, 2][: N_COMPONENTS[order]]
        out_a = [a / s**p if p else a for a, p in zip(alphas, powers)]
        if not self.biharmonic:
            return out_a, None
        return out_a, [b * s ** (1 - p) for b, p in zip(betas, powers)]


def _refined_angles(cage: Cage, sub: int) -> np.ndarray:
    """Interior angles at the refined vertices: original angles, π at virtual vertices."""
    angles = np.full(cage.m * sub, np.pi)
    angles[::sub] = cage.interior_angles
    return angles


def _lstsq(matrix, rhs):
    """Least-squares solve by column-pivoted QR (LAPACK gelsy).

    Raises ValueError if the collocation matrix is numerically rank deficient: then the
    coordinates would not be unique, and a minimum-norm answer would hide it.
    """
    solution, _, rank, _ = sla.lstsq(matrix, np.asarray(rhs), lapack_driver="gelsy")
    if rank < matrix.shape[1]:
        raise ValueError(
            f"the BEM collocation matrix ({matrix.shape[0]} x {matrix.shape[1]}) is rank deficient "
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
