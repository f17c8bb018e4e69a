r"""The lightning basis: Goursat terms built from polynomials, clustered poles and vertex logs.

Every biharmonic function in a simply connected domain is ``u = Re(z̄ F(z) + G(z))`` with F, G
analytic (Goursat); every harmonic one is ``u = Re G(z)``.  A basis *term* is one complex
function ``h = z̄ F + G`` (F = 0 for the harmonic basis); a complex coefficient ``c`` gives
``Re(c h) = Re c · Re h - Im c · Im h``, so each term contributes the two real columns
``Re h``, ``Im h`` of the least-squares matrix.  The terms, in normalised coordinates
``z = (x - centre) / scale`` (complex):

* **polynomials** ``q_k`` of degree k = 0..n, orthogonalised on the fitting samples by Arnoldi
  ("Vandermonde with Arnoldi", Brubeck, Nakatsukasa & Trefethen, SIAM Rev. 2021): the
  recurrence ``H[k, k-1] q_k = z q_{k-1} - Σ_{j<k} H[j, k-1] q_j`` is stored and replayed at
  any point, with its derivatives;
* **poles** ``s / (z - p)`` outside the cage, clustered exponentially toward every vertex along
  its exterior bisector (Gopal & Trefethen, PNAS 2019); ``s = |p - v|`` keeps them O(1);
* **vertex logs** ``(z - v_k) ℓ_k(z)``, ``ℓ_k = log(z - v_k)`` on a branch analytic inside
  the cage.  With the edge logs ``L_j = log((z - v_{j+1}) / (z - v_j))``, whose cut is edge j
  itself, and ``Λ(z) = log(v_h - z) + iπ`` at the vertex h of largest x (cut: the ray from v_h
  toward +x, outside the cage), ``ℓ_k = Λ - Σ_{j=k}^{h-1} L_j`` (indices mod m) is such a
  branch.  These terms carry the vertex singularities ``Xφ``, ``Yφ`` that every coordinate
  has, because its boundary data change slope (hats) or jump (β data) at every vertex
  (``shared`` notes, bem-accuracy: ``u ≈ a + bX + cY + c₁Xφ + c₂Yφ``); they vanish at their
  vertex and are continuous on the closed cage.

For the biharmonic basis every polynomial, pole and log appears twice: as G (``h = φ``) and
as F (``h = (z̄ - v̄) φ`` with v the term's vertex, or ``z̄ q_k``).  Redundant real columns
of the Goursat null space (``F → F + iCz + a``, ``G → G - ā z + b``) are left out: F = q_0
entirely and ``Im(z̄ q_1)``; for G, ``Im q_0 = 0``.

Values on the boundary are the inner limits: on edge j the argument of ``L_j`` is ``+π``
(counter-clockwise cage) or ``-π`` (clockwise); at vertex i the limit is taken along edge i
(every term is continuous at the vertices, so the limit does not depend on the direction).

Derivatives: with ``∂_z h = z̄ F' + G'`` and ``∂_z̄ h = F``,
``h_x = z̄F' + G' + F``, ``h_y = i(z̄F' + G' - F)``, ``h_xx = z̄F'' + G'' + 2F'``,
``h_yy = -(z̄F'' + G'') + 2F'``, ``h_xy = i(z̄F'' + G'')``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import ON_EDGE, ON_VERTEX

#: Exponent σ of the tapered exponential clustering of poles, ``s_i = ℓ exp(-σ(√N - √i))``
#: (Gopal & Trefethen 2019 use σ = 4).
CLUSTERING = 4.0
#: Nearest pole to its vertex, relative to the local length ℓ.  The vertex logs and corner
#: modes carry the strong singularities; what is left is smooth on scales below this, and
#: poles closer than it only cost precision (they are cancelled by their neighbours).
NEAREST_POLE = 1e-6


def pole_distances(n_poles: int, scale: float) -> np.ndarray:
    """(n_poles,) distances of a vertex's poles from it, ``scale · exp(-σ(√N - √i))``,
    i = 1..N, with σ reduced from :data:`CLUSTERING` where that keeps the nearest pole at
    :data:`NEAREST_POLE` · scale."""
    i = np.arange(1, n_poles + 1)
    sigma = CLUSTERING
    if n_poles > 1:
        sigma = min(sigma, np.log(1.0 / NEAREST_POLE) / (np.sqrt(n_poles) - 1.0))
    return scale * np.exp(-sigma * (np.sqrt(n_poles) - np.sqrt(i)))


def arnoldi(z: np.ndarray, degree: int) -> np.ndarray:
    """Hessenberg matrix of the Arnoldi orthogonalisation of 1, z, ..., z^degree on samples z.

    Parameters
    ----------
    z : (K,) complex
        Fitting samples (normalised coordinates).
    degree : int

    Returns
    -------
    H : (degree + 1, degree) complex
        ``H[k, k-1] q_k = z q_{k-1} - Σ_{j<k} H[j, k-1] q_j`` with ``q_0 = 1`` and
        ``mean(|q_k|²) = 1`` on the samples.
    """
    K = len(z)
    Q = np.empty((K, degree + 1), dtype=complex)
    Q[:, 0] = 1.0
    H = np.zeros((degree + 1, degree), dtype=complex)
    for k in range(1, degree + 1):
        v = z * Q[:, k - 1]
        for _ in range(2):  # twice is enough (Gram-Schmidt re-orthogonalisation)
            coef = Q[:, :k].conj().T @ v / K
            v = v - Q[:, :k] @ coef
            H[:k, k - 1] += coef
        H[k, k - 1] = np.linalg.norm(v) / np.sqrt(K)
        Q[:, k] = v / H[k, k - 1]
    return H


def arnoldi_polynomials(z: np.ndarray, H: np.ndarray, order: int):
    """Replay the Arnoldi recurrence at points z: q_k and its first ``order`` derivatives.

    Returns
    -------
    list of (N, n + 1) complex arrays: ``[q, q', q'']`` up to ``order``.
    """
    n = H.shape[1]
    out = [np.empty((len(z), n + 1), dtype=complex) for _ in range(order + 1)]
    out[0][:, 0] = 1.0
    for d in range(1, order + 1):
        out[d][:, 0] = 0.0
    for k in range(1, n + 1):
        h = H[:k, k - 1]
        scale = 1.0 / H[k, k - 1]
        prev = [q[:, :k] @ h for q in out]
        out[0][:, k] = (z * out[0][:, k - 1] - prev[0]) * scale
        for d in range(1, order + 1):
            # d-th derivative of z q_{k-1}: z q^{(d)} + d q^{(d-1)}
            out[d][:, k] = (z * out[d][:, k - 1] + d * out[d - 1][:, k - 1] - prev[d]) * scale
    return out


@dataclass(frozen=True)
class Geometry:
    """The normalised cage the basis lives on.

    Attributes
    ----------
    vertices : (m,) complex
        ``(v - centre) / scale`` in the caller's order.
    sign : float
        +1 for a counter-clockwise cage, -1 for a clockwise one (side of the interior).
    hull_vertex : int
        The vertex h of largest x, where the branch cut of Λ leaves the cage.
    """

    vertices: np.ndarray
    sign: float
    hull_vertex: int

    @property
    def m(self) -> int:
        return len(self.vertices)

    def edge_angles(self, z, code, index):
        """(N, m) arguments ``A_j = arg((z - v_{j+1}) / (z - v_j))`` with the inner limits.

        ``code, index`` are :meth:`coords.Cage.classify` codes for z (``ON_EDGE``,
        ``ON_VERTEX`` and the edge or vertex index).  On edge j, ``A_j = sign·π``; at vertex i (limit along edge i),
        ``A_i = sign·π`` and ``A_{i-1} = arg(e_i / e_{i-1})``.
        """
        v = self.vertices
        a, b = v[None, :], np.roll(v, -1)[None, :]
        w = (z[:, None] - b) * np.conj(z[:, None] - a)
        A = np.arctan2(w.imag, w.real)
        on_edge = np.flatnonzero(code == ON_EDGE)
        A[on_edge, index[on_edge]] = self.sign * np.pi
        on_vertex = np.flatnonzero(code == ON_VERTEX)
        if on_vertex.size:
            i = index[on_vertex]
            e = np.roll(v, -1) - v
            A[on_vertex, i] = self.sign * np.pi
            A[on_vertex, (i - 1) % self.m] = np.angle(e[i] / e[(i - 1) % self.m])
        return A

    def vertex_logs(self, z, code, index):
        """ℓ_k(z) for every vertex k (module docstring), and ``z - v_k``.

        Returns
        -------
        ell : (N, m) complex
            ``log|z - v_k| + i Im ℓ_k``; ``-inf`` real part where z = v_k.
        dz : (N, m) complex
            ``z - v_k``.
        """
        v, m, h = self.vertices, self.m, self.hull_vertex
        A = self.edge_angles(z, code, index)
        # Im ℓ_k = arg(v_h - z) - Σ_{j=k}^{h-1} A_j: suffix sums in the order starting at h
        order = (h + np.arange(m)) % m
        suffix = np.cumsum(A[:, order[::-1]], axis=1)[:, ::-1]  # suffix[:, r] = Σ_{s>=r} A[order[s]]
        # Im Λ with Λ = log(v_h - z) + iπ, a branch of log(z - v_h), so that exp(ℓ_k) = z - v_k
        lam = np.angle(v[h] - z) + np.pi
        at_h = np.flatnonzero((code == ON_VERTEX) & (index == h))
        if at_h.size:  # limit along edge h: arg(-e_h) + π
            lam[at_h] = np.angle(-(v[(h + 1) % m] - v[h])) + np.pi
        im = np.empty_like(A)
        im[:, order] = lam[:, None] - suffix
        dz = z[:, None] - v[None, :]
        with np.errstate(divide="ignore"):
            ell = np.log(np.abs(dz)) + 1j * im
        return ell, dz





def _powers(ell, at_vertex, exponent, order, inverse=None):
    """(z - v)^μ = exp(μ ℓ) and its derivatives; 0 at the vertex (Re μ > 0).

    One complex exponential serves every order: ``(z - v)^(μ-d) = (z - v)^μ (z - v)^(-d)``
    (``inverse`` = 1 / (z - v) where given, else computed), the same relative rounding as
    ``exp((μ - d) ℓ)`` at a third of the cost."""
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        power = np.exp(exponent * ell)
        out = [np.where(at_vertex, 0.0, power)]
        if order >= 1:
            inv = 1.0 / np.exp(ell) if inverse is None else inverse
            factor = np.ones_like(exponent)
            for d in range(1, order + 1):
                factor = factor * (exponent - (d - 1))
                power = power * inv
                out.append(factor * power)
    return out


def _harmonic_powers(ell, at_vertex, exponent, vertex, order, inverse):
    """:func:`_powers` for the harmonic corner exponents ν = kπ/θ of :func:`wedge_exponents`
    (``coords.lightning.fit``), integer multiples of their vertex's first one π/θ (if π/θ is
    an integer, so are all its multiples and none is kept): ``(z - v)^(kπ/θ)`` as the k-th
    power of ``(z - v)^(π/θ)``, one exponential per vertex instead of one per term.  Other
    exponents go to :func:`_powers`."""
    start = np.r_[True, vertex[1:] != vertex[:-1]] if vertex.size else np.zeros(0, bool)
    first = np.flatnonzero(start)
    owner = np.cumsum(start) - 1
    nu = exponent.real
    base = nu[first][owner] if vertex.size else nu
    k = np.rint(nu / base).astype(int) if vertex.size else np.zeros(0, int)
    if (vertex.size == 0 or np.any(exponent.imag != 0) or k.max() > 16
            or np.any(np.abs(k * base - nu) > 1e-12 * nu)):
        return _powers(ell, at_vertex, exponent, order, inverse)
    with np.errstate(invalid="ignore", over="ignore"):
        unit = np.exp(nu[first][None, :] * ell[:, first])[:, owner]
        power = unit.copy()
        for j in range(2, int(k.max()) + 1):
            more = np.flatnonzero(k >= j)
            power[:, more] *= unit[:, more]
    out = [np.where(at_vertex, 0.0, power)]
    if order >= 1:
        factor = np.ones_like(exponent)
        with np.errstate(invalid="ignore", over="ignore"):
            for d in range(1, order + 1):
                factor = factor * (exponent - (d - 1))
                power = power * inverse
                out.append(factor * power)
    return out


@dataclass(frozen=True)
class Basis:
    """A lightning basis on a normalised cage (see the module docstring).

    Attributes
    ----------
    geometry : Geometry
    H : (n + 1, n) complex
        Arnoldi recurrence of the polynomial part (degree n).
    poles : (P,) complex
        Pole positions (normalised coordinates), outside the cage.
    pole_scale : (P,) float
        ``|p - v|`` for each pole's vertex v.
    pole_vertex : (P,) int
        Vertex each pole belongs to.
    biharmonic : bool
        Goursat terms (F and G) or harmonic ones (G only).
    wedge_vertex : (W,) int
    wedge_exponent : (W,) complex
        Corner modes: ``(z - v)^μ`` (harmonic, μ = ν) or ``(z - v)^(1+λ)`` and
        ``(z̄ - v̄)(z - v)^λ`` (biharmonic, λ a clamped-wedge eigenvalue) at vertex v.
    """

    geometry: Geometry
    H: np.ndarray
    poles: np.ndarray
    pole_scale: np.ndarray
    pole_vertex: np.ndarray
    biharmonic: bool
    wedge_vertex: np.ndarray
    wedge_exponent: np.ndarray

    @property
    def degree(self) -> int:
        return self.H.shape[1]

    @property
    def n_columns(self) -> int:
        """Number of real columns."""
        return int(self.keep_mask().sum())

    def _families(self):
        """Term families in column order: (name, count, Goursat, keep pattern per [Re, Im])."""
        n, P, m, W = self.degree, len(self.poles), self.geometry.m, len(self.wedge_vertex)
        fam = [("poly", n + 1, False), ("pole", P, False), ("wedge", W, False)]
        if self.biharmonic:
            fam += [("zbar_poly", n, True), ("zbar_pole", P, True), ("zbar_wedge", W, True),
                    ("vertex", 2 * m, True)]
        else:
            fam += [("vertex", m, False)]
        return fam

    def keep_mask(self) -> np.ndarray:
        """(2T,) bool over the interleaved [Re h, Im h] columns of :meth:`terms`: False for
        the redundant ``Im q_0`` and ``Im(z̄ q_1)`` and, biharmonic, the ``Re`` halves of the
        vertex terms (module docstring)."""
        keep = []
        for name, count, _ in self._families():
            k = np.ones((count, 2), dtype=bool)
            if name in ("poly", "zbar_poly") and count:
                k[0, 1] = False
            if name == "vertex" and self.biharmonic:
                k[:, 0] = False
            keep.append(k.ravel())
        return np.concatenate(keep)

    def terms(self, z, code, index, order: int):
        """The complex terms h and their derivatives at points z.

        Parameters
        ----------
        z : (N,) complex
            Normalised points inside or on the cage.
        code, index : (N,) int
            :meth:`coords.Cage.classify` output for the points.
        order : {0, 1, 2}

        Returns
        -------
        list of (N, T) complex arrays: ``[h]``, ``[h, h_x, h_y]`` or
        ``[h, h_x, h_y, h_xx, h_xy, h_yy]``, T terms in the order of :meth:`_families`.
        """
        return self._fill(z, code, index, order)

    def _fill(self, z, code, index, order: int, normal=None):
        """:meth:`terms` (or, with ``normal``, ``[h, ∂h/∂n]``) written block by block into
        preallocated arrays: no zero blocks, no concatenation."""
        blocks = self._goursat_blocks(z, code, index, order)
        widths = [(G if G is not None else F)[0].shape[1] for F, G, _ in blocks]
        parts = 2 if normal is not None else 1 + 2 * (order >= 1) + 3 * (order >= 2)
        out = [np.empty((len(z), sum(widths)), dtype=complex) for _ in range(parts)]
        start = 0
        for (F, G, anchor), w in zip(blocks, widths):
            self._h_into([a[:, start:start + w] for a in out], z, F, G, order, anchor, normal)
            start += w
        return out

    def goursat(self, z, code, index):
        """The Goursat parts of every term, ``h = z̄ F + G``, at points z (no derivatives).

        Returns
        -------
        F : (N, T) complex or None
            None for the harmonic basis (F = 0).
        G : (N, T) complex
        """
        blocks = self._goursat_blocks(z, code, index, 0)
        def g_part(f, g, a):  # h = z̄ F + (G̃ - ā F)
            if g is None:
                return np.zeros_like(f[0]) if a is None else -np.conj(a)[None, :] * f[0]
            return g[0] if f is None or a is None else g[0] - np.conj(a)[None, :] * f[0]
        G = np.concatenate([g_part(*b) for b in blocks], axis=1)
        if not self.biharmonic:
            return None, G
        F = np.concatenate([np.zeros_like(g[0]) if f is None else f[0] for f, g, _ in blocks],
                           axis=1)
        return F, G

    def goursat_sums(self, z, code, index, c):
        """``(F @ c, G @ c)`` with F, G of :meth:`goursat`, without forming F and G.

        Each term family's functions are multiplied by their own coefficients only (F is 0 for
        the G families, G̃ for the z̄ families), and a function that is both a G term and an
        anchored F term (the poles: ``G = φ`` and ``G = -ā φ``) is multiplied once by the
        stacked coefficients.

        Parameters
        ----------
        z, code, index
            As for :meth:`terms`.
        c : (T, C) complex
            Coefficients of the terms (``coords.lightning.expansion.complex_coefficients``).

        Returns
        -------
        Fc : (N, C) complex or None
            None for the harmonic basis.
        Gc : (N, C) complex
        """
        groups = {}  # id of a function array -> [array, F coefficients, G coefficients]

        def add(array, cf, cg):
            entry = groups.setdefault(id(array), [array, None, None])
            for i, x in ((1, cf), (2, cg)):
                if x is not None:
                    entry[i] = x if entry[i] is None else entry[i] + x

        start = 0
        for f, g, a in self._goursat_blocks(z, code, index, 0):
            width = (g if g is not None else f)[0].shape[1]
            cb = c[start:start + width]
            if g is not None:
                add(g[0], None, cb)
            if f is not None:
                add(f[0], cb, None if a is None else -np.conj(a)[:, None] * cb)
            start += width
        C = c.shape[1]
        Fc = np.zeros((len(z), C), dtype=complex) if self.biharmonic else None
        Gc = np.zeros((len(z), C), dtype=complex)
        for array, cf, cg in groups.values():
            if cf is not None and cg is not None:
                both = array @ np.hstack([cf, cg])
                Fc += both[:, :C]
                Gc += both[:, C:]
            elif cf is not None:
                Fc += array @ cf
            else:
                Gc += array @ cg
        return Fc, Gc

    def _goursat_blocks(self, z, code, index, order: int):
        """Per term family, ``(F, G̃, a)``: lists of the analytic parts and their complex
        derivatives up to ``order`` (F or G̃ None where it is 0) of ``h = (z̄ - ā) F + G̃``, with a
        the terms' vertex (or None: a = 0), in the order of :meth:`_families`.  Anchoring z̄ at
        the vertex keeps ``(z̄ - v̄) F'`` accurate next to it: the unanchored ``z̄ F' - v̄ F'``
        loses ``eps |v| |F'|`` (1e-10 at 2e-7 from a vertex when F' ~ 1/(z - v))."""
        v = self.geometry.vertices
        q = arnoldi_polynomials(z, self.H, order)
        r = 1.0 / (z[:, None] - self.poles[None, :])
        s = self.pole_scale[None, :]
        sr = s * r
        pole = [sr]
        if order >= 1:
            pole.append(-sr * r)
        if order >= 2:
            pole.append(-2.0 * pole[1] * r)
        ell, dz = self.geometry.vertex_logs(z, code, index)
        at = dz == 0
        wk = self.wedge_vertex
        mu = self.wedge_exponent + (1.0 if self.biharmonic else 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            inverse = 1.0 / dz[:, wk] if order >= 1 and wk.size else None
        if self.biharmonic:
            # (z - v)^λ once; (z - v)^(1+λ) = (z - v)(z - v)^λ, its derivatives
            # (1+λ)(z - v)^λ and (1+λ)λ(z - v)^(λ-1)
            lam = _powers(ell[:, wk], at[:, wk], self.wedge_exponent, order, inverse)
            wedge = [dz[:, wk] * lam[0]] + [mu * a for a in lam[:order]]
        else:
            wedge = _harmonic_powers(ell[:, wk], at[:, wk], self.wedge_exponent, wk, order,
                                     inverse)
        blocks = [(None, q, None), (None, pole, None), (None, wedge, None)]
        if self.biharmonic:
            # (z̄ - v̄) φ: F = φ, G̃ = 0 (anchored at v)
            blocks += [([a[:, 1:] for a in q], None, None),
                       (pole, None, v[self.pole_vertex]),
                       (lam, None, v[wk])]
            # x' ℓ and y' ℓ (x' + i y' = z - v): Im parts are x'φ and y'φ.  With
            # x' = ((z - v) + (z̄ - v̄))/2 and y' = ((z - v) - (z̄ - v̄))/2i:
            with np.errstate(invalid="ignore", divide="ignore"):
                L = [np.where(at, 0.0, ell), 1.0 / dz, -1.0 / dz**2][: order + 1]
                dzl = [np.where(at, 0.0, dz * ell), ell + 1.0, 1.0 / dz][: order + 1]
                # anchored at v: x' ℓ = (z̄ - v̄) ℓ/2 + (z - v) ℓ/2, y' ℓ = (z̄ - v̄) iℓ/2 - i(z - v) ℓ/2
                n = len(z)
                # the x' and y' terms of each vertex side by side
                blocks.append(([np.stack([0.5 * b, 0.5j * b], axis=2).reshape(n, -1) for b in L],
                               [np.stack([0.5 * a, -0.5j * a], axis=2).reshape(n, -1) for a in dzl],
                               np.repeat(v, 2)))
        else:
            with np.errstate(invalid="ignore", divide="ignore"):
                dzl = [np.where(at, 0.0, dz * ell), ell + 1.0, 1.0 / dz][: order + 1]
            blocks.append((None, dzl, None))
        return blocks

    @staticmethod
    def _h(z, F, G, order, anchor=None):
        """h = (z̄ - ā)F + G and its x/y derivatives from F, G and their complex derivatives
        (``anchor`` a, one per term, or None: a = 0; F or G None: 0)."""
        width = (G if G is not None else F)[0].shape
        out = [np.empty(width, dtype=complex) for _ in range(1 + 2 * (order >= 1) + 3 * (order >= 2))]
        Basis._h_into(out, z, F, G, order, anchor)
        return out

    @staticmethod
    def _h_into(out, z, F, G, order, anchor=None, normal=None):
        """:meth:`_h` into the arrays ``out``; with ``normal`` (N,) complex unit vectors,
        ``[h, ∂h/∂n]`` with ``∂h/∂n = n ∂_z h + n̄ ∂_z̄ h`` (= n_x h_x + n_y h_y)."""
        n = None if normal is None else normal[:, None]
        if F is None:
            out[0][...] = G[0]
            if order >= 1:
                if n is not None:
                    np.multiply(G[1], n, out=out[1])
                    return
                out[1][...] = G[1]
                np.multiply(G[1], 1j, out=out[2])
            if order >= 2:
                out[3][...] = G[2]
                np.multiply(G[2], 1j, out=out[4])
                np.negative(G[2], out=out[5])
            return
        zb = np.conj(z)[:, None] if anchor is None else np.conj(z[:, None] - anchor[None, :])
        np.multiply(zb, F[0], out=out[0])
        if G is not None:
            out[0] += G[0]
        if order >= 1:
            a = zb * F[1]
            if G is not None:
                a += G[1]
            if n is not None:
                np.multiply(a, n, out=out[1])
                out[1] += F[0] * np.conj(n)
                return
            np.add(a, F[0], out=out[1])
            a -= F[0]
            np.multiply(a, 1j, out=out[2])
        if order >= 2:
            b = zb * F[2]
            if G is not None:
                b += G[2]
            np.add(b, 2 * F[1], out=out[3])
            np.multiply(b, 1j, out=out[4])
            np.subtract(2 * F[1], b, out=out[5])

    def real_columns(self, z, code, index, order: int, normal=None):
        """Real least-squares columns and their derivatives.

        Parameters
        ----------
        z, code, index, order
            As for :meth:`terms`.
        normal : (N,) complex, optional
            With ``order = 1``: return the values and the derivative along ``normal`` (a unit
            vector per point) instead of the x and y derivatives.

        Returns
        -------
        list of (N, n_columns) float arrays, in the order of :meth:`terms` (or ``[u, ∂u/∂n]``).
        """
        keep = self.keep_mask()
        return [np.ascontiguousarray(h[:, keep])
                for h in self.interleaved_columns(z, code, index, order, normal)]

    def interleaved_columns(self, z, code, index, order: int, normal=None):
        """All 2T real columns ``[Re h_0, Im h_0, Re h_1, ...]`` without the mask of
        :meth:`keep_mask`: the complex terms viewed as floats, no copy.  Multiply by
        :meth:`full_coefficients` (zero rows for the left-out columns).

        Returns
        -------
        list of (N, 2T) float arrays, as :meth:`real_columns`.
        """
        if normal is not None and order != 1:
            raise ValueError(f"normal needs order=1, got order={order!r}")
        return [a.view(np.float64) for a in self._fill(z, code, index, order, normal)]

    def full_coefficients(self, coefficients: np.ndarray) -> np.ndarray:
        """(2T, C) coefficients of :meth:`interleaved_columns` from the (n_columns, C) ones of
        :meth:`real_columns` (zero rows for the left-out columns)."""
        keep = self.keep_mask()
        out = np.zeros((len(keep), coefficients.shape[1]))
        out[keep] = coefficients
        return out

    def polynomial_columns(self) -> np.ndarray:
        """(n_columns, 3) float: coefficients of the functions 1, Re z and Im z in the real
        columns (they are Arnoldi terms: ``z = H[1,0] q_1 + H[0,0]``)."""
        H = self.H
        E = np.zeros((self.n_columns, 3))
        # the kept columns start with Re q_0, Re q_1, Im q_1
        h10, h00 = H[1, 0].real, H[0, 0]
        E[0] = [1.0, h00.real, h00.imag]
        E[1, 1] = h10
        E[2, 2] = h10
        return E
