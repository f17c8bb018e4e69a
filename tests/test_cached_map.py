"""The cached cage map (coords.deform.CachedCageMap) against the uncached cage_map, and the
frame mode of coords.compare.benchmark on a reduced setting (structure and output, no timed checks)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import cli_checks
import coords
from coords.compare import benchmark
from coords import deform, shapes
from coords.deform import CachedCageMap, cage_map, orthogonal_derivatives, similarity_derivatives
from conftest import interior_points


def random_targets(cage, count, seed):
    """Seeded random target cages: an affine image of the cage plus vertex noise of 5% of its
    diameter (not affine, so that the map depends on the scheme)."""
    rng = np.random.default_rng(seed)
    return [cage.vertices @ rng.normal(np.eye(2), 0.3).T + rng.normal(size=2)
            + rng.normal(scale=0.05 * cage.diameter, size=cage.vertices.shape) for _ in range(count)]


@pytest.fixture(scope="module")
def star():
    cage = coords.Cage(shapes.star())
    return cage, coords.make("biharmonic_bem", cage), coords.make("mean_value", cage)


@pytest.mark.parametrize("name", ["biharmonic_bem", "mean_value"])
@pytest.mark.parametrize("derivatives", [0, 1])
def test_cached_frame_equals_cage_map_on_random_targets(star, name, derivatives):
    """To rounding (the sums run in another order); 9000 points: the frame runs in two chunks
    on threads where there are two."""
    cage, bem, mvc = star
    scheme = bem if name == "biharmonic_bem" else mvc
    pts = interior_points(cage, 9000, seed=1)
    rule = orthogonal_derivatives if scheme.hermite else None
    cache = CachedCageMap(scheme, pts, derivatives=derivatives, derivative_rule=rule)
    res = scheme(pts, derivatives=derivatives)
    for target in random_targets(cage, 3, seed=2):
        d = orthogonal_derivatives(cage, target) if scheme.hermite else None
        want = cage_map(scheme, pts, target, d, derivatives=derivatives)
        got = cache.frame(target)
        scale = np.abs(res.alpha) @ np.abs(target).max(axis=1)  # a bound on the terms' size
        if d is not None:
            scale = scale + np.abs(res.beta) @ np.abs(d).max(axis=1)
        # rounding relative to the size of the summed terms (measured 37% of this bound)
        assert np.all(np.abs(got.image - want.image).max(axis=1) <= 1e-14 * scale)
        assert np.array_equal(got.target, want.target) and np.array_equal(got.d, want.d)
        if derivatives:
            assert got.jacobian.shape == want.jacobian.shape == (len(pts), 2, 2)
            size = 1.0 + np.abs(want.jacobian).max()
            # Jacobian sums in another order: rounding (measured 2.9e-15·size)
            assert np.abs(got.jacobian - want.jacobian).max() <= 1e-12 * size
        else:
            assert got.jacobian is None
    if scheme.hermite:  # an explicit d overrides the rule
        target = random_targets(cage, 1, seed=3)[0]
        d = similarity_derivatives(cage, target)
        want = cage_map(scheme, pts, target, d, derivatives=0).image
        # the same sums in another order: rounding (measured 1.1e-13·diameter)
        assert np.abs(cache.frame(target, d).image - want).max() <= 1e-13 * cage.diameter


def test_float32_storage_costs_only_the_rounding_of_the_coordinates(star):
    """The products accumulate in float64: per point the error is at most the float32 rounding
    of every stored coordinate times its datum, 2^-24 Σ_j (|α_j| |f_j| + |β_j| |d_j|)."""
    cage, bem, _ = star
    pts = interior_points(cage, 2000, seed=4)
    exact = CachedCageMap(bem, pts, derivative_rule=orthogonal_derivatives)
    single = CachedCageMap(bem, pts, derivative_rule=orthogonal_derivatives, dtype="float32")
    res = bem(pts)
    assert single.nbytes * 2 == exact.nbytes == len(pts) * 2 * cage.m * 8
    for target in random_targets(cage, 3, seed=5):
        d = orthogonal_derivatives(cage, target)
        bound = 2.0**-24 * (np.abs(res.alpha) @ np.abs(target) + np.abs(res.beta) @ np.abs(d))
        error = np.abs(single.frame(target).image - exact.frame(target).image)
        assert np.all(error <= 1.01 * bound + 1e-15 * cage.diameter)
        assert error.max() > 0  # it is float32 storage


def test_chunked_build_and_outside_rows(star, monkeypatch):
    """A build in many small chunks stores the same coordinates; outside="nan" gives NaN rows
    exactly where cage_map does, and the same map elsewhere; memory is the stated size."""
    cage, bem, _ = star
    rng = np.random.default_rng(6)
    lo, hi = cage.vertices.min(axis=0), cage.vertices.max(axis=0)
    pts = rng.uniform(lo, hi, size=(600, 2))
    pts = pts[cage.boundary_distance(pts) > 1e-3]
    target = random_targets(cage, 1, seed=7)[0]
    d = orthogonal_derivatives(cage, target)
    whole = CachedCageMap(bem, pts, derivatives=1, outside="nan")
    monkeypatch.setattr(deform, "BUILD_CHUNK_BYTES", 8 * 2 * cage.m * 3 * 70)  # 70 rows a chunk
    chunked = CachedCageMap(bem, pts, derivatives=1, outside="nan")
    assert whole.nbytes == chunked.nbytes == 3 * len(pts) * 2 * cage.m * 8
    a, b = whole.frame(target, d), chunked.frame(target, d)
    # the same per-point arithmetic; only BLAS blocking may differ with the number of rows
    assert np.array_equal(np.isnan(a.image), np.isnan(b.image))
    # measured 6.8e-14·diameter (image) and 2.3e-13 (Jacobian)
    assert np.nanmax(np.abs(a.image - b.image)) <= 1e-13 * cage.diameter
    assert np.nanmax(np.abs(a.jacobian - b.jacobian)) <= 1e-12 * (1 + np.nanmax(np.abs(a.jacobian)))
    want = cage_map(bem, pts, target, d, derivatives=1, outside="nan")
    assert np.array_equal(np.isnan(a.image), np.isnan(want.image))
    assert np.array_equal(np.isnan(a.jacobian), np.isnan(want.jacobian))
    inside = ~np.isnan(want.image[:, 0])
    assert 0 < inside.sum() < len(pts)
    # cached vs recomputed map: rounding (measured 3.1e-14·diameter)
    assert np.abs(a.image[inside] - want.image[inside]).max() <= 1e-13 * cage.diameter
    with pytest.raises(ValueError, match="lie outside the cage.*pass outside='nan'"):
        CachedCageMap(bem, pts)


def test_cached_map_errors(star):
    cage, bem, mvc = star
    pts = interior_points(cage, 20)
    with pytest.raises(TypeError, match=r"scheme must be a coords\.Scheme"):
        CachedCageMap("biharmonic_bem", pts)
    with pytest.raises(ValueError, match="derivatives must be <= 1, got 2"):
        CachedCageMap(bem, pts, derivatives=2)
    with pytest.raises(ValueError, match="dtype must be one of 'float32', 'float64'; got 'float16'"):
        CachedCageMap(bem, pts, dtype="float16")
    with pytest.raises(ValueError, match="outside must be one of"):
        CachedCageMap(bem, pts, outside="clip")
    with pytest.raises(TypeError, match=r"derivative_rule must be callable as derivative_rule\(cage, "
                                        r"target\) -> d.*got str"):
        CachedCageMap(bem, pts, derivative_rule="orthogonal")
    with pytest.raises(ValueError, match="derivative_rule was given, but scheme 'mean_value' has no β"):
        CachedCageMap(mvc, pts, derivative_rule=orthogonal_derivatives)
    with pytest.raises(ValueError, match=r"points must have shape \(N, 2\)"):
        CachedCageMap(bem, np.zeros((3, 3)))
    plain, cached = CachedCageMap(bem, pts), CachedCageMap(mvc, pts)
    with pytest.raises(ValueError, match="has β coordinates: pass d.*or build the cache with a "
                                         "derivative_rule"):
        plain.frame(cage.vertices)
    with pytest.raises(ValueError, match="d was given, but scheme 'mean_value' has no β"):
        cached.frame(cage.vertices, cage.normals)
    with pytest.raises(ValueError, match=rf"target must have shape \({cage.m}, 2\)"):
        cached.frame(cage.vertices[:-1])
    with pytest.raises(ValueError, match=rf"d must have shape \({cage.m}, 2\)"):
        plain.frame(cage.vertices, cage.normals[:-1])
    bad = cage.normals.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match=r"d must be finite \(it contains NaN or inf\)"):
        plain.frame(cage.vertices, bad)
    with pytest.raises(ValueError, match=r"d must be finite \(it contains NaN or inf\)"):
        cage_map(bem, pts, cage.vertices, bad)
    assert "CachedCageMap(scheme='biharmonic_bem', N=20" in repr(plain)


# ---------------------------------------------------------------- the frame benchmark
def _positive_finite(value) -> bool:
    return isinstance(value, float) and math.isfinite(value) and value > 0


@pytest.fixture(scope="module")
def reduced_frame():
    """A 40 x 40 grid over a 20-vertex flower, 3 frames."""
    return benchmark.run_frame(grid=40, vertices=20, frames=3, recompute=2)


def test_frame_benchmark_returns_positive_finite_times(reduced_frame):
    r = reduced_frame
    assert r["vertices"] == 20 and r["frames"] == 3 and r["recompute"] == 2 and r["points"] > 100
    for key in ("bem_float64", "bem_float32", "mvc_float64", "mvc_float32"):
        assert _positive_finite(r[key]["build"]) and _positive_finite(r[key]["frame"]), key
        # fps is computed as 1/frame: rounding only (measured 0); default rel 1e-6
        assert r[key]["fps"] == pytest.approx(1 / r[key]["frame"])
    columns = {"bem": 40, "mvc": 20}
    for key, k in columns.items():
        assert r[f"{key}_float64"]["nbytes"] == r["points"] * k * 8
        assert r[f"{key}_float32"]["nbytes"] == r["points"] * k * 4
        assert _positive_finite(r[f"{key}_recompute"]["frame"])
        assert 0 < r["float32_error"][key] < 1e-6  # float32 rounding of O(1) coordinates
        # the same map evaluated twice: rounding (measured 2.6e-16)
        assert r["cached_vs_recomputed"][key] < 1e-13
    assert r["ours_within_target"] == (r["bem_float64"]["fps"] >= benchmark.FRAME_TARGET_FPS)


def test_frame_benchmark_command_line_prints_the_table(reduced_frame, capsys, monkeypatch):
    calls = []

    def run_frame(grid, vertices, frames, recompute):  # the reduced run, not a second one
        calls.append((grid, vertices, frames, recompute))
        return reduced_frame

    monkeypatch.setattr(benchmark, "run_frame", run_frame)
    assert benchmark.main(["frame", "--grid", "40", "--vertices", "20", "--frames", "3",
                           "--recompute", "2"]) == 0
    assert calls == [(40, 20, 3, 2)]
    out = capsys.readouterr().out
    assert f"deformation frames: {reduced_frame['points']} interior points" in out
    for row in ("biharmonic_bem cached float64 (ours)", "biharmonic_bem cached float32",
                "mean_value cached float64 (ceiling)", "mean_value cached float32",
                "biharmonic_bem recomputed (cage_map)", "mean_value recomputed (cage_map)",
                "float32 storage: largest image change / diameter", ">= 100 fps:"):
        assert row in out, row


@pytest.mark.parametrize("argv, message", [
    (["frame", "--frames", "0"], "--frames must be >= 1, got 0"),
    (["frame", "--recompute", "0"], "--recompute must be >= 1, got 0"),
    (["frame", "--vertices", "2"], "--vertices must be >= 3, got 2"),
    (["frame", "--grid", "2"], "--grid: a 2x2 grid has no point inside the cage; use a larger grid"),
])
def test_frame_option_mistakes_are_one_error_line(capsys, argv, message):
    """Refused before any timing: exit status 2, and the usage plus one ``error:`` line."""
    cli_checks.usage_and_error_line(capsys, benchmark.main, argv, "python -m compare.benchmark", message)
