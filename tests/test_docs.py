"""The documentation: its results pages show every committed claim, and the site builds with
warnings as errors (``sphinx-build -W --keep-going -b html docs OUT``, the command of the docs'
"Regenerating the figures, testing, layout" page).

The results pages are generated from ``paper_figs/*.json`` by ``docs/_ext/paper_results.py``;
the checks here read what docutils (fast tests) or Sphinx (the build) made of them, so a claim
that the generator dropped, mis-escaped or reformatted fails here.
"""

from __future__ import annotations

import html
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
COMMITTED = ROOT / "paper_figs"
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS / "_ext"))

import paper_results  # noqa: E402  (docs/_ext, not a package)
from coords.experiments._common import CATEGORIES  # noqa: E402

docutils_core = pytest.importorskip("docutils.core")
from docutils import nodes  # noqa: E402


def committed_results() -> list[Path]:
    paths = sorted(COMMITTED.glob("*.json"))
    assert len(paths) >= 10, "paper_figs/ holds the committed results"
    return paths


def doctree(rst: str):
    """docutils' document of ``rst``; any warning (level 2) is an error."""
    return docutils_core.publish_doctree(rst, settings_overrides={
        "report_level": 2, "halt_level": 2, "warning_stream": False})


def table_rows(table) -> list[list[str]]:
    """The rows of a docutils table node as lists of cell texts (the header row first)."""
    return [[" ".join(entry.astext().split()) for entry in row.findall(nodes.entry)]
            for row in table.findall(nodes.row)]


def section(document, title: str):
    [found] = [s for s in document.findall(nodes.section) if s[0].astext() == title]
    return found


def shown(value) -> str:
    """A JSON value as a cell shows it: numbers as ``python -m experiments --table`` prints
    them, text with its runs of white space (line breaks included) as single spaces."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return f"{value:.3g}"
    return " ".join(str(value).split())


def expected_row(claim: dict) -> list[str]:
    """A claim as the table must show it: the JSON's text, its value and threshold, and the
    verdict."""
    return [shown(claim[k]) for k in ("claim", "metric", "value", "threshold")] + [
        "yes" if claim["holds"] else "no"]


@pytest.mark.parametrize("path", committed_results(), ids=lambda p: p.stem)
def test_results_page_shows_every_claim_of_the_committed_json(path):
    data = json.loads(path.read_text())
    md = path.with_suffix(".md")
    page = paper_results.experiment_page(path.stem, data, md.read_text() if md.exists() else None)
    document = doctree(page)
    [table] = section(document, "Claims").findall(nodes.table)
    rows = table_rows(table)
    assert rows[0][:5] == ["claim", "metric", "value", "threshold", "holds"]
    extras = rows[0][5:]
    assert [row[:5] for row in rows[1:]] == [expected_row(c) for c in data["claims"]]
    # any further per-claim field (note, why, category, ...) has its column
    assert [row[5:] for row in rows[1:]] == [[" ".join(str(c.get(k, "")).split()) for k in extras]
                                             for c in data["claims"]]
    assert set(extras) == {k for c in data["claims"] for k in c} - set(paper_results.CLAIM_FIELDS)
    images = [n["uri"] for n in document.findall(nodes.image)]
    assert images == [data["figure"]] and (COMMITTED / data["figure"]).exists()
    if isinstance(data.get("explanation"), str):
        shown = " ".join(section(document, "What the results mean").astext().split())
        assert " ".join(data["explanation"].split()) in shown
    if data.get("paper"):
        [quote] = section(document, "What the paper says").findall(nodes.block_quote)
        assert quote.astext() == " ".join(data["paper"].split())


def test_scheme_report_table_is_the_committed_markdown():
    """The table on "The schemes" page (and on the scheme_report results page) is
    ``paper_figs/scheme_report.md``, cell for cell."""
    lines = [line for line in (COMMITTED / "scheme_report.md").read_text().splitlines() if line.startswith("|")]
    expected = [[c.strip().replace("\\|", "|").replace("`", "") for c in re.split(r"(?<!\\)\|", line)[1:-1]]
                for i, line in enumerate(lines) if i != 1]
    [table] = paper_results.markdown_tables((COMMITTED / "scheme_report.md").read_text())
    [rendered] = doctree("\n".join(paper_results.markdown_table(table))).findall(nodes.table)
    assert table_rows(rendered) == expected
    assert ".. include:: results/scheme_report.tables.inc" in (DOCS / "schemes.md").read_text()


def test_results_page_shows_any_further_field_and_structured_explanations():
    """Claims may carry ``why``/``category`` fields and an experiment an ``explanation`` that is
    a string, a list or a mapping: each is shown as written, markup characters included."""
    data = {
        "paper": "Figure 0: *not* emphasis, |e| is a length",
        "figure": "x.png",
        "claims": [
            {"claim": "- starts like a bullet, |e| ∂α/∂n", "metric": "a_b_", "value": -0.0474,
             "threshold": 0.02, "holds": False, "why": "`not code` and *stars*", "category": "metric"},
            {"claim": "1. starts like a list", "metric": "m", "value": 12345678.0, "threshold": 1e-8,
             "holds": True},
        ],
        "explanation": {"consistent": ["first: |x|", "second _y_"], "paper": "plain text"},
        "parameters": {"n": 3, "values": [1.0, float("inf")]},
    }
    document = doctree(paper_results.experiment_page("synthetic", data))
    rows = table_rows(next(section(document, "Claims").findall(nodes.table)))
    assert rows == [
        ["claim", "metric", "value", "threshold", "holds", "category", "why"],
        ["- starts like a bullet, |e| ∂α/∂n", "a_b_", "-0.0474", "0.02", "no", "metric", "`not code` and *stars*"],
        ["1. starts like a list", "m", "1.23e+07", "1e-08", "yes", "", ""],
    ]
    explanation = section(document, "What the results mean")
    assert [item.astext() for item in explanation.findall(nodes.list_item)] == ["first: |x|", "second _y_"]
    assert "consistent" in explanation.astext() and "plain text" in explanation.astext()
    [quote] = section(document, "What the paper says").findall(nodes.block_quote)
    assert quote.astext() == "Figure 0: *not* emphasis, |e| is a length"
    assert '"values": [1.0, Infinity]' in section(document, "Parameters and measured values").astext()


def test_docstring_pipes_are_absolute_values_outside_literal_text():
    """docs/_ext/docstring_pipes.py: |x| in prose is escaped (an absolute value, not an RST
    substitution); inline literals, roles, literal blocks and doctests keep their pipes."""
    import docstring_pipes  # docs/_ext/docstring_pipes.py

    lines = ["|e| |∂α/∂n| and ``|x|`` and :math:`|y|`, a single | too", "", "Example::", "",
             "    |kept|", "", ">>> abs(-1) | 0", "1", "", "after |z|"]
    assert docstring_pipes.escape_pipes(lines) == [
        r"\|e\| \|∂α/∂n\| and ``|x|`` and :math:`|y|`, a single \| too", "", "Example::", "",
        "    |kept|", "", ">>> abs(-1) | 0", "1", "", r"after \|z\|"]
    document = doctree("\n".join(docstring_pipes.escape_pipes(["Lengths |e| and |μ|, a lone |."])))
    assert document.astext() == "Lengths |e| and |μ|, a lone |."


def test_generate_writes_a_page_per_result_and_the_figures(tmp_path):
    names = paper_results.generate(COMMITTED, tmp_path)
    assert names == [p.stem for p in committed_results()]
    index = (tmp_path / "index.rst").read_text()
    for path in committed_results():
        data = json.loads(path.read_text())
        held = sum(c["holds"] for c in data["claims"])
        assert f":ref:`{path.stem} <results-{path.stem}>`" in index
        assert f"{held} / {len(data['claims'])}" in index
        assert (tmp_path / f"{path.stem}.rst").exists()
    assert sorted(p.name for p in tmp_path.glob("*.png")) == sorted(p.name for p in COMMITTED.glob("*.png"))


def build_docs(out: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1",
               MKL_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                           "-d", str(out / "doctrees"), str(DOCS), str(out / "html")],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    for module in ("sphinx", "numpydoc", "sphinx_gallery", "myst_parser", "pydata_sphinx_theme"):
        pytest.importorskip(module, reason="the docs extra: pip install -e '.[docs]'")
    out = tmp_path_factory.mktemp("docs")
    run = build_docs(out)
    return run, out / "html"


def html_rows(page: Path) -> list[list[str]]:
    text = page.read_text()
    return [[" ".join(html.unescape(re.sub(r"<[^>]+>", "", cell)).split())
             for cell in re.findall(r"<t[dh][^>]*>(.*?)</t[dh]>", row, re.S)]
            for row in re.findall(r"<tr[^>]*>(.*?)</tr>", text, re.S)]


@pytest.mark.slow
def test_docs_build_without_warnings(built):
    run, html_dir = built
    assert run.returncode == 0, run.stderr[-5000:]
    # -q leaves only warnings and errors on stderr: Sphinx's, and Python's (numpydoc's unknown
    # sections, which drop the section's text) alike
    assert not run.stderr.strip(), run.stderr[-5000:]
    # the generated results: every claim of every committed JSON on its page
    for path in committed_results():
        data = json.loads(path.read_text())
        rows = html_rows(html_dir / "results" / f"{path.stem}.html")
        claims = [row[:5] for row in rows if len(row) >= 5 and row[1:2] != ["metric"]]
        assert claims[:len(data["claims"])] == [expected_row(c) for c in data["claims"]], path.stem
    # the API reference documents every public name of coords
    import coords

    api = " ".join(p.read_text() for p in (html_dir / "api" / "generated").glob("*.html"))
    for name in coords.__all__:
        obj = getattr(coords, name)
        # functions and classes where they are defined; data (ALIASES) in its defining module
        anchor = (re.escape(f'id="{obj.__module__}.{name}"') if callable(obj)
                  else rf'id="coords\.[a-z_.]+\.{name}"')
        assert re.search(anchor, api), name
    # the gallery ran its examples: each page has the figure it drew
    examples = sorted(p.stem for p in (DOCS / "examples").glob("plot_*.py"))
    assert len(examples) == 4
    for name in examples:
        assert f"sphx_glr_{name}_001.png" in (html_dir / "auto_examples" / f"{name}.html").read_text(), name


def test_failures_page_lists_every_failing_claim_under_its_category():
    """The generated "Why the failing claims fail" page: one entry per failing committed claim,
    under the heading of its category, with its why; and the count per category."""
    data = {p.stem: json.loads(p.read_text()) for p in committed_results()}
    page = paper_results.failures_page(data)
    failing = [(name, c) for name, d in data.items() for c in d["claims"] if not c["holds"]]
    assert f"{len(failing)} claims fail over the {len(data)} experiments" in page
    for name, claim in failing:
        entry = (f"* :ref:`{name} <results-{name}>` — **{paper_results.text(claim['claim'])}**: "
                 + paper_results.text(claim["why"]))
        assert entry in page, (name, claim["claim"])
        heading = page.index("\n" + claim["category"] + "\n" + "-" * len(claim["category"]))
        later = [page.index("\n" + c + "\n-") for c in CATEGORIES
                 if c != claim["category"] and "\n" + c + "\n-" in page
                 and page.index("\n" + c + "\n-") > heading]
        assert heading < page.index(entry) < min(later, default=len(page)), (name, claim["claim"])


# ------------------------------------------------------------------ README prose numbers
def bem_accuracy_table() -> dict[str, dict[str, float]]:
    """The measured table of docs/bem_accuracy.md: cage -> its numbers (α of the default at 8%,
    the paper's α at 8% and its |e|·|∂α/∂n| residual)."""
    rows = {}
    for line in (ROOT / "docs" / "bem_accuracy.md").read_text().splitlines():
        match = re.match(r"\| `(\w+)` \([^)]*\) \| ([^|]+)\|([^|]+)\|([^|]+)\|([^|]+)\|$", line)
        if match:
            cage, alpha, _, _, paper = match.groups()
            paper_alpha, paper_residuals = paper.split(";")
            rows[cage] = {"alpha": float(alpha.split("/")[0]),
                          "paper_alpha": float(paper_alpha.split("/")[0]),
                          "paper_dalpha_dn": float(paper_residuals.split(",")[0])}
    return rows


def test_readme_prose_numbers_are_those_of_the_bem_accuracy_table():
    """The headline numbers of the README's "What we found" are the ranges of the measured table
    in docs/bem_accuracy.md (built-in cages; random polygons, the default's without the notched
    rand1_16, which the README names), to their printed two digits."""
    table = bem_accuracy_table()
    builtin = [table[c] for c in ("square", "l_shape", "star", "comb", "pants")]
    random = {c: row for c, row in table.items() if c.startswith("rand")}
    assert len(builtin) == 5 and len(random) == 8, sorted(table)

    def span(rows, key):
        return min(r[key] for r in rows), max(r[key] for r in rows)

    expected = [*span(builtin, "paper_alpha"), *span(random.values(), "paper_alpha"),
                *span(builtin, "paper_dalpha_dn"), *span(random.values(), "paper_dalpha_dn"),
                *span(builtin, "alpha"),
                *span([r for c, r in random.items() if c != "rand1_16"], "alpha"),
                random["rand1_16"]["alpha"]]
    prose = " ".join((ROOT / "README.md").read_text().split())
    number = r"([0-9.]+(?:e-?[0-9]+)?)"
    patterns = [rf"its α are {number}–{number} off on the square, L, star, comb and pants and "
                rf"{number}–{number} off on random polygons",
                rf"\|e\|·\|∂α/∂n\| {number}–{number} and {number}–{number}\)",
                rf"is {number}–{number} off on those cages and {number}–{number} on all but one of "
                rf"eight random polygons",
                rf"`rand1_16` stays at {number}"]
    quoted = []
    for pattern in patterns:
        match = re.search(pattern, prose)
        assert match, f"README.md no longer says {pattern!r}: update this test with the prose"
        quoted += [float(g) for g in match.groups()]
    assert len(quoted) == len(expected)
    for got, want in zip(quoted, expected):
        assert abs(got - want) <= 0.05 * want, (quoted, expected)
