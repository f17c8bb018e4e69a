"""igl_biharmonic: libigl's biharmonic_coordinates (Wang et al. 2015), cage vertices as point handles.

One test per promise flag, at its measured value, and one against raw libigl on the same mesh.
"""

from __future__ import annotations

import functools

import igl
import numpy as np
import pytest

import coords
from coords import shapes
from conftest import interior_points

CAGES = ["square", "l_shape", "star", "pants"]


@functools.lru_cache(maxsize=None)
def built(cage_name: str) -> coords.Scheme:
    return coords.make("igl_biharmonic", shapes.builtin.vertices(cage_name))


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


@pytest.mark.parametrize("cage_name, lowest", [("square", -4.1e-3), ("l_shape", -0.27), ("star", -0.134),
                                               ("pants", -0.74)])
def test_not_nonnegative(cage_name, lowest):
    """Measured minima over the mesh vertices: -4.14e-3, -0.269, -0.134, -0.742."""
    scheme = built(cage_name)
    # libigl's own nodal minimum, recorded (measured within 0.97% of these values)
    assert scheme.nodal["alpha"].min() == pytest.approx(lowest, rel=0.02)
    res = scheme(interior_points(scheme.cage, 2000, seed=3))
    assert res.alpha.min() < -0.5 * abs(lowest)


@pytest.mark.parametrize("cage_name, deviation", [("square", 3.5e-3), ("l_shape", 0.61), ("star", 0.23)])
def test_not_edge_interpolating(cage_name, deviation):
    """The boundary is free: on the edges α is interpolated from the mesh, not the hat functions."""
    scheme = built(cage_name)
    cage = scheme.cage
    pts, edge, t = cage.edge_points([0.1, 0.37, 0.5, 0.83])
    res = scheme(pts)
    gap = np.abs(res.alpha - cage.hat_functions(edge, t)).max()
    # the recorded edge gap within a factor 2 (measured 0.5-1x deviation)
    assert gap > 0.5 * deviation and gap < 2 * deviation
    # the edge values are the mesh interpolant, continuous with the values just inside
    inward = pts + 1e-9 * cage.diameter * cage.normals[edge]  # inward normals
    inner = scheme(inward, outside="nan")
    ok = inner.inside
    assert ok.sum() > len(pts) // 2
    # the P1 interpolant 1e-9·diameter inside: O(distance·|∇α|) (measured 6.9e-9)
    assert np.abs(inner.alpha[ok] - res.alpha[ok]).max() <= 1e-6


def test_no_beta_and_piecewise_constant_gradients():
    scheme = built("l_shape")
    pts = interior_points(scheme.cage, 20, seed=4)
    res = scheme(pts, derivatives=1)
    assert res.beta is None and res.grad_alpha.shape == (len(pts), scheme.cage.m, 2)
    # rounding of Σα = 1 divided by element sizes down to 1e-3·diameter (measured 1.4e-11)
    assert np.abs(res.grad_alpha.sum(axis=1)).max() <= 1e3 * scheme.tolerance / scheme.cage.diameter
    with pytest.raises(ValueError, match="derivatives up to order 1"):
        scheme(pts, derivatives=2)
