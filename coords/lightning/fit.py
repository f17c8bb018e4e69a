r"""Fitting every coordinate column of a cage in one lightning least-squares problem.

Each coordinate is one boundary-value problem (harmonic: ``u = hat_j``; biharmonic: ``u = hat_j,
∂u/∂n = 0`` for α_j and ``u = 0, ∂u/∂n = δ_{jk}`` on edge k for β_j).  All 2m of them share the
basis (:mod:`coords.lightning.basis`) and the samples, so one factorisation of the
least-squares matrix serves every right-hand side.  Samples are clustered toward every vertex
like the poles, and every sample weighs the same: the dense samples near the vertices, where
the solutions are least regular, get the attention that the maximum residual asks for (weights
by the boundary length each sample stands for, a quadrature of the L² residual, left the
largest residual 10-40x larger on the L with 40 poles per vertex).  Normal-derivative rows are scaled by the edge length, so ``c ∂u/∂n`` is
measured on the scale of u.  At a re-entrant vertex of exterior angle ψ < 90° the bisector poles
lie only ``d sin(ψ/2)`` from the two edges (0.087 d at a 350° notch), so each one makes a bump of
that width on them; the clustered samples there are denser by the same factor
(:func:`sample_density`), or the fit is exact on the samples and off by O(1) between them.

Adaptivity (after Gopal & Trefethen's ``laplace.m``): starting from a few poles per vertex (more
at re-entrant vertices) and a low degree, the residual is measured on a check set three times
denser than the fitting samples (reaching 1e-6 of the local length from every vertex); vertices
whose neighbourhood misses the tolerance get more poles — as many as the root-exponential rate
measured over the last two steps predicts for ``tol`` (:func:`predicted_poles`), so that few
refactorisations are needed — edges whose middle misses it get edge poles (outside at 0.6 of the
local width w, 1.5 per width w along the edge beyond the vertices' reach, so geometrically graded along a
thin spike or a narrow notch: :func:`edge_feet`), more of them each step, the degree grows with the largest count,
until the residual meets ``tol``, stops halving for three steps, or the basis reaches its size
limit.  Each step is one blocked QR of the weighted matrix (:func:`_solve`) for all 2m
right-hand sides; the check set is evaluated in chunks of bounded memory.

Exact promises: 1, x and y are in the span, and the fitted coefficient matrix is corrected by
the least-norm rank-3 update that makes ``Σ α = 1`` and ``Σ α_j v_j + β_j n_j = x`` hold
exactly in coefficient space; the scheme projects each evaluated row the same way, so they hold
at every point to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .. import evaluation
from ..cage import Cage
from ..singular import clamped_wedge_eigenvalues
from ..geometry import INSIDE
from . import expansion
from .basis import ON_EDGE, ON_VERTEX, Basis, Geometry, arnoldi, pole_distances

#: Poles per vertex (re-entrant, convex) and polynomial degree of the first adaptive step
#: (harmonic; biharmonic fits start at the higher degree, which saves them a step on the star
#: and a random 5-gon).
START_POLES, START_POLES_CONVEX, START_DEGREE, START_DEGREE_BIHARMONIC = 8, 4, 16, 20
#: Reach of a vertex's poles: this fraction of its shorter edge, and of its gap to other edges.
POLE_REACH, GAP_REACH = 0.5, 0.5
#: Relative cut-off of the rank-revealing least-squares solve (columns scaled to unit norm).
SOLVE_CUTOFF = 1e-15
#: Edge poles sit this fraction of the local width outside their foot (edge_poles).
EDGE_POLE_OFFSET = 0.6
#: Edge poles per unit of width-normalised length (edge_feet) when an edge first gets them,
#: and the factor of each further step.
EDGE_DENSITY, EDGE_GROWTH = 1.5, 2.0
#: Corner modes are attached for exponents with real part below this (see wedge_exponents):
#: biharmonic (clamped-wedge λ, four real columns each) and harmonic (ν = kπ/θ, two columns
#: each).  The harmonic modes up to 5.5 resolve the solutions near the vertices that poles
#: would otherwise have to (the 32-vertex flower in one adaptive step instead of three); above
#: 4 the biharmonic ones (and the harmonic ones above about 6) inflate the coefficients to
#: 1e4-1e7 and the rounding of evaluated values to 1e-11 (docs/lightning.md, "Set-up, third
#: pass").
WEDGE_BOUND, HARMONIC_WEDGE_BOUND = 4.0, 5.5
#: Fitting samples per pole interval near a vertex; the check set uses three times more.
SAMPLES_PER_POLE = 3
#: Pole footprint (:func:`pole_footprints`) for which SAMPLES_PER_POLE suffices: sin 45°, a
#: 270° corner; narrower footprints get proportionally more samples (:func:`sample_density`).
REFERENCE_FOOTPRINT = np.sqrt(0.5)
#: The check set is this many times denser than the fitting samples.
CHECK_DENSITY = 3
#: Uniform samples around the boundary: this many per pole interval times (degree + 4).
UNIFORM = 3.0
#: Nearest fitting and check samples to a vertex, relative to its local length.
NEAREST, CHECK_NEAREST = 1e-7, 1e-6
#: Largest factor by which one adaptive step multiplies a vertex's poles (predicted_poles).
MAX_GROWTH = 1.5
#: Block size of the blocked QR of the least-squares matrix (LAPACK ``geqrt``).
QR_BLOCK = 128
#: Floats per chunk when the basis is evaluated at many points (evaluation).
CHUNK_FLOATS = 4_000_000
#: Floats per chunk of the boundary samples (least-squares rows, check sets): small enough
#: for the temporaries to be reused from the allocator rather than freshly mapped each time.
FIT_CHUNK_FLOATS = 1_000_000
#: Tile (rows, columns) of the transposing copy of the row-major basis values into the
#: column-major matrix: square tiles stay in cache on both sides (512-row strips of whole rows
#: were 7x slower).
COPY_ROWS, COPY_COLUMNS = 128, 128


@dataclass
class Fit:
    """A fitted lightning representation of all coordinate columns.

    Attributes
    ----------
    basis : Basis
    coefficients : (n_columns, C) float
        C = m (harmonic) or 2m (biharmonic: α columns, then β columns in normalised units).
    centre : complex
    scale : float
        Normalisation ``z = (x - centre) / scale``.
    residual : dict
        Measured residuals on the check set: ``"value"`` and (biharmonic) ``"normal"``.
    history : list of dict
        One entry per adaptive step: poles, degree, columns, rows and residuals.
    """

    basis: Basis
    coefficients: np.ndarray
    centre: complex
    scale: float
    residual: dict
    history: list


def _normalised(cage: Cage):
    v = cage.vertices[:, 0] + 1j * cage.vertices[:, 1]
    centre = complex(np.mean(v))
    scale = float(np.abs(v - centre).max())
    return (v - centre) / scale, centre, scale


def local_lengths(v: np.ndarray) -> np.ndarray:
    """(m,) length scale at every vertex: half the shorter adjacent edge, capped by half the
    distance to the nearest non-adjacent edge (narrow gaps)."""
    m = len(v)
    e = np.roll(v, -1) - v
    c = np.abs(e)
    ell = POLE_REACH * np.minimum(c, np.roll(c, 1))
    for k in range(m):
        others = [j for j in range(m) if j != k and j != (k - 1) % m]
        a, d = v[others], e[others]
        t = np.clip(((v[k] - a) * np.conj(d)).real / np.abs(d) ** 2, 0.0, 1.0)
        gap = np.abs(v[k] - (a + t * d)).min()
        ell[k] = min(ell[k], GAP_REACH * gap)
    return ell


def interior_angles(v: np.ndarray, sign: float) -> np.ndarray:
    """(m,) interior angle at every vertex, in (0, 2π)."""
    u1 = np.roll(v, -1) - v
    u2 = np.roll(v, 1) - v
    return np.mod(sign * np.angle(u2 / u1), 2 * np.pi)


def exterior_bisectors(v: np.ndarray, sign: float) -> np.ndarray:
    """(m,) unit complex directions pointing out of the cage, bisecting the exterior angle."""
    u1 = np.roll(v, -1) - v
    u2 = np.roll(v, 1) - v
    u1, u2 = u1 / np.abs(u1), u2 / np.abs(u2)
    theta = np.mod(sign * np.angle(u2 / u1), 2 * np.pi)  # interior angle
    inward = u1 * np.exp(1j * sign * theta / 2)
    return -inward


def pole_footprints(v: np.ndarray, sign: float) -> np.ndarray:
    """(m,) distance from a vertex's bisector poles to the boundary, relative to their distance
    to the vertex: ``sin(ψ/2)`` for an exterior angle ψ = 2π - θ below π, 1 otherwise.

    A pole at distance d from its vertex makes a bump of width about this times d on the two
    adjacent edges; at a 350° notch (ψ = 10°) it is 0.087 d.
    """
    psi = 2.0 * np.pi - interior_angles(v, sign)
    return np.where(psi < np.pi, np.sin(0.5 * psi), 1.0)


def sample_density(v: np.ndarray, sign: float) -> np.ndarray:
    """(m,) factor on the number of clustered samples at every vertex: samples per pole interval
    are set for footprints of :data:`REFERENCE_FOOTPRINT` (the L's 270° corner) and grow as the
    footprint (:func:`pole_footprints`) narrows, so that the spacing resolves every bump."""
    ratio = REFERENCE_FOOTPRINT / pole_footprints(v, sign)
    return np.where(ratio > 1.0 + 1e-9, ratio, 1.0)  # exactly 1 at 270° and below


def _edge_parameters(c, ell_start, ell_end, n_start, n_end, uniform, per_pole, nearest=None,
                     density=(1.0, 1.0)):
    """Parameters t in (0, 1) on one edge of length c: clustered at both ends (``density``
    times ``per_pole`` samples per pole interval, see :func:`sample_density`), plus uniform."""
    def clustered(ell, n, density):
        if n == 0:
            return np.zeros(0)
        lo = pole_distances(n, ell)[0]
        d = np.geomspace(lo, c / 2, int(np.ceil(density * per_pole * n)) + 2)[:-1]
        # below the nearest pole the remainder is smooth on that scale: a few samples suffice
        reach = NEAREST * ell if nearest is None else nearest * ell
        if reach < lo:
            count = int(np.ceil(density * (2 if nearest is None else 3) * per_pole)) + 1
            d = np.concatenate([np.geomspace(reach, lo, count)[:-1], d])
        return d / c
    a = clustered(ell_start, n_start, density[0])
    b = 1.0 - clustered(ell_end, n_end, density[1])
    u = (np.arange(uniform) + 0.5) / uniform
    return np.unique(np.concatenate([a, b, u]))


class Samples:
    """Boundary samples of a normalised cage with their edge, parameter and normal.

    Attributes
    ----------
    z : (K,) complex
    code, index : (K,) int
        Classification (on edge / on vertex) as :meth:`coords.Cage.classify` gives it.
    edge, t : (K,) int, float
        Edge and parameter of each sample (vertex i: edge i, t = 0).
    normal : (K,) complex
        Inward unit normal of the sample's edge.
    length : (K,) float
        Length of the sample's edge (scales normal-derivative rows).
    vertex_near : (K,) int
        Nearest vertex of each sample.
    """

    def __init__(self, v, sign, ell, n_poles, degree, per_pole, nearest=None, extra=None):
        m = len(v)
        e = np.roll(v, -1) - v
        c = np.abs(e)
        perimeter = c.sum()
        density = sample_density(v, sign)
        zs, edges, ts = [], [], []
        for j in range(m):
            uniform = int(np.ceil(UNIFORM * per_pole * (degree + 4) * c[j] / perimeter)) + 2
            t = _edge_parameters(c[j], ell[j], ell[(j + 1) % m], n_poles[j], n_poles[(j + 1) % m],
                                 uniform, per_pole, nearest, (density[j], density[(j + 1) % m]))
            if extra is not None and len(extra[j]):
                t = np.unique(np.concatenate([t, extra[j]]))
            t = np.concatenate([[0.0], t])  # the edge's start vertex (Lagrange rows)
            zs.append(v[j] + t * e[j])
            edges.append(np.full(len(t), j))
            ts.append(t)
        self.z = np.concatenate(zs)
        self.edge = np.concatenate(edges)
        self.t = np.concatenate(ts)
        self.code = np.where(self.t == 0.0, ON_VERTEX, ON_EDGE)
        self.index = self.edge.copy()
        self.normal = (1j * sign * e / c)[self.edge]
        self.length = c[self.edge]
        near_end = self.t > 0.5
        self.vertex_near = np.where(near_end, (self.edge + 1) % m, self.edge)
        self.distance = np.where(near_end, 1.0 - self.t, self.t) * self.length

    def __len__(self):
        return len(self.z)

    def values_data(self, m: int, biharmonic: bool, part: slice = slice(None)) -> np.ndarray:
        """(K, C) boundary values of every column at the samples ``part`` (default all): hats
        for α, 0 for β."""
        edge, t = self.edge[part], self.t[part]
        data = np.zeros((len(edge), 2 * m if biharmonic else m))
        rows = np.arange(len(edge))
        data[rows, edge] = 1.0 - t
        data[rows, (edge + 1) % m] += t
        return data

    def normal_data(self, m: int) -> np.ndarray:
        """(K, 2m) inward normal derivatives of every column: 0 for α, δ on edge k for β_k."""
        data = np.zeros((len(self.z), 2 * m))
        data[np.arange(len(self.z)), m + self.edge] = 1.0
        return data


def _poles(v, sign, ell, n_poles):
    out = exterior_bisectors(v, sign)
    poles, scales, owners = [], [], []
    for k, n in enumerate(n_poles):
        d = pole_distances(int(n), ell[k])
        poles.append(v[k] + out[k] * d)
        scales.append(d)
        owners.append(np.full(int(n), k))
    return np.concatenate(poles), np.concatenate(scales), np.concatenate(owners)


def edge_widths(v: np.ndarray, j: int, t: np.ndarray) -> np.ndarray:
    """(len(t),) local width at the points ``v_j + t e_j`` of edge j: the distance to the rest
    of the boundary (every other edge, the adjacent ones included)."""
    m = len(v)
    e = np.roll(v, -1) - v
    z = v[j] + t * e[j]
    others = np.array([k for k in range(m) if k != j])
    a, d = v[others], e[others]
    s = np.clip(((z[:, None] - a) * np.conj(d)).real / np.abs(d) ** 2, 0.0, 1.0)
    return np.abs(z[:, None] - (a + s * d)).min(axis=1)


def edge_feet(v: np.ndarray, ell: np.ndarray, j: int, density: float) -> np.ndarray:
    """Parameters t of the edge poles' feet on edge j, graded by the local width w.

    The feet equidistribute the width-normalised length ``τ = ∫ c/w dt`` over the part of the
    edge beyond the two vertices' pole reach ℓ, ``density`` feet per unit of τ: a spacing of
    about ``w / density``.  In a thin spike or along a narrow notch the width grows linearly
    from the vertex, so the feet are geometric in the distance to it; on a wide edge a few
    remain.
    """
    c = abs(v[(j + 1) % len(v)] - v[j])
    lo, hi = ell[j] / c, 1.0 - ell[(j + 1) % len(v)] / c
    if density <= 0.0 or hi <= lo:
        return np.zeros(0)
    # the width varies on the scale of the distance to the ends: a grid geometric toward both
    g = np.geomspace(1.0, 0.5 / min(lo, 1.0 - hi, 0.5), 200) * min(lo, 1.0 - hi, 0.5)
    t = np.unique(np.clip(np.concatenate([g, 1.0 - g, np.linspace(0, 1, 201)]), lo, hi))
    tau = np.concatenate([[0.0], np.cumsum(np.diff(t) * c * 0.5 * (1.0 / edge_widths(v, j, t[1:])
                                                                     + 1.0 / edge_widths(v, j, t[:-1])))])
    n = max(1, int(np.ceil(density * tau[-1])))
    return np.interp((np.arange(n) + 0.5) / n * tau[-1], tau, t)


def edge_poles(v: np.ndarray, sign: float, ell: np.ndarray, density: np.ndarray):
    """Poles outside the edges beyond the vertices' reach, for thin parts of the cage.

    On edge j, feet from :func:`edge_feet` with ``density[j]``; each pole lies outside at
    distance ``κ w`` from its foot along the outward normal, w the distance from the foot to
    the rest of the boundary (the local width: small in spikes and narrow gaps),
    κ = :data:`EDGE_POLE_OFFSET`.  Nothing else of the boundary is within w of the foot, so the
    pole is outside with a clearance of at least (1 - κ) w.

    Returns
    -------
    poles, scales, owners, feet : (P,) complex, (P,) float, (P,) int, (P,) float
        Positions, distances κ w, edge (its start vertex) and the parameter t of the foot.
    """
    e = np.roll(v, -1) - v
    poles, scales, owners, feet = [], [], [], []
    for j in np.flatnonzero(density > 0):
        t = edge_feet(v, ell, j, density[j])
        if not t.size:
            continue
        width = edge_widths(v, j, t)
        outward = -1j * sign * e[j] / np.abs(e[j])
        poles.append(v[j] + t * e[j] + EDGE_POLE_OFFSET * width * outward)
        scales.append(EDGE_POLE_OFFSET * width)
        owners.append(np.full(len(t), j))
        feet.append(t)
    if not poles:
        return (np.zeros(0, complex), np.zeros(0), np.zeros(0, int), np.zeros(0))
    return tuple(np.concatenate(x) for x in (poles, scales, owners, feet))


def wedge_exponents(v: np.ndarray, sign: float, biharmonic: bool, bound: float):
    """Singular exponents of every vertex: clamped-wedge eigenvalues λ (with their conjugates)
    or harmonic ν = kπ/θ, with real part below ``bound``.

    Integer exponents are left out: their modes (``(z - v)^(1+k)`` and ``(z̄ - v̄)(z - v)^k``,
    or ``(z - v)^k``) are polynomials, already in the span.  λ = 1 is a root at every angle;
    at a straight vertex (θ = π) every λ and ν is an integer, so such a vertex gets no modes.

    Returns
    -------
    vertex : (W,) int
    exponent : (W,) complex
    """
    theta = interior_angles(v, sign)
    vertex, exponent = [], []
    if biharmonic:
        roots = clamped_wedge_eigenvalues(theta, bound)
        for k, lam in enumerate(roots):
            lam = lam[np.abs(lam - np.round(lam.real)) > 1e-9]
            lam = np.concatenate([lam, np.conj(lam[lam.imag > 1e-12])])
            vertex += [k] * len(lam)
            exponent += list(lam)
    else:
        for k, th in enumerate(theta):
            nu = np.pi / th * np.arange(1, int(bound * th / np.pi) + 1)
            nu = nu[(nu < bound) & (np.abs(nu - np.round(nu)) > 1e-9)]
            vertex += [k] * len(nu)
            exponent += list(nu)
    return np.array(vertex, dtype=int), np.array(exponent, dtype=complex)


def _system(basis: Basis, samples: Samples, biharmonic: bool):
    """Weighted rows: values (all samples) and, biharmonic, ℓ·∂u/∂n (samples off the vertices).

    The basis is evaluated in chunks of bounded memory straight into the kept columns of one
    Fortran-ordered matrix, the layout the QR of :func:`_solve` works in.

    Returns
    -------
    A : (R, n_columns) float, Fortran order
    b : (R, C) float
    """
    m = basis.geometry.m
    keep = np.flatnonzero(basis.keep_mask())
    K = len(samples)
    off = np.flatnonzero(samples.code != ON_VERTEX) if biharmonic else np.zeros(0, dtype=int)
    A = np.empty((K + len(off), len(keep)), order="F")
    # normal rows follow the value rows, in sample order: a chunk of samples fills a run of them
    before = np.concatenate([[0], np.cumsum(samples.code != ON_VERTEX)])

    def rows(part):  # chunks write disjoint rows of A: they run on the evaluation threads
        z, code, index = samples.z[part], samples.code[part], samples.index[part]
        if not biharmonic:
            (h,) = basis.interleaved_columns(z, code, index, 0)
            _copy_rows(A, part.start, h, keep)
            return
        h, dn = basis.interleaved_columns(z, code, index, 1, normal=samples.normal[part])
        _copy_rows(A, part.start, h, keep)
        sel = np.flatnonzero(code != ON_VERTEX)
        _copy_rows(A, K + before[part.start], dn, keep, sel, samples.length[part][sel])

    _run(rows, _chunks(K, 2 * len(keep), 4 if biharmonic else 2, FIT_CHUNK_FLOATS))
    if not biharmonic:
        return A, samples.values_data(m, biharmonic)
    lw = samples.length[off, None]
    b = np.vstack([samples.values_data(m, biharmonic), lw * samples.normal_data(m)[off]])
    return A, b


def _copy_rows(A, start, h, keep, rows=None, factor=None):
    """``A[start:start + n] = factor[:, None] * h[rows][:, keep]`` (rows, factor optional) in
    tiles of :data:`COPY_ROWS` × :data:`COPY_COLUMNS`: a cache-friendly transposing copy into
    column-major A."""
    n = len(h) if rows is None else len(rows)
    for i in range(0, n, COPY_ROWS):
        block = slice(i, min(i + COPY_ROWS, n))
        src = h[block] if rows is None else h[rows[block]]
        part = np.take(src, keep, axis=1)
        if factor is not None:
            part *= factor[block, None]
        target = A[start + block.start:start + block.stop]
        for j in range(0, part.shape[1], COPY_COLUMNS):
            target[:, j:j + COPY_COLUMNS] = part[:, j:j + COPY_COLUMNS]


def _run(work, parts) -> None:
    """``work(part)`` for every slice of ``parts``, on the evaluation threads
    (:func:`coords.evaluation.run_chunks`: :data:`coords.evaluation.NUM_THREADS`, BLAS on one
    thread each meanwhile); every chunk goes through the same kernels whichever thread runs it."""
    parts = list(parts)
    evaluation.run_chunks(lambda i: work(parts[i]), range(len(parts)))


def _chunks(n_points: int, width: int, arrays: int, floats: int | None = None):
    """Slices of at most about ``floats`` (default :data:`CHUNK_FLOATS`) floats per chunk
    (``arrays`` arrays of ``width`` floats per point): bounded memory for dense check sets and
    evaluation grids."""
    step = max(64, (CHUNK_FLOATS if floats is None else floats) // max(1, width * arrays))
    return [slice(i, min(i + step, n_points)) for i in range(0, n_points, step)]


def residuals(basis: Basis, coefficients: np.ndarray, samples: Samples, biharmonic: bool):
    """Boundary residuals on a sample set.

    Returns
    -------
    value : (K,) float
        max over columns of |u - data| (β columns in normalised units).
    normal : (K',) float or None
        max over columns of ``ℓ |∂u/∂n - data|`` for α columns (ℓ the edge length) and
        ``|∂u/∂n - δ|`` for β columns, at the samples off the vertices.
    """
    m = basis.geometry.m
    X = basis.full_coefficients(coefficients)
    K = len(samples)
    value = np.empty(K)
    normal = np.empty(K) if biharmonic else None

    def check(part):  # disjoint rows of value, normal: on the evaluation threads
        z, code, index = samples.z[part], samples.code[part], samples.index[part]
        data = samples.values_data(m, biharmonic, part)
        if not biharmonic:
            (h,) = basis.interleaved_columns(z, code, index, 0)
            value[part] = np.abs(h @ X - data).max(axis=1)
            return
        h, dn = basis.interleaved_columns(z, code, index, 1, normal=samples.normal[part])
        value[part] = np.abs(h @ X - data).max(axis=1)
        err = dn @ X
        err[np.arange(len(err)), m + samples.edge[part]] -= 1.0
        np.abs(err, out=err)
        err[:, :m] *= samples.length[part, None]
        normal[part] = err.max(axis=1)

    _run(check, _chunks(K, X.shape[0], 3 if biharmonic else 1, FIT_CHUNK_FLOATS))
    if not biharmonic:
        return value, None
    return value, normal[samples.code != ON_VERTEX]


def _solve(A, b, overwrite: bool = False):
    """Least squares with unit-norm columns: a blocked QR (LAPACK ``geqrt``, whose recursive
    panels run at matrix-multiply speed, several times faster than the column-pivoted QR of
    ``gelsy``), then the triangular solve ``R x = Qᵀb``.  If a diagonal entry of R is below
    :data:`SOLVE_CUTOFF` times the largest, the columns from the first such one on are solved
    by the rank-revealing ``gelsy`` on their trailing block of R (the same problem:
    ``|Ax - b|² = |Rx - Qᵀb|² + const``) and the leading ones by back-substitution.

    ``overwrite=True`` lets a Fortran-ordered float ``A`` be scaled and factorised in place
    (no copy of the largest array of the fit)."""
    norms = np.sqrt(np.einsum("ij,ij->j", A, A))  # no squared copy of A
    norms[norms == 0] = 1.0
    if overwrite and A.flags.f_contiguous and A.dtype == np.float64:
        scaled = A
        scaled /= norms
    else:
        scaled = np.empty(A.shape, order="F")
        np.divide(A, norms, out=scaled)
    n = A.shape[1]
    # (info != 0 only flags illegal arguments, which these shapes exclude)
    qr, T, _ = scipy.linalg.lapack.dgeqrt(min(QR_BLOCK, n), scaled, overwrite_a=1)
    c, _ = scipy.linalg.lapack.dgemqrt(qr, T, np.asfortranarray(b), side="L", trans="T",
                                       overwrite_c=1)
    c = c[:n]
    d = np.abs(np.diag(qr[:n]))
    small = np.flatnonzero(d <= SOLVE_CUTOFF * d.max())
    k = n if small.size == 0 else int(small[0])
    x = np.empty_like(c)
    if k < n:
        # only the trailing block needs its lower triangle cleared (geqrt keeps the
        # reflectors there); the triangular solve reads the upper triangle alone
        x[k:], *_ = scipy.linalg.lstsq(np.triu(qr[k:n, k:]), c[k:], lapack_driver="gelsy",
                                       cond=SOLVE_CUTOFF, check_finite=False)
        c[:k] -= qr[:k, k:] @ x[k:]
    if k:
        x[:k] = scipy.linalg.solve_triangular(qr[:k, :k], c[:k], check_finite=False)
    return x / norms[:, None]


def _exact_promises(basis: Basis, x: np.ndarray, v: np.ndarray, normals: np.ndarray,
                    biharmonic: bool) -> np.ndarray:
    """Least-norm correction of the coefficients so that 1, x, y are reproduced exactly."""
    m = len(v)
    if biharmonic:
        Q = np.column_stack([np.r_[np.ones(m), np.zeros(m)],
                             np.r_[v.real, normals.real], np.r_[v.imag, normals.imag]])
    else:
        Q = np.column_stack([np.ones(m), v.real, v.imag])
    E = basis.polynomial_columns()
    defect = E - x @ Q
    return x + defect @ np.linalg.solve(Q.T @ Q, Q.T)


def predicted_poles(previous, current, tol: float) -> np.ndarray:
    """(m,) poles per vertex that the root-exponential rate of the last step predicts for ``tol``.

    With N and N' poles at a vertex now and one step before, and r, r' the largest check-set
    residuals within its pole reach, the rate ``κ = log(r'/r) / (√N - √N')`` of
    ``r ≈ C exp(-κ √N)`` (Gopal & Trefethen 2019) predicts ``√N* = √N + log(r/tol) / κ``; at
    most :data:`MAX_GROWTH` times N, and N where there is no rate to go by (first step, no
    gain, or the vertex already meets ``tol``).  Taking the predicted step at once instead of
    many small ones saves the refactorisations in between.

    Parameters
    ----------
    previous, current : (n_poles (m,) int, residual (m,) float) or None
    tol : float
    """
    n, r = current
    if previous is None:
        return n.copy()
    n0, r0 = previous
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.log(r0 / r) / (np.sqrt(n) - np.sqrt(n0))
        target = (np.sqrt(n) + np.log(r / tol) / rate) ** 2
    ok = (n > n0) & (r > tol) & (r0 > r) & np.isfinite(target)
    return np.where(ok, np.minimum(np.ceil(np.where(ok, target, 0.0)), MAX_GROWTH * n), n).astype(int)


def fit(cage: Cage, biharmonic: bool, tol: float, max_columns: int, max_steps: int = 10) -> Fit:
    """Fit all coordinate columns of ``cage`` adaptively to the boundary residual ``tol``.

    Parameters
    ----------
    cage : Cage
    biharmonic : bool
    tol : float
        Target for the largest residual on the check set (values and, biharmonic, the scaled
        normal derivatives; see :func:`residuals`).
    max_columns : int
        Upper bound of the real basis size: no step grows the basis beyond it.
    max_steps : int
        Adaptive steps at most.

    Returns
    -------
    Fit
        The step with the smallest residual.
    """
    v, centre, scale = _normalised(cage)
    sign = 1.0 if cage.is_ccw else -1.0
    m = len(v)
    geometry = Geometry(v, sign, int(np.argmax(v.real)))
    ell = local_lengths(v)
    normals = 1j * sign * (np.roll(v, -1) - v) / np.abs(np.roll(v, -1) - v)
    wedge = wedge_exponents(v, sign, biharmonic,
                            WEDGE_BOUND if biharmonic else HARMONIC_WEDGE_BOUND)
    # re-entrant vertices carry the strong singularities; convex ones start with fewer poles
    n_poles = np.where(interior_angles(v, sign) > np.pi, START_POLES, START_POLES_CONVEX)
    edge_density = np.zeros(m)
    start_degree = START_DEGREE_BIHARMONIC if biharmonic else START_DEGREE
    degree = start_degree
    history, best, previous = [], None, None
    for step in range(max_steps):
        ep, es, eo, et = edge_poles(v, sign, ell, edge_density)
        # fitting samples around every edge pole's foot, at its own scale
        c = np.abs(np.roll(v, -1) - v)
        offsets = np.array([-2.0, -1.0, -0.5, -0.25, 0.25, 0.5, 1.0, 2.0])
        around = [[np.zeros(0)] * m, [np.zeros(0)] * m]  # fitting, check (between them)
        for j in np.unique(eo):
            sel = eo == j
            for k, factor in enumerate((1.0, 0.75)):
                tt = (et[sel, None] + factor * offsets[None, :] * (es[sel, None] / c[j])).ravel()
                # clear of the vertices (their own clusters sample there)
                around[k][j] = tt[(tt > 1e-6) & (tt < 1.0 - 1e-6)]
        samples = Samples(v, sign, ell, n_poles, degree, SAMPLES_PER_POLE, extra=around[0])
        check = Samples(v, sign, ell, n_poles, degree, CHECK_DENSITY * SAMPLES_PER_POLE,
                        nearest=CHECK_NEAREST, extra=around[1])
        vp, vs, vo = _poles(v, sign, ell, n_poles)
        basis = Basis(geometry, arnoldi(samples.z, degree), np.concatenate([vp, ep]),
                      np.concatenate([vs, es]), np.concatenate([vo, eo]), biharmonic, *wedge)
        A, b = _system(basis, samples, biharmonic)
        rows = A.shape[0]
        x = _exact_promises(basis, _solve(A, b, overwrite=True), v, normals, biharmonic)
        rv, rn = residuals(basis, x, check, biharmonic)
        total = float(rv.max() if rn is None else max(rv.max(), rn.max()))
        entry = {"poles": int(n_poles.sum()), "max_poles": int(n_poles.max()),
                 "edge_poles": len(ep), "degree": degree,
                 "columns": basis.n_columns, "rows": rows, "value": float(rv.max()),
                 "normal": None if rn is None else float(rn.max())}
        worst = int(np.argmax(rv)) if rn is None or rv.max() >= rn.max() else None
        if worst is None:
            off = np.flatnonzero(check.code != ON_VERTEX)
            worst = int(off[np.argmax(rn)])
        entry["worst"] = (int(check.vertex_near[worst]), float(check.distance[worst]))
        history.append(entry)
        if best is None or total < best[0]:
            best = (total, basis, x, entry)
        if total <= tol:
            break
        if len(history) >= 4 and total > 0.5 * min(
                max(h["value"], h["normal"] or 0.0) for h in history[:-3]):
            break  # stagnation: three steps without halving the residual
        # Where the check set misses the tolerance: near a vertex (within its pole reach) the
        # vertex gets more poles; in the middle of an edge, the edge gets more edge poles.
        r = rv if rn is None else np.concatenate([rv, rn])
        near = check.vertex_near if rn is None else np.concatenate(
            [check.vertex_near, check.vertex_near[check.code != ON_VERTEX]])
        dist = check.distance if rn is None else np.concatenate(
            [check.distance, check.distance[check.code != ON_VERTEX]])
        edge = check.edge if rn is None else np.concatenate(
            [check.edge, check.edge[check.code != ON_VERTEX]])
        bad = r > tol
        within = dist <= ell[near]
        at_vertex = bad & within
        mid = bad & ~at_vertex
        grow_v = np.zeros(m, dtype=bool)
        grow_v[near[at_vertex]] = True
        grow_e = np.zeros(m, dtype=bool)
        grow_e[edge[mid]] = True
        vertex_residual = np.zeros(m)
        np.maximum.at(vertex_residual, near[within], r[within])
        small = np.ceil(np.sqrt(n_poles) + 2).astype(int)
        large = np.maximum(small, predicted_poles(previous, (n_poles, vertex_residual), tol) - n_poles)
        previous = (n_poles, vertex_residual)
        grown_edge = np.where(grow_e, np.maximum(EDGE_DENSITY, EDGE_GROWTH * edge_density),
                              edge_density)
        new_edge_poles = len(edge_poles(v, sign, ell, grown_edge)[0]) - len(ep)
        for increment in (large, small):  # the predicted step, or the small one if it is too big
            grown = n_poles + np.where(grow_v, increment, 0)
            new_degree = int(max(degree + 2, np.ceil(3.0 * np.sqrt(grown.max())) + start_degree - 6))
            estimate = basis.n_columns + (4 if biharmonic else 2) * (
                int((grown - n_poles).sum() + new_edge_poles) + new_degree - degree)
            if estimate <= max_columns:
                break
        if estimate > max_columns:
            break
        n_poles, edge_density, degree = grown, grown_edge, new_degree
    total, basis, x, entry = best
    return Fit(basis, x, centre, scale, {"value": entry["value"], "normal": entry["normal"]}, history)


def evaluate(fit: Fit, points: np.ndarray, code, index, order: int, expand: bool = True):
    """Columns of the fitted coordinates at points (original coordinates), in chunks of
    bounded memory.

    Interior points are evaluated from Taylor expansions on boxes where those are accurate
    (:mod:`coords.lightning.expansion`), the others term by term; ``expand=False`` evaluates
    every point term by term.

    Returns
    -------
    list of (N, C) arrays: values, then (order >= 1) d/dx, d/dy, then (order 2) xx, xy, yy,
    with derivatives in original units and β columns in normalised units (times ``scale``
    gives β).
    """
    z = ((points[:, 0] + 1j * points[:, 1]) - fit.centre) / fit.scale
    basis = fit.basis
    X = basis.full_coefficients(fit.coefficients)
    parts = 1 + 2 * (order >= 1) + 3 * (order >= 2)
    out = [np.empty((len(z), X.shape[1])) for _ in range(parts)]
    direct = np.arange(len(z))
    inside = np.flatnonzero(code == INSIDE)
    if expand and inside.size >= expansion.MIN_POINTS:
        c = expansion.complex_coefficients(X)
        done = np.zeros(len(z), dtype=bool)
        for rows, centre, radius, (sF, sG) in expansion.expanded_boxes(basis, c, z[inside],
                                                                         CHUNK_FLOATS):
            rows = inside[rows]
            done[rows] = True
            # complex series of F and G and the combined h, all parts: bounded sub-chunks
            for part in _chunks(len(rows), 8 * parts * X.shape[1], 1):
                sub = rows[part]
                t = (z[sub] - centre) / radius
                F = None if sF is None else expansion.series(sF, t, radius, order)
                h = basis._h(z[sub], F, expansion.series(sG, t, radius, order), order)
                for d in range(parts):
                    out[d][sub] = h[d].real
        direct = np.flatnonzero(~done)
    for part in _chunks(len(direct), X.shape[0], parts):
        rows = direct[part]
        cols = basis.interleaved_columns(z[rows], code[rows], index[rows], order)
        for d, col in enumerate(cols):
            out[d][rows] = col @ X
    for d in range(1, len(out)):
        out[d] /= fit.scale ** (1 if d <= 2 else 2)
    return out
