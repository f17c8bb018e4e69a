"""The Morley clamped-plate scheme ``biharmonic_plate`` and ``coords.fem.plate``.

Real scikit-fem and libigl calls throughout (nothing mocked).
"""

from __future__ import annotations

import numpy as np
import pytest
import skfem

import coords
from coords import fem, shapes
from coords.fem import plate
from conftest import interior_points
from fem_checks import triangle_centroids
from polygons import random_simple_polygon, well_shaped


def random_nonconvex(seed=4, m=10):
    """A random simple 10-gon with a 337° reflex vertex and a 6° spike (seed 4)."""
    rng = np.random.default_rng(seed)
    while True:
        v = random_simple_polygon(rng, m)
        if well_shaped(v, 0.01, 5.0):
            return v


@pytest.fixture(scope="module")
def built():
    cache = {}

    def get(key, vertices, **options):
        if key not in cache:
            cache[key] = coords.make("biharmonic_plate", vertices, **options)
        return cache[key]

    return get


def test_random_polygon_fixture_is_non_convex():
    angles = np.degrees(coords.Cage(random_nonconvex()).interior_angles)
    assert angles.max() > 330 and angles.min() < 10


def test_locally_scaled_element_is_skfems_morley_element():
    """Same degrees of freedom, same orientation, same stiffness matrix as skfem's own element
    (whose global monomials lose digits on small triangles: relative difference 4e-12 here)."""
    cage = coords.Cage(shapes.l_shape() / np.hypot(2, 2))
    mesh = fem.triangulate(cage, cage.area / 300, "test", grading=0.5)
    solver = plate.MorleyPlate(mesh, "test")
    stock = skfem.Basis(solver.skfem_mesh, skfem.ElementTriMorley(), intorder=0)
    ours = skfem.asm(plate._hessian_energy, solver.basis)
    theirs = skfem.asm(plate._hessian_energy, stock)
    # measured 3.8e-13 relative here (the docstring's 4e-12 elsewhere)
    assert abs(ours - theirs).max() <= 1e-10 * abs(theirs).max()
    pts = interior_points(cage, 100, seed=3)
    code, index, t = cage.classify(pts)
    values, _, _ = solver.evaluate(solver.alpha, pts, mesh.locate(pts, code, index, t), 0)
    # skfem's probes and ours evaluate the same element: rounding (measured 1.1e-13)
    assert np.abs(stock.probes(pts.T) @ solver.alpha - values).max() <= 1e-12


def test_boundary_facet_normals_point_outward():
    cage = coords.Cage(shapes.star())
    mesh = fem.triangulate(cage, cage.area / 200, "test")
    sk = skfem.MeshTri(mesh.vertices.T, mesh.triangles.T)
    normals = plate.facet_normals(sk)[:, sk.boundary_facets()]
    midpoints = sk.p[:, sk.facets[:, sk.boundary_facets()]].mean(axis=1)
    assert not cage.contains((midpoints + 1e-6 * normals).T).any()
    assert cage.contains((midpoints - 1e-6 * normals).T).all()


@pytest.mark.parametrize("reverse", [False, True], ids=["ccw", "cw"])
@pytest.mark.parametrize("cage_name", ["l_shape", "random"])
def test_promises_on_an_l_and_a_random_non_convex_polygon(built, cage_name, reverse):
    v = shapes.l_shape() if cage_name == "l_shape" else random_nonconvex()
    scheme = built((cage_name, reverse), v[::-1] if reverse else v)
    cage, tol = scheme.cage, scheme.tolerance
    pts = interior_points(cage, 400, seed=21)
    res = scheme(pts, derivatives=2)
    assert np.abs(res.alpha.sum(axis=1) - 1).max() <= tol
    assert np.abs(res.alpha @ cage.vertices + res.beta @ cage.normals - pts).max() <= tol * cage.diameter
    # gradient of the reproduced identity is the identity, its Hessian zero (per triangle)
    jac = (np.einsum("nmd,mk->nkd", res.grad_alpha, cage.vertices)
           + np.einsum("nmd,mk->nkd", res.grad_beta, cage.normals))
    # per-triangle Jacobian of the reproduced identity: solve rounding (measured 1.6e-10)
    assert np.abs(jac - np.eye(2)).max() <= 1e-9
    hess = (np.einsum("nmde,mk->nkde", res.hess_alpha, cage.vertices)
            + np.einsum("nmde,mk->nkde", res.hess_beta, cage.normals))
    # its Hessian, that rounding differentiated over small triangles (measured 1.5% of the bound)
    assert np.abs(hess).max() <= 1e-6 / cage.diameter
    at_vertices = scheme(cage.vertices)
    assert np.array_equal(at_vertices.alpha, np.eye(cage.m)) and not at_vertices.beta.any()
    epts, edge, t = cage.edge_points([0.013, 0.25, 0.5, 0.9])
    on_edges = scheme(epts)
    # exact hats of the classified parameter, which rounds differently from t on some edges
    assert np.abs(on_edges.alpha - cage.hat_functions(edge, t)).max() <= 4e-15
    assert not on_edges.beta.any()


def test_identity_pins_the_inward_normal_sign(built):
    scheme = built(("l_shape", False), shapes.l_shape())
    cage = scheme.cage
    pts = interior_points(cage, 300, seed=13)
    res = scheme(pts)
    outward = res.alpha @ cage.vertices - res.beta @ cage.normals
    assert np.abs(outward - pts).max() > 1e-2 * cage.diameter


def test_normal_derivative_degrees_of_freedom_are_the_data(built):
    """β_j's derivative along the inward normal, averaged over each boundary mesh edge, is 1 on
    edge j and 0 elsewhere (a Morley degree of freedom; the P2 normal derivative is linear along
    the mesh edge, so its midpoint value is its mean); α's are 0."""
    scheme = built(("l_shape", False), shapes.l_shape())
    cage, mesh = scheme.cage, scheme.mesh
    sk = scheme.plate.skfem_mesh
    facets = sk.boundary_facets()
    midpoints = sk.p[:, sk.facets[:, facets]].mean(axis=1).T
    _, edge, _ = mesh.cage.classify(midpoints)
    # on the edge, the gradient is the inner limit: that of the facet's own triangle
    res = scheme(scheme.center + scheme.scale * midpoints, derivatives=1)
    rows = np.arange(len(edge))
    d_beta = np.einsum("nmd,nd->nm", res.grad_beta, cage.normals[edge])
    d_alpha = np.einsum("nmd,nd->nm", res.grad_alpha, cage.normals[edge])
    want = np.zeros_like(d_beta)
    want[rows, edge] = 1.0
    # Morley DOFs are these averages: solve rounding (measured 1.9e-11 β, 3.3e-11 α·diameter)
    assert np.abs(d_beta - want).max() <= 1e-9
    assert np.abs(d_alpha).max() * cage.diameter <= 1e-9


def test_gradients_and_hessians_match_finite_differences_inside_a_triangle(built):
    """Central differences with a step of 1e-4 x the size of each point's triangle (the
    subtracted σ is not polynomial: its Hessian varies like 1/r next to the cage vertices)."""
    scheme = built(("l_shape", False), shapes.l_shape())
    centroids, h = triangle_centroids(scheme, 41, 1e-4)
    res = scheme(centroids, derivatives=2)
    for axis, step in enumerate(np.eye(2)):
        plus, minus = scheme(centroids + h * step, derivatives=1), scheme(centroids - h * step, derivatives=1)
        for key in ("alpha", "beta"):
            fd = (getattr(plus, key) - getattr(minus, key)) / (2 * h)
            grad = getattr(res, "grad_" + key)[..., axis]
            # central differences, h = 1e-4·triangle size (measured 1.1% of the bound, Hessians 0.3%)
            assert np.abs(fd - grad).max() <= 1e-5 * (1 + np.abs(grad).max())
            fd2 = (getattr(plus, "grad_" + key) - getattr(minus, "grad_" + key)) / (2 * h[..., None])
            hess = getattr(res, "hess_" + key)[..., axis]
            assert np.abs(fd2 - hess).max() <= 1e-5 * (1 + np.abs(hess).max())


def test_converges_at_second_order_on_an_exact_biharmonic_function():
    """x e^x cos y on the unit square refined to edge length h (exact values at the refined
    vertices, edge-averaged normal derivatives), triangle areas at most h²/2, default grading: the
    piecewise-linear / piecewise-constant data are O(h²) from the function's, so is the error.
    Measured max errors 0.1 inside for h = 1/4, 1/8, 1/16: 2.5e-2, 6.3e-3, 1.5e-3 (rate 2.0;
    biharmonic_fem on the same meshes 3.7e-2, 1.6e-2, 4.1e-3).  Ungraded Morley meshes give
    7.5e-3, 2.6e-3, 5.0e-4: with one mesh edge per cage edge their errors partly cancel the
    data's, and they move away from the graded values, which are nearer the plate with these
    data."""
    f = lambda p: p[:, 0] * np.exp(p[:, 0]) * np.cos(p[:, 1])  # noqa: E731
    grad = lambda p: np.column_stack([(1 + p[:, 0]) * np.exp(p[:, 0]) * np.cos(p[:, 1]),  # noqa: E731
                                      -p[:, 0] * np.exp(p[:, 0]) * np.sin(p[:, 1])])
    square = coords.Cage(shapes.square())
    pts = interior_points(square, 300, seed=9, margin=0.1)
    errors, hs = [], []
    for per_edge in (3, 7, 15):
        cage = square.refine(per_edge).cage
        h = 1.0 / (per_edge + 1)
        scheme = coords.make("biharmonic_plate", cage, max_triangle_area=h * h / 2 / cage.diameter**2)
        value = scheme(pts).interpolate(f(cage.vertices), cage.normal_derivative_data(grad))
        errors.append(np.abs(value - f(pts)).max())
        hs.append(h)
    rate = np.polyfit(np.log(hs), np.log(errors), 1)[0]
    assert rate >= 1.8 and errors[-1] <= 2e-3


@pytest.mark.parametrize("cage_name, bound_8, bound_2", [
    # measured (default meshes, max over α and β/diameter): L 1.5e-3 at both distances,
    # random 10-gon 2.5e-3 at both (both from the α column of a reflex vertex)
    ("l_shape", 2.5e-3, 2.5e-3),
    ("random", 4e-3, 4e-3),
])
def test_morley_and_mixed_fem_agree(built, cage_name, bound_8, bound_2):
    """Two independent discretisations of the clamped plate on the same default graded mesh:
    max |α_plate - α_mixed| (and |β|/diameter) at points ≥ 8% and ≥ 2% of the diameter inside."""
    v = shapes.l_shape() if cage_name == "l_shape" else random_nonconvex()
    morley = built((cage_name, False), v)
    mixed = coords.make("biharmonic_fem", v)
    cage = morley.cage
    for margin, bound in ((0.08, bound_8), (0.02, bound_2)):
        pts = interior_points(cage, 300, seed=17, margin=margin * cage.diameter)
        a, b = morley(pts), mixed(pts)
        diff = max(np.abs(a.alpha - b.alpha).max(), np.abs(a.beta - b.beta).max() / cage.diameter)
        assert diff <= bound, (margin, diff)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("scale, match", [
    (1e-100, r"ctx: the Morley solve gave \d+ non-finite value\(s\)"),  # stiffness ~ size^-2 overflows
    (1e-155, r"ctx: scipy splu of the Morley system failed: Factor is exactly singular"),
])
def test_solver_failures_name_the_context(scale, match):
    """At extreme scales (the schemes normalise the cage first) the raw solver fails loudly."""
    V = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [0.5, 0], [1, 0.5], [0.5, 1], [0, 0.5]], float)
    F = np.array([[0, 5, 4], [5, 1, 4], [1, 6, 4], [6, 2, 4], [2, 7, 4], [7, 3, 4], [3, 8, 4], [8, 0, 4]])
    mesh = fem.CageMesh(coords.Cage(shapes.square() * scale), V * scale, F, "ctx")
    with pytest.raises(RuntimeError, match=match):
        plate.MorleyPlate(mesh, "ctx")
