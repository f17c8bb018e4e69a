"""Map-quality metrics for cage-based deformations (issue: square-to-diamond, bar, L seam).

All functions take plain arrays, so they apply to any map, not only ours.
"""

from __future__ import annotations

import numpy as np

import coords
from coords.deform import cage_map, target_normals


def jacobian_determinants(jacobian: np.ndarray) -> np.ndarray:
    """(N,) det J for (N, 2, 2) Jacobians."""
    return jacobian[:, 0, 0] * jacobian[:, 1, 1] - jacobian[:, 0, 1] * jacobian[:, 1, 0]


def fold_over(jacobian: np.ndarray) -> dict:
    """Minimum det J and the fraction of samples where det J <= 0 (local fold-over)."""
    det = jacobian_determinants(jacobian)
    return {"min_det": float(det.min()), "fold_fraction": float(np.mean(det <= 0))}


def conformal_distortion(jacobian: np.ndarray) -> dict:
    """Ratio of singular values σ_max / σ_min of J (1 = conformal); infinite where folded."""
    sv = np.linalg.svd(jacobian, compute_uv=False)
    det = jacobian_determinants(jacobian)
    ratio = np.where(det > 0, sv[:, 0] / np.maximum(sv[:, 1], 1e-300), np.inf)
    finite = ratio[np.isfinite(ratio)]
    return {"max": float(ratio.max()), "mean": float(finite.mean()) if finite.size else float("inf")}


def boundary_shear(scheme, target, d=None, depth: float = 0.02, ts=(0.25, 0.5, 0.75)) -> np.ndarray:
    """Angle (degrees) between J n_j and the target inward normal, just inside each edge.

    Samples points at parameters ``ts`` along every edge, moved inward by ``depth`` times the
    edge length, and returns the largest angle per edge, shape (m,).  Zero means the map keeps
    the boundary's normal direction (no shear at the boundary).
    """
    cage = scheme.cage
    on, edge, _ = cage.edge_points(ts)
    pts = on + depth * cage.edge_lengths[edge, None] * cage.normals[edge]
    m = cage_map(scheme, pts, target, d, derivatives=1)
    jn = np.einsum("nab,nb->na", m.jacobian, cage.normals[edge])
    nt = target_normals(cage, target)[edge]
    cosang = np.einsum("na,na->n", jn, nt) / np.linalg.norm(jn, axis=1)
    angle = np.degrees(np.arccos(np.clip(cosang, -1, 1)))
    return angle.reshape(cage.m, -1).max(axis=1)


def circle_offset(image: np.ndarray, centre, radius: float) -> dict:
    """Signed radial offset of mapped points from a circle: mean, max |offset|."""
    r = np.linalg.norm(image - np.asarray(centre, dtype=float), axis=1)
    off = r - radius
    return {"mean": float(off.mean()), "max_abs": float(np.abs(off).max())}


def jacobian_jump(j1: np.ndarray, j2: np.ndarray) -> dict:
    """Jump of the Jacobian across a seam: ‖J1 - J2‖_F / mean ‖J‖_F at matched seam points."""
    diff = np.linalg.norm(j1 - j2, axis=(1, 2))
    scale = 0.5 * (np.linalg.norm(j1, axis=(1, 2)) + np.linalg.norm(j2, axis=(1, 2)))
    rel = diff / scale
    return {"max_relative": float(rel.max()), "mean_relative": float(rel.mean())}


def spill_fraction(image: np.ndarray, target) -> float:
    """Fraction of mapped points that land outside the target cage (simple polygon)."""
    inside = coords.Cage(target).contains(image, boundary=True)
    return float(np.mean(~inside))


def self_overlap(image: np.ndarray, triangles: np.ndarray) -> float:
    """Fraction of triangles of a source mesh whose image is inverted (signed area <= 0)."""
    a, b, c = image[triangles[:, 0]], image[triangles[:, 1]], image[triangles[:, 2]]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    return float(np.mean(area <= 0))
