"""Read ``|x|`` in the docstrings as the absolute value it means, not as an RST substitution.

The docstrings write norms and lengths as in the paper (``|e|``, ``|∂α/∂n|``, ``|μ|``); in
reStructuredText ``|name|`` is a substitution reference, so every pipe outside literal text is
escaped before the docstring is parsed.  Literal text keeps its pipes: inline literals and
roles (backquotes), literal blocks after ``::``, ``math``/``code`` directives and doctests.
"""

from __future__ import annotations

import re

#: inline literals, interpreted text and roles: their content is not inline markup
_LITERAL_SPANS = re.compile(r"(``.+?``|`[^`]*`)")
#: directives whose indented content is not inline markup
_LITERAL_DIRECTIVE = re.compile(r"^\s*\.\. (math|code|code-block|literalinclude|highlight)::")
_PIPE = re.compile(r"(?<!\\)\|")


def escape_pipes(lines: list[str]) -> list[str]:
    """``lines`` with every pipe outside literal text backslash-escaped (a new list)."""
    out = []
    literal_indent = None   # indentation of the line that opened a literal block
    in_doctest = False
    for line in lines:
        stripped = line.strip()
        indent = len(line) - len(line.lstrip())
        if literal_indent is not None:
            if not stripped or indent > literal_indent:
                out.append(line)
                continue
            literal_indent = None
        if in_doctest and not stripped:
            in_doctest = False
        if stripped.startswith(">>>"):
            in_doctest = True
        if in_doctest or _LITERAL_DIRECTIVE.match(line):
            out.append(line)
            if _LITERAL_DIRECTIVE.match(line):
                literal_indent = indent
            continue
        parts = _LITERAL_SPANS.split(line)
        # even indices are ordinary text, odd ones the literal spans the pattern captured
        out.append("".join(p if i % 2 else _PIPE.sub(r"\\|", p) for i, p in enumerate(parts)))
        if stripped.endswith("::"):
            literal_indent = indent
    return out


def _process(app, what, name, obj, options, lines):
    lines[:] = escape_pipes(lines)


def setup(app):
    # after numpydoc (priority 500), which rewrites the sections into RST first
    app.connect("autodoc-process-docstring", _process, priority=900)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
