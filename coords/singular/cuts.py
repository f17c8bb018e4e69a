r"""Branch cuts that make the polar angle φ of every cage vertex continuous in the cage.

φ must be continuous over the whole cage, which for a cage that is not star-shaped means a
branch cut that runs from the vertex ``v`` to infinity through the exterior.  Each vertex gets a
cut: a straight ray in its exterior wedge when one misses the polygon, else a polyline through
offset points next to the other vertices (a shortest path in a visibility graph).  With the
cut's points ``P_0 = v, ..., P_K`` and final direction ``u``,

    φ = Σ_k arg((z - P_k)/(z - P_{k+1})) + arg_u(z - P_K) - 2π n_v,

where every term is a principal value (each jumps only across its own segment, the last one only
across the ray ``P_K + s u``) and ``n_v`` makes φ = 0 on edge ``i``.  The value in the cage does
not depend on the cut chosen; only where the jumps sit does.

Everything works in the edge-local coordinates of the vertex's outgoing edge ``i`` (origin
``v``, X along edge ``i``, Y along its inward normal; the same X, Y as the BEM kernels use), so
nothing depends on the cage's orientation.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from ..cage import Cage
from ..geometry import point_segment_distance, segment_distance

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


def _segments_hit(p, q, a, b, tol):
    """(S, E) bool: segment p_s q_s comes within ``tol`` of edge a_e b_e, or crosses it."""
    return segment_distance(p[:, None], q[:, None], a[None], b[None]) <= tol


def _clearances(starts, ends, vertices, skipped=None):
    """(...) distances from the segments ``starts``–``ends`` ((..., 2) each) to the edges of the
    polygon ``vertices`` (0 where a segment crosses one), the edges ``skipped`` ((..., m) bool,
    broadcast against the segments; default none) left out."""
    a, b = vertices, np.roll(vertices, -1, axis=0)
    gaps = segment_distance(*np.broadcast_arrays(starts[..., None, :], ends[..., None, :], a, b))
    if skipped is not None:
        gaps = np.where(skipped, np.inf, gaps)
    return gaps.min(axis=-1)


def _ray_clearances(cage: Cage, vertices, omegas, far):
    """(k, F) distances from the segments v_i + [0, far] (cos ω t_i + sin ω n_i), for the
    vertices i in ``vertices`` and the angles ``omegas`` (k, F) in their outgoing edge's frame,
    to the edges other than their own two (0 if a segment crosses one)."""
    v, t, n, m = cage.vertices, cage.tangents, cage.normals, cage.m
    own = np.asarray(vertices)
    directions = (np.cos(omegas)[..., None] * t[own, None, :]
                  + np.sin(omegas)[..., None] * n[own, None, :])
    starts = np.broadcast_to(v[own, None, :], directions.shape)
    skipped = np.zeros((len(own), 1, m), dtype=bool)
    skipped[np.arange(len(own)), 0, own] = True
    skipped[np.arange(len(own)), 0, (own - 1) % m] = True
    return _clearances(starts, starts + far * directions, v, skipped)


def branch_cuts(cage: Cage) -> list[Cut]:
    """One exterior branch cut per vertex of ``cage`` (module docstring).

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
    # the candidate rays' clearance from the edges other than the vertex's own two (0 where a
    # ray crosses one), vectorised: first the bisector of every vertex, then the other
    # candidates of the vertices whose bisector is not clear enough
    omegas = theta[:, None] + fractions[None, :] * (2 * np.pi - theta[:, None])
    clearances = np.full(omegas.shape, np.nan)
    clearances[:, 0] = _ray_clearances(cage, np.arange(m), omegas[:, :1], far)[:, 0]
    crowded = np.flatnonzero(~(clearances[:, 0] > 0.25 * local_size))
    if len(crowded):
        clearances[crowded, 1:] = _ray_clearances(cage, crowded, omegas[crowded, 1:], far)
    for i in range(m):
        best, best_score = None, 0.0
        for s, omega, clearance in zip(fractions, omegas[i], clearances[i]):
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
    free = _clearances(nodes, nodes + far * out_dir, v) > tol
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
    return point_segment_distance(v[:, None], v[None], np.roll(v, -1, axis=0)[None])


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


__all__ = ["Cut", "branch_cuts", "cut_angle"]
