"""Every experiment runs in quick mode; each claim's verdict must match the committed result."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from threadpoolctl import threadpool_limits

from experiments import EXPERIMENTS, load
from experiments.__main__ import main

COMMITTED = Path(__file__).resolve().parent.parent / "paper_figs"


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_experiment_quick_mode_matches_committed_claims(name, tmp_path):
    # single-threaded BLAS: the consistent BEM's dense solves are several times slower with two
    # BLAS threads on a loaded 2-core machine, and the results differ only by rounding
    with threadpool_limits(limits=1, user_api="blas"):
        result = load(name).run(tmp_path, quick=True)
    assert (tmp_path / f"{name}.json").exists() and (tmp_path / f"{name}.png").exists()
    written = json.loads((tmp_path / f"{name}.json").read_text())
    assert written["versions"]["numpy"] and "parameters" in written
    committed = json.loads((COMMITTED / f"{name}.json").read_text())
    verdicts = {c["claim"]: c["holds"] for c in result["claims"]}
    assert verdicts == {c["claim"]: c["holds"] for c in committed["claims"]}
    for c in result["claims"]:
        assert set(c) >= {"claim", "metric", "value", "threshold", "holds"}


def test_command_line(tmp_path, capsys):
    assert main(["--list"]) == 0
    assert "biharmonic_bem" in capsys.readouterr().out
    assert main(["biharmonic_fields", "--quick", "--out", str(tmp_path)]) == 0
    assert "claims hold" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["no_such_experiment"])


def test_unknown_experiment():
    with pytest.raises(ValueError, match="unknown experiment 'x'; available"):
        load("x")


def test_benchmark_runs_on_a_small_grid():
    from compare import benchmark

    for formulation in ("consistent", "paper"):
        r = benchmark.run(grid=40, vertices=20, repeat=1, formulation=formulation)
        assert r["points"] > 500 and r["formulation"] == formulation and r["sub_edges"] >= 20
        timings = [r[k] for k in ("igl_mvc", "mean_value", "biharmonic_bem_precompute",
                                  "biharmonic_bem_evaluate")]
        assert all(t > 0 for t in timings)
        assert r["ratio_bem_over_mvc"] == (timings[2] + timings[3]) / timings[0]


def test_benchmark_command_line_documents_its_options(capsys):
    from compare import benchmark

    with pytest.raises(SystemExit):
        benchmark.main(["--help"])
    text = capsys.readouterr().out
    for option in ("--grid", "--vertices", "--repeat", "--formulation"):
        assert option in text
    assert "points per side of the grid" in text


def test_custom_cage_and_scheme(tmp_path, capsys):
    out = str(tmp_path)
    assert main(["biharmonic_fields", "--quick", "--cage", "comb", "--scheme", "hermite_mean_value",
                 "--out", out]) == 0
    assert (tmp_path / "biharmonic_fields.json").exists()
    with pytest.raises(SystemExit):  # custom runs must not overwrite paper_figs/
        main(["biharmonic_fields", "--cage", "comb"])
    assert "pass --out DIR" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["square_to_diamond", "--cage", "comb", "--out", out])
    assert "fixed set-up and does not take --cage" in capsys.readouterr().err
    # the experiment itself still refuses a scheme without β (for callers of run())
    with pytest.raises(ValueError, match="biharmonic_fields draws β: scheme 'mean_value' has none"):
        load("biharmonic_fields").run(out, quick=True, scheme="mean_value")


def one_error_line(capsys, argv, pattern):
    """main(argv) exits with status 2 and exactly one stderr line ``experiments: error: ...``
    matching ``pattern`` (no traceback, nothing on stdout)."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    captured = capsys.readouterr()
    assert exit_info.value.code == 2
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("experiments: error: ")
    assert re.search(pattern, lines[0]), lines[0]


def test_misspelled_scheme_is_one_error_line(tmp_path, capsys):
    one_error_line(capsys, ["scheme_report", "--scheme", "nope", "--out", str(tmp_path)],
                   r"--scheme: unknown scheme 'nope'; available: .*mean_value")


def test_unknown_cage_is_one_error_line(tmp_path, capsys):
    one_error_line(capsys, ["fem_vs_bem", "--cage", "nope", "--out", str(tmp_path)],
                   r"--cage: cage 'nope' is neither a built-in cage \(bar, comb.*nor an existing file")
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
    one_error_line(capsys, ["no_such_experiment"], r"unknown experiment\(s\) no_such_experiment")
