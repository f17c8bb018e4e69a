"""Look at one coordinate function, and at the deformation it drives, in a pyvista window.

::

    python -m compare.viewer --cage l_shape --scheme biharmonic_bem --vertex 3
    python -m compare.viewer --cage outline.svg --edge 2 --deform
    python -m compare.viewer --cage l_shape --vertex 3 --screenshot field.png   # off screen
    python -m compare.viewer --list

The window has two panels, three with ``--deform``:

1. the field α_j (``--vertex j``) or β_k (``--edge k``, only for schemes with β) drawn on the
   cage interior, seen from above, with the cage, the chosen vertex or edge (magenta) and the
   vertex numbers (for cages of up to 30 vertices);
2. the same field as a height field: heights are scaled so that the largest |value| rises to a
   quarter of the cage diameter (the colour bar of panel 1 gives the true values);
3. with ``--deform``: a checkerboard texture on the cage interior mapped through
   ``f(x) = Σ_j α_j(x) w_j + β_j(x) d_j`` (paper Eq. 4), where ``w`` is the target cage
   (black; the source cage in grey) and, for schemes with β, ``d_j`` the orthogonal choice of
   normal derivatives, the target's inward unit normals
   (:func:`coords.deform.orthogonal_derivatives`, paper Sec. 5.1).  The target comes from
   :func:`target_cage`: the chosen vertex or edge moved outward by ``DISPLACEMENT`` (30 %) of
   the cage radius, halved while that would make the target self-intersect.  Triangles that
   the map turns over are red.

Colours: a diverging map with white at 0 and each sign scaled by its own extreme
(:func:`coords.compare.viewer.scene.diverging_lut`), so small negative lobes are as visible as the
positive bump.

Widgets (window only, :func:`coords.compare.viewer.widgets.add_field_widgets`): a slider picks the
scheme, a slider the vertex or edge index, the ``beta`` check box switches between vertex (α)
and edge (β) fields and, with ``--deform``, the ``deformed`` check box switches the texture
between the source and the deformed shape.  Each scheme is built and evaluated once, on first
use, then cached.

Without a display, asking for the window is an error that says to use ``--screenshot FILE``
(or ``--out DIR``); errors print one line ``viewer: error: ...`` and exit with status 2
(:mod:`coords.compare.viewer.cli`).
"""

from __future__ import annotations

import sys
from contextlib import closing
from pathlib import Path

import numpy as np
import pyvista as pv

import coords
from coords._validate import integer
from coords.deform import orthogonal_derivatives
from coords.geometry import triangle_doubled_areas

from . import cli as _cli
from . import scene
from .widgets import add_field_widgets

PROG = "viewer"
DEFAULT_CAGE = "l_shape"
DEFAULT_SCHEME = "biharmonic_bem"
#: Target-cage rule: how far the chosen vertex or edge moves outward, relative to the radius.
DISPLACEMENT = 0.3
#: Halvings of the displacement :func:`target_cage` tries before it gives up.
HALVINGS = 20
#: Pixel size of one panel when no window size is given.
PANEL_SIZE = (500, 460)
#: Status messages longer than this are cut (they share panel 1 with the title).
STATUS_LENGTH = 80
# Vertex numbers are drawn only up to this many vertices (beyond, they hide the field).
_MAX_LABELS = 30
_HIGHLIGHT = "magenta"
_WINDOW_HINT = "use --screenshot FILE (or --out DIR) to write the view as a PNG instead"


def _choice(cage: coords.Cage, vertex, edge) -> tuple[str, int]:
    """Validate "at most one of vertex, edge" and its range; returns (kind, index), vertex 0 by default."""
    if vertex is not None and edge is not None:
        raise ValueError(
            f"vertex={vertex} and edge={edge} were both given; choose one (vertex: an alpha "
            f"field, edge: a beta field)"
        )
    kind, index = ("edge", edge) if edge is not None else ("vertex", 0 if vertex is None else vertex)
    index = integer(index, kind)
    if not 0 <= index < cage.m:
        raise ValueError(
            f"{kind}={index} is out of range: the cage has {cage.m} "
            f"{'vertices' if kind == 'vertex' else 'edges'} (0 to {cage.m - 1})"
        )
    return kind, index


def target_cage(cage: coords.Cage, vertex: int | None = None, edge: int | None = None,
                displacement: float = DISPLACEMENT, halvings: int = HALVINGS) -> coords.Cage:
    """The deformation target: the chosen vertex or edge moved outward.

    The vertex moves along its vertex normal (the normalised sum of its two edges' outward
    normals), the edge (both its vertices) along its outward normal, by ``displacement *
    cage.radius`` (radius: largest centroid–vertex distance); while the result is not a
    simple polygon the amount is halved, at most ``halvings`` times.

    Parameters
    ----------
    cage : Cage
    vertex, edge : int, optional
        Exactly one.
    displacement : float
        Relative to ``cage.radius``.
    halvings : int

    Returns
    -------
    Cage
        Same vertex count and order as ``cage``.

    Raises
    ------
    ValueError
        If not exactly one of ``vertex`` and ``edge`` is given, it is out of range, or the
        target still self-intersects after ``halvings`` halvings (it never silently returns
        the source cage).
    """
    if vertex is None and edge is None:
        raise ValueError("target_cage needs a vertex or an edge to move, got neither")
    kind, index = _choice(cage, vertex, edge)
    halvings = integer(halvings, "halvings", minimum=0)
    outward = -cage.normals  # (m, 2); cage.normals point inward
    if kind == "vertex":
        direction = outward[index - 1] + outward[index]
        direction /= np.linalg.norm(direction)  # never 0: interior angles lie in (0, 2π)
        moved = [index]
    else:
        direction = outward[index]
        moved = [index, (index + 1) % cage.m]
    amount = displacement * cage.radius
    for _ in range(halvings + 1):
        v = cage.vertices.copy()
        v[moved] += amount * direction
        try:
            return coords.Cage(v)
        except ValueError:
            amount /= 2  # the move made the cage self-intersect
    raise ValueError(
        f"target_cage: moving {kind} {index} outward makes the cage self-intersect even after "
        f"{halvings} halvings of the displacement (down to {2 * amount:.3g}); no target cage"
    )


# ---------------------------------------------------------------------------- the view
class FieldView:
    """Panels, cached scheme evaluations and the current choice; see :func:`build_view`.

    Attributes
    ----------
    plotter : pyvista.Plotter
    cage : Cage
    mesh : pyvista.PolyData
        The flat mesh of the cage interior (:func:`coords.compare.viewer.scene.shape_mesh`).
    scheme : str
    kind : {"vertex", "edge"}
    index : int
    deform : bool
        Whether there is a deformation panel.
    deformed : bool
        Whether the texture panel shows the deformed (True) or the source shape.
    status : str
        A message shown under the title of panel 1 ("" for none); see :meth:`show_status`.
    """

    def __init__(self, cage, scheme, vertex, edge, deform, resolution, window_size, off_screen):
        self.cage = cage
        self.deform = deform
        self.deformed = True
        self.scheme, self.kind, self.index = self._checked(scheme, vertex, edge)
        self.mesh = scene.shape_mesh(cage, resolution)
        self.points = np.ascontiguousarray(self.mesh.points[:, :2])  # (n_points, 2)
        self._faces = self.mesh.regular_faces
        self._source_areas = triangle_doubled_areas(self.points, self._faces)
        self._coordinates: dict[str, coords.Coordinates] = {}
        self._evaluate(self.scheme)
        self.panels = 3 if deform else 2
        if window_size is None:
            window_size = (PANEL_SIZE[0] * self.panels, PANEL_SIZE[1])
        self.plotter = pv.Plotter(shape=(1, self.panels), window_size=list(window_size),
                                  off_screen=off_screen, border=False)
        self._uv = scene.texture_coordinates(self.points, cage.vertices)
        self._checker = scene.checker_texture(12, 32)
        self.status = ""
        self.draw(reset_camera=True)

    # ------------------------------------------------------------------ choice
    def _checked(self, scheme, vertex, edge):
        """Validate a (scheme, vertex, edge) request; returns (scheme, kind, index)."""
        cls = coords.scheme_class(scheme)
        kind, index = _choice(self.cage, vertex, edge)
        if kind == "edge" and not cls.hermite:
            raise ValueError(
                f"edge={index} asks for a beta field, but scheme {scheme!r} has no beta "
                f"coordinates (schemes with beta: {', '.join(schemes_with_beta()) or 'none'}); ask "
                f"for a vertex (alpha) field instead"
            )
        return scheme, kind, index

    def select(self, scheme=None, vertex=None, edge=None, deformed=None) -> None:
        """Change what is shown and redraw; arguments left as None keep their current value.

        Raises
        ------
        ValueError, TypeError
            For an unknown scheme, an index out of range, an edge for a scheme without β, or
            no target cage (:func:`target_cage`); the view keeps its previous state.
        """
        scheme = self.scheme if scheme is None else scheme
        if vertex is None and edge is None:
            vertex, edge = (self.index, None) if self.kind == "vertex" else (None, self.index)
        checked = self._checked(scheme, vertex, edge)
        self._evaluate(checked[0])  # before changing state: building a scheme may fail
        if self.deform:
            target_cage(self.cage, **{checked[1]: checked[2]})  # and so may the target
        self.scheme, self.kind, self.index = checked
        if deformed is not None:
            self.deformed = bool(deformed)
        self.status = ""
        self.draw()

    def show_status(self, message: str) -> None:
        """Show a one-line message in panel 1 (cut to ``STATUS_LENGTH`` characters) and redraw."""
        self.status = message if len(message) <= STATUS_LENGTH else message[:STATUS_LENGTH - 3] + "..."
        self.draw()

    def _evaluate(self, scheme: str) -> coords.Coordinates:
        if scheme not in self._coordinates:
            self._coordinates[scheme] = coords.make(scheme, self.cage)(self.points)
        return self._coordinates[scheme]

    def field(self) -> np.ndarray:
        """(n_points,) values of the chosen α_j or β_k at the mesh points."""
        res = self._coordinates[self.scheme]
        return np.asarray((res.alpha if self.kind == "vertex" else res.beta)[:, self.index])

    def target(self) -> coords.Cage:
        """The deformation target of the current choice (:func:`target_cage`)."""
        return target_cage(self.cage, **{self.kind: self.index})

    def deformation(self, target: coords.Cage | None = None) -> np.ndarray:
        """(n_points, 2) images of the mesh points under the map to ``target`` (default
        :meth:`target`), with the orthogonal normal derivatives for schemes with β (paper
        Eq. 4 and Sec. 5.1)."""
        target = self.target() if target is None else target
        res = self._coordinates[self.scheme]
        d = orthogonal_derivatives(self.cage, target.vertices) if res.beta is not None else None
        return res.interpolate(target.vertices, d)

    @property
    def label(self) -> str:
        return f"{'alpha' if self.kind == 'vertex' else 'beta'}_{self.index}"

    # ------------------------------------------------------------------ drawing
    def draw(self, reset_camera: bool = False) -> None:
        """(Re)draw every panel for the current choice; named actors are replaced in place."""
        values = self.field()
        lut, clim = scene.diverging_lut(values)
        self._draw_field(values, lut, clim)
        self._draw_height(values, lut, clim)
        if self.deform:
            self._draw_deformation()
        if reset_camera:
            self._set_cameras()
        self.plotter.render()

    def _add_marker(self, name, z=0.0):
        """The chosen vertex (as a point) or edge (as a line), lifted to height z."""
        v = self.cage.vertices
        if self.kind == "vertex":
            self.plotter.add_mesh(pv.PolyData(scene.with_z(v[self.index], z)), color=_HIGHLIGHT,
                                  point_size=14, render_points_as_spheres=True, name=name,
                                  reset_camera=False)
        else:
            ends = v[[self.index, (self.index + 1) % self.cage.m]]
            self.plotter.add_mesh(pv.lines_from_points(scene.with_z(ends, z)), color=_HIGHLIGHT,
                                  line_width=6, name=name, reset_camera=False)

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
        p.add_mesh(scene.outline(self.cage.vertices), color="black", line_width=2, name="cage",
                   reset_camera=False)
        self._add_marker("marker")
        if self.cage.m <= _MAX_LABELS and "labels" not in p.renderer.actors:
            p.add_point_labels(scene.with_z(self.cage.vertices), [str(j) for j in range(self.cage.m)],
                               font_size=11, point_size=1, shape_opacity=0.5, always_visible=True,
                               name="labels", reset_camera=False)
        p.add_text(f"{self.scheme}: {self.label}", position="upper_left", font_size=11, name="title")
        if self.status:  # fixed size, below the title: a corner annotation would shrink to fit
            p.add_text(self.status, position=(5, int(0.88 * p.window_size[1])), font_size=8,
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
        p.add_mesh(scene.outline(self.cage.vertices), color="gray", line_width=1, name="cage",
                   reset_camera=False)
        z = scale * values[self._marker_point_index()] if self.kind == "vertex" else 0.0
        self._add_marker("marker", z)
        p.add_text(f"height field of {self.label}", position="upper_left", font_size=11, name="title")

    def _marker_point_index(self) -> int:
        """Mesh point closest to the chosen vertex (render_mesh puts one on every vertex)."""
        return int(np.argmin(np.linalg.norm(self.points - self.cage.vertices[self.index], axis=1)))

    def _draw_deformation(self):
        p = self.plotter
        p.subplot(0, 2)
        target = self.target()
        mapped = self.deformation(target) if self.deformed else self.points
        textured = self.mesh.copy()
        textured.points[:, :2] = mapped
        textured.active_texture_coordinates = self._uv
        p.add_mesh(textured, texture=self._checker, lighting=False, name="texture", reset_camera=False)
        folded = scene.folded_triangles(self._source_areas, mapped, self._faces)
        if folded.any():
            p.add_mesh(textured.extract_cells(np.flatnonzero(folded)), color=scene.FOLDED, lighting=False,
                       name="folded", reset_camera=False)
        else:
            p.remove_actor("folded")
        p.add_mesh(scene.outline(self.cage.vertices, 0.01), color="gray", line_width=1, name="source",
                   reset_camera=False)
        p.add_mesh(scene.outline(target.vertices, 0.02), color="black", line_width=2, name="target",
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

    # ------------------------------------------------------------------ window
    def add_widgets(self) -> dict:
        """The window's sliders and check boxes (:func:`coords.compare.viewer.widgets.add_field_widgets`);
        returns them by name."""
        return add_field_widgets(self)

    # ------------------------------------------------------------------ output
    def screenshot(self, filename=None) -> np.ndarray:
        """(height, width, 3) uint8 image of the window; also written to ``filename`` if given."""
        return self.plotter.screenshot(filename, return_img=True)

    def close(self) -> None:
        self.plotter.close()


def schemes_with_beta() -> list[str]:
    """The registered schemes that have β (edge) coordinates."""
    return [n for n in coords.available() if coords.scheme_class(n).hermite]


def build_view(
    cage=DEFAULT_CAGE,
    scheme: str = DEFAULT_SCHEME,
    vertex: int | None = None,
    edge: int | None = None,
    deform: bool = False,
    resolution: int = 60,
    window_size=None,
    off_screen: bool | None = None,
) -> FieldView:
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
    FieldView
        ``view.plotter`` is ready to ``show()`` (after ``view.add_widgets()``) or to
        ``view.screenshot(...)``.

    Raises
    ------
    ValueError, TypeError
        For an unknown cage or scheme, a bad index, an edge for a scheme without β, or a bad
        resolution or window size.
    """
    cage = _cli.cage(cage)
    resolution = integer(resolution, "resolution", minimum=4)
    window_size = _cli.window_pixels(window_size)
    return FieldView(cage, scheme, vertex, edge, bool(deform), resolution, window_size, off_screen)


# ---------------------------------------------------------------------------- command line
def parser() -> _cli.Parser:
    """The argument parser of ``python -m compare.viewer``."""
    p = _cli.parser("compare.viewer", "Show one coordinate function (and optionally the deformation it "
                                      "drives) in a pyvista window, or write a screenshot.", DEFAULT_CAGE)
    p.add_argument("--scheme", default=DEFAULT_SCHEME, help=f"coordinate scheme (default {DEFAULT_SCHEME}; see --list)")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--vertex", type=int, metavar="J", help="show alpha_J (default: vertex 0)")
    which.add_argument("--edge", type=int, metavar="K", help="show beta_K (schemes with beta only)")
    p.add_argument("--deform", action="store_true",
                   help="add the deformation panel (the vertex or edge moved outward)")
    _cli.add_size_arguments(p)
    p.add_argument("--screenshot", metavar="FILE", help="render off screen and write a PNG instead")
    p.add_argument("--out", metavar="DIR",
                   help="render off screen and write the PNG into DIR (named after cage, scheme "
                        "and index unless --screenshot names it)")
    p.add_argument("--list", action="store_true", help="list the schemes and built-in cages and exit")
    return p


def listing() -> str:
    """What ``--list`` prints: the schemes (marked if they have β) and the built-in cages."""
    lines = ["schemes (beta: has edge coordinates):"]
    lines += [f"  {name}{'  (beta)' if coords.scheme_class(name).hermite else ''}" for name in coords.available()]
    return "\n".join(lines + _cli.cage_listing())


def main(argv=None) -> int:
    """Command-line entry point; returns the exit status.

    Raises
    ------
    ValueError, TypeError, OSError
        For a bad cage, scheme, index or screenshot path, or a window asked for where none can
        open (:func:`cli` prints them as one line).
    """
    args = parser().parse_args(argv)
    if args.list:
        print(listing())
        return 0
    cage = _cli.cage(args.cage, loop=args.loop)
    if args.out is not None:
        # --out DIR: render off screen into DIR (as every experiment does with --out)
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        what = f"edge{args.edge}" if args.edge is not None else f"vertex{args.vertex or 0}"
        args.screenshot = str(out / (args.screenshot or f"field_{Path(args.cage).stem}_{args.scheme}_{what}.png"))
    if args.screenshot is not None:
        _cli.check_png(args.screenshot)
        _cli.quiet_vtk_without_display()
    else:
        coords.scheme_class(args.scheme)  # a misspelled scheme is reported before the display
        _cli.require_window(_WINDOW_HINT)
    with closing(build_view(cage, scheme=args.scheme, vertex=args.vertex, edge=args.edge, deform=args.deform,
                            resolution=args.resolution, window_size=args.window_size,
                            off_screen=True if args.screenshot else None)) as view:
        if args.screenshot is not None:
            view.screenshot(args.screenshot)
            print(f"wrote {args.screenshot}")
            return 0
        return _cli.show(view, f"compare.viewer: {args.cage}")


#: :func:`main` with its errors printed as one line ``viewer: error: ...`` on stderr and exit
#: status 2 (what ``python -m compare.viewer`` runs).
cli = _cli.command(main, PROG)


if __name__ == "__main__":
    sys.exit(cli())
