"""The Report model: blocks, validation, number formatting, writing files."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from robodyn.errors import ArgumentError
from robodyn.report import Figure, Formula, Report, Table, format_number
from tests.report._sample import sample_report, tiny_png


@pytest.mark.parametrize("x, decimals, text", [
    (0.32, 4, "0.32"), (1.0, 4, "1"), (-0.00001, 4, "0"), (31.77432, 4, "31.7743"), (2, None, "2"),
    (1 / 3, None, "0.333333"), (1.5e-9, None, "1.5e-09"), (math.inf, 2, "inf"), (-math.inf, None, "-inf"),
    (math.nan, 3, "nan"), (np.float32(0.25), 2, "0.25"), (np.int64(7), 1, "7"),
])
def test_format_number(x, decimals, text):
    assert format_number(x, decimals) == text


def test_table_data_and_columns():
    t = Table(("joint", "q", "note"), ((1, 0.5, "a"), (2, None, "b")), ("", "rad", ""), decimals=2)
    assert t.labels == ("joint", "q [rad]", "note")
    assert t.numeric_columns() == (True, True, False)
    assert [t.cell(c) for c in t.rows[1]] == ["2", "", "b"]


@pytest.mark.parametrize("make, msg", [
    (lambda: Table(("a", "b"), ((1,),)), "report: table row 1 has 1 entries for 2 columns"),
    (lambda: Table(("a",), ((1,),), ("kg", "m")), "report: a table with 1 columns needs 1 units, got 2"),
    (lambda: Table(("a",), ((object(),),)), "report: table row 1: a cell must be a number, a string or None"),
    (lambda: Table(("a",), ((True,),)), "report: table row 1: a cell must be a number, a string or None, got True"),
    (lambda: Table(("a",), ("x",)), "report: table row 1 must be a sequence, got 'x'"),
    (lambda: Table((), ()), "report: a table needs at least one column"),
    (lambda: Table("ab", ()), "report: a table's header must be a sequence of strings, got 'ab'"),
    (lambda: Table(("a",), ((1,),), decimals=-1), "report: decimals must be an integer in 0..15 or None, got -1"),
    (lambda: Formula(3), "report: a formula must be a SymPy expression or a LaTeX string, got 3"),
    (lambda: Formula("x^2", lhs=sp.Symbol("y")), "report: a LaTeX formula takes no lhs"),
    (lambda: Formula(sp.Symbol("x"), lhs="y"), "report: a formula's lhs must be a SymPy expression, got 'y'"),
    (lambda: Figure(b"GIF89a"), "report: a figure must be PNG or GIF bytes, got b'GIF89a'"),
    (lambda: Figure(b"\xff\xd8\xff\xe0 jpeg"), "report: a figure must be PNG or GIF bytes"),
    (lambda: Report(3), "report: the report title must be a string, got 3"),
    (lambda: Report("r").section("s").add("text"), "report: not a report block: 'text'"),
    (lambda: Report("r").section("s").paragraph(1.5), "report: a paragraph must be a string, got 1.5"),
])
def test_block_validation(make, msg):
    with pytest.raises(ArgumentError) as exc:
        make()
    assert str(exc.value).startswith(msg)


def test_formula_sides_text_and_latex():
    x, y = sp.symbols("x1 y", real=True)
    f = Formula(sp.Eq(y, 2 * x, evaluate=False), names={x: r"\xi_{1}"}, label="solved:")
    assert f.sides() == (y, 2 * x) and f.text() == "solved: y = 2*x1" and f.latex() == r"y = 2 \xi_{1}"
    assert Formula(x**2).text() == "x1**2" and Formula(r"\alpha").latex() == r"\alpha"


def test_sections_collect_blocks_in_order():
    r = sample_report()
    assert [s.title for s in r.sections] == ["", "Model of a_pendulum | one link"]
    kinds = [type(b).__name__ for b in r.sections[1].blocks]
    assert kinds == ["Paragraph", "Preformatted", "Table", "Formula", "Formula", "Formula", "Formula", "Figure"]
    assert repr(r) == "Report(title='Pendulum & friends <test>', sections=2)"
    assert r.sections[1].blocks[-1].png == tiny_png()


def test_write_creates_the_folder_and_both_files(tmp_path):
    r = sample_report()
    files = r.write(tmp_path / "new" / "dir")
    assert files.html == tmp_path / "new" / "dir" / "report.html" and files.markdown.name == "report.md"
    assert files.html.read_text(encoding="utf-8") == r.html()
    md = files.markdown.read_text(encoding="utf-8")
    # the Markdown copy links its figures as files beside it; otherwise it is the standalone text
    assert md == r.markdown().replace(r.figures()[0].data_uri(), "report-figures/01.png")
    assert (files.markdown.parent / "report-figures" / "01.png").read_bytes() == tiny_png()


def test_write_figure_files_gif_and_stale_images(tmp_path):
    from tests.report._sample import tiny_gif

    r = Report("figures")
    s = r.section("two")
    s.figure(tiny_png(), "a plot")
    s.figure(tiny_gif(), "an animation")
    old = tmp_path / "report-figures"
    old.mkdir()
    (old / "07.png").write_bytes(tiny_png())  # from an earlier report with more figures
    (old / "notes.txt").write_text("mine")  # not an image of the report: kept
    files = r.write(tmp_path)
    assert sorted(p.name for p in old.iterdir()) == ["01.png", "02.gif", "notes.txt"]
    assert (old / "02.gif").read_bytes() == tiny_gif()
    md = files.markdown.read_text(encoding="utf-8")
    assert "![a plot](report-figures/01.png)" in md and "![an animation](report-figures/02.gif)" in md
    html = files.html.read_text(encoding="utf-8")
    assert html.count('src="data:image/png;base64,') == 1 and html.count('src="data:image/gif;base64,') == 1
    assert [f.format for f in r.figures()] == ["png", "gif"] and r.figures()[1].mime == "image/gif"
    # stem: another pair of files and figure folder
    other = r.write(tmp_path, stem="tour")
    assert other.html.name == "tour.html" and (tmp_path / "tour-figures" / "02.gif").is_file()


def test_markdown_figure_links_must_match_the_figures():
    from robodyn.report.markdown import to_markdown

    r = sample_report()
    assert "![a one-pixel figure](x/a%20b%28c%29.png)" in to_markdown(r, figure_links=["x/a b(c).png"])
    with pytest.raises(ArgumentError, match="report: 2 figure links for 1 figures"):
        to_markdown(r, figure_links=["a.png", "b.png"])


def test_write_errors_are_robodyn_errors(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ArgumentError, match="report: cannot create the folder '.*file/sub': Not a directory"):
        sample_report().write(blocker / "sub")
    with pytest.raises(ArgumentError, match="report: cannot create the folder '.*file': File exists"):
        sample_report().write(blocker)


def test_control_characters_of_names_are_written_as_escapes():
    """A name with ESC (a terminal sequence) or a bidirectional override reaches the HTML and
    Markdown as visible escapes; newlines and tabs stay."""
    from robodyn.report.document import Paragraph, Preformatted, Report, Table

    name = "joint\x1b[31m\u202eevil"
    report = Report("r")
    section = report.section("s")
    section.add(Paragraph(f"a {name}\nb"))
    section.add(Preformatted(f"{name}\tx"))
    section.add(Table(["joint"], [[name]]))
    for text in (report.html(), report.markdown()):
        assert "\x1b" not in text and "\u202e" not in text
        assert "\\x1b" in text and "\\u202e" in text
