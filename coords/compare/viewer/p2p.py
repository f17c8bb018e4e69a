"""Drag control points and watch a point-to-point deformation follow, in a pyvista window.

::

    python -m compare.viewer.p2p --cage bar --method thickness
    python -m compare.viewer.p2p --cage l_shape --method vhm --points "0.5,0.5;1.5,0.5;0.5,1.5"
    python -m compare.viewer.p2p --cage bar --screenshot bar.png                  # off screen
    python -m compare.viewer.p2p --cage bar --replay 20 --out drag/ --drag 0,1    # off screen
    python -m compare.viewer.p2p --list

The view shows the shape (triangulated by :func:`coords.compare.plotting.render_mesh`) drawn deformed
by ``res.map(mesh vertices)`` with a checkerboard texture, so that stretching and shearing
are visible; triangles the map turns over are red.  The source outline is grey, the control
points' source positions are small grey dots, and the control points themselves are red
spheres at their targets.  For cage-based methods the target cage (``res.target_vertices``)
is drawn in black (for ``vhm`` these are the Cauchy density values, which the map does not
interpolate); methods that are not cage-based show only the textured shape.  The text at the
top gives the method, the iterations, the residual and the time of the last solve, then the
mean time over the warm-started solves so far.  ``--option KEY=VALUE`` passes method options
(e.g. ``--option max_iterations=20``; values are Python literals, else strings).

Window: each control point is a sphere widget (:func:`coords.compare.viewer.widgets.add_control_point_widgets`);
dragging one solves again with the new target, warm-started from the previous result
(``warm_start=``), and redraws.  A solve that fails (e.g. :class:`~coords.p2p.NotConverged`)
shows its message and keeps the previous picture.

Off screen: ``--screenshot FILE`` writes one PNG of the initial (rest) state.  ``--replay STEPS
--out DIR`` replays a scripted drag: control point ``--drag-point`` (default 0) moves linearly
by ``--drag dx,dy`` (default ``(0, DRAG_FRACTION * diameter)``) over STEPS frames, frame k at
the fraction (k + 1) / STEPS of the displacement, every solve warm-started from the previous
one (frame 0 from the rest state); it writes ``frame_000.png``, ... and ``drag.json`` with the
per-frame targets, iterations, residual, energy and seconds of the solve (plus, for reference, the
seconds of ``res.map`` on the mesh and of the scene update, rendering excluded).

Default control points (when ``--points`` is not given): see :func:`default_control_points` --
three points along the shape's principal axis (largest second moment of area), at the area
quantiles ``AXIS_QUANTILES`` (1/8, 1/2, 7/8) along it, each the point of the shape's
cross-section there that lies farthest from the boundary.  For the bar this gives
(0.5, 0.5), (2, 0.5) and (3.5, 0.5).

Without a display, or with pyvista set to render off screen, asking for the window is an
error that says how to get images instead; errors print one line ``viewer.p2p: error: ...``
and exit with status 2 (:mod:`coords.compare.viewer.cli`).
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
import time
from contextlib import closing
from pathlib import Path

import numpy as np
import pyvista as pv

import coords
import coords.p2p as p2p
from coords._validate import integer
from coords.geometry import area_centroid, signed_area, triangle_doubled_areas

from . import cli as _cli
from . import scene
from .widgets import SPHERE_Z, add_control_point_widgets

PROG = "viewer.p2p"
DEFAULT_CAGE = "bar"
DEFAULT_METHOD = "thickness"
#: Default scripted drag: the first control point moves up by this fraction of the diameter.
DRAG_FRACTION = 0.25
#: Area quantiles along the principal axis of the default control points.
AXIS_QUANTILES = (0.125, 0.5, 0.875)
#: The principal axis is taken as the x axis when the two second moments of area agree to this
#: relative tolerance (squares, regular stars, the flower: every direction is principal).
ISOTROPY_TOLERANCE = 1e-6
WINDOW_SIZE = (900, 520)
#: Room around the source shape in the view, relative to the diameter (fits the default drag).
VIEW_PAD = 0.4
#: Checkerboard squares along the longer side of the shape's bounding box.
CHECKER_SQUARES = 16
#: Status messages longer than this are cut.
STATUS_LENGTH = 110
_POINT_COLOR = "#e4572e"
_WINDOW_HINT = ("use --screenshot FILE for an image of the initial state or --replay STEPS "
                "--out DIR for the frames of a scripted drag")


def _second_moments(vertices):
    """Area, centroid and the (2, 2) central second moments of area / area of a polygon."""
    x, y = vertices[:, 0], vertices[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    a = x * yn - xn * y
    area = signed_area(vertices)  # signed: the ratios below do not depend on the orientation
    cx, cy = area_centroid(vertices, area)
    sxx = ((x * x + x * xn + xn * xn) * a).sum() / (12.0 * area) - cx * cx
    syy = ((y * y + y * yn + yn * yn) * a).sum() / (12.0 * area) - cy * cy
    sxy = ((x * yn + 2 * x * y + 2 * xn * yn + xn * y) * a).sum() / (24.0 * area) - cx * cy
    return abs(area), np.array([cx, cy]), np.array([[sxx, sxy], [sxy, syy]])


def principal_axis(cage: coords.Cage) -> np.ndarray:
    """Unit direction of largest second moment of the shape's area (the x axis when the
    moments are isotropic to ``ISOTROPY_TOLERANCE``), signed so that its larger component
    (x on a tie) is positive."""
    _, _, moments = _second_moments(cage.vertices)
    values, vectors = np.linalg.eigh(moments)
    if values[1] - values[0] <= ISOTROPY_TOLERANCE * max(abs(values[1]), 1e-300):
        return np.array([1.0, 0.0])
    u = vectors[:, 1]
    lead = 0 if abs(u[0]) >= abs(u[1]) - 1e-12 else 1
    return u if u[lead] > 0 else -u


def _crossings(vertices, u, s):
    """(len(s), m) sorted positions along w = u⊥ where the lines {x·u = s} cross the polygon
    (``inf`` pads rows with fewer crossings); a vertex on a line counts once (half-open rule)."""
    w = np.array([-u[1], u[0]])
    su, tw = vertices @ u, vertices @ w
    sa, sb = su, np.roll(su, -1)
    ta, tb = tw, np.roll(tw, -1)
    s = np.asarray(s, dtype=float)[:, None]
    crosses = (sa[None] > s) != (sb[None] > s)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ta[None] + (s - sa[None]) / (sb - sa)[None] * (tb - ta)[None]
    return np.sort(np.where(crosses, t, np.inf), axis=1)


def _chords(crossings):
    """(n, k, 2) intervals [t0, t1] inside the polygon from sorted crossings (NaN padded)."""
    if crossings.shape[1] % 2:
        crossings = np.pad(crossings, ((0, 0), (0, 1)), constant_values=np.inf)
    lo, hi = crossings[:, 0::2], crossings[:, 1::2]
    valid = np.isfinite(lo) & np.isfinite(hi)
    return np.where(valid[..., None], np.stack([lo, hi], axis=-1), np.nan)


def default_control_points(cage: coords.Cage, quantiles=AXIS_QUANTILES, resolution: int = 2048,
                           samples: int = 64) -> np.ndarray:
    """Control points along the shape's principal axis (the rule of ``--points``' default).

    Let u be :func:`principal_axis` and A(s) the area of the part of the shape with x·u <= s.
    For each quantile q, the cross-section line x·u = s_q with A(s_q) = q A cuts the shape in
    one or more chords; the point is the one of these chords farthest from the boundary
    (sampled: ``2 samples - 1`` points per chord, its midpoint among them; on a plateau of
    equal distances, the plateau's middle sample).  Points of open
    chords lie strictly inside, also for non-convex shapes whose centroid or axis leaves the
    shape (the comb, the pants); for the bar the points are the chords' midpoints.

    Parameters
    ----------
    cage : Cage
    quantiles : sequence of float in (0, 1)
    resolution : int
        Slices of the numerical integration of A(s).
    samples : int
        Sample density along the chords.

    Returns
    -------
    (len(quantiles), 2) float
        Ordered along u.
    """
    v = cage.vertices
    u = principal_axis(cage)
    w = np.array([-u[1], u[0]])
    s0, s1 = (v @ u).min(), (v @ u).max()
    edges = np.linspace(s0, s1, resolution + 1)
    mids = 0.5 * (edges[:-1] + edges[1:])
    lengths = np.nansum(np.diff(_chords(_crossings(v, u, mids)), axis=-1)[..., 0], axis=1)
    cumulative = np.concatenate([[0.0], np.cumsum(lengths * np.diff(edges))])
    s = np.interp(np.asarray(quantiles, dtype=float) * cumulative[-1], cumulative, edges)
    points = []
    fractions = np.linspace(0.0, 1.0, 2 * samples + 1)[1:-1]  # odd count: chord midpoints included
    for sk, chords in zip(s, _chords(_crossings(v, u, s))):
        chords = chords[np.isfinite(chords[:, 0])]
        t = (chords[:, :1] + fractions[None] * (chords[:, 1:] - chords[:, :1])).ravel()
        candidates = sk * u + t[:, None] * w
        distance = cage.boundary_distance(candidates)
        deepest = np.flatnonzero(distance >= distance.max() - 1e-9 * cage.diameter)
        points.append(candidates[deepest[len(deepest) // 2]])  # a plateau: its middle sample
    return p2p.control_points_array(cage, np.array(points))


def parse_points(text: str) -> np.ndarray:
    """``"x,y;x,y;..."`` -> (b, 2) float (spaces and a trailing ``;`` allowed).

    Raises
    ------
    ValueError
        Naming the first malformed pair.
    """
    pairs = [part.strip() for part in str(text).strip().rstrip(";").split(";")]
    if not pairs or pairs == [""]:
        raise ValueError(f"--points: expected 'x,y;x,y;...', got {text!r}")
    out = []
    for k, pair in enumerate(pairs):
        try:
            x, y = (float(c) for c in pair.split(","))
        except ValueError:
            raise ValueError(f"--points: pair {k} is {pair!r}, expected two numbers 'x,y' "
                             f"(points are separated by ';')") from None
        if not (np.isfinite(x) and np.isfinite(y)):
            raise ValueError(f"--points: pair {k} is {pair!r}, not finite")
        out.append((x, y))
    return np.array(out)


def _vector(text: str, name: str) -> np.ndarray:
    try:
        dx, dy = (float(c) for c in str(text).split(","))
    except ValueError:
        raise ValueError(f"{name}: expected 'dx,dy', got {text!r}") from None
    if not (np.isfinite(dx) and np.isfinite(dy)):
        raise ValueError(f"{name}: expected finite 'dx,dy', got {text!r}")
    return np.array([dx, dy])


def method_name(name) -> str:
    """``name`` if it is one of :func:`coords.p2p.available` (the registry's lookup,
    :func:`coords.p2p.method_class`).

    Raises
    ------
    ValueError
        For an unknown name (listing the available methods) or one whose backend is missing
        (giving the reason; the registry's ``ImportError``, reported here as a usage error).
    """
    try:
        p2p.method_class(name)
    except (ValueError, ImportError) as exc:
        raise ValueError(f"{exc} (see --list)") from None
    return name


# ---------------------------------------------------------------------------- the view
class P2PView:
    """The deformed shape, its control points and the last solve; see :func:`build_view`.

    Attributes
    ----------
    plotter : pyvista.Plotter
    cage : Cage
    deformer : coords.p2p.Deformer
    control_points : (b, 2) float
    targets : (b, 2) float
        Targets of the last successful solve.
    result : coords.p2p.P2PResult
        The last successful solve (the warm start of the next).
    history : list of P2PResult
        Every successful solve, the rest state first.
    status : str
        The message of the last failed solve ("" after a success).
    map_seconds : float
        Seconds of the last ``result.map`` on the mesh.
    """

    def __init__(self, cage, method, control_points, options, resolution, window_size, off_screen):
        self.cage = cage
        self.method = method
        self.deformer = p2p.make(method, cage, control_points, **options)
        self.control_points = self.deformer.control_points
        self.mesh = scene.shape_mesh(cage, resolution)
        self._points = np.ascontiguousarray(self.mesh.points[:, :2])
        self._faces = self.mesh.regular_faces
        self._source_areas = triangle_doubled_areas(self._points, self._faces)
        self._uv = scene.texture_coordinates(self._points, cage.vertices)
        self.status = ""
        self.history: list[p2p.P2PResult] = []
        self.result = self.deformer.solve(self.control_points)  # the rest state
        self.targets = self.control_points.copy()
        self.history.append(self.result)
        self.plotter = pv.Plotter(window_size=list(window_size), off_screen=off_screen)
        self.plotter.set_background("white")
        self._texture = scene.checker_texture(CHECKER_SQUARES, 16)
        self._radius = 0.02 * cage.diameter
        self._widgets = []
        self._draw_static()
        self.draw()
        self._set_camera()

    # ------------------------------------------------------------------ solving
    def solve(self, targets, render: bool = True) -> p2p.P2PResult:
        """Solve for new targets, warm-started from the last result; on success the result
        becomes current and the view is redrawn (rendered unless ``render`` is False).

        Raises
        ------
        coords.p2p.NotConverged, ValueError, ...
            Whatever the method raises; the view keeps its previous state.
        """
        targets = np.array(targets, dtype=float)
        result = self.deformer.solve(targets, warm_start=self.result)
        self.result, self.targets = result, targets
        self.history.append(result)
        self.status = ""
        self.draw(render=render)
        return result

    def move(self, index: int, position) -> p2p.P2PResult | None:
        """Move control point ``index``'s target to ``position`` (x, y) and solve (the sphere
        widgets' callback).  A failed solve becomes a status message; returns the result or
        None."""
        targets = self.targets.copy()
        targets[index] = np.asarray(position, dtype=float)[:2]
        try:
            return self.solve(targets)
        except Exception as exc:  # noqa: BLE001  (a failed solve must not end the window)
            self.show_status(f"{type(exc).__name__}: {exc}")
            return None

    def show_status(self, message: str) -> None:
        """Show a one-line message (cut to ``STATUS_LENGTH`` characters) and redraw."""
        self.status = message if len(message) <= STATUS_LENGTH else message[:STATUS_LENGTH - 3] + "..."
        self.draw()

    # ------------------------------------------------------------------ drawing
    @property
    def status_line(self) -> str:
        """Method, iterations, residual and time of the last solve."""
        r = self.result
        return (f"{self.method}: {r.iterations} iterations, residual {r.residual:.1e}, "
                f"{1e3 * r.seconds:.1f} ms per solve")

    def _detail_line(self, folded: int) -> str:
        warm = [h.seconds for h in self.history[1:]]
        parts = [f"mean {1e3 * np.mean(warm):.1f} ms over {len(warm)} warm-started solves"
                 if warm else "rest state (cold solve)"]
        if folded:
            parts.append(f"{folded} folded triangles")
        return ", ".join(parts)

    def _draw_static(self):
        p = self.plotter
        p.add_mesh(scene.outline(self.cage.vertices, 0.01), color="gray", line_width=1, name="source",
                   reset_camera=False)
        p.add_mesh(pv.PolyData(scene.with_z(self.control_points, 0.03)), color="gray", point_size=7,
                   render_points_as_spheres=True, name="sources", reset_camera=False)
        self.deformed = self.mesh.copy()
        self.deformed.active_texture_coordinates = self._uv
        p.add_mesh(self.deformed, texture=self._texture, lighting=False, name="texture",
                   reset_camera=False)

    def draw(self, render: bool = True) -> None:
        """Redraw the deformed texture, the target cage, the control points and the text."""
        p = self.plotter
        start = time.perf_counter()
        mapped = self.result.map(self._points)
        self.map_seconds = time.perf_counter() - start
        self.deformed.points = scene.with_z(mapped)
        folded = scene.folded_triangles(self._source_areas, mapped, self._faces)
        if folded.any():
            p.add_mesh(self.deformed.extract_cells(np.flatnonzero(folded)), color=scene.FOLDED,
                       lighting=False, name="folded", reset_camera=False, render=False)
        else:
            p.remove_actor("folded", render=False)
        if self.result.target_vertices is not None:
            p.add_mesh(scene.outline(self.result.target_vertices, 0.02), color="black", line_width=2,
                       name="target", reset_camera=False, render=False)
        if not self._widgets:  # the window's sphere widgets replace the drawn spheres
            p.add_mesh(pv.PolyData(scene.with_z(self.targets, SPHERE_Z)), color=_POINT_COLOR,
                       point_size=16, render_points_as_spheres=True, name="targets", reset_camera=False,
                       render=False)
        p.add_text(f"{self.status_line}\n{self._detail_line(int(folded.sum()))}",
                   position="upper_left", font_size=10 if p.window_size[0] >= 700 else 7,
                   color="black", name="title", render=False)
        if self.status:
            p.add_text(self.status, position="lower_left", font_size=9, color="firebrick",
                       name="status", render=False)
        else:
            p.remove_actor("status", render=False)
        if render:
            p.render()

    def _set_camera(self):
        """Seen from above, parallel projection, framing the source shape padded by
        ``VIEW_PAD`` × diameter on every side (fixed while dragging)."""
        p = self.plotter
        p.view_xy()
        p.enable_parallel_projection()
        pad = VIEW_PAD * self.cage.diameter
        lo, hi = self.cage.vertices.min(axis=0) - pad, self.cage.vertices.max(axis=0) + pad
        center = 0.5 * (lo + hi)
        width, height = p.window_size
        camera = p.camera
        camera.focal_point = (*center, 0.0)
        camera.position = (*center, 10.0 * self.cage.diameter)
        camera.up = (0.0, 1.0, 0.0)
        camera.parallel_scale = 0.5 * max(hi[1] - lo[1], (hi[0] - lo[0]) * height / width)
        p.reset_camera_clipping_range()

    # ------------------------------------------------------------------ window
    def add_widgets(self) -> list:
        """One sphere widget per control point, at its target, replacing the drawn spheres
        (:func:`coords.compare.viewer.widgets.add_control_point_widgets`); returns them."""
        self.plotter.remove_actor("targets")
        self._widgets = add_control_point_widgets(self, _POINT_COLOR, self._radius)
        return self._widgets

    # ------------------------------------------------------------------ output
    def screenshot(self, filename=None) -> np.ndarray:
        """(height, width, 3) uint8 image (rendered now); also written to ``filename`` if given."""
        self.plotter.render()  # pyvista's screenshot grabs the last rendered image
        return self.plotter.screenshot(filename, return_img=True)

    def replay(self, steps: int, out, drag=None, point: int = 0) -> list[dict]:
        """The scripted drag (module docstring): writes ``frame_%03d.png`` and ``drag.json``
        into ``out``; returns the per-frame records.  A failed solve ends the replay: the
        frames so far and the error are still written to ``drag.json``, then it re-raises."""
        steps = integer(steps, "steps", minimum=1)
        point = integer(point, "drag point", minimum=0)
        if point >= len(self.control_points):
            raise ValueError(f"--drag-point {point}: there are only {len(self.control_points)} "
                             f"control points (0 to {len(self.control_points) - 1})")
        drag = (np.array([0.0, DRAG_FRACTION * self.cage.diameter]) if drag is None
                else np.asarray(drag, dtype=float))
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        rest = self.targets.copy()
        records, error = [], None
        try:
            for k in range(steps):
                targets = rest.copy()
                targets[point] += (k + 1) / steps * drag
                start = time.perf_counter()
                r = self.solve(targets, render=False)  # the screenshot renders
                redraw = time.perf_counter() - start - r.seconds
                name = f"frame_{k:03d}.png"
                self.screenshot(str(out / name))
                records.append({"frame": k, "file": name, "targets": targets.tolist(),
                                "iterations": int(r.iterations), "residual": float(r.residual),
                                "energy": float(r.energy), "seconds": float(r.seconds),
                                "map_seconds": float(self.map_seconds),
                                "redraw_seconds": float(redraw)})
        except Exception as exc:
            error = f"{type(exc).__name__}: {exc}"
            raise
        finally:
            summary = {
                "cage_vertices": self.cage.vertices.tolist(), "method": self.method,
                "options": {k: (v if isinstance(v, (int, float, str, type(None))) else repr(v))
                            for k, v in self.deformer.params.items()},
                "diameter": float(self.cage.diameter),
                "control_points": self.control_points.tolist(), "drag_point": point,
                "drag": drag.tolist(), "steps": steps, "warm_started": True,
                "rest": {"iterations": int(self.history[0].iterations),
                         "residual": float(self.history[0].residual),
                         "seconds": float(self.history[0].seconds)},
                "frames": records,
            }
            if error is not None:
                summary["error"] = error
            (out / "drag.json").write_text(json.dumps(summary, indent=1))
        return records

    def close(self) -> None:
        self.plotter.close()


def build_view(cage=DEFAULT_CAGE, method: str = DEFAULT_METHOD, points=None, options=None,
               resolution: int = 60, window_size=WINDOW_SIZE, off_screen: bool | None = None) -> P2PView:
    """Build the deformer and the scene (used by the window, screenshots and replays).

    Parameters
    ----------
    cage : str, os.PathLike, Cage or (m, 2) array_like
        A built-in cage name or a cage file (:func:`coords.io.cage_from_argument`), or a cage.
    method : str
        One of :func:`coords.p2p.available`.
    points : (b, 2) array_like, optional
        Control points strictly inside the shape; default :func:`default_control_points`.
    options : dict, optional
        Method options (``coords.p2p.make(..., **options)``).
    resolution : int
        Mesh grid points along the longer side of the bounding box (:func:`render_mesh`).
    window_size : (width, height), optional
        Default ``WINDOW_SIZE`` (also for None, as :func:`coords.compare.viewer.cli.window_pixels` has it).
    off_screen : bool, optional
        Default ``pyvista.OFF_SCREEN``.

    Raises
    ------
    ValueError, TypeError, coords.p2p.NotConverged
    """
    cage = _cli.cage(cage)
    method = method_name(method)
    points = default_control_points(cage) if points is None else p2p.control_points_array(cage, points)
    resolution = integer(resolution, "resolution", minimum=4)
    window_size = _cli.window_pixels(window_size) or WINDOW_SIZE  # None: the default, as in field
    return P2PView(cage, method, points, dict(options or {}), resolution, window_size, off_screen)


# ---------------------------------------------------------------------------- command line
def _option(text: str) -> tuple[str, object]:
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key, ast.literal_eval(value)
    except (ValueError, SyntaxError):
        return key, value  # a plain string, e.g. scheme=biharmonic_bem


def parser() -> _cli.Parser:
    """The argument parser of ``python -m compare.viewer.p2p``."""
    p = _cli.parser("compare.viewer.p2p", "Drag control points of a point-to-point deformation in a pyvista "
                                          "window, or write a screenshot or a scripted drag off screen.",
                    DEFAULT_CAGE)
    p.add_argument("--method", default=DEFAULT_METHOD, help=f"p2p method (default {DEFAULT_METHOD}; see --list)")
    p.add_argument("--option", type=_option, action="append", default=[], metavar="KEY=VALUE",
                   help="a method option, e.g. scheme=biharmonic_bem (repeatable)")
    p.add_argument("--points", metavar="'x,y;x,y;...'",
                   help="control points strictly inside the shape (default: three on the principal axis)")
    _cli.add_size_arguments(p, WINDOW_SIZE)
    out = p.add_mutually_exclusive_group()
    out.add_argument("--screenshot", metavar="FILE", help="write a PNG of the initial state, off screen")
    out.add_argument("--replay", type=int, metavar="STEPS",
                     help="replay a scripted drag of STEPS frames off screen (needs --out)")
    p.add_argument("--out", metavar="DIR", help="directory of the --replay frames and drag.json")
    p.add_argument("--drag", metavar="dx,dy", help=f"--replay displacement (default 0,{DRAG_FRACTION}*diameter)")
    p.add_argument("--drag-point", type=int, default=0, metavar="I",
                   help="--replay: the control point that moves (default 0)")
    p.add_argument("--list", action="store_true", help="list the p2p methods and built-in cages")
    return p


def listing() -> str:
    """What ``--list`` prints: the p2p methods (marked if cage-based, with their options) and
    the built-in cages."""
    lines = ["p2p methods (cage: returns a target cage):"]
    for name in p2p.available():
        cls = p2p.method_class(name)
        opts = ", ".join(f"{k}={o.default!r}" for k, o in cls.options.items())
        lines.append(f"  {name}{'  (cage)' if cls.cage_based else ''}{'  options: ' + opts if opts else ''}")
    return "\n".join(lines + _cli.cage_listing())


def main(argv=None) -> int:
    """Command-line entry point; returns the exit status.

    Raises
    ------
    ValueError, TypeError, OSError, coords.p2p.NotConverged, ...
        For bad arguments, a failed solve, or a window asked for where none can open
        (:func:`cli` prints them as one line).
    """
    args = parser().parse_args(argv)
    if args.list:
        print(listing())
        return 0
    cage = _cli.cage(args.cage, loop=args.loop)
    method = method_name(args.method)
    points = default_control_points(cage) if args.points is None else parse_points(args.points)
    try:
        points = p2p.control_points_array(cage, points)
    except ValueError as exc:
        raise ValueError(f"--points: {exc}") from None
    if args.replay is not None:
        if args.replay < 1:
            raise ValueError(f"--replay: STEPS must be at least 1, got {args.replay}")
        if args.out is None:
            raise ValueError("--replay needs --out DIR for the frames and drag.json")
        if not 0 <= args.drag_point < len(points):
            raise ValueError(f"--drag-point {args.drag_point}: there are {len(points)} control "
                             f"points (0 to {len(points) - 1})")
    else:
        for flag, given in (("--out", args.out is not None), ("--drag", args.drag is not None),
                            ("--drag-point", args.drag_point != 0)):
            if given:
                raise ValueError(f"{flag} only applies with --replay STEPS")
    drag = None if args.drag is None else _vector(args.drag, "--drag")
    if args.screenshot is not None:
        _cli.check_png(args.screenshot)
    off_screen = args.screenshot is not None or args.replay is not None
    if off_screen:
        _cli.quiet_vtk_without_display()
    else:
        _cli.require_window(_WINDOW_HINT)
    with closing(build_view(cage, method, points, options=dict(args.option), resolution=args.resolution,
                            window_size=args.window_size, off_screen=True if off_screen else None)) as view:
        if args.screenshot is not None:
            view.screenshot(args.screenshot)
            print(f"wrote {args.screenshot} ({view.status_line})")
            return 0
        if args.replay is not None:
            records = view.replay(args.replay, args.out, drag=drag, point=args.drag_point)
            warm = [r["seconds"] for r in records]
            print(f"wrote {len(records)} frames and drag.json to {args.out} ({method}: "
                  f"iterations {[r['iterations'] for r in records]}, mean "
                  f"{1e3 * np.mean(warm):.1f} ms per warm-started solve)")
            return 0
        return _cli.show(view, f"compare.viewer.p2p: {args.cage}, {method}")


#: :func:`main` with its errors printed as one line ``viewer.p2p: error: ...`` on stderr and
#: exit status 2 (what ``python -m compare.viewer.p2p`` runs).
cli = _cli.command(main, PROG)


if __name__ == "__main__":
    sys.exit(cli())
