"""Drag control points and watch a point-to-point deformation follow, in a pyvista window.

::

    python -m compare.viewer.p2p --cage rectangle --method thickness
    python -m compare.viewer.p2p --cage l_shape --method vhm --points "0.5,0.5;1.5,0.5;0.5,1.5"
    python -m compare.viewer.p2p --cage rectangle --screenshot rectangle.png      # off screen
    python -m compare.viewer.p2p --cage rectangle --replay 20 --out drag/ --drag 0,1  # off screen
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
cross-section there that lies farthest from the boundary.  For the rectangle this gives
(0.5, 0.5), (2, 0.5) and (3.5, 0.5).

Without a display, or with pyvista set to render off screen, asking for the window is an
error that says how to get images instead; errors print one line ``viewer.p2p: error: ...``
and exit with status 2 (:mod:`coords.compare.viewer.cli`).

Modules, one job each: :mod:`.points` (the default control points and ``--points``),
:mod:`.view` (the scene and the warm-started solves), :mod:`.replay` (the scripted drag off
screen), :mod:`.command` (the command line).
"""

from .command import PROG, cli, listing, main, parser
from .points import AXIS_QUANTILES, default_control_points, parse_points, principal_axis
from .replay import DRAG_FRACTION, replay
from .view import DEFAULT_CAGE, DEFAULT_METHOD, WINDOW_SIZE, P2PView, build_view, method_name

__all__ = ["P2PView", "build_view", "method_name", "default_control_points", "principal_axis",
           "parse_points", "replay", "main", "cli", "parser", "listing", "AXIS_QUANTILES",
           "DRAG_FRACTION", "DEFAULT_CAGE", "DEFAULT_METHOD", "WINDOW_SIZE", "PROG"]
