"""Map-quality metrics for cage-based deformations (the square-to-diamond, bar and L-seam experiments).

All functions take plain arrays (points already mapped, Jacobians already evaluated), so they
apply to any map, not only ours; building the map (``coords.deform.cage_map``) is the caller's
job.  Jacobians follow ``coords.deform.CageMap``: ``J[n, a, b] = ∂f_a / ∂x_b``; an argument
``jacobian`` is always such an (N, 2, 2) array_like with N >= 1 (else ``ValueError``), and the
functions taking only it list no parameters.
"""

from __future__ import annotations

import numpy as np

import coords
from coords._validate import as_real_array, points_array
from coords.geometry import triangle_doubled_areas


def _jacobians(value, name: str) -> np.ndarray:
    """Validate an (N, 2, 2) array of Jacobians (N >= 1)."""
    array = as_real_array(value, name)
    if array.ndim != 3 or array.shape[1:] != (2, 2) or len(array) == 0:
        raise ValueError(f"{name} must have shape (N, 2, 2) with N >= 1, got shape {array.shape}")
    return array


def jacobian_determinants(jacobian) -> np.ndarray:
    """det J for every sample.

    Returns
    -------
    (N,) float
    """
    j = _jacobians(jacobian, "jacobian")
    return j[:, 0, 0] * j[:, 1, 1] - j[:, 0, 1] * j[:, 1, 0]


def fold_over(jacobian) -> dict:
    """Local fold-over: the smallest det J and the fraction of samples where det J <= 0.

    Returns
    -------
    dict
        ``min_det`` (float) and ``fold_fraction`` (float in [0, 1]).
    """
    det = jacobian_determinants(jacobian)
    return {"min_det": float(det.min()), "fold_fraction": float(np.mean(det <= 0))}


def conformal_distortion(jacobian) -> dict:
    """Ratio of the singular values σ_max / σ_min of J (1 = conformal, i.e. a similarity).

    Folded samples (det J <= 0) count as infinite distortion.

    Returns
    -------
    dict
        ``max`` over all samples (inf if any folds) and ``mean`` over the unfolded ones (inf if
        every sample folds).
    """
    j = _jacobians(jacobian, "jacobian")
    sv = np.linalg.svd(j, compute_uv=False)
    det = jacobian_determinants(j)
    ratio = np.where(det > 0, sv[:, 0] / np.maximum(sv[:, 1], 1e-300), np.inf)
    finite = ratio[np.isfinite(ratio)]
    return {"max": float(ratio.max()), "mean": float(finite.mean()) if finite.size else float("inf")}


def boundary_shear(jacobian, normals, target_normals) -> np.ndarray:
    """Angle (degrees) between J n and the target normal at samples near the boundary.

    Zero means the map carries the source normal direction onto the target's (no shear at the
    boundary, the property of the paper's Sec. 5.1 choice of d).  Both directions are
    normalised, so only the direction of J n matters.

    Parameters
    ----------
    jacobian : (N, 2, 2) array_like
        Jacobians of the map at the samples.
    normals : (N, 2) array_like
        Source normal at each sample (of the edge it belongs to).
    target_normals : (N, 2) array_like
        Target normal at each sample (same orientation convention as ``normals``).

    Returns
    -------
    (N,) float
        Angles in [0, 180].
    """
    j = _jacobians(jacobian, "jacobian")
    n = points_array(normals, "normals")
    nt = points_array(target_normals, "target_normals")
    if not len(j) == len(n) == len(nt):
        raise ValueError(f"jacobian, normals and target_normals must have the same length N, got "
                         f"{len(j)}, {len(n)} and {len(nt)}")
    jn = np.einsum("nab,nb->na", j, n)
    # atan2(|cross|, dot): accurate near 0° and 180°, where arccos of the cosine loses digits
    cross = jn[:, 0] * nt[:, 1] - jn[:, 1] * nt[:, 0]
    return np.degrees(np.arctan2(np.abs(cross), np.einsum("na,na->n", jn, nt)))


def circle_offset(image, centre, radius: float) -> dict:
    """Signed radial offset r - radius of mapped points from a circle.

    Parameters
    ----------
    image : (N, 2) array_like
        Mapped points.
    centre : (2,) array_like
    radius : float

    Returns
    -------
    dict
        ``mean`` (signed; > 0 outside the circle) and ``max_abs``.
    """
    p = points_array(image, "image")
    c = as_real_array(centre, "centre")
    if c.shape != (2,):
        raise ValueError(f"centre must have shape (2,), got shape {c.shape}")
    off = np.linalg.norm(p - c, axis=1) - float(radius)
    return {"mean": float(off.mean()), "max_abs": float(np.abs(off).max())}


def jacobian_jump(j1, j2) -> dict:
    """Jump of the Jacobian across a seam: ‖J1 - J2‖_F / mean(‖J1‖_F, ‖J2‖_F) at matched points.

    Parameters
    ----------
    j1, j2 : (N, 2, 2) array_like
        Jacobians of the two sides at the same seam points.

    Returns
    -------
    dict
        ``max_relative`` and ``mean_relative``.
    """
    a, b = _jacobians(j1, "j1"), _jacobians(j2, "j2")
    if a.shape != b.shape:
        raise ValueError(f"j1 and j2 must have the same shape, got {a.shape} and {b.shape}")
    diff = np.linalg.norm(a - b, axis=(1, 2))
    scale = 0.5 * (np.linalg.norm(a, axis=(1, 2)) + np.linalg.norm(b, axis=(1, 2)))
    rel = diff / scale
    return {"max_relative": float(rel.max()), "mean_relative": float(rel.mean())}


def spill_fraction(image, target) -> float:
    """Fraction of mapped points that land outside the target polygon (its boundary counts as
    inside).

    Parameters
    ----------
    image : (N, 2) array_like
        Mapped points.
    target : (m, 2) array_like
        Vertices of a simple polygon.
    """
    inside = coords.Cage(target).contains(points_array(image, "image"), boundary=True)
    return float(np.mean(~inside))


def self_overlap(image, triangles) -> float:
    """Fraction of triangles of a source mesh whose image is inverted (signed area <= 0).

    Parameters
    ----------
    image : (N, 2) array_like
        Mapped mesh vertices.
    triangles : (T, 3) array_like of int
        Counter-clockwise triangles of the source mesh (indices into ``image``).
    """
    p = points_array(image, "image")
    t = np.asarray(triangles)
    if t.ndim != 2 or t.shape[1] != 3 or len(t) == 0 or not np.issubdtype(t.dtype, np.integer):
        raise ValueError(f"triangles must be a (T, 3) integer array with T >= 1, got shape {t.shape} "
                         f"and dtype {t.dtype}")
    return float(np.mean(triangle_doubled_areas(p, t) <= 0))
