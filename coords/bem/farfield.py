r"""Values of the consistent BEM's coordinates on boxes of interior points: the far field of
the boundary as a local expansion, the near field term by term.

The coordinates are ``u(x) = Σ_c B_c(x) K_c + Σ_f C_f(x) K'_f`` (:class:`~coords.bem.system.
BoundarySystem`): kernel columns ``B_c`` of the sub-edges (a vertex function of the refined
vertex j is singular on sub-edges j-1 and j, the others on their own sub-edge) and corner
functions ``C_f`` of the cage's vertices (singular at the vertex and on its branch cut through
the exterior, :mod:`coords.singular.cuts`).  For a dyadic box of centre c and half-diagonal r
(:func:`coords.expansion.dyadic_boxes`) the *near* columns are those whose singular set comes
within ``ρ = r / RATIO`` of c; the sum of all others, the far field, is (bi)harmonic on the disk
``|x - c| < ρ`` (inside or outside the cage alike), so its values on two circles of radii r and
λr (λr / ρ = 0.56) give its series (:func:`coords.expansion.circle_coefficients`, accepted by
the decay of the coefficients to the rounding noise of the circle values, ``eps Σ |terms|``).
At a point of the box the value is that series plus the near columns evaluated term by term,
on the sub-polygons of the near sub-edges only and for the near vertices' corner functions
only; then, as on the term-by-term path, β is scaled to the user's frame and the rows are
projected onto Eqs. 5-6 (:mod:`coords.affine`).

The far field is built level by level (:class:`Levels`, a downward pass of a fast multipole
method): a box's near set lies inside its parent's (its disk of radius ρ is inside the
parent's, of radius 2ρ), so its far field is the parent's far field plus the columns near the
parent but not near the box (its *interaction list*).  The parent's series is re-expanded
about the box's centre (:func:`coords.expansion.shift_series`: exact for the polynomial,
accurate on the box since the box's disk lies inside the parent's) and only the interaction
list is evaluated on the box's circles and fitted, with its own acceptance check; at the
coarsest level every column is near and the far field is 0.  A box whose interaction fit
fails is fitted directly (every far column on its circles, :meth:`FarField.fit`), and the
children of a box without a series are fitted directly too.  Each accepted part is within its
own check, so the values keep the single-level accuracy: they differ from the term-by-term
ones by the rounding of the term-by-term sums (``tests/test_bem_farfield.py``).

Boxes whose near field holds more than :data:`NEAR_FRACTION` of the sub-edges are not expanded
(their points are evaluated term by term), and a box is split rather than accepted when its
four children cost less to serve (:meth:`Levels.fit`: fewer near columns per point against
their fits, :data:`SERIES_COST`, :data:`FIT_OVERHEAD`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .. import evaluation, expansion
from ..affine import AffineProjection
from .kernels import KernelGeometry, evaluate_basis, value_scratch

#: A box is expanded only if its near field holds at most this fraction of the sub-edges.
NEAR_FRACTION = 0.25
#: Boxes that hold at most this many points are tried even when the boundary is nearer than
#: the far-field radius (their near field is then evaluated term by term); larger ones only
#: when clear of the boundary (they are split otherwise).  Measured with the single-level
#: far field on the 512² grids of the 100-vertex flower and a random 40-vertex star (CPU time,
#: one thread, best of 3 interleaved runs, shared machine): 4096 took 1.61 s and 1.92 s, 2048
#: 2.09 s and 2.54 s, 1024 3.79 s and 2.96 s, 8192 2.22 s and 2.20 s.  With the multilevel
#: far field a tried box is still split when its children are cheaper (:meth:`Levels.fit`).
MAX_POINTS = 4096
#: Boxes that hold fewer points are not tried (:func:`coords.expansion.dyadic_boxes`).
MIN_POINTS = expansion.MIN_POINTS
#: Cost model of :meth:`Levels.fit`, which accepts a tried box only if serving it costs less
#: than serving its four children (they are tried next, or evaluated term by term if they hold
#: fewer than :data:`MIN_POINTS`), in units of one column evaluated at one point: a point's
#: series costs about :data:`SERIES_COST` (its 4k real terms times the outputs, k ~ 28), a
#: box's fit :data:`FIT_OVERHEAD` besides its 2P circle nodes times its interaction columns.
#: Both from the flower's profile (one thread): 2.1 µs per point for the series, 0.042 µs per
#: column and point for the near field, ~1 ms of a fit besides its columns.
SERIES_COST = 50
FIT_OVERHEAD = 24000
#: Length of the segment standing in for each branch cut's final ray (the normalised cage lies
#: in |z| <= 1, every disk of a box within |z| <= 4).
RAY_LENGTH = 8.0
#: The rounding of the circle values is estimated on every this-many-th node (its sums of
#: absolute terms vary slowly around a circle).
ROUNDING_STRIDE = 8

# kernel output blocks (width n each, sub=1, with bubbles) of the consistent system and whether
# each is a vertex function ("v", singular on two sub-edges) or an edge function ("e")
_BLOCKS = {True: "vevee" + "e", False: "eveee"}


class Columns:
    """A set of columns of the coordinates, evaluated on their own: the kernel columns of
    some sub-edges (on the sub-polygons of the sub-edges they need) and the corner functions
    of some vertices, each times its coefficients.

    Built by :meth:`FarField.columns`; :meth:`values` evaluates them.

    Attributes
    ----------
    rows : (c,) int
        The kernel columns chosen (rows of ``K``).
    vertices : (v,) int
        The cage vertices whose corner functions are chosen.
    """

    def __init__(self, far: "FarField", edge: np.ndarray, vertex: np.ndarray, corner: np.ndarray):
        self.far = far
        system = far.system
        n = system.n
        kernel = np.concatenate([vertex if kind == "v" else edge for kind in far.block_types])
        self.rows = np.flatnonzero(kernel)
        self.vertices = np.flatnonzero(corner)
        # sub-edges each chosen column needs: an edge function of sub-edge g those of g-1, g,
        # g+1 (it is exact on a sub-polygon only away from the sub-polygon's ends), a vertex
        # function of vertex g sub-edges g-1 and g
        needed = (edge | np.roll(edge, 1) | np.roll(edge, -1) | vertex | np.roll(vertex, -1))
        self.full = bool(needed.all()) and len(self.rows) > 0
        self.runs = []  # (sub-polygon geometry, its output columns, K rows restricted)
        if self.full:
            self.K_rows = far.K[self.rows]
        elif needed.any():
            geom = system._kernel_args
            starts = np.flatnonzero(needed & ~np.roll(needed, 1))
            stops = np.flatnonzero(needed & ~np.roll(needed, -1))  # last sub-edge of each run
            for e0 in starts:
                # the run's last sub-edge: the first stop at or (cyclically) after e0
                after = stops[stops >= e0]
                e1 = after[0] if len(after) else stops[0] + n
                length = int(e1 - e0 + 1)
                L = length + 1  # the run's vertices
                i = np.arange(L - 1)
                g = (e0 + i) % n
                local, krows = [], []
                for k, kind in enumerate(far.block_types):
                    block = far.block_offset + k
                    ok = (vertex[g] & (i >= 1)) if kind == "v" else (edge[g] & (i >= 1) & (i <= L - 3))
                    local.append(block * L + i[ok])
                    krows.append(k * n + g[ok])
                local, krows = np.concatenate(local), np.concatenate(krows)
                self.runs.append((far.sub_polygon(int(e0), L), local, far.K[krows], krows))
        self.corner = far.corner_subset(corner) if len(self.vertices) else None

    @property
    def empty(self) -> bool:
        return len(self.rows) == 0 and self.corner is None

    def values(self, unit_points: np.ndarray, stride: int = 0):
        """(N, C) the chosen columns' part of the raw coordinates at points (unit frame), and
        with ``stride`` > 0 also (⌈N / stride⌉, C) their sums of absolute terms on every
        stride-th point (for a rounding bound; else None)."""
        far = self.far
        system = far.system
        N = len(unit_points)
        out = np.zeros((N, far.K.shape[1]))
        sizes = np.zeros((len(range(0, N, stride)), far.K.shape[1])) if stride else None
        code = np.zeros(N, dtype=np.int64)
        index = np.full(N, -1, dtype=np.int64)
        if self.full:
            B = system._basis(unit_points, code, index, 0)[0][:, system.kernel_columns][:, self.rows]
            out += B @ self.K_rows
            if stride:
                sizes += np.abs(B[::stride]) @ far.absK[self.rows]
        for sub, local, K_rows, krows in self.runs:
            L = len(sub.verts)
            buf = np.empty((1, N, len(_BLOCKS[far.biharmonic]) * L))
            B = evaluate_basis(unit_points, code, index, sub, order=0, biharmonic=far.biharmonic,
                               sub=1, out=buf, scratch=value_scratch(N, L), bubbles=True)[0]
            B = B[:, local]
            out += B @ K_rows
            if stride:
                sizes += np.abs(B[::stride]) @ far.absK[krows]
        if self.corner is not None:
            args, count, Kc_rows, ccols = self.corner
            C = system.corners.evaluate_subset(args, count, unit_points)
            out += C @ Kc_rows
            if stride:
                sizes += np.abs(C[::stride]) @ far.absKc[ccols]
        return out, sizes


class Near(NamedTuple):
    """A box's near set: boolean masks of the near sub-edges (n,), refined vertices (n,) and
    cage vertices (corner functions, (m,))."""

    edge: np.ndarray
    vertex: np.ndarray
    corner: np.ndarray

    def __and__(self, other: "Near") -> "Near":
        return Near(self.edge & other.edge, self.vertex & other.vertex, self.corner & other.corner)

    def minus(self, other: "Near") -> "Near":
        """The columns near here but not in ``other``."""
        return Near(self.edge & ~other.edge, self.vertex & ~other.vertex, self.corner & ~other.corner)

    def everything(self) -> bool:
        """Whether every column is chosen."""
        return bool(self.edge.all() and self.vertex.all() and self.corner.all())

    def complement(self) -> "Near":
        return Near(~self.edge, ~self.vertex, ~self.corner)


class FarField:
    """Box expansions of a :class:`~coords.bem.consistent.ConsistentSystem` (module docstring).

    Parameters
    ----------
    system : ConsistentSystem
    cage : Cage
        The user's cage (its centroid and radius define the box frame, where it lies in
        ``|z| <= 1``).
    affine : AffineProjection
        The scheme's row projection.
    """

    def __init__(self, system, cage, affine: AffineProjection):
        self.system, self.cage, self.affine = system, cage, affine
        self.biharmonic = system.biharmonic
        n = system.n
        # box frame z = (x - centroid) / radius = 2 × the system's unit frame
        self.to_box = system.scale / cage.radius
        v = system.refined.vertices * self.to_box
        self.edge_a = v[:, 0] + 1j * v[:, 1]
        self.edge_b = np.roll(self.edge_a, -1)
        used = system.kernel_columns
        first, last = used.start // n, used.stop // n
        self.block_types = _BLOCKS[self.biharmonic][first:last]
        self.block_offset = first  # kernel output block of the first used one
        # every corner vertex's singular set: the vertex, its cut's segments, its final ray
        corners = system.corners
        seg_a, seg_b, count = [], [], []
        for i, cut in enumerate(corners.cuts):
            o, t, nn = corners.origin[i], corners.tangent[i], corners.normal[i]
            pts = o + cut.points[:, :1] * t + cut.points[:, 1:] * nn
            u = np.cos(cut.direction) * t + np.sin(cut.direction) * nn
            ends = np.vstack([pts, pts[-1] + RAY_LENGTH / self.to_box * u]) * self.to_box
            zc = ends[:, 0] + 1j * ends[:, 1]
            seg_a.append(zc[:-1])
            seg_b.append(zc[1:])
            count.append(len(zc) - 1)
        self.cut_a, self.cut_b = np.concatenate(seg_a), np.concatenate(seg_b)
        self.cut_first = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64)
        self.corner_vertex = corners.column_vertices()
        self.corner_count = np.bincount(self.corner_vertex, minlength=cage.m)
        self.K = system.K_kernel
        self.Kc = system.K_corner
        self.absK, self.absKc = np.abs(self.K), np.abs(self.Kc)
        self.total_columns = self.K.shape[0] + self.Kc.shape[0]
        self._subs, self._corner_subsets = {}, {}
        m = cage.m
        self.check_scale = np.ones(2 * m if self.biharmonic else m)
        # β / diameter in the user's frame: β_raw × scale / diameter
        self.check_scale[m:] = system.scale / cage.diameter

    #: Entries of each of the two caches below (cleared when full).
    CACHE = 1024

    def sub_polygon(self, e0: int, L: int) -> KernelGeometry:
        """The kernel geometry of the L refined vertices from ``e0`` on (cyclically), cached:
        neighbouring boxes share their runs."""
        key = (e0, L)
        sub = self._subs.get(key)
        if sub is None:
            geom = self.system._kernel_args
            idx = (e0 + np.arange(L)) % self.system.n
            sub = KernelGeometry.of(verts=geom.verts[idx], tangents=geom.tangents[idx],
                                    normals=geom.normals[idx], lengths=geom.lengths[idx],
                                    half_ext=geom.half_ext[idx])
            if len(self._subs) >= self.CACHE:
                self._subs.clear()
            self._subs[key] = sub
        return sub

    def corner_subset(self, corner: np.ndarray) -> tuple:
        """(arguments, column count, Kc rows, columns) of the corner functions of the cage
        vertices ``corner`` ((m,) bool), cached: neighbouring boxes share them."""
        key = corner.tobytes()
        entry = self._corner_subsets.get(key)
        if entry is None:
            args, ccols = self.system.corners.subset(np.flatnonzero(corner))
            entry = (args, len(ccols), self.Kc[ccols], ccols)
            if len(self._corner_subsets) >= self.CACHE:
                self._corner_subsets.clear()
            self._corner_subsets[key] = entry
        return entry

    # ------------------------------------------------------------------ near sets
    def near_sets(self, centres: np.ndarray, radius: float) -> list:
        """The near sets (:class:`Near`) of boxes (box frame): the sub-edges within
        ``radius / RATIO`` of each centre, the refined vertices on them and the cage vertices
        whose corner functions' singular sets come that near."""
        rho = radius / expansion.RATIO
        edge = expansion.segment_distances(centres, self.edge_a, self.edge_b) < rho
        vertex = edge | np.roll(edge, 1, axis=1)  # vertex j touches sub-edges j-1 and j
        cut = expansion.segment_distances(centres, self.cut_a, self.cut_b) < rho
        corner = np.logical_or.reduceat(cut, self.cut_first, axis=1)
        return [Near(e, v, c) for e, v, c in zip(edge, vertex, corner)]

    def columns(self, chosen: Near) -> Columns:
        """The columns of a near set (or of any :class:`Near` selection) to evaluate."""
        return Columns(self, chosen.edge, chosen.vertex, chosen.corner)

    def column_count(self, chosen: Near) -> int:
        """Number of columns of a selection (kernel and corner)."""
        kernel = sum(int((chosen.vertex if kind == "v" else chosen.edge).sum())
                     for kind in self.block_types)
        return kernel + int(self.corner_count[chosen.corner].sum())

    def expandable(self, near: Near) -> bool:
        """Whether a box with this near set is expanded (:data:`NEAR_FRACTION`)."""
        return near.edge.sum() <= NEAR_FRACTION * self.system.n

    def near(self, centre: complex, radius: float):
        """The near columns (:class:`Columns`) of one box, or None if more than
        :data:`NEAR_FRACTION` of the sub-edges are near."""
        (near,) = self.near_sets(np.array([centre]), radius)
        return self.columns(near) if self.expandable(near) else None

    # ------------------------------------------------------------------ fits
    def _unit(self, z):
        return np.column_stack([z.real, z.imag]) / self.to_box

    def fit_columns(self, centres: np.ndarray, radius: float, chosen: list) -> list:
        """Series of some columns of each box on its circles (:func:`coords.expansion.
        circle_coefficients`, the rounding bound ``eps Σ |terms|`` of those columns' sums
        on every :data:`ROUNDING_STRIDE`-th node): per box (A, B), or None where the check
        fails; a zero series for an empty choice.

        Parameters
        ----------
        centres : (B,) complex
        radius : float
        chosen : list of B :class:`Near`
            The columns of each box, all of them singular outside its disk of radius ρ.
        """
        C = self.K.shape[1]
        zero = (np.zeros((1, C), dtype=complex), np.zeros((1, C), dtype=complex)
                if self.biharmonic else None)
        out = [zero] * len(centres)
        sets = [self.columns(c) for c in chosen]
        live = [b for b, s in enumerate(sets) if not s.empty]
        if not live:
            return out
        nodes = expansion.circle_nodes(centres[live], radius, self.biharmonic)
        values = np.empty((len(live),) + nodes.shape[1:] + (C,))
        rounding = np.empty(len(live))
        for k, b in enumerate(live):
            v, sizes = sets[b].values(self._unit(nodes[k].ravel()), ROUNDING_STRIDE)
            values[k] = v.reshape(nodes.shape[1:] + (C,))
            rounding[k] = np.finfo(float).eps * (sizes * self.check_scale).max()
        coefficients = expansion.circle_coefficients(values, scale=self.check_scale,
                                                     rounding=rounding)
        for k, b in enumerate(live):
            out[b] = coefficients[k]
        return out

    def fit(self, centres: np.ndarray, radius: float):
        """Single-level expansions of boxes (every far column on each box's circles; the
        fall-back of :class:`Levels`): per box ``(near columns, coefficients)`` or None (near
        field too large, or the check fails)."""
        nears = self.near_sets(centres, radius)
        keep = [b for b, nr in enumerate(nears) if self.expandable(nr)]
        out = [None] * len(centres)
        fits = self.fit_columns(centres[keep], radius, [nears[b].complement() for b in keep])
        for b, coefficients in zip(keep, fits):
            if coefficients is not None:
                out[b] = (self.columns(nears[b]), coefficients)
        return out

    #: Build the far field level by level (:class:`Levels`); False fits every box on its own
    #: (:meth:`fit`, every far column on its circles: the single-level scheme, kept to
    #: measure against).
    multilevel = True

    def boxes(self, z: np.ndarray) -> list:
        """The accepted boxes of normalised interior points z (box frame), by
        :func:`coords.expansion.dyadic_boxes` with :class:`Levels` as its fit (or :meth:`fit`
        if not :attr:`multilevel`): a list of (rows of z, centre, radius, what :meth:`values`
        takes)."""
        vertices = self.edge_a[self.system.edge_first[:-1]]  # the cage in the box frame
        if self.multilevel:
            levels = Levels(self, z)
            fit, prepare = levels.fit, levels.prepare
        else:
            fit, prepare = self._fit_in_groups, None
        return list(expansion.dyadic_boxes(vertices, z, fit, ratio=expansion.RATIO,
                                           min_points=MIN_POINTS,
                                           max_points=MAX_POINTS, prepare=prepare))

    def _fit_in_groups(self, centres, radius):
        """:meth:`fit` on the evaluation threads, :attr:`Levels.GROUP` boxes per task."""
        out = [None] * len(centres)

        def work(first):
            part = slice(first, first + Levels.GROUP)
            out[part] = self.fit(centres[part], radius)

        evaluation.run_chunks(work, range(0, len(centres), Levels.GROUP))
        return out

    # ------------------------------------------------------------------ evaluation
    def values(self, fitted, centre: complex, radius: float, z: np.ndarray, points: np.ndarray):
        """(α, β) at points of a box (user's frame), β None if harmonic.

        Parameters
        ----------
        fitted : tuple
            What :meth:`fit` (or :class:`Levels`) returned for the box: (near
            :class:`Columns` or the :class:`Near` set they are built from, series).
        centre : complex
        radius : float
            The box (box frame).
        z : (N,) complex
            The points in the box frame.
        points : (N, 2) float
            The same points in the user's frame.
        """
        near, coefficients = fitted
        if isinstance(near, Near):
            near = self.columns(near)
        raw = expansion.circle_series(coefficients, (z - centre) / radius)
        if not near.empty:
            raw += near.values(self._unit(z))[0]
        m = self.cage.m
        alpha = raw[:, :m]
        if not self.biharmonic:
            self.affine.project_in_place(alpha, None, AffineProjection.targets(points, 0)[0])
            return alpha, None
        beta = raw[:, m:] * self.system.scale
        self.affine.project_in_place(alpha, beta, AffineProjection.targets(points, 0)[0])
        return alpha, beta


class _Box(NamedTuple):
    near: Near
    series: tuple | None  # None: no valid far-field series (children fit directly)


class Levels:
    """The multilevel far field of one evaluation (module docstring): ``prepare`` and ``fit``
    of :func:`coords.expansion.dyadic_boxes`.  Keeps the series of the last prepared level
    only (the parents of the next one), and those of the children fitted ahead by
    :meth:`fit` (used, not refitted, when their level is prepared).

    Parameters
    ----------
    far : FarField
    z : (N,) complex
        The points (box frame), to count the points of a tried box's children.
    """

    #: Boxes per thread task of a level's fits.
    GROUP = 4

    def __init__(self, far: FarField, z: np.ndarray):
        self.far = far
        self.z = z
        self.side = None
        self.boxes = {}  # (kx, ky) -> _Box at side self.side
        self.ahead = {}  # (kx, ky) -> _Box at side self.side / 2, fitted by fit()
        self.tally = {}  # radius -> [chained fits tried, failed]

    @staticmethod
    def _keys(centres, side):
        kx = np.rint((centres.real + 1.0) / side - 0.5).astype(np.int64)
        ky = np.rint((centres.imag + 1.0) / side - 0.5).astype(np.int64)
        return list(zip(kx.tolist(), ky.tolist()))

    def _fit_boxes(self, centres, radius, keys, parents, wanted=None) -> list:
        """_Box per box: its near set and its far-field series, the parent's (None: the box
        is fitted directly) shifted plus its interaction list fitted; no series (None) for
        the boxes ``wanted(key, near)`` declines."""
        far = self.far
        side = radius * np.sqrt(2.0)
        nears = far.near_sets(centres, radius)
        if wanted is not None:
            keep = [b for b, (key, near) in enumerate(zip(keys, nears)) if wanted(key, near)]
            boxes = [_Box(near, None) for near in nears]
            if keep:
                fitted = self._fit_boxes(centres[keep], radius, [keys[b] for b in keep],
                                         [parents[b] for b in keep])
                for b, box in zip(keep, fitted):
                    boxes[b] = box
            return boxes
        # a box without a parent series is fitted directly (at the coarsest level the
        # parent is the whole plane, every column near)
        chains = [p is not None and p.series is not None for p in parents]
        chosen = []
        for b, (near, parent) in enumerate(zip(nears, parents)):
            if chains[b]:
                nears[b] = near & parent.near  # within it geometrically; exactly so here
                chosen.append(parent.near.minus(nears[b]))
            else:
                chosen.append(nears[b].complement())
        series = [None] * len(centres)

        tally = self.tally.setdefault(round(radius, 12), [0, 0])  # chained fits, failed

        def work(first):
            part = list(range(first, min(first + self.GROUP, len(centres))))
            use = {}  # per box whether it is fitted chained (else directly)
            for b in part:
                use[b] = chains[b] and not parents[b].near.everything()
                if use[b]:
                    # a chained fit that fails costs a direct one more: worth trying while
                    # the failure rate at this level stays below 1 - its share of the columns
                    share = far.column_count(chosen[b]) / max(1, far.column_count(nears[b].complement()))
                    use[b] = (tally[1] + 1) / (tally[0] + 4) < 1.0 - share
                    if not use[b]:
                        chains[b], chosen[b] = False, nears[b].complement()
            fits = far.fit_columns(centres[part], radius, [chosen[b] for b in part])
            tally[0] += sum(use.values())
            tally[1] += sum(use[b] and fit is None for b, fit in zip(part, fits))
            retry = []
            for b, fit in zip(part, fits):
                if fit is None:
                    if use[b]:
                        retry.append(b)  # a direct fit may pass (its far field cancels)
                    continue
                if chains[b]:
                    delta = (centres[b] - _parent_centre(keys[b], side)) / (radius * 2.0)
                    fit = expansion.add_series(expansion.shift_series(parents[b].series, delta, 0.5), fit)
                series[b] = fit
            if retry:
                again = far.fit_columns(centres[retry], radius, [nears[b].complement() for b in retry])
                for b, fit in zip(retry, again):
                    series[b] = fit

        evaluation.run_chunks(work, range(0, len(centres), self.GROUP))
        return [_Box(near, s) for near, s in zip(nears, series)]

    def prepare(self, centres: np.ndarray, radius: float) -> None:
        """Far-field series of every box of a level that may be tried or have tried
        descendants (those :meth:`fit` fitted ahead are taken as they are)."""
        side = radius * np.sqrt(2.0)
        keys = self._keys(centres, side)
        parents = [None] * len(centres)  # no parent level: direct fits
        ahead = {}
        if self.side is not None and np.isclose(self.side, 2.0 * side):
            parents = [self.boxes.get((kx // 2, ky // 2)) for kx, ky in keys]
            ahead = self.ahead
        todo = [b for b, key in enumerate(keys) if key not in ahead]
        # a box is fitted if it may be accepted or a child of it may be tried
        finest = int(round(2.0 / side)) >= 2 ** expansion.FINEST_LEVEL
        counts = None if finest else self._counts(side / 2.0)

        def wanted(key, near):
            if self.far.expandable(near):
                return True
            kids, _ = self._children(key, side)
            return counts is not None and any(counts[k] >= MIN_POINTS for k in kids)

        fitted = self._fit_boxes(centres[todo], radius, [keys[b] for b in todo],
                                 [parents[b] for b in todo], wanted) if todo else []
        boxes = {key: ahead[key] for key in keys if key in ahead}
        boxes.update({keys[b]: box for b, box in zip(todo, fitted)})
        self.side, self.boxes, self.ahead = side, boxes, {}

    def _counts(self, side):
        """(2^l, 2^l) numbers of points in the boxes of side ``side``."""
        cells = int(round(2.0 / side))
        ix = np.clip(np.floor((self.z.real + 1.0) / side).astype(np.int64), 0, cells - 1)
        iy = np.clip(np.floor((self.z.imag + 1.0) / side).astype(np.int64), 0, cells - 1)
        return np.bincount(ix * cells + iy, minlength=cells * cells).reshape(cells, cells)

    @staticmethod
    def _children(key, side):
        """Keys and centres of the four children of the box ``key`` of side ``side``."""
        kids = [(2 * key[0] + a, 2 * key[1] + b) for a in (0, 1) for b in (0, 1)]
        half = side / 2.0
        centres = np.array([-1.0 + half * (kx + 0.5) + 1j * (-1.0 + half * (ky + 0.5))
                            for kx, ky in kids])
        return kids, centres

    def _split_cost(self, box: _Box, kids, nears, counts, fitted=None) -> float:
        """Cost of serving a box's points by its children (:data:`SERIES_COST`,
        :data:`FIT_OVERHEAD`): a child with fewer than :data:`MIN_POINTS` points, or (once
        ``fitted``) without a series or with too large a near field, is evaluated term by
        term; the others cost their near columns and series per point, and their fits
        unless ``fitted`` (then spent already)."""
        far = self.far
        near_cols = far.column_count(box.near)
        nodes = 2 * expansion.CIRCLE_POINTS if far.biharmonic else expansion.CIRCLE_POINTS
        cost = 0.0
        for key, near in zip(kids, nears):
            n_c = int(counts[key])
            if n_c == 0:
                continue
            near = near & box.near
            child = None if fitted is None else fitted.get(key)
            served = n_c >= MIN_POINTS and far.expandable(near) and (
                fitted is None or (child is not None and child.series is not None))
            if not served:
                cost += n_c * far.total_columns
                continue
            cols = far.column_count(near)
            cost += n_c * (SERIES_COST + cols)
            if fitted is None:
                cost += FIT_OVERHEAD + nodes * (near_cols - cols)
        return cost

    def fit(self, centres: np.ndarray, radius: float) -> list:
        """Per box (tried at the level just prepared) ``(near Columns, series)``, or None if
        it has no series, its near field is too large (:data:`NEAR_FRACTION`) or its
        children are cheaper to serve.  That is judged by :meth:`_split_cost` twice: first
        with the children's fits assumed to pass; if splitting looks cheaper, the children
        are fitted ahead (kept for the next level) and the box is split only if it is still
        cheaper with their outcome."""
        far = self.far
        keys = self._keys(centres, self.side)
        out = [None] * len(centres)
        finest = int(round(2.0 / self.side)) >= 2 ** expansion.FINEST_LEVEL
        own = self._counts(self.side)
        counts = None if finest else self._counts(self.side / 2.0)
        candidates = []  # (b, accept cost, kids, kid centres, kid nears)
        for b, key in enumerate(keys):
            box = self.boxes[key]
            if box.series is None or not far.expandable(box.near):
                continue
            near_cols = far.column_count(box.near)
            out[b] = (box, None)
            if finest or near_cols == 0:
                continue
            accept = int(own[key]) * (SERIES_COST + near_cols)
            kids, kid_centres = self._children(key, self.side)
            nears = far.near_sets(kid_centres, self.side / 2.0 / np.sqrt(2.0))
            if self._split_cost(box, kids, nears, counts) < accept:
                candidates.append((b, accept, kids, kid_centres, nears))
        if candidates:
            # fit the candidates' children that would be tried, in one batch
            todo = [(key, c, self.boxes[keys[b]]) for b, _, kids, kc, nears in candidates
                    for key, c, near in zip(kids, kc, nears)
                    if counts[key] >= MIN_POINTS and far.expandable(near & self.boxes[keys[b]].near)]
            fitted = {}
            if todo:
                boxes = self._fit_boxes(np.array([c for _, c, _ in todo]),
                                        self.side / 2.0 / np.sqrt(2.0),
                                        [k for k, _, _ in todo], [p for _, _, p in todo])
                fitted = {k: box for (k, _, _), box in zip(todo, boxes)}
            for b, accept, kids, _, nears in candidates:
                box = self.boxes[keys[b]]
                if self._split_cost(box, kids, nears, counts, fitted) < accept:
                    out[b] = None
                    self.ahead.update({k: fitted[k] for k in kids if k in fitted})
        # the near columns are built in values(), on the evaluation threads
        return [None if o is None else (o[0].near, o[0].series) for o in out]


def _parent_centre(key, side):
    """Centre (box frame) of the parent of the box ``key`` = (kx, ky) of side ``side``."""
    kx, ky = key[0] // 2, key[1] // 2
    return -1.0 + 2 * side * (kx + 0.5) + 1j * (-1.0 + 2 * side * (ky + 0.5))
