"""Hypothesis property tests on random simple polygons (non-convex, not only star-shaped).

Every registered scheme is tested; schemes built on a mesh get fewer examples (their set-up is
expensive), never none.  Tolerances are each scheme's declared ``tolerance``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import coords
from polygons import polygons

SCHEMES = coords.available()


#: Schemes whose set-up is an adaptive fit of seconds to minutes per polygon: fewer examples,
#: and options that bound the fit, a fit stopped there accepted (the properties below do not
#: depend on its tolerance).
FITTED = {"harmonic_lightning": {"tol": 1e-6, "max_columns": 1500, "not_converged": "warn"},
          "biharmonic_lightning": {"tol": 1e-6, "max_columns": 2000, "not_converged": "warn"}}


def examples(name: str, fast: int) -> int:
    """Examples per property: fewer for mesh-based (non-smooth) and fitted schemes."""
    if name in FITTED:
        return max(2, fast // 8)
    return fast if coords.scheme_class(name).smooth else max(3, fast // 8)


def build(name, vertices):
    return coords.make(name, vertices, **FITTED.get(name, {}))


def fit_tolerance(*schemes) -> float:
    """Two fits of the same coordinates on transformed or relabelled cages are different
    approximations, each within its boundary residual of the exact functions; their difference
    inside is bounded by the residuals (maximum principle, harmonic; Agmon-Miranda, biharmonic,
    with a constant of the polygon): 10x the larger residual leaves room for that constant."""
    return 10.0 * max(max(r for r in s.residual.values() if r is not None) for s in schemes)


def sample(cage: coords.Cage, rng, n_inside=60, n_boundary=30):
    """Interior points, boundary points and points 1e-12 (relative) inside the boundary."""
    lo, hi = cage.vertices.min(axis=0), cage.vertices.max(axis=0)
    pts = rng.uniform(lo, hi, size=(6 * n_inside, 2))
    inside = pts[cage.contains(pts, boundary=False)][:n_inside]
    edge = rng.integers(0, cage.m, n_boundary)
    t = rng.uniform(0.02, 0.98, n_boundary)
    on = cage.vertices[edge] + t[:, None] * cage.edges[edge]
    near = on + 1e-12 * cage.diameter * cage.normals[edge]
    return inside, on, near, edge, t


def run_property(name, vertices, seed, check):
    cage = coords.Cage(vertices)
    scheme = build(name, cage)
    check(scheme, cage, np.random.default_rng(seed))


def check_reproduction(scheme, cage, rng):
    inside, on, near, edge, t = sample(cage, rng)
    tol = scheme.tolerance
    for pts in (inside, on, near):
        res = scheme(pts)
        assert np.abs(res.alpha.sum(axis=1) - 1).max() <= tol  # Eq. (6)
        if scheme.linear_precision:
            recon = res.alpha @ cage.vertices
            if res.beta is not None:
                recon = recon + res.beta @ cage.normals  # Eq. (5)
            assert np.abs(recon - pts).max() <= tol * cage.diameter
    if scheme.lagrange:
        res = scheme(cage.vertices)
        assert np.abs(res.alpha - np.eye(cage.m)).max() <= tol
        if res.beta is not None:
            assert np.abs(res.beta).max() <= tol * cage.diameter
    if scheme.edge_interpolating:
        assert np.abs(scheme(on).alpha - cage.hat_functions(edge, t)).max() <= tol


@pytest.mark.parametrize("name", SCHEMES)
def test_reproduction_on_random_polygons(name):
    @settings(max_examples=examples(name, 25))
    @given(polygons(), st.integers(0, 1000))
    def prop(vertices, seed):
        run_property(name, vertices, seed, check_reproduction)

    prop()


def transforms(draw_scale, angle, reflect, shift):
    """An affine similarity x -> s R x + shift (R a rotation, optionally composed with a reflection)."""
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    if reflect:
        rot = rot @ np.diag([1.0, -1.0])
    return lambda x: draw_scale * x @ rot.T + shift


@pytest.mark.parametrize("name", [n for n in SCHEMES if coords.scheme_class(n).smooth])
def test_similarity_invariance(name):
    """α is invariant and β scales with length under translation, rotation, reflection, scale."""

    @settings(max_examples=examples(name, 20))
    @given(
        polygons(),
        st.floats(-3.0, 3.0),  # log10 of the scale: 1e-3 .. 1e3
        st.floats(0.0, 2 * np.pi),
        st.booleans(),
        st.tuples(st.floats(-10, 10), st.floats(-10, 10)),
    )
    def prop(vertices, log_scale, angle, reflect, shift):
        # the shift is drawn in units of the cage size: a shift far larger than the cage would
        # round its vertices, and then the test would measure that rounding, not the scheme
        scale = 10.0**log_scale
        f = transforms(scale, angle, reflect, scale * np.array(shift))
        cage = coords.Cage(vertices)
        pts = sample(cage, np.random.default_rng(0), n_inside=40, n_boundary=10)[0]
        pts = pts[cage.boundary_distance(pts) > 1e-3 * cage.diameter]
        first, second = build(name, cage), build(name, f(cage.vertices))
        base, moved = first(pts), second(f(pts))
        # rounding amplified by the system's conditioning: 3.9e-12 in α over 40 random
        # polygons, but 1.5e-10 on a 10-gon with a straight and two nearly straight vertices
        # (collinear drawn points), whatever the transformation (a 1e-3 shift: 9.3e-11)
        tol = fit_tolerance(first, second) if name in FITTED else 1e-9
        assert np.abs(moved.alpha - base.alpha).max() <= tol
        if base.beta is not None:
            assert np.abs(moved.beta / scale - base.beta).max() <= tol * cage.diameter

    prop()


@pytest.mark.parametrize("name", SCHEMES)
def test_cyclic_relabelling_permutes_columns(name):
    @settings(max_examples=examples(name, 15))
    @given(polygons(), st.integers(1, 10))
    def prop(vertices, shift):
        shift = shift % len(vertices)
        cage = coords.Cage(vertices)
        pts = sample(cage, np.random.default_rng(1), n_inside=30, n_boundary=5)[0]
        first, second = build(name, cage), build(name, np.roll(vertices, -shift, axis=0))
        base, rolled = first(pts), second(pts)
        # relabelling reorders the same solves: amplified rounding as above (worst measured 5% of the bound)
        tol = fit_tolerance(first, second) if name in FITTED else 1e-8
        # vertex j of the rolled cage is vertex j + shift of the original
        assert np.abs(rolled.alpha - np.roll(base.alpha, -shift, axis=1)).max() <= tol
        if base.beta is not None:
            assert np.abs(rolled.beta - np.roll(base.beta, -shift, axis=1)).max() <= tol * cage.diameter

    prop()
