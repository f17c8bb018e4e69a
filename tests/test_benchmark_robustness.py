"""The p2p-robustness mode of coords.compare.benchmark: its random drags, a tiny run on the bar, and
its option checks (no timed checks)."""

from __future__ import annotations

import re

import numpy as np
import pytest

import cli_checks
from coords.compare import benchmark
from coords.shapes import packaged


@pytest.mark.parametrize("shape", benchmark.ROBUST_SHAPES)
def test_random_drags_follow_the_protocol(shape):
    cage = packaged.load(shape)
    rng = np.random.default_rng(5)
    sizes = set()
    for _ in range(15):
        points, targets = benchmark.random_drag(cage, rng)
        b = len(points)
        sizes.add(b)
        assert benchmark.ROBUST_POINTS[0] <= b <= benchmark.ROBUST_POINTS[1]
        assert (cage.boundary_distance(points) > 0.02 * cage.diameter).all()
        assert cage.contains(points, boundary=False).all()
        gaps = np.hypot(*(points[:, None] - points[None]).transpose(2, 0, 1))[np.triu_indices(b, 1)]
        assert (gaps > 0.02 * cage.diameter).all()
        moves = np.hypot(*(targets - points).T) / cage.diameter
        moved = moves > 0
        assert moved.any()
        lo, hi = benchmark.ROBUST_MOVES
        assert ((moves[moved] >= lo) & (moves[moved] <= hi)).all()
    assert len(sizes) > 3  # the count of control points varies
    again = benchmark.random_drag(cage, np.random.default_rng(5))
    first = benchmark.random_drag(cage, np.random.default_rng(5))
    assert all(np.array_equal(a, b) for a, b in zip(again, first))  # seeded


@pytest.fixture(scope="module")
def tiny():
    return benchmark.run_robustness(drags=1, seed=1, shapes_=("bar",))


def test_robustness_run_reports_fractions_per_method(tiny):
    assert tiny["drags"] == 1 and tiny["frames"] == benchmark.ROBUST_FRAMES and tiny["seed"] == 1
    assert list(tiny["shapes"]) == ["bar"]
    per = tiny["shapes"]["bar"]
    assert list(per) == list(benchmark.ROBUST_METHODS)
    for method, v in per.items():
        assert 0 <= v["not_converged"] <= 1 and 0 <= v["inverted_frames"] <= 1, method
        assert v["failed"] in (0, 1) and v["seconds"] > 0 and v["step_ms"] > 0
        assert 0 <= v["inverted_triangles"] <= 1 or (v["failed"] == 1 and np.isnan(v["inverted_triangles"]))
    # ours (both rows): the map's own folds at random points; not measured for the others
    for method in ("thickness", "thickness[inj]"):
        assert 0 <= per[method]["folded_points"] <= per[method]["folded_frames"] <= 1, method
    assert np.isnan(per["asap"]["folded_points"]) and np.isnan(per["mls_rigid"]["folded_frames"])
    # ours with injective=True is a row of its own, timed per step like the others
    assert "thickness[inj]" in per and benchmark.ROBUST_VARIANTS["thickness[inj]"] == ("thickness", {"injective": True})
    # MLS and ASAP are closed-form: they never raise NotConverged
    for method in ("mls_rigid", "mls_similarity", "asap"):
        assert per[method]["not_converged"] == 0


def test_robustness_command_line_prints_the_table(tiny, capsys, monkeypatch):
    calls = []

    def run_robustness(drags, seed, shapes_, methods):  # the tiny run, not a second one
        calls.append((drags, seed, shapes_, methods))
        return tiny

    monkeypatch.setattr(benchmark, "run_robustness", run_robustness)
    assert benchmark.main(["p2p-robustness", "--drags", "1", "--seed", "1"]) == 0
    assert calls == [(1, 1, benchmark.ROBUST_SHAPES, benchmark.ROBUST_METHODS)]
    # a subset, in the protocol's order whatever order it is given in
    assert benchmark.main(["p2p-robustness", "--drags", "1", "--shapes", "snake,bar",
                           "--methods", "asap,thickness"]) == 0
    assert calls[-1] == (1, 0, ("bar", "snake"), ("asap", "thickness"))
    out = capsys.readouterr().out
    assert "p2p robustness: 1 random drags x 10 warm-started frames per shape (seed 1)" in out
    for method in benchmark.ROBUST_METHODS:
        assert f"bar      {method}" in out, method
    assert "ms/step" in out and "thickness[inj]: thickness with injective=True" in out


def test_robustness_errors(capsys):
    cli_checks.usage_and_error_line(capsys, benchmark.main, ["p2p-robustness", "--drags", "0"],
                                    "python -m compare.benchmark", "--drags must be >= 1, got 0")
    with pytest.raises(ValueError, match=r"shapes_ must be among \('bar', 'giraffe', 'snake'\), got \['cat'\]"):
        benchmark.run_robustness(1, shapes_=("cat",))
    with pytest.raises(ValueError, match="drags must be >= 1, got 0"):
        benchmark.run_robustness(0)
    with pytest.raises(ValueError, match=r"methods must be a non-empty subset of \('thickness', "
                                         r"'thickness\[inj\]', 'mls_rigid', 'mls_similarity', 'asap'\), got \['arap'\]"):
        benchmark.run_robustness(1, methods=("arap",))
    with pytest.raises(ValueError, match=r"methods must be a non-empty subset of .*, got \[\]"):
        benchmark.run_robustness(1, methods=())
    for option, value in (("--shapes", "bar,cat"), ("--methods", "arap"), ("--methods", ",")):
        known = {"--shapes": benchmark.ROBUST_SHAPES, "--methods": benchmark.ROBUST_METHODS}[option]
        cli_checks.usage_and_error_line(
            capsys, benchmark.main, ["p2p-robustness", option, value], "python -m compare.benchmark",
            re.escape(f"{option} must be a comma-separated list among {','.join(known)}, got {value!r}"))


def test_one_shape_or_method_reproduces_its_rows(tiny):
    """The drags of a shape do not depend on the other shapes or on the methods: the bar's
    thickness row of a run of that method alone is the tiny run's row (the counts; times vary)."""
    alone = benchmark.run_robustness(drags=1, seed=1, shapes_=("bar",), methods=("mls_rigid",))
    assert list(alone["shapes"]["bar"]) == ["mls_rigid"]
    a, b = alone["shapes"]["bar"]["mls_rigid"], tiny["shapes"]["bar"]["mls_rigid"]
    for key in ("not_converged", "failed", "inverted_frames", "inverted_triangles"):
        assert a[key] == b[key], key
