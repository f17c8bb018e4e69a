r"""Singular functions attached to the cage vertices, in closed form.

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
over the whole boundary (``shared/notes/bem-accuracy.md``, cause 2).  Their Hessian is ~1/r, so
the coordinates are not even in H²: finite elements converge to them only slowly.

``r^(1+λ) F_λ(φ)`` are the clamped-wedge eigenmodes (zero value and normal derivative on both
rays): ``F = A F_A + B F_B`` with

    F_A = cos((1+λ)φ) - cos((1-λ)φ),    F_B = sin((1+λ)φ) - (1+λ) sin((1-λ)φ)/(1-λ),

and λ a root of ``D(λ) = F_A(θ) F_B'(θ) - F_B(θ) F_A'(θ)`` (equivalently of
``sin²(λθ) = λ² sin²θ`` without its trivial root λ = 1; this basis stays regular at λ = 1, which
is a genuine root where tan θ = θ, θ ≈ 257.45°).  Roots may be complex; the real and imaginary
parts of a complex mode are two real modes.  Modes with Re λ < 1 have an unbounded Laplacian
(reflex corners); those with Re λ < 2 have a non-Lipschitz one.

Harmonic coordinates (Laplace equation, hat data) need, at every vertex, the function

    S_θ = (Y - r^ν sin νφ) / (ν - 1),   ν = π/θ,

harmonic, zero on the ray φ = 0 and linear (``s sin θ / (ν - 1)`` at distance s) on φ = θ, so
``u ≈ g X + c' S_θ`` meets both edges' slopes; at θ = π (a straight vertex, where the slopes
still jump) it tends to ``-(Y log r + Xφ)`` and stays regular (evaluated with ``expm1``).  The
Dirichlet wedge modes ``r^(kπ/θ) sin(kπφ/θ)`` are the harmonic eigenmodes.

The angle φ
-----------
φ must be continuous over the whole cage, which for a cage that is not star-shaped means a
branch cut that runs from ``v`` to infinity through the exterior.  Each vertex gets a cut: a
straight ray in its exterior wedge when one misses the polygon, else a polyline through offset
points next to the other vertices (a shortest path in a visibility graph).  With the cut's
points ``P_0 = v, ..., P_K`` and final direction ``u``,

    φ = Σ_k arg((z - P_k)/(z - P_{k+1})) + arg_u(z - P_K) - 2π n_v,

where every term is a principal value (each jumps only across its own segment, the last one only
across the ray ``P_K + s u``) and ``n_v`` makes φ = 0 on edge ``i``.  The value in the cage does
not depend on the cut chosen; only where the jumps sit does.

All of this works in the edge-local coordinates of the outgoing edge ``i`` (the same X, Y as the
BEM kernels use), so nothing depends on the cage's orientation.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from ..cage import Cage
from ..geometry import N_COMPONENTS
from .corner_kernels import corner_functions, corner_scratch

#: Default search bounds for the eigenvalues' real parts (biharmonic λ, harmonic ν).  Below 2
#: the Laplacian (biharmonic) or the normal derivative (harmonic) of a mode is not Lipschitz,
#: which the piecewise-linear / piecewise-constant boundary densities cannot follow.
BIHARMONIC_LAMBDA_MAX = 2.0
HARMONIC_NU_MAX = 2.0
#: σ = c₁Xφ + c₂Yφ is attached at vertices of at least this interior angle (radians), the
#: cut-off measured in ``coords.bem.consistent``.  Its coefficients follow from a 4 x 4 system of
#: determinant θ² - sin²θ ≈ θ⁴/3 and reach 1e3-1e4 at sharp vertices, where σ then costs more
#: accuracy far away than it gains at the vertex (``coords.bem.consistent``,
#: ``coords.fem.singular``).
SIGMA_MIN_ANGLE = np.radians(30.0)
#: Below the cut-off σ fades out over this many radians (:func:`sigma_weight`): a step would
#: make the coordinates jump when an angle crosses it, and a fade on the side where σ is off
#: leaves every vertex outside the band exactly as the measured rule has it.  Wide enough that
#: the coordinates change no faster inside it than beside it (over 0.25° they changed 2.4-3.6x
#: faster, on the pentagon of ``tests/test_bem_continuity.py``).
SIGMA_FADE = np.radians(1.0)
SIGMA_RAMP = (SIGMA_MIN_ANGLE - SIGMA_FADE, SIGMA_MIN_ANGLE)
#: Modes of weight at most this are left out: a faded column's share of the solution is its
#: weight (``coords.bem.consistent._solve``), below rounding here.
WEIGHT_FLOOR = 1e-8


def smoothstep(x):
    """C¹ step: 0 for x <= 0, 1 for x >= 1, ``3x² - 2x³`` between (same shape as x)."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def sigma_weight(theta, ramp=SIGMA_RAMP):
    """Weight of a vertex's σ = c₁Xφ + c₂Yφ: a smooth step in the interior angle (:data:`SIGMA_RAMP`).

    Parameters
    ----------
    theta : float or (m,) float
        Interior angles (radians).
    ramp : (2,) float
        Angles where the weight leaves 0 and reaches 1.

    Returns
    -------
    float or (m,) float in [0, 1]
    """
    lo, hi = ramp
    return smoothstep((np.asarray(theta, dtype=float) - lo) / (hi - lo))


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


# ---------------------------------------------------------------------- branch cuts
@dataclass(frozen=True)
class Cut:
    """A branch cut from a vertex to infinity through the exterior, in the vertex's local frame.

    Attributes
    ----------
    points : (K + 1, 2) float
        Polyline ``P_0 = (0, 0), ..., P_K`` (local X, Y).
    direction : float
        Angle of the final ray from ``P_K`` (local frame).
    turns : int
        ``n_v``: multiple of 2π subtracted so that φ = 0 on the outgoing edge.
    """

    points: np.ndarray
    direction: float
    turns: int = 0


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _segments_hit(p, q, a, b, tol):
    """(S, E) bool: segment p_s q_s comes within ``tol`` of edge a_e b_e, or crosses it."""
    p, q = p[:, None, :], q[:, None, :]
    a, b = a[None], b[None]
    d1, d2 = _cross(q - p, a - p), _cross(q - p, b - p)
    d3, d4 = _cross(b - a, p - a), _cross(b - a, q - a)
    crossing = (d1 * d2 < 0) & (d3 * d4 < 0)

    def point_segment(x, s0, s1):
        e = s1 - s0
        t = np.clip(np.sum((x - s0) * e, -1) / np.maximum(np.sum(e * e, -1), 1e-300), 0, 1)
        return np.linalg.norm(x - (s0 + t[..., None] * e), axis=-1)

    dist = np.minimum.reduce([point_segment(a, p, q), point_segment(b, p, q),
                              point_segment(p, a, b), point_segment(q, a, b)])
    return crossing | (dist <= tol)


def _ray_clearance(origin, direction, vertices, skip, far):
    """Distance from the segment origin + [0, far] direction to the edges not in ``skip``
    (0 if it crosses one)."""
    m = len(vertices)
    edges = np.array([j for j in range(m) if j not in skip])
    a, b = vertices[edges], vertices[(edges + 1) % m]
    end = origin + far * direction
    hit = _segments_hit(origin[None], end[None], a, b, 0.0)[0]
    if hit.any():
        return 0.0
    e = end - origin

    def dist_point(x):
        t = np.clip((x - origin) @ e / (e @ e), 0, 1)
        return np.linalg.norm(x - (origin + t[:, None] * e), axis=1)

    # the segment-edge distance is attained at an endpoint of one of them
    ee = b - a
    to_o = np.clip(np.einsum("ij,ij->i", origin - a, ee) / np.einsum("ij,ij->i", ee, ee), 0, 1)
    d_origin = np.linalg.norm(origin - (a + to_o[:, None] * ee), axis=1)
    return float(min(dist_point(a).min(), dist_point(b).min(), d_origin.min()))


def branch_cuts(cage: Cage) -> list[Cut]:
    """One exterior branch cut per vertex of ``cage`` (see the module docstring).

    Parameters
    ----------
    cage : Cage
        Usually the cage in the BEM's normalised frame (centroid 0, radius 1/2).

    Returns
    -------
    list of Cut, one per vertex, in the local frame of the vertex's outgoing edge.
    """
    v = cage.vertices
    m = cage.m
    t, n = cage.tangents, cage.normals
    theta = cage.interior_angles
    center = v.mean(axis=0)
    far = 4.0 * (np.linalg.norm(v - center, axis=1).max() + cage.diameter)
    cuts: list[Cut | None] = [None] * m
    fractions = np.concatenate([[0.5], np.linspace(0.05, 0.95, 19)])
    local_size = np.minimum(cage.edge_lengths, np.roll(cage.edge_lengths, 1))
    for i in range(m):
        skip = {(i - 1) % m, i}
        best, best_score = None, 0.0
        for s in fractions:
            omega = theta[i] + s * (2 * np.pi - theta[i])  # local angle in the exterior wedge
            direction = np.cos(omega) * t[i] + np.sin(omega) * n[i]
            clearance = _ray_clearance(v[i], direction, v, skip, far)
            margin = min(omega - theta[i], 2 * np.pi - omega)
            score = min(clearance, np.sin(min(margin, np.pi / 2)) * local_size[i])
            if score > best_score * 1.000001:
                best, best_score = omega, score
            if s == 0.5 and clearance > 0.25 * local_size[i]:
                break  # the bisector is clear enough; keep cuts symmetric where possible
        if best is not None:
            cuts[i] = Cut(np.zeros((1, 2)), float(best - 2 * np.pi), 0)
    missing = [i for i in range(m) if cuts[i] is None]
    if missing:
        paths = _polyline_cuts(cage, missing, far)
        for i, (points, direction) in paths.items():
            local = np.column_stack([(points - v[i]) @ t[i], (points - v[i]) @ n[i]])
            ang = np.arctan2(direction @ n[i], direction @ t[i])
            cut = Cut(local, float(ang), 0)
            raw = cut_angle(np.array([[cage.edge_lengths[i] / 2, 0.0]]), cut)[0]
            cuts[i] = Cut(local, float(ang), int(np.round(raw / (2 * np.pi))))
    return cuts  # type: ignore[return-value]


def _polyline_cuts(cage: Cage, which, far):
    """Shortest exterior polylines from the vertices ``which`` to a free ray (visibility graph)."""
    v = cage.vertices
    m = cage.m
    t, n = cage.tangents, cage.normals
    theta = cage.interior_angles
    lengths = cage.edge_lengths
    a, b = v, np.roll(v, -1, axis=0)
    # offset nodes: a little way out along each vertex's exterior bisector
    bis_angle = theta + 0.5 * (2 * np.pi - theta)
    bisector = np.cos(bis_angle)[:, None] * t + np.sin(bis_angle)[:, None] * n
    seg = _segment_edge_distance_matrix(v)
    clearance = np.array([np.min(np.delete(seg[k], [(k - 1) % m, k])) for k in range(m)])
    eps = 0.2 * np.minimum(np.minimum(lengths, np.roll(lengths, 1)), clearance)
    nodes = v + eps[:, None] * bisector
    tol = 1e-9 * cage.diameter
    # node-to-node visibility and node-to-infinity rays (radially outward)
    vis = ~_segments_hit(np.repeat(nodes, m, 0), np.tile(nodes, (m, 1)), a, b, tol).any(axis=1)
    vis = vis.reshape(m, m)
    center = v.mean(axis=0)
    out_dir = nodes - center
    out_dir /= np.linalg.norm(out_dir, axis=1)[:, None]
    free = np.array([_ray_clearance(nodes[k], out_dir[k], v, set(), far) > tol for k in range(m)])
    dist = np.linalg.norm(nodes[:, None] - nodes[None], axis=2)
    result = {}
    for i in which:
        # first hop: from v_i to a node, leaving through the exterior wedge
        first = np.zeros(m, bool)
        for k in range(m):
            d = nodes[k] - v[i]
            ang = np.arctan2(d @ n[i], d @ t[i]) % (2 * np.pi)
            if not (theta[i] < ang < 2 * np.pi):
                continue
            edges = [j for j in range(m) if j not in ((i - 1) % m, i)]
            hit = _segments_hit(v[i][None] + 1e-12 * d[None], nodes[k][None],
                                a[edges], b[edges], tol)
            first[k] = not hit.any()
        best = np.full(m, np.inf)
        prev = np.full(m, -1)
        heap = []
        for k in np.flatnonzero(first):
            best[k] = np.linalg.norm(nodes[k] - v[i])
            heapq.heappush(heap, (best[k], k))
        goal = -1
        while heap:
            d, k = heapq.heappop(heap)
            if d > best[k]:
                continue
            if free[k]:
                goal = k
                break
            for j in np.flatnonzero(vis[k]):
                nd = d + dist[k, j]
                if nd < best[j]:
                    best[j], prev[j] = nd, k
                    heapq.heappush(heap, (nd, j))
        if goal < 0:
            raise RuntimeError(
                f"could not route a branch cut from cage vertex {i} through the exterior; "
                f"the cage may be too close to self-touching"
            )
        chain = [goal]
        while prev[chain[-1]] >= 0:
            chain.append(prev[chain[-1]])
        points = np.vstack([v[i], nodes[chain[::-1]]])
        result[i] = (points, out_dir[goal])
    return result


def _segment_edge_distance_matrix(v):
    """(m, m): distance from vertex k to edge j."""
    m = len(v)
    a, b = v, np.roll(v, -1, axis=0)
    e = b - a
    tpar = np.clip(np.einsum("kjd,jd->kj", v[:, None] - a[None], e) / np.sum(e * e, 1), 0, 1)
    closest = a[None] + tpar[..., None] * e[None]
    return np.linalg.norm(v[:, None] - closest, axis=2)


def cut_angle(local, cut: Cut):
    """Continuous angle (before the 2π n_v shift) at local points (N, 2) for one cut: the sum of
    the principal arguments of ``(z - P_k)/(z - P_{k+1})`` (each jumps only across its own
    segment) and of ``z - P_K`` with its jump on the final ray."""
    X, Y = local[:, 0], local[:, 1]
    total = np.zeros(len(local))
    P = cut.points
    for k in range(len(P) - 1):
        ax, ay = X - P[k, 0], Y - P[k, 1]
        bx, by = X - P[k + 1, 0], Y - P[k + 1, 1]
        total += np.arctan2(ay * bx - ax * by, ax * bx + ay * by)
    wx, wy = X - P[-1, 0], Y - P[-1, 1]
    c, s = np.cos(cut.direction), np.sin(cut.direction)
    # arg of w with its jump on the ray along `direction`: ω + π + Arg(-w / u)
    total += cut.direction + np.pi + np.arctan2(-(wy * c - wx * s), -(wx * c + wy * s))
    return total


# ---------------------------------------------------------------------- eigenvalues
def _fab(lam, phi):
    """F_A, F_B and their first two φ-derivatives (complex), each of shape broadcast(lam, phi)."""
    p, q = 1.0 + lam, 1.0 - lam
    cp, sp_ = np.cos(p * phi), np.sin(p * phi)
    cq, sq = np.cos(q * phi), np.sin(q * phi)
    x = q * phi
    small = np.abs(x) < 1e-6
    safe = np.where(small, 1.0, x)
    sinc = np.where(small, 1.0 - x * x / 6.0, np.sin(safe) / safe)
    FA = cp - cq
    FA1 = -p * sp_ + q * sq
    FA2 = -p * p * cp + q * q * cq
    FB = sp_ - p * phi * sinc
    FB1 = p * cp - p * cq
    FB2 = -p * p * sp_ + p * q * sq
    return (FA, FA1, FA2), (FB, FB1, FB2)


def _det_newton_step(lam, theta):
    """``D(λ)`` and the Newton step ``D / D'`` (λ-derivative in closed form), broadcast shape.

    ``D = F_A F_B' - F_B F_A'`` at φ = θ (module docstring); with p = 1 + λ, q = 1 - λ and
    x = qθ, ``d/dλ`` of ``cos pθ, sin pθ`` is ``-θ sin pθ, θ cos pθ`` and of ``cos qθ, sin qθ``
    is ``θ sin qθ, -θ cos qθ``; ``F_B = sin pθ - pθ sinc x``.
    """
    p, q = 1.0 + lam, 1.0 - lam
    cp, sp_ = np.cos(p * theta), np.sin(p * theta)
    cq, sq = np.cos(q * theta), np.sin(q * theta)
    x = q * theta
    small = np.abs(x) < 1e-4
    safe = np.where(small, 1.0, x)
    sinc = np.where(small, 1.0 - x * x / 6.0, sq / safe)
    # sinc'(x) = (x cos x - sin x) / x², -x/3 + x³/30 near 0
    dsinc = np.where(small, -x / 3.0 + x ** 3 / 30.0, (x * cq - sq) / (safe * safe))
    A, A1 = cp - cq, -p * sp_ + q * sq
    B, B1 = sp_ - p * theta * sinc, p * (cp - cq)
    dA = -theta * (sp_ + sq)
    dA1 = -sp_ - p * theta * cp - sq - q * theta * cq
    dB = theta * cp - theta * sinc + p * theta * theta * dsinc
    dB1 = cp - cq - p * theta * (sp_ + sq)
    D = A * B1 - B * A1
    dD = dA * B1 + A * dB1 - dB * A1 - B * dA1
    return D, D / np.where(dD == 0, 1.0, dD)


def _det(lam, theta):
    return _det_newton_step(lam, theta)[0]


#: (angle rounded to 1e-12, bound) -> roots, for :func:`clamped_wedge_eigenvalues`
_EIGENVALUE_CACHE: dict = {}
_EIGENVALUE_CACHE_SIZE = 4096


def clamped_wedge_eigenvalues(theta, lambda_max: float = BIHARMONIC_LAMBDA_MAX):
    """Eigenvalues λ (0 < Re λ < lambda_max, Im λ >= 0) of the clamped wedge of angle θ.

    Roots of ``D(λ)`` (module docstring) by Newton's method (closed-form derivative) from a
    grid of complex starting points, all angles at once, deduplicated and sorted by real part.
    Results are cached by angle and bound.

    Parameters
    ----------
    theta : float or (k,) float
    lambda_max : float or (k,) float

    Returns
    -------
    (p,) complex, or a list of them for array input
    """
    scalar = np.ndim(theta) == 0
    thetas = np.atleast_1d(np.asarray(theta, dtype=float))
    bounds = np.broadcast_to(np.asarray(lambda_max, dtype=float), thetas.shape)
    keys = [(round(float(t), 12), float(b)) for t, b in zip(thetas, bounds)]
    todo = sorted({k for k in keys if k not in _EIGENVALUE_CACHE})
    if todo:
        if len(_EIGENVALUE_CACHE) + len(todo) > _EIGENVALUE_CACHE_SIZE:
            _EIGENVALUE_CACHE.clear()
        found = _newton_roots(np.array([k[0] for k in todo]), np.array([k[1] for k in todo]))
        _EIGENVALUE_CACHE.update(zip(todo, found))
    out = [_EIGENVALUE_CACHE[k].copy() for k in keys]
    return out[0] if scalar else out


def _newton_roots(thetas, bounds):
    """Roots for (k,) angles and (k,) bounds: list of (p,) complex (see the caller)."""
    top = float(bounds.max(initial=0.0))
    # roots are spaced ~π/θ apart along the real axis with |Im| < ~2: a grid finer than that
    re = np.arange(0.02, top + 0.6, 0.15)
    im = np.linspace(0.0, 2.4, 9)
    start = (re[:, None] + 1j * im[None, :]).ravel()
    lam = np.tile(start, (len(thetas), 1)).ravel()
    th = np.repeat(thetas, len(start))
    active = np.arange(len(lam))
    with np.errstate(all="ignore"):
        for _ in range(40):
            _, step = _det_newton_step(lam[active], th[active])
            step = np.nan_to_num(step)
            big = np.abs(step) > 0.5
            step = np.where(big, 0.5 * step / np.where(big, np.abs(step), 1), step)
            lam[active] -= step
            # converged points stay where they are (further steps would be below rounding)
            active = active[np.abs(step) > 1e-15 * (1.0 + np.abs(lam[active]))]
            if not active.size:
                break
        residual = np.abs(_det(lam, th))
    lam, residual = lam.reshape(len(thetas), -1), residual.reshape(len(thetas), -1)
    out = []
    for values, res, bound in zip(lam, residual, bounds):
        ok = (res < 1e-9) & (values.real > 1e-3) & (values.real < bound) & (values.imag > -1e-9)
        values = values[ok]
        values = np.where(np.abs(values.imag) < 1e-9, values.real + 0j, values)
        # candidates that agree to 1e-7 are one root (a few distinct ones are left to compare)
        _, first = np.unique(np.round(values.real, 7) + 1j * np.round(values.imag, 7), return_index=True)
        roots: list[complex] = []
        for value in sorted(values[first], key=lambda z: (round(z.real, 6), z.imag)):
            if all(abs(value - r) > 1e-6 for r in roots):
                roots.append(complex(value))
        out.append(np.array(roots, dtype=complex))
    return out


def _mode_coefficients(lam, theta):
    """(A, B) of the normalised mode: null vector of [[F_A, F_B], [F_A', F_B']] at θ, scaled so
    that max |A F_A + B F_B| over [0, θ] is 1."""
    (A, A1, _), (B, B1, _) = _fab(lam, theta)
    # pick the better-conditioned row
    coeffs = (B, -A) if abs(A) + abs(B) >= abs(A1) + abs(B1) else (B1, -A1)
    phi = np.linspace(0, theta, 64)
    (FA, _, _), (FB, _, _) = _fab(lam, phi)
    F = coeffs[0] * FA + coeffs[1] * FB
    scale = F[np.argmax(np.abs(F))]
    return coeffs[0] / scale, coeffs[1] / scale


# ---------------------------------------------------------------------- the function set
class CornerFunctions:
    """Singular functions of a cage's vertices: biharmonic ``Xφ, Yφ`` and clamped modes, or the
    harmonic ``S_θ`` and Dirichlet modes (module docstring).  Evaluated by the numba kernel of
    :mod:`coords.bem.corner_kernels`.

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

    def column_vertices(self):
        """(n_fixed + n_modes,) vertex each function belongs to."""
        fixed = np.repeat(self.fixed_vertices, 2 if self.biharmonic else 1)
        return np.concatenate([fixed, self.mode_vertex]).astype(int)
