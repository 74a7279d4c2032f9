"""Text and LaTeX output of symbolic models."""

from __future__ import annotations

import pytest

from robodyn import models
from tests.closed_form._helpers import rs


def test_planar_2r_compact_text_uses_textbook_abbreviations():
    sym = rs.symbolic(models.planar_2r())
    text = sym.text()
    assert "m22 = I2 + lc2**2*m2" in text
    assert "c12 = cos(q1 + q2)" in text
    assert "m2*(2*c2*l1*lc2 + l1**2 + lc2**2)" in text
    tex = sym.latex()
    assert "c_{12}" in tex and "l_{c2}" in tex and r"\dot{q}_{2}" in tex
    assert sym._repr_latex_().startswith("$$")



@pytest.mark.parametrize("kw, msg", [
    (dict(terms=("M", "Q")), "unknown term(s) 'Q' (expected some of M, c, g, S, christoffel, T, U)"),
    (dict(terms=()), "no terms (expected some of M, c, g, S, christoffel, T, U)"),
    (dict(numeric="yes"), "numeric must be True or False, got 'yes'"),
])
def test_text_and_latex_check_their_options(kw, msg):
    import robodyn as rd

    sym = rs.symbolic(models.pendulum())
    for method in ("text", "latex"):
        with pytest.raises(rd.ArgumentError) as exc:
            getattr(sym, method)(**kw)
        assert str(exc.value) == f"{method}: {msg}"


def test_cli_terms_are_the_printable_terms():
    from robodyn.cli.derive import TERMS
    from robodyn.closed_form.printing import TERMS as PRINTABLE

    assert TERMS == PRINTABLE


def test_model_listing_is_the_text_as_data():
    import robodyn as rd
    from robodyn.closed_form.printing import model_listing

    sym = rs.symbolic(models.planar_2r())
    listing = model_listing(sym, terms=("M", "g"))
    assert listing.head == "planar_2r: M(q) qdd + c(q, qd) + g(q) = u   (n = 2)"
    assert [title for title, _ in listing.groups] == ["M(q) (symmetric; upper triangle)", "g(q)"]
    m22 = listing.groups[0][1][2]
    assert (m22.name, m22.latex_name, str(m22.expr)) == ("m22", "m_{22}", "I2 + lc2**2*m2")
    assert listing.legend_text() == "where c1 = cos(q1), c2 = cos(q2), c12 = cos(q1 + q2)"
    names = {str(k): v for k, v in listing.latex_names.items()}
    assert names["c12"] == "c_{12}" and names["lc2"] == "l_{c2}" and names["qd1"] == r"\dot{q}_{1}"
    assert model_listing(sym, numeric=True).parameters == ()
    with pytest.raises(rd.ArgumentError, match="listing: 'planar_2r' is not simplified; list it with sym.text()"):
        model_listing(rs.symbolic(models.planar_2r(), simplify=False))


def test_notebook_displays():
    import robodyn as rd

    sym = rd.symbolic(rd.models.planar_2r())
    tex = sym._repr_latex_()
    assert tex.startswith("$$\\begin{aligned}") and tex.endswith("\\end{aligned}$$")
    assert tex.count("&=") == 3 and "\\\\" in tex  # M, c, g on their own aligned lines
    robot = rd.models.planar_2r()
    assert robot._repr_html_().startswith("<pre>") and "joint1" in robot._repr_html_()
    assert "<pre>" in sym.structure()._repr_html_()
    weird = robot.replace(name="<b>x</b>")
    assert "&lt;b&gt;" in weird._repr_html_()
