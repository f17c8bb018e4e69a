"""The results pages of the documentation, generated from ``paper_figs/*.json`` at build time.

Each experiment's JSON (written by ``python -m experiments``) becomes one page: the paper's
own words, the figure, every claim with its metric, value, threshold and verdict (and any
further per-claim field such as ``category``, ``why`` or ``note``), the experiment's
``explanation``, its parameters and the library versions.  ``NAME.md`` next to a JSON (the
scheme report's table) is rendered on the same page.  Nothing here is kept by hand: a rerun
of the experiments changes the pages with the next build.

The pages go to ``docs/results/`` (git-ignored), the figures with them.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

#: the fields every claim has, rendered as the first columns
CLAIM_FIELDS = ("claim", "metric", "value", "threshold", "holds")
#: experiment-level fields rendered in their own section (the rest go into "Parameters")
SHOWN_FIELDS = ("experiment", "paper", "figure", "claims", "explanation", "versions")
#: characters with a meaning in reStructuredText inline markup
_MARKUP = re.compile(r"([\\*`_|:\[\]])")


def text(value) -> str:
    """``value`` as reStructuredText showing exactly its characters (inline markup escaped)."""
    s = str(value).replace("\n", " ")
    s = _MARKUP.sub(r"\\\1", s)
    # a text starting with a bullet, an enumerator ("1. ", "(a) ") or ".." opens a list or a
    # directive: escaping its first character keeps it a paragraph
    if re.match(r"[-+*•#.]|\w{1,2}[.)] |\(", s):
        s = "\\" + s
    return s


def number(value) -> str:
    """A claim's value or threshold as ``python -m experiments --table`` prints it."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return text(value)
    return f"{value:.3g}"


def verdict(holds) -> str:
    """``yes`` or a bold ``no``."""
    return "yes" if holds else "**no**"


def list_table(header: list[str], rows: list[list[str]], widths: str = "auto") -> list[str]:
    """A ``list-table`` directive of already-escaped cells."""
    lines = [".. list-table::", "   :header-rows: 1", f"   :widths: {widths}", ""]
    for row in [header] + rows:
        for k, cell in enumerate(row):
            lines.append(f"   {'*' if k == 0 else ' '} - {cell if cell != '' else ' '}")
    return lines + [""]


def extra_claim_fields(claims: list[dict]) -> list[str]:
    """Per-claim fields beyond :data:`CLAIM_FIELDS`, in a fixed order (category, why, note,
    then the rest alphabetically)."""
    found = {k for c in claims for k in c if k not in CLAIM_FIELDS}
    first = [k for k in ("category", "why", "note") if k in found]
    return first + sorted(found - set(first))


def claims_table(claims: list[dict]) -> list[str]:
    """The claims of one experiment as a table: claim, metric, value, threshold, holds, extras."""
    extras = extra_claim_fields(claims)
    header = ["claim", "metric", "value", "threshold", "holds"] + extras
    rows = [[text(c["claim"]), text(c["metric"]), number(c["value"]), number(c["threshold"]),
             verdict(c["holds"])] + [text(c.get(k, "")) for k in extras] for c in claims]
    return list_table(header, rows)


def prose(value, indent: str = "") -> list[str]:
    """An explanation: a string (paragraphs split on blank lines), a list (bullets) or a
    mapping (one labelled paragraph per key), nested as the JSON nests them."""
    if isinstance(value, str):
        out = []
        for paragraph in re.split(r"\n\s*\n", value.strip()):
            out += [indent + text(paragraph), ""]
        return out
    if isinstance(value, list):
        out = []
        for item in value:
            body = prose(item, indent + "  ")
            out += [indent + "* " + body[0].strip()] + body[1:]
        return out
    if isinstance(value, dict):
        out = []
        for key, item in value.items():
            out += [indent + f"**{text(key)}**", ""] + prose(item, indent + "   ")
        return out
    return [indent + text(value), ""]


def markdown_tables(markdown: str) -> list[list[str]]:
    """The Markdown tables of ``markdown``: each a list of its lines."""
    tables, current = [], []
    for line in markdown.splitlines() + [""]:
        if line.startswith("|"):
            current.append(line)
        elif current:
            tables.append(current)
            current = []
    return tables


def markdown_cells(line: str) -> list[str]:
    """The cells of one Markdown table row (escaped pipes are content), as RST."""
    cells = [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line)[1:-1]]
    # `code` stays literal; everything else is shown as written
    return ["".join(f"``{part}``" if k % 2 else text(part) for k, part in enumerate(c.split("`")))
            for c in cells]


def markdown_table(lines: list[str]) -> list[str]:
    """A Markdown table (header, separator, rows) as a ``list-table``."""
    return list_table(markdown_cells(lines[0]), [markdown_cells(line) for line in lines[2:]])


def dump(value, indent: str = "") -> str:
    """JSON of ``value``, one key per line, lists of plain values on one line."""
    if isinstance(value, dict) and value:
        inner = indent + "  "
        items = [f"{inner}{json.dumps(k, ensure_ascii=False)}: {dump(v, inner)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + indent + "}"
    if isinstance(value, list) and any(isinstance(v, (dict, list)) for v in value):
        inner = indent + "  "
        return "[\n" + ",\n".join(inner + dump(v, inner) for v in value) + "\n" + indent + "]"
    return json.dumps(value, ensure_ascii=False)


def title(s: str, underline: str) -> list[str]:
    return [s, underline * len(s), ""]


def experiment_page(name: str, data: dict, markdown: str | None = None) -> str:
    """The reStructuredText page of one experiment's results."""
    claims = data.get("claims", [])
    held = sum(bool(c["holds"]) for c in claims)
    lines = [f".. _results-{name}:", ""] + title(name, "=")
    lines += [f"``python -m experiments {name}`` writes ``paper_figs/{name}.json`` and "
              f"``paper_figs/{name}.png``; {held} of its {len(claims)} claims hold.", ""]
    if data.get("figure"):
        lines += [f".. image:: {data['figure']}", f"   :alt: {name}", "   :width: 100%", ""]
    if data.get("paper"):
        lines += title("What the paper says", "-") + ["   " + text(data["paper"]), ""]
    lines += title("Claims", "-") + claims_table(claims)
    if data.get("explanation"):
        lines += title("What the results mean", "-") + prose(data["explanation"])
    for table in markdown_tables(markdown or ""):
        lines += title("Table", "-") + markdown_table(table)
    rest = {k: v for k, v in data.items() if k not in SHOWN_FIELDS}
    if rest:
        lines += title("Parameters and measured values", "-")
        lines += ["The rest of the JSON, as written:", "", ".. code:: text", ""]
        lines += ["   " + line for line in dump(rest).splitlines()] + [""]
    if data.get("versions"):
        lines += ["Library versions of the run: " + ", ".join(
            f"{text(k)} {text(v)}" for k, v in data["versions"].items()) + ".", ""]
    return "\n".join(lines)


def index_page(summary: list[tuple[str, int, int]]) -> str:
    """The results overview: one row per experiment with its count of claims that hold."""
    lines = [".. _results:", ""] + title("Results: the paper's figures and claims, measured", "=")
    lines += [
        "Every page below is generated when the documentation is built, from the JSON that "
        "``python -m experiments`` wrote into ``paper_figs/``: the claims, their values, "
        "thresholds and verdicts are the committed results, not a copy. "
        "``python -m experiments --table`` prints the same claims as one Markdown table.", "",
        "Every experiment about the method runs the BEM twice: with the library's default, "
        "``formulation=\"consistent\"``, and with the paper's own recipe, "
        "``formulation=\"paper\"`` (the two-stage solve of Sec. 4.3, 3 virtual vertices per "
        "edge); every claim is labelled with its formulation.", ""]
    total = sum(n for _, _, n in summary)
    holding = sum(h for _, h, _ in summary)
    lines += [f"Over the {len(summary)} experiments, {holding} of {total} claims hold.", ""]
    lines += list_table(["experiment", "claims that hold"],
                        [[f":ref:`{name} <results-{name}>`", f"{h} / {n}"] for name, h, n in summary])
    lines += ["Why each failing claim fails, by category: :ref:`results-failures`.", ""]
    lines += [".. toctree::", "   :hidden:", "", "   failures"] + [f"   {name}" for name, _, _ in summary] + [""]
    return "\n".join(lines)


def failures_page(data_by_name: dict[str, dict]) -> str:
    """Every failing claim of every experiment, grouped by its category, with its why; and a
    count per category (``unexplained`` for a failure without one)."""
    from coords.experiments._common import CATEGORY_MEANINGS

    groups = {c: [] for c in list(CATEGORY_MEANINGS) + ["unexplained"]}
    for name, data in data_by_name.items():
        for claim in data.get("claims", []):
            if not claim["holds"]:
                groups.setdefault(claim.get("category") or "unexplained", []).append((name, claim))
    total = sum(len(v) for v in groups.values())
    lines = [".. _results-failures:", ""] + title("Why the failing claims fail", "=")
    lines += [f"{total} claims fail over the {len(data_by_name)} experiments.  Each carries a "
              "category and a one-paragraph why, written by its experiment into its JSON and "
              "shown here as committed (``python -m experiments --whys`` prints the same).", ""]
    lines += list_table(["category", "what it means", "failing claims"],
                        [[c, text(CATEGORY_MEANINGS.get(c, "no explanation recorded")), str(len(groups[c]))]
                         for c in groups])
    for category, entries in groups.items():
        if not entries:
            continue
        lines += title(category, "-")
        for name, claim in entries:
            lines += [f"* :ref:`{name} <results-{name}>` — **{text(claim['claim'])}**: "
                      + text(claim.get("why", "(no why recorded)")), ""]
    return "\n".join(lines)


def generate(paper_figs: Path, out: Path) -> list[str]:
    """Write ``out/index.rst`` and one page per ``paper_figs/NAME.json`` (figures copied);
    return the experiment names, in alphabetical order."""
    out.mkdir(parents=True, exist_ok=True)
    summary, data_by_name = [], {}
    for path in sorted(Path(paper_figs).glob("*.json")):
        data = json.loads(path.read_text())
        name = path.stem
        data_by_name[name] = data
        md = path.with_suffix(".md")
        page = experiment_page(name, data, md.read_text() if md.exists() else None)
        _write(out / f"{name}.rst", page)
        # the tables alone, for the pages that show them (the scheme table on "The schemes")
        tables = markdown_tables(md.read_text()) if md.exists() else []
        _write(out / f"{name}.tables.inc", "\n".join(sum((markdown_table(t) for t in tables), [])))
        claims = data.get("claims", [])
        summary.append((name, sum(bool(c["holds"]) for c in claims), len(claims)))
    for figure in Path(paper_figs).glob("*.png"):   # the figures of the JSON and the rest
        if not (out / figure.name).exists() or (out / figure.name).read_bytes() != figure.read_bytes():
            shutil.copyfile(figure, out / figure.name)
    _write(out / "index.rst", index_page(summary))
    _write(out / "failures.rst", failures_page(data_by_name))
    return [name for name, _, _ in summary]


def _write(path: Path, content: str) -> None:
    """Write only when the content changed, so that Sphinx rebuilds only changed pages."""
    if not path.exists() or path.read_text() != content:
        path.write_text(content)


def _builder_inited(app):
    generate(Path(app.confdir).parent / "paper_figs", Path(app.srcdir) / "results")


def setup(app):
    app.connect("builder-inited", _builder_inited)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
