"""Checks shared by the command-line tests (``coords.compare.viewer``, ``coords.compare.viewer.p2p`` and
``python -m experiments``): every error is one stderr line ``PROG: error: ...`` with exit status 2
(docs/schemes.md, "Looking at coordinates"), and a window asked for where none can open is such an error."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def one_error_line(capsys, run, argv, prog: str, pattern: str, exits: bool = False) -> str:
    """``run(argv)`` fails with status 2 and exactly one stderr line ``prog: error: ...``
    matching ``pattern``, nothing on stdout (no traceback); returns that line.

    ``exits``: the status is raised as ``SystemExit`` (an argparse-style ``main``) instead of
    returned (the viewers' ``cli``).
    """
    if exits:
        with pytest.raises(SystemExit) as exit_info:
            run(argv)
        status = exit_info.value.code
    else:
        status = run(argv)
    captured = capsys.readouterr()
    assert status == 2
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f"{prog}: error: ")
    assert re.search(pattern, lines[0]), lines[0]
    return lines[0]


def usage_and_error_line(capsys, main, argv, prog: str, message: str) -> None:
    """argparse's refusal: ``main(argv)`` raises ``SystemExit(2)``, prints nothing on stdout and,
    besides the usage, exactly one stderr line ``prog: error: message`` (a full match)."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    errors = [line for line in captured.err.splitlines() if "error:" in line]
    assert len(errors) == 1 and re.fullmatch(rf"{prog}: error: {message}", errors[0]), captured.err


def no_window_is_an_error(capsys, monkeypatch, run, argv, prog: str, hint: str) -> None:
    """``run(argv)`` asks for a window: with pyvista set to render off screen (``show()`` would
    return at once), and without ``DISPLAY`` / ``WAYLAND_DISPLAY`` (where that decides: not on
    Windows or macOS), it fails with one error line (:func:`one_error_line`) that says why and
    matches ``hint`` (how to get images instead)."""
    import pyvista as pv

    from coords.compare.viewer.cli import has_display

    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(pv, "OFF_SCREEN", True)
    one_error_line(capsys, run, argv, prog, r"pyvista is set to render off screen.*" + hint)
    monkeypatch.setattr(pv, "OFF_SCREEN", False)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if not has_display():
        one_error_line(capsys, run, argv, prog, r"no display to open a window on.*" + hint)


def no_display_from_the_command_line(module: str, args, prog: str) -> None:
    """``python -m module *args`` in a fresh process without a display fails with status 2 and
    one stderr line ``prog: error: no display ...``."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "PYVISTA_OFF_SCREEN")}
    env["PYTHONPATH"] = str(ROOT)
    done = subprocess.run([sys.executable, "-m", module, *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stdout == ""
    assert done.stderr.strip().splitlines() == [done.stderr.strip()]
    assert done.stderr.startswith(f"{prog}: error: no display")


def distinct_colours(image) -> int:
    """How many distinct colours an (H, W, C) image has."""
    return len(np.unique(image.reshape(-1, image.shape[-1]), axis=0))
