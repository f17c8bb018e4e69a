"""Where the boundary element method puts its virtual vertices.

The consistent BEM (:mod:`coords.bem.consistent`) represents Δu piecewise linearly and
∂Δu/∂n piecewise constantly on sub-edges, so the sub-edges must be short where those densities
vary quickly: everywhere on the scale of the cage (a maximum length), and more finely where two
parts of the boundary come close, across a narrow neck or near a sharp vertex, where the
coordinates change on the scale of the gap.  The vertex singularities themselves are taken out
analytically (:mod:`coords.bem.corners`), so no grading toward ordinary vertices is needed.

Sizes are chosen per boundary point as

    size(x) = min(h, max(κ · gap(x), h / GAP_FLOOR)),

where ``gap(x)`` is the distance from x to the boundary parts that do not touch x's edge, plus
the adjacent edges at a vertex sharper than 90° or more reflex than 270° (there the two edges
themselves face each other across a thin wedge).  Each edge is cut so that every sub-edge is at
most ``size`` long.
"""

from __future__ import annotations

import numpy as np

from ..cage import Cage

#: Sub-edges are never shorter than h / GAP_FLOOR (a neck narrower than that is resolved only to
#: that size).
GAP_FLOOR = 16.0
#: Vertices sharper than this (interior angle, or 2π minus it, radians) count their adjacent
#: edges as facing parts of the boundary.
SHARP_ANGLE = np.pi / 2
#: Samples per edge used to measure the gap.
_SAMPLES = 257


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
    v, e, lengths = cage.vertices, cage.edges, cage.edge_lengths
    m = cage.m
    theta = cage.interior_angles
    sharp = (theta < SHARP_ANGLE) | (theta > 2 * np.pi - SHARP_ANGLE)
    ts = np.linspace(0.0, 1.0, _SAMPLES)
    out = []
    for j in range(m):
        x = v[j] + ts[:, None] * e[j]
        gap = np.full(_SAMPLES, np.inf)
        for k in range(m):
            if k == j:
                continue
            if k == (j + 1) % m and not sharp[(j + 1) % m]:
                continue
            if k == (j - 1) % m and not sharp[j]:
                continue
            a, d = v[k], e[k]
            s = np.clip((x - a) @ d / (d @ d), 0.0, 1.0)
            gap = np.minimum(gap, np.linalg.norm(x - (a + s[:, None] * d), axis=1))
        size = np.minimum(max_length, np.maximum(gap_factor * gap, max_length / GAP_FLOOR))
        # number of sub-edges needed up to each sample: ∫ dt |e| / size(t)
        density = lengths[j] / size
        cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(ts))])
        count = max(min_per_edge, int(np.ceil(cumulative[-1] - 1e-9)))
        targets = np.arange(count) * cumulative[-1] / count
        out.append(np.interp(targets, cumulative, ts))
    return out
