"""A :class:`~robodyn.report.document.Report` as plain text for the terminal.

Layout: the title, a blank line, then the sections separated by blank lines. A titled section
prints its title and indents its blocks by two spaces; an untitled one continues without a
heading or indent. Paragraphs and tables follow each other line by line; formulas are indented
two more spaces (a display); preformatted blocks and figures are set off by blank lines.
"""

from __future__ import annotations

import unicodedata
from typing import Any

from robodyn.report.document import Figure, Formula, Paragraph, Preformatted, Table

__all__ = ["to_text", "table_lines", "width"]


def width(s: str) -> int:
    """Columns ``s`` takes on a terminal: combining marks (the dot of ``q̇``) take none."""
    return sum(not unicodedata.combining(ch) for ch in s)


def table_lines(t: Table) -> list[str]:
    """A table as aligned columns: numbers right-aligned, text left-aligned, two spaces apart."""
    cells = [list(t.labels)] + [[t.cell(c) for c in row] for row in t.rows]
    widths = [max(width(r[j]) for r in cells) for j in range(len(t.header))]
    numeric = t.numeric_columns()
    lines = [t.caption] if t.caption else []
    for r in cells:
        pads = [" " * (w - width(c)) for c, w in zip(r, widths)]
        parts = [p + c if num else c + p for c, p, num in zip(r, pads, numeric)]
        lines.append("  ".join(parts).rstrip())
    return lines


def _block_lines(b: Any) -> list[str]:
    if isinstance(b, Paragraph):
        return b.text.split("\n")
    if isinstance(b, Preformatted):
        return b.text.split("\n")
    if isinstance(b, Table):
        return table_lines(b)
    if isinstance(b, Formula):
        return ["  " + line for line in b.text().split("\n")]
    if isinstance(b, Figure):
        return [f"[figure: {b.caption}]" if b.caption else "[figure]"]
    raise TypeError(f"not a report block: {b!r}")  # pragma: no cover - Section.add checks


def to_text(report: Any) -> str:
    """The report as plain text (see the module docstring for the layout)."""
    out = [report.title]
    for section in report.sections:
        out.append("")
        indent = "  " if section.title else ""
        if section.title:
            out.append(section.title)
        for k, b in enumerate(section.blocks):
            apart = isinstance(b, (Preformatted, Figure))
            if k and (apart or isinstance(section.blocks[k - 1], (Preformatted, Figure))):
                out.append("")
            out += [(indent + line).rstrip() if line else "" for line in _block_lines(b)]
    return "\n".join(out)
