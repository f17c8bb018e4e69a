r"""Local expansions of coordinate functions on dyadic boxes of interior points, shared by the
lightning schemes (:mod:`coords.lightning.expansion`) and the BEM schemes (:mod:`coords.bem.scheme`).

Every coordinate function is harmonic or biharmonic in the open cage and singular only on its
boundary (or on branch cuts that run through the exterior).  On a disk ``|z - c| < d`` clear of
the boundary it is therefore a convergent series, the real part of Goursat's form
``z̄ F(z) + G(z)`` (harmonic: ``G`` alone) with ``F``, ``G`` analytic Taylor series converging
like ``(|z - c| / d)^n``.  The points are binned into dyadic boxes of the normalised frame
(the cage lies in ``|z| <= 1``), coarsest first (:func:`dyadic_boxes`); a box of half-diagonal
r is tried if ``r <= ratio · d`` (d the distance from its centre to the boundary), and a
scheme-specific fit returns its scaled coefficients, or None when an a-posteriori check on the
decay of the coefficients fails, in which case the box's points go on to its children.  Points
left over (near the boundary, or in boxes with too few points to repay the fit) are evaluated
term by term by the scheme.

Two fits share this:

* the lightning schemes know ``F`` and ``G`` themselves and take their Taylor coefficients from
  one circle by an FFT (:mod:`coords.lightning.expansion`, evaluated with :func:`series`);
* the BEM schemes know only the real function u.  For a biharmonic u in polar coordinates
  about c, with ``t = (z - c) / r = s e^{iθ}``,

      u = Σ_n (α_n + β_n s²) s^{|n|} e^{inθ},   α_{-n} = conj(α_n), β_{-n} = conj(β_n)

  (the real part of ``t̄ · t B(t) + A(t)``: Goursat's form in the box's scaled variable).  The
  Fourier coefficients of u on two concentric circles s = 1 and s = λ (:data:`OUTER`), by the
  trapezoid rule (one FFT each), give ``U_n(1) = α_n + β_n`` and
  ``U_n(λ) = λ^n (α_n + β_n λ²)``, so per mode the 2 x 2 solve

      β_n = (λ^{-n} U_n(λ) - U_n(1)) / (λ² - 1),     α_n = U_n(1) - β_n

  (:func:`circle_coefficients`); :func:`shift_series` re-expands such a series about another
  centre (a parent box's far field about its child's, the BEM's multilevel far field).  The
  2 x 2 solve is well conditioned where it is used: a rounding error
  ε in ``U_n(1)`` moves the series at ``s <= 1`` by at most ``ε λ² / (λ² - 1)``, and one in
  ``U_n(λ)`` by at most ``ε / (λ² - 1)``.  A harmonic u needs only the first circle
  (``α_n = U_n(1)``, β = 0).  Evaluation (:func:`circle_series`) is one real matrix product
  per box.  Values only: derivatives of these series amplify the rounding of the circle values
  by n / r per order, so schemes evaluate derivatives term by term.
"""

from __future__ import annotations

from typing import Callable, Iterator

import numpy as np

#: Finest box level (box side 2 / 2^level in the normalised frame, where the cage lies in
#: |z| <= 1).
FINEST_LEVEL = 9


def morton_order(z: np.ndarray) -> np.ndarray:
    """(N,) permutation that sorts normalised points z along the Z-order (Morton) curve of the
    dyadic boxes of :func:`dyadic_boxes`: every box at every level is then a run of
    consecutive points, so that chunks of consecutive points hold whole boxes."""
    bits = 16
    q = [np.clip(np.floor((a + 1.0) / 2.0 * 2**bits), 0, 2**bits - 1).astype(np.uint64)
         for a in (z.real, z.imag)]
    key = np.zeros(len(z), dtype=np.uint64)
    for b in range(bits):
        for k, a in enumerate(q):  # x bits below y bits, as the box keys count (ix, iy)
            key |= ((a >> np.uint64(b)) & np.uint64(1)) << np.uint64(2 * b + 1 - k)
    return np.argsort(key, kind="stable")


def segment_distances(z: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N, S) distances from points z (N,) to the segments a-b (S,), all complex; a segment of
    length 0 is its end point."""
    e = (b - a)[None, :]
    w = z[:, None] - a[None, :]
    den = np.where(np.abs(e) > 0, np.abs(e) ** 2, 1.0)
    t = np.clip((w * np.conj(e)).real / den, 0.0, 1.0)
    return np.abs(w - t * e)


def boundary_distances(vertices: np.ndarray, z: np.ndarray) -> np.ndarray:
    """(N,) distance from each point z (complex) to the edges of the polygon ``vertices``
    ((m,) complex), in the same units."""
    return segment_distances(z, vertices, np.roll(vertices, -1)).min(axis=1)


def dyadic_boxes(vertices: np.ndarray, z: np.ndarray, fit: Callable, *, ratio: float,
                 min_points: int, finest_level: int = FINEST_LEVEL,
                 max_points: int | None = None, prepare: Callable | None = None) -> Iterator:
    """Dyadic boxes of interior points with their accepted expansions, coarsest first.

    At each level (box side 2 / 2^level) the boxes that hold ``min_points`` of the remaining
    points and whose half-diagonal r is at most ``ratio`` times their centre's distance to the
    boundary are passed to ``fit``; the points of the boxes it accepts are done, the others go
    on to the next level.

    Parameters
    ----------
    vertices : (m,) complex
        The cage's vertices in the normalised frame (inside ``|z| <= 1``).
    z : (N,) complex
        Normalised points strictly inside the cage.
    fit : callable
        ``fit(centres, radius)`` with centres (B,) complex and the common half-diagonal r
        returns B expansions, None for a box whose check fails; it batches its own work.
    ratio : float
        Largest r / (distance from the centre to the boundary) tried.
    min_points : int
        Boxes with fewer remaining points are not tried (their fit would not pay).
    finest_level : int
    max_points : int, optional
        Also try the boxes nearer the boundary than ``ratio`` allows that hold at most this
        many points (for a fit that evaluates the near boundary's part directly).
    prepare : callable, optional
        ``prepare(centres, radius)``, called at each level before ``fit`` with every box that
        holds ``min_points`` of the remaining points (tried or not): these are the boxes whose
        descendants may be tried later, so a multilevel fit can build its parents' work here
        (the boxes passed to ``fit`` are among them).

    Yields
    ------
    rows, centre, radius, expansion
        (n_b,) indices into z, the box's centre (complex) and half-diagonal, and what ``fit``
        returned for it.
    """
    rest = np.arange(len(z))
    for level in range(1, finest_level + 1):
        if rest.size < min_points:
            return
        side = 2.0 / 2**level
        ix = np.floor((z[rest].real + 1.0) / side).astype(np.int64)
        iy = np.floor((z[rest].imag + 1.0) / side).astype(np.int64)
        keys, inverse, counts = np.unique(ix * (2**level + 1) + iy, return_inverse=True,
                                          return_counts=True)
        full = np.flatnonzero(counts >= min_points)
        if full.size == 0:
            continue
        kx, ky = keys[full] // (2**level + 1), keys[full] % (2**level + 1)
        centres = -1.0 + side * (kx + 0.5) + 1j * (-1.0 + side * (ky + 0.5))
        radius = side / np.sqrt(2.0)
        if prepare is not None:
            prepare(centres, radius)
        # the box holds an inside point, so r < d puts its centre (and the disk) inside
        near = radius <= ratio * boundary_distances(vertices, centres)
        if max_points is not None:
            near |= counts[full] <= max_points
        full, centres = full[near], centres[near]
        if full.size == 0:
            continue
        order = np.argsort(inverse, kind="stable")
        starts = np.concatenate([[0], np.cumsum(counts)])
        done = np.zeros(len(keys), dtype=bool)
        for k, centre, e in zip(full, centres, fit(centres, radius)):
            if e is not None:
                done[k] = True
                yield rest[order[starts[k]:starts[k + 1]]], complex(centre), radius, e
        rest = rest[~done[inverse]]


def power_table(t: np.ndarray, k: int) -> np.ndarray:
    """(n, k) complex powers ``t^0 … t^(k-1)`` of the scaled points t (a running product)."""
    powers = np.empty((len(t), k), dtype=complex)
    powers[:, 0] = 1.0
    if k > 1:
        powers[:, 1:] = t[:, None]
        np.cumprod(powers[:, 1:], axis=1, out=powers[:, 1:])
    return powers


def series(s: np.ndarray, t: np.ndarray, radius: float, order: int):
    """A scaled analytic series ``Σ_n s_n t^n`` and its complex derivatives (with respect to
    ``z = centre + radius · t``) at t (|t| <= 1): list of (n, C) complex."""
    k = s.shape[0]
    powers = power_table(t, k)
    out = [powers @ s]
    n = np.arange(k)
    for d in range(1, order + 1):
        # d-th derivative: Σ n(n-1)..(n-d+1) s_n t^(n-d) / r^d
        falling = np.ones(k)
        for j in range(d):
            falling = falling * (n - j)
        out.append((powers[:, : max(k - d, 0)] @ (falling[d:, None] * s[d:])) / radius**d)
    return out


# ---------------------------------------------------------------------------- real functions
#: Points on each circle of the real-function fit (the trapezoid rule resolves modes |n| < P/2).
CIRCLE_POINTS = 96
#: Radius of the second circle over the box's half-diagonal (biharmonic fit): λ.  Larger λ
#: conditions the 2 x 2 solve better (noise gain λ² / (λ² - 1) = 2.8 at 1.25) but puts the
#: circle nearer the boundary, so the box ratio must shrink with it.
OUTER = 1.25
#: Boxes of the real-function fit are tried up to this r / d: the second circle then lies at
#: 0.44 d, and the modes on it decay at least like 0.44^n, to ~1e-13 over the last quarter of
#: the resolved ones (n >= 36 at P = 96).  Measured on the 100-vertex flower (the BEM far
#: field, 512² grid): P = 96 at 0.35 took 30% less time than P = 128 at 0.45, P = 64 at 0.25
#: 40% more (more near sub-edges).
RATIO = 0.35
#: A box is tried if it holds at least this many points: its circles cost 2P term-by-term
#: evaluations (biharmonic).
MIN_POINTS = 4 * CIRCLE_POINTS
#: A box is accepted if the largest coefficient over the last quarter of the resolved modes
#: (every column, on the scale of the data: α and β / diameter) is at most this: there they are
#: the rounding noise of the term-by-term circle values.  The series is cut where the
#: coefficients fall to twice that noise.
TAIL = 1e-12


def circle_nodes(centres: np.ndarray, radius: float, biharmonic: bool,
                 points: int | None = None, outer: float | None = None) -> np.ndarray:
    """(B, K, P) complex nodes of the real-function fit: per box, the circle of radius r and
    (biharmonic, K = 2) the one of radius λ r, P equispaced points each (default
    :data:`CIRCLE_POINTS`, λ :data:`OUTER`)."""
    points = CIRCLE_POINTS if points is None else points
    outer = OUTER if outer is None else outer
    unit = np.exp(2j * np.pi * np.arange(points) / points)
    radii = np.array([1.0, outer] if biharmonic else [1.0]) * radius
    return centres[:, None, None] + radii[None, :, None] * unit[None, None, :]


def circle_coefficients(values: np.ndarray, *, outer: float | None = None,
                        tail: float | None = None, scale: np.ndarray | None = None,
                        rounding: np.ndarray | None = None):
    """Scaled coefficients (α_n, β_n) of real (bi)harmonic columns from their circle values,
    or None per box whose check fails (module docstring).

    Parameters
    ----------
    values : (B, K, P, C) float
        Values at :func:`circle_nodes` (K = 2 biharmonic, 1 harmonic) of C columns.
    outer : float, optional
        λ of the nodes (default :data:`OUTER`).
    tail : float, optional
        Acceptance threshold on the last quarter of the modes (default :data:`TAIL`), on the
        scale of the columns times ``scale``.
    scale : (C,) float, optional
        Per-column factor applied for the check only (e.g. 1 / diameter for β columns).
    rounding : (B,) float, optional
        Per box, a bound of the rounding error of the values (scaled like the check): a box
        whose tail is below it is accepted too (its coefficients there are rounding noise
        of values that are sums of large terms).

    Returns
    -------
    list of ``(A, B)`` or None per box: (k, C) complex arrays with the factor 2 of the modes
    n >= 1 folded in (B None if harmonic), so that ``u = Re Σ_n (A_n + s² B_n) t^n``.
    """
    outer = OUTER if outer is None else outer
    tail = TAIL if tail is None else tail
    nbox, K, P, _ = values.shape
    half = P // 2  # the Nyquist mode aliases ±P/2: modes 0 .. P/2 - 1 only
    U = np.fft.rfft(values, axis=2)[:, :, :half] / P  # (B, K, half, C)
    if K == 2:
        n = np.arange(half)
        beta = (U[:, 1] * (outer ** -n)[None, :, None] - U[:, 0]) / (outer**2 - 1.0)
        alpha = U[:, 0] - beta
        parts = (alpha, beta)
    else:
        parts = (U[:, 0],)
    weight = np.ones(values.shape[3]) if scale is None else np.asarray(scale, dtype=float)
    mags = np.max([np.abs(p * weight).max(axis=2) for p in parts], axis=0)  # (B, half)
    noise = mags[:, half - half // 4:].max(axis=1)
    fold = np.where(np.arange(half) == 0, 1.0, 2.0)[:, None]
    out = []
    for b in range(nbox):
        if not noise[b] <= (tail if rounding is None else max(tail, rounding[b])):
            out.append(None)
            continue
        k = int(np.flatnonzero(mags[b] > 2.0 * noise[b])[-1]) + 1
        A = parts[0][b, :k] * fold[:k]
        B = parts[1][b, :k] * fold[:k] if K == 2 else None
        out.append((A, B))
    return out


def shift_matrix(k: int, delta: complex, sigma: float) -> np.ndarray:
    """(k, k) complex M with ``Σ_n c_n (δ + σ s)^n = Σ_j (M c)_j s^j`` for polynomials of k
    coefficients: ``M[j, n] = C(n, j) δ^(n-j) σ^j`` (column n holds the coefficients of
    ``(δ + σ s)^n``, built by the recurrence ``(δ + σ s)^n = (δ + σ s)(δ + σ s)^(n-1)``).
    Each column's absolute values sum to ``(|δ| + σ)^n``, so the shift amplifies no rounding
    where ``|δ| + σ <= 1`` (the new disk inside the old one)."""
    M = np.zeros((k, k), dtype=complex)
    M[0, 0] = 1.0
    for n in range(1, k):
        M[:n + 1, n] = delta * M[:n + 1, n - 1]
        M[1:n + 1, n] += sigma * M[:n, n - 1]
    return M


def shift_series(coefficients, delta: complex, sigma: float):
    r"""A series of :func:`circle_coefficients` re-expanded about another centre.

    With the old scaled variable ``t = δ + σ s`` (s the new one: ``δ = (c' - c) / r``,
    ``σ = r' / r``), Goursat's form ``u = Re(g(t) + t̄ f(t))`` with ``g = Σ A_n t^n`` and
    ``f = t Σ B_n t^n`` becomes ``Re(G(s) + s̄ F(s))`` with ``G = g(δ + σ s) + δ̄ f(δ + σ s)``
    and ``F = σ f(δ + σ s)``; the constant term ``F_0`` moves to G as ``conj(F_0) s``
    (``Re(s̄ F_0) = Re(s conj(F_0))``), so that ``u = Re Σ (A'_n + |s|² B'_n) s^n`` with
    ``A' = G`` and ``B'_n = F_{n+1}``.  Exact for the truncated polynomials (one degree more);
    accurate wherever the old series is, i.e. for a new disk ``|s| <= 1`` inside ``|t| <= 1``.

    Parameters
    ----------
    coefficients : (A, B)
        (k, C) complex each, B None if harmonic (:func:`circle_coefficients`).
    delta : complex
        The new centre in the old scaled variable.
    sigma : float
        New radius / old radius.

    Returns
    -------
    (A', B')
        (k + 1, C) complex each (B' None if harmonic; harmonic series keep k coefficients).
    """
    A, B = coefficients
    k = A.shape[0]
    if B is None:
        return shift_matrix(k, delta, sigma) @ A, None
    g = np.zeros((k + 1, A.shape[1]), dtype=complex)
    g[:k] = A
    f = np.zeros_like(g)
    f[1:] = B
    M = shift_matrix(k + 1, delta, sigma)
    Mf = M @ f
    G = M @ g + np.conj(delta) * Mf
    F = sigma * Mf
    G[1] += np.conj(F[0])
    Bn = np.zeros_like(G)
    Bn[:k] = F[1:]
    return G, Bn


def add_series(a, b):
    """The sum of two series of :func:`circle_coefficients` about the same centre (the shorter
    padded with zeros)."""
    k = max(a[0].shape[0], b[0].shape[0])

    def pad(c):
        if c is None or c.shape[0] == k:
            return c
        out = np.zeros((k, c.shape[1]), dtype=complex)
        out[:c.shape[0]] = c
        return out

    A = pad(a[0]) + pad(b[0])
    B = None if a[1] is None else pad(a[1]) + pad(b[1])
    return A, B


def circle_series(coefficients, t: np.ndarray) -> np.ndarray:
    """(n, C) values ``Re Σ_n (A_n + |t|² B_n) t^n`` of :func:`circle_coefficients`' series at
    scaled points t (|t| <= 1), as one real matrix product."""
    A, B = coefficients
    k = A.shape[0]
    powers = power_table(t, k)
    # Re(p c) = Re p Re c - Im p Im c
    blocks = [powers.real, powers.imag]
    coef = [A.real, -A.imag]
    if B is not None:
        s2 = (t.real**2 + t.imag**2)[:, None]
        blocks += [s2 * powers.real, s2 * powers.imag]
        coef += [B.real, -B.imag]
    return np.hstack(blocks) @ np.vstack(coef)


__all__ = ["FINEST_LEVEL", "CIRCLE_POINTS", "OUTER", "RATIO", "MIN_POINTS", "TAIL", "morton_order",
           "segment_distances", "boundary_distances", "dyadic_boxes", "power_table", "series",
           "circle_nodes", "circle_coefficients", "shift_matrix", "shift_series", "add_series",
           "circle_series"]
