"""Mean value coordinates: cross-check with libigl, exact boundary behaviour, gradients."""

from __future__ import annotations

import igl
import numpy as np
import pytest

import coords
from coords import shapes
from conftest import interior_points


@pytest.mark.parametrize("cage_name", ["square", "l_shape", "star", "comb", "pants"])
def test_matches_igl_mvc_away_from_its_snapping_band(cage_name):
    """igl.mvc (libigl 2.6.3) snaps points within ~7e-6 of an edge onto it (see
    :mod:`coords.fem`): compare only points farther than 1e-4 (relative) from the boundary."""
    cage = coords.Cage(shapes.builtin.vertices(cage_name))
    pts = interior_points(cage, 2000, seed=1)
    pts = np.ascontiguousarray(pts[cage.boundary_distance(pts) > 1e-4 * cage.diameter])
    ours = coords.make("mean_value", cage)(pts).alpha
    theirs = igl.mvc(pts, np.ascontiguousarray(cage.vertices))
    # two implementations of one closed form away from igl's snapping band: rounding (measured 5.6e-16)
    assert np.abs(ours - theirs).max() < 1e-12


def test_exact_on_the_boundary():
    cage = coords.Cage(shapes.pants())
    scheme = coords.make("mean_value", cage)
    pts, edge, t = cage.edge_points([1e-9, 0.2, 0.5, 0.999999])
    res = scheme(pts)
    # on edges the closed form reduces to the hats: rounding (measured 5.6e-16)
    assert np.abs(res.alpha - cage.hat_functions(edge, t)).max() < 1e-12
    assert np.abs(scheme(cage.vertices).alpha - np.eye(cage.m)).max() == 0.0


def test_boundary_gradient_is_the_inner_limit():
    cage = coords.Cage(shapes.l_shape())
    scheme = coords.make("mean_value", cage)
    pts, edge, _ = cage.edge_points([0.3, 0.5, 0.8])
    exact = scheme(pts, derivatives=1).grad_alpha
    errors = []
    for delta in (1e-3, 1e-4, 1e-5):
        near = scheme(pts + delta * cage.normals[edge], derivatives=1).grad_alpha
        errors.append(np.abs(near - exact).max())
    # the gap closes linearly with the distance (a Taylor expansion): measured 1e-2 .. 1e-4
    assert errors[2] < errors[0] / 50 and errors[2] < 1e-3


def test_negative_on_a_nonconvex_cage():
    """Mean value coordinates are not non-negative on non-convex cages (paper Fig. 2-3)."""
    cage = coords.Cage(shapes.pants())
    alpha = coords.make("mean_value", cage)(interior_points(cage, 3000)).alpha
    # a clear negative value, not rounding (measured min -0.24)
    assert alpha.min() < -1e-3
