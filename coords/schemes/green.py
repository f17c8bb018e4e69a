r"""Green coordinates (Lipman, Levin and Cohen-Or 2008) and the equivalent Cauchy coordinates.

With the harmonic fundamental solution ``G(x, y) = -(1/2π) log(|x - y| / ρ)``, the inward unit
normal ``n_k`` of edge k and the boundary hat function ``ℓ_i`` of vertex i (Lipman et al. 2008;
paper Sec. 2.1)::

    α_i(x) = φ_i(x) = ∫_{e_{i-1} ∪ e_i} ℓ_i(y) ∂G(x, y)/∂n_y ds_y                   (1)
    β_k(x) = ψ_k(x) = -∫_{e_k} G(x, y) ds_y                                          (2)

These are the harmonic parts ``φ_H``, ``ψ_H`` of the BEM basis (paper Appendix A), evaluated
here by the closed forms of :mod:`coords.bem.kernels`.  Green's third identity for harmonic u,
``u(x) = ∮ u ∂G/∂n - G ∂u/∂n ds``, applied to u = 1 and u = x gives partition of unity and
linear precision, ``Σ α_i = 1`` and ``Σ α_i v_i + Σ β_k n_k = x`` (paper Eqs. 5-6), exactly.
The coordinates are harmonic but do not interpolate: on the boundary α is not the hat
function and β does not vanish (hence ``lagrange = edge_interpolating = False``).

Length unit.  ``G`` is defined up to an additive constant; ρ = 2 · ``cage.radius`` (the frame of
the BEM system) makes β similarity covariant (it scales with the cage).  Another ρ adds
``c_k log(ρ/ρ')/2π`` to β_k (``c_k`` the edge length), which cancels in linear precision and
in the Green map below because ``Σ_k c_k n_k = 0`` for a closed polygon.

Green map.  For a target cage with vertices ``w_i`` and edges ``e'_k = w_{k+1} - w_k``, the
Green-coordinates deformation is (Lipman et al. 2008, in 2-D)::

    f(x) = Σ_i α_i(x) w_i + Σ_k β_k(x) s_k n'_k,     s_k = |e'_k| / |e_k|             (3)

with ``n'_k`` the target edge turned the same way as the source normal (``n'_k = R e'_k/|e'_k|``
where ``n_k = R e_k/|e_k|``; the inward normal of the target if it keeps the orientation).
:func:`deformation_data` returns the vertex and edge data ``(w, s n')`` of (3) for
``Coordinates.interpolate``; :meth:`GreenCoordinates.deform` evaluates the map.  In complex
notation (3) is the Cauchy-coordinates map ``f(z) = Σ_j C_j(z) w_j`` with (paper Sec. 5.2)
``C_j = α_j + σ i (β_{j-1}/c_{j-1} - β_j/c_j)`` (σ = +1 for counter-clockwise cages, -1 for
clockwise ones), and :func:`cauchy_coordinates` evaluates the closed form of ``C_j`` (Weber,
Sorkine, Lipman and Gotsman 2009; stated in its docstring) independently.

Boundary values are the exact inner limits (the double layer jumps across the boundary): on an
open edge its subtended angle is π, at vertex k the two adjacent angles sum to ``2π - θ_k``
(θ_k the interior angle), and ``x log x → 0``.  Derivatives (first and second) are analytic and
are the inner limits on open edges; at vertices they are undefined.
"""

from __future__ import annotations

import math

import numpy as np

from .._validate import points_array
from ..bem.kernels import KernelGeometry, evaluate_basis
from ..bem.system import stack_components
from ..cage import ON_EDGE, ON_VERTEX, OUTSIDE, as_cage
from ..deform import target_vertices, turned_target_edges
from ..geometry import N_COMPONENTS, outside_points_error
from ..scheme import Scheme, register


@register
class GreenCoordinates(Scheme):
    r"""Green coordinates: α_i = φ_i (Eq. 1), β_k = ψ_k (Eq. 2) of the module docstring.

    Promises: harmonic, partition of unity and linear precision exactly (Eqs. 5-6 of the
    paper), both orientations; not interpolating (``lagrange=False``), not non-negative.
    ``tolerance`` = 1e-13: measured worst 2.8e-14 for Σα = 1 and linear precision over the
    built-in cages and 300 random simple polygons (interior points, points 1e-12 from the
    edges, edges and vertices).  ``derivatives=1, 2`` are analytic (closed forms of
    :mod:`coords.bem.kernels`), checked against finite differences; on open edges they are
    the exact inner limits.  The Green map of a target cage is :meth:`deform` (module
    docstring Eq. 3).

    Examples
    --------
    Green maps reproduce similarities (here a rotation by 90°, scale 2 and a shift); other
    targets are matched only approximately (the map is conformal, it does not interpolate):

    >>> import numpy as np, coords
    >>> square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    >>> green = coords.make("green", square)
    >>> target = 2.0 * square @ np.array([[0.0, 1.0], [-1.0, 0.0]]) + [3.0, 0.0]
    >>> green.deform([[0.5, 0.25]], target).round(12)
    array([[2.5, 1. ]])
    """

    name = "green"
    hermite = True  # has β (the single layer ψ_k); β does not interpolate normal derivatives
    lagrange = False
    edge_interpolating = False
    linear_precision = True
    nonnegative = False
    max_derivative = 2
    smooth = True
    tolerance = 1e-13
    options = {}

    def _precompute(self):
        cage = self.cage
        # the BEM frame: centroid at the origin, unit of length ρ = 2 radius (module docstring)
        self._shift = np.asarray(cage.centroid, dtype=float)
        self._scale = 2.0 * float(cage.radius)
        # the cage in that frame; inner limit of each angle adjacent to vertex k: (2π - θ_k) / 2
        self._geometry = KernelGeometry.of(
            verts=(cage.vertices - self._shift) / self._scale, tangents=cage.tangents,
            normals=cage.normals, lengths=cage.edge_lengths / self._scale,
            half_ext=(2.0 * np.pi - cage.interior_angles) / 2.0)

    def _floats_per_point(self, derivatives):
        m = self.cage.m
        ncomp = N_COMPONENTS[derivatives]
        return ncomp * 3 * m + (5 * m if derivatives == 0 else 0) + 2 * ncomp * m

    def _evaluate(self, points, code, index, t, derivatives):
        m, n = self.cage.m, len(points)
        unit = np.ascontiguousarray((points - self._shift) / self._scale)
        # column blocks of the kernels' output with one sub-edge per edge: [ψ | φ | ψ]
        out = evaluate_basis(unit, code.astype(np.int64), index.astype(np.int64), self._geometry,
                             order=derivatives, biharmonic=False, sub=1,
                             out=np.empty((N_COMPONENTS[derivatives], n, 3 * m)))
        s = self._scale
        alpha, grad_alpha, hess_alpha = stack_components(out[:, :, m:2 * m], derivatives)  # φ
        beta, grad_beta, hess_beta = stack_components(out[:, :, 2 * m:], derivatives)  # ψ
        # back to the user's frame: each derivative brings 1/s; β carries one unit of length
        result = {"alpha": alpha.copy(), "beta": beta * s}
        if derivatives >= 1:
            result["grad_alpha"] = grad_alpha / s
            result["grad_beta"] = grad_beta
        if derivatives >= 2:
            result["hess_alpha"] = hess_alpha / (s * s)
            result["hess_beta"] = hess_beta / s
        return result

    def deform(self, points, target) -> np.ndarray:
        """The Green-coordinates map of Eq. (3) at ``points``.

        Parameters
        ----------
        points : (N, 2) array_like
            Points inside or on the (source) cage.
        target : (m, 2) array_like
            Target cage vertices ``w_i``, in the order of the source vertices.

        Returns
        -------
        (N, 2) float
            ``f(x) = Σ α_i(x) w_i + Σ β_k(x) s_k n'_k``.
        """
        f, d = deformation_data(self.cage, target)
        return self(points).interpolate(f, d)


def deformation_data(cage, target) -> tuple[np.ndarray, np.ndarray]:
    """Vertex and edge data of the Green map, Eq. (3): ``f_i = w_i`` and ``d_k = s_k n'_k``.

    Parameters
    ----------
    cage : Cage or (m, 2) array_like
        The source cage.
    target : (m, 2) array_like
        Target vertices ``w_i`` (any polygon, it need not be simple).

    Returns
    -------
    f : (m, 2) float
        The target vertices.
    d : (m, 2) float
        ``s_k n'_k = σ rot90(e'_k) / |e_k|`` with ``rot90(x, y) = (-y, x)`` and σ = +1 for a
        counter-clockwise source cage, -1 for a clockwise one (the source normals are
        ``σ rot90(e_k)/|e_k|``).  Use as ``coords(points).interpolate(f, d)``.
    """
    cage = as_cage(cage)
    w = target_vertices(cage, target)
    return w.copy(), turned_target_edges(cage, w) / cage.edge_lengths[:, None]


def cauchy_coordinates(cage, points) -> np.ndarray:
    r"""Cauchy coordinates ``C_j(z)`` (Weber et al. 2009), the complex form of Green coordinates.

    With ``B_j = z_j - z``, ``A_j = z_j - z_{j-1}`` (the closed form of the Cauchy integral of
    the piecewise-linear boundary hat functions, Weber et al. 2009)::

        C_j(z) = σ/(2πi) [ (B_{j+1}/A_{j+1}) log(B_{j+1}/B_j) - (B_{j-1}/A_j) log(B_j/B_{j-1}) ]

    where ``log(B_{j+1}/B_j) = log(r_{j+1}/r_j) + i θ_j`` with θ_j the signed angle subtended by
    edge j, and σ = ±1 for counter-clockwise / clockwise cages (the contour integral runs
    counter-clockwise).  ``Σ_j C_j = 1``, ``Σ_j C_j z_j = z`` and ``Σ_j C_j w_j`` is the Green
    map of Eq. (3) for target vertices w.  On the boundary the values are the inner limits, as
    for :class:`GreenCoordinates`.

    Parameters
    ----------
    cage : Cage or (m, 2) array_like
    points : (N, 2) array_like
        Points inside or on the cage.

    Returns
    -------
    (N, m) complex

    Raises
    ------
    ValueError
        If a point lies outside the cage.
    """
    cage = as_cage(cage)
    p = points_array(points, "points")
    code, index, _ = cage.classify(p)
    if np.any(code == OUTSIDE):
        raise outside_points_error(p, code == OUTSIDE,
                                   "Cauchy coordinates are evaluated inside or on the cage")
    v = cage.vertices
    zv = v[:, 0] + 1j * v[:, 1]
    z = p[:, 0] + 1j * p[:, 1]
    on_vertex = code == ON_VERTEX
    z[on_vertex] = zv[index[on_vertex]]  # snap, so that B_k = 0 there exactly
    B = zv[None, :] - z[:, None]  # (N, m)
    Bn = np.roll(B, -1, axis=1)  # B_{j+1}
    r = np.abs(B)
    sigma = 1.0 if cage.is_ccw else -1.0
    theta = np.arctan2((np.conj(B) * Bn).imag, (np.conj(B) * Bn).real)  # signed angle of edge j
    rows = np.flatnonzero(code == ON_EDGE)
    theta[rows, index[rows]] = sigma * math.pi  # inner limit on the open edge
    rows = np.flatnonzero(on_vertex)
    half = (2.0 * math.pi - cage.interior_angles) / 2.0
    k = index[rows]
    theta[rows, k] = sigma * half[k]
    theta[rows, (k - 1) % cage.m] = sigma * half[k]
    with np.errstate(divide="ignore"):
        logr = np.log(r)
    logr[rows, k] = 0.0  # its coefficient vanishes at the vertex: x log x -> 0
    lam = np.roll(logr, -1, axis=1) - logr + 1j * theta  # log(B_{j+1}/B_j), (N, m)
    edges = np.roll(zv, -1) - zv  # A_{j+1} = z_{j+1} - z_j is edge j
    term = Bn / edges[None, :] * lam  # (B_{j+1}/A_{j+1}) log(B_{j+1}/B_j)
    prev = B / edges[None, :] * lam  # (B_j/A_{j+1}) log(B_{j+1}/B_j), used for C_{j+1}
    return sigma / (2j * math.pi) * (term - np.roll(prev, 1, axis=1))
