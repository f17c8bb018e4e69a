"""The command line of the point-to-point view: ``python -m compare.viewer.p2p``
(:func:`main`, :func:`cli`); the options are described in :mod:`coords.compare.viewer.p2p`."""

from __future__ import annotations

import argparse
import ast
from contextlib import closing

import numpy as np

import coords.p2p as p2p

from .. import cli as _cli
from .points import default_control_points, parse_points
from .replay import DRAG_FRACTION
from .view import DEFAULT_CAGE, DEFAULT_METHOD, WINDOW_SIZE, build_view, method_name

PROG = "viewer.p2p"
_WINDOW_HINT = ("use --screenshot FILE for an image of the initial state or --replay STEPS "
                "--out DIR for the frames of a scripted drag")


def _vector(text: str, name: str) -> np.ndarray:
    try:
        dx, dy = (float(c) for c in str(text).split(","))
    except ValueError:
        raise ValueError(f"{name}: expected 'dx,dy', got {text!r}") from None
    if not (np.isfinite(dx) and np.isfinite(dy)):
        raise ValueError(f"{name}: expected finite 'dx,dy', got {text!r}")
    return np.array([dx, dy])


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
