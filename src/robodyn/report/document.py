"""The Report model: a title and sections of blocks (paragraphs, preformatted text, tables,
formulas, figures), built while a computation runs and rendered once at the end.

The blocks are plain data; the renderers (:mod:`robodyn.report.text`, :mod:`~robodyn.report.html`,
:mod:`~robodyn.report.markdown`) turn a :class:`Report` into a terminal listing, a
self-contained HTML page and Markdown. Formulas are SymPy expressions (or LaTeX strings);
SymPy is imported only when a formula is rendered, never by this module.
"""

from __future__ import annotations

import math
import numbers
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, NamedTuple, Sequence, Union

from robodyn.errors import ArgumentError, short_repr

__all__ = ["Report", "Section", "Paragraph", "Preformatted", "Table", "Formula", "Figure", "Block",
           "ReportFiles", "format_number", "check_folder", "image_format", "visible"]

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


_HIDDEN = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")


def visible(text: str) -> str:
    """``text`` with control characters (but newline and tab) and the bidirectional overrides
    written as escapes (``\\x1b``, ``\\u202e``): names and values from a user's files reach a
    report's HTML and Markdown as text, never as terminal sequences or reordered lines."""
    return _HIDDEN.sub(lambda m: repr(m.group())[1:-1], text)


def _text(value: Any, what: str) -> str:
    if not isinstance(value, str):
        raise ArgumentError(f"report: {what} must be a string, got {short_repr(value)}")
    return value


def format_number(x: Any, decimals: int | None = None) -> str:
    """A table cell's number as text: ``decimals`` fixed decimals with trailing zeros dropped
    (``0.3200`` → ``0.32``, ``1.0000`` → ``1``, ``-0.0000`` → ``0``), or 6 significant digits
    when ``decimals`` is None; ``nan``, ``inf``, ``-inf`` as such."""
    v = float(x)
    if not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if decimals is None:
        s = f"{v:.6g}"
    else:
        s = f"{v:.{decimals}f}"
        if "." in s:
            s = s.rstrip("0").rstrip(".")
    return "0" if s in ("-0", "-0.0") else s


@dataclass(frozen=True)
class Paragraph:
    """Running text (one or more lines)."""

    text: str

    def __post_init__(self) -> None:
        _text(self.text, "a paragraph")


@dataclass(frozen=True)
class Preformatted:
    """Text whose layout matters (a robot summary, an aligned listing): shown verbatim, in a
    fixed-width font."""

    text: str

    def __post_init__(self) -> None:
        _text(self.text, "preformatted text")


def _is_number(x: Any) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


@dataclass(frozen=True)
class Table:
    """A table: a header, rows of numbers or strings, units per column.

    Parameters
    ----------
    header : sequence of str
        Column names.
    rows : sequence of sequences
        One entry per column in each row: a real number, a string, or None (empty).
    units : sequence of str, optional
        Unit of each column (``""`` for none), shown in the header as ``name [unit]``.
    caption : str
        Shown above the table.
    decimals : int, optional
        Fixed decimals of the numbers (trailing zeros dropped); 6 significant digits if None.
    """

    header: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]
    units: tuple[str, ...] = ()
    caption: str = ""
    decimals: int | None = None

    def __post_init__(self) -> None:
        if isinstance(self.header, str) or not isinstance(self.header, Sequence):
            raise ArgumentError(f"report: a table's header must be a sequence of strings, got {short_repr(self.header)}")
        header = tuple(_text(h, "a table's header entry") for h in self.header)
        if not header:
            raise ArgumentError("report: a table needs at least one column")
        units = tuple(_text(u, "a unit") for u in (self.units or ("",) * len(header)))
        if len(units) != len(header):
            raise ArgumentError(f"report: a table with {len(header)} columns needs {len(header)} units, got {len(units)}")
        rows = []
        for k, row in enumerate(self.rows):
            if isinstance(row, str) or not hasattr(row, "__len__"):
                raise ArgumentError(f"report: table row {k + 1} must be a sequence, got {short_repr(row)}")
            row = tuple(row)
            if len(row) != len(header):
                raise ArgumentError(f"report: table row {k + 1} has {len(row)} entries for {len(header)} columns")
            for cell in row:
                if not (cell is None or isinstance(cell, str) or _is_number(cell)):
                    raise ArgumentError(f"report: table row {k + 1}: a cell must be a number, a string or None, "
                                        f"got {short_repr(cell)}")
            rows.append(row)
        if self.decimals is not None and (isinstance(self.decimals, bool) or not isinstance(self.decimals, int)
                                          or not 0 <= self.decimals <= 15):
            raise ArgumentError(f"report: decimals must be an integer in 0..15 or None, got {short_repr(self.decimals)}")
        object.__setattr__(self, "header", header)
        object.__setattr__(self, "units", units)
        object.__setattr__(self, "rows", tuple(rows))
        _text(self.caption, "a table caption")

    @property
    def labels(self) -> tuple[str, ...]:
        """The header with units: ``name [unit]``."""
        return tuple(f"{h} [{u}]" if u else h for h, u in zip(self.header, self.units))

    def cell(self, value: Any) -> str:
        """A cell as text (numbers formatted by :func:`format_number`)."""
        if value is None:
            return ""
        return value if isinstance(value, str) else format_number(value, self.decimals)

    def numeric_columns(self) -> tuple[bool, ...]:
        """Per column: whether every non-empty cell is a number (right-aligned)."""
        return tuple(all(c is None or not isinstance(c, str) for c in col) and any(c is not None for c in col)
                     for col in zip(*self.rows)) if self.rows else (False,) * len(self.header)


@dataclass(frozen=True)
class Formula:
    """A displayed formula ``lhs = expr``.

    Parameters
    ----------
    expr : sympy expression or str
        A SymPy expression, equation (``sympy.Eq``) or matrix; or a LaTeX string (shown as such
        in text and HTML, as math in Markdown).
    lhs : sympy expression, optional
        Left-hand side (e.g. ``Symbol("m11")``); with SymPy ``expr`` only.
    names : mapping, optional
        LaTeX names of symbols (SymPy ``symbol_names``: ``{lc1: "l_{c1}"}``), used in LaTeX and
        MathML; the plain text shows the symbols' own names.
    label : str
        Text before the formula (``"solved:"``).
    """

    expr: Any
    lhs: Any = None
    names: Mapping[Any, str] = field(default_factory=dict)
    label: str = ""

    def __post_init__(self) -> None:
        _text(self.label, "a formula label")
        if isinstance(self.expr, str):
            if self.lhs is not None:
                raise ArgumentError("report: a LaTeX formula takes no lhs (write it into the string)")
        elif not hasattr(self.expr, "free_symbols"):
            raise ArgumentError(f"report: a formula must be a SymPy expression or a LaTeX string, got {short_repr(self.expr)}")
        if self.lhs is not None and not hasattr(self.lhs, "free_symbols"):
            raise ArgumentError(f"report: a formula's lhs must be a SymPy expression, got {short_repr(self.lhs)}")
        if not isinstance(self.names, Mapping):
            raise ArgumentError(f"report: a formula's names must be a mapping symbol -> LaTeX, got {short_repr(self.names)}")
        object.__setattr__(self, "names", dict(self.names))

    @property
    def is_latex(self) -> bool:
        """Whether the formula is a LaTeX string (not a SymPy expression)."""
        return isinstance(self.expr, str)

    def sides(self) -> tuple[Any, Any]:
        """``(lhs, rhs)``: an equation's sides, or ``(lhs, expr)``."""
        if not self.is_latex and self.lhs is None and type(self.expr).__name__ in ("Equality", "Eq"):
            return self.expr.lhs, self.expr.rhs
        return self.lhs, self.expr

    def text(self) -> str:
        """Plain text, one line: ``lhs = rhs`` in SymPy's ``sstr`` form, matrices as nested lists
        (a LaTeX string as it is)."""
        if self.is_latex:
            body = self.expr
        else:
            import sympy as sp

            def one_line(e: Any) -> str:  # matrices as nested lists: [[m1, 0], [0, m2]]
                return sp.sstr(e.tolist()) if isinstance(e, sp.MatrixBase) else sp.sstr(e)

            lhs, rhs = self.sides()
            body = one_line(rhs) if lhs is None else f"{one_line(lhs)} = {one_line(rhs)}"
        return f"{self.label} {body}" if self.label else body

    def latex(self) -> str:
        """LaTeX: ``lhs = rhs`` with the :attr:`names`."""
        if self.is_latex:
            return self.expr
        import sympy as sp

        lhs, rhs = self.sides()
        body = sp.latex(rhs, symbol_names=self.names)
        return body if lhs is None else f"{sp.latex(lhs, symbol_names=self.names)} = {body}"


GIF_SIGNATURES = (b"GIF87a", b"GIF89a")


def image_format(data: bytes) -> str | None:
    """``"png"`` or ``"gif"`` from the first bytes of an image, None for anything else."""
    if data.startswith(PNG_SIGNATURE):
        return "png"
    if data[:6] in GIF_SIGNATURES and len(data) > 13:
        return "gif"
    return None


@dataclass(frozen=True)
class Figure:
    """A figure: image bytes and a caption, embedded in HTML as a ``data:`` URI and written as a
    file beside the Markdown copy.

    Parameters
    ----------
    png : bytes
        The image: PNG (a plot), or GIF (an animation, e.g. from
        :func:`robodyn.plots.animation_gif`); the format is read from the bytes.
    caption : str
    """

    png: bytes
    caption: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.png, (bytes, bytearray)) or image_format(bytes(self.png)) is None:
            raise ArgumentError(f"report: a figure must be PNG or GIF bytes, got {short_repr(self.png, 40)}")
        object.__setattr__(self, "png", bytes(self.png))
        _text(self.caption, "a figure caption")

    @property
    def format(self) -> str:
        """``"png"`` or ``"gif"``."""
        return image_format(self.png)  # type: ignore[return-value]

    @property
    def mime(self) -> str:
        """``image/png`` or ``image/gif``."""
        return f"image/{self.format}"

    def data_uri(self) -> str:
        """The image as a ``data:`` URI (base64)."""
        import base64

        return f"data:{self.mime};base64,{base64.b64encode(self.png).decode('ascii')}"


Block = Union[Paragraph, Preformatted, Table, Formula, Figure]
_BLOCKS = (Paragraph, Preformatted, Table, Formula, Figure)


@dataclass
class Section:
    """A titled list of blocks; the ``add``-style methods append one block and return it."""

    title: str = ""
    blocks: list = field(default_factory=list)

    def __post_init__(self) -> None:
        _text(self.title, "a section title")

    def add(self, block: Block) -> Block:
        """Append ``block`` (any of :data:`Block`)."""
        if not isinstance(block, _BLOCKS):
            raise ArgumentError(f"report: not a report block: {short_repr(block)}")
        self.blocks.append(block)
        return block

    def paragraph(self, text: str) -> Paragraph:
        """Append a :class:`Paragraph`."""
        return self.add(Paragraph(text))

    def preformatted(self, text: str) -> Preformatted:
        """Append a :class:`Preformatted` block."""
        return self.add(Preformatted(text))

    def table(self, header: Sequence[str], rows: Sequence[Sequence[Any]], *, units: Sequence[str] = (),
              caption: str = "", decimals: int | None = None) -> Table:
        """Append a :class:`Table`."""
        return self.add(Table(tuple(header), tuple(tuple(r) for r in rows), tuple(units), caption, decimals))

    def formula(self, expr: Any, *, lhs: Any = None, names: Mapping[Any, str] | None = None, label: str = "") -> Formula:
        """Append a :class:`Formula`."""
        return self.add(Formula(expr, lhs, names or {}, label))

    def figure(self, png: bytes, caption: str = "") -> Figure:
        """Append a :class:`Figure`."""
        return self.add(Figure(png, caption))


def check_folder(folder: str | Path, *, what: str = "report") -> Path:
    """``folder`` as a :class:`~pathlib.Path`, created if missing (with its parents); ``what``
    begins the error message (the command or option that asked for it).

    Raises
    ------
    ArgumentError
        It cannot be created, or it is not a folder (the message names it and the reason).
    """
    path = Path(folder)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ArgumentError(f"{what}: cannot create the folder {str(path)!r}: {exc.strerror or exc}") from None
    return path


class ReportFiles(NamedTuple):
    """The files :meth:`Report.write` wrote."""

    html: Path
    markdown: Path


class Report:
    """A report: a title and :class:`Section` s, rendered as text, HTML or Markdown.

    Parameters
    ----------
    title : str

    Examples
    --------
    >>> from robodyn.report import Report
    >>> r = Report("Pendulum")
    >>> s = r.section("Parameters")
    >>> _ = s.table(["m", "l"], [[1.0, 0.5]], units=["kg", "m"])
    >>> print(r.text())
    Pendulum
    <BLANKLINE>
    Parameters
      m [kg]  l [m]
           1    0.5
    """

    def __init__(self, title: str) -> None:
        self.title = _text(title, "the report title")
        self.sections: list[Section] = []

    def section(self, title: str = "") -> Section:
        """Append a new section (untitled sections continue the text without a heading)."""
        s = Section(title)
        self.sections.append(s)
        return s

    def text(self) -> str:
        """Plain text for the terminal (see :func:`robodyn.report.text.to_text`)."""
        from robodyn.report.text import to_text

        return to_text(self)

    def html(self) -> str:
        """A self-contained HTML page (see :func:`robodyn.report.html.to_html`)."""
        from robodyn.report.html import to_html

        return to_html(self)

    def markdown(self) -> str:
        """Markdown (see :func:`robodyn.report.markdown.to_markdown`)."""
        from robodyn.report.markdown import to_markdown

        return to_markdown(self)

    def figures(self) -> list[Figure]:
        """Every figure of the report, in order."""
        return [b for s in self.sections for b in s.blocks if isinstance(b, Figure)]

    def write(self, folder: str | Path, *, stem: str = "report") -> ReportFiles:
        """Write ``folder/<stem>.html`` (self-contained: figures as ``data:`` URIs) and
        ``folder/<stem>.md`` with its figures as files beside it, ``folder/<stem>-figures/NN.png``
        (or ``.gif``); the folder is created, the figure folder's old images are replaced.

        Raises
        ------
        ArgumentError
            The folder cannot be created or the files cannot be written (the message names the
            path and the reason).
        """
        folder = check_folder(folder)
        html, md = folder / f"{stem}.html", folder / f"{stem}.md"
        figures = self.figures()
        links: list[str] = []
        files: list[tuple[Path, bytes | str]] = []
        if figures:
            fig_dir = check_folder(folder / f"{stem}-figures")
            for old in fig_dir.glob("*"):
                if old.suffix in (".png", ".gif") and old.is_file():
                    old.unlink()
            for k, fig in enumerate(figures, 1):
                name = f"{k:02d}.{fig.format}"
                links.append(f"{stem}-figures/{name}")
                files.append((fig_dir / name, fig.png))
        from robodyn.report.markdown import to_markdown

        files += [(html, self.html()), (md, to_markdown(self, figure_links=links))]
        for path, content in files:
            try:
                if isinstance(content, bytes):
                    path.write_bytes(content)
                else:
                    path.write_text(content, encoding="utf-8")
            except OSError as exc:
                raise ArgumentError(f"report: cannot write {str(path)!r}: {exc.strerror or exc}") from None
        return ReportFiles(html, md)

    def __repr__(self) -> str:
        return f"Report(title={self.title!r}, sections={len(self.sections)})"
