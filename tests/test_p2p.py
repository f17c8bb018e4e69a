"""The point-to-point interface, the thickness-preserving deformation (paper Sec. 5.4) and the
Cauchy-coordinate (VHM) baseline."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

import coords
import coords.p2p as p2p
from coords.p2p.vhm import second_derivative_matrix
from coords.schemes.green import cauchy_coordinates
from fd_checks import assert_half_square_derivatives

BAR = coords.Cage(coords.shapes.rectangle())
BAR_POINTS = np.array([[0.3, 0.5], [2.0, 0.5], [3.7, 0.5]])
L_CAGE = coords.Cage(coords.shapes.l_shape())
L_POINTS = np.array([[0.5, 0.5], [1.5, 0.5], [0.5, 1.5]])


def rotation(theta):
    return np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])


@pytest.fixture(scope="module")
def bar_thickness():
    return p2p.make("thickness", BAR, BAR_POINTS)


def lifted(points, dy):
    q = points.copy()
    q[1, 1] += dy
    return q


# ------------------------------------------------------------------ interface and errors
def test_registry_lists_the_methods_built_here():
    assert {"thickness", "vhm"} <= set(p2p.available())


@pytest.mark.parametrize("points, message", [
    (np.zeros((0, 2)), "at least one control point"),
    ([[5.0, 0.5]], r"strictly inside the cage: row 0, \[5.0, 0.5\], is outside"),
    ([[1.0, 0.0]], "is on the boundary of"),
    ([[1.0, 0.5], [1.0, 0.5]], r"must be distinct.*too close: rows 0 and 1 \(0 apart\)"),
    # near-coincident, relative to the shape's size (the bar's diameter is 4.12)
    ([[0.3, 0.5], [1.0, 0.5], [2.0, 0.5], [1.0 + 1e-10, 0.5]],
     r"at least 1e-06 x the shape's diameter \(4.12e-06\) apart; too close: rows 1 and 3 "
     r"\(1e-10 apart\)"),
    ([[1.0, 0.5, 0.0]], r"control_points must have shape \(N, 2\)"),
])
def test_bad_control_points_are_refused(points, message):
    with pytest.raises(ValueError, match=message):
        p2p.make("vhm", BAR, points)


def test_unknown_method_and_option_are_refused():
    with pytest.raises(ValueError, match="unknown p2p method 'arapp'; available: .*thickness"):
        p2p.make("arapp", BAR, BAR_POINTS)
    with pytest.raises(ValueError, match="unknown option.*'iterations'.*allowed: samples"):
        p2p.make("vhm", BAR, BAR_POINTS, iterations=3)


def test_targets_of_the_wrong_shape_are_refused(bar_thickness):
    with pytest.raises(ValueError, match=r"targets must have shape \(3, 2\).*got \(2, 2\)"):
        bar_thickness.solve(BAR_POINTS[:2])
    with pytest.raises(ValueError, match="targets must be finite"):
        bar_thickness.solve(np.full((3, 2), np.nan))


def test_warm_start_must_come_from_the_same_deformer(bar_thickness):
    other = p2p.make("vhm", BAR, BAR_POINTS).solve(BAR_POINTS)
    with pytest.raises(ValueError, match="warm_start must come from a previous solve of this deformer"):
        bar_thickness.solve(BAR_POINTS, warm_start=other)
    with pytest.raises(TypeError, match="warm_start must be a P2PResult"):
        bar_thickness.solve(BAR_POINTS, warm_start=BAR.vertices)


def test_schemes_without_beta_or_second_derivatives_are_refused():
    with pytest.raises(ValueError, match="'mean_value' has hermite=False"):
        p2p.make("thickness", BAR, BAR_POINTS, scheme="mean_value")
    with pytest.raises(ValueError, match="'hermite_mean_value' has hermite=True, max_derivative=1"):
        p2p.make("thickness", BAR, BAR_POINTS, scheme="hermite_mean_value")
    with pytest.raises(ValueError, match="scheme was built on a different cage"):
        p2p.make("thickness", BAR, BAR_POINTS, scheme=coords.make("green", L_CAGE))
    with pytest.raises(TypeError, match="scheme must be a scheme name or a coords.Scheme"):
        p2p.make("thickness", BAR, BAR_POINTS, scheme=3)


def test_a_solve_that_does_not_converge_is_reported(bar_thickness):
    deformer = p2p.make("thickness", BAR, BAR_POINTS, scheme=bar_thickness.scheme, max_iterations=2)
    with pytest.raises(p2p.NotConverged, match=r"'thickness' did not converge in \d+ iterations over "
                       r"\d+ continuation step attempts \(max_iterations=2 per step; most used in "
                       r"one: 2\)") as caught:
        deformer.solve(lifted(BAR_POINTS, 1.0))
    result = caught.value.result
    assert not result.converged and max(result.step_iterations) == 2
    assert sum(result.step_iterations) == result.iterations
    accepting = p2p.make("thickness", BAR, BAR_POINTS, scheme=bar_thickness.scheme, max_iterations=2,
                         not_converged="warn")
    with pytest.warns(coords.ConvergenceWarning, match=r"'thickness' did not converge .*"
                                                       r"\(not_converged='warn'\)"):
        warned = accepting.solve(lifted(BAR_POINTS, 1.0))
    assert not warned.converged and warned.iterations == result.iterations


# ------------------------------------------------------------------ thickness-preserving
def test_thickness_at_rest_is_the_identity(bar_thickness):
    result = bar_thickness.solve(BAR_POINTS)
    # rest targets are the start point: no step is taken (measured 0 vertices, 7.6e-22 energy, 3.9e-13 map)
    assert np.abs(result.target_vertices - BAR.vertices).max() < 1e-12
    assert result.energy < 1e-20
    x = BAR.sample_interior(40, seed=1)
    assert np.abs(result.map(x) - x).max() < 1e-9


def test_thickness_meets_the_constraints_and_keeps_unit_normal_derivatives(bar_thickness):
    q = lifted(BAR_POINTS, 1.0)
    result = bar_thickness.solve(q)
    # Newton on the constraints converges quadratically to rounding (measured 4e-14·diameter)
    assert result.residual <= 1e-9 * BAR.diameter
    assert np.abs(result.map(BAR_POINTS) - q).max() <= 1e-9 * BAR.diameter
    # σ_j = n̂'_jᵀ d_j = 1 and d_j ⟂ the target edge (Eq. 21: thickness-preserving)
    edges = np.roll(result.target_vertices, -1, axis=0) - result.target_vertices
    # d is normalised and built orthogonal to the edge: rounding (measured 1.1e-16)
    assert np.abs(np.linalg.norm(result.d, axis=1) - 1).max() < 1e-14
    assert np.abs(np.einsum("ja,ja->j", edges, result.d)).max() < 1e-13
    assert result.target_cage.m == BAR.m


def test_thickness_energy_is_the_minimum_found_by_an_independent_optimiser(bar_thickness):
    """scipy's SLSQP on the same energy (its own finite-difference gradients) from the
    identity does not find a lower energy, and lands on the same cage."""
    q = lifted(BAR_POINTS, 0.6)
    ours = bar_thickness.solve(q)
    A, B = bar_thickness._A, bar_thickness._B
    Ca, Cb = bar_thickness._Ca, bar_thickness._Cb

    def split(x):
        f = x.reshape(-1, 2)
        return f, bar_thickness.normals(f)[0]

    def energy(x):
        f, d = split(x)
        return np.sum((A @ f + B @ d) ** 2)

    def constraint(x):
        f, d = split(x)
        return (Ca @ f + Cb @ d - q).ravel()

    theirs = minimize(energy, BAR.vertices.ravel(), method="SLSQP",
                      constraints={"type": "eq", "fun": constraint},
                      options={"maxiter": 500, "ftol": 1e-14})
    assert theirs.success, theirs.message
    # SLSQP (ftol 1e-14) can at best tie: 1e-6 relative margin for its own convergence
    assert ours.energy <= theirs.fun * (1 + 1e-6)
    # the reported energy is the function's value: rounding (measured 0)
    assert abs(ours.energy - energy(ours.target_vertices.ravel())) < 1e-12 * ours.energy
    # positions of the same minimum from two solvers (measured 7.6e-7)
    assert np.abs(theirs.x.reshape(-1, 2) - ours.target_vertices).max() < 1e-3


def test_thickness_warm_started_drag_takes_few_iterations_and_matches_a_cold_solve(bar_thickness):
    previous, counts = None, []
    for step in range(1, 6):
        previous = bar_thickness.solve(lifted(BAR_POINTS, 0.16 * step), warm_start=previous)
        if step > 1:  # the first frame is a cold solve
            counts.append(previous.iterations)
    cold = bar_thickness.solve(lifted(BAR_POINTS, 0.8))
    # "a few": Gauss-Newton toward the new target, then Newton-SQP; 6-7 measured on this bar
    # (the last iteration is the stopping test)
    assert max(counts) <= 8, counts
    # the cold solve follows its own continuation path to the same minimum (positions to the
    # solver's step tolerance 1e-9 x diameter times the problem's conditioning)
    assert abs(cold.energy - previous.energy) < 1e-12 * previous.energy
    assert np.abs(cold.target_vertices - previous.target_vertices).max() < 1e-7 * BAR.diameter


def test_thickness_commutes_with_rigid_motions_of_the_targets(bar_thickness):
    R, shift = rotation(0.7), np.array([2.0, -1.0])
    q = lifted(BAR_POINTS, 0.8)
    plain = bar_thickness.solve(q)
    moved = bar_thickness.solve(q @ R.T + shift)
    # rigid motions commute: step tolerance times conditioning (measured 1e-11 rel. energy, 9.7e-10 vertices)
    assert abs(moved.energy - plain.energy) < 1e-9 * plain.energy
    assert np.abs(moved.target_vertices - (plain.target_vertices @ R.T + shift)).max() < 1e-8


def test_thickness_with_one_control_point_translates():
    deformer = p2p.make("thickness", L_CAGE, L_POINTS[:1])
    result = deformer.solve(L_POINTS[:1] + [0.3, -0.2])
    # a translation of one control point: the translated cage exactly, to rounding (1800x the
    # measured 5.6e-17; energy 5e-22)
    assert np.abs(result.target_vertices - (L_CAGE.vertices + [0.3, -0.2])).max() < 1e-13
    assert result.energy < 1e-18


def test_thickness_accepts_any_hermite_scheme_with_second_derivatives():
    """Green coordinates have β and Hessians: the same energy on the Green map."""
    deformer = p2p.make("thickness", L_CAGE, L_POINTS, scheme="green")
    q = L_POINTS + [[0, 0], [0.3, 0.1], [-0.2, 0.2]]
    result = deformer.solve(q)
    # constraints met to rounding (measured 2.5e-16·diameter)
    assert result.residual <= 1e-9 * L_CAGE.diameter
    assert np.abs(result.map(L_POINTS) - q).max() <= 1e-9 * L_CAGE.diameter


def test_thickness_samples_avoid_the_vertices_and_cover_the_perimeter(bar_thickness):
    weights = bar_thickness.sample_weights
    # sample weights sum to the perimeter: rounding (measured 3.6e-15)
    assert abs(weights.sum() - BAR.edge_lengths.sum()) < 1e-12
    code, _, _ = BAR.classify(bar_thickness.sample_points)
    assert np.all(code == coords.cage.ON_EDGE)


# ------------------------------------------------------------------ VHM (Cauchy)
def test_cauchy_second_derivative_closed_form_matches_finite_differences():
    for cage in (L_CAGE, coords.Cage(L_CAGE.vertices[::-1])):
        z, h = np.array([[0.6, 0.7]]), 1e-3
        values = [cauchy_coordinates(cage, z + [s * h, 0.0])[0] for s in (-1, 0, 1)]
        fd = (values[0] - 2 * values[1] + values[2]) / h**2
        # second differences, h = 1e-3: truncation ~h² (measured 2.9e-7)
        assert np.abs(fd - second_derivative_matrix(cage, z)[0]).max() < 1e-6


def test_vhm_is_holomorphic_interpolates_the_targets_and_reproduces_similarities():
    deformer = p2p.make("vhm", L_CAGE, L_POINTS)
    x = L_CAGE.sample_interior(60, seed=2)
    R, shift = 1.3 * rotation(-0.4), np.array([0.5, 1.0])
    result = deformer.solve(L_POINTS @ R.T + shift)
    # Cauchy coordinates reproduce similarities: rounding (measured 1.3e-11 map, 6.9e-20 energy)
    assert np.abs(result.map(x) - (x @ R.T + shift)).max() < 1e-8
    assert result.energy < 1e-16
    bent = deformer.solve(L_POINTS + [[0, 0], [0.4, 0.3], [0, 0]])
    # constraints met to rounding (measured 1.9e-15)
    assert bent.residual < 1e-12 and bent.energy > 1e-3
    # conformal: the Jacobian of a holomorphic map is a similarity (finite differences)
    h = 1e-5
    gx = (bent.map(x + [h, 0]) - bent.map(x - [h, 0])) / (2 * h)
    gy = (bent.map(x + [0, h]) - bent.map(x - [0, h])) / (2 * h)
    # central differences, h = 1e-5: truncation ~h² (160x the measured 1.9e-10)
    assert np.abs(gx[:, 0] - gy[:, 1]).max() < 3e-8 and np.abs(gx[:, 1] + gy[:, 0]).max() < 3e-8


def test_thickness_refuses_more_control_points_than_cage_vertices():
    points = BAR.sample_interior(BAR.m + 1, seed=0)
    with pytest.raises(ValueError, match=r"control_points: thickness takes at most one control "
                       r"point per cage vertex \(18\), got 19"):
        p2p.make("thickness", BAR, points, scheme="green")


@pytest.mark.parametrize("method", ["thickness", "vhm"])
def test_fewer_samples_than_edges_are_refused(method):
    options = {"scheme": "green"} if method == "thickness" else {}
    with pytest.raises(ValueError, match=r"samples must be >= 18 \(one per edge of this 18-edge "
                       r"cage\), got 3"):
        p2p.make(method, BAR, BAR_POINTS, samples=3, **options)
    assert len(p2p.make(method, BAR, BAR_POINTS, samples=18, **options).control_points) == 3


def test_every_continuation_step_of_a_cold_solve_to_a_far_target_has_its_own_budget():
    """A far target (seeded: 0.15 x the diameter around each control point) that raised
    NotConverged when the 100 iterations were shared by all continuation steps."""
    from coords.shapes import packaged

    cage = packaged.load("bar")
    p = packaged.control_points("bar", "three")
    q = p + 0.15 * cage.diameter * np.random.default_rng(2).standard_normal(p.shape)
    result = p2p.make("thickness", cage, p).solve(q)
    # constraints met to rounding (measured 1.8e-15·diameter)
    assert result.converged and result.residual <= 1e-9 * cage.diameter
    assert np.abs(result.map(p) - q).max() <= 1e-9 * cage.diameter
    assert sum(result.step_iterations) == result.iterations > 100
    assert max(result.step_iterations) <= 100 and len(result.step_iterations) > 1


def test_edge_guard_option_is_validated():
    with pytest.raises(ValueError, match=r"min_edge_ratio must be in \[0, 1\), got 1.5"):
        p2p.make("thickness", BAR, BAR_POINTS, scheme="green", min_edge_ratio=1.5)
    with pytest.raises(TypeError, match="min_edge_ratio must be a real number"):
        p2p.make("thickness", BAR, BAR_POINTS, scheme="green", min_edge_ratio="0.1")


def test_edge_guard_gradient_and_curvature_match_finite_differences():
    """The guard rows' Gauss-Newton terms plus their own curvature are the exact Hessian of
    ½ Σ guard² (what the Newton step uses once edges reach the floor)."""
    deformer = p2p.make("thickness", BAR, BAR_POINTS, scheme="green", min_edge_ratio=0.9)
    f = BAR.vertices.copy()
    f[3] = f[2] + 0.2 * (f[3] - f[2]) + [0.0, 0.01]  # edge 2 at 0.2 of its length
    f[10] += [0.05, 0.02]

    def state(x):
        return deformer._linearised(x.reshape(-1, 2), BAR_POINTS)

    x = f.ravel()
    s = state(x)
    assert len(s["guard"]) == 1
    # measured 1.2e-9 gradient, 6.9e-8 Hessian: 0.03% and 0.01% of the bounds
    assert_half_square_derivatives(state, x, "guard", s["guard_jac"].T @ s["guard_jac"] + s["guard_curvature"])


def test_edge_guard_is_inactive_on_an_ordinary_drag(bar_thickness):
    result = bar_thickness.solve(lifted(BAR_POINTS, 0.5))
    assert result.edge_guard_active is False and result.state["edge_guard"] == 0.0
    lengths = np.linalg.norm(np.roll(result.target_vertices, -1, axis=0) - result.target_vertices, axis=1)
    assert (lengths / BAR.edge_lengths).min() > 0.1


def test_products_with_the_normal_jacobian_match_the_dense_matrix(bar_thickness):
    """The O(m²) products with D = ∂d/∂f used for the Gauss-Newton matrix equal the dense
    (2m, 2m) matrix's, and D itself matches finite differences of the unit normals."""
    from coords.p2p.thickness import _normal_jacobian_transpose_times, _times_normal_jacobian

    rng = np.random.default_rng(3)
    f = BAR.vertices + 0.05 * rng.standard_normal(BAR.vertices.shape)
    m, h = BAR.m, 1e-6
    dense = np.zeros((2 * m, 2 * m))
    for i in range(2 * m):
        step = np.zeros(2 * m)
        step[i] = h
        plus = bar_thickness.normals(f + step.reshape(-1, 2))[0].ravel()
        minus = bar_thickness.normals(f - step.reshape(-1, 2))[0].ravel()
        dense[:, i] = (plus - minus) / (2 * h)
    M = bar_thickness.normals(f)[1]
    X = rng.standard_normal((5, 2 * m))
    v = rng.standard_normal(2 * m)
    # products vs the finite-difference dense matrix (h = 1e-6): its O(ε/h) rounding (measured 4.8e-10)
    assert np.abs(_times_normal_jacobian(X, M) - X @ dense).max() < 1e-7
    assert np.abs(_normal_jacobian_transpose_times(M, v) - dense.T @ v).max() < 1e-7
    # the numba loop does the numpy form's arithmetic in its order: the same bits, also for a
    # non-contiguous (transposed) X as the Gram products pass it
    from coords.p2p.thickness import _times_normal_jacobian_numpy

    square = rng.standard_normal((2 * m, 2 * m))
    for Y in (X, square.T):
        assert np.array_equal(_times_normal_jacobian(Y, M), _times_normal_jacobian_numpy(Y, M))


def test_the_result_says_when_the_edge_guard_is_active():
    """With a floor just below the rest lengths, a lift shortens some edges below it."""
    deformer = p2p.make("thickness", BAR, BAR_POINTS, scheme="green", min_edge_ratio=0.99)
    result = deformer.solve(lifted(BAR_POINTS, 0.5))
    lengths = np.linalg.norm(np.roll(result.target_vertices, -1, axis=0) - result.target_vertices, axis=1)
    assert (lengths / BAR.edge_lengths).min() < 0.99
    assert result.edge_guard_active is True and result.state["edge_guard"] > 0.0
    assert p2p.make("vhm", BAR, BAR_POINTS).solve(BAR_POINTS).edge_guard_active is None
