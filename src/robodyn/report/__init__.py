"""Reports: a :class:`Report` of sections (paragraphs, preformatted text, tables with units,
formulas, figures), built while a computation runs and rendered at the end as plain text
(:meth:`Report.text`), a self-contained HTML page (:meth:`Report.html`, formulas as MathML) or
Markdown (:meth:`Report.markdown`); :meth:`Report.write` writes the last two.

:mod:`robodyn.report.results` turns robodyn's results (a symbolic model's listing, a structure
table, structural conditions) into sections. Nothing here imports SymPy or matplotlib at
import time.
"""

from robodyn.report.document import (
    Figure, Formula, Paragraph, Preformatted, Report, ReportFiles, Section, Table, format_number,
)

__all__ = ["Report", "Section", "Paragraph", "Preformatted", "Table", "Formula", "Figure", "ReportFiles",
           "format_number"]
