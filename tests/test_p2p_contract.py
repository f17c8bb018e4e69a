"""What every registered point-to-point method promises, whatever it is (coords.p2p.base):
rest targets give the identity, the control points reach their targets, a translation of the
targets translates the shape, and the interface's errors."""

from __future__ import annotations

import numpy as np
import pytest

import coords
import coords.p2p as p2p

CAGE = coords.Cage(coords.shapes.l_shape())
POINTS = np.array([[0.5, 0.5], [1.5, 0.5], [0.5, 1.5]])
SAMPLES = CAGE.sample_interior(60, seed=4)
SAMPLES = SAMPLES[CAGE.boundary_distance(SAMPLES) > 0.02]
SHIFT = np.array([0.3, -0.7])


@pytest.fixture(scope="module", params=p2p.available())
def deformer(request):
    return p2p.make(request.param, CAGE, POINTS)


def test_every_method_is_registered():
    assert p2p.available() == sorted(["arap", "asap", "bbw_lbs", "mls_rigid", "mls_similarity",
                                      "thickness", "vhm"])


def test_rest_targets_give_the_identity(deformer):
    result = deformer.solve(POINTS)
    assert result.converged and result.method == deformer.name
    # 1e-9: the Cauchy map's Tikhonov term toward the source cage (vhm) is the largest
    assert np.abs(result.map(SAMPLES) - SAMPLES).max() < 1e-9 * CAGE.diameter


def test_control_points_reach_their_targets(deformer):
    targets = POINTS + [[0.0, 0.0], [0.25, 0.2], [-0.2, 0.1]]
    result = deformer.solve(targets)
    # interpolating methods meet the targets to rounding (measured ≤ 6.7e-16·diameter, vhm)
    assert result.residual <= 1e-9 * CAGE.diameter
    assert np.abs(result.map(POINTS) - targets).max() <= 1e-9 * CAGE.diameter
    assert result.seconds > 0 and result.iterations >= 1


def test_a_translation_of_the_targets_translates_the_shape(deformer):
    result = deformer.solve(POINTS + SHIFT)
    # translation reproduced to rounding or solver tolerance (measured ≤ 1.8e-12·diameter, vhm)
    assert np.abs(result.map(SAMPLES) - (SAMPLES + SHIFT)).max() < 1e-8 * CAGE.diameter


def test_a_warm_start_reaches_the_cold_solution(deformer):
    targets = POINTS + [[0.0, 0.0], [0.2, 0.1], [0.0, 0.0]]
    cold = deformer.solve(targets)
    warm = deformer.solve(targets, warm_start=deformer.solve(POINTS + [[0, 0], [0.1, 0.05], [0, 0]]))
    # iterative methods stop at their own step tolerance (ARAP: 1e-7 of the diameter per step,
    # about 15x that from the optimum, measured in tests/test_p2p_baselines.py)
    assert np.abs(warm.map(SAMPLES) - cold.map(SAMPLES)).max() < 1e-4 * CAGE.diameter


def test_interface_errors_name_the_argument(deformer):
    with pytest.raises(ValueError, match=r"targets must have shape \(3, 2\)"):
        deformer.solve(POINTS[:2])
    with pytest.raises(TypeError, match="warm_start must be a P2PResult"):
        deformer.solve(POINTS, warm_start="previous")
    with pytest.raises(ValueError, match="control_points must lie strictly inside the cage"):
        type(deformer)(CAGE, [[1.5, 1.5]])


def test_map_gives_nan_rows_outside_the_shape_on_request(deformer):
    result = deformer.solve(POINTS + [[0.0, 0.0], [0.25, 0.2], [-0.2, 0.1]])
    mixed = np.vstack([SAMPLES[:3], [[1.5, 1.5], [3.0, -1.0]], SAMPLES[3:5]])
    out = result.map(mixed, outside="nan")
    assert out.shape == (7, 2)
    assert np.isnan(out[3:5]).all()
    np.testing.assert_array_equal(out[[0, 1, 2, 5, 6]], result.map(mixed[[0, 1, 2, 5, 6]]))
    assert np.isnan(result.map([[1.5, 1.5]], outside="nan")).all()
    with pytest.raises(ValueError, match="outside must be one of 'nan', 'raise'"):
        result.map(SAMPLES, outside="clip")


def test_an_outside_point_error_suggests_what_map_accepts(deformer):
    result = deformer.solve(POINTS)
    points = [[0.5, 0.5], [1.5, 1.5]]
    if deformer.name in ("mls_rigid", "mls_similarity"):
        assert np.isfinite(result.map(points)).all()  # closed form, defined outside the shape
        return
    # vhm's message comes from cauchy_coordinates, which takes no outside= argument
    advice = "Cauchy coordinates are evaluated inside" if deformer.name == "vhm" else "outside='nan'"
    with pytest.raises(ValueError, match=r"\[1\.5, 1\.5\].*" + advice):
        result.map(points)
    assert np.isnan(result.map(points, outside="nan")[1]).all()


def test_params_are_the_values_used(deformer):
    """``params`` holds every option's resolved value (no None placeholder), ``repr`` shows them,
    and giving them back builds a deformer with the same params and the same map."""
    assert None not in deformer.params.values(), deformer.params
    for key, value in deformer.params.items():
        assert f"{key}={value!r}" in repr(deformer)
    again = p2p.make(deformer.name, CAGE, POINTS, **deformer.params)
    assert again.params == deformer.params
    targets = POINTS + [[0.0, 0.0], [0.1, 0.05], [0.0, 0.0]]
    np.testing.assert_array_equal(again.solve(targets).map(SAMPLES), deformer.solve(targets).map(SAMPLES))
