"""Whether the pyvista viewers can open a window (shared by ``compare.inspect`` and ``compare.p2p_view``)."""

from __future__ import annotations

import os
import sys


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
