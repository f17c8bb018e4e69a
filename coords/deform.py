r"""Cage-based maps and the paper's choices of normal derivatives (Sec. 5.1–5.3).

A map is ``f(x) = Σ_j α_j(x) f_j + β_j(x) d_j`` (paper Eq. 4) with target vertex positions
``f_j`` (m, 2) and, for schemes with β, per-edge normal-derivative vectors ``d_j`` (m, 2): the
image of the source inward unit normal under the boundary Jacobian, ``J n_j = d_j``.
Its Jacobian is ``J(x) = Σ_j f_j ⊗ ∇α_j(x) + d_j ⊗ ∇β_j(x)``.

Choices of d from the target cage alone, with ``n̂'_j`` the target edge's inward unit normal:

* :func:`orthogonal_derivatives` — ``d_j = s_j n̂'_j`` with ``s_j = 1`` (Sec. 5.1);
* :func:`similarity_derivatives` — ``s_j = |f_{j+1} - f_j| / |e_j|`` (Sec. 5.2); for a
  counter-clockwise cage this is ``d_j = i (f_{j+1} - f_j) / |e_j|`` in complex notation and
  the map is ``Σ C_j f_j`` with the complex coordinates of :func:`complex_coordinates`;
* :func:`ahap_derivatives` — As-Harmonic-As-Possible (Sec. 5.3): minimise the boundary
  harmonicity over ``s_j >= 0``, a non-negative least-squares problem; by default Eq. 20
  discretised as the paper does (``Σ ‖l‖²`` over the BEM's Laplacian values), with
  ``energy="regular"`` Eq. 20 without the vertex singular parts (finite for the exact
  coordinates), or over the domain.

:func:`cage_map` evaluates the coordinates and combines them in one call; a
:class:`CachedCageMap` stores them for fixed points, so that each new target cage (a frame
of an interactive deformation) costs one matrix product.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from . import evaluation
from ._validate import as_real_array, choice, integer, points_array
from .cage import Cage, as_cage
from .geometry import outside_points_error
from .kernels.frame import rows_times_two_columns
from .scheme import Scheme
from .result import Coordinates


def target_vertices(cage: Cage, target) -> np.ndarray:
    """Validate target vertex positions: ``(m, 2)`` finite reals, one per cage vertex.

    Parameters
    ----------
    cage : Cage
    target : (m, 2) array_like
        Target positions ``f_j`` (any polygon; it need not be simple).

    Returns
    -------
    (m, 2) float

    Raises
    ------
    TypeError
        If ``target`` is not an array of real numbers.
    ValueError
        For a wrong shape or non-finite values.
    """
    f = as_real_array(target, "target")
    if f.shape != (cage.m, 2):
        raise ValueError(
            f"target must have shape ({cage.m}, 2), one target vertex per cage vertex, got shape "
            f"{f.shape}"
        )
    if not np.isfinite(f).all():
        raise ValueError("target must be finite (it contains NaN or inf)")
    return f


def turned_target_edges(cage: Cage, target) -> np.ndarray:
    """(m, 2) target edges ``f_{j+1} - f_j`` turned by 90° the way the source's inward normals are.

    ``σ rot90(f_{j+1} - f_j)`` with ``rot90(x, y) = (-y, x)`` and σ = +1 for a
    counter-clockwise source cage, -1 for a clockwise one (the source's inward normals are
    ``σ rot90(e_j) / |e_j|``).  Not normalised: zero-length target edges give zero rows.
    """
    f = target_vertices(cage, target)
    e = np.roll(f, -1, axis=0) - f
    sigma = 1.0 if cage.is_ccw else -1.0
    return sigma * np.column_stack([-e[:, 1], e[:, 0]])


def target_normals(cage: Cage, target) -> np.ndarray:
    """(m, 2) inward unit normals of the target cage's edges (orientation taken from the source).

    Raises ValueError if a target edge has zero length (its normal is undefined).
    """
    turned = turned_target_edges(cage, target)
    length = np.hypot(turned[:, 1], turned[:, 0])  # |f_{j+1} - f_j| = hypot(±e_x, ∓e_y)
    zero = np.flatnonzero(length <= cage.tolerance)
    if zero.size:
        raise ValueError(f"target: edge {int(zero[0])} has zero length, so its normal is undefined")
    # the inward side of the target is the inward side of the source's orientation
    return turned / length[:, None]


def orthogonal_derivatives(cage, target, s=1.0) -> np.ndarray:
    """``d_j = s_j n̂'_j`` (paper Sec. 5.1): orthogonal boundary Jacobians, ``s_j = 1`` by default.

    Parameters
    ----------
    cage : Cage or (m, 2) array_like
    target : (m, 2) array_like
    s : float or (m,) array_like
        Normal stretch per edge.

    Returns
    -------
    (m, 2) float
    """
    cage = as_cage(cage)
    n = target_normals(cage, target)
    s = np.broadcast_to(as_real_array(s, "s"), (cage.m,))
    return s[:, None] * n


def similarity_derivatives(cage, target) -> np.ndarray:
    """``s_j = |f_{j+1} - f_j| / |e_j|`` (paper Sec. 5.2): similarity boundary Jacobians."""
    cage = as_cage(cage)
    f = target_vertices(cage, target)
    stretch = np.linalg.norm(np.roll(f, -1, axis=0) - f, axis=1) / cage.edge_lengths
    return orthogonal_derivatives(cage, f, stretch)


def complex_coordinates(result: Coordinates, cage) -> np.ndarray:
    """Complex biharmonic coordinates ``C_j = α_j + i (β_{j-1}/|e_{j-1}| - β_j/|e_j|)`` (Sec. 5.2).

    ``Σ_j C_j f_j`` (f_j complex) equals the map with :func:`similarity_derivatives` for a
    counter-clockwise cage.

    Returns
    -------
    (N, m) complex
    """
    cage = as_cage(cage)
    if result.beta is None:
        raise ValueError(f"complex coordinates need β; scheme {result.scheme!r} has none")
    if not cage.is_ccw:
        raise ValueError("complex_coordinates assumes a counter-clockwise cage (d_j = i e'_j / |e_j|)")
    scaled = result.beta / cage.edge_lengths
    return result.alpha + 1j * (np.roll(scaled, 1, axis=1) - scaled)


#: Gauss-Legendre nodes per edge of the boundary quadrature of ``energy="regular"``.
REGULAR_NODES = 32


def edge_quadrature(scheme, nodes: int = REGULAR_NODES):
    """Gauss-Legendre points on every edge of ``scheme.cage``, off the scheme's virtual vertices
    (where boundary derivatives are refused), with their edge index and weights ``w |e_j|``
    (they sum to the perimeter).

    Returns
    -------
    points : (k, 2) float
    edge : (k,) int
    weight : (k,) float
    """
    cage = scheme.cage
    x, w = np.polynomial.legendre.leggauss(nodes)
    t, w = (x + 1) / 2, w / 2
    edge = np.repeat(np.arange(cage.m), nodes)
    tt = np.tile(t, cage.m)
    weight = np.tile(w, cage.m) * cage.edge_lengths[edge]
    params = getattr(getattr(scheme, "system", None), "virtual_vertex_parameters", None)
    if params is not None:
        keep = np.array([not len(params[j]) or np.abs(params[j] - v).min() > 1e-9
                         for j, v in zip(edge, tt)])
        edge, tt, weight = edge[keep], tt[keep], weight[keep]
    points = cage.vertices[edge] + tt[:, None] * cage.edges[edge]
    return points, edge, weight


def vertex_singular_laplacian(cage: Cage, points, target) -> tuple:
    """Laplacian of the vertex singular parts ``c₁ Xφ + c₂ Yφ`` of the map, as affine functions of s.

    At every vertex the map's data (target slopes ``(f_{j+1} - f_j)/|e_j|`` and normal derivatives
    ``d_j = s_j n̂'_j`` of the two edges) fix the coefficients of the biharmonic functions
    ``Xφ, Yφ`` (:func:`coords.singular.vertex_singular_coefficients`), whose Laplacian
    ``2(c₂ X - c₁ Y)/r²`` is the part of Δf that is not square integrable on the boundary.

    Parameters
    ----------
    cage : Cage
    points : (N, 2) array_like
        Points off the vertices.
    target : (m, 2) array_like

    Returns
    -------
    S0 : (N, 2) float
        The singular Laplacian for s = 0.
    S : (N, m, 2) float
        Its change per unit s_j.
    """
    from .singular import vertex_singular_coefficients

    f = target_vertices(cage, target)
    n = target_normals(cage, f)
    m = cage.m
    slopes = np.zeros((m, 2 + 2 * m))
    slopes[:, :2] = (np.roll(f, -1, axis=0) - f) / cage.edge_lengths[:, None]
    ddata = np.zeros((m, 2 + 2 * m))
    ddata[np.arange(m), 2 + 2 * np.arange(m)] = n[:, 0]
    ddata[np.arange(m), 3 + 2 * np.arange(m)] = n[:, 1]
    c = vertex_singular_coefficients(cage.interior_angles, slopes, ddata)  # (m, 2, 2 + 2m)
    rel = points_array(points, "points")[:, None, :] - cage.vertices[None]  # (N, m, 2)
    X = np.einsum("nmk,mk->nm", rel, cage.tangents)
    Y = np.einsum("nmk,mk->nm", rel, cage.normals)
    r2 = X**2 + Y**2
    # Δ(Xφ) = 2 ∂φ/∂X = -2Y/r², Δ(Yφ) = 2 ∂φ/∂Y = 2X/r²
    lap = np.einsum("nv,vc->nc", -2 * Y / r2, c[:, 0]) + np.einsum("nv,vc->nc", 2 * X / r2, c[:, 1])
    return lap[:, :2], lap[:, 2:].reshape(len(rel), m, 2)


def ahap_derivatives(scheme: Scheme, target, energy: str = "boundary", points=None):
    """As-Harmonic-As-Possible normal derivatives (paper Sec. 5.3).

    Minimises the harmonicity of the map over ``s >= 0`` with ``d_j = s_j n̂'_j``, a
    non-negative least-squares problem (scipy.optimize.nnls).

    Parameters
    ----------
    scheme : biharmonic_bem scheme
        A scheme with a :meth:`~coords.bem.scheme.BEMScheme.laplacian_operator` and
        ``biharmonic = True``.
    target : (m, 2) array_like
    energy : {"boundary", "regular", "domain"}
        ``"boundary"`` (the default, kept as the paper's method: Eq. 20 as it discretises it):
        ``Σ_i ‖l_i‖²`` over the BEM Laplacian values ``l = LB f + LC d``
        (:meth:`laplacian_operator`).  For the exact coordinates this grows like 1/h under
        refinement (Δf ~ 1/r on the boundary at every vertex where d jumps, and ∫ r⁻² ds
        diverges), so it measures the discretisation.  ``"regular"``: Eq. 20 with the vertex
        singular parts removed, ``∫_∂Ω ‖Δf - Σ_v Δ(c₁Xφ + c₂Yφ)_v‖² ds / |∂Ω|``
        (:func:`vertex_singular_laplacian`), by Gauss-Legendre quadrature on the edges
        (:data:`REGULAR_NODES` per edge), finite for the exact coordinates of convex cages; it
        needs a formulation that carries those singular parts (``formulation="consistent"``).
        ``"domain"`` (the variant the paper mentions, "integrating over the entire domain"):
        ``Σ_p ‖Δf(p)‖²`` over the given interior sample ``points`` (uniform samples: equal
        weights); Δf ~ 1/r near the vertices makes the exact integral grow like log(1/h) too,
        so the sample's resolution weighs them.  On the paper's Fig. 8 none of the three gives
        a bijective map aligned 2% inside the edges (coords/experiments/square_to_diamond.py).
    points : (N, 2) array_like
        Interior samples, required for ``energy="domain"``.

    Returns
    -------
    d : (m, 2) float
    s : (m,) float
        The chosen normal stretches.
    energy : float
        The energy at the optimum.
    """
    matrix, rhs, n = ahap_system(scheme, target, energy, points)
    s, residual = nnls(matrix, rhs, maxiter=50 * scheme.cage.m)
    return s[:, None] * n, s, float(residual**2)


def ahap_system(scheme: Scheme, target, energy: str = "boundary", points=None):
    """The least-squares system of :func:`ahap_derivatives`: the energy is ``‖A s - b‖²``.

    Returns
    -------
    A : (K, m) float
    b : (K,) float
    n : (m, 2) float
        The target normals n̂'_j (``d = s[:, None] * n``).
    """
    if energy not in ("boundary", "regular", "domain"):
        raise ValueError(f"energy must be 'boundary', 'regular' or 'domain', got {energy!r}")
    if not callable(getattr(scheme, "laplacian_operator", None)) or not getattr(scheme, "biharmonic", False):
        raise ValueError(f"AHAP needs the BEM Laplacian operator: scheme {scheme.name!r} has none; "
                         f"use 'biharmonic_bem'")
    cage = scheme.cage
    f = target_vertices(cage, target)
    n = target_normals(cage, f)
    if energy == "regular":
        if getattr(getattr(scheme, "system", None), "corners", None) is None:
            raise ValueError("energy='regular' needs a formulation with the vertex singular parts "
                             "(formulation='consistent'); this scheme has none")
        quad, _, weight = edge_quadrature(scheme)
        res = scheme(quad, derivatives=2)
        LA = res.hess_alpha[..., 0, 0] + res.hess_alpha[..., 1, 1]
        LBe = res.hess_beta[..., 0, 0] + res.hess_beta[..., 1, 1]
        S0, S = vertex_singular_laplacian(cage, quad, f)
        w = np.sqrt(weight / weight.sum())[:, None]
        # residual per component k: LA f_k - S0_k + Σ_j s_j (LBe_j n_jk - S_jk)
        matrix = np.vstack([w * (LBe * n[:, 0] - S[..., 0]), w * (LBe * n[:, 1] - S[..., 1])])
        rhs = -np.concatenate([w[:, 0] * (LA @ f[:, 0] - S0[:, 0]), w[:, 0] * (LA @ f[:, 1] - S0[:, 1])])
        return matrix, rhs, n
    if energy == "boundary":
        LB, LC = scheme.laplacian_operator()
    else:
        if points is None:
            raise ValueError("energy='domain' needs interior sample points")
        res = scheme(points_array(points, "points"), derivatives=2)
        LB = res.hess_alpha[..., 0, 0] + res.hess_alpha[..., 1, 1]
        LC = res.hess_beta[..., 0, 0] + res.hess_beta[..., 1, 1]
    # unknowns s: l_x = LB f_x + LC (n_x * s), l_y likewise; stack both components
    matrix = np.vstack([LC * n[:, 0], LC * n[:, 1]])
    rhs = -np.concatenate([LB @ f[:, 0], LB @ f[:, 1]])
    return matrix, rhs, n


@dataclass(frozen=True)
class CageMap:
    """A cage-based map f(x) = Σ α_j f_j + β_j d_j evaluated at fixed source points.

    Attributes
    ----------
    points : (N, 2) float
        Source points.
    image : (N, 2) float
        Mapped points.
    jacobian : (N, 2, 2) float or None
        ``J[n, a, b] = ∂f_a / ∂x_b`` (present if built with ``derivatives >= 1``).
    target : (m, 2) float
    d : (m, 2) float or None
    """

    points: np.ndarray
    image: np.ndarray
    jacobian: np.ndarray | None
    target: np.ndarray
    d: np.ndarray | None


def _checked_d(scheme: Scheme, d, advice: str = "e.g. orthogonal_derivatives(cage, target)"):
    """``d`` as an (m, 2) float array if the scheme has β (required), None if it has none
    (refused); ValueError otherwise."""
    if scheme.hermite and d is None:
        raise ValueError(f"scheme {scheme.name!r} has β coordinates: pass d (m, 2), {advice}")
    if not scheme.hermite and d is not None:
        raise ValueError(f"d was given, but scheme {scheme.name!r} has no β coordinates")
    if d is None:
        return None
    d = as_real_array(d, "d")
    if d.shape != (scheme.cage.m, 2):
        raise ValueError(f"d must have shape ({scheme.cage.m}, 2) (one vector per edge), got {d.shape}")
    if not np.isfinite(d).all():
        raise ValueError("d must be finite (it contains NaN or inf)")
    return d


def cage_map(scheme: Scheme, points, target, d=None, derivatives: int = 1, outside: str = "raise") -> CageMap:
    """Evaluate the cage-based map of ``scheme`` at ``points``.

    Parameters
    ----------
    scheme : Scheme
    points : (N, 2) array_like
    target : (m, 2) array_like
        Target vertex positions f_j.
    d : (m, 2) array_like, optional
        Normal-derivative vectors; required exactly when the scheme has β (pass
        :func:`orthogonal_derivatives` etc.), refused otherwise.
    derivatives : {0, 1}
        Also compute the Jacobian.
    outside : {"raise", "nan"}
        As for scheme evaluation.
    """
    cage = scheme.cage
    f = target_vertices(cage, target)
    p = points_array(points, "points")
    d = _checked_d(scheme, d)
    res = scheme(p, derivatives=derivatives, outside=outside)
    image = res.interpolate(f, d)
    jac = None
    if derivatives >= 1:
        # gradient() returns (N, k, 2) = ∂f_k/∂x_b, i.e. the Jacobian
        jac = res.gradient(f, d)
    return CageMap(points=p, image=image, jacobian=jac, target=f, d=d)


#: Bytes of coordinate arrays one build chunk may hold (float64, before they are copied into
#: the cache's storage): bounds the memory of :class:`CachedCageMap` beyond its storage.
BUILD_CHUNK_BYTES = 64 * 2**20


_POOL: dict = {}


def _frame_pool(threads: int):
    """A thread pool of ``threads`` workers, created once per process for the frame products."""
    if threads not in _POOL:
        from concurrent.futures import ThreadPoolExecutor

        _POOL[threads] = ThreadPoolExecutor(threads, thread_name_prefix="coords-frame")
    return _POOL[threads]


class CachedCageMap:
    """The cage-based map of a scheme at fixed points, with the coordinates stored once.

    Every point's α_j and β_j (and, with ``derivatives=1``, their gradients) are evaluated
    once and stored as one matrix; a frame, the map for a new target cage (paper Eq. 4,
    ``f(x) = Σ_j α_j(x) f_j + β_j(x) d_j``), is then one product of that matrix with the
    (2m, 2) stack of ``f`` and ``d`` (m, 2 for a scheme without β), plus the cheap update of d
    from the target (``derivative_rule``).  :meth:`frame` returns what :func:`cage_map`
    returns for the same arguments, to rounding (the sums run in another order).

    Parameters
    ----------
    scheme : Scheme
    points : (N, 2) array_like
    derivatives : {0, 1}
        Also store the gradients, so that every frame has the Jacobian.
    derivative_rule : callable, optional
        ``derivative_rule(cage, target) -> d`` (m, 2), used by :meth:`frame` when it is given
        no ``d``: :func:`orthogonal_derivatives` or :func:`similarity_derivatives` (they depend
        on the target cage alone, O(m) per frame).  Only for schemes with β.
    dtype : {"float64", "float32"}
        Storage precision.  float32 halves the memory and the time per frame; the products
        still accumulate in float64, so the cost is the rounding of the stored coordinates
        (relative 6e-8 per entry; ``python -m compare.benchmark frame`` prints the largest
        difference it makes to the image).
    outside : {"raise", "nan"}
        Points outside the cage raise ValueError, or get NaN rows in every frame.

    Attributes
    ----------
    points : (N, 2) float
    inside : (N,) bool
        The points inside the cage (boundary included): the rows a frame maps.
    nbytes : int
        Memory held: ``N × k × itemsize`` for the map, the same again twice for the Jacobian,
        with k = 2m (m for a scheme without β) and itemsize 8 or 4.  Building it needs, besides,
        at most :data:`BUILD_CHUNK_BYTES` of float64 coordinates at a time (the points are
        evaluated in chunks).

    Notes
    -----
    The product runs on ``coords.evaluation.NUM_THREADS`` threads, rows in chunks; it reads the
    stored matrix once per frame, so its time is bounded by memory bandwidth: with β the map
    reads twice the bytes of a scheme without (mean value coordinates cached the same way are
    the ceiling, ``python -m compare.benchmark frame``).
    """

    def __init__(self, scheme: Scheme, points, derivatives: int = 0, derivative_rule=None,
                 dtype: str = "float64", outside: str = "raise"):
        if not isinstance(scheme, Scheme):
            raise TypeError(f"scheme must be a coords.Scheme (coords.make(...)), got {type(scheme).__name__}")
        self.scheme = scheme
        self.cage = scheme.cage
        self.points = points_array(points, "points")
        self.derivatives = integer(derivatives, "derivatives", minimum=0, maximum=1)
        if self.derivatives > scheme.max_derivative:
            raise ValueError(f"derivatives=1 requested, but scheme {scheme.name!r} provides no derivatives")
        choice(dtype, "dtype", ("float64", "float32"))
        choice(outside, "outside", ("raise", "nan"))
        if derivative_rule is not None:
            if not callable(derivative_rule):
                raise TypeError(f"derivative_rule must be callable as derivative_rule(cage, target) "
                                f"-> d, e.g. orthogonal_derivatives; got {type(derivative_rule).__name__}")
            if not scheme.hermite:
                raise ValueError(f"derivative_rule was given, but scheme {scheme.name!r} has no β "
                                 f"coordinates (no d to compute)")
        self.derivative_rule = derivative_rule
        self.dtype = np.dtype(dtype)
        self._threads = evaluation.NUM_THREADS
        n, m = len(self.points), self.cage.m
        self.inside = self.cage.contains(self.points)
        if outside == "raise" and not self.inside.all():
            raise outside_points_error(self.points, ~self.inside, "pass outside='nan' to get NaN rows for them")
        k = 2 * m if scheme.hermite else m
        # one matrix [α | β] and, for the Jacobian, [∂α/∂x_b | ∂β/∂x_b] in rows 2i + b;
        # rows outside the cage stay zero (the frame writes NaN there from `inside`)
        self._W = np.zeros((n, k), self.dtype)
        self._G = np.zeros((2 * n, k), self.dtype) if self.derivatives else None
        per_row = 8 * k * (1 + 2 * self.derivatives)
        rows = max(1, BUILD_CHUNK_BYTES // per_row)
        index = np.flatnonzero(self.inside)
        for start in range(0, len(index), rows):
            part = index[start:start + rows]
            res = scheme(self.points[part], derivatives=self.derivatives)
            self._W[part, :m] = res.alpha
            if scheme.hermite:
                self._W[part, m:] = res.beta
            if self.derivatives:
                for b in (0, 1):
                    self._G[2 * part + b, :m] = res.grad_alpha[..., b]
                    if scheme.hermite:
                        self._G[2 * part + b, m:] = res.grad_beta[..., b]

    @property
    def nbytes(self) -> int:
        return self._W.nbytes + (0 if self._G is None else self._G.nbytes)

    def __len__(self) -> int:
        return len(self.points)

    def __repr__(self) -> str:
        return (f"CachedCageMap(scheme={self.scheme.name!r}, N={len(self)}, m={self.cage.m}, "
                f"derivatives={self.derivatives}, dtype={self.dtype.name!r}, "
                f"nbytes={self.nbytes})")

    def _product(self, W, F):
        out = np.empty((len(W), 2))
        Fx, Fy = np.ascontiguousarray(F[:, 0]), np.ascontiguousarray(F[:, 1])
        # one chunk per thread, but not below 4096 rows (a thread's hand-off would dominate)
        chunk = max(4096, -(-len(W) // self._threads))
        starts = range(0, len(W), chunk)
        if len(starts) <= 1:
            rows_times_two_columns(W, Fx, Fy, out, 0, len(W))
            return out
        # a pool kept for all frames, and no BLAS limit (the kernel calls no BLAS):
        # evaluation.run_chunks' pool and threadpoolctl cost as much per call as a whole frame
        pool = _frame_pool(self._threads)
        for future in [pool.submit(rows_times_two_columns, W, Fx, Fy, out, s, min(len(W), s + chunk))
                       for s in starts]:
            future.result()
        return out

    def frame(self, target, d=None) -> CageMap:
        """The map for one target cage.

        Parameters
        ----------
        target : (m, 2) array_like
            Target vertex positions f_j.
        d : (m, 2) array_like, optional
            Normal-derivative vectors (schemes with β); default ``derivative_rule(cage,
            target)``.  Refused for a scheme without β.

        Returns
        -------
        CageMap
            As :func:`cage_map` returns it (``jacobian`` None unless built with
            ``derivatives=1``).
        """
        f = target_vertices(self.cage, target)
        if d is None and self.derivative_rule is not None:
            d = self.derivative_rule(self.cage, f)
        d = _checked_d(self.scheme, d, "or build the cache with a derivative_rule such as "
                                       "orthogonal_derivatives")
        F = f if d is None else np.vstack([f, d])
        image = self._product(self._W, F)
        jac = None
        if self._G is not None:
            # rows 2i + b hold ∂f_a/∂x_b in column a: J[i, a, b]
            jac = self._product(self._G, F).reshape(-1, 2, 2).transpose(0, 2, 1)
        if not self.inside.all():
            image[~self.inside] = np.nan
            if jac is not None:
                jac[~self.inside] = np.nan
        return CageMap(points=self.points, image=image, jacobian=jac, target=f, d=d)
