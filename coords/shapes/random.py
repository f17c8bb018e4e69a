"""Random simple polygons, including non-star-shaped ones (for property tests and studies).

``random_simple_polygon(rng, m)`` connects m random points in random order and removes every
crossing by 2-opt moves (reversing the chain between two crossing edges strictly shortens the
tour, so this terminates), which yields general simple polygons, often neither convex nor
star-shaped.  ``well_shaped`` rejects polygons whose smallest edge, vertex-edge clearance or
angle is so small that any scheme would be ill-conditioned.
"""

from __future__ import annotations

import numpy as np

from ..geometry import point_segment_distance, segments_cross


def untangle(points: np.ndarray, order=None) -> np.ndarray:
    """(m, 2) vertices of a simple polygon through ``points`` (m, 2), visited first in ``order``
    (default: as given), with every crossing removed by 2-opt moves.  A deterministic function
    of its input, so a hypothesis strategy that draws the points shrinks them."""
    pts = np.asarray(points, dtype=float)
    m = len(pts)
    order = np.arange(m) if order is None else np.array(order)
    changed = True
    while changed:
        changed = False
        for i in range(m - 1):
            # edge (i, i+1) against the later, non-adjacent edges (j, j+1), in order of j; a
            # move changes edge i's far end, so the scan resumes after j with the new edge
            start, stop = i + 2, (m if i > 0 else m - 1)
            while start < stop:
                j = np.arange(start, stop)
                hit = np.flatnonzero(segments_cross(pts[order[i]], pts[order[i + 1]],
                                                    pts[order[j]], pts[order[(j + 1) % m]]))
                if not hit.size:
                    break
                first = int(j[hit[0]])
                order[i + 1:first + 1] = order[i + 1:first + 1][::-1]
                changed = True
                start = first + 1
    return pts[order]


def random_simple_polygon(rng: np.random.Generator, m: int) -> np.ndarray:
    """(m, 2) vertices of a random simple polygon in [0, 1]² (either orientation)."""
    pts = rng.uniform(0.0, 1.0, size=(m, 2))
    return untangle(pts, rng.permutation(m))


def star_polygon(gaps: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """(m, 2) vertices of the star-shaped polygon around the origin whose vertex k sits at
    radius ``radii[k]`` after the angular gaps ``gaps[:k + 1]`` (positive, normalised to 2π);
    if a gap reaches π the angles are made equal, which keeps the origin in the kernel."""
    gaps, radii = np.asarray(gaps, dtype=float), np.asarray(radii, dtype=float)
    m = len(gaps)
    # angular gaps below π keep the origin in the kernel, so the polygon is simple
    theta = np.cumsum(gaps / gaps.sum() * 2 * np.pi)
    if (gaps / gaps.sum() * 2 * np.pi).max() >= np.pi:
        theta = np.linspace(0, 2 * np.pi, m, endpoint=False)
    return np.column_stack([radii * np.cos(theta), radii * np.sin(theta)])


def random_star_polygon(rng: np.random.Generator, m: int) -> np.ndarray:
    """(m, 2) vertices of a random star-shaped polygon around the origin."""
    gaps = rng.uniform(0.2, 1.0, m)
    return star_polygon(gaps, rng.uniform(0.3, 1.0, m))


def well_shaped(v: np.ndarray, min_rel: float = 0.02, min_angle_deg: float = 8.0) -> bool:
    """True if edges, vertex-edge clearances and angles are not degenerate."""
    m = len(v)
    e = np.roll(v, -1, axis=0) - v
    lengths = np.linalg.norm(e, axis=1)
    diam = np.linalg.norm(np.ptp(v, axis=0))
    if diam == 0 or lengths.min() < min_rel * diam:
        return False
    # clearance of every vertex k from the edges j not adjacent to it
    clearance = point_segment_distance(v[:, None], v[None], (v + e)[None])
    k = np.arange(m)
    clearance[k, k] = clearance[k, (k - 1) % m] = np.inf
    if clearance.min() < min_rel * diam:
        return False
    prev = np.roll(e, 1, axis=0)
    cosang = -np.einsum("ij,ij->i", prev, e) / (np.roll(lengths, 1) * lengths)
    angles = np.degrees(np.arccos(np.clip(cosang, -1, 1)))
    return angles.min() > min_angle_deg


def first_well_shaped(seed: int, m: int, min_rel: float = 0.01, min_angle_deg: float = 5.0) -> np.ndarray:
    """(m, 2) vertices: the first general random simple polygon (2-opt untangled, often
    neither convex nor star-shaped) drawn with ``seed`` that passes :func:`well_shaped`.
    Drawing until one passes, instead of rejecting through hypothesis, keeps large m usable."""
    rng = np.random.default_rng(seed)
    while True:
        v = random_simple_polygon(rng, m)
        if well_shaped(v, min_rel, min_angle_deg):
            return v
