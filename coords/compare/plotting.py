"""Rendering helpers shared by the experiments (matplotlib, Agg backend): one style (``STYLE``,
the colours, ``readable`` labels, ``figure_title`` with the paper's figure number), meshes for
fields (:func:`render_mesh`) and for checkerboards whose squares stay sharp under any map
(:func:`checker_mesh`, :func:`draw_deformed`), and marks for folded samples (:func:`mark_folds`)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.tri as mtri  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402
import numpy as np  # noqa: E402

import coords  # noqa: E402

#: One style for every figure of the experiments: fonts and sizes (applied on import).
STYLE = {"font.family": "DejaVu Sans", "font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9,
         "figure.titlesize": 12, "legend.fontsize": 8, "xtick.labelsize": 8, "ytick.labelsize": 8,
         "savefig.dpi": 110}
plt.rcParams.update(STYLE)
#: Colours shared by the figures: the source cage, target cages, control points (their
#: targets), marked defects (folded samples, seams) and the checkerboard's two squares.
SOURCE_COLOR, TARGET_COLOR, HANDLE_COLOR, DEFECT_COLOR = "black", "tab:blue", "tab:red", "magenta"
CHECKER_COLORS = ("#d9d9d9", "#4d4d4d")
#: Readable labels of the methods and maps the experiments key their results by.
READABLE = {
    "arap": "ARAP", "asap": "ASAP", "vhm": "VHM", "mls_rigid": "MLS (rigid)", "mls_similarity": "MLS (similarity)",
    "thickness": "ours (thickness)", "bbw": "BBW", "bbw_auto": "BBW, automatic rotations",
    "bbw_hand": "BBW, hand-set rotations", "harmonic": "harmonic", "mean_value": "mean value",
    "biharmonic_s1": "biharmonic, s = 1", "biharmonic_ahap": "biharmonic, AHAP",
    "biharmonic_ahap_domain": "biharmonic, AHAP, domain energy",
    "biharmonic_ahap_regular": "biharmonic, AHAP, regular energy",
    "fig7": "Fig. 7 drag", "fig9": "Fig. 9 drag", "fig7_bend": "Fig. 7 drag, mid-neck moved aside",
}


def readable(key: str) -> str:
    """The figure label of a result key (``READABLE``; unknown keys with '_' as spaces)."""
    return READABLE.get(key, key.replace("_", " "))


def figure_title(fig, text: str, figure: int | str) -> None:
    """Title a figure with the paper's figure number: ``"text (paper Fig. figure)"``."""
    fig.suptitle(f"{text} (paper Fig. {figure})")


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


#: Triangle's switches for the texture mesh besides the area bound: p (the segments), q20 (a
#: minimum angle Triangle reaches whatever the input's small angles, so the checker lines that
#: meet the cage at grazing angles cannot stall the refinement), Q (quiet).
TEXTURE_MIN_ANGLE = 20
#: Texture mesh area bound, in units of step² (step = the bounding box's longer side /
#: resolution): Triangle's quality meshes average about 0.6 of the bound per triangle, so this
#: gives about as many vertices as :func:`render_mesh` at the same resolution (one per step²).
TEXTURE_AREA = 0.85
#: Distance (in checker squares) below which a point counts as lying on a checker line, and
#: below which two crossings along an edge are one.
_ON_LINE = 1e-9


class CheckerMesh(mtri.Triangulation):
    """A triangulation of a cage whose edges follow the lines of a checkerboard.

    Every triangle lies in one checker square, so a map applied to the vertices moves the
    checker lines with the mesh edges and the squares stay sharp-edged in any image.  Made by
    :func:`checker_mesh`.

    Attributes
    ----------
    x, y : (n,) float
        Vertices (those of ``matplotlib.tri.Triangulation``).
    triangles : (f, 3) int
        Counter-clockwise triangles.
    parity : (f,) int
        0 or 1: the colour of each triangle's checker square, ``(floor(x / period) +
        floor(y / period)) % 2`` at its centroid.
    period : float
        Side of a checker square.
    loops : list of (k,) int arrays
        The outline of each piece of a checker square inside the cage (vertex indices,
        counter-clockwise): drawn as one polygon per piece, the squares have no inner seams.
    loop_parity : (len(loops),) int
        The colour of each piece.
    """

    def __init__(self, vertices: np.ndarray, triangles: np.ndarray, period: float):
        super().__init__(vertices[:, 0], vertices[:, 1], triangles)
        self.period = float(period)
        cells = np.floor(vertices[triangles].mean(axis=1) / period).astype(np.int64)
        self.parity = (cells.sum(axis=1) % 2).astype(np.int8)
        self.loops, self.loop_parity = _cell_outlines(triangles, cells, self.parity)

    @property
    def points(self) -> np.ndarray:
        """(n, 2) float: the vertices, the points a map is evaluated at."""
        return np.column_stack([self.x, self.y])


def _cell_outlines(triangles: np.ndarray, cells: np.ndarray, parity: np.ndarray):
    """The boundary loops of the triangles of each checker square: the directed edges (a, b)
    of counter-clockwise triangles whose reverse (b, a) is not an edge of the same square,
    chained head to tail.  Returns (loops, their parity)."""
    square = np.unique(cells, axis=0, return_inverse=True)[1].ravel()  # square index per triangle
    n = int(triangles.max()) + 1
    owner = np.repeat(square, 3).astype(np.int64)
    a = triangles.ravel().astype(np.int64)
    b = np.roll(triangles, -1, axis=1).ravel().astype(np.int64)
    # an edge is on its square's outline unless its reverse is an edge of a triangle of the
    # same square (keys a·n + b stay far below 2^63 for any mesh that fits in memory)
    forward = a * n + b
    order = np.argsort(forward)
    at = np.minimum(np.searchsorted(forward[order], b * n + a), len(a) - 1)
    partner = order[at]
    boundary = (forward[partner] != b * n + a) | (owner[partner] != owner)
    owner, a, b = owner[boundary], a[boundary], b[boundary]
    colour = np.empty(square.max() + 1, np.int8)
    colour[square] = parity
    # successor of each boundary edge: the boundary edge of the same square leaving its head
    # (at a pinch vertex, where two pieces touch, either one: the loop then runs through both)
    start = owner * n + a
    order = np.argsort(start, kind="stable")
    found = order[np.searchsorted(start[order], owner * n + b)]
    successor = found.tolist()
    used = np.zeros(len(a), bool)
    loops, loop_parity = [], []
    for first in range(len(a)):
        if used[first]:
            continue
        loop, k = [], first
        while not used[k]:
            used[k] = True
            loop.append(k)
            k = successor[k]
        loops.append(a[loop])
        loop_parity.append(colour[owner[first]])
    return loops, np.array(loop_parity, np.int8)

def checker_mesh(cage: coords.Cage, period: float, resolution: int = 120) -> CheckerMesh:
    """Triangulate a cage with the lines of a checkerboard as constrained segments.

    The cage boundary is split where it crosses the lines x = i·period and y = j·period; the
    lines' pieces inside the cage (between those crossings and the lines' mutual crossings)
    become segments, so no triangle straddles a checker line; Triangle (libigl's
    ``igl.triangle.triangulate``) then refines to the area bound ``TEXTURE_AREA · step²``,
    step = the bounding box's longer side / ``resolution``, so that the (curved) image of a
    line under a smooth map is sampled as finely as :func:`render_mesh` samples a field.

    Parameters
    ----------
    cage : Cage
        Simple polygon, either orientation.
    period : float
        Side of a checker square (the checkerboard has a corner at the origin).
    resolution : int
        Mesh steps along the longer side of the bounding box (>= 4).

    Returns
    -------
    CheckerMesh
        About ``cage.area / step²`` vertices; every triangle inside one checker square.

    Raises
    ------
    TypeError
        If ``cage`` is not a Cage.
    ValueError
        If ``period`` is not a positive finite number, ``resolution`` not an integer >= 4, or
        the board would have more than 10^6 squares over the cage.
    RuntimeError
        If Triangle fails.
    """
    if not isinstance(cage, coords.Cage):
        raise TypeError(f"cage must be a coords.Cage, got {type(cage).__name__}")
    if isinstance(period, bool) or not isinstance(period, (int, float, np.floating, np.integer)) \
            or not np.isfinite(period) or period <= 0:
        raise ValueError(f"period must be a positive finite number, got {period!r}")
    if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)) or resolution < 4:
        raise ValueError(f"resolution must be an integer >= 4, got {resolution!r}")
    ccw = cage.vertices if cage.is_ccw else cage.vertices[::-1]
    u = ccw / period                                          # checker-square units
    lo, hi = u.min(axis=0), u.max(axis=0)
    if np.prod(np.floor(hi) - np.ceil(lo) + 2) > 1e6:
        raise ValueError(f"period must leave at most 10^6 checker squares over the cage, got "
                         f"{period!r} (bounding box {np.ptp(ccw, axis=0).tolist()})")
    boundary = _split_at_lines(u)
    nb = len(boundary)
    segments = [np.column_stack([np.arange(nb), (np.arange(nb) + 1) % nb])]
    pieces = []                                               # (axis, line, ends, values, midpoints)
    for axis in (0, 1):
        other = 1 - axis
        for line in range(int(np.ceil(lo[axis] - _ON_LINE)), int(np.floor(hi[axis] + _ON_LINE)) + 1):
            on = np.flatnonzero(np.abs(boundary[:, axis] - line) <= _ON_LINE)
            grid = np.arange(np.ceil(lo[other]), np.floor(hi[other]) + 1)
            # a line crossing that is also a boundary point is that boundary point
            if len(on):
                near = np.abs(grid[:, None] - boundary[on, other][None, :]).min(axis=1) <= _ON_LINE
                grid = grid[~near]
            along = np.concatenate([boundary[on, other], grid])
            if len(along) < 2:
                continue
            ids = np.concatenate([on, -1 - np.arange(len(grid))])  # < 0: line crossings
            order = np.argsort(along, kind="stable")
            along, ids = along[order], ids[order]
            mid = np.empty((len(along) - 1, 2))
            mid[:, axis] = line
            mid[:, other] = 0.5 * (along[1:] + along[:-1])
            pieces.append((axis, line, ids, along, mid))
    # a piece between consecutive points of a line is inside as a whole (every boundary point
    # on the line is among them); pieces along a cage edge are that edge (midpoint on it)
    inside = coords.Cage(u).contains(np.vstack([p[4] for p in pieces]), boundary=False) if pieces else []
    crossings = {}                                            # (i, j) -> vertex index
    offset = 0
    for axis, line, ids, along, mid in pieces:
        keep = inside[offset:offset + len(mid)] & (np.diff(along) > _ON_LINE)
        offset += len(mid)
        for k in np.flatnonzero(keep):
            ends = []
            for ident, value in ((ids[k], along[k]), (ids[k + 1], along[k + 1])):
                if ident >= 0:
                    ends.append(int(ident))
                    continue
                key = (line, int(round(value))) if axis == 0 else (int(round(value)), line)
                ends.append(crossings.setdefault(key, nb + len(crossings)))
            segments.append(np.array([ends]))
    extra = np.array(list(crossings), float).reshape(-1, 2)
    vertices = np.ascontiguousarray(np.vstack([boundary, extra]) * period)
    edges = np.ascontiguousarray(np.vstack(segments), dtype=np.int64)
    lengths = ccw.max(axis=0) - ccw.min(axis=0)
    step = float(lengths.max()) / resolution
    area = np.format_float_positional(float(f"{TEXTURE_AREA * step**2:.12g}"), trim="-")
    import igl.triangle  # here, not at the top: the command lines import this module and must
    # report a missing libigl in one line

    try:
        points, triangles, *_ = igl.triangle.triangulate(vertices, edges, flags=f"pq{TEXTURE_MIN_ANGLE}a{area}Q")
    except Exception as exc:  # libigl raises RuntimeError/ValueError
        raise RuntimeError(f"checker_mesh: libigl triangle.triangulate failed: {exc}") from exc
    return CheckerMesh(points, triangles.astype(np.int64), period)


def _split_at_lines(u: np.ndarray) -> np.ndarray:
    """The closed polygon ``u`` (m, 2) (checker-square units) with a vertex inserted wherever an
    edge crosses a line x = i or y = j (i, j integers), the crossing's coordinate set to the
    integer exactly; crossings within ``_ON_LINE`` of each other or of the edge's ends merged.
    Returns (n, 2) in boundary order, starting at ``u[0]``."""
    out = []
    for a, b in zip(u, np.roll(u, -1, axis=0)):
        d = b - a
        length = float(np.hypot(*d))
        ts, snaps = [], []
        for axis in (0, 1):
            if abs(d[axis]) <= _ON_LINE:
                continue  # along a line (or nearly): no crossing inside the edge
            first, last = sorted((a[axis], b[axis]))
            for line in np.arange(np.ceil(first), np.floor(last) + 1):
                t = (line - a[axis]) / d[axis]
                if t * length > _ON_LINE and (1 - t) * length > _ON_LINE:
                    ts.append(t)
                    snaps.append((axis, line))
        out.append(a[None])
        if not ts:
            continue
        order = np.argsort(ts)
        points = []
        last_t = -1.0
        for k in order:
            axis, line = snaps[k]
            if (ts[k] - last_t) * length > _ON_LINE or not points:
                points.append(a + ts[k] * d)
                last_t = ts[k]
            points[-1][axis] = line
        out.append(np.array(points))
    return np.vstack(out)


def draw_deformed(ax, mesh: CheckerMesh, image: np.ndarray, colors=CHECKER_COLORS, alpha=1.0):
    """Draw a checkerboard at the mapped vertices of a :func:`checker_mesh` (a deformed image).

    Each piece of a checker square (``mesh.loops``, mapped vertex by vertex) is filled with its
    colour and no edge lines, so the checker lines (mesh edges) stay sharp; folds show as
    overlapping patches.

    Parameters
    ----------
    ax : matplotlib Axes
    mesh : CheckerMesh
    image : (n, 2) float
        The map at ``mesh.points``.
    colors : (2,) matplotlib colours
        Of parity 0 and 1.
    alpha : float

    Raises
    ------
    TypeError
        If ``mesh`` is not a CheckerMesh.
    ValueError
        If ``image`` is not (n, 2) with n the mesh's vertex count.
    """
    if not isinstance(mesh, CheckerMesh):
        raise TypeError(f"mesh must be a CheckerMesh (coords.compare.plotting.checker_mesh), got {type(mesh).__name__}")
    image = np.asarray(image, float)
    if image.shape != (len(mesh.x), 2):
        raise ValueError(f"image must have shape ({len(mesh.x)}, 2) (one row per mesh vertex), got {image.shape}")
    # one antialiased polygon per square piece: triangle by triangle, antialiasing leaves seams
    # between triangles and no antialiasing leaves stair steps
    polys = PolyCollection([image[loop] for loop in mesh.loops],
                           facecolors=np.array(colors, dtype=object)[mesh.loop_parity],
                           edgecolors="none", linewidths=0.0, alpha=alpha)
    ax.add_collection(polys)
    ax.update_datalim(image)
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_axis_off()


def mark_folds(ax, points: np.ndarray, zoom: float | None = None, mesh: CheckerMesh | None = None,
               image: np.ndarray | None = None) -> None:
    """Mark folded samples (the images of samples where det J <= 0) in ``DEFECT_COLOR``, and
    optionally zoom on them in an inset.

    Parameters
    ----------
    ax : matplotlib Axes
    points : (k, 2) float
        Where the folded samples land (nothing is drawn if k = 0).
    zoom : float, optional
        Half-size of an inset (in the lower-left corner of ``ax``) centred on the folded sample
        nearest the mean of those in the busiest quadrant around their median, showing the
        checkerboard ``mesh`` at ``image`` (the map at ``mesh.points``) and the marks.
    """
    points = np.asarray(points, float).reshape(-1, 2)
    if not len(points):
        return
    style = dict(marker="o", ls="none", ms=2.5, mfc=DEFECT_COLOR, mec="none", alpha=0.85)
    ax.plot(*points.T, **style, label=f"folded: {len(points)} samples")
    ax.legend(loc="lower right", frameon=False)
    if zoom is None:
        return
    side = points - np.median(points, axis=0)
    quadrant = (side[:, 0] > 0).astype(int) * 2 + (side[:, 1] > 0)
    busiest = points[quadrant == np.bincount(quadrant, minlength=4).argmax()]
    centre = busiest[np.argmin(np.linalg.norm(busiest - busiest.mean(axis=0), axis=1))]
    inset = ax.inset_axes((0.0, 0.0, 0.26, 0.26))
    draw_deformed(inset, mesh, image)
    inset.plot(*points.T, **style)
    zoom_frame(inset, centre, zoom, DEFECT_COLOR)
    ax.indicate_inset_zoom(inset, edgecolor=DEFECT_COLOR)


def zoom_frame(ax, centre, half_width: float, color) -> None:
    """Show the square of half-width ``half_width`` around ``centre`` (2,) on ``ax``, framed in
    ``color`` without ticks (the zoomed panels and insets of the figures)."""
    ax.set_xlim(centre[0] - half_width, centre[0] + half_width)
    ax.set_ylim(centre[1] - half_width, centre[1] + half_width)
    ax.set_axis_on()
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_color(color)


__all__ = ["CHECKER_COLORS", "CheckerMesh", "DEFECT_COLOR", "HANDLE_COLOR", "READABLE", "SOURCE_COLOR", "STYLE",
           "TARGET_COLOR", "TEXTURE_AREA", "TEXTURE_MIN_ANGLE", "checker_mesh", "draw_cage", "draw_deformed",
           "draw_field", "figure_title", "mark_folds", "plt", "readable", "render_mesh"]
