"""Every experiment runs in quick mode; each claim's verdict and value must match the committed result."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

import cli_checks
import coords
from coords import _progress
from coords.experiments import EXPERIMENTS, load
from coords.experiments.__main__ import QUICK_OUT, main
from coords.experiments._common import CATEGORIES, category_counts, explain, module_whys

COMMITTED = Path(__file__).resolve().parent.parent / "paper_figs"


#: Values at or below this are rounding (the exact promises: partition of unity, Lagrange,
#: identity, ...): both runs must stay there; their relative difference means nothing.
ROUNDING = 1e-9

#: How far a quick-mode claim value may be from the committed full-run value, relative to
#: max(|committed value|, |threshold|) (a difference small against the threshold cannot change
#: how the claim reads), by what quick mode changes.  Measured relative differences in brackets
#: (all experiments in quick mode with one BLAS thread against paper_figs/, 2026-12-15).
SAME_INPUTS = 1e-6      # the claims' inputs are the same in quick mode; only rounding may differ
REGION_SAMPLE = 1 / np.sqrt(1500)  # areas from 1500 instead of 6000 uniform samples: the
#                         Monte-Carlo error of an area fraction is ~1/sqrt(samples)
COARSER_SAMPLE = 0.25   # a max or mean over a sample 2.5-8x sparser (points per edge, centre
#                         line, render mesh, interior points): it misses part of the peak
FEWER_CASES = 0.5       # a fraction or median over a few cases (polygons, function/cage
#                         pairs) of which quick mode computes fewer or on fewer samples
QUICK_TOLERANCE = {
    "alpha_positivity": FEWER_CASES,        # 6 polygons of at most 12 vertices (quick 0.79 vs 0.83)
    "bar_bending": COARSER_SAMPLE,          # centre line of 60 instead of 200 points (0.012)
    "bar_three_points": SAME_INPUTS,        # claims read at the control points (2.2e-7)
    "biharmonic_fields": SAME_INPUTS,       # rounding-level claims only
    "fem_vs_bem": FEWER_CASES,              # 300 instead of 2000 samples per case (0.2: one case of 5)
    "giraffe_arap_asap": REGION_SAMPLE,     # (7.8e-3)
    "giraffe_vhm": REGION_SAMPLE,           # (2.5e-3)
    "hermite_properties": SAME_INPUTS,      # claims read at the finest level, computed in both (0)
    "l_split_seam": COARSER_SAMPLE,         # seam of 30 instead of 80 points; the fractions use the
    #                                         same measurement sample in both modes (0.047)
    "pants_deformation": COARSER_SAMPLE,    # 8 instead of 24 points per edge (0.015)
    "scheme_report": COARSER_SAMPLE,        # 500 instead of 4000 interior points (0.063);
    #                                         lightning fits of at most 1500 columns
    "snake_bbw": REGION_SAMPLE,             # (3.7e-3)
    "square_self_maps": COARSER_SAMPLE,     # render mesh 40 instead of 120 (0.037)
    "square_to_diamond": SAME_INPUTS,       # quick mode is the full run (0)
    "star_complex": COARSER_SAMPLE,         # 8 instead of 24 points per edge (0.125)
}


def claim_value_mismatches(name, quick_claims, committed_claims) -> list:
    """The claims whose quick value or threshold (some thresholds are measured too, e.g. from
    a baseline method) is farther from the committed one than QUICK_TOLERANCE allows."""
    out = []
    for q, c in zip(quick_claims, committed_claims):
        allowed = QUICK_TOLERANCE[name] * max(abs(c["value"]), abs(c["threshold"]))
        for key in ("value", "threshold"):
            if abs(c[key]) <= ROUNDING and abs(q[key]) <= ROUNDING:
                continue
            if abs(q[key] - c[key]) > allowed:
                out.append((c["claim"], key, q[key], c[key], allowed))
    return out


def test_every_experiment_has_a_quick_tolerance():
    assert sorted(QUICK_TOLERANCE) == sorted(EXPERIMENTS), (
        "give every experiment a row in QUICK_TOLERANCE saying what its quick mode changes")


#: Experiments whose quick run took over 25 s in a 2-worker run on a shared 2-core machine
#: (`pytest -n 2 --durations=40`); marked slow so that ``-m "not slow"`` stays short
HEAVY_QUICK_RUNS = {"scheme_report", "giraffe_arap_asap", "hermite_properties", "giraffe_vhm",
                    "fem_vs_bem", "square_to_diamond", "alpha_positivity", "bar_three_points"}


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in HEAVY_QUICK_RUNS
                                  else n for n in sorted(EXPERIMENTS)])
def test_experiment_quick_mode_matches_committed_claims(name, tmp_path):
    """Quick mode reproduces the committed claims: the same claims in the same order, the same
    verdicts, and values and thresholds within the tolerance of what quick mode changes
    (QUICK_TOLERANCE)."""
    # single-threaded BLAS: the consistent BEM's dense solves are several times slower with two
    # BLAS threads on a loaded 2-core machine, and the results differ only by rounding
    with threadpool_limits(limits=1, user_api="blas"):
        result = load(name).run(tmp_path, quick=True)
    assert (tmp_path / f"{name}.json").exists() and (tmp_path / f"{name}.png").exists()
    written = json.loads((tmp_path / f"{name}.json").read_text())
    assert written["versions"]["numpy"] and "parameters" in written
    committed = json.loads((COMMITTED / f"{name}.json").read_text())
    for c in result["claims"]:
        assert set(c) >= {"claim", "metric", "value", "threshold", "holds"}
    assert [c["claim"] for c in result["claims"]] == [c["claim"] for c in committed["claims"]]
    assert [c["holds"] for c in result["claims"]] == [c["holds"] for c in committed["claims"]]
    mismatches = claim_value_mismatches(name, result["claims"], committed["claims"])
    assert not mismatches, mismatches


def test_command_line(tmp_path, capsys):
    assert main(["--list"]) == 0
    listed = capsys.readouterr().out
    assert "biharmonic_bem" in listed
    assert "studies:     bem_accuracy, bem_lightning, igl_biharmonic_flags, lightning_agreement, " in listed
    assert main(["biharmonic_fields", "--quick", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    written = json.loads((tmp_path / "biharmonic_fields.json").read_text())["claims"]
    held = sum(c["holds"] for c in written)
    assert f"biharmonic_fields: {held}/{len(written)} claims hold" in out
    one_error_line(capsys, ["no_such_experiment"], r"unknown experiment\(s\) no_such_experiment; available: ")


def test_a_long_experiment_prints_progress_lines(tmp_path, capsys, monkeypatch):
    """While an experiment runs, ``[i/n] NAME: still running, T s`` every
    :data:`coords._progress.EVERY` seconds (30 s; 0.05 s here, with a stand-in run of 0.3 s),
    between its start and end lines."""
    def run(out, quick=False):
        time.sleep(0.3)
        return {"claims": []}

    monkeypatch.setattr(_progress, "EVERY", 0.05)
    monkeypatch.setattr(load("bar_bending"), "run", run)
    assert main(["bar_bending", "--quick", "--out", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "[1/1] bar_bending ..."
    assert lines[-1].startswith("[1/1] bar_bending: 0/0 claims hold, ")
    assert len(lines) >= 4
    assert all(line.startswith("[1/1] bar_bending: still running, ") for line in lines[1:-1]), lines


def test_table_has_one_row_per_committed_claim(capsys):
    """python -m experiments --table: a Markdown header, then one row per claim of the committed
    JSONs, in experiment order, with the claim's metric, value, threshold and verdict."""
    assert main(["--table"]) == 0
    lines, summary = claims_and_summary(capsys.readouterr().out)
    assert lines[0] == "| experiment | claim | metric | value | threshold | holds |"
    assert lines[1] == "|---|---|---|---|---|---|"
    expected = []
    for name in sorted(EXPERIMENTS):
        path = COMMITTED / f"{name}.json"
        if path.exists():
            expected += [(name, c) for c in json.loads(path.read_text())["claims"]]
    assert len(expected) > len(EXPERIMENTS)
    assert len(lines) == 2 + len(expected)
    for line, (name, claim) in zip(lines[2:], expected):
        # split on the cell separators only: a claim's own pipes are escaped as \|
        cells = [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        assert cells == [name, claim["claim"], claim["metric"], f"{claim['value']:.3g}",
                         f"{claim['threshold']:.3g}", "yes" if claim["holds"] else "**no**"], line
    # then how many failing claims fall in each category, counted from the claims' own fields
    failing = [c for _, c in expected if not c["holds"]]
    assert summary[0] == f"| why a claim fails ({len(failing)} of {len(expected)} fail) | claims |"
    counts = {row.split("|")[1].strip(): int(row.split("|")[2]) for row in summary[2:]}
    assert list(counts) == list(CATEGORIES) + ["unexplained"]
    for category in CATEGORIES:
        assert counts[category] == sum(c.get("category") == category for c in failing)
    assert sum(counts.values()) == len(failing)
    # the names given select and order the experiments
    assert main(["--table", "square_self_maps", "bar_bending"]) == 0
    rows = claims_and_summary(capsys.readouterr().out)[0][2:]
    names = [r.split("|")[1].strip() for r in rows]
    assert names == sorted(names, key=["square_self_maps", "bar_bending"].index) and set(names) == {
        "square_self_maps", "bar_bending"}


def claims_and_summary(out: str):
    """The two Markdown tables ``--table`` prints, separated by a blank line: the claims'
    lines and the per-category counts' lines."""
    claims, _, summary = out.strip().partition("\n\n")
    return claims.splitlines(), summary.splitlines()


def test_every_failing_committed_claim_is_explained():
    """Issue 19: every committed claim that fails carries a category (one of CATEGORIES) and a
    non-empty why; every explanation an experiment declares (WHY) names one of its claims."""
    for name in sorted(EXPERIMENTS):
        committed = json.loads((COMMITTED / f"{name}.json").read_text())["claims"]
        for c in committed:
            if not c["holds"]:
                assert c.get("category") in CATEGORIES and c.get("why", "").strip(), (name, c["claim"])
        texts = {c["claim"] for c in committed}
        assert set(module_whys(name)) <= texts, (name, set(module_whys(name)) - texts)


def test_whys_lists_every_failing_claim_with_its_category_and_why(capsys, tmp_path):
    """python -m experiments --whys [NAME ...]: a section per experiment with failing claims, one
    line per failing claim, in the committed order."""
    assert main(["--whys", "bar_bending", "square_self_maps"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    committed = json.loads((COMMITTED / "bar_bending.json").read_text())["claims"]
    failing = [c for c in committed if not c["holds"]]
    assert out[0] == "### bar_bending" and out[1] == ""
    assert out[2:] == [f"- **{c['claim']}** ({c['category']}): {c['why']}" for c in failing]
    one_error_line(capsys, ["--whys", "bar_bending", "--out", str(tmp_path)],
                   r"--whys: no results of bar_bending in ")


def test_explain_checks_its_input():
    claims = [{"claim": "a", "holds": False}, {"claim": "b", "holds": True}]
    explain(claims, {"a": ("method", " found\n  here "), "b": ("setup", "holds: left alone")})
    assert claims[0]["category"] == "method" and claims[0]["why"] == "found here"
    assert "category" not in claims[1] and "why" not in claims[1]
    assert category_counts(claims + [{"claim": "c", "holds": False}]) == {
        "implementation": 0, "setup": 0, "metric": 0, "method": 1, "unexplained": 1}
    with pytest.raises(ValueError, match="whys: no claim 'z' among the claims"):
        explain(claims, {"z": ("method", "x")})
    with pytest.raises(ValueError, match="whys: category of 'a' must be one of implementation, "
                                         "setup, metric, method, got 'bug'"):
        explain(claims, {"a": ("bug", "x")})
    with pytest.raises(ValueError, match="whys: the why of 'a' is empty"):
        explain(claims, {"a": ("method", "  ")})


def test_explain_option_rewrites_only_the_explanations(tmp_path, capsys, monkeypatch):
    """python -m experiments --explain NAME: the committed result with the module's WHY attached
    (nothing else changes); refused without results."""
    name = "giraffe_arap_asap"
    (tmp_path / f"{name}.json").write_text((COMMITTED / f"{name}.json").read_text())
    before = json.loads((tmp_path / f"{name}.json").read_text())
    for c in before["claims"]:
        c.pop("category", None), c.pop("why", None)
    (tmp_path / f"{name}.json").write_text(json.dumps(before))
    assert main(["--explain", name, "--out", str(tmp_path)]) == 0
    assert f"{name}: {len(module_whys(name))} claims explained" in capsys.readouterr().out
    after = json.loads((tmp_path / f"{name}.json").read_text())
    assert after == json.loads((COMMITTED / f"{name}.json").read_text())
    one_error_line(capsys, ["--explain", "bar_bending", "--out", str(tmp_path)],
                   r"--explain: no results of bar_bending in ")
    # an explanation that names no claim of the results is refused, nothing written
    monkeypatch.setattr(load(name), "WHY", {"no such claim": ("method", "x")})
    one_error_line(capsys, ["--explain", name, "--out", str(tmp_path)],
                   r"--explain: giraffe_arap_asap: whys: no claim 'no such claim' among the claims$")
    assert json.loads((tmp_path / f"{name}.json").read_text()) == after


# Every committed claim is shown on the docs' results pages, which are generated from the JSON
# (tests/test_docs.py checks each page row for row); the README keeps only an excerpt of the
# scheme table, checked here.


def test_readme_scheme_table_rows_are_rows_of_the_committed_scheme_report():
    """The README's excerpt of the scheme table ("What we found") has the header of the
    committed paper_figs/scheme_report.md and only rows of it, unchanged."""
    table = [line for line in (COMMITTED / "scheme_report.md").read_text().splitlines()
             if line.startswith("|")]
    excerpt = readme_table(table[0])
    assert excerpt[:2] == table[:2] and len(excerpt) > 3
    assert set(excerpt[2:]) <= set(table[2:]), set(excerpt[2:]) - set(table[2:])


def readme_table(header: str) -> list:
    """The Markdown table of README.md that starts with the line ``header``: its lines."""
    readme = (COMMITTED.parent / "README.md").read_text().splitlines()
    assert header in readme, f"the README has no table headed {header!r}"
    start = readme.index(header)
    end = next((i for i in range(start, len(readme)) if not readme[i].startswith("|")), len(readme))
    return readme[start:end]


def test_benchmark_runs_on_a_small_grid():
    from coords.compare import benchmark

    for formulation in ("consistent", "paper"):
        r = benchmark.run(grid=40, vertices=20, repeat=1, formulation=formulation)
        assert r["points"] > 500 and r["formulation"] == formulation and r["sub_edges"] >= 20
        timings = [r[k] for k in ("igl_mvc", "mean_value", "biharmonic_bem_precompute",
                                  "biharmonic_bem_evaluate")]
        assert all(t > 0 for t in timings)
        assert r["ratio_bem_over_mvc"] == (timings[2] + timings[3]) / timings[0]
        assert r["ratio_mvc_over_mean_value"] == timings[0] / timings[1]
        cage = coords.Cage(coords.shapes.flower(20))
        assert r["points"] == len(benchmark.grid_points(cage, 40)) and r["vertices"] == 20


def test_benchmark_main_prints_the_run_it_made(capsys, monkeypatch):
    """python -m compare.benchmark (bem mode) on a small grid: one header line and the rows of
    the run it made, its timings and ratios (recorded by wrapping the real run); the paper's
    formulation has no far field, so no single-level line."""
    from coords.compare import benchmark

    real, made = benchmark.run, []

    def recording(*args):
        made.append((args, real(*args)))
        return made[-1][1]

    monkeypatch.setattr(benchmark, "run", recording)
    benchmark.main(["--grid", "40", "--vertices", "20", "--repeat", "1", "--formulation", "paper"])
    [(args, r)] = made
    assert args == (40, 20, 1, "paper") and r["biharmonic_bem_single_level"] is None
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 9
    assert lines[0].startswith(f"{r['points']} interior points of a 40x40 grid, 20-vertex cage, "
                               f"formulation 'paper' ({r['sub_edges']} sub-edges)")
    for line, key in zip(lines[1:5], ("igl_mvc", "mean_value", "biharmonic_bem_precompute",
                                      "biharmonic_bem_evaluate")):
        assert line.endswith(f"{r[key]:8.3f} s"), (line, key)
    assert f"evaluate / igl.mvc                    = {r['ratio_evaluate_over_mvc']:.2f}" in lines[5]
    assert f"/ igl.mvc = {r['ratio_bem_over_mvc']:.2f}" in lines[6]
    assert f"igl.mvc / mean_value                  = {r['ratio_mvc_over_mean_value']:.1f}" in lines[7]
    assert f"{r['biharmonic_bem_term_by_term']:8.3f} s; " in lines[8]
    assert lines[8].endswith(f"from the expanded values {r['expanded_vs_term_by_term']:.1e} "
                             f"(its own change under a one-ulp move {r['term_by_term_rounding']:.1e})")


def test_benchmark_main_with_random_cages(capsys):
    """--random-seeds adds the random cages' table after the flower's lines."""
    from coords.compare import benchmark

    benchmark.main(["--grid", "40", "--vertices", "12", "--repeat", "1", "--random-seeds", "1",
                    "--random-vertices", "6"])
    lines = capsys.readouterr().out.strip().splitlines()
    # the flower's 10 lines (the consistent formulation adds the single-level far field's),
    # then the table: title, header, two rows, the legend, a worst line per family
    assert len(lines) == 10 + 2 + 2 + 1 + 2
    assert "single-level far field" in lines[5] and "(multilevel / single-level = " in lines[5]
    assert lines[10].startswith("biharmonic_bem on random cages, interior points of a 40x40 grid")
    assert lines[12].lstrip().startswith("random star 0") and lines[13].lstrip().startswith("random simple 0")


def test_benchmark_random_cages_on_a_small_grid(capsys):
    """run_random on small random cages: a row per family and seed with its timings and
    ratios, the worst ratio per family over the seeds, and the printed table."""
    from coords.compare import benchmark

    r = benchmark.run_random(grid=40, vertices=8, seeds=2, repeat=1)
    assert [row["label"] for row in r["rows"]] == ["random star 0", "random star 1",
                                                   "random simple 0", "random simple 1"]
    for row in r["rows"]:
        assert row["vertices"] == 8 and row["points"] > 100
        assert row["ratio"] == (row["setup"] + row["evaluate"]) / row["igl_mvc"]
        assert row["ratio_evaluate"] == row["evaluate"] / row["igl_mvc"]
    for family in benchmark.RANDOM_CAGES:
        assert r["worst"][family]["ratio"] == max(row["ratio"] for row in r["rows"]
                                                  if row["family"] == family)
    benchmark.print_random(r)
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 2 + 4 + 1 + 2 and out[-1].startswith("  worst random simple: evaluate / igl.mvc = ")
    assert all(0 <= row["change"] <= max(2e-12, 3 * row["rounding"]) and np.isfinite(row["rounding"])
               for row in r["rows"])


def test_benchmark_command_line_documents_its_options(capsys):
    from coords.compare import benchmark

    with pytest.raises(SystemExit) as exit_info:
        benchmark.main(["--help"])
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    for option in ("--grid", "--vertices", "--repeat", "--formulation"):
        assert option in text
    assert "points per side of the grid" in text


@pytest.mark.parametrize("argv, message", [
    (["--vertices", "2"], r"--vertices must be >= 3, got 2"),
    (["--repeat", "0"], r"--repeat must be >= 1, got 0"),
    (["--grid", "0"], r"--grid must be >= 2, got 0"),
    (["--grid", "2"], r"--grid: a 2x2 grid has no point inside the cage; use a larger grid"),
    (["--random-seeds", "-1"], r"--random-seeds must be >= 0, got -1"),
    (["--random-seeds", "1", "--random-vertices", "2"], r"--random-vertices must be >= 3, got 2"),
])
def test_benchmark_sizes_that_time_nothing_are_one_error_line(capsys, monkeypatch, argv, message):
    """Refused before any timing (``run`` is never called): exit status 2, the usage and one
    ``error:`` line; ``run`` itself raises ValueError for them too."""
    from coords.compare import benchmark

    real = benchmark.run
    monkeypatch.setattr(benchmark, "run", lambda *args: pytest.fail("timed despite the error"))
    real_random = benchmark.run_random
    monkeypatch.setattr(benchmark, "run_random", lambda *args: pytest.fail("timed despite the error"))
    cli_checks.usage_and_error_line(capsys, benchmark.main, argv, "python -m compare.benchmark", message)
    if argv[0] == "--random-seeds":  # run_random's own refusals (seeds 0 means no random cages there)
        with pytest.raises(ValueError, match="seeds must be >= 1, got 0"):
            real_random(seeds=0)
        with pytest.raises(ValueError, match="vertices must be >= 3, got 2"):
            real_random(vertices=2)
        return
    keyword = {"--vertices": "vertices", "--repeat": "repeat", "--grid": "grid"}[argv[0]]
    with pytest.raises(ValueError, match=message.removeprefix("--")):
        real(**{keyword: int(argv[1])})


def test_custom_cage_and_scheme(tmp_path, capsys):
    out = str(tmp_path)
    assert main(["biharmonic_fields", "--quick", "--cage", "comb", "--scheme", "hermite_mean_value",
                 "--out", out]) == 0
    assert (tmp_path / "biharmonic_fields.json").exists()
    capsys.readouterr()
    # custom runs must not overwrite paper_figs/
    one_error_line(capsys, ["biharmonic_fields", "--cage", "comb"],
                   r"--cage/--scheme runs are not the paper's set-up: pass --out DIR")
    one_error_line(capsys, ["square_to_diamond", "--cage", "comb", "--out", out],
                   r"experiment square_to_diamond uses the paper's fixed set-up and does not take "
                   r"--cage; experiments that do: .*biharmonic_fields")
    # the experiment itself still refuses a scheme without β (for callers of run())
    with pytest.raises(ValueError, match="biharmonic_fields draws β: scheme 'mean_value' has none"):
        load("biharmonic_fields").run(out, quick=True, scheme="mean_value")


def one_error_line(capsys, argv, pattern):
    """main(argv) exits with status 2 and exactly one stderr line ``experiments: error: ...``
    matching ``pattern`` (no traceback, nothing on stdout)."""
    cli_checks.one_error_line(capsys, main, argv, "experiments", pattern, exits=True)


def test_misspelled_scheme_is_one_error_line(tmp_path, capsys):
    one_error_line(capsys, ["scheme_report", "--scheme", "nope", "--out", str(tmp_path)],
                   r"--scheme: unknown scheme 'nope'; available: .*mean_value")


def test_unknown_cage_is_one_error_line(tmp_path, capsys):
    one_error_line(capsys, ["fem_vs_bem", "--cage", "nope", "--out", str(tmp_path)],
                   r"--cage: cage 'nope' is neither a built-in cage \(comb, flower.*nor an existing file")
    broken = tmp_path / "broken.json"
    broken.write_text("[[0, 0], [1")
    one_error_line(capsys, ["fem_vs_bem", "--cage", str(broken), "--out", str(tmp_path)], r"--cage: ")


def test_scheme_without_beta_is_one_error_line(tmp_path, capsys):
    one_error_line(capsys, ["biharmonic_fields", "--scheme", "mean_value", "--out", str(tmp_path)],
                   r"--scheme mean_value: biharmonic_fields draws β, but scheme 'mean_value' has none; "
                   r"schemes with β: biharmonic_bem")
    assert not (tmp_path / "biharmonic_fields.json").exists()  # refused before running anything


def test_argparse_mistakes_are_one_error_line_too(capsys):
    one_error_line(capsys, ["--bogus"], r"unrecognized arguments: --bogus")


def test_quick_run_without_out_writes_to_the_ignored_scratch_folder(capsys):
    """--quick without --out writes paper_figs/quick/ (git-ignored), says so, and leaves the
    committed paper_figs/ untouched (``git status`` clean there) and the rest of the checkout as
    it was (``git status`` of the whole checkout unchanged)."""
    def status(*paths):
        return subprocess.run(["git", "status", "--porcelain", "--untracked-files=all", *paths],
                              cwd=COMMITTED.parent, capture_output=True, text=True, check=True).stdout

    before, everything = status("paper_figs"), status()
    (QUICK_OUT / "biharmonic_fields.json").unlink(missing_ok=True)
    assert main(["biharmonic_fields", "--quick"]) == 0
    out = capsys.readouterr().out
    assert f"--quick without --out: writing to {QUICK_OUT} (git-ignored)" in out
    assert f"-> {QUICK_OUT}" in out
    assert (QUICK_OUT / "biharmonic_fields.json").is_file()
    assert status("paper_figs") == before == ""
    assert status() == everything


def test_out_that_cannot_be_written_is_one_error_line(tmp_path, capsys):
    """Checked before any experiment runs: nothing is written anywhere."""
    a_file = tmp_path / "file.txt"
    a_file.write_text("")
    one_error_line(capsys, ["bar_bending", "--quick", "--out", str(a_file)],
                   rf"--out: {re.escape(str(a_file))} exists and is not a folder$")
    one_error_line(capsys, ["bar_bending", "--quick", "--out", str(a_file / "sub")],
                   rf"--out: cannot create folder .*sub: {re.escape(str(a_file))} is not a folder$")
    if os.geteuid() != 0:  # root writes anywhere
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        one_error_line(capsys, ["bar_bending", "--quick", "--out", str(locked / "new")],
                       r"--out: cannot create folder .*new: .*locked is not writable$")
        one_error_line(capsys, ["bar_bending", "--quick", "--out", str(locked)], r"--out: folder .*locked is not writable$")
    if Path("/proc/self").is_dir():  # Linux: a virtual file system refuses even root
        one_error_line(capsys, ["bar_bending", "--quick", "--out", "/proc/new"],
                       r"--out: cannot create folder /proc/new: /proc is not writable \(.+\)$")
        one_error_line(capsys, ["bar_bending", "--quick", "--out", "/proc"], r"--out: folder /proc is not writable \(.+\)$")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["file.txt"] + (["locked"] if os.geteuid() else []))


def test_table_without_results_is_one_error_line(tmp_path, capsys):
    one_error_line(capsys, ["--table", "--out", str(tmp_path / "nonexistent")],
                   r"--table: no results folder .*nonexistent$")
    one_error_line(capsys, ["--table", "--out", str(tmp_path)],
                   r"--table: no results in .* \(no NAME.json of any experiment\)$")
    one_error_line(capsys, ["--table", "bar_bending"  , "--out", str(tmp_path)],
                   r"--table: no results of bar_bending in ")
    one_error_line(capsys, ["--table", "nope"], r"unknown experiment\(s\) nope; available: ")


def test_experiment_options_through_the_common_command_line(tmp_path, capsys, monkeypatch):
    """alpha_positivity's own options (--scheduler, --polygons) are listed by
    ``python -m experiments alpha_positivity --help`` and reach its run()."""
    with pytest.raises(SystemExit) as exit_info:
        main(["alpha_positivity", "--help"])
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    assert "options of alpha_positivity" in text and "--scheduler ADDRESS" in text and "--polygons N" in text
    module = load("alpha_positivity")
    calls = []
    monkeypatch.setattr(module, "study", lambda out, **kw: calls.append((out, kw)) or {"claims": []})
    assert main(["alpha_positivity", "--quick", "--scheduler", "sync", "--polygons", "2", "--out", str(tmp_path)]) == 0
    assert calls == [(tmp_path, {"quick": True, "scheduler": "sync", "polygons": 2, "workers": None, "resume": False})]
    capsys.readouterr()
    # not given: run() keeps its defaults
    assert main(["alpha_positivity", "--quick", "--out", str(tmp_path)]) == 0
    assert calls[-1] == (tmp_path, {"quick": True, "scheduler": None, "polygons": None, "workers": None, "resume": False})
    assert main(["alpha_positivity", "--quick", "--workers", "1", "--out", str(tmp_path)]) == 0
    assert calls[-1] == (tmp_path, {"quick": True, "scheduler": None, "polygons": None, "workers": 1, "resume": False})
    assert main(["alpha_positivity", "--quick", "--resume", "--out", str(tmp_path)]) == 0
    assert calls[-1][1]["resume"] is True
    capsys.readouterr()
    one_error_line(capsys, ["alpha_positivity", "--polygons", "0", "--out", str(tmp_path)],
                   r"argument --polygons: expected a positive integer, got '0'")
    monkeypatch.undo()  # the real study: its refusal of --workers beside --scheduler, before any work
    with pytest.raises(SystemExit) as exit_info:  # (stdout has the "[1/1] alpha_positivity ..." line)
        main(["alpha_positivity", "--workers", "1", "--scheduler", "sync", "--out", str(tmp_path / "x")])
    assert exit_info.value.code == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "experiments: error: --workers: sets the size of the default local cluster; with scheduler 'sync' "
        "the workers are that scheduler's (give one or the other)"]
    one_error_line(capsys, ["bar_bending", "--scheduler", "sync", "--out", str(tmp_path)],
                   r"--scheduler: an option of experiment alpha_positivity, which is not among those run \(bar_bending\)")


def test_every_experiments_own_options_are_listed_and_are_keywords_of_its_run(capsys):
    """For every experiment with ``add_arguments``: ``python -m experiments NAME --help`` lists
    each of its options under "options of NAME", and each option's ``dest`` is a keyword of its
    ``run`` (so the common command line can pass it on)."""
    import argparse
    import inspect

    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    with_options = [name for name in sorted(EXPERIMENTS) if hasattr(load(name), "add_arguments")]
    assert "alpha_positivity" in with_options
    for name in with_options:
        parser = argparse.ArgumentParser()
        load(name).add_arguments(parser)
        actions = [a for a in parser._actions if a.dest != "help"]
        assert actions, name
        assert f"options of {name}" in text
        keywords = inspect.signature(load(name).run).parameters
        for action in actions:
            assert action.dest in keywords, (name, action.dest)
            assert all(flag in text for flag in action.option_strings), (name, action.option_strings)


def test_own_option_away_from_the_committed_run_writes_to_the_scratch_folder(capsys, monkeypatch):
    """``alpha_positivity --polygons 2`` without ``--out`` is not the committed set-up: like
    --quick it goes to the git-ignored paper_figs/quick/ (and says so), through the common
    command line and the experiment's own; --polygons at the committed value and --scheduler
    alone still write paper_figs/."""
    from coords.experiments.__main__ import DEFAULT_OUT

    module = load("alpha_positivity")
    calls = []
    monkeypatch.setattr(module, "study", lambda out, **kw: calls.append(out) or {"claims": [], "parameters":
                                                                                {"polygons": 0}, "sweep_seconds": 0.0})
    assert main(["alpha_positivity", "--polygons", "2"]) == 0
    assert calls[-1] == QUICK_OUT
    assert (f"--polygons 2 without --out: not the committed set-up, writing to {QUICK_OUT} (git-ignored)"
            in capsys.readouterr().out)
    assert module.main(["--polygons", "2"]) == 0
    assert calls[-1] == QUICK_OUT
    assert f"--polygons 2 without --out: not the committed set-up, writing to {QUICK_OUT}" in capsys.readouterr().out
    for argv in (["--polygons", str(module.POLYGONS)], ["--scheduler", "sync"]):
        assert main(["alpha_positivity", *argv]) == 0
        assert calls[-1] == DEFAULT_OUT
    capsys.readouterr()


def test_experiment_option_error_from_run_is_one_error_line(tmp_path, capsys):
    """A value of an experiment's option that only its run can refuse (an unreachable dask
    scheduler), in a fresh process: one line, exit status 2, nothing written."""
    env = {**os.environ, "PYTHONPATH": str(COMMITTED.parent)}
    done = subprocess.run([sys.executable, "-m", "experiments", "alpha_positivity", "--scheduler",
                           "tcp://127.0.0.1:1", "--polygons", "1", "--out", str(tmp_path / "out")],
                          cwd=COMMITTED.parent, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip().splitlines() == [done.stderr.strip()]
    assert done.stderr.startswith("experiments: error: --scheduler: cannot connect to dask scheduler "
                                  "'tcp://127.0.0.1:1'")
    assert not (tmp_path / "out").exists()


def test_readme_counts_of_failing_claims_are_the_committed_ones():
    """The README's sentence "N of M fail ..., each explained: a are findings about the method,
    b were metrics ..., c depend on the figure's unstated set-up, none is a bug" states the
    counts of the committed JSON (a rerun that changes a verdict fails here)."""
    claims = [c for name in sorted(EXPERIMENTS)
              for c in json.loads((COMMITTED / f"{name}.json").read_text())["claims"]]
    counts = category_counts(claims)
    readme = " ".join((COMMITTED.parent / "README.md").read_text().split())
    failing = sum(not c["holds"] for c in claims)
    assert f"{failing} of {len(claims)} fail" in readme
    assert (f"{counts['method']} are findings about the method, {counts['metric']} were metrics "
            f"that missed the claim, {counts['setup']} depend on the figure's unstated set-up") in readme
    assert counts["implementation"] == 0 and counts["unexplained"] == 0 and "none is a bug" in readme
