"""The p2p mode of coords.compare.benchmark on a reduced setting: structure and output, no timed checks."""

from __future__ import annotations

import math
import time

import pytest

import cli_checks
from coords import _progress
from coords.compare import benchmark


def _positive_finite(value) -> bool:
    return isinstance(value, float) and math.isfinite(value) and value > 0


@pytest.fixture(scope="module")
def reduced():
    """One reduced run: the drag in 3 steps (``python -m compare.benchmark p2p --steps 3``,
    whose large steps once ended in NotConverged), a ~400-vertex ARAP mesh; the thickness
    build on the giraffe dominates, so the tests share it."""
    return benchmark.run_p2p(steps=3, arap_vertices=400)


@pytest.mark.slow
def test_p2p_benchmark_returns_positive_finite_times(reduced):
    r = reduced
    assert r["steps"] == 3 and r["timed_steps"] == 3 and r["cage_vertices"] == 101 and r["unknowns"] == 202
    assert r["control_points"] == 6
    assert r["sample_points"] == r["arap_mesh_vertices"] > 100
    t = r["thickness"]
    for key in ("build", "solve", "solve_p95", "cpu", "map"):
        assert _positive_finite(t[key]), key
    assert t["solve"] <= t["solve_p95"]
    assert t["iterations"] >= 1
    assert isinstance(t["edge_guard_steps"], int)
    assert 0 <= t["edge_guard_steps"] <= r["timed_steps"]
    ref = r["arap_reference"]
    assert _positive_finite(ref["prefactor"]) and ref["iterations"] >= 81
    assert ref["step"] <= benchmark.REFERENCE_STEP
    names = [f"k={k}" for k in benchmark.ARAP_ITERATIONS] + [f"accuracy={a:g}" for a in benchmark.ARAP_ACCURACIES]
    assert list(r["arap"]) == names
    for name, row in r["arap"].items():
        for key in ("solve", "solve_p95", "ratio", "cpu", "cpu_ratio"):
            assert _positive_finite(row[key]), (name, key)
        # the ratio is computed as this quotient: rounding only; default rel 1e-6
        assert row["ratio"] == pytest.approx(row["solve"] / t["solve"])
        assert row["cpu_ratio"] == pytest.approx(row["cpu"] / t["cpu"])
        assert 0 < row["distance"] <= row["distance_p95"] <= row["distance_max"], name
    for k in benchmark.ARAP_ITERATIONS:
        assert r["arap"][f"k={k}"]["iterations"] == k
    # more iterations per frame: closer to the converged solve (ARAP descends its energy)
    distances = [r["arap"][f"k={k}"]["distance_max"] for k in benchmark.ARAP_ITERATIONS]
    assert distances == sorted(distances, reverse=True)
    for a in benchmark.ARAP_ACCURACIES:  # matched: within the accuracy at every frame
        row = r["arap"][f"accuracy={a:g}"]
        assert row["distance_max"] <= a and row["iterations"] >= 1
    for name in ("mls_rigid", "mls_similarity"):
        assert _positive_finite(r[name]["build"]) and _positive_finite(r[name]["solve_and_map"])
    assert r["ours_within_target"] == (t["solve"] <= benchmark.P2P_TARGET_SECONDS)
    matched = r["arap"][f"accuracy={benchmark.ARAP_ACCURACIES[0]:g}"]["solve"]
    assert r["ours_not_slower_than_matched_arap"] == (t["solve"] <= matched)


@pytest.mark.slow
def test_p2p_benchmark_command_line_prints_the_table(reduced, capsys, monkeypatch):
    calls = []

    def run_p2p(steps, arap_vertices, first):  # the reduced run, not a second one
        calls.append((steps, arap_vertices, first))
        return {**reduced, "steps": 20}  # as if its 3 steps were the first 3 of 20

    monkeypatch.setattr(benchmark, "run_p2p", run_p2p)
    benchmark.main(["p2p", "--first", "3", "--arap-vertices", "400"])
    assert calls == [(20, 400, 3)]
    out = capsys.readouterr().out
    assert "p2p drag giraffe/fig7: 20 warm-started steps (the first 3 timed)" in out
    for row in ("ours: thickness (biharmonic_bem)", "libigl ARAP", "prefactored once",
                "1 per frame", "3 per frame", "10 per frame", "100 per frame",
                "matched 0.01", "matched 0.001",
                "mls_rigid solve + map samples", "mls_similarity solve + map samples"):
        assert row in out, row
    assert "<= 10 ms:" in out and "<= ARAP at matched accuracy 0.01" in out and "CPU ARAP/ours" in out
    guard = reduced["thickness"]["edge_guard_steps"]
    assert f"edge guard active in {guard} of 3 steps" in out
    # every step timed: no "(the first ...)"
    monkeypatch.setattr(benchmark, "run_p2p", lambda steps, arap_vertices, first: reduced)
    benchmark.main(["p2p", "--steps", "3", "--arap-vertices", "400"])
    assert "p2p drag giraffe/fig7: 3 warm-started steps, 101 cage vertices" in capsys.readouterr().out


def test_benchmark_help_documents_every_mode(capsys):
    with pytest.raises(SystemExit) as exit_info:
        benchmark.main(["--help"])
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    for option in ("--grid", "--vertices", "--repeat", "--formulation", "--frames", "--recompute",
                   "--steps", "--arap-vertices", "--first", "bem", "frame", "p2p", "lightning"):
        assert option in text


@pytest.mark.parametrize("argv, message", [
    (["p2p", "--steps", "0"], "--steps must be >= 1, got 0"),
    (["p2p", "--arap-vertices", "5"], "--arap-vertices must be >= 10, got 5"),
    (["p2p", "--steps", "4", "--first", "5"], r"--first must be in 1\.\.--steps \(4\), got 5"),
])
def test_p2p_option_mistakes_are_one_error_line(capsys, argv, message):
    """Refused before any timing: exit status 2, and the usage plus one ``error:`` line."""
    cli_checks.usage_and_error_line(capsys, benchmark.main, argv, "python -m compare.benchmark", message)


class _Stop(Exception):
    """Ends the command after the stand-in run (nothing is timed)."""


def test_p2p_warns_before_its_slow_set_up_and_reports_progress(capsys, monkeypatch):
    """``p2p`` prints one warning line on stderr (why it takes minutes) before the run starts,
    then a progress line every :data:`coords._progress.EVERY` seconds while it runs (30 s;
    0.05 s here, with a stand-in run of 0.3 s); stdout stays for the table."""
    seen = []

    def run_p2p(steps, arap_vertices, first):
        seen.append(capsys.readouterr().err)  # what was printed before the run started
        time.sleep(0.3)
        raise _Stop

    monkeypatch.setattr(_progress, "EVERY", 0.05)
    monkeypatch.setattr(benchmark, "run_p2p", run_p2p)
    with pytest.raises(_Stop):
        benchmark.main(["p2p", "--first", "1"])
    assert seen == ["python -m compare.benchmark: warning: this takes minutes: building the thickness "
                    "deformer on the giraffe (a biharmonic_bem set-up over its 101 edges) and the truly "
                    "converged libigl ARAP solve of every frame (over a thousand local/global iterations "
                    "each); a progress line follows every 0.05 s\n"]
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) >= 2 and captured.out == ""
    assert all(line.startswith("python -m compare.benchmark p2p: still running, ") for line in lines), lines
