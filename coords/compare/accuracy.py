"""What the accuracy studies and tests compare on: cages by name, the points next to the
boundary and the vertices, and the boundary residuals of paper Eq. (7).

* :func:`cage_named`: a built-in polygon or ``rand<seed>_<m>``, the first well-shaped random
  simple polygon (:func:`coords.shapes.random.first_well_shaped`) drawn with that seed;
* :func:`band_points`, :func:`bisector_points`, :func:`reflex_corner_points`: where to compare;
* :func:`edge_residuals`: the Hermite boundary conditions away from the vertices.
"""

from __future__ import annotations

import numpy as np

import coords
from coords import shapes


def cage_named(name: str) -> coords.Cage:
    """The built-in polygon ``name`` (:data:`coords.shapes.BUILTIN`); for ``rand<seed>_<m>``,
    the first well-shaped random simple polygon of m vertices drawn with ``seed`` (edges and
    clearances >= 1% of the diameter, angles >= 5°); for ``flower<m>``, ``shapes.flower(m)``
    (the built-in ``flower`` has 100 vertices).

    Raises
    ------
    ValueError
        For a malformed ``rand`` name or an unknown built-in one (listing the built-in names).
    """
    if isinstance(name, str) and name.startswith("rand"):
        try:
            seed, m = map(int, name[4:].split("_"))
        except ValueError:
            raise ValueError(f"cage name {name!r}: expected rand<seed>_<m>, e.g. rand0_8") from None
        if m < 3 or seed < 0:
            raise ValueError(f"cage name {name!r}: expected seed >= 0 and m >= 3")
        return coords.Cage(shapes.random.first_well_shaped(seed, m))
    if isinstance(name, str) and name.startswith("flower") and name[6:].isdigit():
        return coords.Cage(shapes.flower(int(name[6:])))
    return coords.Cage(shapes.builtin.vertices(name))


def bisector_points(cage: coords.Cage, distance: float) -> np.ndarray:
    """(k, 2) points on the inner bisector of each vertex at boundary distance ``distance``
    (vertices whose bisector never reaches that distance are skipped)."""
    out = []
    for j in range(cage.m):
        direction = cage.tangents[j] - cage.tangents[j - 1]
        if np.linalg.norm(direction) < 1e-12:
            direction = cage.normals[j]
        direction = direction / np.linalg.norm(direction)
        if not cage.contains((cage.vertices[j] + 1e-9 * cage.diameter * direction)[None])[0]:
            direction = -direction
        lo, hi = 0.0, cage.diameter
        for _ in range(60):  # largest step along the bisector still closer than `distance`
            mid = 0.5 * (lo + hi)
            p = (cage.vertices[j] + mid * direction)[None]
            if cage.contains(p)[0] and cage.boundary_distance(p)[0] < distance:
                lo = mid
            else:
                hi = mid
        p = (cage.vertices[j] + lo * direction)[None]
        if cage.contains(p, boundary=False)[0] and abs(cage.boundary_distance(p)[0] - distance) < 1e-3 * distance:
            out.append(p[0])
    return np.array(out).reshape(-1, 2)


def band_points(cage: coords.Cage, seed: int = 5):
    """The points the accuracy studies compare at: 400 random ones at >= 2% of the diameter
    from the boundary and, at each vertex, the points on its bisector at exactly 2% and 8%
    (:func:`bisector_points`: the hardest ones).

    Returns
    -------
    points : (N, 2) float
    rel : (N,) float
        Their boundary distance relative to the diameter.
    """
    pts = cage.sample_interior(4000, seed=seed, oversample=3)
    rel = cage.boundary_distance(pts) / cage.diameter
    pts = np.vstack([pts[rel >= 0.02][:400], bisector_points(cage, 0.02 * cage.diameter),
                     bisector_points(cage, 0.08 * cage.diameter)])
    return pts, cage.boundary_distance(pts) / cage.diameter


def reflex_corner_points():
    """The L and 97 points 0.1, 0.2 and 0.35 from its reflex corner (1, 1), >= 0.04 from the
    boundary.

    Returns
    -------
    cage : Cage
    points : (97, 2) float
    """
    cage = coords.Cage(shapes.l_shape())
    angles = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    pts = np.concatenate([[1.0, 1.0] + r * np.column_stack([np.cos(angles), np.sin(angles)])
                          for r in (0.1, 0.2, 0.35)])
    keep = cage.contains(pts, boundary=False)
    keep[keep] = cage.boundary_distance(pts[keep]) > 0.04
    return cage, pts[keep]


#: parameters of the Neumann samples, inside [0.3, 0.7] and off the sub-edge nodes
EDGE_PARAMETERS = np.array([0.3013, 0.4027, 0.5041, 0.6053, 0.6967])


def edge_residuals(scheme, ts=EDGE_PARAMETERS) -> dict:
    """Paper Eq. (7) away from the vertices, max over all columns and the edge samples ``ts``
    of every edge: ``alpha_hat`` |α - hat|, ``beta`` |β|/|e|, and the boundary limits
    ``dalpha_dn`` |e|·|∂α_i/∂n| and ``dbeta_dn`` |∂β_j/∂n - δ_ij|."""
    cage = scheme.cage
    pts, edge, t = cage.edge_points(ts)
    res = scheme(pts, derivatives=1)
    normal = cage.normals[edge]
    dalpha = np.einsum("nmk,nk->nm", res.grad_alpha, normal) * cage.edge_lengths[edge][:, None]
    dbeta = np.einsum("nmk,nk->nm", res.grad_beta, normal)
    dbeta[np.arange(len(pts)), edge] -= 1.0
    return {"alpha_hat": float(np.abs(res.alpha - cage.hat_functions(edge, t)).max()),
            "beta": float(np.abs(res.beta / cage.edge_lengths).max()),
            "dalpha_dn": float(np.abs(dalpha).max()), "dbeta_dn": float(np.abs(dbeta).max())}
