"""Finite-difference points shared by the FEM tests (``coords.fem`` Lagrange and plate schemes)."""

from __future__ import annotations

import numpy as np


def triangle_centroids(scheme, every: int, relative_step: float) -> tuple[np.ndarray, np.ndarray]:
    """The centroids of every ``every``-th triangle of ``scheme.mesh`` and a central-difference
    step at each that stays inside its triangle.

    Parameters
    ----------
    scheme : a mesh-based scheme (``mesh``, ``center``, ``scale``: the mesh is in normalized
        coordinates, ``x = center + scale * x_mesh``)
    every : int
    relative_step : float
        The step relative to the triangle's size ``sqrt(2 area)``.

    Returns
    -------
    centroids : (N, 2) array
        In the caller's coordinates.
    h : (N, 1) array
        The steps.
    """
    mesh = scheme.mesh
    corners = mesh.vertices[mesh.triangles[np.arange(0, len(mesh.triangles), every)]]
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    size = np.sqrt(np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]))
    return scheme.center + scheme.scale * corners.mean(axis=1), relative_step * scheme.scale * size[:, None]
