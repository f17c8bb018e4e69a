"""The subtracted vertex singularities (``coords.fem.singular``) and the ``singular`` option of the
biharmonic FEM schemes: σ's properties, the remainder data, convergence and errors.

Real scikit-fem and libigl calls throughout (nothing mocked except a failing branch-cut router).
"""

from __future__ import annotations

import numpy as np
import pytest

import coords
from coords import fem, shapes
from coords.singular import CornerFunctions, coordinate_data, policy, vertex_singular_coefficients
from coords.compare.reference import level_area
from coords.shapes.random import first_well_shaped
from conftest import interior_points

BIHARMONIC_FEM = ["biharmonic_plate", "biharmonic_fem"]


def unit_frame(vertices) -> coords.Cage:
    """The cage moved and scaled as the FEM schemes do (bounding-box centre, unit diameter)."""
    cage = coords.Cage(vertices)
    return coords.Cage((cage.vertices - cage.center) / cage.diameter)


CAGES = {
    "l_shape": shapes.l_shape(),
    "l_shape-cw": shapes.l_shape()[::-1].copy(),
    # a random 10-gon with vertices of 6°, 14°, 267°, 322° and 337°, not star-shaped
    "random10": first_well_shaped(4, 10),
    "random10-cw": first_well_shaped(4, 10)[::-1].copy(),
}


# ---------------------------------------------------------------------- σ itself
@pytest.mark.parametrize("name", CAGES)
def test_coefficients_and_functions_are_those_of_corner_functions(name):
    """σ is ``CornerFunctions.evaluate`` (its derivatives are checked against finite differences
    in tests/test_corners.py) times ``CornerFunctions.fixed_coefficients`` (the same 4 x 4
    system), assembled into values, gradients and Hessians of every column."""
    cage = unit_frame(CAGES[name])
    sing = fem.VertexSingularities(cage, min_angle=0.0)
    corners = CornerFunctions(cage, biharmonic=True, lambda_max=0.0)
    C = corners.fixed_coefficients(*coordinate_data(cage))
    assert np.array_equal(sing.coefficients[:, 0], C[0::2]) and np.array_equal(sing.coefficients[:, 1], C[1::2])
    pts = interior_points(cage, 200, seed=1)
    ours = sing.evaluate(pts, 2)
    theirs = np.einsum("cnf,fk->cnk", corners.evaluate(pts, 2), C)
    scale = np.abs(theirs).max(axis=(1, 2))
    # the same products in another order: rounding (measured 2.6e-16, 3.5e-16, 1.3e-16 of the scales)
    assert np.abs(ours[0] - theirs[0]).max() <= 1e-13 * scale[0]
    assert np.abs(ours[1] - np.stack([theirs[1], theirs[2]], -1)).max() <= 1e-13 * scale[1:3].max()
    hess = np.stack([np.stack([theirs[3], theirs[4]], -1), np.stack([theirs[4], theirs[5]], -1)], -2)
    assert np.abs(ours[2] - hess).max() <= 1e-13 * scale[3:].max()


@pytest.mark.parametrize("name", ["l_shape", "random10"])
def test_sigma_is_biharmonic(name):
    """Mean-value property of Δσ: its mean over a circle is its value at the centre (to 1e-14
    relative; measured 7e-16)."""
    cage = unit_frame(CAGES[name])
    sing = fem.VertexSingularities(cage)
    pts = interior_points(cage, 20, seed=2, margin=0.02)
    radius = 0.5 * cage.boundary_distance(pts)
    angles = np.linspace(0.0, 2 * np.pi, 64, endpoint=False)
    ring = np.column_stack([np.cos(angles), np.sin(angles)])
    laplacian = lambda q: np.trace(sing.evaluate(q, 2)[2], axis1=2, axis2=3)  # noqa: E731
    centre = laplacian(pts)
    mean = np.stack([laplacian(p + r * ring).mean(axis=0) for p, r in zip(pts, radius)])
    assert np.abs(mean - centre).max() <= 1e-14 * (1.0 + np.abs(centre).max())


@pytest.mark.parametrize("name", ["random10", "pants"])
def test_sigma_is_continuous_inside_the_cage(name):
    """Neighbours on a fine grid inside the cage differ by at most the grid step times the
    largest gradient: the branch cuts of φ run through the exterior (the 10-gon is not
    star-shaped: its cuts include polylines)."""
    cage = unit_frame(CAGES[name] if name in CAGES else shapes.builtin.vertices(name))
    sing = fem.VertexSingularities(cage, min_angle=0.0)
    lo, hi = cage.vertices.min(axis=0), cage.vertices.max(axis=0)
    n = 160
    step = (hi - lo) / (n - 1)
    X, Y = np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n), indexing="ij")
    grid = np.column_stack([X.ravel(), Y.ravel()])
    inside = cage.contains(grid, boundary=False).reshape(n, n)
    values, grads, _ = sing.evaluate(grid, 1)
    values = values.reshape(n, n, -1)
    slope = np.linalg.norm(grads, axis=2).max()
    for axis in range(2):
        a = [slice(None)] * 2
        b = [slice(None)] * 2
        a[axis], b[axis] = slice(0, -1), slice(1, None)
        both = inside[tuple(a)] & inside[tuple(b)]
        # the segment between neighbours must stay inside too (no jumps across a notch)
        mid = 0.5 * (grid.reshape(n, n, 2)[tuple(a)] + grid.reshape(n, n, 2)[tuple(b)])
        both &= cage.contains(mid.reshape(-1, 2), boundary=False).reshape(both.shape)
        jump = np.abs(values[tuple(a)] - values[tuple(b)])[both]
        # a Lipschitz bound (step times the largest gradient), 1% for rounding (measured 60% of it)
        assert jump.max() <= 1.01 * step[axis] * slope


@pytest.mark.parametrize("name", CAGES)
def test_remainder_data_are_compatible_at_every_subtracted_vertex(name):
    """At a subtracted vertex the remainder's edge slopes and normal derivatives on its two
    edges (limits at the vertex) are those of one gradient; the data's own are not."""
    cage = unit_frame(CAGES[name])
    sing = fem.VertexSingularities(cage)
    slopes, normals = coordinate_data(cage)
    m = cage.m
    assert set(sing.vertices) == set(np.flatnonzero(np.degrees(cage.interior_angles) >= policy.FEM_SIGMA_MIN_ANGLE))
    worst = incompatible = 0.0
    for i in sing.vertices:
        prev = (i - 1) % m
        s = 1e-9 * min(cage.edge_lengths[i], cage.edge_lengths[prev])
        pts = np.array([cage.vertices[i] + s * cage.tangents[i], cage.vertices[i] - s * cage.tangents[prev]])
        _, grads, _ = sing.evaluate(pts, 1)
        data, remainder = [], []
        for row, edge in enumerate((i, prev)):
            t, n = cage.tangents[edge], cage.normals[edge]
            data.append((slopes[edge], normals[edge]))
            remainder.append((slopes[edge] - grads[row] @ t, normals[edge] - grads[row] @ n))
        for (g0, d0), (g1, d1), label in ((data[0], data[1], "data"), (remainder[0], remainder[1], "remainder")):
            # the gradient fixed by edge i's slope and normal derivative, seen along edge i - 1
            gradient = np.outer(g0, cage.tangents[i]) + np.outer(d0, cage.normals[i])  # (2m, 2)
            mismatch = max(np.abs(gradient @ cage.tangents[prev] - g1).max(),
                           np.abs(gradient @ cage.normals[prev] - d1).max())
            if label == "data":
                incompatible = max(incompatible, mismatch)
            else:
                worst = max(worst, mismatch / (1.0 + np.abs(gradient).max()))
    # the remainder's limits evaluated 1e-9 edge lengths from the vertex: O(s log s) (measured 3.2e-7)
    assert worst <= 1e-6 and incompatible >= 0.5


def test_sigma_vanishes_for_linear_data():
    """c₁ = c₂ = 0 for the data of a linear function, to rounding of the 4 x 4 solves (measured
    1e-12 relative at the 6° vertex of the random 10-gon, whose coefficients reach 1e4)."""
    for vertices in CAGES.values():
        cage = unit_frame(vertices)
        gradient = np.array([[0.3, -1.2], [2.0, 0.7]]).T  # two linear functions
        slopes = cage.tangents @ gradient
        normals = cage.normals @ gradient
        c = vertex_singular_coefficients(cage.interior_angles, slopes, normals)
        scale = np.abs(vertex_singular_coefficients(cage.interior_angles, *coordinate_data(cage))).max()
        assert np.abs(c).max() <= 1e-15 * scale * cage.m


def test_sharp_vertices_are_left_out():
    cage = unit_frame(CAGES["random10"])
    sing = fem.VertexSingularities(cage)
    angles = np.degrees(cage.interior_angles)
    assert angles.min() < 10 and set(np.flatnonzero(angles < policy.FEM_SIGMA_MIN_ANGLE)).isdisjoint(sing.vertices)
    everything = fem.VertexSingularities(cage, min_angle=0.0)
    assert len(everything.vertices) == cage.m


def test_sigma_is_continuous_at_the_cage_vertices():
    """Each vertex's own functions vanish there (their limit); the value is the limit from
    inside (the others are smooth there)."""
    cage = unit_frame(CAGES["l_shape"])
    sing = fem.VertexSingularities(cage)
    at = sing.evaluate(cage.vertices)[0]
    bisectors = cage.tangents - np.roll(cage.tangents, 1, axis=0)
    bisectors /= np.linalg.norm(bisectors, axis=1)[:, None]
    inward = np.where(cage.contains(cage.vertices + 1e-6 * bisectors)[:, None], bisectors, -bisectors)
    near = sing.evaluate(cage.vertices + 1e-10 * inward)[0]
    # the limit from 1e-10 inside: O(distance log distance) (measured 7.1e-10)
    assert np.abs(at - near).max() <= 1e-9 and np.abs(at).max() > 0.01


# ---------------------------------------------------------------------- the schemes
@pytest.mark.parametrize("name", BIHARMONIC_FEM)
def test_subtracted_and_unsubtracted_solutions_agree(name):
    """Both converge to the same coordinates: max |difference| (α and β/diameter) at points
    >= 8% of the diameter inside the L at level 1 of coords.compare.reference (21 106 triangles):
    measured 5.7e-4 (plate) and 4.1e-4 (mixed), about the unsubtracted solutions' own errors
    (their level 1-2 differences: 3.9e-4 and 4.6e-4, ``python -m experiments.singular_convergence``)."""
    cage = coords.Cage(shapes.l_shape())
    pts = interior_points(cage, 200, seed=4, margin=0.08 * cage.diameter)
    a, b = (coords.make(name, cage, max_triangle_area=level_area(cage, 1), singular=s)(pts)
            for s in ("subtract", "none"))
    diff = max(np.abs(a.alpha - b.alpha).max(), np.abs(a.beta - b.beta).max() / cage.diameter)
    assert 1e-5 <= diff <= 1.2e-3


# slow: ~6 s (a refinement ladder); keeps -m "not slow" under 2 min
@pytest.mark.slow
def test_subtraction_restores_second_order_convergence():
    """Morley elements, unit square (no reflex corner), ungraded meshes at levels 0, 1, 2 of
    coords.compare.reference (area / 2000, / 8000, / 32000), max differences between consecutive
    levels at points >= 8% of the diameter inside: measured with singular='subtract' 6.4e-5,
    1.4e-5 (rate 2.21), with singular='none' 2.9e-4, 1.0e-4 (rate 1.51)."""
    cage = coords.Cage(shapes.square())
    pts = interior_points(cage, 200, seed=5, margin=0.08 * cage.diameter)
    rates = {}
    for mode in ("subtract", "none"):
        values = []
        for level in (0, 1, 2):
            res = coords.make("biharmonic_plate", cage, max_triangle_area=level_area(cage, level), grading=0.0,
                              singular=mode)(pts)
            values.append(np.hstack([res.alpha, res.beta / cage.diameter]))
        diffs = [np.abs(values[k + 1] - values[k]).max() for k in range(2)]
        rates[mode] = np.log2(diffs[0] / diffs[1])
    assert rates["subtract"] >= 1.9 and rates["none"] <= 1.7, rates


@pytest.mark.parametrize("name", BIHARMONIC_FEM)
@pytest.mark.parametrize("value", ["bogus", None, 1])
def test_bad_singular_option(name, value):
    with pytest.raises(ValueError, match=r"singular must be one of 'none', 'subtract'; got "):
        coords.make(name, shapes.square(), singular=value)


@pytest.mark.parametrize("name", BIHARMONIC_FEM)
def test_failing_branch_cuts_name_the_scheme_and_the_way_out(name, monkeypatch):
    def fail(cage):
        raise RuntimeError("could not route a branch cut from cage vertex 3 through the exterior")

    monkeypatch.setattr(coords.singular.functions, "branch_cuts", fail)
    with pytest.raises(RuntimeError, match=rf"scheme '{name}' \(max_triangle_area=.*singular='subtract'\): the vertex "
                                           r"singular functions could not be built: could not route a branch "
                                           r"cut from cage vertex 3 .*; pass singular='none' to solve without them"):
        coords.make(name, shapes.square())
    coords.make(name, shapes.square(), singular="none", max_triangle_area=0.005)  # does not need them


def test_mixed_solver_needs_beta_for_the_singular_parts():
    cage = coords.Cage(shapes.square())
    mesh = fem.triangulate(cage, 0.01, "ctx")
    with pytest.raises(ValueError, match=r"ctx: the singular parts need both α and β \(normal_derivatives=True\)"):
        fem.biharmonic(mesh, "ctx", normal_derivatives=False, singularities=fem.VertexSingularities(cage))
