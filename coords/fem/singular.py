r"""The vertex singularities of biharmonic coordinates, subtracted before the FEM solve.

Why
---
The data of a single biharmonic coordinate (the hat function j as values for α_j, the indicator
of edge j as inward normal derivative for β_j) are incompatible at every cage vertex: the two
edges prescribe two slopes and two normal derivatives that no gradient matches.  In the local
frame of vertex i (origin v_i, X along its outgoing edge i, Y along that edge's inward normal,
polar angle φ ∈ [0, θ_i] from edge i toward the interior, so edge i - 1 lies on the ray φ = θ_i)
the solution is, near v_i,

    u = a + bX + cY + c₁ Xφ + c₂ Yφ + (clamped wedge modes r^(1+λ) F(φ)),

with (b, c, c₁, c₂) from the 4 x 4 system of the two edges' slopes and normal derivatives
(:func:`coords.singular.vertex_singular_coefficients`; the BEM's σ uses the same system and
the same functions, :class:`coords.singular.CornerFunctions`, which evaluates σ here too;
docs/bem_accuracy.md, "What was wrong with the paper's recipe", cause 2).  ``Xφ`` and ``Yφ`` are biharmonic (``Δ(Xφ) = 2∂φ/∂X`` is harmonic), with linear
traces and constant normal derivatives on both rays, and Hessians ~1/r: the coordinates are
not in H², so finite elements converge to them slowly.  With

    σ = Σ_i c₁ᵢ Xφᵢ + c₂ᵢ Yφᵢ

subtracted, the remainder ``ū = u - σ`` is biharmonic with data ``f - σ`` and ``d - ∂σ/∂n``,
compatible at every subtracted vertex, and the FEM approximates it at its full rate there (the
genuine reflex-corner modes still need a graded mesh).  φ is the continuous angle of
:func:`coords.singular.branch_cuts` (cuts through the exterior), so σ is continuous in the cage.
σ is zero for linear data (c₁ = c₂ = 0), so the partition of unity and linear precision stay
exact to rounding.

Sharp vertices are not subtracted
---------------------------------
c₁, c₂ grow like 1/θ² at small angles (the 4 x 4 determinant is θ² - sin²θ ≈ θ⁴/3): the
largest entry of the inverse system is 1.1 at 90°, 4.3 at 60°, 11 at 45°, 40 at 30°, 5200 at 6°.
Inside a thin wedge ``Xφ`` is nearly linear and the large multiples cancel against the linear
part of u, but not in the rest of the cage, where the remainder must then carry ``-σ``, large
and with large derivatives.  Measured with ``python -m experiments.singular_convergence --cages
rand4_10 rand2_20 --singular subtract --levels 1 2 --min-angle A`` (max difference between
levels 1 and 2 at >= 2% of the diameter, default grading; Morley / mixed), on a random 10-gon
with 6° and 14° vertices: 1.9e-2 / 0.29 with every vertex subtracted (A = 0), 7.5e-4 / 9.1e-4
with A = 60, 7.5e-4 / 8.7e-4 with A = 90 (unsubtracted 7.4e-4 / 8.7e-4); on a random 20-gon
with 20°, 56° and 58° vertices: 5.5e-3 / 3.0e-2 (A = 0), 8.7e-4 / 2.4e-3 (A = 45), 8.7e-4 /
1.5e-3 with A = 60 and with A = 90 (unsubtracted 8.6e-4 / 1.4e-3).  So only vertices with an
interior angle of at least :data:`coords.singular.policy.FEM_SIGMA_MIN_ANGLE` are subtracted; the others keep their singular
part in the FEM solution and rely on the mesh grading.  The BEM uses its own, measured, rule
(:mod:`coords.singular.policy` has both and why they differ).  σ is subtracted
globally, not cut off (``χ(r) σ_i`` with a smooth χ on a disk of half the shorter adjacent edge,
and the load ``-Δ²(χ σ_i)`` on the FEM): the cut-off is no better than no subtraction (Morley,
unit square, graded, levels 1 to 2: 9.1e-5 against 6.7e-5 unsubtracted and 1.5e-5 with the
global σ; a one-off measurement, no command in the repository), because the remainder then
carries the steep ``(1 - χ) σ_i`` near the rim.
"""

from __future__ import annotations

import numpy as np

from ..cage import Cage
from ..geometry import N_COMPONENTS
from ..singular import CornerFunctions, coordinate_data, fem_sigma_vertices, vertex_singular_coefficients

#: Gauss-Legendre nodes per boundary mesh edge for the mixed method's weak Neumann term.
NEUMANN_NODES = 3


class VertexSingularities:
    """The singular parts ``σ`` of the 2m biharmonic coordinates of a cage (module docstring).

    Columns are α_0 ... α_{m-1}, β_0 ... β_{m-1} of ``cage``, in its frame and units (β for a
    unit inward normal derivative in that frame).

    Parameters
    ----------
    cage : Cage
        The cage in the frame of the mesh (the FEM schemes' unit-diameter frame).
    min_angle : float, optional
        Vertices with a smaller interior angle (degrees) are left out; default
        :data:`coords.singular.policy.FEM_SIGMA_MIN_ANGLE` (read at call time).

    Attributes
    ----------
    vertices : (s,) int
        The subtracted vertices.
    coefficients : (s, 2, 2m) float
        c₁, c₂ of each of them for every column
        (:func:`coords.singular.vertex_singular_coefficients`).
    k : int
        Number of columns, 2m.

    Raises
    ------
    RuntimeError
        From :func:`coords.singular.branch_cuts` if a branch cut cannot be routed through the
        exterior (a cage that nearly touches itself).
    """

    def __init__(self, cage: Cage, min_angle: float | None = None):
        self.cage = cage
        theta = cage.interior_angles
        self.vertices = fem_sigma_vertices(theta, min_angle)
        coefficients = vertex_singular_coefficients(theta, *coordinate_data(cage))
        self.coefficients = coefficients[self.vertices]
        self.k = coefficients.shape[2]
        # (2s, 2m): rows 2j, 2j + 1 = c₁, c₂ of subtracted vertex j, the fixed columns' order
        self._matrix = self.coefficients.reshape(-1, self.k)
        # Xφ, Yφ of the subtracted vertices only (no modes); no cuts are routed without them
        subtracted = np.zeros(cage.m, dtype=bool)
        subtracted[self.vertices] = True
        self._functions = (CornerFunctions(cage, True, lambda_max=0.0, sigma_weight=lambda _: subtracted * 1.0)
                           if self.vertices.size else None)

    def floats_per_point(self, derivatives: int) -> int:
        """Scratch floats :meth:`evaluate` needs per point."""
        ncomp = N_COMPONENTS[derivatives]
        functions = 0 if self._functions is None else self._functions.floats_per_point(derivatives)
        return functions + 2 * ncomp * self.k

    def evaluate(self, points, derivatives: int = 0):
        """σ and its derivatives at points (in the frame of the cage).

        Parameters
        ----------
        points : (N, 2) float
            Inside the cage or on its boundary.
        derivatives : {0, 1, 2}

        Returns
        -------
        values : (N, 2m) float
            At a cage vertex, that vertex's own Xφ, Yφ take their limit 0.
        gradients : (N, 2m, 2) float, or None for ``derivatives=0``
        hessians : (N, 2m, 2, 2) float, or None for ``derivatives < 2``
            Not defined at the subtracted cage vertices (zero there).
        """
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        ncomp = N_COMPONENTS[derivatives]
        if self._functions is None:
            out = np.zeros((ncomp, len(points), self.k))
        else:
            # Xφ, Yφ of every subtracted vertex, global axes (ncomp, N, 2s), zero at their vertex
            out = self._functions.evaluate(points, derivatives) @ self._matrix  # (ncomp, N, 2m)
        values = out[0]
        grads = np.stack([out[1], out[2]], -1) if derivatives >= 1 else None
        hess = None
        if derivatives >= 2:
            hess = np.stack([np.stack([out[3], out[4]], -1), np.stack([out[4], out[5]], -1)], -2)
        return values, grads, hess

    def normal_derivatives(self, points, edges) -> np.ndarray:
        """(N, 2m) inward normal derivative ∂σ/∂n of every column at points (N, 2) on the cage
        edges ``edges`` (N,), not at cage vertices."""
        _, grads, _ = self.evaluate(points, 1)
        return np.einsum("nkd,nd->nk", grads, self.cage.normals[np.asarray(edges)])


# ---------------------------------------------------------------------- remainder data on a mesh
def remainder_boundary_values(singularities: VertexSingularities, mesh) -> np.ndarray:
    """(nb, 2m) values of the remainders at ``mesh.boundary``: hats - σ (α), -σ (β)."""
    m = mesh.cage.m
    values = np.hstack([mesh.boundary_hats, np.zeros((len(mesh.boundary), m))])
    return values - singularities.evaluate(mesh.vertices[mesh.boundary])[0]


def remainder_normal_derivatives(singularities: VertexSingularities, points, edges) -> np.ndarray:
    """(N, 2m) inward normal derivatives of the remainders, ``d - ∂σ/∂n``, at points (N, 2) on
    the cage edges ``edges`` (N,)."""
    m = singularities.cage.m
    d = np.zeros((len(edges), 2 * m))
    d[np.arange(len(edges)), m + np.asarray(edges)] = 1.0
    return d - singularities.normal_derivatives(points, edges)


def p1_neumann_loads(singularities: VertexSingularities, mesh) -> np.ndarray:
    """(n, 2m) ``N_i = ∫_∂ g2 φ_i ds`` of the remainders, ``g2 = ∂ū/∂n_out = -(d - ∂σ/∂n_in)``,
    for the P1 hat functions φ_i: Gauss-Legendre (:data:`NEUMANN_NODES`) per boundary mesh edge."""
    a, b = mesh.vertices[mesh.segments[:, 0]], mesh.vertices[mesh.segments[:, 1]]
    lengths = np.linalg.norm(b - a, axis=1)
    x, w = np.polynomial.legendre.leggauss(NEUMANN_NODES)
    s, w = 0.5 * (x + 1.0), 0.5 * w
    points = (a[:, None] + s[None, :, None] * (b - a)[:, None]).reshape(-1, 2)
    edges = np.repeat(mesh.segment_edges, len(s))
    g2 = -remainder_normal_derivatives(singularities, points, edges).reshape(len(a), len(s), -1)
    out = np.zeros((mesh.n, g2.shape[2]))
    np.add.at(out, mesh.segments[:, 0], np.einsum("q,sqk->sk", w * (1.0 - s), g2) * lengths[:, None])
    np.add.at(out, mesh.segments[:, 1], np.einsum("q,sqk->sk", w * s, g2) * lengths[:, None])
    return out
