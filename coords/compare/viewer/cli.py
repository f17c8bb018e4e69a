"""The command line shared by ``python -m compare.viewer`` and ``python -m compare.viewer.p2p``.

Both commands take ``--cage`` / ``--loop`` (a built-in name or a cage file,
:func:`coords.io.cage_from_argument`), ``--resolution`` and ``--window-size``, write PNGs with
``--screenshot FILE`` and list what they offer with ``--list``.  Every error, argparse's
included, is one line ``PROG: error: ...`` on stderr with exit status 2 (:func:`report_errors`).

Asking for a window where none can open is an error too (:func:`no_window_reason`): on Linux
without ``DISPLAY`` / ``WAYLAND_DISPLAY``, or with pyvista set to render off screen.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

import coords
import coords.p2p
from coords import shapes
from coords._validate import integer
from coords.io import cage_from_argument

#: What :func:`report_errors` prints as one line (anything else is a bug and keeps its traceback);
#: ImportError: a scheme or method whose backend is not installed (``coords.unavailable()``).
ERRORS = (ValueError, TypeError, OSError, ImportError, coords.p2p.NotConverged,
          FloatingPointError, np.linalg.LinAlgError)


class UsageError(ValueError):
    """A command-line error found by argparse (reported like every other error)."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser that raises :class:`UsageError` instead of printing usage and exiting."""

    def error(self, message):
        raise UsageError(message)


# ---------------------------------------------------------------------------- display
def has_display() -> bool:
    """Whether a window can open: always on Windows and macOS, else an X11 or Wayland display
    named by ``DISPLAY`` or ``WAYLAND_DISPLAY``."""
    if sys.platform.startswith(("win", "darwin")):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def no_window_reason(hint: str) -> str | None:
    """Why no interactive window can be shown (``hint``: how to get images instead), or None.

    No display (:func:`has_display`), or pyvista set to render off screen (``pyvista.OFF_SCREEN``,
    e.g. from ``PYVISTA_OFF_SCREEN``), where ``show()`` would return at once without a window.
    """
    if not has_display():
        return f"no display to open a window on (DISPLAY and WAYLAND_DISPLAY are unset): {hint}"
    import pyvista as pv

    if pv.OFF_SCREEN:
        return f"pyvista is set to render off screen (pyvista.OFF_SCREEN / PYVISTA_OFF_SCREEN): {hint}"
    return None


def require_window(hint: str) -> None:
    """Raise ValueError(:func:`no_window_reason`) if no window can open."""
    reason = no_window_reason(hint)
    if reason is not None:
        raise ValueError(reason)


def quiet_vtk_without_display() -> None:
    """Off screen on a headless machine VTK first tries an X window and logs "bad X server
    connection" before rendering anyway: keep only its errors."""
    if not has_display():
        from vtkmodules.vtkCommonCore import vtkLogger

        vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_ERROR)


# ---------------------------------------------------------------------------- arguments
def window_size(text: str) -> tuple[int, int]:
    """argparse type of ``--window-size``: ``"WIDTHxHEIGHT"`` -> (width, height)."""
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels, e.g. 900x520, got {text!r}")
    return width, height


def parser(prog: str, description: str, default_cage: str) -> Parser:
    """The :class:`Parser` of ``python -m prog`` with its cage arguments
    (:func:`add_cage_arguments`, default ``default_cage``)."""
    p = Parser(prog=f"python -m {prog}", description=description)
    add_cage_arguments(p, default_cage)
    return p


def add_cage_arguments(parser: argparse.ArgumentParser, default: str) -> None:
    """``--cage NAME|FILE`` (default ``default``) and ``--loop K``."""
    parser.add_argument("--cage", default=default,
                        help=f"built-in cage name or SVG/DXF/JSON/CSV file (default {default})")
    parser.add_argument("--loop", type=int, default=0,
                        help="closed loop of a drawing, by decreasing area (default 0, the largest)")


def add_size_arguments(parser: argparse.ArgumentParser, window=None) -> None:
    """``--resolution N`` (mesh grid points, default 60) and ``--window-size WxH`` (default
    ``window``: (width, height) or None)."""
    parser.add_argument("--resolution", type=int, default=60, help="mesh grid points along the longer side")
    default = "" if window is None else f" (default {window[0]}x{window[1]})"
    parser.add_argument("--window-size", type=window_size, default=window, metavar="WxH",
                        help=f"window or image size in pixels{default}")


def cage(value, loop: int = 0) -> coords.Cage:
    """The cage a view shows: ``value`` a built-in cage name or a cage file (``loop``: which closed
    loop of a drawing, :func:`coords.io.cage_from_argument`), a :class:`coords.Cage`, or (m, 2)
    vertices."""
    if isinstance(value, (str, os.PathLike)):
        return cage_from_argument(value, loop=loop)
    return coords.as_cage(value)


def window_pixels(window_size):
    """``window_size`` checked: None (the view's default), or (width, height) integers >= 50.

    Raises
    ------
    ValueError, TypeError
        Naming ``window_size``.
    """
    if window_size is None:
        return None
    if len(window_size) != 2:
        raise ValueError(f"window_size must be (width, height), got {window_size!r}")
    return tuple(integer(w, "window_size", minimum=50) for w in window_size)


def check_png(filename, flag: str = "--screenshot") -> Path:
    """The path of a PNG to write: its directory must exist and its suffix be ``.png``.

    Raises
    ------
    ValueError
        Naming ``flag``.
    """
    target = Path(filename)
    if not target.parent.is_dir():
        raise ValueError(f"{flag}: directory {str(target.parent)!r} does not exist")
    if target.suffix.lower() != ".png":
        raise ValueError(f"{flag} must name a .png file, got {str(target)!r}")
    return target


def cage_listing() -> list[str]:
    """``--list`` lines of the built-in cages and their vertex counts."""
    return ["built-in cages:"] + [f"  {name}  ({len(shapes.builtin.vertices(name))} vertices)"
                                  for name in sorted(shapes.BUILTIN)]


def report_errors(main, argv, prog: str) -> int:
    """``main(argv)``, with an error of :data:`ERRORS` printed as one line ``prog: error: ...``
    on stderr and exit status 2.

    Parameters
    ----------
    main : callable(argv) -> int
    argv : list of str or None
    prog : str

    Returns
    -------
    int
        ``main``'s status, or 2.
    """
    try:
        return main(argv)
    except ERRORS as exc:
        message = " ".join(str(exc).split()) or type(exc).__name__
        print(f"{prog}: error: {message}", file=sys.stderr)
        return 2


def command(main, prog: str):
    """The command ``cli(argv=None) -> int`` of ``main``: :func:`report_errors` with ``prog``
    (what ``python -m compare.viewer`` and ``python -m compare.viewer.p2p`` run)."""

    def cli(argv=None) -> int:
        return report_errors(main, argv, prog)

    cli.__doc__ = (f":func:`main` with its errors printed as one line ``{prog}: error: ...`` on stderr and "
                   f"exit status 2; returns the exit status.")
    return cli


def show(view, title: str) -> int:
    """Open the interactive window of ``view`` (its widgets added) titled ``title``; returns the
    exit status 0 once the window is closed."""
    view.add_widgets()
    view.plotter.show(title=title)
    return 0
