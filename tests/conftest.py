"""Shared fixtures: the built-in cages and reproducible random points."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

import coords
from coords import shapes

# hypothesis: fixed, derandomized settings so every run draws the same examples
settings.register_profile(
    "ci", derandomize=True, deadline=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

CAGE_NAMES = ["square", "l_shape", "star", "comb"]


@pytest.fixture(params=CAGE_NAMES)
def cage(request) -> coords.Cage:
    return coords.Cage(shapes.builtin(request.param))


def interior_points(cage: coords.Cage, n: int, seed: int = 0, margin: float = 0.0) -> np.ndarray:
    """Up to n uniformly random points strictly inside the cage (seeded)."""
    rng = np.random.default_rng(seed)
    lo, hi = cage.vertices.min(axis=0), cage.vertices.max(axis=0)
    pts = rng.uniform(lo, hi, size=(4 * n, 2))
    pts = pts[cage.contains(pts, boundary=False)]
    if margin > 0:
        pts = pts[boundary_distance(cage, pts) > margin]
    return pts[:n]


def boundary_distance(cage: coords.Cage, pts: np.ndarray) -> np.ndarray:
    """Distance of each point to the cage boundary."""
    v, e = cage.vertices, cage.edges
    t = np.clip(np.einsum("nmk,mk->nm", pts[:, None] - v[None], e) / np.einsum("mk,mk->m", e, e), 0, 1)
    closest = v[None] + t[..., None] * e[None]
    return np.linalg.norm(pts[:, None] - closest, axis=2).min(axis=1)


def edge_points(cage: coords.Cage, ts) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points at parameters ts on every edge: (points, edge index, parameter)."""
    ts = np.asarray(ts, dtype=float)
    edge = np.repeat(np.arange(cage.m), len(ts))
    t = np.tile(ts, cage.m)
    return cage.vertices[edge] + t[:, None] * cage.edges[edge], edge, t


def hat_functions(cage: coords.Cage, edge: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(K, m) piecewise-linear boundary hat functions at points given by (edge, t)."""
    hats = np.zeros((len(edge), cage.m))
    rows = np.arange(len(edge))
    hats[rows, edge] += 1 - t
    hats[rows, (edge + 1) % cage.m] += t
    return hats


def oriented_cages(names=("square", "l_shape", "star", "comb")):
    """(label, vertices) for each built-in cage, counter-clockwise and clockwise ("-cw")."""
    out = []
    for name in names:
        v = shapes.builtin(name)
        out += [(name, v), (name + "-cw", v[::-1].copy())]
    return out
