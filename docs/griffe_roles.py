"""A griffe extension for the site: the docstrings' reStructuredText bits as Markdown.

The docstrings are numpy-style and cross-reference with Sphinx roles
(``:func:`solve```, ``:class:`~.trial.core.TrialCore```), which Markdown would print
as they are. Each becomes inline code of the name a reader sees in Sphinx: the last
part of the target with ``~``, else the target without its leading dots. A simple
table (columns under runs of ``=``) becomes a Markdown table.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

#: ``:role:`target``` for the Python domain's roles.
ROLE = re.compile(r":(?:py:)?(?:func|class|mod|meth|attr|data|exc|obj|const|term):`([^`]+)`")


def plain(text: str) -> str:
    """``text`` with every role as inline code.

    Examples
    --------
    >>> plain("see :func:`~.runner.run_trials` and :class:`Scenario`")
    'see `run_trials` and `Scenario`'
    >>> plain(":mod:`.spec` -- the format")
    '`spec` -- the format'
    """

    def code(match: re.Match[str]) -> str:
        target = match.group(1).strip()
        if target.startswith("~"):
            target = target[1:].rsplit(".", 1)[-1]
        return f"`{target.lstrip('.')}`"

    return simple_tables(ROLE.sub(code, text))


#: A border line of a reStructuredText simple table: runs of ``=`` apart by spaces.
BORDER = re.compile(r"^( *)=+( +=+)+ *$")


def simple_tables(text: str) -> str:
    r"""Each simple table (border, header, border, rows, border) as a Markdown table.

    Examples
    --------
    >>> rst = "===  =====\nname what\n===  =====\na    one\nb    two\n===  =====\nafter"
    >>> print(simple_tables(rst))
    | name | what |
    |---|---|
    | a | one |
    | b | two |
    after
    """
    lines, out, i = text.split("\n"), [], 0
    while i < len(lines):
        ends = [j for j in range(i + 1, len(lines)) if BORDER.match(lines[j])][:2]
        if not BORDER.match(lines[i]) or len(ends) < 2 or ends[0] != i + 2:
            out.append(lines[i])
            i += 1
            continue
        starts = [m.start() for m in re.finditer(r"=+", lines[i])]
        bounds = list(zip(starts, [*starts[1:], None], strict=True))
        rows = [[line[a:b].strip().replace("|", "\\|") for a, b in bounds]
                for line in [lines[i + 1], *lines[ends[0] + 1:ends[1]]]]
        out.append("| " + " | ".join(rows[0]) + " |")
        out.append("|" + "---|" * len(bounds))
        out += ["| " + " | ".join(row) + " |" for row in rows[1:]]
        i = ends[1] + 1
    return "\n".join(out)


class SphinxRoles(griffe.Extension):
    """Rewrite each object's docstring once the tree is loaded."""

    def on_object(self, *, obj: Any, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = plain(obj.docstring.value)
