r"""Holomorphic point-to-point deformation with Cauchy coordinates ("VHM" in the paper's Fig. 1
and Fig. 7; Weber, Ben-Chen, Gotsman 2009, "Complex barycentric coordinates with applications
to planar shape deformation", Sec. 5).

The map is the Cauchy integral of a piecewise-linear boundary density with complex values c_j
at the cage vertices, ``f(z) = Σ_j C_j(z) c_j`` (:func:`coords.schemes.green.cauchy_coordinates`):
holomorphic, hence conformal, inside the cage, but not interpolating the c_j on the boundary.
The c_j minimise the smoothness energy ``∫_∂Ω |f''(z)|² ds`` (sampled like the thickness
energy: uniformly along the edges) subject to ``f(p_i) = q_i``.  For a piecewise-linear
density g, integrating the Cauchy formula by parts twice gives the closed form

    f''(z) = σ/(2πi) Σ_j δ_j [1/(w_j - z) - 1/(w_{j+1} - z)],   δ_j = (c_{j+1} - c_j)/(w_{j+1} - w_j),

(σ = ±1 for counter-clockwise / clockwise cages), continuous up to the open edges, so the
energy is a Hermitian quadratic form in c and the solve is one equality-constrained linear
least-squares problem.  Affine densities (c = a w + b) have zero energy; with fewer than two
control points they are fixed by a tiny Tikhonov term pulling c toward the source vertices.
"""

from __future__ import annotations

import numpy as np

from ..schemes.green import cauchy_coordinates
from .base import Deformer, register
from .thickness import SAMPLES, _uniform_samples, sample_count

#: Tikhonov weight toward the source cage, relative to the energy matrix's mean diagonal.
DAMPING = 1e-10


def second_derivative_matrix(cage, points) -> np.ndarray:
    """(N, m) complex: row n holds the coefficients of c in f''(z_n) (module docstring);
    ``points`` inside or on the open edges."""
    w = cage.vertices[:, 0] + 1j * cage.vertices[:, 1]
    z = points[:, 0] + 1j * points[:, 1]
    wn = np.roll(w, -1)
    per_edge = (1.0 / (w[None] - z[:, None]) - 1.0 / (wn[None] - z[:, None])) / (wn - w)[None]
    sigma = 1.0 if cage.is_ccw else -1.0
    # c_i enters δ_{i-1} with + and δ_i with -
    return sigma * (np.roll(per_edge, 1, axis=1) - per_edge) / (2j * np.pi)


@register
class VariationalHolomorphic(Deformer):
    """Cauchy-coordinate point-to-point deformation (module docstring).

    Other Parameters
    ----------------
    samples : int, default :data:`~coords.p2p.thickness.SAMPLES_PER_EDGE` × m
        Boundary samples of the energy, at least one per cage edge.

    Notes
    -----
    ``energy`` is ``Σ_k w_k |f''(x_k)|²``; ``target_vertices`` are the density values c_j (the
    "cage" of a Cauchy map, which the map does not interpolate); ``d`` is None.
    """

    name = "vhm"
    cage_based = True
    options = {
        "samples": SAMPLES,
    }

    def _precompute(self, samples):
        cage = self.cage
        total = sample_count(cage, samples)
        points, _, weights = _uniform_samples(cage, total)
        P = second_derivative_matrix(cage, points) * np.sqrt(weights)[:, None]
        Q = cauchy_coordinates(cage, self.control_points)
        H = P.conj().T @ P
        mu = DAMPING * np.real(np.trace(H)) / cage.m
        b = len(Q)
        self._kkt = np.block([[H + mu * np.eye(cage.m), Q.conj().T], [Q, np.zeros((b, b))]])
        self._kkt_inverse = np.linalg.inv(self._kkt)  # small (m + b); reused at every drag step
        self._mu = mu
        self._P, self._Q = P, Q
        self._source = cage.vertices[:, 0] + 1j * cage.vertices[:, 1]

    def _solve(self, targets, warm_start):
        m = self.cage.m
        q = targets[:, 0] + 1j * targets[:, 1]
        rhs = np.concatenate([self._mu * self._source, q])
        c = (self._kkt_inverse @ rhs)[:m]
        residual = np.abs(self._Q @ c - q).max()
        energy = float(np.sum(np.abs(self._P @ c) ** 2))
        return {
            "residual": float(residual), "energy": energy, "iterations": 1, "converged": True,
            "_mapper": lambda points, c=c.copy(): self._complex_map(points, c),
            "target_vertices": np.column_stack([c.real, c.imag]),
        }

    def _complex_map(self, points, c):
        z = self._last_evaluation(points, lambda p: cauchy_coordinates(self.cage, p)) @ c
        return np.column_stack([z.real, z.imag])
