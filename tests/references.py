"""Independent reference solutions of each registered scheme's problem (test helpers).

Every function here solves the problem a scheme claims to solve by a *different method* than
the scheme's own, so that a scheme which keeps all the generic invariants (partition of unity,
linear precision, Lagrange, similarity) but has wrong values cannot agree with it:

* :func:`plate_reference` -- clamped plate (paper Sec. 4, Eqs. 5-7) by the Morley element,
  ``coords.compare.reference.clamped_plate_reference`` (with its own two-level error estimate);
* :func:`harmonic_p2_reference` -- harmonic coordinates by graded P2 elements,
  ``coords.compare.reference.harmonic_reference``;
* :func:`green_quadrature` -- Green coordinates (Lipman et al. 2008) by adaptive quadrature
  (``scipy.integrate.quad_vec``) of their boundary integrals;
* :func:`hermite_mean_value_by_directions` -- Hermite mean value interpolation (Dyken and
  Floater 2009) by Gauss-Legendre quadrature of its defining integral over the directions θ,
  with the ray crossings found explicitly (the scheme integrates along the edges instead);
* :func:`bbw_by_bounded_least_squares` -- bounded biharmonic weights (Jacobson et al. 2011)
  as a bound-constrained least-squares problem ``|M^(-1/2) L w|²`` solved by the
  Stark-Parker BVLS algorithm of ``scipy.optimize.lsq_linear`` (libigl runs its own active set
  on the quadratic program ``wᵀ L M⁻¹ L w``);
* :func:`wang_point_handles` -- libigl's ``biharmonic_coordinates`` (Wang et al. 2015, with
  libigl's Crouzeix-Raviart correction) assembled here from the mesh and solved by
  ``scipy.sparse.linalg.spsolve`` (libigl uses ``min_quad_with_fixed``).

Results are cached per (cage, points) because every scheme of a family is checked against the
same reference on the same hypothesis examples.
"""

from __future__ import annotations

import igl
import numpy as np
import scipy.sparse as sp
from scipy.integrate import quad_vec
from scipy.optimize import lsq_linear
from scipy.sparse.linalg import spsolve

import coords
from coords.compare.reference import clamped_plate_reference, harmonic_reference

#: Refinement level of the finite-element references here: level 0 (area / 2000, graded) keeps
#: the whole file within its time budget; its error estimate is checked by every comparison.
REFERENCE_LEVEL = 0


def _key(cage: coords.Cage, points: np.ndarray) -> tuple:
    return (cage.vertices.tobytes(), np.ascontiguousarray(points).tobytes())


_CACHE: dict = {}


def cached(kind: str, cage: coords.Cage, points: np.ndarray, compute):
    """``compute(cage, points)``, memoised per (kind, cage, points)."""
    key = (kind,) + _key(cage, points)
    if key not in _CACHE:
        _CACHE[key] = compute(cage, points)
    return _CACHE[key]


# --------------------------------------------------------------------------- finite elements
def plate_reference(cage: coords.Cage, points: np.ndarray):
    """``coords.compare.reference.Reference`` of the clamped plate (Morley element, σ subtracted)."""
    return cached("plate", cage, points,
                  lambda c, p: clamped_plate_reference(c, p, level=REFERENCE_LEVEL))


def harmonic_p2_reference(cage: coords.Cage, points: np.ndarray):
    """``coords.compare.reference.Reference`` of the harmonic coordinates (graded P2)."""
    return cached("p2", cage, points, lambda c, p: harmonic_reference(c, p, level=REFERENCE_LEVEL))


def scheme_values(name: str, cage: coords.Cage, points: np.ndarray):
    """(alpha, beta or None) of the registered scheme ``name`` at its defaults, cached."""
    def compute(c, p):
        res = coords.make(name, c)(p)
        return np.array(res.alpha), None if res.beta is None else np.array(res.beta)
    return cached("scheme " + name, cage, points, compute)


# --------------------------------------------------------------------------- Green coordinates
def green_quadrature(cage: coords.Cage, points: np.ndarray, epsabs: float = 1e-13):
    """Green coordinates by adaptive quadrature of their defining boundary integrals.

    With ``G(x, y) = -(1/2π) log(|x - y| / ρ)``, ρ = 2 · ``cage.radius`` and inward normals
    n (``coords/schemes/green.py``, module docstring Eqs. 1-2)::

        α_i(x) = ∫ ℓ_i(y) ∂G/∂n_y ds_y,        β_k(x) = -∫_{e_k} G(x, y) ds_y.

    Parameters
    ----------
    cage : Cage
    points : (N, 2) float
        Strictly inside (the integrands are smooth there).

    Returns
    -------
    alpha, beta : (N, m) float
    """
    def compute(cage, x):
        v, e, n, c = cage.vertices, cage.vertices[(np.arange(cage.m) + 1) % cage.m] - cage.vertices, \
            cage.normals, cage.edge_lengths
        rho = 2.0 * cage.radius
        m = cage.m
        alpha = np.zeros((len(x), m))
        beta = np.zeros((len(x), m))
        for k in range(m):
            def integrand(s, k=k):
                d = v[k] + s * e[k] - x  # (N, 2): y - x
                r2 = np.einsum("ij,ij->i", d, d)
                dG_dn = -(d @ n[k]) / (2 * np.pi * r2)
                G = -np.log(np.sqrt(r2) / rho) / (2 * np.pi)
                # ℓ_k = 1 - s, ℓ_{k+1} = s on edge k; ds = c_k ds
                return c[k] * np.column_stack([(1 - s) * dG_dn, s * dG_dn, -G])
            values, _ = quad_vec(integrand, 0.0, 1.0, epsabs=epsabs, epsrel=1e-13, limit=200)
            alpha[:, k] += values[:, 0]
            alpha[:, (k + 1) % m] += values[:, 1]
            beta[:, k] = values[:, 2]
        return alpha, beta
    return cached("green", cage, points, compute)


# --------------------------------------------------------------------------- Hermite mean value
def _ray_crossings(cage: coords.Cage, x: np.ndarray, theta: np.ndarray):
    """Crossings of the rays from x in the directions θ with the cage edges.

    Returns
    -------
    rho : (K, m) float
        Distance to the crossing with edge k (inf where the ray misses it).
    s : (K, m) float
        Parameter of the crossing along edge k.
    """
    v = cage.vertices
    e = np.roll(v, -1, axis=0) - v
    d = np.column_stack([np.cos(theta), np.sin(theta)])  # (K, 2)
    # x + ρ d = v_k + s e_k  ->  ρ d - s e_k = v_k - x
    w = v - x  # (m, 2)
    det = d[:, None, 0] * (-e[None, :, 1]) - d[:, None, 1] * (-e[None, :, 0])  # (K, m)
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = (w[None, :, 0] * (-e[None, :, 1]) - w[None, :, 1] * (-e[None, :, 0])) / det
        s = (d[:, None, 0] * w[None, :, 1] - d[:, None, 1] * w[None, :, 0]) / det
    hit = (np.abs(det) > 0) & (rho > 0) & (s >= 0) & (s < 1)
    return np.where(hit, rho, np.inf), np.where(hit, s, 0.0)


def hermite_mean_value_by_directions(cage: coords.Cage, points: np.ndarray,
                                     nodes: int = 64, splits: int = 16):
    r"""Hermite mean value coordinates from the integrals over directions θ that define them.

    Dyken and Floater 2009 (``coords/schemes/hermite_mean_value.py``, module docstring): with
    ``ρ_j(x, θ)`` the distances of the boundary crossings ``p_j`` of the ray from x in
    direction θ, sorted, ``K[u](x) = ∫_0^{2π} Σ_j (-1)^(j-1) u(p_j) / ρ_j dθ``, φ = K[1],
    ψ = 1/φ, mean value λ_i = ψ K[ℓ_i] and::

        α_i = λ_i - ψ² K[J_i],     β_k = 2 ψ² K[χ_k],     J_i = 2 ∂λ_i/∂n on the boundary

    (χ_k the indicator of edge k).  The integrand is analytic between consecutive directions of
    the cage vertices, so [0, 2π) is split there, each piece into ``splits`` panels with
    ``nodes`` Gauss-Legendre nodes.  ``∂λ_i/∂n`` at the crossings is the inner limit of the
    analytic gradient of ``mean_value`` (a closed form, checked against libigl's values and
    finite differences elsewhere) -- not formula (4) of the scheme.

    Returns
    -------
    alpha, beta : (N, m) float
    """
    def compute(cage, points):
        m = cage.m
        gl_x, gl_w = np.polynomial.legendre.leggauss(nodes)
        ahead = np.roll(cage.vertices, -1, axis=0)
        kernels, hits = [], []
        for x in points:
            cuts = np.sort(np.mod(np.arctan2(*(cage.vertices - x).T[::-1]), 2 * np.pi))
            cuts = np.concatenate([cuts, [cuts[0] + 2 * np.pi]])
            ends = np.concatenate([np.linspace(a, b, splits + 1)[:-1] for a, b in zip(cuts[:-1], cuts[1:])]
                                  + [[cuts[-1]]])
            lo, hi = ends[:-1], ends[1:]
            theta = ((lo + hi)[:, None] / 2 + (hi - lo)[:, None] / 2 * gl_x[None]).ravel()
            weight = ((hi - lo)[:, None] / 2 * gl_w[None]).ravel()
            rho, s = _ray_crossings(cage, x, theta)  # (K, m)
            hit = np.isfinite(rho)
            rank = np.argsort(np.argsort(rho, axis=1), axis=1)  # 0 for the nearest crossing
            sign = np.where(rank % 2 == 0, 1.0, -1.0)  # (-1)^(j-1), j = rank + 1
            kernel = np.where(hit, sign / np.where(hit, rho, 1.0), 0.0) * weight[:, None]
            rows, edge = np.nonzero(hit)
            kernels.append((kernel, s, kernel[rows, edge], edge, s[rows, edge]))
            hits.append(len(edge))
        # ∂λ/∂n at every crossing of every point, in one call
        edge = np.concatenate([k[3] for k in kernels])
        t = np.clip(np.concatenate([k[4] for k in kernels]), 1e-9, 1 - 1e-9)
        y = cage.vertices[edge] + t[:, None] * (ahead[edge] - cage.vertices[edge])
        grad = coords.make("mean_value", cage)(y, derivatives=1, outside="nan").grad_alpha
        J = 2 * np.einsum("hmk,hk->hm", grad, cage.normals[edge])  # (H, m)
        assert np.isfinite(J).all(), "a ray crossing fell outside the cage"
        alpha, beta = np.empty((len(points), m)), np.empty((len(points), m))
        start = 0
        for row, (kernel, s, at_hits, _, _) in enumerate(kernels):
            stop = start + hits[row]
            psi = 1.0 / kernel.sum()  # 1 / φ
            # u at the crossing with edge k: hats ℓ_k = 1 - s, ℓ_{k+1} = s; χ_k = 1
            K_hat = (kernel * (1 - s)).sum(axis=0) + np.roll((kernel * s).sum(axis=0), 1)
            K_J = at_hits @ J[start:stop]
            alpha[row] = psi * K_hat - psi**2 * K_J
            beta[row] = 2 * psi**2 * kernel.sum(axis=0)
            start = stop
        return alpha, beta
    return cached(f"hmv {nodes} {splits}", cage, points, compute)


# --------------------------------------------------------------------------- mesh problems
def _cot_laplacian_and_voronoi_mass(V: np.ndarray, F: np.ndarray):
    """libigl's discrete operators of the BBW energy: ``igl.cotmatrix``, Voronoi masses."""
    L = sp.csr_matrix(igl.cotmatrix(V, F))
    mass = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI).diagonal()
    return L, mass


def bbw_by_bounded_least_squares(V: np.ndarray, F: np.ndarray, boundary: np.ndarray,
                                 hats: np.ndarray):
    """Bounded biharmonic weights as bounded least squares, normalised like ``bbw``.

    ``min ½ wᵀ L M⁻¹ L w = ½ |M^(-1/2) L w|²`` (L symmetric, M the Voronoi masses) over the
    interior values, with ``w_B`` = hat functions and ``0 ≤ w ≤ 1``: the bounded-variable
    least-squares algorithm of Stark and Parker (``scipy.optimize.lsq_linear``,
    ``method="bvls"``, dense, so for small meshes only), one column at a time; then every row
    is divided by its sum (the scheme's normalisation, ``coords/schemes/bbw.py``).  The
    problem is strictly convex (``L_II`` is non-singular), so its minimiser is unique.

    Returns
    -------
    w : (n, m) float
        Normalised weights at the mesh vertices.
    energy : (m,) float
        ``½ wᵀ L M⁻¹ L w`` of each unnormalised column.
    """
    L, mass = _cot_laplacian_and_voronoi_mass(V, F)
    A = (sp.diags(1.0 / np.sqrt(mass)) @ L).toarray()
    n, m = len(V), hats.shape[1]
    interior = np.setdiff1d(np.arange(n), boundary)
    w = np.zeros((n, m))
    w[boundary] = hats
    for j in range(m):
        res = lsq_linear(A[:, interior], -(A[:, boundary] @ hats[:, j]), bounds=(0.0, 1.0),
                         method="bvls", tol=1e-14)
        w[interior, j] = res.x
    energy = 0.5 * np.einsum("ij,ij->j", A @ w, A @ w)
    return w / w.sum(axis=1, keepdims=True), energy


def unconstrained_biharmonic_energy(V, F, boundary, hats) -> np.ndarray:
    """(m,) energy ``½ wᵀ L M⁻¹ L w`` of the minimiser without the bounds (same boundary data)."""
    L, mass = _cot_laplacian_and_voronoi_mass(V, F)
    Q = (L.T @ sp.diags(1.0 / mass) @ L).tocsc()
    interior = np.setdiff1d(np.arange(len(V)), boundary)
    w = np.zeros((len(V), hats.shape[1]))
    w[boundary] = hats
    w[interior] = np.asarray(spsolve(Q[interior][:, interior].tocsc(),
                                     -(Q[interior][:, boundary] @ hats))).reshape(len(interior), -1)
    return 0.5 * np.einsum("ij,ij->j", w, Q @ w)


def _crouzeix_raviart_operators(V: np.ndarray, F: np.ndarray):
    """Crouzeix-Raviart stiffness (on edge midpoints), lumped mass and vertex->edge averaging.

    Per triangle, the CR basis function of the edge opposite corner i is ``1 - 2 λ_i`` (λ the
    P1 hats), so the stiffness between the edges opposite corners i ≠ j is
    ``4 ∫ ∇λ_i·∇λ_j = -2 cot θ_k`` (θ_k the angle at the third corner) and the diagonal makes
    the rows sum to zero; the lumped mass of an edge is a third of each adjacent triangle's
    area.  Returns the stiffness (ne, ne), masses (ne,), averaging (ne, n), and a mask of the
    boundary edges (ne,).
    """
    tri_edges = np.stack([F[:, [1, 2]], F[:, [2, 0]], F[:, [0, 1]]], axis=1)  # opposite corner i
    flat = np.sort(tri_edges.reshape(-1, 2), axis=1)
    edges, emap, counts = np.unique(flat, axis=0, return_inverse=True, return_counts=True)
    emap = emap.reshape(-1, 3)
    p = V[F]  # (f, 3, 2)
    cot = np.empty((len(F), 3))
    for i in range(3):
        a, b = p[:, (i + 1) % 3] - p[:, i], p[:, (i + 2) % 3] - p[:, i]
        cot[:, i] = np.einsum("ij,ij->i", a, b) / np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    rows, cols, vals = [], [], []
    for i in range(3):
        for j in range(3):
            if i == j:
                continue
            k = 3 - i - j
            rows.append(emap[:, i]), cols.append(emap[:, j]), vals.append(-2.0 * cot[:, k])
            rows.append(emap[:, i]), cols.append(emap[:, i]), vals.append(2.0 * cot[:, k])
    ne = len(edges)
    S = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(ne, ne))
    a, b = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    area = 0.5 * np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    mass = np.bincount(emap.ravel(), weights=np.repeat(area / 3, 3), minlength=ne)
    average = sp.csr_matrix((np.full(2 * ne, 0.5), (np.repeat(np.arange(ne), 2), edges.ravel())),
                            shape=(ne, len(V)))
    return S, mass, average, counts == 1


def wang_point_handles(V: np.ndarray, F: np.ndarray, handles: np.ndarray) -> np.ndarray:
    """libigl's ``biharmonic_coordinates(V, F, [[h] for h in handles], k=2)``, re-derived.

    Wang et al. 2015 with libigl's correction: ``K = S_CR · Avg`` (the CR Laplacian of the
    linear interpolant's edge-midpoint values), ``A = Kᵀ M⁻¹ K`` with the inverse masses of the
    boundary edges set to zero, and each column minimises ``½ wᵀ A w`` with ``w(h_i) = δ_ij``;
    solved here by ``scipy.sparse.linalg.spsolve`` on the free rows.  Scale factors of S and M
    do not change the minimiser.

    Returns
    -------
    (n, m) float
    """
    S, mass, average, boundary_edge = _crouzeix_raviart_operators(V, F)
    minv = np.where(boundary_edge, 0.0, 1.0 / mass)
    K = (S @ average).tocsr()
    A = (K.T @ sp.diags(minv) @ K).tocsc()
    n, m = len(V), len(handles)
    free = np.setdiff1d(np.arange(n), handles)
    w = np.zeros((n, m))
    w[handles] = np.eye(m)
    rhs = -(A[free][:, handles] @ np.eye(m))
    w[free] = np.asarray(spsolve(A[free][:, free].tocsc(), rhs)).reshape(len(free), m)
    return w
