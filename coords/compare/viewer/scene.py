"""pyvista objects built from arrays, shared by the coordinate view and the p2p view.

Every function here takes plain numpy arrays (or a cage) and returns a pyvista object or an
array; none touches a plotter, so the views decide where and how things are drawn.
"""

from __future__ import annotations

import matplotlib
import numpy as np
import pyvista as pv

import coords
from coords.geometry import triangle_doubled_areas

from ..plotting import render_mesh

#: Checkerboard colours: light square, dark square; and the colour of folded triangles.
CHECKER_LIGHT, CHECKER_DARK, FOLDED = "#f2f2f2", "#3d6fa8", "#d62728"
#: Diverging colour map of the fields (white at 0).
FIELD_CMAP = "RdBu_r"
#: A sign whose extreme is below this fraction of the other sign's keeps its colours pale.
MIN_SIDE = 0.1


def triangulation_to_polydata(tri) -> pv.PolyData:
    """The unmasked triangles of a matplotlib Triangulation as a flat PolyData (z = 0).

    Parameters
    ----------
    tri : matplotlib.tri.Triangulation
        For example :func:`coords.compare.plotting.render_mesh`; masked triangles are dropped, and so
        are points that no remaining triangle uses.

    Returns
    -------
    pyvista.PolyData
        ``n_points`` points (n_points, 3) and the triangles as faces.
    """
    triangles = tri.get_masked_triangles()
    used, inverse = np.unique(triangles, return_inverse=True)
    points = np.column_stack([tri.x[used], tri.y[used], np.zeros(len(used))])
    faces = np.column_stack([np.full(len(triangles), 3), inverse.reshape(-1, 3)])
    return pv.PolyData(points, faces.ravel())


def shape_mesh(cage: coords.Cage, resolution: int) -> pv.PolyData:
    """The cage interior triangulated by :func:`coords.compare.plotting.render_mesh`, as a flat PolyData."""
    return triangulation_to_polydata(render_mesh(cage, resolution))


def with_z(points, z=0.0) -> np.ndarray:
    """(n, 2) or (2,) points -> (n, 3) points at height ``z``."""
    points = np.atleast_2d(points)
    return np.column_stack([points, np.broadcast_to(z, len(points))])


def outline(vertices, z=0.0) -> pv.PolyData:
    """The closed polygon through (m, 2) ``vertices`` as a polyline at height ``z``."""
    v = with_z(vertices, z)
    return pv.lines_from_points(np.vstack([v, v[:1]]))


def folded_triangles(source_areas, mapped, faces) -> np.ndarray:
    """(n_faces,) bool: triangles whose orientation the map turns over.

    Parameters
    ----------
    source_areas : (n_faces,) float
        :func:`coords.geometry.triangle_doubled_areas` of the source triangles.
    mapped : (n, 2) float
        Mapped mesh points.
    faces : (n_faces, 3) int
    """
    return np.sign(triangle_doubled_areas(mapped, faces)) != np.sign(source_areas)


def texture_coordinates(points, vertices) -> np.ndarray:
    """(n, 2) texture coordinates mapping the bounding square of (m, 2) ``vertices`` onto [0, 1]²
    (a square texture keeps its squares square on the shape)."""
    lo = np.min(vertices, axis=0)
    return (np.asarray(points)[:, :2] - lo) / np.ptp(vertices, axis=0).max()


def checker_texture(squares: int, pixels: int) -> pv.Texture:
    """A ``squares`` × ``squares`` checkerboard of ``pixels`` pixels per square, crisp edges."""
    index = np.arange(squares * pixels) // pixels
    parity = (index[:, None] + index[None, :]) % 2
    colors = np.array([matplotlib.colors.to_rgb(c) for c in (CHECKER_LIGHT, CHECKER_DARK)])
    texture = pv.numpy_to_texture((colors[parity] * 255).round().astype(np.uint8))
    texture.interpolate = False  # crisp square edges
    return texture


def diverging_lut(values) -> tuple[pv.LookupTable, tuple[float, float]]:
    """Lookup table for ``values`` with white at 0 and each sign scaled to its own extreme.

    A side whose extreme is below ``MIN_SIDE`` of the other's is scaled to that fraction, so
    rounding noise stays white.

    Parameters
    ----------
    values : (n,) array_like

    Returns
    -------
    lut : pyvista.LookupTable
    clim : (lo, hi)
        Its scalar range, ``lo < 0 < hi``.
    """
    lo, hi = float(np.min(values)), float(np.max(values))
    largest = max(abs(lo), abs(hi), 1e-300)
    neg, pos = max(-lo, MIN_SIDE * largest), max(hi, MIN_SIDE * largest)
    s = np.linspace(-neg, pos, 256)
    u = np.where(s < 0, 0.5 + 0.5 * s / neg, 0.5 + 0.5 * s / pos)
    lut = pv.LookupTable()
    lut.values = (np.asarray(matplotlib.colormaps[FIELD_CMAP](u)) * 255).round().astype(np.uint8)
    lut.scalar_range = (-neg, pos)
    return lut, (-neg, pos)
