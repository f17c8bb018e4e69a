"""igl_biharmonic: libigl's biharmonic_coordinates (Wang et al. 2015), cage vertices as point handles.

One test per promise flag, the failing ones (non-negativity, edge interpolation) checked for
persisting under mesh refinement, and one against raw libigl on the same mesh.
"""

from __future__ import annotations

import igl
import numpy as np
import pytest

import coords
from coords import shapes
from conftest import built_scheme, interior_points

CAGES = ["square", "l_shape", "star", "pants"]


def built(cage_name: str) -> coords.Scheme:
    return built_scheme("igl_biharmonic", cage_name)  # shared with test_contract (conftest)


def test_flags():
    cls = coords.scheme_class("igl_biharmonic")
    assert (cls.hermite, cls.lagrange, cls.edge_interpolating, cls.linear_precision, cls.nonnegative) == \
        (False, True, False, True, False)
    assert cls.max_derivative == 1 and not cls.smooth and cls.tolerance == 1e-8


@pytest.mark.parametrize("cage_name", CAGES)
def test_values_at_mesh_vertices_are_libigls_weights(cage_name):
    scheme = built(cage_name)
    mesh = scheme.mesh
    handles = [[int(i)] for i in mesh.cage_vertex_rows]
    raw = igl.biharmonic_coordinates(mesh.vertices, mesh.triangles, handles, 2)
    assert raw.shape == (mesh.n, scheme.cage.m)
    # evaluated at the mesh vertices, in the caller's frame, through the public interface
    res = scheme(mesh.vertices * scheme.scale + scheme.center)
    # the scheme returns libigl's nodal weights interpolated at the nodes: rounding (measured 5.6e-16)
    assert np.abs(res.alpha - raw).max() <= 1e-12
    np.testing.assert_array_equal(scheme.nodal["alpha"], raw)  # libigl's handle rows are exact


@pytest.mark.parametrize("cage_name", CAGES)
def test_partition_of_unity_and_linear_precision(cage_name):
    """Measured worst 7.1e-11 / 2.7e-11 at the default mesh; the promise is tolerance = 1e-8,
    set by the solver's rounding on fine meshes (next test), not by these numbers."""
    scheme = built(cage_name)
    cage = scheme.cage
    pts = interior_points(cage, 300, seed=1)
    res = scheme(pts)
    assert np.abs(res.alpha.sum(axis=1) - 1).max() <= scheme.tolerance
    assert np.abs(res.alpha @ cage.vertices - pts).max() <= scheme.tolerance * cage.diameter


def test_partition_of_unity_on_a_fine_mesh():
    """Solver rounding grows with the bilaplacian's conditioning: 3.2e-9 at area/32000."""
    cage = coords.Cage(shapes.square())
    scheme = coords.make("igl_biharmonic", cage, max_triangle_area=cage.area / 32000 / cage.diameter**2)
    pts = interior_points(cage, 200, seed=2)
    res = scheme(pts)
    assert np.abs(res.alpha.sum(axis=1) - 1).max() <= scheme.tolerance
    assert np.abs(res.alpha @ cage.vertices - pts).max() <= scheme.tolerance * cage.diameter


@pytest.mark.parametrize("cage_name", CAGES)
def test_lagrange_at_the_handles_is_exact(cage_name):
    scheme = built(cage_name)
    np.testing.assert_array_equal(scheme(scheme.cage.vertices).alpha, np.eye(scheme.cage.m))


def _refined(cage_name: str, factor: float) -> coords.Scheme:
    """The scheme on a mesh with triangles ``factor`` times smaller than the default's."""
    area = built(cage_name).params["max_triangle_area"]
    return coords.make("igl_biharmonic", shapes.builtin.vertices(cage_name), max_triangle_area=area / factor)


@pytest.mark.parametrize("cage_name", ["l_shape", "star", "pants"])
def test_not_nonnegative(cage_name):
    """α < 0 somewhere, and it is the coordinates' (the limit of the meshes), not the mesh's: the
    smallest nodal value stays below zero, by more than the solver's tolerance and within 10%
    of itself, when the triangles shrink 4x (measured -0.269 -> -0.270 L, -0.134 -> -0.135
    star, -0.742 -> -0.787 pants).  On the square the dip is the mesh's (-4.1e-3 at the default
    mesh, -6.4e-4 at area/16): the scheme as built still goes negative there."""
    coarse, fine = built(cage_name).nodal["alpha"].min(), _refined(cage_name, 4).nodal["alpha"].min()
    tol = built(cage_name).tolerance
    assert coarse < -1e3 * tol and fine < -1e3 * tol
    # converged to the mesh's discretisation error: 10% (measured 0.4%, 0.7%, 6.0%)
    assert abs(fine - coarse) <= 0.1 * abs(fine), (coarse, fine)
    # the interpolant between the nodes dips too (at random points, not only at nodes)
    res = built(cage_name)(interior_points(built(cage_name).cage, 2000, seed=3))
    assert res.alpha.min() < 0.5 * coarse


def test_not_nonnegative_on_the_square_at_its_default_mesh():
    scheme = built("square")
    assert scheme.nodal["alpha"].min() < -1e3 * scheme.tolerance  # measured -4.1e-3


def _edge_gap(scheme: coords.Scheme) -> float:
    """max |α - hat| at four parameters along every edge."""
    cage = scheme.cage
    pts, edge, t = cage.edge_points([0.1, 0.37, 0.5, 0.83])
    return float(np.abs(scheme(pts).alpha - cage.hat_functions(edge, t)).max())


@pytest.mark.parametrize("cage_name", ["l_shape", "star"])
def test_not_edge_interpolating(cage_name):
    """The boundary is free: on the edges α is interpolated from the mesh, not the hat
    functions.  The gap is the coordinates' (it stays, to 5%, when the triangles shrink 4x:
    measured 0.609 -> 0.608 L, 0.229 -> 0.229 star), far above the solver's tolerance."""
    scheme = built(cage_name)
    cage = scheme.cage
    gap, fine = _edge_gap(scheme), _edge_gap(_refined(cage_name, 4))
    assert gap > 1e3 * scheme.tolerance
    # converged to the mesh's discretisation error: 5% (measured 0.1%, 0.2%)
    assert abs(fine - gap) <= 0.05 * fine, (gap, fine)
    # the edge values are the mesh interpolant, continuous with the values just inside
    pts, edge, t = cage.edge_points([0.1, 0.37, 0.5, 0.83])
    res = scheme(pts)
    inward = pts + 1e-9 * cage.diameter * cage.normals[edge]  # inward normals
    inner = scheme(inward, outside="nan")
    ok = inner.inside
    assert ok.sum() > len(pts) // 2
    # the P1 interpolant 1e-9·diameter inside: O(distance·|∇α|) (measured 6.9e-9)
    assert np.abs(inner.alpha[ok] - res.alpha[ok]).max() <= 1e-6


def test_not_edge_interpolating_on_the_square_at_its_default_mesh():
    """On the square the gap is the mesh's (3.5e-3 at the default mesh, 4.9e-4 at area/16)."""
    scheme = built("square")
    assert _edge_gap(scheme) > 1e3 * scheme.tolerance  # measured 3.5e-3


def test_no_beta_and_piecewise_constant_gradients():
    scheme = built("l_shape")
    pts = interior_points(scheme.cage, 20, seed=4)
    res = scheme(pts, derivatives=1)
    assert res.beta is None and res.grad_alpha.shape == (len(pts), scheme.cage.m, 2)
    # rounding of Σα = 1 divided by element sizes down to 1e-3·diameter (measured 1.4e-11)
    assert np.abs(res.grad_alpha.sum(axis=1)).max() <= 1e3 * scheme.tolerance / scheme.cage.diameter
    with pytest.raises(ValueError, match="derivatives up to order 1"):
        scheme(pts, derivatives=2)
