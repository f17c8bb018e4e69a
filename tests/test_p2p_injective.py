"""The ``injective=True`` option of the thickness-preserving deformer (coords.p2p.thickness):
its option checks, the fold barrier's derivatives, a protocol drag of the bar that folds without
it and not with it, and what a solve reports when the targets force a fold."""

from __future__ import annotations

import numpy as np
import pytest

import coords
import coords.p2p as p2p
from coords.compare import benchmark
from coords.deform import cage_map
from coords.p2p import thickness
from coords.shapes import packaged
from fd_checks import assert_half_square_derivatives

BAR = coords.Cage(coords.shapes.rectangle())
BAR_POINTS = np.array([[0.3, 0.5], [2.0, 0.5], [3.7, 0.5]])


@pytest.mark.parametrize("options, error, message", [
    ({"injective": "yes"}, TypeError, "injective must be True or False, got str 'yes'"),
    ({"injective": 1}, TypeError, "injective must be True or False, got int 1"),
    ({"injective": True, "injective_samples": 5}, ValueError, "injective_samples must be >= 10, got 5"),
    ({"injective": True, "injective_samples": 2.5}, TypeError, "injective_samples must be an integer"),
    ({"injective_samples": 500}, ValueError, r"injective_samples applies only to injective=True; "
                                             r".* has injective=False"),
])
def test_bad_injective_options_are_refused(options, error, message):
    with pytest.raises(error, match=message):
        p2p.make("thickness", BAR, BAR_POINTS, scheme="green", **options)


def test_injectivity_samples_cover_the_shape_and_start_unfolded():
    deformer = p2p.make("thickness", BAR, BAR_POINTS, scheme="green", injective=True,
                        injective_samples=400)
    y = deformer.injectivity_points
    assert 400 <= len(y) <= 700 and BAR.contains(y, boundary=False).all()
    h = np.sqrt(4 * 1.6 * BAR.area / 400 / np.sqrt(3))  # the triangles' edge length

    def gap(points):
        return np.hypot(*(points[:, None] - y[None]).transpose(2, 0, 1)).min(axis=1)

    # every point of the bar is within a triangle's size of a sample, and every boundary point
    # within a third of one (the layer inside the edges)
    assert gap(BAR.sample_interior(500, seed=3)).max() < h
    assert gap(BAR.edge_points(np.linspace(0, 1, 50))[0]).max() < h / 3
    # det J at rest is 1 (linear precision); the rest solve reports the ratio 1 and no barrier
    assert np.abs(deformer._rest_det - 1).max() < 1e-9
    result = deformer.solve(BAR_POINTS)
    assert result.min_jacobian == pytest.approx(1.0, abs=1e-9)
    assert result.state["fold_barrier"] == 0.0 and result.state["fold_refusals"] == 0
    assert p2p.make("thickness", BAR, BAR_POINTS, scheme=deformer.scheme).solve(BAR_POINTS).min_jacobian is None


def test_fold_barrier_gradient_and_curvature_match_finite_differences(monkeypatch):
    """The barrier rows' Gauss-Newton terms plus their curvature (:meth:`_barrier_curvature`,
    with its ∇²d part through ``_curvature``) are the exact Hessian of ½ Σ barrier²."""
    monkeypatch.setattr(thickness, "BARRIER_RATIO", 0.97)  # many active samples near rest
    deformer = p2p.make("thickness", BAR, BAR_POINTS, scheme="green", injective=True,
                        injective_samples=300)
    f = (BAR.vertices + 0.05 * np.random.default_rng(0).standard_normal(BAR.vertices.shape)).ravel()

    def state(x):
        return deformer._linearised(x.reshape(-1, 2), BAR_POINTS)

    s = state(f)
    assert len(s["barrier"]) > 50 and not s["folded"]
    curvature, weights = deformer._barrier_curvature(s)
    hessian = s["barrier_jac"].T @ s["barrier_jac"] + curvature + deformer._curvature(s["f"], weights)
    assert_half_square_derivatives(state, f, "barrier", hessian)


def protocol_drag(seed):
    """The first drag that the robustness protocol's generator (:func:`random_drag`) draws on
    the bar with this seed."""
    cage = packaged.load("bar")
    return cage, *benchmark.random_drag(cage, np.random.default_rng(seed))


@pytest.fixture(scope="module")
def bar_scheme():
    return coords.make("biharmonic_bem", packaged.load("bar"))


def test_injective_prevents_the_fold_of_a_protocol_drag(bar_scheme):
    """Seed 60 of the protocol's drags (3 points, one dragged by 52% of the diameter), 30% of
    the way: at its defaults ours folds; with injective=True no point folds, checked on about
    6,000 independent random points by the Jacobian of the returned cage map (not at the
    barrier's samples).  Both solves report their time (the per-step cost)."""
    cage, points, final = protocol_drag(60)
    assert len(points) == 3
    targets = points + 0.3 * (final - points)
    probe = cage.sample_interior(6000, seed=11)
    probe = probe[cage.boundary_distance(probe) > 0.002 * cage.diameter]
    dets = {}
    for injective in (False, True):
        deformer = p2p.make("thickness", cage, points, scheme=bar_scheme, injective=injective)
        result = deformer.solve(targets)
        assert result.converged and result.residual <= 1e-9 * cage.diameter
        jacobian = cage_map(bar_scheme, probe, result.target_vertices, result.d).jacobian
        dets[injective] = np.linalg.det(jacobian)
        assert result.seconds > 0 and result.iterations >= len(result.step_iterations)
    assert (dets[False] <= 0).sum() > 10  # the default folds
    assert (dets[True] > 0).all()
    assert result.min_jacobian > thickness.FOLD_RATIO
    assert result.state["fold_barrier"] > 0  # the barrier is what holds it


def test_targets_that_force_a_fold_raise_with_the_last_unfolded_iterate():
    """A control point of the small bar pushed along the bar past its fixed neighbour (at the
    defaults the map then folds at 268 of the samples, in 379 iterations: not repeated here);
    with injective=True every trial that folds is refused and the solve stops short of the
    targets at an unfolded state."""
    points = np.array([[0.5, 0.5], [1.5, 0.5], [2.5, 0.5]])
    targets = np.array([[0.5, 0.5], [3.0, 0.5], [2.5, 0.5]])  # point 1 goes past point 2
    deformer = p2p.make("thickness", BAR, points, scheme="green", injective=True)
    y = deformer.injectivity_points
    with pytest.raises(p2p.NotConverged, match=r"injective=True refused \d+ trial steps that took "
                       r"det J to <= 0.01 x its rest value at a sample; the last iterate does not "
                       r"fold \(smallest det J ratio 0\.\d+\)") as caught:
        deformer.solve(targets)
    result = caught.value.result
    assert result.state["fold_refusals"] > 0
    assert result.min_jacobian > thickness.FOLD_RATIO
    assert result.residual > 1e-3 * BAR.diameter  # short of the targets
    jacobian = cage_map(deformer.scheme, y, result.target_vertices, result.d).jacobian
    assert (np.linalg.det(jacobian) > thickness.FOLD_RATIO).all()
