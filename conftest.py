"""Progress for the test suite: a line for every test that takes longer than a few seconds.

``pytest -q`` prints one dot per test, so a parametrisation that runs for half a minute (an
experiment's quick mode, a converged FEM reference) looks like a hang. This plugin announces the
tests marked ``slow`` when they start and prints, after any test that took longer than
``SLOW_SECONDS``, one line with its duration and node id. ``--durations`` at the end of the run
lists the slowest ones again.
"""

from __future__ import annotations

import time

import pytest

#: A test running longer than this gets its own line (seconds).
SLOW_SECONDS = 5.0


def _reporter(config):
    return config.pluginmanager.get_plugin("terminalreporter")


def _line(reporter, text: str) -> None:
    """One line of its own, also when ``-q`` has left a row of dots unfinished."""
    writer = getattr(reporter, "_tw", None)
    if writer is not None and getattr(writer, "width_of_current_line", 0) > 0:
        reporter.write("\n")
    reporter.write_line(text)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    reporter = _reporter(item.config)
    if reporter is not None and item.get_closest_marker("slow") is not None:
        _line(reporter, f"[slow, started] {item.nodeid}")
    start = time.perf_counter()
    yield
    seconds = time.perf_counter() - start
    if reporter is not None and seconds > SLOW_SECONDS:
        _line(reporter, f"[{seconds:5.1f} s] {item.nodeid}")
