"""Look at one coordinate function, and at the deformation it drives, in a pyvista window.

::

    python -m compare.inspect --cage l_shape --scheme biharmonic_bem --vertex 3
    python -m compare.inspect --cage outline.svg --edge 2 --deform
    python -m compare.inspect --cage l_shape --vertex 3 --screenshot field.png   # off screen
    python -m compare.inspect --list

The window has two panels, three with ``--deform``:

1. the field α_j (``--vertex j``) or β_k (``--edge k``, only for schemes with β) drawn on the
   cage interior, seen from above, with the cage, the chosen vertex or edge (magenta) and the
   vertex numbers (for cages of up to 30 vertices);
2. the same field as a height field: heights are scaled so that the largest |value| rises to a
   quarter of the cage diameter (the colour bar of panel 1 gives the true values);
3. with ``--deform``: a checkerboard texture on the cage interior mapped through
   ``f(x) = Σ_j α_j(x) w_j + β_j(x) n'_j`` (:meth:`coords.Coordinates.interpolate`), where ``w`` is
   the target cage (black; the source cage in grey) and ``n'_j`` the target's inward unit
   normals (Hermite schemes only).  The target is made by a fixed rule: the chosen vertex moves
   outward along its vertex normal (the normalised sum of its two edges' outward normals), or
   the chosen edge moves outward along its normal, by ``DISPLACEMENT`` (30 %) of the cage
   radius (largest centroid–vertex distance); if that makes the target self-intersect, the
   displacement is halved until it does not.  Triangles that the map turns over are red.

Colours: a diverging map (``RdBu_r``) with white at 0 and each sign scaled by its own extreme,
so small negative lobes are as visible as the positive bump; a side whose extreme is below
10 % of the other's is scaled to that 10 %, so rounding noise stays white.

Widgets (window only): a slider picks the scheme, a slider the vertex or edge index, the
``beta`` check box switches between vertex (α) and edge (β) fields and, with ``--deform``, the
``deformed`` check box switches the texture between the source and the deformed shape.  A
request the scheme cannot serve (β of a scheme without β) shows a message and keeps the
previous view.  Each scheme is built and evaluated once, on first use, then cached.

Without a display (no ``DISPLAY`` / ``WAYLAND_DISPLAY`` on Linux, see
:func:`compare._display.has_display`) or with pyvista set to render off screen, asking for the
window is an error that says to use ``--screenshot FILE`` (or ``--out DIR``).  From the command
line, errors print one line ``inspect: error: ...`` and exit with status 2 (:func:`cli`).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pyvista as pv

import coords
from coords import shapes
from coords._validate import integer
from coords.io import cage_from_argument

from ._display import no_window_reason
from .plotting import render_mesh

DEFAULT_CAGE = "l_shape"
DEFAULT_SCHEME = "biharmonic_bem"
#: Target-cage rule: how far the chosen vertex or edge moves outward, relative to the radius.
DISPLACEMENT = 0.3
#: Pixel size of one panel when no window size is given.
PANEL_SIZE = (500, 460)
# Vertex numbers are drawn only up to this many vertices (beyond, they hide the field).
_MAX_LABELS = 30
# A sign whose extreme is below this fraction of the other sign's keeps its colours pale.
_MIN_SIDE = 0.1
_CMAP = "RdBu_r"
_CHECKER = ["#f2f2f2", "#3d6fa8", "#d62728"]  # light square, dark square, folded triangles
_HIGHLIGHT = "magenta"


# ---------------------------------------------------------------------------- pieces
def triangulation_to_polydata(tri) -> pv.PolyData:
    """The unmasked triangles of a matplotlib Triangulation as a flat PolyData (z = 0).

    Parameters
    ----------
    tri : matplotlib.tri.Triangulation
        For example :func:`compare.plotting.render_mesh`; masked triangles are dropped, and so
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


def target_cage(cage: coords.Cage, vertex: int | None = None, edge: int | None = None) -> coords.Cage:
    """The deformation target: the chosen vertex or edge moved outward (module docstring).

    Parameters
    ----------
    cage : Cage
    vertex, edge : int, optional
        Exactly one: the vertex moved along its outward vertex normal, or the edge moved along
        its outward normal, by ``DISPLACEMENT * cage.radius`` (halved while the result would
        not be a simple polygon).

    Returns
    -------
    Cage
        Same vertex count and order as ``cage``.
    """
    outward = -cage.normals  # (m, 2); cage.normals point inward
    if vertex is not None:
        direction = outward[vertex - 1] + outward[vertex]
        direction /= np.linalg.norm(direction)
        moved = [vertex]
    else:
        direction = outward[edge]
        moved = [edge, (edge + 1) % cage.m]
    amount = DISPLACEMENT * cage.radius
    for _ in range(20):
        v = cage.vertices.copy()
        v[moved] += amount * direction
        try:
            return coords.Cage(v)
        except ValueError:
            amount /= 2  # the move made the cage self-intersect
    return cage


def _diverging_lut(values) -> tuple[pv.LookupTable, tuple[float, float]]:
    """Lookup table with white at 0, each sign scaled to its own extreme (module docstring)."""
    lo, hi = float(np.min(values)), float(np.max(values))
    largest = max(abs(lo), abs(hi), 1e-300)
    neg, pos = max(-lo, _MIN_SIDE * largest), max(hi, _MIN_SIDE * largest)
    s = np.linspace(-neg, pos, 256)
    u = np.where(s < 0, 0.5 + 0.5 * s / neg, 0.5 + 0.5 * s / pos)
    lut = pv.LookupTable()
    lut.values = (np.asarray(matplotlib.colormaps[_CMAP](u)) * 255).round().astype(np.uint8)
    lut.scalar_range = (-neg, pos)
    return lut, (-neg, pos)


def _outline(vertices, z=0.0) -> pv.PolyData:
    v = np.column_stack([vertices, np.full(len(vertices), z)])
    return pv.lines_from_points(np.vstack([v, v[:1]]))


def _doubled_areas(points, faces) -> np.ndarray:
    """(n_faces,) twice the signed area of each triangle of (n, 2) points."""
    a, b, c = (points[faces[:, k]] for k in range(3))
    return (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]


def _with_z(points, z=0.0) -> np.ndarray:
    points = np.atleast_2d(points)
    return np.column_stack([points, np.broadcast_to(z, len(points))])


# ---------------------------------------------------------------------------- the scene
class Scene:
    """Panels, cached scheme evaluations and the current choice; see :func:`build_scene`.

    Attributes
    ----------
    plotter : pyvista.Plotter
    cage : Cage
    scheme : str
    kind : {"vertex", "edge"}
    index : int
    deformed : bool
        Whether the texture panel shows the deformed (True) or the source shape.
    """

    def __init__(self, cage, scheme, vertex, edge, deform, resolution, window_size, off_screen):
        self.cage = cage
        self.deform = deform
        self.deformed = True
        self.scheme, self.kind, self.index = self._checked(scheme, vertex, edge)
        self.mesh = triangulation_to_polydata(render_mesh(cage, resolution))
        self._points = np.ascontiguousarray(self.mesh.points[:, :2])
        self._coordinates: dict[str, coords.Coordinates] = {}
        self._evaluate(self.scheme)
        cols = 3 if deform else 2
        if window_size is None:
            window_size = (PANEL_SIZE[0] * cols, PANEL_SIZE[1])
        self.plotter = pv.Plotter(shape=(1, cols), window_size=list(window_size), off_screen=off_screen,
                                  border=False)
        lo = cage.vertices.min(axis=0)
        self._uv = (self._points - lo) / np.ptp(cage.vertices, axis=0).max()  # (n_points, 2)
        self._checker = self._texture()
        self._status = ""
        self.draw(reset_camera=True)

    # ------------------------------------------------------------------ choice
    def _checked(self, scheme, vertex, edge):
        """Validate a (scheme, vertex, edge) request; returns (scheme, kind, index)."""
        cls = coords.scheme_class(scheme)
        if vertex is not None and edge is not None:
            raise ValueError(
                f"vertex={vertex} and edge={edge} were both given; choose one (vertex: an alpha "
                f"field, edge: a beta field)"
            )
        kind, index = ("edge", edge) if edge is not None else ("vertex", 0 if vertex is None else vertex)
        index = integer(index, kind)
        if not 0 <= index < self.cage.m:
            raise ValueError(
                f"{kind}={index} is out of range: the cage has {self.cage.m} "
                f"{'vertices' if kind == 'vertex' else 'edges'} "
                f"(0 to {self.cage.m - 1})"
            )
        if kind == "edge" and not cls.hermite:
            with_beta = [n for n in coords.available() if coords.scheme_class(n).hermite]
            raise ValueError(
                f"edge={index} asks for a beta field, but scheme {scheme!r} has no beta "
                f"coordinates (schemes with beta: {', '.join(with_beta) or 'none'}); ask for a vertex "
                f"(alpha) field instead"
            )
        return scheme, kind, index

    def select(self, scheme=None, vertex=None, edge=None, deformed=None) -> None:
        """Change what is shown and redraw; arguments left as None keep their current value.

        Raises
        ------
        ValueError, TypeError
            For an unknown scheme, an index out of range, or an edge for a scheme without β.
        """
        scheme = self.scheme if scheme is None else scheme
        if vertex is None and edge is None:
            vertex, edge = (self.index, None) if self.kind == "vertex" else (None, self.index)
        checked = self._checked(scheme, vertex, edge)
        self._evaluate(checked[0])  # before changing state: building a scheme may fail
        self.scheme, self.kind, self.index = checked
        if deformed is not None:
            self.deformed = bool(deformed)
        self._status = ""
        self.draw()

    def _evaluate(self, scheme: str) -> coords.Coordinates:
        if scheme not in self._coordinates:
            self._coordinates[scheme] = coords.make(scheme, self.cage)(self._points)
        return self._coordinates[scheme]

    def field(self) -> np.ndarray:
        """(n_points,) values of the chosen α_j or β_k at the mesh points."""
        res = self._coordinates[self.scheme]
        return np.asarray((res.alpha if self.kind == "vertex" else res.beta)[:, self.index])

    @property
    def label(self) -> str:
        return f"{'alpha' if self.kind == 'vertex' else 'beta'}_{self.index}"

    # ------------------------------------------------------------------ drawing
    def draw(self, reset_camera: bool = False) -> None:
        """(Re)draw every panel for the current choice; named actors are replaced in place."""
        values = self.field()
        lut, clim = _diverging_lut(values)
        self._draw_field(values, lut, clim)
        self._draw_height(values, lut, clim)
        if self.deform:
            self._draw_deformation()
        if reset_camera:
            self._set_cameras()
        self.plotter.render()

    def _marker(self, z=0.0):
        """The chosen vertex (as a point) or edge (as a line), lifted to height z."""
        v = self.cage.vertices
        if self.kind == "vertex":
            return pv.PolyData(_with_z(v[self.index], z))
        ends = v[[self.index, (self.index + 1) % self.cage.m]]
        return pv.lines_from_points(_with_z(ends, z))

    def _add_marker(self, name, z=0.0):
        marker = self._marker(z)
        if self.kind == "vertex":
            self.plotter.add_mesh(marker, color=_HIGHLIGHT, point_size=14, render_points_as_spheres=True,
                                  name=name, reset_camera=False)
        else:
            self.plotter.add_mesh(marker, color=_HIGHLIGHT, line_width=6, name=name, reset_camera=False)

    def _draw_field(self, values, lut, clim):
        p = self.plotter
        p.subplot(0, 0)
        mesh = self.mesh.copy()
        mesh["value"] = values
        for title in list(p.scalar_bars.keys()):  # bars are keyed by title: drop the last field's
            p.remove_scalar_bar(title, render=False)
        p.add_mesh(mesh, scalars="value", cmap=lut, clim=clim, name="field", reset_camera=False,
                   lighting=False,  # unlit, so that 0 is white
                   scalar_bar_args={"title": self.label, "vertical": True, "position_x": 0.86,
                                    "position_y": 0.3, "height": 0.5, "width": 0.06, "n_labels": 5,
                                    "fmt": "%.2g", "title_font_size": 14, "label_font_size": 12})
        p.add_mesh(_outline(self.cage.vertices), color="black", line_width=2, name="cage", reset_camera=False)
        self._add_marker("marker")
        if self.cage.m <= _MAX_LABELS and "labels" not in p.renderer.actors:
            p.add_point_labels(_with_z(self.cage.vertices), [str(j) for j in range(self.cage.m)],
                               font_size=11, point_size=1, shape_opacity=0.5, always_visible=True,
                               name="labels", reset_camera=False)
        p.add_text(f"{self.scheme}: {self.label}", position="upper_left", font_size=11, name="title")
        if self._status:  # fixed size, below the title: a corner annotation would shrink to fit
            p.add_text(self._status, position=(5, int(0.88 * p.window_size[1])), font_size=8,
                       color="firebrick", name="status")
        else:
            p.remove_actor("status")

    def _draw_height(self, values, lut, clim):
        p = self.plotter
        p.subplot(0, 1)
        scale = 0.25 * self.cage.diameter / max(float(np.abs(values).max()), 1e-300)
        surface = self.mesh.copy()
        surface["value"] = values
        surface.points[:, 2] = scale * values
        p.add_mesh(surface, scalars="value", cmap=lut, clim=clim, show_scalar_bar=False, name="height",
                   smooth_shading=True, reset_camera=False)
        # the warped boundary shows the field's boundary values; the cage stays at height 0
        rim = surface.extract_feature_edges(boundary_edges=True, feature_edges=False,
                                            manifold_edges=False, non_manifold_edges=False)
        p.add_mesh(rim, color="black", line_width=2, name="rim", reset_camera=False)
        p.add_mesh(_outline(self.cage.vertices), color="gray", line_width=1, name="cage", reset_camera=False)
        z = scale * values[self._marker_point_index()] if self.kind == "vertex" else 0.0
        self._add_marker("marker", z)
        p.add_text(f"height field of {self.label}", position="upper_left", font_size=11, name="title")

    def _marker_point_index(self) -> int:
        """Mesh point closest to the chosen vertex (render_mesh puts one on every vertex)."""
        return int(np.argmin(np.linalg.norm(self._points - self.cage.vertices[self.index], axis=1)))

    def _texture(self) -> pv.Texture:
        """A checkerboard image; texture coordinates map the cage's bounding square onto it."""
        squares, pixels = 12, 32
        index = np.arange(squares * pixels) // pixels
        parity = (index[:, None] + index[None, :]) % 2
        colors = np.array([matplotlib.colors.to_rgb(c) for c in _CHECKER[:2]])
        texture = pv.numpy_to_texture((colors[parity] * 255).round().astype(np.uint8))
        texture.interpolate = False  # crisp square edges
        return texture

    def _draw_deformation(self):
        p = self.plotter
        p.subplot(0, 2)
        chosen = {"vertex": self.index} if self.kind == "vertex" else {"edge": self.index}
        target = target_cage(self.cage, **chosen)
        res = self._coordinates[self.scheme]
        normals = target.normals if res.beta is not None else None
        mapped = res.interpolate(target.vertices, normals) if self.deformed else self._points
        textured = self.mesh.copy()
        textured.points[:, :2] = mapped
        textured.active_texture_coordinates = self._uv
        p.add_mesh(textured, texture=self._checker, lighting=False, name="texture", reset_camera=False)
        # a triangle whose orientation flips under the map is folded over
        faces = textured.regular_faces
        folded = np.sign(_doubled_areas(mapped, faces)) != np.sign(_doubled_areas(self._points, faces))
        if folded.any():
            p.add_mesh(textured.extract_cells(np.flatnonzero(folded)), color=_CHECKER[2], lighting=False,
                       name="folded", reset_camera=False)
        else:
            p.remove_actor("folded")
        p.add_mesh(_outline(self.cage.vertices, 0.01), color="gray", line_width=1, name="source",
                   reset_camera=False)
        p.add_mesh(_outline(target.vertices, 0.02), color="black", line_width=2, name="target",
                   reset_camera=False)
        shown = "deformed" if self.deformed else "source shape"
        folds = f", {int(folded.sum())} folded triangles" if folded.any() else ""
        p.add_text(f"{shown}: {self.kind} {self.index} moved outward{folds}", position="upper_left",
                   font_size=11, name="title")

    def _set_cameras(self):
        p = self.plotter
        for col in [0] + ([2] if self.deform else []):
            p.subplot(0, col)
            p.view_xy()
            p.enable_parallel_projection()
            p.reset_camera()
            p.camera.zoom(0.9 if col == 0 else 1.0)
        if self.deform:
            # room for every target cage, which reaches DISPLACEMENT * radius beyond the source
            p.subplot(0, 2)
            pad = DISPLACEMENT * self.cage.radius
            (x0, y0), (x1, y1) = self.cage.vertices.min(axis=0) - pad, self.cage.vertices.max(axis=0) + pad
            p.reset_camera(bounds=(x0, x1, y0, y1, 0.0, 0.0))
        # height field: seen from the front right and above, z up
        p.subplot(0, 1)
        center = np.append(self.cage.center, 0.0)
        d = self.cage.diameter
        p.camera_position = [tuple(center + d * np.array([0.8, -1.5, 1.9])), tuple(center), (0.0, 0.0, 1.0)]
        p.reset_camera()

    # ------------------------------------------------------------------ output
    def screenshot(self, filename=None) -> np.ndarray:
        """(height, width, 3) uint8 image of the window; also written to ``filename`` if given."""
        return self.plotter.screenshot(filename, return_img=True)

    def close(self) -> None:
        self.plotter.close()

    # ------------------------------------------------------------------ widgets
    def add_widgets(self) -> None:
        """Sliders for the scheme and the index, check boxes for β and the deformed view.

        They sit at the bottom of panel 1, whose view is moved up to make room.  pyvista places
        slider ends in coordinates normalised to the panel, check boxes in window pixels (panel
        1 starts at the window's left edge, so these are panel pixels too).
        """
        p = self.plotter
        names = coords.available()
        width, height = p.window_size
        panel_width = width // (3 if self.deform else 2)

        def on_scheme(name):
            if self.kind == "edge" and not coords.scheme_class(name).hermite:
                # a slider cannot refuse a value: fall back to the vertex field, and say so
                self._guarded(scheme=name, vertex=self.index)
                self._refused(f"{name} has no beta: showing alpha_{self.index}")
            else:
                self._guarded(scheme=name)

        def on_index(value):
            index = int(round(value))
            if index != self.index:
                self._guarded(**{self.kind: index})

        def on_beta(flag):
            if flag and not coords.scheme_class(self.scheme).hermite:
                self._refused(f"{self.scheme} has no beta coordinates")
            else:
                self._guarded(**{"edge" if flag else "vertex": self.index})

        # pyvista calls a slider's callback once on creation, which draws and changes the
        # active panel: select panel 1 before each widget
        p.subplot(0, 0)
        self._sliders = {}
        self._sliders["scheme"] = p.add_text_slider_widget(on_scheme, names, value=names.index(self.scheme),
                                 pointa=(0.05, 0.22), pointb=(0.62, 0.22), style="modern")
        p.subplot(0, 0)
        self._sliders["index"] = p.add_slider_widget(on_index, rng=[0, self.cage.m - 1], value=self.index,
                                                     title="vertex / edge index",
                            fmt="%.0f", pointa=(0.05, 0.06), pointb=(0.62, 0.06), style="modern",
                            interaction_event="always")
        size, x = 20, int(0.68 * panel_width)
        boxes = [("beta (edge)", on_beta, self.kind == "edge")]
        if self.deform:
            boxes.append(("deformed", lambda flag: self._guarded(deformed=flag), self.deformed))
        self._boxes = {}
        for row, (text, callback, value) in enumerate(boxes):
            y = int(0.05 * height) + row * (size + 10)
            p.subplot(0, 0)
            self._boxes[text] = p.add_checkbox_button_widget(callback, value=value, position=(x, y),
                                                             size=size)
            p.add_text(text, position=(x + size + 6, y + 2), font_size=9, name=f"{text} label")
        # move the cage up, out of the widgets' way
        p.subplot(0, 0)
        (x0, y0), (x1, y1) = self.cage.vertices.min(axis=0), self.cage.vertices.max(axis=0)
        p.reset_camera(bounds=(x0, x1, y0 - 0.5 * (y1 - y0), y1, 0.0, 0.0))
        p.camera.zoom(0.9)

    def _guarded(self, **request) -> None:
        """select(), but a refused request becomes a status message instead of an exception."""
        try:
            self.select(**request)
        except Exception as exc:  # noqa: BLE001  (a scheme that fails to build must not end the window)
            self._refused(f"{type(exc).__name__}: {exc}")

    def _refused(self, message: str) -> None:
        """Show a one-line message in panel 1 and put the β check box back in step."""
        self._status = message if len(message) <= 80 else message[:77] + "..."
        box = getattr(self, "_boxes", {}).get("beta (edge)")
        if box is not None:
            box.GetRepresentation().SetState(int(self.kind == "edge"))
        self.draw()


def build_scene(
    cage="l_shape",
    scheme: str = DEFAULT_SCHEME,
    vertex: int | None = None,
    edge: int | None = None,
    deform: bool = False,
    resolution: int = 60,
    window_size=None,
    off_screen: bool | None = None,
) -> Scene:
    """Build the panels for one coordinate function (used by the window and by screenshots).

    Parameters
    ----------
    cage : str, os.PathLike, Cage or (m, 2) array_like
        A built-in cage name or a cage file (:func:`coords.io.cage_from_argument`), or a cage.
    scheme : str
        One of :func:`coords.available`; built and evaluated on the mesh here.
    vertex, edge : int, optional
        Show α_vertex, or β_edge (schemes with β only); at most one; default vertex 0.
    deform : bool
        Add the deformation panel.
    resolution : int
        Grid points along the longer side of the cage's bounding box (:func:`render_mesh`).
    window_size : (2,) int, optional
        Window size in pixels; default ``PANEL_SIZE`` per panel.
    off_screen : bool, optional
        Render off screen; default ``pyvista.OFF_SCREEN``.

    Returns
    -------
    Scene
        ``scene.plotter`` is ready to ``show()`` (after ``scene.add_widgets()``) or to
        ``scene.screenshot(...)``.

    Raises
    ------
    ValueError, TypeError
        For an unknown cage or scheme, a bad index, an edge for a scheme without β, or a bad
        resolution or window size.
    """
    if isinstance(cage, (str, os.PathLike)):
        cage = cage_from_argument(cage)
    elif not isinstance(cage, coords.Cage):
        cage = coords.Cage(cage)
    resolution = integer(resolution, "resolution", minimum=4)
    if window_size is not None:
        if len(window_size) != 2:
            raise ValueError(f"window_size must be (width, height), got {window_size!r}")
        window_size = tuple(integer(int(w) if isinstance(w, np.integer) else w, "window_size", minimum=50)
                            for w in window_size)
    return Scene(cage, scheme, vertex, edge, bool(deform), resolution, window_size, off_screen)


# ---------------------------------------------------------------------------- command line
def _window_size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels, e.g. 1500x460, got {text!r}")
    return width, height


PROG = "inspect"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m compare.inspect",
        description="Show one coordinate function (and optionally the deformation it drives) "
                    "in a pyvista window, or write a screenshot.",
    )
    parser.add_argument("--cage", default=DEFAULT_CAGE,
                        help=f"built-in cage name or SVG/DXF/JSON/CSV file (default {DEFAULT_CAGE})")
    parser.add_argument("--loop", type=int, default=0,
                        help="closed loop of a drawing, by decreasing area (default 0, the largest)")
    parser.add_argument("--scheme", default=DEFAULT_SCHEME,
                        help=f"coordinate scheme (default {DEFAULT_SCHEME}; see --list)")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--vertex", type=int, metavar="J", help="show alpha_J (default: vertex 0)")
    which.add_argument("--edge", type=int, metavar="K", help="show beta_K (schemes with beta only)")
    parser.add_argument("--deform", action="store_true",
                        help="add the deformation panel (the vertex or edge moved outward)")
    parser.add_argument("--resolution", type=int, default=60, help="mesh grid points along the longer side")
    parser.add_argument("--window-size", type=_window_size, metavar="WxH", help="window size in pixels")
    parser.add_argument("--screenshot", metavar="FILE", help="render off screen and write a PNG instead")
    parser.add_argument("--out", metavar="DIR",
                        help="render off screen and write the PNG into DIR (named after cage, scheme "
                             "and index unless --screenshot names it)")
    parser.add_argument("--list", action="store_true", help="list the schemes and built-in cages and exit")
    return parser


def _listing() -> str:
    lines = ["schemes (beta: has edge coordinates):"]
    for name in coords.available():
        lines.append(f"  {name}{'  (beta)' if coords.scheme_class(name).hermite else ''}")
    lines.append("built-in cages:")
    for name in sorted(shapes.BUILTIN):
        lines.append(f"  {name}  ({len(shapes.builtin(name))} vertices)")
    return "\n".join(lines)


def main(argv=None) -> int:
    """Command-line entry point; returns the exit status.

    Raises
    ------
    ValueError, TypeError, FileNotFoundError
        For a bad cage, scheme, index or screenshot path, or a window asked for where none can
        open (:func:`cli` prints them as one line).
    """
    args = _parser().parse_args(argv)
    if args.list:
        print(_listing())
        return 0
    cage = cage_from_argument(args.cage, loop=args.loop)
    if args.out is not None:
        # --out DIR: render off screen into DIR (as every experiment does with --out)
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        what = f"edge{args.edge}" if args.edge is not None else f"vertex{args.vertex or 0}"
        name = args.screenshot or f"inspect_{Path(args.cage).stem}_{args.scheme}_{what}.png"
        args.screenshot = str(out / name)
    if args.screenshot is not None:
        target = Path(args.screenshot)
        if not target.parent.is_dir():
            raise ValueError(f"--screenshot: directory {str(target.parent)!r} does not exist")
        if target.suffix.lower() != ".png":
            raise ValueError(f"--screenshot must name a .png file, got {str(target)!r}")
    if args.screenshot is None:
        coords.scheme_class(args.scheme)  # a misspelled scheme is reported before the display
        reason = no_window_reason("use --screenshot FILE (or --out DIR) to write the view as a PNG instead")
        if reason is not None:
            raise ValueError(reason)
    scene = build_scene(cage, scheme=args.scheme, vertex=args.vertex, edge=args.edge, deform=args.deform,
                        resolution=args.resolution, window_size=args.window_size,
                        off_screen=True if args.screenshot else None)
    if args.screenshot is not None:
        scene.screenshot(args.screenshot)
        scene.close()
        print(f"wrote {args.screenshot}")
        return 0
    scene.add_widgets()
    scene.plotter.show(title=f"compare.inspect: {args.cage}")
    return 0


def cli(argv=None) -> int:
    """:func:`main` with its errors printed as one line ``inspect: error: ...`` on stderr and
    exit status 2 (what ``python -m compare.inspect`` runs)."""
    try:
        return main(argv)
    except (ValueError, TypeError, FileNotFoundError, OSError) as exc:
        message = " ".join(str(exc).split()) or type(exc).__name__
        print(f"{PROG}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(cli())
