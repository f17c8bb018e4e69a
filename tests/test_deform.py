"""Cage-based maps, the paper's choices of normal derivatives, and the map-quality metrics."""

from __future__ import annotations

import numpy as np
import pytest

import coords
from coords import shapes
from coords.deform import (ahap_derivatives, ahap_system, cage_map, complex_coordinates,
                           orthogonal_derivatives, similarity_derivatives, target_normals,
                           target_vertices, turned_target_edges, vertex_singular_laplacian)
from coords.compare import metrics
from conftest import interior_points

AFFINE = np.array([[1.3, 0.4], [-0.2, 0.8]]), np.array([0.5, -1.0])


@pytest.mark.parametrize("name", ["biharmonic_bem", "harmonic_bem", "mean_value"])
@pytest.mark.parametrize("cage_name", ["l_shape", "star"])
def test_affine_targets_give_affine_maps(name, cage_name):
    A, b = AFFINE
    cage = coords.Cage(shapes.builtin.vertices(cage_name))
    scheme = coords.make(name, cage)
    pts = interior_points(cage, 50)
    target = cage.vertices @ A.T + b
    d = cage.normals @ A.T if scheme.hermite else None  # J n = A n for the affine map
    m = cage_map(scheme, pts, target, d)
    # linear precision, rounding (measured 2.3e-13 image, 5.3e-13 Jacobian): 430x and 190x
    assert np.abs(m.image - (pts @ A.T + b)).max() < 1e-10
    assert np.abs(m.jacobian - A).max() < 1e-10


def test_orthogonal_and_similarity_derivatives():
    cage = coords.Cage(shapes.square())
    target = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], float)  # stretched 2x along x
    d1 = orthogonal_derivatives(cage, target)
    # unit-square normals and a 2x stretch: exact (measured 0); bound 1e-14, ~50 ulp of 1
    assert np.allclose(np.linalg.norm(d1, axis=1), 1, rtol=0, atol=1e-14)
    assert np.allclose(d1, cage.normals, rtol=0, atol=1e-14)
    ds = similarity_derivatives(cage, target)
    assert np.allclose(np.linalg.norm(ds, axis=1), [2, 1, 2, 1], rtol=0, atol=1e-14)
    # clockwise source: target normals still point inward
    cw = coords.Cage(shapes.square()[::-1])
    assert np.allclose(target_normals(cw, target[::-1]), cw.normals, rtol=0, atol=1e-14)


def test_complex_coordinates_equal_similarity_map():
    cage = coords.Cage(shapes.star())
    scheme = coords.make("biharmonic_bem", cage)
    pts = interior_points(cage, 40)
    rng = np.random.default_rng(0)
    target = cage.vertices * 1.2 + rng.normal(scale=0.05, size=cage.vertices.shape)
    real = cage_map(scheme, pts, target, similarity_derivatives(cage, target), derivatives=0).image
    C = complex_coordinates(scheme(pts), cage)
    z = C @ (target[:, 0] + 1j * target[:, 1])
    # the complex and the real form of one map: rounding (measured 3.3e-16)
    assert np.abs(z.real - real[:, 0]).max() < 1e-12 and np.abs(z.imag - real[:, 1]).max() < 1e-12
    with pytest.raises(ValueError, match="assumes a counter-clockwise cage"):
        complex_coordinates(coords.make("biharmonic_bem", cage.vertices[::-1])(pts), cage.vertices[::-1])
    with pytest.raises(ValueError, match="complex coordinates need β"):
        complex_coordinates(coords.make("mean_value", cage)(pts), cage)


def test_ahap_recovers_the_stretch_of_affine_targets():
    cage = coords.Cage(shapes.l_shape())
    scheme = coords.make("biharmonic_bem", cage)
    for A, want in ((2 * np.eye(2), np.full(cage.m, 2.0)), (np.diag([3.0, 1.0]), None)):
        target = cage.vertices @ A.T
        d, s, energy = ahap_derivatives(scheme, target)
        expected = np.linalg.norm(cage.normals @ A.T, axis=1) if want is None else want
        # an affine target's stretch solves the least squares exactly: rounding, 250x the
        # measured 1.2e-13 (s and d), the energy 400x the measured 2.5e-23
        assert np.allclose(s, expected, rtol=0, atol=3e-11) and energy < 1e-20
        assert np.allclose(d, cage.normals @ A.T, rtol=0, atol=3e-11)


def test_laplacian_operator_matches_hessians():
    """Paper formulation: Δ of the interpolant inside is the harmonic extension of the BEM's
    boundary Laplacian l (the unknowns of its Eq. 18)."""
    cage = coords.Cage(shapes.square())
    scheme = coords.make("biharmonic_bem", cage, formulation="paper")
    system = scheme.system
    pts = interior_points(cage, 40, margin=0.05)
    rng = np.random.default_rng(1)
    f, d = rng.normal(size=(cage.m, 2)), rng.normal(size=(cage.m, 2))
    res = scheme(pts, derivatives=2)
    lap = np.einsum("nmaa->nm", res.hess_alpha) @ f + np.einsum("nmaa->nm", res.hess_beta) @ d
    LB, LC = scheme.laplacian_operator()
    l_unit = (LB @ f + LC @ d) * system.scale**2  # Laplacian in the normalised frame
    n = system.refinement.cage.m
    unit = (pts - system.shift) / system.scale
    out = system._basis(unit, np.zeros(len(pts), np.int64), -np.ones(len(pts), np.int64), 0, sub=1)[0]
    phi_h, psi_h = out[:, 2 * n:3 * n], out[:, 3 * n:4 * n]
    predicted = (phi_h @ l_unit + psi_h @ (system.A @ l_unit)) / system.scale**2
    # Eq. 8's Laplacian representation from the same kernels: rounding, 1000x the measured
    # 9.3e-16 relative (1.4e-14 against Laplacians up to 14)
    assert np.abs(predicted - lap).max() < 1e-12 * (1 + np.abs(lap).max())


def test_consistent_laplacian_operator_samples_the_boundary_laplacian():
    """Consistent formulation: the operator's rows are Δu at the sub-edge midpoints (boundary
    limits of the analytic Hessian) times the square root of each sub-edge's perimeter share."""
    cage = coords.Cage(shapes.l_shape())
    scheme = coords.make("biharmonic_bem", cage)
    system = scheme.system
    LB, LC = scheme.laplacian_operator()
    mids, edge, t = system._subedge_midpoints()
    inside = mids + 1e-7 * cage.diameter * cage.normals[edge]
    res = scheme(inside, derivatives=2)
    w = np.sqrt(system.refined.edge_lengths / system.refined.edge_lengths.sum())[:, None]
    lap_a = np.einsum("nmaa->nm", res.hess_alpha) * w
    lap_b = np.einsum("nmaa->nm", res.hess_beta) * w
    assert LB.shape == LC.shape == (system.n, cage.m)
    # the Hessian 1e-7·diameter inside vs its boundary limit: O(distance) (measured 7% of the bound)
    assert np.abs(lap_a - LB).max() < 1e-4 * np.abs(LB).max()
    assert np.abs(lap_b - LC).max() < 1e-4 * np.abs(LC).max()


def test_ahap_domain_variant_and_errors():
    cage = coords.Cage(shapes.square())
    scheme = coords.make("biharmonic_bem", cage)
    target = cage.vertices * 1.5
    d, s, _ = ahap_derivatives(scheme, target, "domain", interior_points(cage, 100))
    # uniform scaling has stretch 1.5 exactly: rounding, 150x the measured 6.4e-15
    assert np.allclose(s, 1.5, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="energy must be 'boundary', 'regular' or 'domain', got 'area'"):
        ahap_derivatives(scheme, target, "area")
    with pytest.raises(ValueError, match="energy='domain' needs interior sample points"):
        ahap_derivatives(scheme, target, "domain")
    with pytest.raises(ValueError, match="AHAP needs the BEM Laplacian operator.*'mean_value'"):
        ahap_derivatives(coords.make("mean_value", cage), target)
    with pytest.raises(ValueError, match="AHAP needs the BEM Laplacian operator.*'harmonic_bem'"):
        ahap_derivatives(coords.make("harmonic_bem", cage), target)
    with pytest.raises(ValueError, match="exists only for the biharmonic system"):
        coords.make("harmonic_bem", cage).laplacian_operator()


@pytest.mark.parametrize("orientation", [1, -1])
def test_turned_target_edges_are_the_source_normals_times_the_edge_length(orientation):
    cage = coords.Cage(shapes.l_shape()[::orientation])
    turned = turned_target_edges(cage, cage.vertices)
    # rotated edge vectors, a direct formula: rounding (measured 0)
    assert np.allclose(turned, cage.normals * cage.edge_lengths[:, None], rtol=0, atol=1e-15)
    # a collapsed target edge: a zero row (no normal needed), other rows rotate with the target
    target = cage.vertices.copy()
    target[1] = target[0]
    turned = turned_target_edges(cage, target)
    assert not turned[0].any()
    # lengths of rotated edges: rounding (measured 0)
    assert np.allclose(np.linalg.norm(turned, axis=1)[2:], cage.edge_lengths[2:], rtol=1e-15)


def test_target_vertices_validates_shape_values_and_type():
    cage = coords.Cage(shapes.square())
    assert np.array_equal(target_vertices(cage, cage.vertices.tolist()), cage.vertices)
    with pytest.raises(ValueError, match=r"target must have shape \(4, 2\), one target vertex per "
                                         r"cage vertex, got shape \(4, 3\)"):
        target_vertices(cage, np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"target must be finite \(it contains NaN or inf\)"):
        target_vertices(cage, np.full((4, 2), np.inf))
    with pytest.raises(TypeError, match="target must be an array of real numbers"):
        target_vertices(cage, np.zeros((4, 2), dtype=complex))


def test_cage_map_errors():
    cage = coords.Cage(shapes.square())
    bih, mv = coords.make("biharmonic_bem", cage), coords.make("mean_value", cage)
    pts = [[0.5, 0.5]]
    with pytest.raises(ValueError, match=r"target must have shape \(4, 2\)"):
        cage_map(mv, pts, np.zeros((3, 2)))
    with pytest.raises(ValueError, match="target must be finite"):
        cage_map(mv, pts, [[0, 0], [1, 0], [1, np.nan], [0, 1]])
    with pytest.raises(ValueError, match="has β coordinates: pass d"):
        cage_map(bih, pts, cage.vertices)
    with pytest.raises(ValueError, match="d was given, but scheme 'mean_value' has no β"):
        cage_map(mv, pts, cage.vertices, cage.normals)
    with pytest.raises(ValueError, match=r"d must have shape \(4, 2\)"):
        cage_map(bih, pts, cage.vertices, np.zeros(4))
    with pytest.raises(ValueError, match="target: edge 0 has zero length"):
        orthogonal_derivatives(cage, [[0, 0], [0, 0], [1, 1], [0, 1]])


@pytest.mark.parametrize("name", ["biharmonic_bem", "mean_value"])
def test_cage_map_outside_nan(name):
    """outside="nan": NaN image and Jacobian rows exactly for the points outside the L, and on
    the inside points the same map as outside="raise" gives for them alone."""
    cage = coords.Cage(shapes.l_shape())
    scheme = coords.make(name, cage)
    rng = np.random.default_rng(3)
    lo, hi = cage.vertices.min(axis=0), cage.vertices.max(axis=0)
    pts = rng.uniform(lo - 0.2, hi + 0.2, size=(200, 2))
    pts = pts[cage.boundary_distance(pts) > 1e-3]  # clearly inside or clearly outside
    inside = cage.contains(pts)
    assert 0 < inside.sum() < len(pts)
    target = cage.vertices @ np.array([[1.1, 0.3], [-0.2, 0.9]]) + [0.1, 0.0]
    target[2] += [0.3, -0.2]  # not affine, so that the map depends on the scheme
    d = orthogonal_derivatives(cage, target) if scheme.hermite else None
    whole = cage_map(scheme, pts, target, d, outside="nan")
    alone = cage_map(scheme, pts[inside], target, d)
    assert np.isnan(whole.image[~inside]).all() and np.isnan(whole.jacobian[~inside]).all()
    assert not np.isnan(whole.image[inside]).any() and not np.isnan(whole.jacobian[inside]).any()
    # the same per-point arithmetic; only BLAS blocking may differ with the number of rows
    # the same per-point arithmetic (measured 0)
    assert np.abs(whole.image[inside] - alone.image).max() <= 1e-12 * cage.diameter
    assert np.abs(whole.jacobian[inside] - alone.jacobian).max() <= 1e-12 * (1 + np.abs(alone.jacobian).max())
    with pytest.raises(ValueError, match="lie outside the cage"):
        cage_map(scheme, pts, target, d)


def test_metrics_on_known_maps():
    eye = np.repeat(np.eye(2)[None], 3, axis=0)
    flip = eye.copy()
    flip[1] = np.diag([1.0, -1.0])
    assert metrics.fold_over(eye) == {"min_det": 1.0, "fold_fraction": 0.0}
    # exact ratios and singular values (measured 0, 8.3e-17); default rel 1e-6
    assert metrics.fold_over(flip)["fold_fraction"] == pytest.approx(1 / 3)
    stretch = np.repeat(np.diag([2.0, 1.0])[None], 2, axis=0)
    assert metrics.conformal_distortion(stretch)["max"] == pytest.approx(2.0)
    assert metrics.jacobian_jump(eye, eye)["max_relative"] == 0.0
    circle = np.column_stack([np.cos(np.linspace(0, 1, 5)), np.sin(np.linspace(0, 1, 5))]) * 2.1
    assert metrics.circle_offset(circle, [0, 0], 2.0)["mean"] == pytest.approx(0.1)
    assert metrics.spill_fraction(np.array([[0.5, 0.5], [2.0, 2.0]]), shapes.square()) == 0.5
    tris = np.array([[0, 1, 2]])
    assert metrics.self_overlap(np.array([[0, 0], [1, 0], [0, 1.0]]), tris) == 0.0
    assert metrics.self_overlap(np.array([[0, 0], [0, 1], [1, 0.0]]), tris) == 1.0


def test_regular_ahap_energy_recovers_affine_stretch_and_needs_the_singular_parts():
    """energy='regular': for affine targets the data are compatible at every vertex, the vertex
    singular parts vanish and the exact stretch |A n_j| has zero energy; the paper's recipe,
    which carries no singular parts, is refused."""
    cage = coords.Cage(shapes.l_shape())
    A = np.diag([3.0, 1.0])
    target = cage.vertices @ A.T
    d, s, energy = ahap_derivatives(coords.make("biharmonic_bem", cage), target, "regular")
    # affine targets: the stretch solves the least squares exactly: rounding, 290x the measured
    # 3.5e-13, the energy 190x the measured 5.4e-23
    assert np.allclose(s, np.linalg.norm(cage.normals @ A.T, axis=1), rtol=0, atol=1e-10) and energy < 1e-20
    on = cage.vertices[:3] + 0.3 * cage.edges[:3]
    S0, S = vertex_singular_laplacian(cage, on, target)
    # compatible data at every vertex: the singular Laplacian vanishes to rounding (measured 6.9e-12)
    assert np.abs(S0 + np.einsum("j,njk->nk", s, S)).max() < 1e-9
    with pytest.raises(ValueError, match="energy='regular' needs a formulation with the vertex "
                                         "singular parts \\(formulation='consistent'\\)"):
        ahap_derivatives(coords.make("biharmonic_bem", cage, formulation="paper"), target, "regular")


def test_vertex_singular_laplacian_is_the_laplacian_of_x_phi_and_y_phi():
    """S0 + Σ s_j S_j against a finite-difference Laplacian of Σ_v c₁Xφ + c₂Yφ, the functions
    built here from the same coefficients (vertex_singular_coefficients), at points inside a
    square with a target whose data are incompatible at every vertex."""
    from coords.singular import vertex_singular_coefficients

    cage = coords.Cage(shapes.square())
    target = cage.vertices @ np.array([[1.2, 0.3], [0.1, 0.7]]).T
    target[1] += [0.1, 0.0]
    n = target_normals(cage, target)
    s = np.array([0.7, 1.3, 0.9, 1.1])
    slopes = (np.roll(target, -1, axis=0) - target) / cage.edge_lengths[:, None]
    c = vertex_singular_coefficients(cage.interior_angles, slopes, s[:, None] * n)  # (m, 2, 2)
    lo, hi = cage.vertices.min(axis=0), cage.vertices.max(axis=0)
    p = lo + (hi - lo) * np.array([[0.05, 0.03], [0.5, 0.5], [0.9, 0.2], [0.3, 0.96]])

    def singular(q):
        out = np.zeros((len(q), 2))
        for v in range(cage.m):
            rel = q - cage.vertices[v]
            X, Y = rel @ cage.tangents[v], rel @ cage.normals[v]
            phi = np.arctan2(Y, X) % (2 * np.pi)  # in (0, θ_v) inside a convex cage
            out += (X * phi)[:, None] * c[v, 0][None] + (Y * phi)[:, None] * c[v, 1][None]
        return out

    h = 1e-4 * cage.diameter
    fd = (singular(p + [h, 0]) + singular(p - [h, 0]) + singular(p + [0, h]) + singular(p - [0, h])
          - 4 * singular(p)) / h**2
    S0, S = vertex_singular_laplacian(cage, p, target)
    closed = S0 + np.einsum("j,njk->nk", s, S)
    assert np.abs(closed).max() > 1e-2  # the data are incompatible: the singular parts are there
    # second differences, h = 1e-4·diameter: truncation ~h² (measured 24% of the bound)
    assert np.abs(fd - closed).max() < 1e-5 * np.abs(closed).max()


def test_ahap_energies_under_refinement_on_the_square_to_diamond():
    """Fig. 8's set-up at s = 1: the paper's discrete Eq. 20 doubles when the sub-edges halve
    (Δf ~ 1/r at every vertex where d jumps), the regular energy (singular parts removed) moves
    by under 1%; NNLS and a bounded least-squares solve give the same s."""
    from scipy.optimize import lsq_linear

    from coords.experiments.square_to_diamond import SOURCE, TARGET

    cage = coords.Cage(SOURCE)
    d1 = orthogonal_derivatives(cage, TARGET)
    eq20, regular = [], []
    from coords.bem.scheme import default_subedge_length

    for factor in (2.0, 1.0):  # twice the default sub-edge length, then the default
        scheme = coords.make("biharmonic_bem", cage, max_subedge_length=factor * default_subedge_length(cage))
        LB, LC = scheme.laplacian_operator()
        eq20.append(float(((LB @ TARGET + LC @ d1) ** 2).sum()))
        A, b, _ = ahap_system(scheme, TARGET, "regular")
        regular.append(float(((A @ np.ones(cage.m) - b) ** 2).sum()))
    assert eq20[1] > 1.8 * eq20[0]
    assert abs(regular[1] - regular[0]) < 0.01 * regular[0]
    A, b, _ = ahap_system(scheme, TARGET, "regular")
    _, s, energy = ahap_derivatives(scheme, TARGET, "regular")
    fit = lsq_linear(A, b, bounds=(0, np.inf), method="bvls", tol=1e-14)
    # BVLS (tol 1e-14) and NNLS on one problem: rounding, 500x the measured 2.0e-15 in s; the
    # energies (stationary at the optimum) 800x the measured 1.2e-16 relative
    assert np.abs(fit.x - s).max() < 1e-12 and 2 * fit.cost == pytest.approx(energy, rel=1e-13)
    # the set-up's symmetry holds to rounding (160x the measured 6.4e-13)
    assert np.ptp(s) < 1e-10 and s[0] > 1  # the set-up's symmetry: one stretch for every edge
