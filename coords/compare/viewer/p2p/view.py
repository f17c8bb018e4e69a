"""The point-to-point view: the deformed, textured shape, its control points and the last
solve, in a pyvista plotter (:class:`P2PView`, built by :func:`build_view`).

The shape (triangulated by :func:`coords.compare.plotting.render_mesh`) is drawn deformed by
``res.map(mesh vertices)`` with a checkerboard texture, so that stretching and shearing are
visible; triangles the map turns over are red.  The source outline is grey, the control points'
source positions are small grey dots, and the control points themselves are red spheres at
their targets.  For cage-based methods the target cage (``res.target_vertices``) is drawn in
black (for ``vhm`` these are the Cauchy density values, which the map does not interpolate);
methods that are not cage-based show only the textured shape.  The text at the top gives the
method, the iterations, the residual and the time of the last solve, then the mean time over
the warm-started solves so far.
"""

from __future__ import annotations

import time

import numpy as np
import pyvista as pv

import coords.p2p as p2p
from coords._validate import integer
from coords.geometry import triangle_doubled_areas

from .. import cli as _cli
from .. import scene
from ..widgets import SPHERE_Z, add_control_point_widgets
from .points import default_control_points

DEFAULT_CAGE = "rectangle"
DEFAULT_METHOD = "thickness"
WINDOW_SIZE = (900, 520)
#: Room around the source shape in the view, relative to the diameter (fits the default drag).
VIEW_PAD = 0.4
#: Checkerboard squares along the longer side of the shape's bounding box.
CHECKER_SQUARES = 16
#: Status messages longer than this are cut.
STATUS_LENGTH = 110
POINT_COLOR = "#e4572e"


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
            p.add_mesh(pv.PolyData(scene.with_z(self.targets, SPHERE_Z)), color=POINT_COLOR,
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
        self._widgets = add_control_point_widgets(self, POINT_COLOR, self._radius)
        return self._widgets

    # ------------------------------------------------------------------ output
    def screenshot(self, filename=None) -> np.ndarray:
        """(height, width, 3) uint8 image (rendered now); also written to ``filename`` if given."""
        self.plotter.render()  # pyvista's screenshot grabs the last rendered image
        return self.plotter.screenshot(filename, return_img=True)

    def replay(self, steps: int, out, drag=None, point: int = 0) -> list[dict]:
        """The scripted drag of :func:`coords.compare.viewer.p2p.replay.replay` on this view."""
        from .replay import replay

        return replay(self, steps, out, drag=drag, point=point)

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
