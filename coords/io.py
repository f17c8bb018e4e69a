"""Reading cages from files: SVG and DXF drawings (through trimesh), JSON and CSV vertex lists.

>>> cage = load_cage("outline.svg")            # doctest: +SKIP
>>> cage = cage_from_argument("l_shape")       # a built-in name or a file path

Formats
-------
``.svg``, ``.dxf``
    Read with :func:`trimesh.load_path` (SVG needs the ``lxml`` and ``svg.path`` packages).
    Every closed loop of the drawing is a candidate cage; lines keep their vertices, curves
    (circular arcs, Bézier curves, B-splines) are sampled to a polygon within ``tolerance``
    (see :func:`load_cage`).  SVG's y axis points down; it is flipped so that the outline
    appears as drawn.  Elliptical SVG arcs arrive from trimesh as the circular arc through their
    start, middle and end points.  Text is ignored.
``.json``
    A list of ``[x, y]`` pairs, or an object ``{"vertices": [[x, y], ...]}``.
``.csv``
    Two comma-separated columns ``x,y``, one vertex per line, with an optional header line
    (a first line that is not two numbers); blank lines and lines starting with ``#`` are
    skipped.

Loops and holes
---------------
Loops of a drawing are numbered by decreasing area (loop 0 is the largest outline).  A cage is
a simple polygon without holes, so the chosen loop must be *unrelated* to every other loop of
the file: if it contains another loop (that loop is a hole of it), lies inside one (it is a
hole, or an island in a hole), crosses one or shares a point with one, ``load_cage`` raises
``ValueError``.  Other, separate outlines in the same file are fine and can be chosen with
``loop``.  Open curves anywhere in a drawing are rejected: they usually mean an outline that
was meant to be closed.
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import numpy as np

from ._validate import as_real_array, integer, positive_real
from .cage import Cage
from .geometry import canonical_order, points_in_polygon, signed_area
from . import shapes

#: Default curve tolerance, relative to the diagonal of the drawing's bounding box.
DEFAULT_RELATIVE_TOLERANCE = 1e-3

#: File suffixes read through trimesh.
DRAWING_SUFFIXES = (".svg", ".dxf")
#: File suffixes read as plain vertex lists.
VERTEX_LIST_SUFFIXES = (".json", ".csv")

# Finest sampling of one curve: 2**_MAX_LEVEL segments.
_MAX_LEVEL = 14


def load_cage(path, loop: int = 0, tolerance: float | None = None) -> Cage:
    """Read a cage from an SVG, DXF, JSON or CSV file.

    Parameters
    ----------
    path : str or os.PathLike
        The file; its suffix selects the format (see the module documentation).
    loop : int
        Which closed loop of a drawing to use, numbered by decreasing area (0 is the largest).
        Vertex lists hold a single loop, 0.
    tolerance : float, optional
        Largest distance, in the file's units, between a curve and the polygon that replaces
        it.  Default: ``DEFAULT_RELATIVE_TOLERANCE`` (1e-3) times the diagonal of the drawing's
        bounding box, about 40 segments for a full circle that fills the drawing.  It replaces
        trimesh's own curve resolution (``trimesh.constants.res_path``: at least 20 segments
        per Bézier control point, segments of at most 5 % of the drawing), which gives cages
        with far more vertices than the curve needs: arcs are sampled from trimesh's fit
        (``Arc.center``) with the fewest equal angular steps whose sagitta is within
        ``tolerance``, Bézier curves and B-splines with trimesh's ``discretize_bezier`` and
        ``discretize_bspline`` at an explicit ``count``, the parameter step halved until every
        midpoint lies within ``tolerance`` of its chord.
        Ignored for vertex lists, which have no curves.

    Returns
    -------
    Cage
        For vertex lists, the vertices in the file's order (either orientation), a closing
        vertex equal to the first dropped.  For drawings, counter-clockwise starting at the
        vertex with the smallest x (then smallest y), whatever direction the drawing has.

    Raises
    ------
    TypeError
        If ``path`` is not a path, ``loop`` not an integer or ``tolerance`` not a number.
    FileNotFoundError
        If there is no file at ``path``.
    ValueError
        For an unknown suffix, unreadable content, open curves, no closed loop, ``loop`` out of
        range (the message says how many loops there are), a loop nested in, crossing or
        touching another, or a loop that is not a valid cage (the :class:`Cage` message, e.g.
        for a self-intersecting outline).
    """
    path = _existing_file(path, "path")
    loop = integer(loop, "loop")
    if tolerance is not None:
        tolerance = positive_real(tolerance, "tolerance")
    suffix = path.suffix.lower()
    if suffix in DRAWING_SUFFIXES:
        loops = _drawing_loops(path, loop, tolerance)
    elif suffix == ".json":
        loops = [_json_vertices(path)]
    elif suffix == ".csv":
        loops = [_csv_vertices(path)]
    else:
        raise ValueError(
            f"path {str(path)!r}: unsupported file type {path.suffix or '(no suffix)'!r}; "
            f"expected one of {', '.join(DRAWING_SUFFIXES + VERTEX_LIST_SUFFIXES)}"
        )
    _check_loop_index(loop, len(loops), path)
    try:
        return Cage(loops[loop])
    except ValueError as exc:
        raise ValueError(f"{path} (loop {loop}) is not a valid cage: {exc}") from exc


def cage_from_argument(text, loop: int = 0) -> Cage:
    """The cage named by a command-line argument: a built-in cage name or a file path.

    Parameters
    ----------
    text : str or os.PathLike
        A key of :data:`coords.shapes.BUILTIN` (``"l_shape"``, ...) or a file that
        :func:`load_cage` reads.  A built-in name wins over a file of the same name.
    loop : int
        Passed to :func:`load_cage`; must be 0 for a built-in cage.

    Raises
    ------
    TypeError
        If ``text`` is not a string or path.
    ValueError
        If ``text`` is neither a built-in name nor an existing file (the message lists the
        built-in names), or anything :func:`load_cage` raises.
    """
    if not isinstance(text, (str, os.PathLike)):
        raise TypeError(f"cage must be a built-in cage name or a file path, got {type(text).__name__}")
    if isinstance(text, str) and text in shapes.BUILTIN:
        if integer(loop, "loop") != 0:
            raise ValueError(f"loop={loop} was given, but {text!r} is a built-in cage with one loop")
        return Cage(shapes.builtin.vertices(text))
    if Path(text).is_file():
        return load_cage(text, loop=loop)
    raise ValueError(
        f"cage {str(text)!r} is neither a built-in cage ({', '.join(sorted(shapes.BUILTIN))}) "
        f"nor an existing file"
    )


# ---------------------------------------------------------------------------- vertex lists
def _existing_file(path, name: str) -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"{name} must be a str or os.PathLike, got {type(path).__name__}")
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{name}: no such file: {str(path)!r}")
    return path


def _check_loop_index(loop: int, count: int, path: Path) -> None:
    if not 0 <= loop < count:
        numbered = "index 0" if count == 1 else f"numbered 0 to {count - 1} by decreasing area"
        raise ValueError(
            f"loop={loop} is out of range: {path} has {count} closed loop{'s' * (count != 1)} "
            f"({numbered})"
        )


def _vertex_array(data, path: Path) -> np.ndarray:
    """(m, 2) float from nested lists read from ``path``."""
    v = as_real_array(data, f"vertices in {path}")
    if v.ndim != 2 or v.shape[1] != 2:
        raise ValueError(
            f"vertices in {path} must be a list of [x, y] pairs, got an array of shape {v.shape}"
        )
    return v


def _json_vertices(path: Path) -> np.ndarray:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path} is not valid JSON: {exc}") from exc
    if isinstance(data, dict):
        if "vertices" not in data:
            raise ValueError(
                f"{path}: a JSON object must have a 'vertices' key "
                f"({{\"vertices\": [[x, y], ...]}}); found keys {sorted(data)}"
            )
        data = data["vertices"]
    if not isinstance(data, list):
        raise ValueError(
            f"{path}: expected a list of [x, y] pairs or {{\"vertices\": [[x, y], ...]}}, "
            f"got a JSON {type(data).__name__}"
        )
    return _vertex_array(data, path)


def _csv_vertices(path: Path) -> np.ndarray:
    rows = []
    with path.open(newline="", encoding="utf-8") as handle:
        for number, row in enumerate(csv.reader(handle), start=1):
            cells = [c.strip() for c in row]
            if not any(cells) or cells[0].startswith("#"):
                continue
            try:
                if len(cells) != 2:
                    raise ValueError
                rows.append([float(cells[0]), float(cells[1])])
            except ValueError:
                if not rows and number == _first_content_line(path):
                    continue  # the optional header
                raise ValueError(
                    f"{path}, line {number}: expected two numbers 'x,y', got {','.join(row)!r}"
                ) from None
    if not rows:
        raise ValueError(f"{path} holds no vertices (expected lines 'x,y')")
    return _vertex_array(rows, path)


def _first_content_line(path: Path) -> int:
    """Number of the first line that is neither blank nor a comment."""
    with path.open(newline="", encoding="utf-8") as handle:
        for number, row in enumerate(csv.reader(handle), start=1):
            cells = [c.strip() for c in row]
            if any(cells) and not cells[0].startswith("#"):
                return number
    return 0


# ---------------------------------------------------------------------------- drawings
def _drawing_loops(path: Path, loop: int, tolerance: float | None) -> list[np.ndarray]:
    """The closed loops of a drawing as polygons, largest first; ``loop`` checked for nesting."""
    try:
        import trimesh  # imported here: it is slow to import and only drawings need it
    except ImportError as exc:
        raise ImportError(f"reading {path.suffix} files needs trimesh, which the core install "
                          f"leaves out: pip install 'coords[io]'") from exc

    try:
        drawing = trimesh.load_path(str(path))
    except ModuleNotFoundError as exc:
        raise ImportError(
            f"reading {path.suffix} files needs the package {exc.name!r} "
            f"(pip install lxml svg.path)"
        ) from exc
    except Exception as exc:  # trimesh raises many kinds for malformed files
        raise ValueError(f"{path}: trimesh could not read the drawing: {exc}") from exc
    if not isinstance(drawing, trimesh.path.Path2D):
        raise ValueError(f"{path}: expected a 2-D drawing, trimesh read a {type(drawing).__name__}")
    entities = [e for e in drawing.entities if type(e).__name__ != "Text"]
    if not entities:
        raise ValueError(f"{path} contains no lines or curves")

    vertices = np.asarray(drawing.vertices, dtype=float)
    paths = [list(p) for p in drawing.paths]  # closed loops; also orients entities in place
    text = {i for i, e in enumerate(drawing.entities) if type(e).__name__ == "Text"}
    dangling = [int(i) for i in drawing.dangling if int(i) not in text]
    if dangling:
        first = drawing.entities[dangling[0]]
        ends = vertices[first.end_points]
        raise ValueError(
            f"{path} has {len(dangling)} open curve(s), which cannot be cages (first: a "
            f"{type(first).__name__} from {_fmt(ends[0])} to {_fmt(ends[-1])}); close the outline "
            f"(in SVG, end the path with 'Z')"
        )
    if not paths:
        raise ValueError(f"{path} contains no closed loop")

    bounds = np.asarray(drawing.bounds, dtype=float)
    size = float(np.hypot(*(bounds[1] - bounds[0])))
    tol = tolerance if tolerance is not None else DEFAULT_RELATIVE_TOLERANCE * size
    polygons = [_sample_loop(drawing.entities, vertices, p, tol, size) for p in paths]
    areas = np.array([abs(signed_area(p)) for p in polygons])
    order = sorted(range(len(polygons)), key=lambda i: (-areas[i], *polygons[i].min(axis=0)))
    polygons = [polygons[i] for i in order]
    nodes = [
        set(np.concatenate([drawing.entities[e].points for e in paths[i]]).tolist()) for i in order
    ]

    _check_loop_index(loop, len(polygons), path)
    for other in range(len(polygons)):
        if other != loop:
            _check_unrelated(polygons, nodes, loop, other, vertices, path)
    if path.suffix.lower() == ".svg":
        polygons = [p * [1.0, -1.0] + 0.0 for p in polygons]  # SVG's y axis points down
    # trimesh's traversal picks the start and direction of a loop itself: make vertex numbers
    # depend only on the outline, not on how the drawing was authored
    return [canonical_order(p) for p in polygons]


def _check_unrelated(polygons, nodes, k: int, j: int, vertices, path: Path) -> None:
    """Raise ValueError if loops k and j share a point, cross or are nested."""
    shared = nodes[k] & nodes[j]
    if shared:
        point = vertices[min(shared)]
        raise ValueError(
            f"{path}: loops {k} and {j} share the point {_fmt(point)}; a cage must be a single "
            f"simple closed outline"
        )
    j_in_k = points_in_polygon(polygons[j], polygons[k])
    k_in_j = points_in_polygon(polygons[k], polygons[j])
    hint = "cages are simple polygons without holes: remove the inner loop from the drawing"
    if j_in_k.all():
        raise ValueError(f"{path}: loop {j} lies inside loop {k} (a hole); {hint}")
    if k_in_j.all():
        raise ValueError(
            f"{path}: loop {k} lies inside loop {j} (it is a hole, or an island in a hole); {hint}"
        )
    if j_in_k.any() or k_in_j.any():
        raise ValueError(f"{path}: loops {k} and {j} cross each other; a cage must be a simple polygon")


def _sample_loop(entities, vertices, path, tol: float, size: float) -> np.ndarray:
    """(n, 2) polygon of one closed loop (no closing vertex), consecutive duplicates removed."""
    pieces = []
    for index in path:
        entity = entities[index]
        ends = entity.end_points
        pieces.append((_sample_entity(entity, vertices, tol), int(ends[0]), int(ends[-1])))
    if len(pieces) == 1:
        points = pieces[0][0]
    else:
        # chain the pieces head to tail by their end vertices (trimesh merged shared ones)
        first, a, b = pieces[0]
        if b not in pieces[1][1:]:
            first, a, b = first[::-1], b, a
        chain, end = [first], b
        for points, a, b in pieces[1:]:
            if a != end:
                points, a, b = points[::-1], b, a
            chain.append(points[1:])
            end = b
        points = np.vstack(chain)
    # repeated points (zero-length SVG segments, a closing point) are not cage edges
    step = np.linalg.norm(np.diff(points, axis=0, append=points[:1]), axis=1)
    return np.ascontiguousarray(points[step > 1e-12 * size])


def _sample_entity(entity, vertices, tol: float) -> np.ndarray:
    """(k, 2) points along one entity in its stored direction, end points included."""
    kind = type(entity).__name__
    control = vertices[entity.points]
    if kind == "Line":
        return control
    if kind == "Arc":
        return _sample_arc(entity, vertices, control, tol)
    from trimesh.path.curve import discretize_bezier, discretize_bspline

    if kind == "Bezier":
        def curve(count):
            return discretize_bezier(control, count=count)
    elif kind == "BSpline":
        def curve(count):
            return discretize_bspline(control, entity.knots, count=count)
    else:
        raise ValueError(f"unsupported curve type {kind} in the drawing")
    # halve the parameter step until the curve's midpoints lie within tol of the chords (for
    # smooth curves the midpoint deviation is the chord error)
    for level in range(1, _MAX_LEVEL + 1):
        fine = np.asarray(curve(2 ** (level + 1) + 1), dtype=float)[:, :2]
        coarse, mid = fine[::2], fine[1::2]
        if _chord_distance(mid, coarse[:-1], coarse[1:]).max() <= tol:
            break
    coarse[[0, -1]] = control[[0, -1]]  # exact end points, so the loop stays connected
    return coarse


def _sample_arc(entity, vertices, control, tol: float) -> np.ndarray:
    """Circular arc through control points (start, middle, end) in equal angular steps."""
    fit = entity.center(vertices)
    center, radius = np.asarray(fit.center, dtype=float)[:2], float(fit.radius)
    span = 2.0 * np.pi if entity.closed else float(fit.span)
    # sagitta of a step dθ is r (1 - cos(dθ/2)); at least 3 steps per full turn
    step = 2.0 * np.arccos(max(-1.0, 1.0 - tol / radius))
    count = max(1, int(np.ceil(span / min(step, 2.0 * np.pi / 3.0))))
    (x0, y0), (x1, y1), (x2, y2) = control[0] - center, control[1] - control[0], control[2] - control[1]
    turn = 1.0 if x1 * y2 - y1 * x2 >= 0 else -1.0  # which way the arc runs from its start
    theta = np.arctan2(y0, x0) + turn * np.linspace(0.0, span, count + 1)
    points = center + radius * np.column_stack([np.cos(theta), np.sin(theta)])
    if entity.closed:
        return points[:-1]
    points[[0, -1]] = control[[0, -1]]  # exact end points, so the loop stays connected
    return points


def _chord_distance(p, a, b) -> np.ndarray:
    """(k,) distance of points p to segments a-b, all (k, 2)."""
    e = b - a
    length2 = np.einsum("ij,ij->i", e, e)
    t = np.clip(np.einsum("ij,ij->i", p - a, e) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * e), axis=1)


def _fmt(point) -> str:
    return "(" + ", ".join(f"{c:.6g}" for c in np.asarray(point)[:2]) + ")"


__all__ = ["load_cage", "cage_from_argument", "DEFAULT_RELATIVE_TOLERANCE"]
