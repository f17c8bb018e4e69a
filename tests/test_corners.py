"""The vertex singular functions of coords.singular: what each one is, checked directly."""

from __future__ import annotations

import numpy as np
import pytest

import coords
from coords import shapes
from coords.singular import CornerFunctions, branch_cuts, clamped_wedge_eigenvalues
from conftest import interior_points


def unit(vertices):
    cage = coords.Cage(vertices)
    return coords.Cage((cage.vertices - cage.centroid) / (2 * cage.radius))


def spiral():
    """A cage that winds one and a half turns: many vertices see no straight exterior ray."""
    t = np.linspace(0, 3 * np.pi, 40)
    outer = np.column_stack([(1 + 0.35 * t) * np.cos(t), (1 + 0.35 * t) * np.sin(t)])
    inner = np.column_stack([(0.55 + 0.35 * t) * np.cos(t), (0.55 + 0.35 * t) * np.sin(t)])
    return np.vstack([outer, inner[::-1]])


def test_clamped_wedge_eigenvalues_match_known_values():
    """Roots of sin²(λθ) = λ² sin²θ without λ = 1 (the clamped-wedge eigenvalues, coords.singular.wedge)."""
    ev = clamped_wedge_eigenvalues(np.radians(270), 2.0)
    # the reference eigenvalues are quoted to 4 decimals (measured 6.5e-5, 2.5e-5 off them)
    assert np.allclose(ev, [0.5445, 0.9085, 1.6293 + 0.2313j], atol=2e-4)
    assert len(clamped_wedge_eigenvalues(np.radians(90), 2.0)) == 0
    assert np.allclose(clamped_wedge_eigenvalues(np.radians(90), 3.0), [2.7396 + 1.1190j], atol=2e-4)
    # tan θ = θ: λ = 1 is a genuine root there, and the basis F_A, F_B stays regular
    theta = 4.493409457909064
    # the root λ = 1 from the solver: rounding, 360x the measured 2.8e-14 from 1
    assert np.any(np.abs(clamped_wedge_eigenvalues(theta, 2.0) - 1.0) < 1e-11)
    for th in np.radians([60, 157.8, 223.6, 305.5]):
        for lam in clamped_wedge_eigenvalues(th, 4.0):
            # residual of the transcendental equation at the solver's roots (measured 2.4e-11)
            assert abs(np.sin(lam * th) ** 2 - lam**2 * np.sin(th) ** 2) < 1e-9


@pytest.mark.parametrize("biharmonic", [True, False], ids=["biharmonic", "harmonic"])
@pytest.mark.parametrize("cage_name", ["l_shape", "comb", "star"])
def test_functions_solve_their_equation(cage_name, biharmonic):
    """Every biharmonic function has a harmonic Laplacian (mean-value property on circles);
    every harmonic one has zero Laplacian; derivatives match finite differences."""
    cage = unit(shapes.builtin.vertices(cage_name))
    cf = CornerFunctions(cage, biharmonic, 8.0 if biharmonic else 4.0)
    pts = interior_points(cage, 30, seed=1, margin=0.03)
    v = cf.evaluate(pts, 2)
    lap = v[3] + v[5]
    if biharmonic:
        rho, k = 0.004, 64
        ring = np.mean([cf.evaluate(pts + rho * np.array([np.cos(a), np.sin(a)]), 2)[[3, 5]].sum(0)
                        for a in 2 * np.pi * np.arange(k) / k], axis=0)
        # 64-point ring mean of a harmonic function is spectrally accurate: rounding, 400x the
        # measured 2.5e-15 relative (1.0e-13 against Laplacians up to 41)
        assert np.abs(ring - lap).max() < 1e-12 * np.abs(lap).max()
    else:
        # Laplacian of closed-form harmonic functions: rounding, 700x the measured 1.5e-15 relative
        assert np.abs(lap).max() < 1e-12 * (1 + np.abs(v[0]).max())
    h = 1e-6
    for axis, (grad_comp, hess_comps) in enumerate([(1, (3, 4)), (2, (4, 5))]):
        step = np.zeros(2)
        step[axis] = h
        plus, minus = cf.evaluate(pts + step, 1), cf.evaluate(pts - step, 1)
        scale = 1 + np.abs(v).max(axis=(0, 1))
        # central differences, h = 1e-6: rounding ~1e-16/h dominates; about 100x the measured
        # 1.2e-10 (gradient) and 5.9e-10 (Hessian)
        assert np.abs(((plus[0] - minus[0]) / (2 * h) - v[grad_comp]) / scale).max() < 1e-8
        for fd_comp, hess_comp in zip((1, 2), hess_comps):
            fd = (plus[fd_comp] - minus[fd_comp]) / (2 * h)
            assert np.abs((fd - v[hess_comp]) / scale).max() < 1e-7


def test_singular_functions_reproduce_the_vertex_data():
    """u = f_i + bX + cY + c₁Xφ + c₂Yφ (c₁, c₂ from fixed_coefficients) has, on both edges at
    vertex i, the data's slopes and normal derivatives: the remainder's data are compatible."""
    cage = unit(shapes.l_shape())
    cf = CornerFunctions(cage, True, 0.0)
    rng = np.random.default_rng(0)
    f, d = rng.normal(size=cage.m), rng.normal(size=cage.m)
    g = (np.roll(f, -1) - f) / cage.edge_lengths
    coeff = cf.fixed_coefficients(g[:, None], d[:, None])[:, 0]
    for i in range(cage.m):
        th = cf.theta[i]
        c, s = np.cos(th), np.sin(th)
        M = np.array([[1.0, 0, 0, 0], [0, 1.0, 1.0, 0], [c, s, th * c, th * s],
                      [s, -c, th * s - c, -th * c - s]])
        b, cy, c1, c2 = np.linalg.solve(M, [g[i], d[i], -g[i - 1], d[i - 1]])
        # the same 4x4 system solved twice: rounding (measured 0); np.allclose's defaults
        assert np.allclose([c1, c2], coeff[2 * i:2 * i + 2])
        for edge, sign in ((i, 1.0), ((i - 1) % cage.m, -1.0)):
            p = cage.vertices[i] + sign * 0.2 * cage.edge_lengths[edge] * cage.tangents[edge]
            loc = np.array([[(p - cage.vertices[i]) @ cage.tangents[i], (p - cage.vertices[i]) @ cage.normals[i]]])
            ev = cf.evaluate(p[None], 1)
            value = f[i] + b * loc[0, 0] + cy * loc[0, 1] + ev[0, 0, 2 * i] * c1 + ev[0, 0, 2 * i + 1] * c2
            grad = (b * cage.tangents[i] + cy * cage.normals[i] + ev[1:, 0, 2 * i] * c1
                    + ev[1:, 0, 2 * i + 1] * c2)
            expected = f[i] + 0.2 * cage.edge_lengths[edge] * (g[i] if sign > 0 else -g[edge])
            # closed forms on the edge: rounding, 180x / 150x the measured 5.6e-17 value, 6.7e-16 slope
            assert abs(value - expected) < 1e-14
            assert abs(grad @ cage.normals[edge] - d[edge]) < 1e-13


def test_singular_coefficients_vanish_for_linear_data():
    """Compatible data (a linear function) need no singular part: c₁ = c₂ = 0, which keeps
    identity reproduction exact."""
    cage = unit(shapes.pants())
    cf = CornerFunctions(cage, True, 0.0)
    for gradient in ([1.0, 0.0], [0.3, -2.0]):
        g = cage.tangents @ gradient
        d = cage.normals @ gradient
        # linear data are compatible: the coefficients vanish to rounding (430x the measured 2.3e-16)
        assert np.abs(cf.fixed_coefficients(g[:, None], d[:, None])).max() < 1e-13


def test_modes_vanish_with_their_normal_derivative_on_both_edges():
    """The clamped wedge modes r^(1+λ)F(φ) have F = F' = 0 at φ = 0 and θ: zero value and
    normal derivative on the two edges at their vertex; the Dirichlet ones vanish there."""
    cage = unit(shapes.comb())
    for biharmonic in (True, False):
        cf = CornerFunctions(cage, biharmonic, 8.0 if biharmonic else 4.0)
        assert cf.n_modes > 0
        for col, vertex in enumerate(cf.mode_vertex):
            for edge, sign in ((vertex, 1.0), ((vertex - 1) % cage.m, -1.0)):
                p = cage.vertices[vertex] + sign * 0.3 * cage.edge_lengths[edge] * cage.tangents[edge]
                ev = cf.evaluate(p[None], 1)[:, 0, cf.n_fixed + col]
                size = np.abs(cf.evaluate(p[None] + 0.05 * cage.normals[edge], 0)[0, 0, cf.n_fixed + col])
                # F = F' = 0 on the edges in closed form: rounding, 700x / 270x the measured
                # 1.4e-17 value, 1.1e-13 slope
                assert abs(ev[0]) < 1e-14 * (1 + size)
                if biharmonic:
                    assert abs(ev[1:] @ cage.normals[edge]) < 3e-11 * (1 + size / 0.05)


def test_harmonic_s_theta_is_regular_at_a_straight_vertex():
    """S_θ = (Y - r^ν sin νφ)/(ν - 1) tends to -(Y log r + Xφ) as θ -> π (ν -> 1)."""
    bar = unit(shapes.rectangle())  # collinear vertices: θ = π exactly
    cf = CornerFunctions(bar, False, 0.0)
    assert np.array_equal(cf.fixed_vertices, np.arange(bar.m))  # S_θ at every vertex
    # a straight vertex of an integer cage: θ = π to rounding
    i = int(np.flatnonzero(np.abs(cf.theta - np.pi) < 1e-12)[0])
    pts = interior_points(bar, 20, seed=2)
    X = (pts - bar.vertices[i]) @ bar.tangents[i]
    Y = (pts - bar.vertices[i]) @ bar.normals[i]
    phi = np.arctan2(Y, X)
    expected = -(Y * 0.5 * np.log(X * X + Y * Y) + X * phi)
    # closed form against its own formula: rounding, 600x the measured 1.7e-16
    assert np.abs(cf.evaluate(pts, 0)[0, :, i] - expected).max() < 1e-13


@pytest.mark.parametrize("vertices", [shapes.comb(), spiral()], ids=["comb", "spiral"])
def test_angles_are_continuous_inside_the_cage(vertices):
    """φ of every vertex is continuous along a curve just inside the whole boundary (its
    branch cut runs through the exterior), and takes its local values next to the vertex."""
    cage = unit(vertices)
    cuts = branch_cuts(cage)
    if len(vertices) > 20:
        assert any(len(c.points) > 1 for c in cuts)  # the spiral needs polyline cuts
    cf = CornerFunctions(cage, True, 0.0)
    per = 200
    t = np.linspace(0.002, 0.998, per)
    curve = np.vstack([cage.vertices[e] + t[:, None] * cage.edges[e] + 1e-6 * cage.normals[e]
                       for e in range(cage.m)])
    _, _, phi = cf.local(curve)
    phi = phi.reshape(cage.m, per, cage.m)
    for i in range(cage.m):
        walk = np.concatenate([phi[(i + k) % cage.m, :, i] for k in range(cage.m)])
        assert np.abs(np.diff(walk)).max() < 0.3  # a cut crossing the cage would jump by 2π
        mid = 0.5 * cf.theta[i]
        near = cage.vertices[i] + 1e-4 * (np.cos(mid) * cage.tangents[i] + np.sin(mid) * cage.normals[i])
        # the local angle from atan2 1e-4 from the vertex: rounding, 220x the measured 1.4e-13
        assert abs(cf.local(near[None])[2][0, i] - mid) < 3e-11


def test_functions_of_a_vertex_vanish_at_it():
    cage = unit(shapes.l_shape())
    cf = CornerFunctions(cage, True, 8.0)
    values = cf.evaluate(cage.vertices, 0, at_vertex=np.arange(cage.m))[0]
    own = cf.column_vertices()[None, :] == np.arange(cage.m)[:, None]
    assert np.all(values[own] == 0.0)
