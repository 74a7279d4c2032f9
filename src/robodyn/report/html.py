"""A :class:`~robodyn.report.document.Report` as one self-contained HTML page.

Nothing is fetched: the style sheet is inline, formulas are MathML (SymPy's presentation
printer, which browsers render natively), figures are ``data:`` URIs. The markup is also
well-formed XML (every element closed, only numeric character references), so it can be read
back with ``xml.etree``.
"""

from __future__ import annotations

import html as _html
import re
from typing import Any

from robodyn.report.document import Figure, Formula, Paragraph, Preformatted, Table, visible

__all__ = ["to_html", "formula_mathml", "mathml_name"]

STYLE = """
body { font-family: system-ui, sans-serif; max-width: 60rem; margin: 2rem auto; padding: 0 1rem; color: #222; }
h1 { font-size: 1.6rem; } h2 { font-size: 1.2rem; margin-top: 2rem; border-bottom: 1px solid #ccc; }
pre { background: #f6f6f6; padding: 0.5rem; overflow-x: auto; }
table { border-collapse: collapse; margin: 0.5rem 0; }
caption { text-align: left; font-style: italic; padding-bottom: 0.2rem; }
th, td { border: 1px solid #ccc; padding: 0.15rem 0.5rem; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
div.formula { margin: 0.4rem 0 0.4rem 1.5rem; overflow-x: auto; }
figure { margin: 1rem 0; } figcaption { font-style: italic; }
img { max-width: 100%; height: auto; }
nav ol { columns: 2; font-size: 0.9rem; }
"""

_KEEP = {"amp", "lt", "gt", "quot", "apos"}


def _numeric_entities(markup: str) -> str:
    """Named character references (``&InvisibleTimes;``) as numeric ones, valid in XML."""
    from html.entities import html5

    def sub(m: re.Match) -> str:
        name = m.group(1)
        if name in _KEEP:
            return m.group(0)
        chars = html5.get(name + ";")
        return "".join(f"&#x{ord(c):X};" for c in chars) if chars else m.group(0)

    return re.sub(r"&([A-Za-z][A-Za-z0-9]*);", sub, markup)


def mathml_name(latex: str) -> str:
    """A symbol name that SymPy's MathML printer shows like the LaTeX name ``latex``:
    ``l_{c1}`` → ``l_c1`` (l with subscript c1), ``\\dot{q}_{1}`` → ``q̇_1``; braces and
    further subscript marks are dropped (``c_{(2q_{2}+q_{3})}`` → ``c_(2q2+q3)``)."""
    s = re.sub(r"\\ddot\{(\w)\}", "\\1\u0308", latex)
    s = re.sub(r"\\dot\{(\w)\}", "\\1\u0307", s)
    s = re.sub(r"\\[A-Za-z]+", "", s).replace("{", "").replace("}", "").replace(" ", "")
    head, sep, tail = s.partition("_")
    return head + sep + tail.replace("_", "") if sep else s


def formula_mathml(f: Formula) -> str:
    """The ``<math>`` element of a SymPy formula (its symbols renamed after :attr:`Formula.names`)."""
    import sympy as sp

    lhs, rhs = f.sides()
    syms = set(rhs.free_symbols) | (set(lhs.free_symbols) if lhs is not None else set())
    rename = {s: sp.Symbol(mathml_name(f.names[s])) for s in syms if s in f.names}

    def ml(e: Any) -> str:
        e = e.xreplace(rename) if rename else e
        return sp.mathml(e, printer="presentation")

    body = ml(rhs) if lhs is None else f"{ml(lhs)}<mo>=</mo>{ml(rhs)}"
    return _numeric_entities(f'<math display="block"><mrow>{body}</mrow></math>')


def _esc(s: str) -> str:
    return _html.escape(visible(s), quote=True)


def _table(t: Table) -> str:
    numeric = t.numeric_columns()
    out = ["<table>"]
    if t.caption:
        out.append(f"<caption>{_esc(t.caption)}</caption>")
    out.append("<thead><tr>" + "".join(f"<th>{_esc(h)}</th>" for h in t.labels) + "</tr></thead>")
    out.append("<tbody>")
    for row in t.rows:
        cells = "".join(f'<td class="num">{_esc(t.cell(c))}</td>' if num else f"<td>{_esc(t.cell(c))}</td>"
                        for c, num in zip(row, numeric))
        out.append(f"<tr>{cells}</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def _block(b: Any) -> str:
    if isinstance(b, Paragraph):
        return "<p>" + "<br/>".join(_esc(line) for line in b.text.split("\n")) + "</p>"
    if isinstance(b, Preformatted):
        return f"<pre>{_esc(b.text)}</pre>"
    if isinstance(b, Table):
        return _table(b)
    if isinstance(b, Formula):
        label = f'<span class="label">{_esc(b.label)}</span> ' if b.label else ""
        math = f'<code class="latex">{_esc(b.expr)}</code>' if b.is_latex else formula_mathml(b)
        return f'<div class="formula">{label}{math}</div>'
    if isinstance(b, Figure):
        cap = f"<figcaption>{_esc(b.caption)}</figcaption>" if b.caption else ""
        return f'<figure><img src="{b.data_uri()}" alt="{_esc(b.caption or "figure")}"/>{cap}</figure>'
    raise TypeError(f"not a report block: {b!r}")  # pragma: no cover - Section.add checks


def to_html(report: Any) -> str:
    """The report as a self-contained HTML page (see the module docstring): the title, a list
    of the titled sections linking to them (when there are more than two), the sections."""
    out = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8"/>',
           f"<title>{_esc(report.title)}</title>", f"<style>{STYLE}</style>", "</head>", "<body>",
           f"<h1>{_esc(report.title)}</h1>"]
    titled = [(k, s.title) for k, s in enumerate(report.sections, 1) if s.title]
    if len(titled) > 2:
        out.append("<nav><ol>" + "".join(f'<li><a href="#s{k}">{_esc(t)}</a></li>' for k, t in titled) + "</ol></nav>")
    for k, section in enumerate(report.sections, 1):
        out.append(f'<section id="s{k}">')
        if section.title:
            out.append(f"<h2>{_esc(section.title)}</h2>")
        out += [_block(b) for b in section.blocks]
        out.append("</section>")
    out += ["</body>", "</html>", ""]
    return "\n".join(out)
