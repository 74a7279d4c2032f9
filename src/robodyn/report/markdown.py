"""A :class:`~robodyn.report.document.Report` as Markdown (CommonMark with pipe tables and
``$$ … $$`` math, as GitHub and most notebook viewers render them).

Figures are embedded as ``data:`` URIs, so the text stands alone, or linked to files
(``figure_links``, as :meth:`Report.write` does: the images beside the Markdown file).
"""

from __future__ import annotations

import re
from typing import Any, Sequence

from robodyn.report.document import Figure, Formula, Paragraph, Preformatted, Table, visible

__all__ = ["to_markdown", "escape"]

_SPECIAL = re.compile(r"([\\`*_\[\]<>|#$])")


def escape(text: str) -> str:
    """``text`` with Markdown's special characters backslash-escaped (shown literally)."""
    return _SPECIAL.sub(r"\\\1", visible(text))


def _table(t: Table) -> str:
    numeric = t.numeric_columns()
    lines = [f"*{escape(t.caption)}*", ""] if t.caption else []
    lines.append("| " + " | ".join(escape(h) for h in t.labels) + " |")
    lines.append("|" + "|".join("---:" if num else "---" for num in numeric) + "|")
    for row in t.rows:
        lines.append("| " + " | ".join(escape(t.cell(c)) for c in row) + " |")
    return "\n".join(lines)


def _block(b: Any, link: str | None = None) -> str:
    if isinstance(b, Paragraph):
        return "  \n".join(escape(line) for line in b.text.split("\n"))
    if isinstance(b, Preformatted):
        text = visible(b.text)
        fence = "```"
        while fence in text:
            fence += "`"
        return f"{fence}text\n{text}\n{fence}"
    if isinstance(b, Table):
        return _table(b)
    if isinstance(b, Formula):
        label = escape(b.label) + "\n\n" if b.label else ""
        return f"{label}$$\n{b.latex()}\n$$"
    if isinstance(b, Figure):
        return f"![{escape(b.caption)}]({link or b.data_uri()})"
    raise TypeError(f"not a report block: {b!r}")  # pragma: no cover - Section.add checks


def to_markdown(report: Any, *, figure_links: Sequence[str] | None = None) -> str:
    """The report as Markdown: ``#`` title, ``##`` sections, blocks separated by blank lines.

    Parameters
    ----------
    report : Report
    figure_links : sequence of str, optional
        One link (a relative path) per figure of the report, in order; default: each figure
        embedded as a ``data:`` URI.
    """
    from robodyn.errors import ArgumentError

    links = list(figure_links) if figure_links is not None else None
    count = sum(isinstance(b, Figure) for s in report.sections for b in s.blocks)
    if links is not None and len(links) != count:
        raise ArgumentError(f"report: {len(links)} figure links for {count} figures")
    out = [f"# {escape(report.title)}"]
    k = 0
    for section in report.sections:
        if section.title:
            out.append(f"## {escape(section.title)}")
        for b in section.blocks:
            link = None
            if isinstance(b, Figure) and links is not None:
                link, k = links[k].replace(" ", "%20").replace("(", "%28").replace(")", "%29"), k + 1
            out.append(_block(b, link))
    return "\n\n".join(out) + "\n"
