"""Shared fixtures: the built-in cages and reproducible random points."""

from __future__ import annotations

import functools
import os

if os.environ.get("PYTEST_XDIST_WORKER"):
    # one of several pytest-xdist workers sharing the cores: one thread each for BLAS, numba
    # and the chunked evaluation, or the workers oversubscribe the machine (a dense QR ran 10x
    # slower with 2 workers x 2 BLAS threads on 2 cores); set before numpy is imported
    for variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
                     "NUMBA_NUM_THREADS", "COORDS_NUM_THREADS"):
        os.environ.setdefault(variable, "1")

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

import coords
from coords import shapes

# hypothesis: "ci" (the default) draws the same examples on every run, so a red CI is
# reproducible; "dev" (HYPOTHESIS_PROFILE=dev) draws new ones each run, to look for failures
_SHARED = dict(deadline=None, print_blob=True,
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.register_profile("ci", derandomize=True, **_SHARED)
settings.register_profile("dev", derandomize=False, **_SHARED)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# tests of the tests: register deliberately wrong schemes (tests/wrong_schemes.py) so that every
# parametrisation over coords.available() includes them
if os.environ.get("COORDS_TEST_WRONG_SCHEMES") == "1":
    import wrong_schemes

    wrong_schemes.register_all()

def pytest_sessionstart(session):
    """Before pytest-xdist starts its workers, compile the numba kernels into numba's cache in
    parallel processes, one per group of :mod:`coords.kernels.warmup`: on a fresh clone every
    worker would otherwise compile every kernel itself (about two minutes of CPU each)."""
    workers = getattr(session.config.option, "numprocesses", None)
    if os.environ.get("PYTEST_XDIST_WORKER") or not workers:
        return
    import subprocess
    import sys
    import time

    from coords.kernels.warmup import GROUPS

    start = time.perf_counter()
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1",
               NUMBA_NUM_THREADS="1")
    jobs = [subprocess.Popen([sys.executable, "-m", "coords.kernels.warmup", "--group", group],
                             env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            for group in GROUPS]
    for job in jobs:
        out, err = job.communicate()
        if job.returncode != 0:
            raise pytest.UsageError(f"compiling the numba kernels failed:\n{err}")
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is not None:
        reporter.write_line(f"numba kernels compiled or loaded from the cache in "
                            f"{time.perf_counter() - start:.0f} s ({len(jobs)} processes)")


CAGE_NAMES = ["square", "l_shape", "star", "comb"]


@functools.lru_cache(maxsize=None)
def built_scheme(name: str, cage_name: str) -> coords.Scheme:
    """``coords.make(name, <built-in cage>)`` at the default options, built once per test
    process and shared by the modules that check the same schemes on the same cages
    (test_contract, test_lightning, test_igl_biharmonic, test_bem); the tests only evaluate
    the schemes, they never modify them."""
    return coords.make(name, shapes.builtin.vertices(cage_name))


@pytest.fixture(params=CAGE_NAMES)
def cage(request) -> coords.Cage:
    return coords.Cage(shapes.builtin.vertices(request.param))


def interior_points(cage: coords.Cage, n: int, seed: int = 0, margin: float = 0.0) -> np.ndarray:
    """Up to n uniformly random points strictly inside the cage (seeded), optionally farther
    than ``margin`` from the boundary."""
    pts = cage.sample_interior(4 * n, seed=seed, oversample=1)
    if margin > 0:
        pts = pts[cage.boundary_distance(pts) > margin]
    return pts[:n]


def oriented_cages(names=("square", "l_shape", "star", "comb")):
    """(label, vertices) for each built-in cage, counter-clockwise and clockwise ("-cw")."""
    out = []
    for name in names:
        v = shapes.builtin.vertices(name)
        out += [(name, v), (name + "-cw", v[::-1].copy())]
    return out
