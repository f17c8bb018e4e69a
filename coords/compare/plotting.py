"""Rendering helpers shared by the experiments (matplotlib, Agg backend)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.tri as mtri  # noqa: E402
import numpy as np  # noqa: E402

import coords  # noqa: E402


def render_mesh(cage: coords.Cage, resolution: int = 120) -> mtri.Triangulation:
    """A triangulation of the cage for drawing fields: grid points inside plus boundary samples,
    Delaunay-triangulated, triangles whose centroid lies outside the cage masked out.

    Parameters
    ----------
    cage : Cage
    resolution : int
        Grid points along the longer side of the bounding box.
    """
    lo, hi = cage.vertices.min(axis=0), cage.vertices.max(axis=0)
    step = (hi - lo).max() / resolution
    xs = np.arange(lo[0], hi[0] + step, step)
    ys = np.arange(lo[1], hi[1] + step, step)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    grid = grid[cage.contains(grid, boundary=False)]
    per_edge = np.maximum(1, np.ceil(cage.edge_lengths / step).astype(int))
    boundary = np.vstack([
        cage.vertices[j] + np.arange(k)[:, None] / k * cage.edges[j] for j, k in enumerate(per_edge)
    ])
    pts = np.vstack([boundary, grid])
    tri = mtri.Triangulation(pts[:, 0], pts[:, 1])
    centroids = pts[tri.triangles].mean(axis=1)
    tri.set_mask(~cage.contains(centroids, boundary=False))
    return tri


def draw_cage(ax, cage_or_vertices, color="k", lw=1.0, **kw) -> None:
    """Draw a closed polygon (a Cage or an (m, 2) array of vertices, e.g. a target cage)."""
    v = cage_or_vertices.vertices if isinstance(cage_or_vertices, coords.Cage) else np.asarray(cage_or_vertices)
    loop = np.vstack([v, v[:1]])
    ax.plot(loop[:, 0], loop[:, 1], color=color, lw=lw, **kw)


def draw_field(ax, tri, values, vmax=None, cmap="RdBu_r", levels=21):
    """Filled contours of a scalar field with a symmetric colour scale (negatives visible)."""
    if vmax is None:
        vmax = float(np.nanmax(np.abs(values))) or 1.0
    lv = np.linspace(-vmax, vmax, 2 * (levels // 2) + 1)
    cs = ax.tricontourf(tri, values, levels=lv, cmap=cmap, extend="both")
    ax.tricontour(tri, values, levels=[0.0], colors="k", linewidths=0.4, linestyles="--")
    ax.set_aspect("equal")
    ax.set_axis_off()
    return cs


__all__ = ["plt", "render_mesh", "draw_cage", "draw_field"]


def texture(points: np.ndarray, kind: str = "checker", period: float = 0.2) -> np.ndarray:
    """Scalar texture in [0, 1] at source points: 'checker' squares or 'circles' (discs on a grid)."""
    if kind == "checker":
        cells = np.floor(points / period).astype(int)
        return ((cells[:, 0] + cells[:, 1]) % 2).astype(float)
    if kind == "circles":
        local = (points / period) % 1.0 - 0.5
        return (np.hypot(local[:, 0], local[:, 1]) < 0.3).astype(float)
    raise ValueError(f"kind must be 'checker' or 'circles', got {kind!r}")


def draw_deformed(ax, tri: mtri.Triangulation, image: np.ndarray, kind="checker", period=0.2,
                  cmap="Greys", alpha=1.0):
    """Draw a source triangulation's texture at its mapped positions (a deformed image).

    Each triangle is coloured by the texture at its source centroid, so folds show as
    overlapping patches.
    """
    src = np.column_stack([tri.x, tri.y])
    tris = tri.get_masked_triangles()
    colour = texture(src[tris].mean(axis=1), kind, period)
    mapped = mtri.Triangulation(image[:, 0], image[:, 1], tris)
    ax.tripcolor(mapped, facecolors=0.25 + 0.5 * colour, cmap=cmap, vmin=0, vmax=1,
                 edgecolors="none", alpha=alpha)
    ax.set_aspect("equal")
    ax.set_axis_off()
