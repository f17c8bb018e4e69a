"""Progress lines for the long-running commands (``python -m experiments``,
``python -m compare.benchmark``): a line at least every ``every`` seconds while a step runs, so
that a run is never silent for minutes."""

from __future__ import annotations

import contextlib
import sys
import threading
import time

#: seconds between two progress lines of :func:`heartbeat`
EVERY = 30.0


@contextlib.contextmanager
def heartbeat(what: str, every: float | None = None, stream=None):
    """While the ``with`` block runs, print ``what: still running, T s`` every ``every`` seconds
    (from a daemon thread) to ``stream`` (default ``sys.stderr``, looked up when each line is
    printed); nothing is printed for a block shorter than ``every``.

    Parameters
    ----------
    what : str
        What runs, as the lines name it (e.g. ``"[3/15] fem_vs_bem"``).
    every : float, optional
        Seconds between lines, > 0; None: :data:`EVERY` (read at the call).
    stream : file-like, optional
        Where the lines go; None: ``sys.stderr``.

    Raises
    ------
    ValueError
        If ``every`` is not positive.
    """
    every = EVERY if every is None else every
    if not every > 0:
        raise ValueError(f"every must be > 0 seconds, got {every!r}")
    done = threading.Event()
    start = time.perf_counter()

    def beat():
        while not done.wait(every):
            print(f"{what}: still running, {time.perf_counter() - start:.0f} s",
                  file=stream or sys.stderr, flush=True)

    thread = threading.Thread(target=beat, name=f"heartbeat {what}", daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        thread.join()
