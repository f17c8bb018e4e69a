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
At a point of the box the value is that series plus the near
columns evaluated term by term, on the sub-polygons of the near sub-edges only and for the
near vertices' corner functions only; then, as on the term-by-term path, β is scaled to the
user's frame and the rows are projected onto Eqs. 5-6 (:mod:`coords.affine`).

Boxes whose near field holds more than :data:`NEAR_FRACTION` of the sub-edges are not expanded
(their points are evaluated term by term).
"""

from __future__ import annotations

import numpy as np

from .. import expansion
from ..affine import AffineProjection
from .kernels import KernelGeometry, evaluate_basis, value_scratch

#: A box is expanded only if its near field holds at most this fraction of the sub-edges.
NEAR_FRACTION = 0.25
#: Boxes that hold at most this many points are tried even when the boundary is nearer than
#: the far-field radius (their near field is then evaluated term by term); larger ones only
#: when clear of the boundary (they are split otherwise).  On the 512² grids of the 100-vertex
#: flower and a random 40-vertex star (CPU time, one thread, best of 3 interleaved runs, shared
#: machine) 4096 took 1.61 s and 1.92 s, 2048 2.09 s and 2.54 s, 1024 3.79 s and 2.96 s, 8192
#: 2.22 s and 2.20 s.
MAX_POINTS = 4096
#: Length of the segment standing in for each branch cut's final ray (the normalised cage lies
#: in |z| <= 1, every disk of a box within |z| <= 4).
RAY_LENGTH = 8.0

# kernel output blocks (width n each, sub=1, with bubbles) of the consistent system and whether
# each is a vertex function ("v", singular on two sub-edges) or an edge function ("e")
_BLOCKS = {True: "vevee" + "e", False: "eveee"}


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
        seg_a, seg_b, owner = [], [], []
        for i, cut in enumerate(corners.cuts):
            o, t, nn = corners.origin[i], corners.tangent[i], corners.normal[i]
            pts = o + cut.points[:, :1] * t + cut.points[:, 1:] * nn
            u = np.cos(cut.direction) * t + np.sin(cut.direction) * nn
            ends = np.vstack([pts, pts[-1] + RAY_LENGTH / self.to_box * u]) * self.to_box
            zc = ends[:, 0] + 1j * ends[:, 1]
            seg_a.append(zc[:-1])
            seg_b.append(zc[1:])
            owner.append(np.full(len(zc) - 1, i))
        self.cut_a, self.cut_b = np.concatenate(seg_a), np.concatenate(seg_b)
        self.cut_owner = np.concatenate(owner)
        self.corner_vertex = corners.column_vertices()
        self.K = system.K_kernel
        self.Kc = system.K_corner
        self.absK, self.absKc = np.abs(self.K), np.abs(self.Kc)
        m = cage.m
        self.check_scale = np.ones(2 * m if self.biharmonic else m)
        # β / diameter in the user's frame: β_raw × scale / diameter
        self.check_scale[m:] = system.scale / cage.diameter

    # ------------------------------------------------------------------ near sets
    def near(self, centre: complex, radius: float):
        """The near field of a box (box frame): the sub-edges within ``radius / RATIO`` of
        ``centre``, the vertex functions on them and the vertices whose corner functions'
        singular sets come that near.

        Returns
        -------
        (rows, runs, vertices) or None
            ``rows`` the kernel block's near columns (rows of ``K``); ``runs`` per contiguous
            run of the sub-edges they need, (first sub-edge, number of sub-edges, [(column of
            the run's kernel output, row of K)]); ``vertices`` the near corner vertices.  None
            if more than :data:`NEAR_FRACTION` of the sub-edges are near.
        """
        n = self.system.n
        rho = radius / expansion.RATIO
        dist = expansion.segment_distances(np.array([centre]), self.edge_a, self.edge_b)[0]
        E = np.flatnonzero(dist < rho)
        if len(E) > NEAR_FRACTION * n:
            return None
        near_e = np.zeros(n, dtype=bool)
        near_e[E] = True
        near_v = near_e | np.roll(near_e, 1)  # vertex j touches edges j-1 and j
        needed = near_e | np.roll(near_e, 1) | np.roll(near_e, -1)
        rows, runs = [], []
        if needed.any():
            # contiguous runs (cyclically) of the needed edges
            start = np.flatnonzero(needed & ~np.roll(needed, 1))
            for e0 in start:
                length = 0
                while needed[(e0 + length) % n]:
                    length += 1
                L = length + 1  # the run's vertices
                cols = []
                for k, kind in enumerate(self.block_types):
                    block = self.block_offset + k
                    for i in range(L - 1):
                        g = (e0 + i) % n
                        if (kind == "v" and i >= 1 and near_v[g]) or (kind == "e" and near_e[g]
                                                                      and 1 <= i <= L - 3):
                            cols.append((block * L + i, k * n + g))
                runs.append((int(e0), int(length), cols))
                rows += [r for _, r in cols]
        d = expansion.segment_distances(np.array([centre]), self.cut_a, self.cut_b)[0]
        verts = np.unique(self.cut_owner[d < rho])
        return np.array(rows, dtype=np.int64), runs, verts

    # ------------------------------------------------------------------ evaluation
    def _unit(self, z):
        return np.column_stack([z.real, z.imag]) / self.to_box

    def _near_values(self, near, unit_points):
        """(N, C) the near columns' part of the raw coordinates at points."""
        rows, runs, verts = near
        system = self.system
        geom = system._kernel_args
        n = system.n
        out = np.zeros((len(unit_points), self.K.shape[1]))
        code = np.zeros(len(unit_points), dtype=np.int64)
        index = np.full(len(unit_points), -1, dtype=np.int64)
        for e0, length, cols in runs:
            idx = (e0 + np.arange(length + 1)) % n
            sub = KernelGeometry.of(verts=geom.verts[idx], tangents=geom.tangents[idx],
                                    normals=geom.normals[idx], lengths=geom.lengths[idx],
                                    half_ext=geom.half_ext[idx])
            L = len(idx)
            total = (len(_BLOCKS[self.biharmonic])) * L
            buf = np.empty((1, len(unit_points), total))
            B = evaluate_basis(unit_points, code, index, sub, order=0, biharmonic=self.biharmonic,
                               sub=1, out=buf, scratch=value_scratch(len(unit_points), L),
                               bubbles=True)[0]
            local = np.array([c for c, _ in cols], dtype=np.int64)
            krows = np.array([r for _, r in cols], dtype=np.int64)
            out += B[:, local] @ self.K[krows]
        if len(verts):
            corners = system.corners
            args, ccols = corners.subset(verts)
            C = corners.evaluate_subset(args, len(ccols), unit_points)
            out += C @ self.Kc[ccols]
        return out

    def fit(self, centres: np.ndarray, radius: float):
        """Expansions of the far field of boxes (the ``fit`` of :func:`coords.expansion.
        dyadic_boxes`): per box ``(near, coefficients)`` or None."""
        system = self.system
        nears = [self.near(c, radius) for c in centres]
        keep = [b for b, nr in enumerate(nears) if nr is not None]
        out = [None] * len(centres)
        if not keep:
            return out
        nodes = expansion.circle_nodes(centres[keep], radius, self.biharmonic)
        shape = nodes.shape
        unit = self._unit(nodes.ravel())
        code = np.zeros(len(unit), dtype=np.int64)
        index = np.full(len(unit), -1, dtype=np.int64)
        B = system._basis(unit, code, index, 0)[0][:, system.kernel_columns]
        C = system.corners.evaluate(unit, 0)[0]
        per = int(np.prod(shape[1:]))
        values = np.empty((len(keep), per, self.K.shape[1]))
        rounding = np.empty(len(keep))
        for k, b in enumerate(keep):
            rows = slice(k * per, (k + 1) * per)
            rows_k, _, verts = nears[b]
            Bk = B[rows].copy()
            Bk[:, rows_k] = 0.0
            Ck = C[rows].copy()
            if len(verts):
                Ck[:, np.isin(self.corner_vertex, verts)] = 0.0
            values[k] = Bk @ self.K + Ck @ self.Kc
            # rounding bound of those sums, eps Σ |terms|, on every 8th node
            few = slice(None, None, 8)
            sizes = np.abs(Bk[few]) @ self.absK + np.abs(Ck[few]) @ self.absKc
            rounding[k] = np.finfo(float).eps * (sizes * self.check_scale).max()
        coefficients = expansion.circle_coefficients(values.reshape(*shape, -1),
                                                     scale=self.check_scale, rounding=rounding)
        for k, b in enumerate(keep):
            if coefficients[k] is not None:
                out[b] = (nears[b], coefficients[k])
        return out

    def values(self, fitted, centre: complex, radius: float, z: np.ndarray, points: np.ndarray):
        """(α, β) at points of a box (user's frame), β None if harmonic.

        Parameters
        ----------
        fitted : tuple
            What :meth:`fit` returned for the box.
        centre : complex
        radius : float
            The box (box frame).
        z : (N,) complex
            The points in the box frame.
        points : (N, 2) float
            The same points in the user's frame.
        """
        near, coefficients = fitted
        raw = expansion.circle_series(coefficients, (z - centre) / radius)
        raw += self._near_values(near, self._unit(z))
        m = self.cage.m
        alpha = raw[:, :m]
        if not self.biharmonic:
            self.affine.project_in_place(alpha, None, AffineProjection.targets(points, 0)[0])
            return alpha, None
        beta = raw[:, m:] * self.system.scale
        self.affine.project_in_place(alpha, beta, AffineProjection.targets(points, 0)[0])
        return alpha, beta
