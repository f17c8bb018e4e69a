"""Where the boundary element method puts its virtual vertices.

The consistent BEM (:mod:`coords.bem.consistent`) represents Δu piecewise linearly and
∂Δu/∂n piecewise constantly on sub-edges, so the sub-edges must be short where those densities
vary quickly: everywhere on the scale of the cage (a maximum length), on the scale of each edge
(a minimum count per edge: a single coordinate varies on the scale of its own edges), and more
finely where the boundary folds back on itself, across a narrow neck or next to a sharp vertex,
where the coordinates change on the scale of the gap.  The vertex singularities themselves are
taken out analytically (:mod:`coords.singular`), so no grading toward ordinary vertices is
needed.

The gap at a boundary point x is the distance to the nearest boundary point y that is much
farther from x along the boundary than in the plane (arc length > 2 FOLD · |x - y| counts
fully, below FOLD · |x - y| not at all, continuously in between): across a neck, or across the
thin wedge of a vertex sharper than about 2 arcsin(1/FOLD); neighbours along a smooth or
moderately bent boundary do not count.  Sub-edges are then at most

    size(x) = min(h, max(κ · gap(x), h / GAP_FLOOR))

long, with h the largest sub-edge length and κ the gap factor.
"""

from __future__ import annotations

import numpy as np

from ..cage import Cage

#: A boundary point counts toward the gap when it is this many times farther along the
#: boundary than in the plane.
FOLD = 2.0
#: Sub-edges are never shorter than h / GAP_FLOOR (a neck narrower than that is resolved only to
#: that size).
GAP_FLOOR = 16.0
#: Boundary samples per edge used to measure gaps and place sub-edges.
_SAMPLES = 33
#: Entries of the sample distance matrix handled at once (bounded memory).
_BLOCK = 1 << 22


def boundary_gaps(cage: Cage, max_length: float):
    """Gap (module docstring) at equally spaced points of every edge (about three per
    ``max_length`` on the longest edge, between 9 and ``_SAMPLES``).

    Returns
    -------
    ts : (S,) float
        The edge parameters of the samples.
    gaps : (m, S) float
        The gap at each sample (inf where the boundary never folds back).
    """
    samples = int(np.clip(np.ceil(3 * cage.edge_lengths.max() / max_length) + 1, 9, _SAMPLES))
    ts = np.linspace(0.0, 1.0, samples)
    m = cage.m
    pts = (cage.vertices[:, None, :] + ts[None, :, None] * cage.edges[:, None, :]).reshape(-1, 2)
    start = np.concatenate([[0.0], np.cumsum(cage.edge_lengths)[:-1]])
    arc = (start[:, None] + ts[None, :] * cage.edge_lengths[:, None]).ravel()
    perimeter = cage.edge_lengths.sum()
    gaps = np.empty(len(pts))
    rows = max(1, _BLOCK // len(pts))
    for a in range(0, len(pts), rows):
        b = min(len(pts), a + rows)
        dist = np.hypot(pts[a:b, None, 0] - pts[None, :, 0], pts[a:b, None, 1] - pts[None, :, 1])
        along = np.abs(arc[a:b, None] - arc[None, :])
        along = np.minimum(along, perimeter - along)
        # a pair counts fully once it is 2 FOLD times farther along the boundary than in the
        # plane, not at all below FOLD, and in between with its distance stretched by
        # FOLD / (ratio - FOLD): a continuous rule, so that rounding (say, of the arc lengths
        # after relabelling the vertices) cannot switch a pair on or off
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = along / dist
            stretch = np.where(ratio > FOLD, np.maximum(1.0, FOLD / (ratio - FOLD)), np.inf)
            # the same point sampled twice (an edge's end and the next edge's start) is no gap
            same = along <= 1e-9 * perimeter
            gaps[a:b] = np.where(same, np.inf, dist * stretch).min(axis=1)
    return ts, gaps.reshape(m, samples)


def subedge_parameters(cage: Cage, max_length: float, gap_factor: float, min_per_edge: int):
    """Edge parameters of the sub-edge start points.

    Parameters
    ----------
    cage : Cage
        The cage (any frame; lengths are in its units).
    max_length : float
        Largest sub-edge length h.
    gap_factor : float
        κ: sub-edge length relative to the local gap.
    min_per_edge : int
        Every edge gets at least this many sub-edges.

    Returns
    -------
    list of (k_j,) float arrays
        For edge j, increasing parameters in [0, 1) with ``t[0] = 0`` (the edge's start vertex).
    """
    ts, gaps = boundary_gaps(cage, max_length)
    size = np.minimum(max_length, np.maximum(gap_factor * gaps, max_length / GAP_FLOOR))
    # sub-edges needed up to each sample: ∫ |e| / size(t) dt, then equal shares of it
    density = cage.edge_lengths[:, None] / size
    steps = 0.5 * (density[:, 1:] + density[:, :-1]) * np.diff(ts)[None, :]
    cumulative = np.concatenate([np.zeros((cage.m, 1)), np.cumsum(steps, axis=1)], axis=1)
    out = []
    for j in range(cage.m):
        total = cumulative[j, -1]
        count = max(min_per_edge, int(np.ceil(total - 1e-9)))
        out.append(np.interp(np.arange(count) * total / count, cumulative[j], ts))
    return out
