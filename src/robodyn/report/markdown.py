"""A :class:`~robodyn.report.document.Report` as Markdown (CommonMark with pipe tables and
``$$ … $$`` math, as GitHub and most notebook viewers render them).

Figures are embedded as ``data:`` URIs, so the file stands alone.
"""

from __future__ import annotations

import base64
import re
from typing import Any

from robodyn.report.document import Figure, Formula, Paragraph, Preformatted, Table

__all__ = ["to_markdown", "escape"]

_SPECIAL = re.compile(r"([\\`*_\[\]<>|#$])")


def escape(text: str) -> str:
    """``text`` with Markdown's special characters backslash-escaped (shown literally)."""
    return _SPECIAL.sub(r"\\\1", text)


def _table(t: Table) -> str:
    numeric = t.numeric_columns()
    lines = [f"*{escape(t.caption)}*", ""] if t.caption else []
    lines.append("| " + " | ".join(escape(h) for h in t.labels) + " |")
    lines.append("|" + "|".join("---:" if num else "---" for num in numeric) + "|")
    for row in t.rows:
        lines.append("| " + " | ".join(escape(t.cell(c)) for c in row) + " |")
    return "\n".join(lines)


def _block(b: Any) -> str:
    if isinstance(b, Paragraph):
        return "  \n".join(escape(line) for line in b.text.split("\n"))
    if isinstance(b, Preformatted):
        fence = "```"
        while fence in b.text:
            fence += "`"
        return f"{fence}text\n{b.text}\n{fence}"
    if isinstance(b, Table):
        return _table(b)
    if isinstance(b, Formula):
        label = escape(b.label) + "\n\n" if b.label else ""
        return f"{label}$$\n{b.latex()}\n$$"
    if isinstance(b, Figure):
        data = base64.b64encode(b.png).decode("ascii")
        return f"![{escape(b.caption)}](data:image/png;base64,{data})"
    raise TypeError(f"not a report block: {b!r}")  # pragma: no cover - Section.add checks


def to_markdown(report: Any) -> str:
    """The report as Markdown: ``#`` title, ``##`` sections, blocks separated by blank lines."""
    out = [f"# {escape(report.title)}"]
    for section in report.sections:
        if section.title:
            out.append(f"## {escape(section.title)}")
        out += [_block(b) for b in section.blocks]
    return "\n\n".join(out) + "\n"
