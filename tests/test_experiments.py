"""Every experiment runs in quick mode; each claim's verdict must match the committed result."""

from __future__ import annotations

import json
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
    with pytest.raises(ValueError, match="unknown scheme 'nope'"):
        main(["scheme_report", "--scheme", "nope", "--out", out])
    with pytest.raises(ValueError, match="biharmonic_fields draws β: scheme 'mean_value' has none"):
        main(["biharmonic_fields", "--quick", "--scheme", "mean_value", "--out", out])
